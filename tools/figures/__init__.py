"""Committed figures that the code must keep producing.

:mod:`sim.ci.media` writes each run's record beside its video (``videos/<name>.json``: the
summary without timings, the trajectory's digest, what the media were drawn with) and
compares a fresh run with it; :mod:`tools.figures.blocks` regenerates the figures of
README.md and docs/ from those records and checks them (docs/reproducibility.md).
"""
