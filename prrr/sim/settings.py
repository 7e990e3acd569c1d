"""Settings and tolerances of the MuJoCo checks, without MuJoCo: the experiment file imports and types them.

Every default of the simulation is written here once and referenced from everywhere else:
the integration step, the servo gains, the tracking tolerance of the replay, and the tolerances the
static check and the replay are judged by.

Each settings dataclass checks its fields on construction with :mod:`prrr.core.validate`: a refusal is
a :class:`prrr.errors.ConfigError` naming the field (``max_settle_time: expected ...``), which the
experiment loader prefixes with the file and the section (``exp.yaml: mujoco.replay_settings.max_settle_time``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from prrr.core.validate import Context, number

__all__ = [
    "DEFAULT_TIMESTEP",
    "SERVO_KP",
    "SERVO_KV",
    "RAIL_KP",
    "RAIL_KV",
    "TRACK_TOL",
    "MODE_TOL",
    "STATIC_TOL",
    "REPLAY_TOL",
    "ReplaySettings",
    "DynamicsSettings",
]

#: Integration step [s] of every model unless told otherwise.
DEFAULT_TIMESTEP = 1.25e-4
#: Revolute position-servo gains: stiffness [N·m/rad] and damping [N·m·s/rad] (a stiff, roughly
#: critically damped servo for the default aluminium links).
SERVO_KP, SERVO_KV = 1.0e5, 60.0
#: Rail position-servo gains: stiffness [N/m] and damping [N·s/m].
RAIL_KP, RAIL_KV = 1.0e7, 1.0e4
#: Largest tracking error |Δx, Δy| + R·|Δφ| [m] of a replayed point that counts as on the line (1 mm).
TRACK_TOL = 1e-3
#: Largest difference [rad] between a replayed actuated angle and the inverse-kinematic one of the
#: working mode for the reached configuration to count as that working mode.
MODE_TOL = 1e-3
#: The static check passes when max |e_mj − e| / max(1, |e|) over the points is at most this.
STATIC_TOL = 1e-6
#: The replay passes when its relative error (see :func:`prrr.sim.checks.replay_check`) is at most this (2 %).
REPLAY_TOL = 0.02


#: Relative key paths of the settings' fields: the experiment loader puts its file and section in front.
_FIELD = Context()


def _numbers(owner: object, names: tuple[str, ...], **bounds: Any) -> None:
    """Check the fields ``names`` of a frozen dataclass as finite numbers within ``bounds`` and store them as floats.

    ``bounds`` are those of :func:`prrr.core.validate.number`; a refusal names the field's key path.
    """
    for name in names:
        object.__setattr__(owner, name, number(_FIELD.at(name), getattr(owner, name), **bounds))


@dataclass(frozen=True)
class ReplaySettings:
    """Settings of the quasi-static replay (:func:`prrr.sim.replay.replay`).

    Attributes:
        timestep: integration step [s].
        kp, kv: revolute servo gains [N·m/rad], [N·m·s/rad] (:data:`SERVO_KP`, :data:`SERVO_KV`).
        kp_rail, kv_rail: rail servo gains [N/m], [N·s/m] (:data:`RAIL_KP`, :data:`RAIL_KV`).
        settle_time: shortest hold time at each point before recording [s].
        max_settle_time: the hold goes on, in steps of ``settle_time``/4, until |q̇| ≤ ``settle_tol`` or
            this much time has passed at the point [s]; points that do not settle are flagged.
        initial_settle_time: hold time at the first point, where the load is first applied [s].
        move_time: time to move the targets from one point to the next [s].
        settle_tol: largest |q̇| [rad/s or m/s] at recording time for a point to count as settled.
        frame_interval: simulated time between two qpos frames kept in ``frames_qpos`` [s].
        track_tol: largest tracking error |Δx, Δy| + R·|Δφ| between reached and commanded pose (R the
            platform size R = max |C_i − P|) for a point to count as on the line [m] (:data:`TRACK_TOL`).

    The model's masses are the machine's (``manipulator.inertia``, :class:`prrr.core.inertia.MassDescription`).
    """

    timestep: float = DEFAULT_TIMESTEP
    kp: float = SERVO_KP
    kv: float = SERVO_KV
    kp_rail: float = RAIL_KP
    kv_rail: float = RAIL_KV
    settle_time: float = 0.2
    max_settle_time: float = 1.5
    initial_settle_time: float = 0.5
    move_time: float = 0.05
    settle_tol: float = 1e-6
    frame_interval: float = 0.01
    track_tol: float = TRACK_TOL

    def __post_init__(self) -> None:
        positive = ("timestep", "kp", "kp_rail", "settle_time", "initial_settle_time", "move_time", "settle_tol")
        _numbers(self, positive, low=0.0, strict_low=True)
        _numbers(self, ("kv", "kv_rail"), low=0.0)
        _numbers(self, ("max_settle_time",))
        if self.max_settle_time < self.settle_time:
            raise _FIELD.at("max_settle_time").error(
                f"expected a number >= settle_time ({self.settle_time} s), got {self.max_settle_time}"
            )
        # A phase shorter than one step would be rounded up to a step: refuse it rather than stretch it.
        for name in ("move_time", "settle_time"):
            if getattr(self, name) < self.timestep:
                raise _FIELD.at(name).error(
                    f"expected at least one timestep ({self.timestep} s), got {getattr(self, name)}"
                )
        _numbers(self, ("frame_interval", "track_tol"), low=0.0, strict_low=True)


@dataclass(frozen=True)
class DynamicsSettings:
    """Settings of the inverse-dynamics run (:func:`prrr.sim.dynamics.inverse_dynamics`).

    Attributes:
        traversal_time: time to run through the whole trajectory [s]; the default 2.3 s is 0.1 m/s on
            the paper's 0.23 m line.

    The masses are the machine's (``manipulator.inertia``, :class:`prrr.core.inertia.MassDescription`).
    """

    traversal_time: float = 2.3

    def __post_init__(self) -> None:
        _numbers(self, ("traversal_time",), low=0.0, strict_low=True)
