# yaml-language-server: $schema=../schemas/experiment.schema.json
# Beyond statics: MuJoCo inverse dynamics along the paper's line traversed in 2.3 s (0.1 m/s), with the
# links' masses and inertias (aluminium bars 20 mm x 10 mm, density 2700 kg/m^3; the default manipulator.inertia).
# How far are the torques including inertia from the static ones, and what does a per-point rail schedule
# (the GA's, whose rails jump) cost dynamically compared with a path-continuous one?
name: paper-dynamics
trajectory:
  timing: {duration: 2.3, profile: constant}   # s for the whole line, at equal time steps
variants:
  - {name: 3-RRR,  redundant_legs: []}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 2-DOKR path, redundant_legs: [1, 2], optimizer: {method: path}}
  - {name: 3-DOKR path, redundant_legs: [1, 2, 3], optimizer: {method: path}}
optimizer:
  path:
    max_rail_step: 0.001    # m per point
    resolution: 51
mujoco:
  static_check: false
  replay: false
  dynamics: true
