# 100 agents (runs in CI): a 10 x 10 grid formation, spacing 1.2 m, drifting at 0.3 m/s.
# 15 pairs of row neighbours start swapped, so each must pass the other: without avoidance
# they collide (hundreds of contacts); random headings and 0.12 m position noise bring many
# more neighbours inside R_a, so the avoidance term works on dozens of pairs at once. Each agent senses its left and
# lower neighbours (agents 0 and 1 are the roots). This graph is 2-rooted but its smallest
# nonzero singular value is 1.5e-3, so the formation law recovers the grid only on a time
# scale of days (docs/paper.md §3: rate ~ sigma^2 / alpha): the scenario checks safety at scale.
name: swarm_100
description: 100 boxes with random headings in a noisy 10 x 10 grid drift together while 15 swapped pairs pass each other; nobody touches.
seed: 100
agents:
  generator: formation
  count: 100
  size: [0.6, 0.3]
  heading: random
  scale: 1.0
  noise: 0.12
  swap: [[2, 3], [6, 7], [14, 15], [22, 23], [26, 27], [34, 35], [42, 43], [46, 47], [54, 55], [62, 63], [66, 67], [74, 75], [82, 83], [86, 87], [94, 95]]
formation:
  grid: {cols: 10, spacing: [1.2, 1.2]}
sensing:
  in_neighbours:
    - []
    - []
    - [1, 0]
    - [2, 1]
    - [3, 2]
    - [4, 3]
    - [5, 4]
    - [6, 5]
    - [7, 6]
    - [8, 7]
    - [0, 1]
    - [10, 1]
    - [11, 2]
    - [12, 3]
    - [13, 4]
    - [14, 5]
    - [15, 6]
    - [16, 7]
    - [17, 8]
    - [18, 9]
    - [10, 11]
    - [20, 11]
    - [21, 12]
    - [22, 13]
    - [23, 14]
    - [24, 15]
    - [25, 16]
    - [26, 17]
    - [27, 18]
    - [28, 19]
    - [20, 21]
    - [30, 21]
    - [31, 22]
    - [32, 23]
    - [33, 24]
    - [34, 25]
    - [35, 26]
    - [36, 27]
    - [37, 28]
    - [38, 29]
    - [30, 31]
    - [40, 31]
    - [41, 32]
    - [42, 33]
    - [43, 34]
    - [44, 35]
    - [45, 36]
    - [46, 37]
    - [47, 38]
    - [48, 39]
    - [40, 41]
    - [50, 41]
    - [51, 42]
    - [52, 43]
    - [53, 44]
    - [54, 45]
    - [55, 46]
    - [56, 47]
    - [57, 48]
    - [58, 49]
    - [50, 51]
    - [60, 51]
    - [61, 52]
    - [62, 53]
    - [63, 54]
    - [64, 55]
    - [65, 56]
    - [66, 57]
    - [67, 58]
    - [68, 59]
    - [60, 61]
    - [70, 61]
    - [71, 62]
    - [72, 63]
    - [73, 64]
    - [74, 65]
    - [75, 66]
    - [76, 67]
    - [77, 68]
    - [78, 69]
    - [70, 71]
    - [80, 71]
    - [81, 72]
    - [82, 73]
    - [83, 74]
    - [84, 75]
    - [85, 76]
    - [86, 77]
    - [87, 78]
    - [88, 79]
    - [80, 81]
    - [90, 81]
    - [91, 82]
    - [92, 83]
    - [93, 84]
    - [94, 85]
    - [95, 86]
    - [96, 87]
    - [97, 88]
    - [98, 89]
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
initial:
  v_tilde: [0.3, 0.0]
timing:
  duration: 20.0
  dt: 0.01
  substeps: 5
video:
  quality: 5
  camera: follow
expect:
  collision_free: true

