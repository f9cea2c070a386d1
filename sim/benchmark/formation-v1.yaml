# The formation-v1 suite (docs/benchmark.md): everything its episodes are generated from.
# Its SHA-256 is taken over the canonical JSON of this mapping (sim.benchmark.suite), so
# any change of a value, a family, a tier or a robot changes the hash: such a change makes
# formation-v2, never a silent edit of v1.
suite: formation-v1
version: 1
generator: 1                  # the version of the generators' code (sim/benchmark/families.py)
salt: formation-v1-test-seeds-2026
seeds:
  dev: [0, 1, 2]              # published: tune on these
  test: 5                     # derived from the manifest hash and the salt
max_redraws: 20               # a draw that fails validation is drawn again, this many times
reference_fraction: 0.75      # the reference run must settle within this fraction of the time limit
timing: {dt: 0.05, substeps: 5}
gains: {alpha: 2.0, mu1: auto, mu2: auto, mu3: 5.0, mu4: 1.0,
        r_a: 0.1, R_a: 0.6, r_m: 4.5, R_m: 6.0, eps: 0.2}
robots:
  double_integrator: {model: double_integrator, max_speed: 1.0}
  unicycle: {model: unicycle, projection: 0.1, wheel_radius: 0.05, wheel_base: 0.3,
             max_wheel_speed: 20.0}
tiers:
  ideal: {}
  realistic:
    sensing: {noise: 0.02, latency: 0.033}
    actuation: {max_accel: 2.0, latency: 0.033}
    comms: {latency: [0.033, 0.1], loss: 0.05}
  harsh:
    sensing: {noise: 0.05, latency: 0.066, dropout: 0.05}
    actuation: {max_accel: 1.0, noise: 0.1, gain_noise: 0.1, latency: 0.066}
    comms: {latency: [0.066, 0.2], loss: 0.2}
    environment: {wind: [0.1, 0.05], gust: {std: 0.05, tau: 2.0}}
    fault: {kind: halt, at: 0.3}   # one drawn agent halts at this fraction of the time limit
families:
  swap:                       # antipodal pairs of a polygon swapped: head-on encounters
    agents: 6
    size: [0.6, 0.3]
    radius: 1.5               # the polygon of the formation (m)
    scale: [1.2, 1.5]         # the start's polygon, relative to the formation's
    noise: 0.1                # per-axis start noise (m)
    swaps: [1, 2]             # disjoint pairs of neighbours swapped
    sensing: {circulant: [1, 2]}
    tolerance: 0.05
    time_limit: 20.0
