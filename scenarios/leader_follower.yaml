# Leader-follower mode (beyond the paper, docs/paper.md §3): agents 0 and 1 track prescribed paths
# (the same S-curve, offset by beta_1 - beta_0), which fixes the formation's scale, rotation
# and path. Followers use only their own rows of L_s and converge to -L_ff^-1 L_fl p_l.
# The followers start in each other's places (a2 and a4 swapped, a3 and a5 swapped),
# so their paths cross: without avoidance they collide within 7 s.
name: leader_follower
description: Two leaders drive a hexagon of 1.5 m radius along an S-curve (stopping at each waypoint, holding from t = 36 s); four followers, starting crossed, pass each other and keep formation.
seed: 5
agents:
  - {pose: [1.5, 0.0, 0.0], size: [0.6, 0.3], name: leader_a}
  - {pose: [0.75, 1.299038, 0.0], size: [0.6, 0.3], name: leader_b}
  - {pose: [-0.2, -2.0, 1.5], size: [0.6, 0.3]}
  - {pose: [1.9, -1.8, 2.0], size: [0.6, 0.3]}
  - {pose: [-1.2, 2.2, 0.5], size: [0.6, 0.3]}
  - {pose: [-2.4, -0.4, 1.0], size: [0.6, 0.3]}
formation:
  polygon: {radius: 1.0}
sensing:
  # Each follower senses both leaders. With circulant {1, 2} the slowest follower mode has a
  # time constant of about 180 s; this graph with alpha = 0.5 gives about 6 s.
  in_neighbours: [[], [], [0, 1], [0, 1], [0, 1], [0, 1]]
leaders:
  - agent: 0
    trajectory:
      kind: waypoints
      points: [[0.0, 1.5, 0.0], [12.0, 6.5, 3.0], [24.0, 11.5, 0.0], [36.0, 16.5, 3.0]]
  - agent: 1
    trajectory:
      kind: waypoints
      points: [[0.0, 0.75, 1.299038], [12.0, 5.75, 4.299038], [24.0, 10.75, 1.299038], [36.0, 15.75, 4.299038]]
gains:
  alpha: 0.5          # bound 0.12 (of L_ff); faster here than 1.5x the bound (12.5 s)
  mu1: auto
  mu2: auto
  mu3: 5.0
  mu4: 1.0
  r_a: 0.1
  R_a: 0.6
  r_m: 4.5
  R_m: 6.0
  eps: 0.2
  leader_kp: 4.0
  leader_kd: 4.0
timing:
  duration: 60.0
  dt: 0.01
  substeps: 10
expect:
  collision_free: true
  formation_error_below: 0.02
