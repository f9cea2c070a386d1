# Sweep tests of what explains failures: agents 0 and 1 close head-on at 3 m/s, and the
# randomize block draws mu3 on both sides of the mu3 that closing speed needs (about 1.4,
# docs/paper.md §4), beside the positions. Four boxes, 1.5 s: under a second per run.
name: sweep_explain
seed: 21
agents:
  - {pose: [-1.5, 0.0, 0.0], velocity: [1.5, 0.0], size: [0.5, 0.25]}
  - {pose: [1.5, 0.0, 0.0], velocity: [-1.5, 0.0], size: [0.5, 0.25]}
  - {pose: [0.0, 1.8, 1.5708], size: [0.5, 0.25]}
  - {pose: [0.0, -1.8, 1.5708], size: [0.5, 0.25]}
formation:
  polygon: {radius: 1.5}
sensing:
  circulant: [1, 2]
gains:
  alpha: auto
  mu3: 3.0
  mu4: 1.0
  r_a: 0.1
  R_a: 0.6
  r_m: 6.5
  R_m: 8.0
  eps: 0.0
timing:
  duration: 1.5
  dt: 0.01
  substeps: 4
expect:
  collision_free: true
randomize:
  position: {dist: normal, sigma: 0.1, clip: [-0.25, 0.25]}
  gains:
    mu3: {dist: uniform, low: 0.2, high: 3.0}
