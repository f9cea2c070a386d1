# Leader-follower square (docs/paper.md §6 graph): agents 0 and 1 are the roots and lead.
description: Explicit agents, points, in-neighbour lists, weighted communication, leaders.
seed: 3
agents:
  - {pose: [0.0, 0.0, 0.0], size: [0.4, 0.2], name: lead_a, colour: "#ff0000"}
  - {pose: [2.0, 0.0, 0.0], size: [0.4, 0.2], name: lead_b, colour: [0, 255, 0]}
  - {pose: [2.0, 2.0, 0.5], size: [0.4, 0.2], velocity: [0.1, 0.0], mass: 2.0}
  - {pose: [0.0, 2.0, 1.0], size: [0.4, 0.2]}
formation:
  points: [[0, 0], [1, 0], [1, 1], [0, 1]]
sensing:
  in_neighbours: [[], [], [0, 1], [1, 2]]
communication:
  edges: [[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]]
  weights: [1.0, 2.0, 1.0, 0.5, 1.0]
leaders:
  - agent: 0
    trajectory: {kind: linear, velocity: [0.5, 0.0]}
  - agent: 1
    trajectory:
      kind: waypoints
      points: [[0.0, 2.0, 0.0], [10.0, 7.0, 0.0], [20.0, 7.0, 5.0]]
gains:
  mu3: 5.0
  mu4: 1.0
  r_a: 0.1
  R_a: 0.6
  r_m: 4.5
  R_m: 6.0
  leader_kp: 3.0
initial:
  v_tilde: [[0, 0], [0, 0], [0.1, 0.2], [0.3, 0.4]]
  p_tilde: [1.0, 1.0]
timing:
  duration: 20.0
  dt: 0.005
  substeps: 4
audit:
  clearance_radius: 2.0
video:
  size: [640, 368]
  camera: follow
