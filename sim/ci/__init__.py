"""rectform in CI: JUnit XML, GitHub Actions annotations and step summary, a pytest plugin,
and the record beside each committed video that tells whether it is current."""
