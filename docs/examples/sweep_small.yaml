# Two rail boxes x three sets of redundant legs on 11 points of the paper's line: six designs.
name: sweep_small
trajectory: {start: [0.38, 0.144], end: [0.40, 0.144], step: 0.002}
optimizer:
  seed: 1
  ga: {population: 20, generations: 20}
variants:
  - {name: 3-RRR, redundant_legs: []}
  - {name: DOKR, redundant_legs: [1]}
mujoco: {static_check: false, replay: false}
sweep:
  parameters:
    manipulator.rail_limits: [[0.05, 0.10], [0.0, 0.20]]
    variants[1].redundant_legs: [[1], [2], [1, 2]]
