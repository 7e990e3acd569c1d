# The paper's four machines mapped at phi = 0 on a coarse grid over the base (a few seconds).
name: small
load:
  force: 46.46              # N
  direction: [-1, 0]        # a fixed direction: against_motion means nothing on a map
variants:
  - {name: 3-RRR,  redundant_legs: []}
  - {name: 1-DOKR, redundant_legs: [1]}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 3-DOKR, redundant_legs: [1, 2, 3]}
optimizer:
  ga: {population: 20, generations: 20}
workspace:
  x: [0.05, 0.45]           # m
  y: [0.0, 0.4]             # m
  step: 0.05                # m: 9 x 9 poses
  phi_deg: 0
