# yaml-language-server: $schema=../schemas/sweep.schema.json
# A design sweep on the paper's task (its line, its 46.46 N load, its GA): which legs to make redundant,
# and how long their rails. Each design is this file with the values below put in at the key paths; the
# 3-RRR is the reference of every design (its rails do not move, so it is the same in all of them).
# Run it with `prrr sweep experiments/sweep_rails.yaml` (all local cores; `--dask local` or
# `--dask tcp://host:8786` for a Dask cluster). Every key but the sweep is as in paper.yaml.
name: sweep_rails
description: >
  Rail limits x redundant legs of a 3-PRRR on the paper's line and load (per-point GA, the paper's method).
variants:
  - {name: 3-RRR, redundant_legs: []}
  - {name: DOKR, redundant_legs: [1]}  # the legs are swept below
mujoco:
  static_check: true        # exact MuJoCo cross-check of every effort (cheap)
  replay: false             # the quasi-static replay of every design would take minutes; see paper.yaml
video:
  enabled: false
sweep:
  mode: grid                # every combination: 6 rail boxes x 7 sets of redundant legs = 42 designs
  on_unreachable: skip      # a design whose line is out of reach is listed as skipped, not an error
  parameters:
    manipulator.rail_limits:  # m, the same box for every redundant rail; the first is the paper's
      - [0.05, 0.10]
      - [0.0, 0.10]
      - [0.05, 0.15]
      - [0.0, 0.15]
      - [0.0, 0.20]
      - [0.05, 0.25]
    variants[1].redundant_legs: [[1], [2], [3], [1, 2], [1, 3], [2, 3], [1, 2, 3]]
