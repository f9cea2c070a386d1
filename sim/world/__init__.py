"""What the robots physically are: the pymunk space, its bodies and its audit (``space``),
chipmunk's bodies read and written in place (``cpbody``), and the compiled reads and writes
of pymunk's batch records for the audit (``records``)."""
