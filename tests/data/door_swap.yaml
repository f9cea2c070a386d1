# Four 1.2 x 0.6 m carts, two each side of a wall, swap sides through its 1.6 m door: the
# leaders west_a and east_b hold their places, the followers west_b and east_a cross in
# the door. The formation law alone drives them through it at up to 4.2 m/s, faster than
# mu3 = 5 can stop a head-on pair entering R_a (docs/paper.md §4).
name: door_swap
seed: 2
agents:
  - {pose: [-4.0, 1.0, 0.0], size: [1.2, 0.6], name: west_a}
  - {pose: [-4.0, -1.0, 0.0], size: [1.2, 0.6], name: west_b}
  - {pose: [4.0, 1.0, 0.0], size: [1.2, 0.6], name: east_a}
  - {pose: [4.0, -1.0, 0.0], size: [1.2, 0.6], name: east_b}
formation:
  points: [[-4.0, 1.0], [4.0, 1.0], [-4.0, -1.0], [4.0, -1.0]]
sensing:
  in_neighbours: [[], [0, 3], [0, 3], []]
leaders:
  - agent: 0
    trajectory: {kind: waypoints, points: [[0.0, -4.0, 1.0]]}
  - agent: 3
    trajectory: {kind: waypoints, points: [[0.0, 4.0, -1.0]]}
gains: {alpha: auto, mu1: auto, mu2: auto, mu3: 5.0, mu4: 1.0,
        r_a: 0.1, R_a: 0.6, r_m: 18.0, R_m: 22.0, eps: 0.2}
obstacles:
  - {centre: [0.0, 5.8], size: [0.3, 10.0], name: wall_north}
  - {centre: [0.0, -5.8], size: [0.3, 10.0], name: wall_south}
timing: {duration: 20.0, dt: 0.01, substeps: 10}
expect: {collision_free: true}
