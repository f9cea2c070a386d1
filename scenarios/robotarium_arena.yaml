# The Robotarium's arena (3.2 x 2 m) with ten differential-drive boxes of the GRITSbot's
# size, wheels and limits (dynamics preset gritsbot, docs/robots.md): from a scattered start
# (random headings, neighbours 0 and 1 swapped, so they must turn to pass each other) they
# form a ring of eq. (3-5) through their projected points. Every centre stays within the
# arena (|x| < 1.6 m, |y| < 1 m). The loop's slowest mode is slow at
# this size (the pre-run warning), hence the minute of simulated time.
name: robotarium_arena
description: Ten GRITSbots scattered over the Robotarium's 3.2 x 2 m arena form a ring; two neighbours start swapped.
seed: 5
agents:
  generator: formation
  count: 10
  size: [0.11, 0.1]
  mass: 0.25
  heading: random
  scale: 1.2
  noise: 0.05
  swap: [[0, 1]]
formation:
  polygon: {radius: 0.7}
sensing:
  circulant: [1, 2, 3, 4, 5]
dynamics: {model: unicycle, preset: gritsbot}
gains:
  alpha: auto
  mu1: auto
  mu2: auto
  mu3: 5.0
  mu4: 1.0
  r_a: 0.03
  R_a: 0.15
  r_m: 4.0
  R_m: 5.0
  eps: 0.2
timing:
  duration: 60.0
  dt: 0.01
  substeps: 10
expect:
  collision_free: true   # without avoidance agents 0 and 1 collide (rectform run --controls)
  formation_error_below: 0.1
video:
  fps: 20
  size: [1280, 544]
  quality: 4
