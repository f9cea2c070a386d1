"""Rendering a run: the scene, camera, drawing layers, overlays, frame timing and the MP4 writer."""
