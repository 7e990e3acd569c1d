# yaml-language-server: $schema=../schemas/experiment.schema.json
# The paper's study with rails from 0 to 0.10 m instead of 0.05 to 0.10 m. With rho = 0 allowed, each
# redundant manipulator can take the 3-RRR's configuration, and the 2-DOKR's set is inside the 3-DOKR's:
# this is what the paper's claims 2 and 3 need to hold at every point (see REPRODUCTION.md).
name: paper-rails-from-zero
manipulator:
  rail_limits: [0.0, 0.10]  # m
variants:
  - {name: 3-RRR,  redundant_legs: []}
  - {name: 1-DOKR, redundant_legs: [1]}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 3-DOKR, redundant_legs: [1, 2, 3]}
optimizer:
  method: exhaustive
mujoco: {static_check: false, replay: false}
