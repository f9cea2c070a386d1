# Dense random starts of elongated boxes (1.2 m x 0.25 m, aspect 4.8:1), aligned, dropped
# at random into a 2.2 m square and asked for two columns of thin boxes lying side by side
# (0.25 m apart). Not a shipped scenario: it claims nothing (no expect block);
# docs/comparison.md sweeps it (`rectform compare --runs 200`) under every contender: each
# seed is a different drop. Side by side the boxes fit, their enclosing discs (ORCA's
# model) do not.
name: elongated_boxes
description: 4 thin boxes dropped at random into a 2.2 m square form two columns side by side.
seed: 11
agents:
  generator: random
  count: 4
  size: [1.2, 0.25]
  heading: 0.0
  region: [0.0, 0.0, 2.2, 2.2]
  min_gap: 0.12
formation:
  grid: {cols: 2, spacing: [1.5, 0.5]}
sensing:
  circulant: [1, 2]
gains:
  alpha: auto
  mu1: auto
  mu2: auto
  mu3: 5.0
  mu4: 1.0
  r_a: 0.1
  R_a: 0.4
  r_m: 4.5
  R_m: 60.0
  eps: 0.2
timing:
  duration: 4.0
  dt: 0.02
  substeps: 2
