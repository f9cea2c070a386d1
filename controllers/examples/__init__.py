"""Example controllers written against the controller protocol (docs/controllers.md)."""
