# yaml-language-server: $schema=../schemas/sweep.schema.json
name: sweep_duration
description: >
  The peak torque with inertia against the traversal time: the paper's line, load and machine moved in
  0.25 s to 2.3 s (trapezoidal, 20 m/s^2 ramps), the 3-RRR and the 2- and 3-DOKR as path-continuous and
  dynamic schedules. Coarser than paper_fast.yaml (47 points, 5 mm apart) so that it stays cheap.
trajectory:
  start: [0.25, 0.144]      # m
  end: [0.48, 0.144]        # m
  step: 0.005               # m (47 points)
  timing:
    duration: 0.25          # s; swept below
    profile: trapezoidal
    accel: 20.0             # m/s^2 on both ramps
variants:
  - {name: 3-RRR, redundant_legs: []}
  - {name: 2-DOKR path, redundant_legs: [1, 2], optimizer: {method: path}}
  - {name: 2-DOKR dynamic, redundant_legs: [1, 2], optimizer: {method: dynamic}}
  - {name: 3-DOKR path, redundant_legs: [1, 2, 3], optimizer: {method: path}}
  - {name: 3-DOKR dynamic, redundant_legs: [1, 2, 3], optimizer: {method: dynamic}}
optimizer:
  path:
    max_rail_step: 0.005    # m per point: the paper_fast schedule's 1 mm per 1 mm of path
mujoco:
  static_check: false
  replay: false
  dynamics: false           # the analytic efforts with inertia only; paper_fast.yaml has MuJoCo's verdict
video:
  enabled: false
sweep:
  mode: grid
  parameters:
    trajectory.timing.duration: [0.25, 0.5, 1.0, 2.3]   # s
