"""The repository's own workshop: what regenerates its docs, media figures and records.

Not installed with rectform (pyproject.toml packages only ``sim`` and ``controllers``); each
module runs from the repository's top folder through a Makefile target (``make docs``,
``make figures``, ``make robustness-doc``, ``make diagnostics``, ``make certificates``) and
reads or writes files of the repository.
"""
