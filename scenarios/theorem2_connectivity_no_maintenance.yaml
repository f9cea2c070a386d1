# Theorem 2 (eq. 4, 6, 7): formation + avoidance + communication maintenance. The hexagon
# starts stretched (3.2 x beta) and spreading outward at 0.6 m/s: the links between
# second neighbours start inside the maintenance band (r_m < d < R_m) heading for R_m.
name: theorem2_connectivity_no_maintenance
description: "Negative control: theorem2_connectivity with the maintenance term off; links must be lost."
seed: 3
agents:
  - {pose: [3.2000, 0.0000, 0.000000], velocity: [0.6000, 0.0000], size: [0.6, 0.3]}
  - {pose: [1.6000, 2.7713, 0.523599], velocity: [0.3000, 0.5196], size: [0.6, 0.3]}
  - {pose: [-1.6000, 2.7713, 1.047198], velocity: [-0.3000, 0.5196], size: [0.6, 0.3]}
  - {pose: [-3.2000, 0.0000, 1.570796], velocity: [-0.6000, 0.0000], size: [0.6, 0.3]}
  - {pose: [-1.6000, -2.7713, 2.094395], velocity: [-0.3000, -0.5196], size: [0.6, 0.3]}
  - {pose: [1.6000, -2.7713, 2.617994], velocity: [0.3000, -0.5196], size: [0.6, 0.3]}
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
  maintenance: false
timing:
  duration: 30.0
  dt: 0.01
  substeps: 10

expect:
  links_lost_at_least: 1
