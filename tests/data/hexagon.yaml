# docs/paper.md §7: six boxes, unit hexagon, N_i+ = {i+1, i+2 mod 6}; agents 0 and 1 swapped.
name: hexagon_swap
description: Six agents reach a hexagon; agents 0 and 1 start swapped.
seed: 7
agents:
  generator: formation
  count: 6
  size: [0.6, 0.3]
  heading: [0.0, 0.5235987755982988, 1.0471975511965976, 1.5707963267948966, 2.0943951023931953, 2.617993877991494]
  scale: 2.5
  rotation: 0.3
  offset: [1.0, -2.0]
  swap: [[0, 1]]
formation:
  polygon: {radius: 1.0}
sensing:
  circulant: [1, 2]
gains:
  alpha: auto
  mu1: 4.0392
  mu2: 0.099633
  mu3: 5.0
  mu4: 1.0
  r_a: 0.1
  R_a: 0.6
  r_m: 4.5
  R_m: 6.0
  eps: 0.2
initial:
  v_tilde: [0.2, 0.1]
obstacles:
  - {centre: [20.0, 0.0], size: [1.0, 4.0], name: wall}
timing:
  duration: 60.0
  dt: 0.01
expect:
  collision_free: true
  formation_error_below: 0.05
