# A machine and a task of your own: base points, rail directions and limits, a platform that is not
# equilateral, a path through three waypoints along which the platform turns, a fixed load.
name: my_machine
manipulator:
  base_points: [[0.0, 0.0], [0.56, 0.04], [0.22, 0.52]]        # m, O1 O2 O3: where the rails start
  platform_points: [[-0.07, -0.045], [0.085, -0.035], [-0.015, 0.075]]  # m, C1 C2 C3 about P at phi = 0
  proximal: [0.22, 0.2, 0.21]        # m, l1 per leg
  distal: [0.2, 0.22, 0.2]           # m, l2 per leg
  rail_angles_deg: [75, 165, -60]    # deg, the rails' directions (default: along the base sides)
  rail_limits: [[-0.05, 0.05], [-0.04, 0.06], [-0.06, 0.03]]  # m per leg, on both sides of O_i
trajectory:
  waypoints: [[0.24, 0.17, -10], [0.30, 0.18, 0], [0.29, 0.24, 20]]  # x [m], y [m], phi [deg]
  step: 0.005                        # m between points at most; step_deg (default 1) bounds the turn
load:
  force: 30.0                        # N
  direction: [0.0, -1.0]             # a fixed direction (default: against the motion)
  moment: 0.5                        # N·m, counter-clockwise
variants:
  - {name: 3-RRR, redundant_legs: []}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 2-DOKR path, redundant_legs: [1, 2], optimizer: {method: path}}
optimizer:
  ga: {population: 40, generations: 40}
mujoco: {static_check: true, replay: false}
video: {enabled: false}
