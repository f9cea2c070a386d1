# The video benchmark's run: 20 s, 10 agents. theorem1_swap's parameter set
# (docs/paper.md §7) with ten boxes reaching a decagon from a rotated, noisy start.
name: formation_10
description: Ten boxes reach a decagon in 20 s (the video benchmark's run).
seed: 3
agents:
  generator: formation
  count: 10
  size: [0.6, 0.3]
  scale: 1.4
  rotation: 0.4
  noise: 0.4
formation:
  polygon: {radius: 1.5}
sensing:
  circulant: [1, 2]
gains:
  alpha: auto
  mu1: auto
  mu2: auto
  mu3: 5.0
  mu4: 1.0
  r_a: 0.1
  R_a: 0.6
  r_m: 4.5
  R_m: 6.0
  eps: 0.2
initial:
  v_tilde: [0.2, 0.1]
timing:
  duration: 20.0
  dt: 0.01
  substeps: 10
expect:
  collision_free: true
  connectivity_maintained: true
