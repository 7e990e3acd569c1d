# yaml-language-server: $schema=../schemas/workspace.schema.json
# Workspace maps of the paper's machine (`prrr workspace`): the 3-RRR and its 1-, 2- and 3-DOKR 3-PRRR
# versions at phi = 0 over a 101 x 97 grid covering the base triangle and every reachable pose, the
# redundant rails chosen at every pose by the paper's GA (the experiment's optimizer), under the paper's
# 46.46 N load. The paper's line (the trajectory below) is drawn over the maps. Every other key is the
# paper's (see paper.yaml).
name: workspace
description: >
  Reachable and singularity-free workspaces of the paper's 3-RRR and 3-PRRR variants at phi = 0, with the
  redundant rails optimised at every pose.
trajectory:                 # the paper's line, drawn over the maps (and what `prrr run` of this file follows)
  start: [0.25, 0.144]
  end: [0.48, 0.144]
  step: 0.001
  phi_deg: 0
load:
  force: 46.46              # N
  direction: [-1, 0]        # fixed: -x, the paper's load on its line (against_motion means nothing on a map)
  moment: 0.0
variants:
  - {name: 3-RRR,  redundant_legs: []}
  - {name: 1-DOKR, redundant_legs: [1]}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 3-DOKR, redundant_legs: [1, 2, 3]}
optimizer:
  method: ga
  seed: 0
workspace:                  # covers the base triangle (x in [0, 0.5], y in [0, 0.433] m) and every pose any
  x: [-0.1, 0.65]           # variant reaches (no reachable pose lies on the grid's border: summary.json's
  y: [-0.22, 0.5]           # reachable_on_border), so the areas are the whole workspaces
  step: 0.0075              # m: 101 x 97 poses
  phi_deg: 0
