# yaml-language-server: $schema=../schemas/experiment.schema.json
# A general 3-PRRR on a curved task: a base that is not equilateral, rails that do not run along its
# sides (and extend on both sides of their origins: negative limits), a platform that is not equilateral
# (its centre of mass is off the reference point P), and an arc along which the platform turns by 35 deg.
# The load (46.46 N) acts against the local direction of travel, so it turns with the path. Units: SI
# (m, N, N·m); angles in degrees where the key says `_deg`. Run: prrr run experiments/general_machine.yaml
name: general_machine
description: >
  A 3-PRRR with base points, rail directions and a platform of its own, on an arc with changing
  orientation: the redundant rails chosen per point by the GA, checked in MuJoCo, rendered.
manipulator:
  base_points: [[0.0, 0.0], [0.56, 0.04], [0.22, 0.52]]        # m, O1 O2 O3: where rails 1..3 start
  platform_points: [[-0.07, -0.045], [0.085, -0.035], [-0.015, 0.075]]  # m, C1 C2 C3 about P at phi = 0
  proximal: [0.22, 0.2, 0.21]     # m, l1 per leg
  distal: [0.2, 0.22, 0.2]        # m, l2 per leg
  working_mode: "+++"
  rail_angles_deg: [75, 165, -60] # not along the base sides
  rail_limits: [[-0.05, 0.05], [-0.04, 0.06], [-0.06, 0.03]]  # m per leg: rails on both sides of O_i
trajectory:
  arc: {center: [0.27, 0.2], radius: 0.06, start_deg: -90, end_deg: 120}  # counter-clockwise, 0.22 m
  phi_deg: [-10, 25]              # deg at the start and the end, linear in arc length
  step: 0.002                     # m between points (111 points); step_deg (default 1) bounds the turn
load:
  force: 46.46                    # N
  direction: against_motion       # against the local direction of travel at each point
variants:
  - {name: 3-RRR, redundant_legs: []}
  - {name: 1-DOKR, redundant_legs: [1]}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 3-DOKR, redundant_legs: [1, 2, 3]}
mujoco: {static_check: true, replay: true}
video: {enabled: true, stride: 2}
