# theorem1_swap with every message 0.1 s old and one in five lost (disturbances.comms): a
# receiver keeps the newest message it got. 0.1 s is within half the predicted latency
# margin (rectform validate --margins).
name: swap_message_loss
description: The swap with messages 0.1 s late and 20 % of them lost.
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
  comms: {latency: 0.1, loss: 0.2}
timing:
  duration: 30.0
  dt: 0.01
  substeps: 10
expect:
  collision_free: true
  connectivity_maintained: true
  formation_error_below: 0.02
