# 10,000 agents: a 100 x 100 lattice, 1.5 m apart, scattered by a gust (0.1 m position
# noise, random headings) re-forms while it drifts at 0.3 m/s. Sensing is hierarchical
# (`bisection`): the corners 0 and 99 are the roots, the two far corners sense them, and
# every other agent senses the two ends of the interval it bisects, first along the left and
# right columns, then along each row (2 in-neighbours, a chain of 15 hops at most from the
# roots). That keeps sigma_3(L_s) at 0.0161, where a circulant [1, 100] ring gives 4.5e-5
# and swarm_100's pattern (left and lower neighbours) is below rounding. Even so the
# slowest mode decays at about sigma_3^2 / alpha = 8.2e-5 /s (rectform validate warns): what
# settles within the run is the noise's share in the faster modes, which is most of it.
# The maintained links span the lattice (R_m beyond its diagonal), so maintenance is idle.
# CI builds it and runs one simulated second (tests/sim/pipeline/test_swarm_10000.py); the scenario
# collection (pytest scenarios/) builds it and skips its full run, marked by this line:
# rectform: no-full-run-in-ci
name: swarm_10000
description: 10,000 boxes scattered around a 100 x 100 lattice re-form it while drifting; nobody touches.
seed: 10000
agents:
  generator: formation
  count: 10000
  size: [0.6, 0.3]
  heading: random
  scale: 1.0
  noise: 0.1
formation:
  grid: {cols: 100, spacing: [1.5, 1.5]}
sensing:
  bisection: {cols: 100}
gains:
  alpha: auto
  mu1: auto
  mu2: auto
  mu3: 5.0
  mu4: 1.0
  r_a: 0.1
  R_a: 0.3
  r_m: 220.0
  R_m: 250.0
  eps: 0.2
initial:
  v_tilde: [0.3, 0.0]
timing:
  duration: 8.0
  dt: 0.01
  substeps: 5
video:
  quality: 4
  camera: fit
# It claims only its settling: no pair comes near without avoidance and maintenance is idle,
# so a collision-free or connectivity claim would hold without the terms it certifies.
expect:
  settle_tolerance: 0.001
  settle_time_below: 6.0
