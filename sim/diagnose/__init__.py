"""Why a run does not reach its formation: the predicted outcome before the run
(:mod:`sim.diagnose.prediction`) and stalls while it runs (:mod:`sim.diagnose.stall`)."""
