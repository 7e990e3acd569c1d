"""MuJoCo models and physics cross-checks of the 3-RRR and 3-PRRR.

- :mod:`prrr.sim.model`: the closed-loop MJCF generator (``mujoco.MjSpec``).
- :mod:`prrr.sim.static_check`: actuator efforts from MuJoCo's equations of motion at rest.
- :mod:`prrr.sim.replay`: quasi-static forward simulation along a trajectory with position servos.
- :mod:`prrr.sim.dynamics`: inverse dynamics along a timed trajectory (inertia included).

The function :func:`prrr.sim.replay.replay` is not re-exported here: it would shadow its own module.
"""

from prrr.sim.dynamics import DynamicEfforts, DynamicsSettings, inverse_dynamics, timed_states
from prrr.sim.model import Inertia, build_model, build_spec, write_paper_models
from prrr.sim.replay import ReplayComparison, ReplayResult, ReplaySettings, compare_with_statics
from prrr.sim.static_check import MjEfforts, static_efforts

__all__ = [
    "Inertia",
    "build_spec",
    "build_model",
    "write_paper_models",
    "MjEfforts",
    "static_efforts",
    "ReplaySettings",
    "ReplayResult",
    "ReplayComparison",
    "compare_with_statics",
    "DynamicsSettings",
    "DynamicEfforts",
    "inverse_dynamics",
    "timed_states",
]
