"""The paper's set-up (Section 5), written once.

These are inputs, not results: the manipulator, the line its platform follows, the load, the home
pose of the MuJoCo models and the four manipulators compared. The package's defaults
(:class:`prrr.core.geometry.Manipulator`, the experiment file's ``trajectory``, ``load`` and ``variants``),
the MuJoCo models, the benchmarks and the tests all take them from here.

Units: SI (m, N, N·m, rad). The fixed frame is the one of :mod:`prrr.core.geometry`: the base's
O1 = (0, 0), O2 = (S, 0), O3 = (S/2, S·√3/2); the line starts at the base's centroid.

This module imports nothing from prrr, so that every layer can use it.
"""

from __future__ import annotations

import math

__all__ = [
    "BASE_SIDE",
    "PLATFORM_SIDE",
    "PROXIMAL",
    "DISTAL",
    "RAIL_ANGLES",
    "RAIL_LIMITS",
    "WORKING_MODE",
    "LINE_START",
    "LINE_END",
    "LINE_STEP",
    "LINE_PHI",
    "LINE_DIRECTION",
    "FORCE",
    "LOAD_DIRECTION",
    "MOMENT",
    "WRENCH",
    "HOME_POSE",
    "VARIANTS",
]

# -- The manipulator ---------------------------------------------------------------------------------

#: Side S of the base triangle [m].
BASE_SIDE = 0.5
#: Side s of the platform triangle [m].
PLATFORM_SIDE = 0.2
#: Proximal (actuated) link length l1 of every leg [m].
PROXIMAL = 0.2
#: Distal link length l2 of every leg [m].
DISTAL = 0.2
#: Rail directions α_i [rad]: 0°, 120°, 240°, along the base sides O1→O2, O2→O3, O3→O1.
RAIL_ANGLES = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)
#: (ρ_min, ρ_max) of every redundant rail [m].
RAIL_LIMITS = (0.05, 0.10)
#: The working mode (elbow sign per leg): the one that meets Type II singularities from x ≈ 0.405 m
#: on the line, as the paper reports; see docs/conventions.md ("Which working mode") and tests/test_working_mode.py.
WORKING_MODE = "+++"

# -- The task ------------------------------------------------------------------------------------------

#: First point (x, y) of the straight line [m]: the centroid of the base.
LINE_START = (0.25, 0.144)
#: Last point (x, y) of the line [m].
LINE_END = (0.48, 0.144)
#: Distance between consecutive points [m]: 0.23 m in 231 points, both ends included.
LINE_STEP = 0.001
#: Platform orientation φ along the line [rad].
LINE_PHI = 0.0
#: Unit vector of the motion (ux, uy).
LINE_DIRECTION = tuple((e - s) / math.dist(LINE_START, LINE_END) for s, e in zip(LINE_START, LINE_END, strict=True))

#: Magnitude of the constant force on the platform [N].
FORCE = 46.46
#: Direction of the force: opposite to the motion.
LOAD_DIRECTION = "against_motion"
#: Moment about z on the platform [N·m], counter-clockwise positive.
MOMENT = 0.0
#: The applied wrench [F_x, F_y, M_z] [N, N, N·m]: 46.46 N against the motion (−x), no moment.
WRENCH = (-FORCE * LINE_DIRECTION[0] + 0.0, -FORCE * LINE_DIRECTION[1] + 0.0, MOMENT)  # + 0.0: no −0.0

#: The line's first pose (x [m], y [m], φ [rad]): the ``home`` keyframe of the MuJoCo models.
HOME_POSE = (*LINE_START, LINE_PHI)

# -- The comparison ------------------------------------------------------------------------------------

#: The four manipulators compared: name -> redundant legs (1-based). 1-DOKR: leg 1 redundant;
#: 2-DOKR: legs 1 and 2; 3-DOKR: all three.
VARIANTS: dict[str, tuple[int, ...]] = {"3-RRR": (), "1-DOKR": (1,), "2-DOKR": (1, 2), "3-DOKR": (1, 2, 3)}
