# Sweep tests: the randomize block makes the boxes 4-5 times longer, so every draw overlaps.
name: sweep_overlap
seed: 5
agents:
  generator: ring
  count: 10
  radius: 3.0
  size: [0.5, 0.25]
  heading: random
formation:
  polygon: {radius: 1.5}
sensing:
  circulant: [1, 2, 3]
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
  duration: 2.0
  dt: 0.01
  substeps: 4
expect:
  collision_free: true
randomize:
  size: {dist: uniform, low: 4.0, high: 5.0}
  max_attempts: 5
