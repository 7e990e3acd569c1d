# yaml-language-server: $schema=../schemas/experiment.schema.json
# The paper's study under a real machine's limits (issue "Optimise under a real machine's limits"): the
# same line, load and GA as paper.yaml, with constraints every optimiser must keep. The per-point optimum
# without them folds leg 2 of the 2-DOKR (|A2C2| under 1 mm around x = 0.35 m) and asks about 1200 N of
# the 1-DOKR's rail. `singularity:` (what is flagged) keeps paper.yaml's values; `constraints:` is what the
# optimiser keeps. MuJoCo inverse dynamics along the constrained schedules as in paper_dynamics.yaml
# (line traversed in 2.3 s), to see whether the folded-leg spike goes away.
name: paper_constrained
description: >
  The paper's study (Section 5) with the rails chosen under limits: elbow angles within [5°, 175°],
  cond J_x at most 50, rail forces at most 300 N.
trajectory:
  timing: {duration: 2.3, profile: constant}   # s for the whole line, at equal time steps
variants:
  - {name: 3-RRR,  redundant_legs: []}
  - {name: 1-DOKR, redundant_legs: [1]}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 3-DOKR, redundant_legs: [1, 2, 3]}
  - {name: 2-DOKR path, redundant_legs: [1, 2], optimizer: {method: path}}
constraints:
  elbow_min_deg: 5.0        # deg: every leg's angle between its links within [5°, 175°]
  cond_max: 50.0            # cond of the dimensionless J_x at most 50 (singularity: flags above 100)
  rail_force_max: 300.0     # N on every actuated rail
optimizer:
  path:
    max_rail_step: 0.001    # m per point
    resolution: 51
mujoco:
  static_check: true
  replay: false
  dynamics: true
video:
  enabled: false
