# CI tests (JUnit, the pytest plugin, the report): three boxes on a ring, one second.
name: tiny
seed: 3
agents:
  generator: ring
  count: 3
  radius: 2.0
  size: [0.5, 0.25]
  heading: random
formation:
  polygon: {radius: 1.0}
sensing:
  circulant: [1, 2]
gains:
  alpha: auto
  mu3: 5.0
  mu4: 1.0
  r_a: 0.1
  R_a: 0.6
  r_m: 6.5
  R_m: 8.0
  eps: 0.1
timing:
  duration: 1.0
  dt: 0.01
  substeps: 2
expect:
  collision_free: true
  formation_error_below: 10.0
