# Six 1.2 x 0.6 m carts in a leader-follower convoy, two abreast, turning 45 degrees: the
# leaders drive 8 m east, then 8 m north-east, and stop at t = 16 s. It starts in formation,
# so the formation error at t = 0 says nothing about the run: the leaders' turn raises it.
name: convoy_turn
seed: 1
agents:
  - {pose: [0.0, 0.0, 0.0], size: [1.2, 0.6], name: lead}
  - {pose: [0.0, 2.0, 0.0], size: [1.2, 0.6], name: lead_side}
  - {pose: [-2.5, 0.0, 0.0], size: [1.2, 0.6], name: cart_1}
  - {pose: [-2.5, 2.0, 0.0], size: [1.2, 0.6], name: cart_2}
  - {pose: [-5.0, 0.0, 0.0], size: [1.2, 0.6], name: cart_3}
  - {pose: [-5.0, 2.0, 0.0], size: [1.2, 0.6], name: cart_4}
formation:
  points: [[0, 0], [0, 2], [-2.5, 0], [-2.5, 2], [-5, 0], [-5, 2]]
sensing:
  in_neighbours: [[], [], [0, 1], [0, 1], [2, 3], [2, 3]]
leaders:
  - agent: 0
    trajectory: {kind: waypoints, points: [[0, 0, 0], [8, 8, 0], [16, 13.657, 5.657]]}
  - agent: 1
    trajectory: {kind: waypoints, points: [[0, 0, 2], [8, 8, 2], [16, 12.243, 7.071]]}
gains: {mu3: 5.0, mu4: 1.0, r_a: 0.1, R_a: 0.6, r_m: 8.0, R_m: 10.0}
timing: {duration: 40.0, dt: 0.01, substeps: 10}
expect: {collision_free: true, formation_error_below: 0.05}
