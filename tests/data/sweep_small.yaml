# Sweep tests: ten boxes on a ring, a short run; the randomize block gives each seed its draw.
name: sweep_small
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
audit:
  clearance_radius: 1.2  # 2 R_a: every run then has a measured clearance to aggregate
expect:
  collision_free: true
randomize:
  position: {dist: normal, sigma: 0.15, clip: [-0.4, 0.4]}
  velocity: {dist: uniform, low: -0.2, high: 0.2}
  heading: {dist: normal, sigma: 0.3}
