# yaml-language-server: $schema=../schemas/experiment.schema.json
# The paper's problem solved per point by the exhaustive reference (lattice over the rail box, refined
# locally): the optimum the GA of experiments/paper.yaml is judged against.
name: paper-exhaustive
variants:
  - {name: 3-RRR,  redundant_legs: []}
  - {name: 1-DOKR, redundant_legs: [1]}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 3-DOKR, redundant_legs: [1, 2, 3]}
optimizer:
  method: exhaustive
mujoco: {static_check: false, replay: false}
