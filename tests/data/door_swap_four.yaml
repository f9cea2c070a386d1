# Four 1.2 x 0.6 m carts swap sides through the 1.6 m door of a wall.
name: door_swap_four
seed: 2
agents:
  - {pose: [-4.0, 1.0, 0.0], size: [1.2, 0.6], name: west_a}
  - {pose: [-4.0, -1.0, 0.0], size: [1.2, 0.6], name: west_b}
  - {pose: [4.0, 1.0, 0.0], size: [1.2, 0.6], name: east_a}
  - {pose: [4.0, -1.0, 0.0], size: [1.2, 0.6], name: east_b}
formation:
  points: [[4.0, 1.0], [4.0, -1.0], [-4.0, 1.0], [-4.0, -1.0]]
sensing:
  in_neighbours: [[], [0, 3], [0, 3], []]
leaders:
  - agent: 0
    trajectory: {kind: waypoints, points: [[0.0, -4.0, 1.0], [3.0, 4.0, 1.0]]}
  - agent: 3
    trajectory: {kind: waypoints, points: [[0.0, 4.0, -1.0], [3.0, -4.0, -1.0]]}
gains: {mu3: 5.0, mu4: 1.0, r_a: 0.1, R_a: 0.6, r_m: 18.0, R_m: 22.0}
obstacles:
  - {centre: [0.0, 5.8], size: [0.3, 10.0], name: wall_north}
  - {centre: [0.0, -5.8], size: [0.3, 10.0], name: wall_south}
timing: {duration: 20.0, dt: 0.01, substeps: 10}
expect: {collision_free: true}
