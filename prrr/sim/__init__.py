"""MuJoCo models of the 3-RRR and 3-PRRR and the physics cross-checks of a study.

- :mod:`prrr.sim.settings`: settings, defaults and tolerances of the checks (no MuJoCo needed).
- :mod:`prrr.sim.model`: the closed-loop MJCF generator (``mujoco.MjSpec``).
- :mod:`prrr.sim.static_check`: actuator efforts from MuJoCo's equations of motion at rest.
- :mod:`prrr.sim.replay`: quasi-static forward simulation along a trajectory with position servos.
- :mod:`prrr.sim.dynamics`: inverse dynamics along a timed trajectory (inertia included).
- :mod:`prrr.sim.timed`: the moving machine judged: exact states, inverse dynamics there, a forward replay in time.
- :mod:`prrr.sim.checks`: the checks of one study variant, as typed results.

Importing this package does not import MuJoCo: only the settings are re-exported here; import the
modules above for the rest.
"""

from prrr.sim.settings import DynamicsSettings, ReplaySettings

__all__ = ["ReplaySettings", "DynamicsSettings"]
