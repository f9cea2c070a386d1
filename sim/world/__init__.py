"""What the robots physically are: the pymunk space, its bodies and its audit (``space``),
the compiled reads and writes of pymunk's batch records (``records``), and of chipmunk's
bodies in place (``memory``)."""
