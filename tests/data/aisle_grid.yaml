# Twelve 1.2 x 0.6 m carts in a line in an aisle between two racks, into a 3 x 4 grid,
# leaderless: the initial state sets where the grid ends, rotated -55 degrees into rack_south
# (the pillar behind it is never reached).
name: aisle_grid
seed: 1
agents:
  - {pose: [-6.6, 0.0, 0.0], size: [1.2, 0.6], name: c1}
  - {pose: [-5.2, 0.0, 0.0], size: [1.2, 0.6], name: c2}
  - {pose: [-3.8, 0.0, 0.0], size: [1.2, 0.6], name: c3}
  - {pose: [-2.4, 0.0, 0.0], size: [1.2, 0.6], name: c4}
  - {pose: [-1.0, 0.0, 0.0], size: [1.2, 0.6], name: c5}
  - {pose: [0.4, 0.0, 0.0], size: [1.2, 0.6], name: c6}
  - {pose: [1.8, 0.0, 0.0], size: [1.2, 0.6], name: c7}
  - {pose: [3.2, 0.0, 0.0], size: [1.2, 0.6], name: c8}
  - {pose: [4.6, 0.0, 0.0], size: [1.2, 0.6], name: c9}
  - {pose: [6.0, 0.0, 0.0], size: [1.2, 0.6], name: c10}
  - {pose: [7.4, 0.0, 0.0], size: [1.2, 0.6], name: c11}
  - {pose: [8.8, 0.0, 0.0], size: [1.2, 0.6], name: c12}
formation:
  grid: {cols: 4, spacing: [1.8, 1.2]}
sensing:
  bisection: {cols: 4}
obstacles:
  - {centre: [0.0, 4.0], size: [24.0, 1.0], name: rack_north}
  - {centre: [0.0, -4.0], size: [24.0, 1.0], name: rack_south}
  - {centre: [-1.5, -5.0], size: [0.5, 0.5], name: pillar}
gains: {mu3: 5.0, mu4: 1.0, r_a: 0.1, R_a: 0.6, r_m: 12.0, R_m: 15.0}
timing: {duration: 20.0, dt: 0.01, substeps: 10}
expect: {collision_free: true}
