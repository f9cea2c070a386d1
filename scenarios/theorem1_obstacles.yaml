# Theorem 1 with rectangular obstacles (eq. 5, agent-obstacle terms): the hexagon drifts at
# v~ = (0.4, 0) m/s through a gate, then into two diamond pillars that stand in the lanes of
# its boxes (y = 0.75 and y = -1.5). Without the agent-obstacle terms (gains.obstacle_avoidance:
# false) a box runs into a pillar; with them every box is pushed round it, the hexagon is
# deformed while it passes (a stall: boxes held at the pillars, the error not converging) and
# forms again behind them (docs/paper.md §7: the law promises neither passing an obstacle
# across the path nor recovering the formation; here the run shows both).
name: theorem1_obstacles
description: A hexagon drifts through a gate into two pillars standing in its boxes' lanes; the agent-obstacle terms push every box round them and the hexagon forms again behind them.
seed: 11
agents:
  generator: formation
  count: 6
  size: [0.6, 0.3]
  heading: 0.0
  scale: 1.5
  rotation: 0.5235987755982988
  noise: 0.05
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
initial:
  v_tilde: [0.4, 0.0]
obstacles:
  - {centre: [7.0, 3.4], size: [1.0, 2.6], name: gate_top}
  - {centre: [7.0, -3.4], size: [1.0, 2.6], name: gate_bottom}
  - {centre: [10.0, 0.75], heading: 0.7853981633974483, size: [0.5, 0.5], name: pillar}
  - {centre: [14.0, -1.5], heading: 0.7853981633974483, size: [0.5, 0.5], name: post}
timing:
  duration: 60.0
  dt: 0.01
  substeps: 10
video:
  quality: 4
expect:
  collision_free: true
