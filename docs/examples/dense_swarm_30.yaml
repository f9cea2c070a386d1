# A dense random swarm, as a new user would write one: 30 boxes dropped at random
# (headings too) into a 4.5 m x 4.5 m square, asked for a 6 x 5 grid. Not a shipped scenario: it
# claims nothing (no expect block); docs/comparison.md ("Why a contender collides") runs it
# under paper, cbf, cbf centralized (the controller block below) and nominal.
name: dense_swarm_30
description: 30 boxes dropped at random into a 4.5 m square form a 6 x 5 grid.
seed: 3
agents:
  generator: random
  count: 30
  size: [0.6, 0.3]
  heading: random
  region: [0.0, 0.0, 4.5, 4.5]
  min_gap: 0.12
formation:
  grid: {cols: 6, spacing: [1.0, 1.0]}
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
controller:
  kind: cbf
  options: {mode: centralized}
timing:
  duration: 20.0
  dt: 0.01
  substeps: 10
