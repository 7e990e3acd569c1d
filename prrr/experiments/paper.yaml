# yaml-language-server: $schema=../schemas/experiment.schema.json
# The paper's study (Section 5): a 3-RRR and its 1-, 2- and 3-DOKR 3-PRRR redundant versions follow a
# straight line under a constant 46.46 N load; the redundant rails are chosen per point by the paper's
# binary-coded GA, and, beyond the paper, by the path-continuous optimiser (a schedule a rail can follow).
# Every key but `name` has this value as its default, and `variants` defaults to the paper's four (the
# first four below; the three path-continuous ones are this file's). Units: SI (m, N, N·m); angles in
# degrees where the key says `_deg`.
name: paper
description: >
  Reproduction of "Optimized Configurations of Kinematically Redundant Planar Parallel Manipulator
  following a Desired Trajectory" (Section 5), plus path-continuous rail schedules.
manipulator:
  base_side: 0.5            # m, side of the base triangle O1 O2 O3
  platform_side: 0.2        # m, side of the platform triangle C1 C2 C3
  proximal: 0.2             # m, l1 (a number or a list of three)
  distal: 0.2               # m, l2 (a number or a list of three)
  working_mode: "+++"       # elbow of leg i on the left (+) or right (-) of A_i -> C_i
  rail_angles_deg: [0, 120, 240]
  rail_limits: [0.05, 0.10] # m: one pair for all legs, or a list of three pairs
trajectory:
  start: [0.25, 0.144]      # m
  end: [0.48, 0.144]        # m
  step: 0.001               # m (231 points)
  phi_deg: 0
load:
  force: 46.46              # N
  direction: against_motion # or a vector [ux, uy] (normalised to unit length)
  moment: 0.0               # N·m
variants:
  - {name: 3-RRR,  redundant_legs: []}
  - {name: 1-DOKR, redundant_legs: [1]}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 3-DOKR, redundant_legs: [1, 2, 3]}
  - {name: 1-DOKR path, redundant_legs: [1], optimizer: {method: path}}
  - {name: 2-DOKR path, redundant_legs: [1, 2], optimizer: {method: path}}
  - {name: 3-DOKR path, redundant_legs: [1, 2, 3], optimizer: {method: path}}
optimizer:
  method: ga                # ga | exhaustive | path
  objective: revolute       # revolute (sum of squared revolute torques) | all (adds (L*f)^2 of the rails)
  characteristic_length: 0.2  # m, L for `objective: all`
  seed: 0                   # of the numpy.random.Generator: the same file gives the same numbers, bit for bit
  ga:                       # the paper's binary-coded GA, run at every point (all points evolved together)
    bits: 16                # per rail: 0.05 m / 2^16 = 0.8 um resolution
    gray: true              # Gray coding of each rail's string
    population: 30
    generations: 300        # cap
    selection: tournament   # tournament | roulette
    tournament_size: 2
    crossover: uniform      # single | two_point | uniform
    crossover_rate: 0.9
    mutation_rate: null     # per bit; null = 1 / (bits * redundant rails)
    elite: 2                # best strings carried over unchanged
    tolerance: 1.0e-9       # a point stops when its best improves by less than this (relative) ...
    stall_generations: 25   # ... for this many generations in a row
  exhaustive:               # the reference: lattice over the rail box, then local pattern search
    resolution: null        # lattice points per rail axis; null = 2001 (1 rail), 201 (2), 41 (3)
    refine_rounds: 150
    starts: 4               # best lattice local minima refined
  path:
    max_rail_step: 0.001    # m per trajectory point (1 mm of rail per 1 mm of platform travel)
    resolution: 51          # lattice points per rail axis: 1 mm spacing, so a step of 1 mm is one lattice step
singularity:
  cond_max: 100.0           # Type II near-singular when cond(J_x) > cond_max (J_x made dimensionless)
  type1_min: 0.01           # Type I near-singular when a leg's indicator < type1_min
mujoco:
  static_check: true        # exact static cross-check of every effort from MuJoCo's equations of motion
  replay: true              # quasi-static forward simulation with position servos under the load
  dynamics: false           # inverse dynamics along a timed traversal (see experiments/paper_dynamics.yaml)
video:
  enabled: true             # one MP4 per variant (`prrr run --no-video` skips them; `prrr render` makes one)
  width: 640
  height: 480
  fps: 30
  stride: 1
