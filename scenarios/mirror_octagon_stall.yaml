# A formation the law cannot reach (docs/paper.md §3): eight boxes of different sizes start at
# the mirror image of a radius-2 octagon (reflected in the x-axis, placed to the centimetre).
# Leaderless, the final formation is w1 beta + w2 with w1 the projection of the initial state
# onto beta, and a mirror image projects to almost nothing: |w1| = 0.15, an octagon 0.3 m
# across, smaller than the boxes. Avoidance (eq. 5) keeps every pair apart, so the run stays
# collision-free, but it holds the agents at R_a and the formation error never comes down:
# the prediction flags it unreachable before the run, and the run stalls.
name: mirror_octagon_stall
description: Eight boxes of different sizes start at the mirror image of their octagon; the predicted formation is smaller than the boxes, so avoidance holds them at R_a and the formation is never reached.
seed: 3
agents:
  - {pose: [2.15, 0.0, 0.0], size: [0.9, 0.3]}
  - {pose: [1.52, -1.31, 0.4], size: [0.5, 0.5]}
  - {pose: [0.0, -1.85, 1.2], size: [0.7, 0.4]}
  - {pose: [-1.52, -1.31, 2.0], size: [1.0, 0.25]}
  - {pose: [-2.15, 0.0, 0.3], size: [0.4, 0.3]}
  - {pose: [-1.52, 1.31, 2.6], size: [0.8, 0.5]}
  - {pose: [0.0, 1.85, 1.0], size: [0.6, 0.2]}
  - {pose: [1.52, 1.31, 1.8], size: [0.45, 0.45]}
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
  R_m: 6.0
  eps: 0.2
timing:
  duration: 25.0
  dt: 0.01
  substeps: 10
expect:
  collision_free: true   # without avoidance the boxes collapse onto each other
  no_stall: false    # the stall detector must see it
