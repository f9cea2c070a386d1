# The swap's law (theorem1_swap: the same hexagon, so the same weights, and alpha auto = 1.5x
# the bound) at a scale where no two boxes meet, under the formation law alone: the linear
# loop whose latency margin and compass-bias limit docs/robustness.md predicts and measures
# (python -m tools.robustness_measured). Here the messages are 0.2 s old.
name: latency_margin
description: The swap's law, boxes far apart, no safety term, messages 0.2 s old.
seed: 7
agents:
  generator: formation
  count: 6
  size: [0.6, 0.3]
  scale: 10.0
  rotation: 0.3
  noise: 2.0
formation:
  polygon: {radius: 1.0}
sensing:
  circulant: [1, 2]
controller:
  kind: nominal
gains:
  alpha: auto
  r_a: 0.1
  R_a: 0.6
  r_m: 4.5
  R_m: 60.0
  mu3: 5.0
  mu4: 1.0
disturbances:
  comms: {latency: 0.2}
timing:
  duration: 60.0
  dt: 0.01
  substeps: 10
expect:
  collision_free: true
  formation_error_below: 0.01
