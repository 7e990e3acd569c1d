# yaml-language-server: $schema=../schemas/experiment.schema.json
# How fast can the paper's machine run its line, with the motors it has? The paper's machine, line and
# 46.46 N load, every variant timed from rest to rest as fast as its actuators allow (TOPP-RA on its
# rail schedule, efforts with inertia: manipulator.inertia's default aluminium bars and 0.2 kg carriages).
# The torque limit, 20 N·m per revolute motor, is one the 3-RRR cannot hold near its Type II singularity
# at x = 0.405 m (its static torques there grow without bound: 879 N·m at the nearest sample), while the
# 2- and 3-DOKR, whose rails keep away from it, need at most 10.5 and 17.2 N·m at rest. The 1-DOKR cannot
# either (as in the paper, one rail does not take it far enough from the singularity). Rail motors: 150 N,
# 1 m/s, 20 m/s².
name: paper-fastest
trajectory:
  start: [0.25, 0.144]      # m
  end: [0.48, 0.144]        # m
  step: 0.001               # m (231 points)
  timing:
    profile: time_optimal   # each variant's fastest motion under its constraints (no duration)
constraints:
  torque_max: 20.0          # N·m, each revolute motor, with inertia (required by time_optimal)
  rail_force_max: 150.0     # N, each rail motor, with inertia (required with rails)
  rail_speed_max: 1.0       # m/s
  rail_accel_max: 20.0      # m/s^2
variants:
  - {name: 3-RRR,  redundant_legs: []}
  - {name: 1-DOKR path, redundant_legs: [1], optimizer: {method: path}}
  - {name: 1-DOKR dynamic, redundant_legs: [1], optimizer: {method: dynamic}}
  - {name: 2-DOKR, redundant_legs: [1, 2]}    # the paper's per-point GA: its rails may jump
  - {name: 2-DOKR path, redundant_legs: [1, 2], optimizer: {method: path}}
  - {name: 2-DOKR dynamic, redundant_legs: [1, 2], optimizer: {method: dynamic}}
  - {name: 3-DOKR path, redundant_legs: [1, 2, 3], optimizer: {method: path}}
  - {name: 3-DOKR dynamic, redundant_legs: [1, 2, 3], optimizer: {method: dynamic}}
mujoco:
  static_check: false
  replay: false
  dynamics: true            # MuJoCo's inverse dynamics and forward replay of each fastest traversal
video:
  enabled: true             # each fastest traversal in real time (then held at rest)
