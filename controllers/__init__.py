"""The paper's law, geometry and graph theory in numpy (docs/design.md)."""

from controllers import determinism as _determinism

_determinism.apply()  # before numpy or numba is imported: the same bits on every x86-64 CPU
