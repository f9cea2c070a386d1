"""What the robots physically are: the pymunk space, its bodies and its audit (``space``),
chipmunk's bodies read and written in place (``cpbody``), a control step's substeps in one
compiled call (``substeps``), and the compiled decode of the audit's batch records
(``records``)."""
