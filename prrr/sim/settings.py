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
    "TIMED_TOL",
    "TIMED_SERVO_KP",
    "TIMED_SERVO_KV",
    "TIMED_RAIL_KP",
    "TIMED_RAIL_KV",
    "FEEDBACK_SHARE_TOL",
    "ReplaySettings",
    "DynamicsSettings",
    "TimedReplaySettings",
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
#: MuJoCo's inverse dynamics at the exact states of a timed motion agrees with the analytic efforts when
#: the largest relative disagreement (see :func:`prrr.sim.checks.timed_check`) is at most this.
TIMED_TOL = 1e-6
#: The forward replay in time confirms the analytic efforts when the servos' feedback is at most this
#: share of the applied efforts, in RMS over the run (:class:`prrr.sim.timed.TimedReplay`).
FEEDBACK_SHARE_TOL = 0.05
#: Servo gains of the forward replay in time: revolute [N·m/rad], [N·m·s/rad]; rail [N/m], [N·s/m]. Softer
#: than the quasi-static replay's (measured on the paper's line in 0.25 s, tests/test_timed_judge.py): there
#: the feed-forward does the work and the feedback only measures what it misses, and with 1e5 N·m/rad the
#: micro-radian lag of MuJoCo's soft loop closures alone is a feedback of several N·m (25-40 % of the
#: efforts). These gains keep it near 0.3 % and still leave the line by 5 mm without the feed-forward, and
#: their damping is slow enough for the explicit RK4 integrator at :data:`DEFAULT_TIMESTEP`.
TIMED_SERVO_KP, TIMED_SERVO_KV = 3.0e3, 10.0
TIMED_RAIL_KP, TIMED_RAIL_KV = 3.0e5, 300.0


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
    """Settings of the inverse-dynamics run (:func:`prrr.sim.dynamics.inverse_dynamics`); its times are the
    trajectory's (``trajectory.timing``, :func:`prrr.core.timing.motion`).

    The masses are the machine's (``manipulator.inertia``, :class:`prrr.core.inertia.MassDescription`); the
    run has no settings of its own yet (the section is kept for the file's ``mujoco.dynamics_settings``).
    """


@dataclass(frozen=True)
class TimedReplaySettings:
    """Settings of the forward replay in time (:func:`prrr.sim.timed.timed_replay`).

    The model integrates with RK4 (fourth order: the feedback measures the model, not the integrator's
    error), which is stable at :data:`DEFAULT_TIMESTEP` with the gains :data:`TIMED_SERVO_KP` and the others.

    Attributes:
        timestep: the longest integration step [s], at most the model's own (its loop closures' time
            constant is set from that); the steps between two samples are shortened equally so that every
            sample is reached at its time.
        kp, kv: revolute servo gains on the position and velocity error [N·m/rad], [N·m·s/rad]
            (:data:`TIMED_SERVO_KP`, :data:`TIMED_SERVO_KV`); the model's servos must have them.
        kp_rail, kv_rail: rail servo gains [N/m], [N·s/m] (:data:`TIMED_RAIL_KP`, :data:`TIMED_RAIL_KV`).
        track_tol: largest tracking error |Δx, Δy| + R·|Δφ| of a sample on the trajectory [m].
        feedback_tol: largest RMS share of the feedback in the applied efforts (:data:`FEEDBACK_SHARE_TOL`).
    """

    timestep: float = DEFAULT_TIMESTEP
    kp: float = TIMED_SERVO_KP
    kv: float = TIMED_SERVO_KV
    kp_rail: float = TIMED_RAIL_KP
    kv_rail: float = TIMED_RAIL_KV
    track_tol: float = TRACK_TOL
    feedback_tol: float = FEEDBACK_SHARE_TOL

    def __post_init__(self) -> None:
        _numbers(self, ("timestep", "kp", "kp_rail", "track_tol", "feedback_tol"), low=0.0, strict_low=True)
        _numbers(self, ("kv", "kv_rail"), low=0.0)
