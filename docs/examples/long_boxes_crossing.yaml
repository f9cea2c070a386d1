# Long thin boxes crossing, as a new user would write it: six 2 m x 0.15 m boxes on a ring,
# two pairs start where the opposite box must end, so four boxes cross the centre. Not a shipped
# scenario: it claims nothing (no expect block); docs/comparison.md ("Why a contender
# collides") runs it under paper, cbf, cbf centralized (the controller block below) and
# nominal.
name: long_boxes_crossing
description: Six long thin boxes on a ring; two opposite pairs swap sides through its centre.
seed: 5
agents:
  generator: formation
  count: 6
  size: [2.0, 0.15]
  heading: random
  scale: 3.0
  swap: [[0, 3], [1, 4]]
formation:
  polygon: {radius: 1.0}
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
  R_m: 12.0
  eps: 0.2
controller:
  kind: cbf
  options: {mode: centralized}
timing:
  duration: 20.0
  dt: 0.01
  substeps: 10
