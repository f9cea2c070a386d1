"""One control step as a pipeline of stages, the :class:`Simulation` that runs it, ``run``
(the loop plus its files) and ``rectform bench``."""
