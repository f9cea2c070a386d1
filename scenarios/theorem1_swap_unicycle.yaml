# Theorem 1 (eq. 3-5) on differential-drive boxes (docs/robots.md): theorem1_swap's six boxes,
# agents 0 and 1 swapped, now unicycles driven through the point 0.1 m ahead of their centres.
# The hexagon is 1.5 m (not 1 m) so that two neighbours stay outside R_a whatever headings
# the turning leaves them, and the start 1.7 x its size keeps every sensing link within r_m.
name: theorem1_swap_unicycle
description: Six differential-drive boxes reach a hexagon; agents 0 and 1 start swapped and must turn to pass each other.
seed: 7
agents:
  generator: formation
  count: 6
  size: [0.6, 0.3]
  heading: [0.0, 0.5235987755982988, 1.0471975511965976, 1.5707963267948966, 2.0943951023931953, 2.617993877991494]
  scale: 1.7
  rotation: 0.3
  noise: 0.4
  swap: [[0, 1]]
formation:
  polygon: {radius: 1.5}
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
dynamics: {model: unicycle, projection: 0.1, wheel_radius: 0.05, wheel_base: 0.3, max_wheel_speed: 12.0}
timing:
  duration: 20.0
  dt: 0.01
  substeps: 10
expect:
  collision_free: true   # without avoidance agents 0 and 1 collide (rectform run --controls)
  formation_error_below: 0.1   # at the centres, which sit 0.1 m off the projected points
