"""The foundation of ``sim``: definitions every other package of it may use; it imports
nothing from the rest of ``sim``."""
