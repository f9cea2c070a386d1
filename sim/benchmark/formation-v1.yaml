# The formation-v1 suite (docs/benchmark.md): everything its episodes are generated from.
# Its SHA-256 is taken over the canonical JSON of this mapping (sim.benchmark.suite), so
# any change of a value, a family, a tier or a robot changes the hash: such a change makes
# formation-v2, never a silent edit of v1.
suite: formation-v1
version: 1
generator: 1                  # the version of the generators' code (sim/benchmark/families.py)
salt: formation-v1-test-seeds-2026
seeds:
  dev: [0, 1, 2]              # published: tune on these
  test: 5                     # derived from the manifest hash and the salt
max_redraws: 20               # a draw that fails validation is drawn again, this many times
reference_fraction: 0.75      # the reference run must settle within this fraction of the time limit
timing: {dt: 0.05, substeps: 5}
gains: {alpha: 2.0, mu1: auto, mu2: auto, mu3: 5.0, mu4: 1.0,
        r_a: 0.1, R_a: 0.4, r_m: 4.5, R_m: 6.0, eps: 0.2}
robots:
  double_integrator: {model: double_integrator, max_speed: 1.0}
  unicycle: {model: unicycle, projection: 0.1, wheel_radius: 0.05, wheel_base: 0.3,
             max_wheel_speed: 20.0}
tiers:
  ideal: {}
  realistic:
    sensing: {noise: 0.02, latency: 0.033}
    actuation: {max_accel: 2.0, latency: 0.033}
    comms: {latency: [0.033, 0.1], loss: 0.05}
  harsh:
    sensing: {noise: 0.05, latency: 0.066, dropout: 0.05}
    actuation: {max_accel: 1.0, noise: 0.1, gain_noise: 0.1, latency: 0.066}
    comms: {latency: [0.066, 0.2], loss: 0.2}
    environment: {wind: [0.1, 0.05], gust: {std: 0.05, tau: 2.0}}
    fault: {kind: halt, at: 0.3}   # one drawn agent halts at this fraction of the time limit
families:
  swap:                       # antipodal pairs of a polygon swapped: head-on encounters
    agents: 6
    size: [0.6, 0.3]
    radius: 1.5               # the polygon of the formation (m)
    scale: [1.2, 1.5]         # the start's polygon, relative to the formation's
    noise: 0.1                # per-axis start noise (m)
    swaps: [1, 2]             # disjoint pairs of neighbours swapped
    sensing: {circulant: [1, 2]}
    tolerance: 0.05
    time_limit: 20.0
  crossing:                   # a column heading +x and a row heading +y interleave at right angles
    group: 3                  # boxes per group
    size: [0.8, 0.12]         # thin boxes, long along their lane
    distance: [2.8, 3.2]      # from the crossing to each group's start and goal (m)
    spacing: 0.9              # between lanes (m)
    noise: 0.05
    heading_noise: 0.1
    sensing: {circulant: [1, 2]}
    tolerance: 0.05
    time_limit: 20.0
  dense:                      # random starts packed over a disc the size of the formation
    agents: 8
    size: [0.5, 0.25]
    radius: 2.2
    disc: 1.0                 # the disc's radius, in formation radii
    min_gap: 0.9              # least distance of two start centres (m)
    sensing: {circulant: [1, 3]}
    gains: {alpha: 2.5}       # this graph's fastest settling (docs/benchmark.md)
    tolerance: 0.05
    time_limit: 20.0
  corridor:                   # a drifting polygon through a gap narrower than its width
    agents: 6
    size: [0.5, 0.25]
    radius: 1.2
    gap: [1.4, 1.8]           # the gap between the walls (m); the polygon is about 3 m wide
    wall: [0.4, 4.0]          # each wall's size along x and y (m)
    speed: 0.6                # the drift (m/s)
    approach: 3.0             # the start's centre before the walls (m)
    behind: 3.0               # judged once the centre is this far past the walls (m)
    swaps: [1, 1]
    noise: 0.15
    sensing: {circulant: [1, 2]}
    tolerance: 0.05
    time_limit: 20.0
  obstacles:                  # a drifting polygon through a field of rectangles
    agents: 6
    size: [0.5, 0.25]
    radius: 1.2
    speed: 0.5
    approach: 3.0
    field: [[0.0, 5.0], [-2.5, 2.5]]   # where the obstacles' centres are drawn (m)
    count: [4, 6]
    obstacle_size: [0.3, 0.8]
    clear: 1.0                # no obstacle within this of a start (m)
    swaps: [1, 1]
    noise: 0.2
    sensing: {circulant: [1, 2]}
    tolerance: 0.05
    time_limit: 20.0
  mixed:                      # a swap start of boxes of several sizes and aspect ratios
    agents: 6
    size: [0.6, 0.3]
    length: [0.3, 0.9]
    aspect: [1.0, 4.0]
    radius: 1.5
    scale: [1.2, 1.5]
    noise: 0.1
    swaps: [1, 2]
    sensing: {circulant: [1, 2]}
    tolerance: 0.05
    time_limit: 20.0
  leader:                     # two leaders carry the polygon along a bent path
    agents: 6
    size: [0.6, 0.3]
    radius: 2.0
    speed: 0.3
    legs: 2
    moving: 0.3               # the leaders move for this share of the time limit, then hold
    turn: 0.6                 # largest turn between legs (rad)
    scale: [1.0, 1.2]
    noise: 0.3
    swaps: [1, 2]
    gains: {alpha: 0.5}
    tolerance: 0.08           # the unicycles' centres sit 0.1 m off the points they steer
    time_limit: 24.0
  stretch:                    # links start near R_m and the boxes spread: maintenance matters
    agents: 6
    size: [0.6, 0.3]
    radius: 1.0
    link: [5.3, 5.7]          # the longest links' start length (m; R_m = 6 m)
    spread: [0.4, 0.6]        # outward start speed (m/s)
    swaps: [1, 1]
    noise: 0.1
    sensing: {circulant: [1, 2]}
    tolerance: 0.05
    time_limit: 20.0
  swarm:                      # 100 boxes, a noisy grid with swapped neighbours
    rows: 10
    cols: 10
    size: [0.6, 0.3]
    spacing: 1.2
    noise: 0.12
    swap_share: 1.0           # of the horizontal neighbour pairs eligible for a swap
    gains: {r_m: 30.0, R_m: 40.0}   # the hierarchical graph's links span the grid
    tolerance: 0.03           # relative to a formation far larger than the boxes
    time_limit: 20.0
  swarm_1000:                 # the same at 1,000 boxes: one seed, ideal, double integrator
    rows: 25
    cols: 40
    size: [0.6, 0.3]
    spacing: 1.2
    noise: 0.06               # a thousand neighbours: less noise, or some always start too close
    swap_share: 0.5
    gains: {r_m: 70.0, R_m: 80.0}
    tolerance: 0.005          # the same swaps in a grid ten times as large
    time_limit: 20.0
    tiers: [ideal]
    robots: [double_integrator]
    seeds: 1
    quick: false
