# yaml-language-server: $schema=../schemas/experiment.schema.json
# The paper's machine, line and 46.46 N load, traversed in 0.25 s instead of the quasi-static limit:
# a trapezoidal profile (ramps at 20 m/s^2 up to 1.21 m/s, then down to rest). Every variant's efforts now
# include the inertia of carriages, links and platform (aluminium bars 20 mm x 10 mm, a 10 mm plate,
# 0.2 kg carriages: manipulator.inertia's defaults). Which rail schedule needs the least torque when the
# machine moves: the paper's per-point GA (its rails jump), the path-continuous DP, or the dynamic method
# (rails smooth in time, chosen on the efforts with inertia)? And what does the 3-RRR need?
name: paper-fast
trajectory:
  start: [0.25, 0.144]      # m
  end: [0.48, 0.144]        # m
  step: 0.001               # m (231 points)
  timing:
    duration: 0.25          # s for the whole line
    profile: trapezoidal    # constant | trapezoidal | minimum_jerk
    accel: 20.0             # m/s^2 on both ramps
variants:
  - {name: 3-RRR,  redundant_legs: []}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 2-DOKR path, redundant_legs: [1, 2], optimizer: {method: path}}
  - {name: 2-DOKR dynamic, redundant_legs: [1, 2], optimizer: {method: dynamic}}
  - {name: 3-DOKR, redundant_legs: [1, 2, 3]}
  - {name: 3-DOKR path, redundant_legs: [1, 2, 3], optimizer: {method: path}}
  - {name: 3-DOKR dynamic, redundant_legs: [1, 2, 3], optimizer: {method: dynamic}}
mujoco:
  static_check: false
  replay: false
  dynamics: true            # MuJoCo's inverse dynamics at the exact states, against the analytic efforts
video:
  enabled: false
