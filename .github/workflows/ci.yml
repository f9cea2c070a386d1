# The project's CI on GitHub Actions: the test suite (.ci/run, the same script every CI of
# this project runs) with the locked versions, then every shipped scenario through rectform's
# pytest plugin with its video, the JUnit file, the HTML report, annotations and the step
# summary; videos/ and out/ are kept as one artifact per Python version, failing or not.
# Two more jobs: the suite with numpy's and numba's CPU dispatch left free (the numbers then
# may differ in the last bits, and the figures are held within their tolerances), and the
# newest versions pyproject.toml allows (upstream drift fails that job, naming what moved,
# never main). docs/reproducibility.md.
name: ci

on:
  push:
  pull_request:
  schedule:
    - cron: "17 5 * * 1"  # weekly: the latest-versions job sees upstream releases

jobs:
  test:
    runs-on: ubuntu-latest
    strategy:
      fail-fast: false
      matrix:
        python: ["3.11", "3.12"]
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: ${{ matrix.python }}
      - name: Test suite
        run: bash .ci/run
        env:
          PYTHON: python
      - name: Shipped scenarios, with videos
        if: ${{ !cancelled() }}
        run: >
          .venv/bin/python -m pytest scenarios -p no:cacheprovider -n 2
          --rectform-video videos --rectform-out out --junitxml out/junit.xml
      - name: HTML report
        if: ${{ !cancelled() }}
        run: .venv/bin/rectform report out --video-dir videos
      - uses: actions/upload-artifact@v4
        if: ${{ !cancelled() }}
        with:
          name: rectform-python${{ matrix.python }}
          path: |
            videos/
            out/
          if-no-files-found: warn

  dispatch-free:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Test suite, CPU dispatch free
        run: make test PYTHON=python
        env:
          RECTFORM_CPU_DISPATCH: free

  latest:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: Test suite, newest allowed versions
        run: make test-latest PYTHON=python
