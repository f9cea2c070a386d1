"""Pictures of a run: the MP4 (drawn with pygame-ce, headless), its poster and the PNG of plots.

Modules, from the data in to the files out:

- :mod:`~sim.video.scene`: :class:`Scene` (what is known before the run) and :class:`Frame`
  (the state at one video time), validated.
- :mod:`~sim.video.colours`, :mod:`~sim.video.shapes`: the palette and the outlines drawn.
- :mod:`~sim.video.camera`: fit or follow, world <-> screen.
- :mod:`~sim.video.canvas`, :mod:`~sim.video.text`: pygame imported lazily and headless,
  the 24-bit frame surfaces, fonts and rendered text.
- :mod:`~sim.video.layers`, :mod:`~sim.video.overlays`: what a frame is made of, back to
  front (grid ... contacts; HUD, legend, scale bar, minimap).
- :mod:`~sim.video.renderer`: the :class:`Renderer` that composes them.
- :mod:`~sim.video.writer`: the streamed, atomic MP4 :class:`VideoWriter`.
- :mod:`~sim.video.frames`: a run's frames at exact video times.
- :mod:`~sim.video.record`: those frames with the scene as a file, ``frames.npz``.
- :mod:`~sim.video.movie`: the one driver from frames to the MP4 and its poster (a run's
  video, ``rectform render``, the side-by-side panes of ``rectform compare``).
- :mod:`~sim.video.plots`: the PNG of trajectories and metrics beside the MP4 (matplotlib).

Nothing here imports pygame, imageio or matplotlib until it is used.
"""
