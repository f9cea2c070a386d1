"""What every layer of sim/ shares: StepInfo, atomic writes, provenance, the summary type,
the table renderer, the error base class and exit codes. It imports nothing of sim/ but
itself."""
