"""MuJoCo checks of a study variant, as typed results (run for a study by :mod:`prrr.study.checks`).

- :class:`StaticCheck` (:func:`static_check`): efforts recovered from MuJoCo's equations of motion at
  the analytic configuration, against the analytic efforts.
- :class:`ReplayCheck` (:func:`replay_check`): the quasi-static forward simulation against the analytic
  efforts *of the configuration MuJoCo actually reached* (its pose, rails and elbows, even where it left
  the working mode or the line). This is the one definition of the replay error, used by the pipeline
  and tested: per point ‖e_sim − e_ref‖∞ / ‖e_ref‖∞ over the revolute torques and, times the
  characteristic length L, the rail forces; compared over the settled points with cond(J_x) ≤ cond_max.
  Where the simulated platform left the line or the working mode is counted and reported separately:
  that is the mechanism failing to do what the analysis assumes, not a disagreement of the two
  computations.
- :class:`DynamicsCheck` (:func:`dynamics_check`): efforts including inertia along a timed traversal, by
  MuJoCo at the exact states (its :class:`TimedCheck`), and how far they are from the static ones.
- :class:`TimedCheck` (:func:`timed_check`): the moving machine judged by MuJoCo: its inverse dynamics at
  the exact states of the timed motion against the analytic efforts with inertia, and the forward
  replay in time driven by them (tracking error, the feedback's share of the efforts).
- :class:`SimChecks` (:func:`prrr.study.checks.simulate_variant`): the checks of one variant, each None
  when it did not run, with the message of a check that failed.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from prrr.core.dynamics import ActuatorEfforts
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription
from prrr.core.singularity import Thresholds, indicators
from prrr.core.statics import Efforts, efforts
from prrr.sim.model import build_model
from prrr.sim.replay import ReplayResult, reached_legs
from prrr.sim.settings import REPLAY_TOL, STATIC_TOL, TIMED_TOL, TRACK_TOL, TimedReplaySettings
from prrr.sim.static_check import static_efforts
from prrr.sim.timed import ExactStates, TimedReplay, effort_vector, inverse_dynamics_at, timed_replay

__all__ = [
    "CHECKS",
    "StaticCheck",
    "ReplayCheck",
    "DynamicsCheck",
    "TimedCheck",
    "SimChecks",
    "static_check",
    "replay_check",
    "dynamics_check",
    "timed_check",
]

#: The checks, in the order they run and are reported.
CHECKS = ("static", "replay", "dynamics")


class StaticCheck(NamedTuple):
    """MuJoCo's static efforts at the analytic configuration, against the analytic ones.

    Attributes:
        tau: revolute torques from MuJoCo, shape (P, 3) [N·m].
        force: rail forces from MuJoCo, shape (P, 3) [N]; 0 for legs without an actuated rail.
        error: per point, max over the six efforts of |e_mj − e| / max(1, |e|) (efforts in N·m and N,
            so the scale is 1 N·m or 1 N), shape (P,); NaN where an effort is not finite.
        max_error: largest ``error`` over the points compared (None when none is).
        max_error_at_x: platform x of that point [m] (the first point's when none is compared).
        points_compared: points where every effort is finite.
        tolerance: :data:`~prrr.sim.settings.STATIC_TOL`.
        within_tolerance: some point was compared and every compared ``error`` is at most ``tolerance``.
    """

    tau: np.ndarray
    force: np.ndarray
    error: np.ndarray
    max_error: float | None
    max_error_at_x: float
    points_compared: int
    tolerance: float
    within_tolerance: bool


class ReplayCheck(NamedTuple):
    """The quasi-static replay against the analytic efforts of the configuration it reached.

    Attributes:
        replay: what the simulation measured (reached pose, rails, efforts, qpos, frames, flags).
        x: platform x of the commanded poses, shape (P,) [m] (where the ``*_at_x`` fields point).
        theta: actuated angles reached (from the recorded qpos), shape (P, 3) [rad] in (−π, π].
        tau_ref: analytic revolute torques of the reached configuration, shape (P, 3) [N·m].
        force_ref: analytic rail forces there, shape (P, 3) [N]; 0 for legs without a rail.
        cond: cond of the dimensionless J_x of the reached configuration, shape (P,).
        rel_error: per point ‖e_sim − e_ref‖∞ / ‖e_ref‖∞ over the torques and L × the rail forces,
            shape (P,); NaN where the replay did not get there.
        compared: points in the comparison (finite, settled, cond ≤ ``cond_max``), shape (P,) bool.
        off_line: points where the tracking error exceeds ``track_tol``, shape (P,) bool.
        points_compared: number of ``compared`` points.
        max_rel_error: largest ``rel_error`` over the compared points (None when none is).
        max_rel_error_at_x: platform x of that point [m] (None when none is).
        tolerance: :data:`~prrr.sim.settings.REPLAY_TOL`.
        within_tolerance: some point was compared and every compared ``rel_error`` is at most ``tolerance``.
        near_singular_points_not_compared: finite points left out because cond > ``cond_max``.
        near_singular_max_rel_error: largest ``rel_error`` among those (None when none).
        unsettled_points: points that did not settle (left out of the comparison).
        mode_changes: points where the simulated mechanism was not in the analysed working mode.
        max_tracking_error: largest tracking error [m] (None when no point was reached).
        off_line_points: number of ``off_line`` points.
        first_off_line_x: platform x of the first of them [m] (None when none).
        track_tol: tracking tolerance used [m].
        cond_max: conditioning bound of a compared point.
    """

    replay: ReplayResult
    x: np.ndarray
    theta: np.ndarray
    tau_ref: np.ndarray
    force_ref: np.ndarray
    cond: np.ndarray
    rel_error: np.ndarray
    compared: np.ndarray
    off_line: np.ndarray
    points_compared: int
    max_rel_error: float | None
    max_rel_error_at_x: float | None
    tolerance: float
    within_tolerance: bool
    near_singular_points_not_compared: int
    near_singular_max_rel_error: float | None
    unsettled_points: int
    mode_changes: int
    max_tracking_error: float | None
    off_line_points: int
    first_off_line_x: float | None
    track_tol: float
    cond_max: float

    @property
    def points_left_out(self) -> int:
        """Trajectory points not in the comparison (unsettled, near-singular, or not reached)."""
        return int(self.compared.size - self.points_compared)

    def problems(self) -> list[str]:
        """One sentence per thing that went wrong in the replay, each starting ``MuJoCo replay``."""
        rr = self.replay

        def first(mask: np.ndarray) -> str:
            return f"first at x = {self.x[int(np.argmax(mask))]:.4g} m"

        out = []
        if not rr.stable:
            out.append(f"MuJoCo replay went unstable: {'; '.join(rr.warnings) or 'non-finite state'}")
        if self.unsettled_points:
            out.append(
                f"MuJoCo replay did not settle at {self.unsettled_points} point(s) ({first(~rr.settled)}); "
                "they are left out of the comparison"
            )
        if self.off_line_points:
            out.append(
                f"MuJoCo replay left the line by more than {self.track_tol:g} m at {self.off_line_points} "
                f"point(s) ({first(self.off_line)}, up to {self.max_tracking_error:.3g} m)"
            )
        if self.mode_changes:
            out.append(
                f"MuJoCo replay left the working mode at {self.mode_changes} point(s) ({first(~rr.same_mode)}); "
                "its efforts there are compared with those of the configuration it reached"
            )
        if self.points_compared and not self.within_tolerance:
            out.append(
                f"MuJoCo replay disagrees with the statics: relative error {self.max_rel_error:.3g} at "
                f"x = {self.max_rel_error_at_x:.4g} m (tolerance {self.tolerance:g})"
            )
        if not self.points_compared:
            out.append(
                f"MuJoCo replay compared no point with the statics (none settled with cond(J_x) <= {self.cond_max:g})"
            )
        return out


class DynamicsCheck(NamedTuple):
    """Efforts with inertia along the timed traversal, judged by MuJoCo, and how far they are from the static ones.

    MuJoCo's inverse dynamics runs at the exact states of the motion (:func:`prrr.sim.timed.exact_states`:
    q, q̇, q̈ from the analytic rates), so it agrees with the analytic efforts with inertia to round-off
    (:attr:`timed`), and drives the forward replay in time.

    Attributes:
        tau: MuJoCo's revolute torques with inertia, shape (P, 3) [N·m].
        force: its rail forces with inertia, shape (P, 3) [N].
        difference: per point max |τ_dyn − τ| over the revolute actuators (τ the statics), shape (P,) [N·m].
        traversal_time: time to run through the trajectory [s].
        max_abs_difference_from_static: largest ``difference`` [N·m].
        max_abs_difference_at_x: platform x of that point [m].
        median_abs_difference_from_static: median of ``difference`` [N·m].
        median_rel_difference_from_static: median of ``difference`` / max |τ| over the regular points
            (None when no point is regular).
        timed: MuJoCo against the analytic efforts with inertia, and the forward replay (:class:`TimedCheck`).
    """

    tau: np.ndarray
    force: np.ndarray
    difference: np.ndarray
    traversal_time: float
    max_abs_difference_from_static: float
    max_abs_difference_at_x: float
    median_abs_difference_from_static: float
    median_rel_difference_from_static: float | None
    timed: TimedCheck

    def problems(self) -> list[str]:
        """The judge's disagreements (:meth:`TimedCheck.problems`)."""
        return self.timed.problems()


class SimChecks(NamedTuple):
    """The MuJoCo checks of one variant: each None when it did not run or failed.

    Attributes:
        static, replay, dynamics: the checks' results.
        static_error, replay_error, dynamics_error: the message of a check that failed in MuJoCo
            (a model that does not compile, for instance), else None.
    """

    static: StaticCheck | None = None
    replay: ReplayCheck | None = None
    dynamics: DynamicsCheck | None = None
    static_error: str | None = None
    replay_error: str | None = None
    dynamics_error: str | None = None

    def ran(self) -> list[tuple[str, StaticCheck | ReplayCheck | DynamicsCheck | None, str | None]]:
        """(name, result, error) of every check that ran, succeeded or failed, in :data:`CHECKS` order."""
        out = []
        for name in CHECKS:
            result, error = getattr(self, name), getattr(self, f"{name}_error")
            if result is not None or error is not None:
                out.append((name, result, error))
        return out

    def problems(self) -> list[str]:
        """One sentence per failed check and per replay problem, each starting ``MuJoCo <check>``."""
        out = [f"MuJoCo {name} failed: {error}" for name, _, error in self.ran() if error is not None]
        out += self.replay.problems() if self.replay is not None else []
        return out + (self.dynamics.problems() if self.dynamics is not None else [])


def static_check(
    manip: Manipulator,
    poses: np.ndarray,
    rho: np.ndarray,
    wrench: np.ndarray,
    analytic: Efforts,
    inertia: MassDescription = MassDescription(),
) -> StaticCheck:
    """MuJoCo's static efforts at (poses, rho) under ``wrench`` against the ``analytic`` ones.

    Args:
        poses: shape (P, 3) [m, m, rad]; rho: full rail vectors, shape (P, 3) [m].
        wrench: shape (3,) or (P, 3) [N, N, N·m].
        analytic: :func:`prrr.core.statics.efforts` at the same configuration.
        inertia: the model's masses (the experiment's ``manipulator.inertia``; statics must not depend on it).

    Returns:
        :class:`StaticCheck`.
    """
    mj = static_efforts(manip, poses, rho, np.broadcast_to(wrench, poses.shape), inertia=inertia)
    x = poses[:, 0]
    err = np.concatenate(
        [
            np.abs(mj.tau - analytic.tau) / np.maximum(1.0, np.abs(analytic.tau)),
            np.abs(mj.force - analytic.force) / np.maximum(1.0, np.abs(analytic.force)),
        ],
        axis=1,
    )
    finite = np.isfinite(err).all(axis=1)
    per_point = np.where(finite, err.max(axis=1, initial=0.0, where=np.isfinite(err)), np.nan)
    i = int(np.nanargmax(per_point)) if finite.any() else 0
    return StaticCheck(
        tau=mj.tau,
        force=mj.force,
        error=per_point,
        max_error=float(per_point[i]) if finite.any() else None,
        max_error_at_x=float(x[i]),
        points_compared=int(finite.sum()),
        tolerance=STATIC_TOL,
        within_tolerance=bool(finite.any() and np.nanmax(per_point) <= STATIC_TOL),
    )


def replay_check(
    manip: Manipulator,
    result: ReplayResult,
    poses: np.ndarray,
    wrench: np.ndarray,
    thresholds: Thresholds,
    length: float,
    track_tol: float = TRACK_TOL,
) -> ReplayCheck:
    """The replay's efforts against the analytic efforts of the configuration it reached (see the module).

    Args:
        result: :func:`prrr.sim.replay.replay` along ``poses``.
        poses: the commanded poses, shape (P, 3) [m, m, rad] (their x locates the points).
        wrench: the load of the replay, shape (3,) or (P, 3) [N, N, N·m].
        thresholds: ``cond_max`` bounds the compared points.
        length: characteristic length L [m] that makes rail forces comparable with torques.
        track_tol: tracking error [m] beyond which a point is off the line.
    """
    x = poses[:, 0]
    rr = result
    with np.errstate(all="ignore"):
        legs, _ = reached_legs(manip, rr)
        ref = efforts(manip, legs, wrench)
        cond = indicators(manip, legs, thresholds).cond
        sim = np.concatenate([rr.tau, length * rr.force], axis=1)
        target = np.concatenate([ref.tau, length * ref.force], axis=1)
        scale = np.max(np.abs(target), axis=1)
        rel = np.max(np.abs(sim - target), axis=1) / np.maximum(scale, 1e-12)
    cond_max = thresholds.cond_max
    regular_cond = cond <= cond_max
    compared = np.isfinite(rel) & regular_cond & rr.settled
    near = np.isfinite(rel) & ~regular_cond
    i = int(np.nanargmax(np.where(compared, rel, -1.0))) if compared.any() else 0
    off = rr.tracking_error > track_tol
    track_finite = np.isfinite(rr.tracking_error)
    return ReplayCheck(
        replay=rr,
        x=x,
        theta=legs.theta,
        tau_ref=ref.tau,
        force_ref=ref.force,
        cond=cond,
        rel_error=rel,
        compared=compared,
        off_line=off,
        points_compared=int(compared.sum()),
        max_rel_error=float(rel[i]) if compared.any() else None,
        max_rel_error_at_x=float(x[i]) if compared.any() else None,
        tolerance=REPLAY_TOL,
        within_tolerance=bool(compared.any() and rel[compared].max() <= REPLAY_TOL),
        near_singular_points_not_compared=int(np.count_nonzero(near)),
        near_singular_max_rel_error=float(np.nanmax(rel[~regular_cond])) if near.any() else None,
        unsettled_points=int(np.count_nonzero(~rr.settled)),
        mode_changes=int(np.count_nonzero(~rr.same_mode)),
        max_tracking_error=float(np.nanmax(rr.tracking_error)) if track_finite.any() else None,
        off_line_points=int(np.count_nonzero(off)),
        first_off_line_x=float(x[np.argmax(off)]) if off.any() else None,
        track_tol=float(track_tol),
        cond_max=float(cond_max),
    )


def dynamics_check(
    manip: Manipulator,
    inertia: MassDescription,
    poses: np.ndarray,
    rho: np.ndarray,
    wrench: np.ndarray,
    times: np.ndarray,
    states: ExactStates,
    analytic: ActuatorEfforts,
    static: Efforts,
    singular: np.ndarray,
    settings: TimedReplaySettings = TimedReplaySettings(),
    arriving: ActuatorEfforts | None = None,
) -> DynamicsCheck:
    """MuJoCo's inverse dynamics at the exact states of the timed motion against the analytic efforts with
    inertia (:func:`timed_check`, with its forward replay), and those against the static efforts.

    Args:
        manip: the manipulator; inertia: its masses (the experiment's ``manipulator.inertia``).
        poses: shape (P, 3); rho: full rails, shape (P, 3) [m]; wrench: shape (3,) or (P, 3).
        times: the samples' times (P,) [s]; states: :func:`prrr.sim.timed.exact_states` there.
        analytic: the analytic efforts with inertia; static: the static efforts; singular: near-singular
            points, shape (P,) bool, left out of the relative median.
        settings: the forward replay's (its gains and step build the model).
        arriving: the efforts with each sample's arriving acceleration, where it jumps there
            (:func:`prrr.sim.timed.timed_replay`); None: none jumps.
    """
    model = build_model(
        manip, rho[0], poses[0], inertia, settings.timestep,
        kp=settings.kp, kv=settings.kv, kp_rail=settings.kp_rail, kv_rail=settings.kv_rail,
    )  # fmt: skip
    timed = timed_check(model, manip, times, states, analytic, wrench, settings, arriving)
    with np.errstate(all="ignore"):
        per_point = np.max(np.abs(timed.tau - static.tau), axis=1)
        scale = np.max(np.abs(static.tau), axis=1)
    regular = ~singular & np.isfinite(per_point)
    finite = np.isfinite(per_point)
    i = int(np.argmax(np.where(finite, per_point, -np.inf))) if finite.any() else 0
    return DynamicsCheck(
        tau=timed.tau,
        force=timed.force,
        difference=per_point,
        traversal_time=float(times[-1] - times[0]),
        max_abs_difference_from_static=float(per_point[i]) if finite.any() else math.nan,
        max_abs_difference_at_x=float(poses[i, 0]),
        median_abs_difference_from_static=float(np.nanmedian(per_point)) if finite.any() else math.nan,
        median_rel_difference_from_static=(
            float(np.median(per_point[regular] / scale[regular])) if regular.any() else None
        ),
        timed=timed,
    )


class TimedCheck(NamedTuple):
    """The moving machine judged by MuJoCo (:mod:`prrr.sim.timed`).

    Attributes:
        tau: MuJoCo's revolute torques at the exact states, shape (P, 3) [N·m].
        force: its rail forces there, shape (P, 3) [N]; 0 for legs without an actuated rail.
        rel_error: per sample ‖e_mj − e‖∞ / ‖e‖∞ over the efforts of :func:`prrr.sim.timed.effort_vector`
            (e the analytic efforts with inertia), shape (P,); NaN where either is not finite.
        points_compared: samples where both are finite.
        max_rel_error: largest ``rel_error`` (None when no sample is compared).
        max_rel_error_at_x: platform x of that sample [m] (None when none is).
        tolerance: :data:`~prrr.sim.settings.TIMED_TOL`.
        within_tolerance: some sample was compared and every ``rel_error`` compared is at most ``tolerance``.
        replay: the forward replay in time.
        max_tracking_error: its largest tracking error [m] (None when no sample was reached).
        off_track_points: samples whose tracking error exceeds ``track_tol``.
        track_tol: that bound [m].
        rms_feedback_share: the replay's RMS share of the feedback in the efforts (None when none applied).
        feedback_tol: the largest share that confirms the analytic efforts.
    """

    tau: np.ndarray
    force: np.ndarray
    rel_error: np.ndarray
    points_compared: int
    max_rel_error: float | None
    max_rel_error_at_x: float | None
    tolerance: float
    within_tolerance: bool
    replay: TimedReplay
    max_tracking_error: float | None
    off_track_points: int
    track_tol: float
    rms_feedback_share: float | None
    feedback_tol: float

    def problems(self) -> list[str]:
        """One sentence per disagreement, each starting ``MuJoCo inverse dynamics`` or ``MuJoCo timed replay``."""
        rr, out = self.replay, []
        if not self.points_compared:
            out.append("MuJoCo inverse dynamics compared no sample with the analytic efforts (none finite)")
        elif not self.within_tolerance:
            out.append(
                f"MuJoCo inverse dynamics disagrees with the analytic efforts with inertia: relative error "
                f"{self.max_rel_error:.3g} at x = {self.max_rel_error_at_x:.4g} m (tolerance {self.tolerance:g})"
            )
        if not rr.stable:
            out.append(f"MuJoCo timed replay went unstable: {'; '.join(rr.warnings) or 'non-finite state'}")
        if self.off_track_points:
            first = float(rr.pose[int(np.argmax(rr.tracking_error > self.track_tol)), 0])
            out.append(
                f"MuJoCo timed replay left the trajectory by more than {self.track_tol:g} m at "
                f"{self.off_track_points} sample(s) (first at x = {first:.4g} m, up to {self.max_tracking_error:.3g} m)"
            )
        if self.rms_feedback_share is not None and self.rms_feedback_share > self.feedback_tol:
            out.append(
                f"MuJoCo timed replay needed the servos' feedback for {100 * self.rms_feedback_share:.3g} % of the "
                f"efforts (RMS; at most {100 * self.feedback_tol:g} % confirms the analytic efforts)"
            )
        return out


def timed_check(
    model: mujoco.MjModel,
    manip: Manipulator,
    times: np.ndarray,
    states: ExactStates,
    analytic: ActuatorEfforts,
    wrench: np.ndarray,
    settings: TimedReplaySettings = TimedReplaySettings(),
    arriving: ActuatorEfforts | None = None,
) -> TimedCheck:
    """MuJoCo's inverse dynamics at the exact states against ``analytic``, and the forward replay driven by it.

    Args:
        model: the machine's model with the analysis' masses, built with the settings' timestep and gains.
        times: the samples' times, shape (P,) [s]; states: :func:`prrr.sim.timed.exact_states` there.
        analytic: the analytic efforts with inertia there (tau, force (P, 3) each), the replay's feed-forward.
        wrench: load about P, shape (3,) or (P, 3) [N, N, N·m].
        settings: the replay's; arriving: as :func:`prrr.sim.timed.timed_replay`'s.
    """
    mj = inverse_dynamics_at(model, manip, states, wrench)
    with np.errstate(all="ignore"):
        ours = effort_vector(manip, analytic.tau, analytic.force)
        diff = np.max(np.abs(effort_vector(manip, mj.tau, mj.force) - ours), axis=1)
        rel = diff / np.maximum(np.max(np.abs(ours), axis=1), np.finfo(float).tiny)
    compared = np.isfinite(rel)
    i = int(np.argmax(np.where(compared, rel, -1.0)))
    x = states.qpos[:, -3]
    rr = timed_replay(model, manip, times, states, analytic, wrench, settings, arriving)
    reached = np.isfinite(rr.tracking_error)
    off = reached & (rr.tracking_error > settings.track_tol)
    return TimedCheck(
        tau=mj.tau,
        force=mj.force,
        rel_error=rel,
        points_compared=int(compared.sum()),
        max_rel_error=float(rel[i]) if compared.any() else None,
        max_rel_error_at_x=float(x[i]) if compared.any() else None,
        tolerance=TIMED_TOL,
        within_tolerance=bool(compared.any() and rel[compared].max() <= TIMED_TOL),
        replay=rr,
        max_tracking_error=float(np.max(rr.tracking_error[reached])) if reached.any() else None,
        off_track_points=int(off.sum()),
        track_tol=settings.track_tol,
        rms_feedback_share=rr.rms_feedback_share,
        feedback_tol=settings.feedback_tol,
    )
