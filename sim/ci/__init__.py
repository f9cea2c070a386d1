"""rectform in CI: JUnit XML, GitHub Actions annotations and step summary, a pytest plugin."""
