# A ring of eight boxes with every randomize entry: each seed gives its own draw.
name: ring_randomized
seed: 11
agents:
  generator: ring
  count: 8
  radius: 3.0
  centre: [1.0, 1.0]
  size: [0.5, 0.25]
  heading: random
  noise: 0.05
formation:
  polygon: {radius: 1.0}
sensing:
  circulant: [1, 2, 3]
gains:
  alpha: 2.0
  mu3: 5.0
  mu4: 1.0
  r_a: 0.1
  R_a: 0.6
  r_m: 6.5
  R_m: 8.0
  eps: 0.1
timing:
  duration: 10.0
randomize:
  position: {dist: normal, sigma: 0.1, clip: [-0.3, 0.3]}
  velocity: {dist: uniform, low: -0.1, high: 0.1}
  heading: {dist: normal, sigma: 0.2}
  size: {dist: uniform, low: 0.9, high: 1.1}
  gains:
    mu3: {dist: uniform, low: 4.0, high: 6.0}
    alpha: {dist: uniform, low: 1.5, high: 2.5}
