# theorem1_swap with every acceleration saturated at 0.3 m/s^2 (disturbances.actuation):
# the lowest of 0.2, 0.3, 0.5, 1.0 at which the swap still passes collision-free and forms
# (at 0.2 the agents never form). It settles later than the unsaturated 25 s.
name: swap_saturated
description: The swap with |u| saturated at 0.3 m/s^2, the least it still survives.
seed: 7
agents:
  generator: formation
  count: 6
  size: [0.6, 0.3]
  heading: [0.0, 0.5235987755982988, 1.0471975511965976, 1.5707963267948966, 2.0943951023931953, 2.617993877991494]
  scale: 2.5
  rotation: 0.3
  noise: 0.4
  swap: [[0, 1]]
formation:
  polygon: {radius: 1.0}
sensing:
  circulant: [1, 2]
gains:
  alpha: auto        # 1.5x the bound 0.8630
  mu1: auto          # 0.9 x pi / (2 (R_a^2 - r_a^2)) = 4.0392
  mu2: auto          # 0.999 x pi / (2 (R_m^2 - r_m^2)) = 0.099633
  mu3: 5.0
  mu4: 1.0
  r_a: 0.1
  R_a: 0.6
  r_m: 4.5
  R_m: 6.0
  eps: 0.2
initial:
  v_tilde: [0.2, 0.1]
disturbances:
  actuation: {max_accel: 0.3}
timing:
  duration: 30.0
  dt: 0.01
  substeps: 10
expect:
  collision_free: true
  connectivity_maintained: true
  formation_error_below: 0.05
