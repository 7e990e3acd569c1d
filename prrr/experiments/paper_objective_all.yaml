# yaml-language-server: $schema=../schemas/experiment.schema.json
# The paper's study with the `all` objective: tau^T tau plus (L f)^2 for each actuated rail force f, with
# the characteristic length L = 0.2 m (the link length): how much does counting the rails change the answer?
name: paper-objective-all
variants:
  - {name: 3-RRR,  redundant_legs: []}
  - {name: 1-DOKR, redundant_legs: [1]}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 3-DOKR, redundant_legs: [1, 2, 3]}
optimizer:
  method: ga
  objective: all
  characteristic_length: 0.2  # m
mujoco: {static_check: false, replay: false}
