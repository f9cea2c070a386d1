"""The foundation of ``sim``: types and plain helpers that import nothing from the rest of
``sim`` (and so can be read by every part of it)."""
