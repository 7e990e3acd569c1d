"""Settings and tolerances of the MuJoCo checks, without MuJoCo: the experiment file imports and types them.

Every default of the simulation is written here once and referenced from everywhere else:
the integration step, the servo gains, the tracking tolerance of the replay, and the tolerances the
static check and the replay are judged by.

Each settings dataclass checks its fields on construction with :mod:`prrr.core.validate`: a refusal is
a :class:`prrr.errors.ConfigError` naming the field (``max_settle_time: expected ...``), which the
experiment loader prefixes with the file and the section (``exp.yaml: mujoco.replay_settings.max_settle_time``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prrr.core.geometry import Manipulator
from prrr.core.validate import Context, number, show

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
    "Inertia",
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


def _inertia(value: object) -> None:
    """Refuse an ``inertia`` field that is not an :class:`Inertia`."""
    if not isinstance(value, Inertia):
        raise _FIELD.at("inertia").error(f"expected an Inertia, got {show(value)}")


@dataclass(frozen=True)
class Inertia:
    """Masses and inertias of the moving parts, from a material density and cross-sections.

    Defaults describe aluminium (2700 kg/m³) bars of 20 mm × 10 mm section, a 10 mm thick triangular
    aluminium platform plate, and 0.2 kg rail carriages. Inertias are about each part's centre of
    mass, principal axes along the body axes. None of this matters for statics (q̇ = q̈ = 0 and gravity
    does no work in the plane); it sets the inertial torques of :mod:`prrr.sim.dynamics` and the
    dynamics of the replay.

    Attributes:
        density: material density [kg/m³].
        link_width: in-plane width of the proximal and distal bars [m].
        link_thickness: out-of-plane thickness of the bars [m].
        platform_thickness: thickness of the platform plate [m].
        slider_mass: mass of each rail carriage [kg].
        slider_size: edge of the (cubic) carriage [m], for its inertia and its drawing.
        armature: reflected rotor inertia added to every actuated joint [kg·m²] for hinges
            and [kg] for rails (MuJoCo ``armature``); 0 by default.
    """

    density: float = 2700.0
    link_width: float = 0.02
    link_thickness: float = 0.01
    platform_thickness: float = 0.01
    slider_mass: float = 0.2
    slider_size: float = 0.03
    armature: float = 0.0

    def __post_init__(self) -> None:
        sizes = ("density", "link_width", "link_thickness", "platform_thickness", "slider_mass", "slider_size")
        _numbers(self, sizes, low=0.0, strict_low=True)
        _numbers(self, ("armature",), low=0.0)

    def bar(self, length: float) -> tuple[float, np.ndarray]:
        """Mass [kg] and principal inertia (about the bar axis x, in-plane normal y, z) [kg·m²]."""
        w, t = self.link_width, self.link_thickness
        m = self.density * length * w * t
        return m, m / 12.0 * np.array([w**2 + t**2, length**2 + t**2, length**2 + w**2])

    def plate(self, side: float) -> tuple[float, np.ndarray]:
        """Mass [kg] and inertia about the centroid of an equilateral plate of the given side [kg·m²].

        The polar moment of an equilateral triangle of side a about its centroid is m·a²/12; the two
        in-plane moments are half of it (perpendicular-axis theorem) plus the thickness term.
        """
        t = self.platform_thickness
        m = self.density * (math.sqrt(3.0) / 4.0) * side**2 * t
        inplane = m * side**2 / 24.0 + m * t**2 / 12.0
        return m, np.array([inplane, inplane, m * side**2 / 12.0])

    def platform(self, manip: Manipulator) -> tuple[float, np.ndarray, np.ndarray]:
        """Mass [kg], full inertia about the centre of mass (ixx, iyy, izz, ixy, ixz, iyz) [kg·m²] and
        the centre of mass in the platform frame (3,) [m] of the platform plate through C1, C2, C3.

        The shorthand's equilateral plate is :meth:`plate` (centre of mass at P). Any other triangle of
        area a: second moments about its centroid G are a/12·Σ v_i v_iᵀ over the vertices v_i = C_i − G;
        a degenerate (collinear) platform is taken as three bars along its edges instead.
        """
        if manip.platform_side is not None:
            m, diag = self.plate(manip.platform_side)
            return m, np.array([*diag, 0.0, 0.0, 0.0]), np.zeros(3)
        c = manip.platform_points
        t, rho = self.platform_thickness, self.density
        e1, e2 = c[1] - c[0], c[2] - c[0]
        area = 0.5 * abs(float(e1[0] * e2[1] - e1[1] * e2[0]))
        if area > 1e-9 * manip.platform_radius**2:
            g = c.mean(axis=0)
            v = c - g
            second = area / 12.0 * (v.T @ v)  # [[∫x², ∫xy], [∫xy, ∫y²]] [m⁴]
            m = rho * area * t
            s = rho * t * second
        else:  # three bars of the links' cross-section along the edges
            edges = [(c[i], c[(i + 1) % 3]) for i in range(3)]
            section = self.link_width * self.link_thickness
            masses = [self.density * float(np.linalg.norm(b - a)) * section for a, b in edges]
            m = float(sum(masses))
            g = sum(mi * 0.5 * (a + b) for mi, (a, b) in zip(masses, edges, strict=True)) / m
            s = np.zeros((2, 2))
            for mi, (a, b) in zip(masses, edges, strict=True):
                d, mid = b - a, 0.5 * (a + b) - g
                s += mi * (np.outer(d, d) / 12.0 + np.outer(mid, mid))
        thick = m * t**2 / 12.0
        full = np.array([s[1, 1] + thick, s[0, 0] + thick, s[0, 0] + s[1, 1], -s[0, 1], 0.0, 0.0])
        return float(m), full, np.array([g[0], g[1], 0.0])

    def slider(self) -> tuple[float, np.ndarray]:
        """Mass [kg] and inertia of a rail carriage (uniform cube) [kg·m²]."""
        m = self.slider_mass
        return m, np.full(3, m * self.slider_size**2 / 6.0)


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
        inertia: masses and inertias of the model.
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
    inertia: Inertia = field(default_factory=Inertia)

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
        _inertia(self.inertia)


@dataclass(frozen=True)
class DynamicsSettings:
    """Settings of the inverse-dynamics run (:func:`prrr.sim.dynamics.inverse_dynamics`); its times are the
    trajectory's (``trajectory.timing``, :func:`prrr.core.timing.motion`).

    Attributes:
        inertia: masses and inertias of the moving parts (aluminium defaults, see :class:`Inertia`).
    """

    inertia: Inertia = field(default_factory=Inertia)

    def __post_init__(self) -> None:
        _inertia(self.inertia)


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
