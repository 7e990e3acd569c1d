"""MuJoCo as the judge of the moving machine: exact states, inverse dynamics at them, a forward replay in time.

- :func:`exact_states`: MuJoCo's qpos, qvel and qacc of a timed motion from the analytic rates
  (:func:`prrr.core.dynamics.joint_rates`: θ̇, ψ̇ and their accelerations, MuJoCo's β = ψ − θ), so that
  MuJoCo is asked about the very states the analytic model describes; no finite differences.
- :func:`inverse_dynamics_at`: MuJoCo's ``mj_inverse`` at those states, with the loop-closure forces split
  from the actuator efforts as in :mod:`prrr.sim.static_check`.
- :func:`timed_replay`: MuJoCo integrates the motion in time from the exact initial state, driven by a
  feed-forward (the analytic efforts with inertia) plus the servos' feedback on the error of position and
  velocity, kp (q_t − q) + kv (q̇_t − q̇), on every actuated joint, integrated by RK4 with the efforts of each
step's middle (:class:`prrr.sim.settings.TimedReplaySettings` says why). Between two samples the targets q_t
  follow the cubic Hermite curve of q and q̇ at the samples (so q̇_t is its derivative), and the feed-forward
  and the load are interpolated linearly. When the analytic model is right the feedback has almost nothing
  to do: its share of the efforts measures the model's error along the motion.

Efforts of mixed units (torques [N·m], rail forces [N]) are compared as one vector with the rail forces
times the platform size R = max |C_i − P| [m] (:func:`effort_vector`), the length that also weighs the
rotation in the tracking error |Δx, Δy| + R·|Δφ| (:data:`~prrr.sim.settings.TRACK_TOL`).
"""

from __future__ import annotations

import copy
import math
from typing import NamedTuple

import mujoco
import numpy as np

from prrr.core.dynamics import ActuatorEfforts, joint_rates
from prrr.core.geometry import Manipulator
from prrr.core.kinematics import inverse_kinematics
from prrr.errors import ConfigError
from prrr.sim.dynamics import DynamicEfforts
from prrr.sim.model import joint_names, qpos_from_ik
from prrr.sim.replay import warning_text
from prrr.sim.settings import TimedReplaySettings
from prrr.sim.static_check import check_inputs, efforts_from_actuators, split_efforts

__all__ = ["ExactStates", "TimedReplay", "exact_states", "inverse_dynamics_at", "timed_replay", "effort_vector"]


class ExactStates(NamedTuple):
    """MuJoCo states of a timed motion, from the analytic rates.

    Attributes:
        qpos: model coordinates, shape (P, nv) [m or rad], in :func:`prrr.sim.model.joint_names` order,
            angles unwrapped along the samples.
        qvel: their rates, shape (P, nv) [m/s or rad/s].
        qacc: their accelerations, shape (P, nv) [m/s² or rad/s²].

    Rows of a sample with a leg at an exact Type I singularity (undefined rates) are NaN in qvel and qacc.
    """

    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray


class TimedReplay(NamedTuple):
    """What the forward replay in time measured at every sample (NaN after the run stopped).

    Attributes:
        t: the samples' times, shape (P,) [s].
        qpos, qvel: the state reached, shape (P, nv) each.
        pose: the platform pose reached, shape (P, 3) [m, m, rad].
        tracking_error: |Δx, Δy| + R·|Δφ| between reached and commanded pose, shape (P,) [m].
        tau, force: the efforts applied at the sample (feed-forward plus feedback), shape (P, 3) each
            [N·m], [N] (the sign convention of :func:`prrr.core.statics.efforts`; force 0 for legs
            without an actuated rail).
        feedback_tau, feedback_force: the feedback's part of them, shape (P, 3) each [N·m], [N].
        feedback_share: ‖feedback‖ / ‖applied‖ per sample (:func:`effort_vector`), shape (P,); NaN
            where the applied efforts are zero.
        rms_feedback_share: √(Σ‖feedback‖² / Σ‖applied‖²) over the samples reached: the RMS of the
            feedback over the RMS of the efforts (None when nothing was applied).
        warnings: MuJoCo warnings and failures, in words (:func:`prrr.sim.replay.warning_text`).
        stable: no MuJoCo warning and a finite state throughout.
    """

    t: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    pose: np.ndarray
    tracking_error: np.ndarray
    tau: np.ndarray
    force: np.ndarray
    feedback_tau: np.ndarray
    feedback_force: np.ndarray
    feedback_share: np.ndarray
    rms_feedback_share: float | None
    warnings: list[str]
    stable: bool


def effort_vector(manip: Manipulator, tau: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Torques and R × rail forces as one vector, shape (..., 6) [N·m] (R = ``manip.platform_radius``)."""
    return np.concatenate([np.asarray(tau, dtype=float), manip.platform_radius * np.asarray(force, dtype=float)], -1)


def _rows(name: str, value: np.ndarray, n: int) -> np.ndarray:
    """``value`` as shape (n, 3) float64, broadcasting a (3,) vector; ValueError otherwise."""
    arr = np.asarray(value, dtype=float)
    if arr.shape == (3,):
        arr = np.broadcast_to(arr, (n, 3))
    if arr.shape != (n, 3) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, of shape ({n}, 3) or (3,), got shape {arr.shape}")
    return np.array(arr)


def _coordinates(
    manip: Manipulator, rho: np.ndarray, theta: np.ndarray, beta: np.ndarray, platform: np.ndarray
) -> np.ndarray:
    """Per-leg values (P, 3) and the platform's (P, 3) stacked in :func:`prrr.sim.model.joint_names` order."""
    cols = []
    for i in range(3):
        if i + 1 in manip.redundant_legs:
            cols.append(rho[:, i])
        cols += [theta[:, i], beta[:, i]]
    return np.stack(cols + [platform[:, 0], platform[:, 1], platform[:, 2]], axis=-1)


def exact_states(
    manip: Manipulator,
    poses: np.ndarray,
    twist: np.ndarray,
    accel: np.ndarray,
    rho: np.ndarray,
    rho_dot: np.ndarray,
    rho_ddot: np.ndarray,
) -> ExactStates:
    """MuJoCo's coordinates, rates and accelerations of a timed motion, from the analytic rates.

    Args:
        manip: the manipulator.
        poses: platform poses at the samples, shape (P, 3) [m, m, rad].
        twist, accel: the platform's (ẋ, ẏ, φ̇) and (ẍ, ÿ, φ̈), shape (P, 3) [m/s, m/s, rad/s], [m/s², m/s², rad/s²].
        rho, rho_dot, rho_ddot: full rail vectors, rates and accelerations, shape (P, 3) or (3,)
            [m, m/s, m/s²]; the entries of legs without an actuated rail are constant (rates ignored).

    Returns:
        :class:`ExactStates`; the hinge angles θ_i, β_i are unwrapped along the samples, so that a
        motion turning through ±π stays continuous.

    Raises:
        ValueError: wrong shapes or non-finite values. ConfigError: an unreachable sample.
    """
    poses, rho, _ = check_inputs(manip, poses, rho, np.zeros(3))
    n = poses.shape[0]
    twist, accel = _rows("twist", twist, n), _rows("accel", accel, n)
    rho_dot, rho_ddot = _rows("rho_dot", rho_dot, n), _rows("rho_ddot", rho_ddot, n)
    legs = inverse_kinematics(manip, poses, rho)
    if not np.all(legs.ok):
        raise ConfigError(f"exact states: trajectory points {np.nonzero(~legs.ok)[0].tolist()} are unreachable")
    rates = joint_rates(manip, legs, twist, accel, rho_dot, rho_ddot)
    qpos = qpos_from_ik(manip, legs, poses, rho)
    angles = [j for j, name in enumerate(joint_names(manip)) if name.startswith(("theta", "beta"))]
    qpos[:, angles] = np.unwrap(qpos[:, angles], axis=0)
    qvel = _coordinates(manip, rates.rho_dot, rates.theta_dot, rates.beta_dot, rates.twist)
    qacc = _coordinates(manip, rates.rho_ddot, rates.theta_ddot, rates.beta_ddot, rates.accel)
    return ExactStates(qpos, qvel, qacc)


def _check_states(states: ExactStates, nv: int) -> int:
    """The number of samples P of ``states`` of a model with nv coordinates; ValueError on other shapes."""
    n = states.qpos.shape[0]
    for name, arr in zip(ExactStates._fields, states, strict=True):
        if np.shape(arr) != (n, nv):
            raise ValueError(f"states.{name} must have shape ({n}, {nv}), got {np.shape(arr)}")
    return n


def inverse_dynamics_at(
    model: mujoco.MjModel, manip: Manipulator, states: ExactStates, wrench: np.ndarray
) -> DynamicEfforts:
    """MuJoCo's actuator efforts at the given states, from ``mj_inverse`` and the loop-force split.

    Args:
        model: the machine's model (:func:`prrr.sim.model.build_model`), its masses those of the motion's
            analysis.
        manip: the manipulator.
        states: :func:`exact_states`, P samples.
        wrench: load on the platform about P, [F_x, F_y, M_z], shape (P, 3) or (3,) [N, N, N·m].

    Returns:
        :class:`prrr.sim.dynamics.DynamicEfforts` (tau (P, 3) [N·m], force (P, 3) [N]); NaN at samples
        whose state is not finite or where MuJoCo's system is singular to working precision.
    """
    n = _check_states(states, model.nv)
    wrench = _rows("wrench", wrench, n)
    finite = np.all(np.isfinite(np.concatenate(states, axis=1)), axis=1)
    e = np.full((n, model.nu), np.nan)
    if finite.any():
        q, v, a = (s[finite] for s in states)
        e[finite], _, _ = split_efforts(model, mujoco.MjData(model), q, v, a, wrench[finite])
    eff = efforts_from_actuators(manip, e)
    return DynamicEfforts(eff.tau, eff.force)


def _hermite(
    s: np.ndarray, h: float, q0: np.ndarray, q1: np.ndarray, v0: np.ndarray, v1: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The cubic Hermite curve from (q0, v0) to (q1, v1) over a time h at fractions s, shape (S,) → (S, nu) twice.

    Returns the position and its time derivative.
    """
    s = s[:, None]
    s2, s3 = s * s, s * s * s
    pos = (2 * s3 - 3 * s2 + 1) * q0 + (s3 - 2 * s2 + s) * h * v0 + (-2 * s3 + 3 * s2) * q1 + (s3 - s2) * h * v1
    vel = ((6 * s2 - 6 * s) * q0 + (-6 * s2 + 6 * s) * q1) / h + (3 * s2 - 4 * s + 1) * v0 + (3 * s2 - 2 * s) * v1
    return pos, vel


class _Servo(NamedTuple):
    """The actuated coordinates of a model and their gains: dof indices (nu,), kp (nu,), kv (nu,)."""

    dofs: np.ndarray
    kp: np.ndarray
    kv: np.ndarray


def _servo(model: mujoco.MjModel, manip: Manipulator, s: TimedReplaySettings) -> _Servo:
    """The model's actuated dofs and the settings' gains, which the model's position servos must have.

    The position servos give kp (ctrl − q) − kv q̇ (MuJoCo's ``set_to_position``: gainprm[0] = kp,
    biasprm[1:3] = (−kp, −kv)).
    """
    dofs = model.jnt_dofadr[model.actuator_trnid[:, 0]]
    kp = np.array([s.kp] * 3 + [s.kp_rail] * manip.dokr)
    kv = np.array([s.kv] * 3 + [s.kv_rail] * manip.dokr)
    built = (model.actuator_gainprm[:, 0], -model.actuator_biasprm[:, 1], -model.actuator_biasprm[:, 2])
    if model.nu != kp.size or not all(np.array_equal(a, b) for a, b in zip(built, (kp, kp, kv), strict=True)):
        raise ValueError(
            "the model's position servos must have the settings' gains: build it with "
            "build_model(..., kp=settings.kp, kv=settings.kv, "
            "kp_rail=settings.kp_rail, kv_rail=settings.kv_rail)"
        )
    if s.timestep > model.opt.timestep:
        raise ValueError(f"the settings' timestep {s.timestep} s exceeds the model's {model.opt.timestep} s")
    return _Servo(np.asarray(dofs), kp, kv)


def timed_replay(
    model: mujoco.MjModel,
    manip: Manipulator,
    times: np.ndarray,
    states: ExactStates,
    feedforward: ActuatorEfforts,
    wrench: np.ndarray,
    settings: TimedReplaySettings = TimedReplaySettings(),
    arriving: ActuatorEfforts | None = None,
) -> TimedReplay:
    """Integrate the timed motion in MuJoCo with the feed-forward plus the servos' feedback (see the module).

    Between samples k and k + 1 MuJoCo takes ⌈(t_k+1 − t_k)/timestep⌉ equal steps, so that every sample
    is reached exactly at its time; the run stops at the first MuJoCo warning or non-finite state.

    Args:
        model: the machine's model (:func:`prrr.sim.model.build_model`), built with the settings' gains and
            a timestep at least theirs; it is copied, not changed.
        manip: the manipulator.
        times: the samples' times, shape (P,) [s], increasing, P ≥ 2.
        states: :func:`exact_states` at the samples: the targets and the initial state.
        feedforward: efforts at the samples (tau (P, 3) [N·m], force (P, 3) [N]), e.g. those of
            :func:`prrr.core.dynamics.dynamic_efforts`.
        wrench: load on the platform about P, shape (P, 3) or (3,) [N, N, N·m].
        settings: :class:`prrr.sim.settings.TimedReplaySettings`.
        arriving: where the motion's acceleration jumps at the samples (a time-optimal profile: ü constant
            on each interval), the efforts at each sample with the acceleration of the interval reaching it,
            shape as ``feedforward``: the feed-forward between samples k and k + 1 then runs from
            ``feedforward[k]`` to ``arriving[k + 1]``, the interval's own; None: ``feedforward`` on both sides.

    Returns:
        :class:`TimedReplay`.

    Raises:
        ValueError: wrong shapes, times that do not increase, or a model built with other gains or a shorter timestep.
        ConfigError: a sample whose state is not finite (a leg at a Type I singularity).
    """
    n = _check_states(states, model.nv)
    times = np.asarray(times, dtype=float)
    if times.shape != (n,) or n < 2 or not np.all(np.isfinite(times)) or not np.all(np.diff(times) > 0):
        raise ValueError(f"times must be {n} >= 2 increasing finite values [s], got shape {times.shape}")
    bad = ~np.all(np.isfinite(np.concatenate(states, axis=1)), axis=1)
    if bad.any():
        raise ConfigError(f"timed replay: the states at samples {np.nonzero(bad)[0].tolist()} are not finite")
    wrench = _rows("wrench", wrench, n)
    columns = [0, 1, 2] + [3 + i for i in manip.redundant_index]
    ff = np.concatenate(
        [_rows("feedforward.tau", feedforward.tau, n), _rows("feedforward.force", feedforward.force, n)], axis=1
    )[:, columns]
    ff_in = ff
    if arriving is not None:
        ff_in = np.concatenate(
            [_rows("arriving.tau", arriving.tau, n), _rows("arriving.force", arriving.force, n)], axis=1
        )[:, columns]
    servo = _servo(model, manip, settings)
    model = copy.copy(model)
    # The targets are the motion's own; a clamped target would turn a disagreement into a silent offset.
    model.actuator_ctrllimited[:] = 0
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    run = _Run(model, manip, servo, states, ff, wrench, ff_in)
    stable = True
    for k in range(n - 1):
        if not run.interval(k, times[k + 1] - times[k], settings.timestep):
            stable = False
            run.warnings.append(f"{manip.name}: the timed replay stopped between samples {k} and {k + 1}")
            break
        run.record(k + 1)
    return run.result(times, settings, stable)


class _Run:
    """One timed replay's model, state and records (filled sample by sample, NaN until reached)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        manip: Manipulator,
        servo: _Servo,
        states: ExactStates,
        ff: np.ndarray,
        wrench: np.ndarray,
        ff_in: np.ndarray,
    ) -> None:
        n, nv = states.qpos.shape
        self.model, self.manip, self.servo, self.states, self.ff, self.wrench = model, manip, servo, states, ff, wrench
        self.ff_in = ff_in  # each sample's efforts with the arriving interval's acceleration
        self.data = mujoco.MjData(model)
        self.data.qpos[:], self.data.qvel[:] = states.qpos[0], states.qvel[0]
        mujoco.mj_forward(model, self.data)
        self.plate = np.arange(nv - 3, nv)
        self.qpos, self.qvel = np.full((n, nv), np.nan), np.full((n, nv), np.nan)
        self.feedback = np.full((n, model.nu), np.nan)
        self.warnings: list[str] = []
        self.record(0)

    def interval(self, k: int, h: float, timestep: float) -> bool:
        """Integrate from sample k to k + 1 (a time h [s]); False on a MuJoCo warning or a non-finite state."""
        model, data, servo, dofs = self.model, self.data, self.servo, self.servo.dofs
        steps = max(1, math.ceil(h / timestep * (1.0 - 1e-12)))
        model.opt.timestep = h / steps
        s = (np.arange(steps) + 0.5) / steps  # each step's efforts are those of its middle (RK4)
        q, v = self.states.qpos[:, dofs], self.states.qvel[:, dofs]
        target, rate = _hermite(s, h, q[k], q[k + 1], v[k], v[k + 1])
        ff = (1.0 - s)[:, None] * self.ff[k] + s[:, None] * self.ff_in[k + 1]
        load = (1.0 - s)[:, None] * self.wrench[k] + s[:, None] * self.wrench[k + 1]
        # MuJoCo's position servo gives kp (q_t − q) − kv q̇; the kv q̇_t it lacks is applied with the feed-forward.
        applied = ff + servo.kv * rate
        for j in range(steps):
            data.ctrl[:] = target[j]
            data.qfrc_applied[dofs] = applied[j]
            data.qfrc_applied[self.plate] = load[j]  # a load about P is (F_x, F_y, M_z) on x, y, φ
            mujoco.mj_step(model, data)
        if data.warning.number.any() or not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()):
            self.warnings.extend(warning_text(data) or ["non-finite MuJoCo state"])
            return False
        return True

    def record(self, k: int) -> None:
        """Keep sample k's state and the feedback the servos give there."""
        dofs, servo, data = self.servo.dofs, self.servo, self.data
        self.qpos[k], self.qvel[k] = data.qpos, data.qvel
        error = self.states.qpos[k, dofs] - data.qpos[dofs]
        self.feedback[k] = servo.kp * error + servo.kv * (self.states.qvel[k, dofs] - data.qvel[dofs])

    def result(self, times: np.ndarray, s: TimedReplaySettings, stable: bool) -> TimedReplay:
        manip = self.manip
        fb = efforts_from_actuators(manip, self.feedback)
        applied = efforts_from_actuators(manip, self.ff + self.feedback)
        reached = np.all(np.isfinite(self.qpos), axis=1)
        applied_tau = np.where(reached[:, None], applied.tau, np.nan)
        applied_force = np.where(reached[:, None], applied.force, np.nan)
        fb_norm = np.linalg.norm(effort_vector(manip, fb.tau, fb.force), axis=1)
        total = np.linalg.norm(effort_vector(manip, applied_tau, applied_force), axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            share = np.where(total > 0, fb_norm / total, np.nan)
        sum_total = float(np.sum(total[reached] ** 2))
        rms = math.sqrt(float(np.sum(fb_norm[reached] ** 2)) / sum_total) if sum_total > 0 else None
        pose = self.qpos[:, -3:]
        d = pose - self.states.qpos[:, -3:]
        tracking = np.hypot(d[:, 0], d[:, 1]) + manip.platform_radius * np.abs(d[:, 2])
        if np.any(tracking > s.track_tol):
            off = tracking > s.track_tol
            self.warnings.append(
                f"{manip.name}: the timed replay left the trajectory by more than {s.track_tol} m at "
                f"{int(off.sum())} sample(s) (first: sample {int(np.argmax(off))}, {float(np.nanmax(tracking)):.3g} m)"
            )
        return TimedReplay(
            t=times,
            qpos=self.qpos,
            qvel=self.qvel,
            pose=pose,
            tracking_error=tracking,
            tau=applied_tau,
            force=applied_force,
            feedback_tau=fb.tau,
            feedback_force=fb.force,
            feedback_share=share,
            rms_feedback_share=rms,
            warnings=self.warnings,
            stable=stable,
        )
