"""Quasi-static replay: a forward MuJoCo simulation that follows the trajectory with position servos.

The servos' targets are the inverse-kinematic actuated angles (and, for redundant legs, the rail
positions) of each trajectory point. Between points every target moves along a smooth-step
(3s² − 2s³) in ``move_time``; then the targets are held for ``settle_time`` and the efforts the servos
exert (``actuator_force``), the pose actually reached and the full qpos are recorded. The wrench acts on
the platform throughout (``xfrc_applied`` at the platform's centre of mass, with the moment taken about P:
:func:`prrr.sim.model.platform_load`).

The servos are proportional–derivative without integral action, so the platform settles slightly off
the commanded pose under load (the compliance 1/kp times the effort); the efforts are exact at the
*reached* pose, which is where they should be compared with the analytic statics.

Failure is loud: any MuJoCo warning (``data.warning``) or a non-finite state ends the run with
``stable=False`` and the warning text; points not reached are NaN.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import mujoco
import mujoco.rollout
import numpy as np

from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription
from prrr.core.kinematics import LegSolution, inverse_kinematics, platform_points
from prrr.errors import ConfigError
from prrr.sim.model import build_model, joint_names, platform_load
from prrr.sim.settings import MODE_TOL, ReplaySettings
from prrr.sim.static_check import check_inputs, efforts_from_actuators

__all__ = ["ReplayResult", "replay", "reached_legs", "warning_text"]


class ReplayResult(NamedTuple):
    """What the replay measured at every trajectory point (NaN where it did not get there).

    Attributes:
        pose: pose reached after settling, shape (P, 3) [m, m, rad].
        tau: revolute servo torques, shape (P, 3) [N·m] (the torque the motor exerts on the proximal link).
        force: rail servo forces, shape (P, 3) [N]; 0 for legs without an actuated rail.
        qpos: model coordinates after settling, shape (P, nq).
        frames_qpos: subsampled qpos history for a video, shape (F, nq).
        warnings: MuJoCo warnings and failures, in words; empty when all went well.
        stable: no MuJoCo warning and a finite state throughout.
        rho: rail positions reached, shape (P, 3) [m] (the fixed value for legs without a rail).
        settled: |q̇| ≤ ``settle_tol`` at recording time, shape (P,) bool.
        same_mode: the reached configuration is the inverse-kinematic one of the working mode at the
            reached pose (actuated angles within :data:`~prrr.sim.settings.MODE_TOL`), shape (P,) bool;
            False where the simulated mechanism has changed working or assembly mode, where servo
            targets and geometry disagree.
        violation: largest loop-closure violation |C_i − (B_i + l2 n_i)| at recording time, shape (P,) [m].
        tracking_error: |Δx, Δy| + R·|Δφ| between reached and commanded pose, shape (P,) [m]; beyond
            ``track_tol`` the platform has left the line (servo compliance near a singularity, or a jump
            to another assembly mode).
    """

    pose: np.ndarray
    tau: np.ndarray
    force: np.ndarray
    qpos: np.ndarray
    frames_qpos: np.ndarray
    warnings: list[str]
    stable: bool
    rho: np.ndarray
    settled: np.ndarray
    same_mode: np.ndarray
    violation: np.ndarray
    tracking_error: np.ndarray


def warning_text(data: mujoco.MjData) -> list[str]:
    """Descriptions of the MuJoCo warnings raised so far (empty when none)."""
    out = []
    for name, kind in mujoco.mjtWarning.__members__.items():
        if kind == mujoco.mjtWarning.mjNWARNING:
            continue
        info = data.warning[int(kind)]
        if info.number:
            out.append(f"MuJoCo warning {name} raised {info.number} time(s) (last info {info.lastinfo})")
    return out


def replay(
    manip: Manipulator,
    poses: np.ndarray,
    rho: np.ndarray,
    wrench: np.ndarray,
    settings: ReplaySettings = ReplaySettings(),
    progress: Callable[[int, int], None] | None = None,
    inertia: MassDescription = MassDescription(),
) -> ReplayResult:
    """Follow the trajectory in MuJoCo with position servos, slowly, under the load.

    Args:
        manip: the manipulator.
        poses: platform poses, shape (P, 3) [m, m, rad].
        rho: full rail vectors per point, shape (P, 3) or (3,) [m].
        wrench: load on the platform [F_x, F_y, M_z], shape (P, 3) or (3,) [N, N, N·m]; the target
            point's wrench acts while moving towards it and settling there.
        settings: :class:`ReplaySettings`.
        progress: called as ``progress(done, total)`` after each point.
        inertia: the masses of the moving parts (the experiment's ``manipulator.inertia``).

    Returns:
        :class:`ReplayResult`.

    Raises:
        ValueError: inputs of the wrong shape (:func:`prrr.sim.static_check.check_inputs`).
        ConfigError: an unreachable trajectory point.
        SimulationError: the model does not compile.
    """
    poses, rho, wrench = check_inputs(manip, poses, rho, wrench)
    n = poses.shape[0]
    legs = inverse_kinematics(manip, poses, rho)
    if not np.all(legs.ok):
        raise ConfigError(f"replay: trajectory points {np.nonzero(~legs.ok)[0].tolist()} are unreachable")
    sim = _Simulation(manip, poses[0], rho[0], settings, inertia)
    # Targets: actuated angles unwrapped along the trajectory so that no servo is asked to turn by 2π.
    theta = np.unwrap(legs.theta, axis=0)
    theta += sim.data.ctrl[:3] - theta[0]  # start exactly at the keyframe's angles (differ by 2π·k at most)
    targets = np.concatenate([theta, rho[:, manip.redundant_index]], axis=1)  # (P, nu)
    rec = _Recorded.empty(n, sim.model.nq, sim.model.nu)
    steps = _StepCounts.of(settings)
    # The targets move along a smooth step 3a² − 2a³, a = j / steps.move (j = 1 … steps.move).
    a = np.arange(1, steps.move + 1) / steps.move
    blend = (a * a * (3.0 - 2.0 * a))[:, None]
    stable = True
    for k in range(n):
        sim.load = wrench[k]
        if k == 0:
            sim.data.ctrl[:] = targets[0]
            ok = sim.settle(steps.first, steps, settings.settle_tol)
        else:
            ctrl = (1.0 - blend) * targets[k - 1] + blend * targets[k]
            ok = sim.move(ctrl) and sim.settle(steps.settle, steps, settings.settle_tol)
        if not ok:
            stable = False
            sim.warnings.append(
                f"{manip.name}: simulation unstable while moving to / settling at point {k} "
                f"(pose {poses[k].tolist()}); later points are NaN"
            )
            break
        sim.record(k, rec, settings.settle_tol)
        if progress is not None:
            progress(k + 1, n)
    return _result(manip, poses, rho, sim, rec, stable, settings)


class _StepCounts(NamedTuple):
    """Step counts of a replay's phases, from :class:`ReplaySettings`' times (at least one step each).

    Attributes:
        move: steps to move the targets from one point to the next.
        settle: shortest hold at a point.
        first: hold at the first point, where the load is first applied.
        extra: one more hold while the point has not settled (a quarter of ``settle``).
        max_extra: most steps of extra holds at a point (0 when ``max_settle_time`` = ``settle_time``).
    """

    move: int
    settle: int
    first: int
    extra: int
    max_extra: int

    @classmethod
    def of(cls, s: ReplaySettings) -> _StepCounts:
        return cls(
            move=max(1, round(s.move_time / s.timestep)),
            settle=max(1, round(s.settle_time / s.timestep)),
            first=max(1, round(s.initial_settle_time / s.timestep)),
            extra=max(1, round(0.25 * s.settle_time / s.timestep)),
            max_extra=max(0, round((s.max_settle_time - s.settle_time) / s.timestep)),
        )


class _Recorded(NamedTuple):
    """What a replay records at each point after settling, filled in point by point (NaN until then).

    Attributes:
        pose: shape (P, 3) [m, m, rad]; effort: ``actuator_force``, shape (P, nu) [N·m or N];
        qpos: shape (P, nq); settled: shape (P,) bool; violation: largest loop-closure residual, (P,) [m].
    """

    pose: np.ndarray
    effort: np.ndarray
    qpos: np.ndarray
    settled: np.ndarray
    violation: np.ndarray

    @classmethod
    def empty(cls, n: int, nq: int, nu: int) -> _Recorded:
        return cls(
            pose=np.full((n, 3), np.nan),
            effort=np.full((n, nu), np.nan),
            qpos=np.full((n, nq), np.nan),
            settled=np.zeros(n, dtype=bool),
            violation=np.full(n, np.nan),
        )


#: The state a rollout starts from, and what it sets at each step of a move: the targets and the load.
_FULL_PHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS.value
_MOVE_CONTROLS = mujoco.mjtState.mjSTATE_CTRL.value | mujoco.mjtState.mjSTATE_XFRC_APPLIED.value


class _Simulation:
    """One replay's MuJoCo model and state, the load acting now, and what it has kept so far.

    Every step writes the load into the platform's row of ``xfrc_applied`` first (its moment about P
    moves with the centre of mass as the platform turns). Every ``frame_every``-th step's qpos is kept
    for the video, counted over the whole run so that frames are equally spaced in time.

    Attributes:
        model, data: the compiled model and its state, started at the ``home`` keyframe.
        load: the wrench [F_x, F_y, M_z] acting now, shape (3,) [N, N, N·m].
        steps: steps taken so far.
        frames: qpos of the keyframe and of every ``frame_every``-th step, each shape (nq,).
        warnings: MuJoCo warnings and failures, in words.
    """

    def __init__(
        self, manip: Manipulator, pose0: np.ndarray, rho0: np.ndarray, s: ReplaySettings, inertia: MassDescription
    ) -> None:
        kw = {"kp": s.kp, "kv": s.kv, "kp_rail": s.kp_rail, "kv_rail": s.kv_rail}
        self.model = build_model(manip, rho0, pose0, inertia, s.timestep, **kw)
        self.data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        self.body = self.model.body("platform").id
        self.xfrc = self.data.xfrc_applied[self.body]  # a view: the platform's row
        self.frame_every = max(1, round(s.frame_interval / s.timestep))
        self.load = np.zeros(3)
        self.steps = 0
        self.frames: list[np.ndarray] = [self.data.qpos.copy()]
        self.warnings: list[str] = []
        # With the platform's centre of mass at P the load's arm P − G is zero at every state (MuJoCo copies
        # xpos into xipos), so the platform's row of xfrc_applied stays as set and a move's steps can run in
        # MuJoCo's rollout, a frame at a time, instead of one Python call per step (about 40 % of a move).
        self.arm_free = bool(np.all(self.model.body_ipos[self.body] == 0.0))
        self._rollout = mujoco.rollout.Rollout(nthread=0)
        self._state = np.empty((1, mujoco.mj_stateSize(self.model, _FULL_PHYSICS)))
        self._warmstart = np.empty((1, self.model.nv))
        self._control = np.empty((1, self.frame_every, self.model.nu + self.data.xfrc_applied.size))

    def healthy(self) -> bool:
        """False (and the reason kept) on a MuJoCo warning or a non-finite state.

        Run after every call of mj_step at fixed targets and at every frame while the targets move, so
        before any point is recorded (each mj_step also checks qpos and qvel itself: a non-finite or huge
        value raises its BADQPOS / BADQVEL warning).
        """
        data = self.data
        if data.warning.number.any() or not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()):
            self.warnings.extend(warning_text(data) or ["non-finite MuJoCo state"])
            return False
        return True

    def advance(self, nstep: int) -> bool:
        """Step nstep times at fixed targets, keeping frames; False on a warning or a non-finite state.

        MuJoCo takes the steps up to the next frame in one call, so the load's arm P − G is that of the
        call's first state: at fixed targets the platform barely turns within a frame.
        """
        model, data, every = self.model, self.data, self.frame_every
        done = 0
        while done < nstep:
            chunk = min(nstep - done, every - self.steps % every)
            platform_load(model, data, self.load, self.body, out=self.xfrc)
            mujoco.mj_step(model, data, nstep=chunk)
            done += chunk
            self.steps += chunk
            if self.steps % every == 0:
                self.frames.append(data.qpos.copy())
            if not self.healthy():
                return False
        return True

    def move(self, ctrl: np.ndarray) -> bool:
        """One step per row of ``ctrl`` (the targets at each step, shape (steps, nu)).

        Checked (:meth:`healthy`) at every frame kept and at the end: a warning raised on the way stops
        the replay there. With the arm P − G zero (``arm_free``) the steps between frames are one rollout
        (:meth:`_roll`), the same states bit for bit; else one ``mj_step`` per row (:meth:`_move_stepwise`).
        """
        if not self.arm_free:
            return self._move_stepwise(ctrl)
        if not self.healthy():  # a rollout clears MuJoCo's warning counters: none may be pending
            return False
        platform_load(self.model, self.data, self.load, self.body, out=self.xfrc)
        every, done = self.frame_every, 0
        while done < len(ctrl):
            n = min(len(ctrl) - done, every - self.steps % every)
            self._roll(ctrl[done : done + n])
            done += n
            self.steps += n
            if self.steps % every == 0:
                self.frames.append(self.data.qpos.copy())
                if not self.healthy():
                    return False
        return self.healthy()

    def _roll(self, ctrl: np.ndarray) -> None:
        """``len(ctrl)`` steps (at most ``frame_every``) in one MuJoCo rollout from the current state, its
        warm start and ``xfrc_applied`` as they are, the targets of each step a row of ``ctrl``; the rollout
        stops at a MuJoCo warning. Leaves ``data`` as ``mj_step`` after each row would."""
        model, data, n = self.model, self.data, len(ctrl)
        mujoco.mj_getState(model, data, self._state[0], _FULL_PHYSICS)
        self._warmstart[0] = data.qacc_warmstart
        self._control[0, :n, : model.nu] = ctrl
        self._control[0, :n, model.nu :] = data.xfrc_applied.reshape(-1)
        self._rollout.rollout(
            model,
            data,
            self._state,
            self._control[:, :n],
            control_spec=_MOVE_CONTROLS,
            initial_warmstart=self._warmstart,
            nstep=n,
        )

    def _move_stepwise(self, ctrl: np.ndarray) -> bool:
        """:meth:`move` one ``mj_step`` at a time, the load's moment about G updated before each (the loop
        is the replay's hot path, so what it reads is bound to locals once)."""
        model, data, load, body, xfrc = self.model, self.data, self.load, self.body, self.xfrc
        every, frames, steps = self.frame_every, self.frames, self.steps
        for row in ctrl:
            data.ctrl[:] = row
            platform_load(model, data, load, body, out=xfrc)
            mujoco.mj_step(model, data)
            steps += 1
            if steps % every == 0:
                frames.append(data.qpos.copy())
                if not self.healthy():
                    self.steps = steps
                    return False
        self.steps = steps
        return self.healthy()

    def settle(self, nstep: int, steps: _StepCounts, tol: float) -> bool:
        """Hold the targets nstep steps, then in ``steps.extra`` more until |q̇| ≤ ``tol`` or ``steps.max_extra``."""
        ok = self.advance(nstep)
        extra = 0
        while ok and extra < steps.max_extra and float(np.max(np.abs(self.data.qvel))) > tol:
            ok = self.advance(steps.extra)
            extra += steps.extra
        return ok

    def record(self, k: int, rec: _Recorded, tol: float) -> None:
        """Record point k: efforts, qpos, pose, whether |q̇| ≤ ``tol``, the loop-closure violation."""
        model, data = self.model, self.data
        # mj_step leaves actuator_force of the last step's state; recompute at the current state.
        mujoco.mj_forward(model, data)
        rec.effort[k] = data.actuator_force
        rec.qpos[k] = data.qpos
        rec.pose[k] = data.qpos[model.nq - 3 :]
        rec.settled[k] = float(np.max(np.abs(data.qvel))) <= tol
        eq = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        rec.violation[k] = float(np.max(np.abs(data.efc_pos[: data.nefc][eq])))


def _result(
    manip: Manipulator,
    poses: np.ndarray,
    rho: np.ndarray,
    sim: _Simulation,
    rec: _Recorded,
    stable: bool,
    s: ReplaySettings,
) -> ReplayResult:
    """The :class:`ReplayResult` of a run, with a warning for each kind of point that went astray."""
    n = poses.shape[0]
    eff = efforts_from_actuators(manip, rec.effort)
    rho_reached = np.tile(rho[0], (n, 1))
    names = [sim.model.joint(j).name for j in range(sim.model.njnt)]
    for leg in manip.redundant_legs:
        rho_reached[:, leg - 1] = rec.qpos[:, names.index(f"rho{leg}")]
    warnings = sim.warnings
    reached = np.all(np.isfinite(rec.qpos), axis=1)
    settled = rec.settled
    if not np.all(settled[reached]):
        warnings.append(
            f"{manip.name}: {int(np.sum(~settled[reached]))} point(s) not settled to |qvel| <= {s.settle_tol} "
            f"within {s.max_settle_time} s (first: point {int(np.argmin(settled | ~reached))})"
        )
    _, same = _reached(manip, rec.qpos, rec.pose, rho_reached)
    dpose = rec.pose - poses
    tracking = np.hypot(dpose[:, 0], dpose[:, 1]) + manip.platform_radius * np.abs(dpose[:, 2])
    off = reached & ~(tracking <= s.track_tol)
    if np.any(off):
        warnings.append(
            f"{manip.name}: the platform left the line by more than {s.track_tol} m at {int(np.sum(off))} "
            f"point(s) (first: point {int(np.argmax(off))}, {float(tracking[np.argmax(off)]):.3g} m)"
        )
    if not np.all(same[reached]):
        warnings.append(
            f"{manip.name}: the simulated mechanism left working mode {manip.working_mode} at "
            f"{int(np.sum(~same[reached]))} point(s) (first: point {int(np.argmin(same | ~reached))}); "
            "its efforts there are not those of the analysed configuration"
        )
    return ReplayResult(
        pose=rec.pose,
        tau=eff.tau,
        force=eff.force,
        qpos=rec.qpos,
        frames_qpos=np.array(sim.frames),
        warnings=warnings,
        stable=stable,
        rho=rho_reached,
        settled=settled,
        same_mode=same,
        violation=rec.violation,
        tracking_error=tracking,
    )


def reached_legs(manip: Manipulator, result: ReplayResult) -> tuple[LegSolution, np.ndarray]:
    """The leg configuration the simulation actually reached, as a :class:`prrr.core.kinematics.LegSolution`.

    Built from the recorded qpos (θ_i and the distal directions θ_i + β_i), not from inverse kinematics,
    so that it stays right when the simulated mechanism has left the working mode (for instance after
    crossing a singularity). ``r`` and ``C`` are the platform vertices of the reached pose.

    Returns:
        (legs, same_mode): the LegSolution, batch shape (P,), and a bool mask (P,) telling where the
        reached configuration is the inverse-kinematic one of the manipulator's working mode at the
        reached pose (actuated angles within :data:`prrr.sim.settings.MODE_TOL`).
    """
    return _reached(manip, result.qpos, result.pose, result.rho)


def _reached(manip: Manipulator, q: np.ndarray, pose: np.ndarray, rho: np.ndarray) -> tuple[LegSolution, np.ndarray]:
    """:func:`reached_legs` from the recorded qpos (P, nq), poses (P, 3) and rails (P, 3)."""
    names = joint_names(manip)
    theta = np.stack([q[:, names.index(f"theta{i}")] for i in (1, 2, 3)], axis=-1)
    beta = np.stack([q[:, names.index(f"beta{i}")] for i in (1, 2, 3)], axis=-1)
    A = manip.rail_points(rho)
    e = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    B = A + manip.l1[:, None] * e
    n = np.stack([np.cos(theta + beta), np.sin(theta + beta)], axis=-1)
    C, r = platform_points(manip, pose)
    d = np.linalg.norm(C - A, axis=-1)
    finite = np.all(np.isfinite(q), axis=1)
    legs = LegSolution(np.arctan2(np.sin(theta), np.cos(theta)), A, B, C, n, r, d, np.repeat(finite[:, None], 3, 1))
    with np.errstate(invalid="ignore"):
        ik = inverse_kinematics(manip, np.where(finite[:, None], pose, 0.0), np.where(finite[:, None], rho, 0.0))
        diff = np.abs(np.angle(np.exp(1j * (ik.theta - legs.theta))))
        same = finite & ik.ok & np.all(diff < MODE_TOL, axis=1)
    return legs, same
