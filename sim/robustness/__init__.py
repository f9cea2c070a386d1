"""What the law survives, measured: the latency margin from growth rates
(:mod:`sim.robustness.measured`); docs/robustness.md."""
