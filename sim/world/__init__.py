"""What the robots physically are: the pymunk space, its bodies and its audit (``space``),
and the compiled reads and writes of pymunk's batch records (``records``)."""
