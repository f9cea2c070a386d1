# Where turning breaks the law (docs/robots.md, "What of Theorems 1 and 2 carries over"): three
# long differential-drive boxes (1 m x 0.2 m) lie side by side like the slats of a blind,
# 0.25 m apart, and their formation is the same column with the middle box shifted towards
# the top one, so every box has to move sideways. A double integrator slides sideways without
# turning; the same file with `dynamics: {model: double_integrator, max_speed: 0.6}` stays
# collision-free (least clearance 0.19 m here, and no contact on the perturbed starts of
# `rectform run --controls`: the turning_contact certificate, docs/ci.md). A unicycle has
# to turn first: agents 0 and 1 turn at about 3.4 rad/s in opposite senses, their ends
# sweep 0.51 m from their centres, and within a second agent 0's end strikes agent 1. The
# barrier terms push the projected points apart, which asks each box to turn further; none
# of them answers the turn itself (d sd / dt has omega terms no barrier term sees). The
# formation is still reached once the boxes have turned.
name: unicycle_blinds_contact
description: "Three long differential-drive boxes side by side must move sideways; turning to do so, their ends strike their neighbours, where double integrators slide apart untouched."
seed: 1
agents:
  - {pose: [0.0, -0.45, 0.0], size: [1.0, 0.2]}
  - {pose: [0.0, 0.0, 0.0], size: [1.0, 0.2]}
  - {pose: [0.0, 0.45, 0.0], size: [1.0, 0.2]}
formation:
  points: [[0.0, -1.0], [0.0, 0.4], [0.0, 1.0]]
sensing:
  circulant: [1, 2]
gains:
  alpha: auto
  mu1: auto
  mu2: auto
  mu3: 5.0
  mu4: 1.0
  r_a: 0.05
  R_a: 0.2
  r_m: 4.0
  R_m: 5.0
  eps: 0.2
dynamics: {model: unicycle, projection: 0.1, wheel_radius: 0.05, wheel_base: 0.3, max_wheel_speed: 12.0}
timing:
  duration: 15.0
  dt: 0.01
  substeps: 10
expect:
  contacts_at_least: 1         # the turn's contact; the double integrator has none
  formation_error_below: 0.1
