"""Typed results of a study: one variant along the trajectory, its summary, and all variants of an experiment.

A variant's analysis (:class:`VariantAnalysis`) is what its MuJoCo checks compare with; the study then
builds one :class:`VariantResult` by keyword (:func:`prrr.study.variant.run_variant`) and passes it on,
read-only, to the outputs. :meth:`VariantResult.summary` gives its figures as a :class:`VariantSummary`,
from which ``summary.json`` and a sweep's rows are made.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from prrr.config.experiment import Experiment, Variant
from prrr.core.clearance import link_clearance
from prrr.core.constraints import Violations
from prrr.core.kinematics import LegSolution
from prrr.core.rails import rail_motion
from prrr.core.singularity import TYPE_II, Indicators, sign_changes
from prrr.core.statics import Efforts
from prrr.optim.base import OptimResult
from prrr.optim.dynamic_terms import time_weights
from prrr.optim.time_optimal import NoTraversal
from prrr.sim.checks import SimChecks
from prrr.study.fastest import Fastest
from prrr.study.timed import TimedAnalysis

__all__ = [
    "Crossings",
    "TradeoffRow",
    "VariantAnalysis",
    "VariantResult",
    "VariantSummary",
    "StudyResult",
    "find_crossings",
]


#: A fastest traversal that asks more than 1 + this of a limit between its samples gets a note (MuJoCo's 0.5 %).
BETWEEN_TOL = 0.005
#: Rail steps up to this much beyond the followable step are round-off of a followable step, not a jump [m].
STEP_TOLERANCE = 1e-9


class Crossings(NamedTuple):
    """Where det J_x changes sign between consecutive points of a schedule, and why.

    A sign change between points p and p + 1 is a Type II crossing: the platform passes through a
    Type II singularity between the two samples, whatever cond J_x says at them; both rows are flagged.
    Unless the rails jump there: a redundant rail moves by more than a rail follows between the two
    points (:attr:`prrr.config.specs.OptimizerSpec.rail_step`: the method's own bound, the path
    optimiser's ``max_rail_step``, else :data:`prrr.optim.base.RAIL_STEP`), as a per-point optimum may,
    switching between assembly regions; then the sign change is the jump's.

    Attributes:
        at: shape (c,) int: det J_x changes sign between points ``at[j]`` and ``at[j] + 1``.
        jump: shape (c,) bool: the rails jump between those points (not a crossing by the motion).
    """

    at: np.ndarray
    jump: np.ndarray

    def rows(self, n: int, jumps: bool = False) -> np.ndarray:
        """Points on either side of a crossing (``jumps`` False) or of a rail jump (True), shape (n,) bool."""
        out = np.zeros(n, dtype=bool)
        i = self.at[self.jump == jumps]
        out[i] = True
        out[i + 1] = True
        return out


def find_crossings(variant: Variant, poses: np.ndarray, rho: np.ndarray, det: np.ndarray) -> Crossings:
    """The sign changes of ``det`` (det J_x, shape (P,)) along ``poses`` (P, 3) with full rails ``rho`` (P, 3) [m]."""
    flips = sign_changes(det, poses[:, 0]).index
    k = variant.manipulator.redundant_index
    step = np.max(np.abs(rho[flips + 1][:, k] - rho[flips][:, k]), axis=-1, initial=0.0)
    return Crossings(flips, step > variant.optimizer.rail_step + STEP_TOLERANCE)


def _flagged(indicators: Indicators, crossings: Crossings) -> np.ndarray:
    """Near-singular (Type I or II) points, or on either side of a Type II crossing, shape (P,) bool."""
    return (indicators.kind != 0) | crossings.rows(len(indicators.kind))


class VariantAnalysis(NamedTuple):
    """What the analytic core says of one variant along the trajectory (P points), which its MuJoCo checks test.

    Attributes:
        variant: the variant (name, manipulator, optimiser settings).
        poses: shape (P, 3) [m, m, rad]; wrench: applied wrench, shape (3,) [N, N, N·m].
        rho: full rail vectors, shape (P, 3) [m] (0 for legs without a rail).
        legs: inverse kinematics at (poses, rho); efforts: actuator efforts there.
        objective: τᵀτ of the experiment's objective, shape (P,).
        indicators: singularity indicators, with the classification.
        violations: the variant's ``constraints`` at its rails; None when it sets no limit.
        timed: the schedule moving along the timed trajectory; None without ``trajectory.timing``.
        fastest: under ``time_optimal``, the schedule's fastest traversal (``timed`` moves along it); else None.
    """

    variant: Variant
    poses: np.ndarray
    wrench: np.ndarray
    rho: np.ndarray
    legs: LegSolution
    efforts: Efforts
    objective: np.ndarray
    indicators: Indicators
    violations: Violations | None
    timed: TimedAnalysis | None = None
    fastest: Fastest | None = None

    @property
    def singular(self) -> np.ndarray:
        """Flagged points, shape (P,) bool (see :attr:`VariantResult.singular`)."""
        return _flagged(self.indicators, find_crossings(self.variant, self.poses, self.rho, self.indicators.det))


class TradeoffRow(NamedTuple):
    """The path-continuous schedule of one rail-step bound of a trade-off sweep.

    Attributes:
        max_rail_step: the bound [m] (inf: none).
        peak_torque_norm, mean_torque_norm: max and mean of ‖τ‖ along the trajectory [N·m].
        rail_travel, largest_rail_step: what the schedule does (:func:`prrr.core.rails.rail_motion`) [m].
    """

    max_rail_step: float
    peak_torque_norm: float
    mean_torque_norm: float
    rail_travel: float
    largest_rail_step: float


class VariantSummary(NamedTuple):
    """One variant's figures (SI units): ``summary.json``'s entry, the CLI's table row, a sweep's row.

    Places along the path are given by x, by the path length s and by u, the length that advances on
    turns too (:meth:`prrr.core.trajectory.Trajectory.places`) [m], and by φ there [deg] (midpoints
    between samples for sign changes). A field that is None is absent from ``summary.json``:
    ``infeasible_*`` and ``binding_constraints`` without constraints (and ``infeasible_stretches_phi_deg``
    on a path that does not turn), the rail figures without a redundant rail, ``evaluations`` and
    ``iterations`` without an optimiser; ``sign_lost_at_*`` are written where ``sign_reported``.

    Attributes:
        name, redundant_legs, method: the variant (``method`` ``none`` without a redundant rail).
        points: P.
        peak_torque_norm: max ‖τ‖ [N·m]; peak_at_x, peak_at_s, peak_at_u, peak_pose: where.
        mean_torque_norm: mean ‖τ‖ [N·m]; max_abs_torque: max |τ_i| [N·m].
        peak_objective, mean_objective: of the experiment's objective.
        near_singular_points: flagged points (:attr:`VariantResult.singular`); type2_points: Type II ones;
            exactly_singular_points: where the statics are singular.
        det_sign_changes_at_x/s/u/phi_deg, type2_crossings_at_*, rail_jumps_at_*: where det J_x changes sign.
        min_abs_det, max_cond: of J_x.
        min_link_clearance: the least link clearance along the path [m] (:attr:`VariantResult.clearance`).
        along: ``x``, ``s`` or ``u``: how ``infeasible_stretches`` are placed (:attr:`VariantResult.along`).
        infeasible_points, infeasible_stretches: points where no rails keep every limit, as (first, last)
            runs; infeasible_stretches_phi_deg: φ there, where the path turns; binding_constraints:
            (limit, points) where it binds, by name.
        rail_travel, largest_rail_step: what the rail schedule does [m]; max_abs_force: max |f_i| [N].
        evaluations, iterations: the optimiser's.
        sign_reported: the method says where it lost the sign of det J_x; sign_lost_at_x/s/u/phi_deg:
            there (None: it kept the sign).
        duration: with timing, the time of the traversal [s]; peak_dynamic_torque_norm: max ‖τ‖ with
            inertia [N·m]; rms_dynamic_torque_norm: its root mean square over time (trapezoid rule) [N·m];
            max_rail_speed [m/s], max_rail_accel [m/s²], max_dynamic_rail_force [N]: over the actuated rails
            (None without one). All None without timing.
        fastest: the timing is ``time_optimal``; then min_time: the least time of the traversal [s] (None:
            there is none); no_traversal: where and which limit stops it (places u [m],
            :class:`prrr.optim.time_optimal.NoTraversal`), no_traversal_x: that stretch's x [m];
            binding_share: (limit, share of the samples where it binds); for a per-point schedule,
            smoothed_min_time and smoothed_no_traversal: the same of the schedule smoothed
            (:func:`prrr.study.fastest.smoothed_rails`); between_samples_ratio: the largest effort or rate over
            its limit between the samples of the traversal, at u (and x) between_samples_at_u/_x [m]
            (:func:`prrr.study.fastest.between_samples`; None without a traversal).
    """

    name: str
    redundant_legs: tuple[int, ...]
    method: str
    points: int
    peak_torque_norm: float
    peak_at_x: float
    peak_at_s: float
    peak_at_u: float
    peak_pose: tuple[float, ...]
    mean_torque_norm: float
    max_abs_torque: float
    peak_objective: float
    mean_objective: float
    near_singular_points: int
    type2_points: int
    exactly_singular_points: int
    det_sign_changes_at_x: tuple[float, ...]
    det_sign_changes_at_s: tuple[float, ...]
    type2_crossings_at_x: tuple[float, ...]
    rail_jumps_at_x: tuple[float, ...]
    type2_crossings_at_s: tuple[float, ...]
    rail_jumps_at_s: tuple[float, ...]
    det_sign_changes_at_u: tuple[float, ...]
    type2_crossings_at_u: tuple[float, ...]
    rail_jumps_at_u: tuple[float, ...]
    det_sign_changes_at_phi_deg: tuple[float, ...]
    type2_crossings_at_phi_deg: tuple[float, ...]
    rail_jumps_at_phi_deg: tuple[float, ...]
    min_abs_det: float
    max_cond: float
    min_link_clearance: float
    along: str
    infeasible_points: int | None = None
    infeasible_stretches: tuple[tuple[float, float], ...] | None = None
    infeasible_stretches_phi_deg: tuple[tuple[float, float], ...] | None = None
    binding_constraints: tuple[tuple[str, int], ...] | None = None
    rail_travel: float | None = None
    largest_rail_step: float | None = None
    max_abs_force: float | None = None
    evaluations: int | None = None
    iterations: int | None = None
    sign_reported: bool = False
    sign_lost_at_x: float | None = None
    sign_lost_at_s: float | None = None
    sign_lost_at_u: float | None = None
    sign_lost_at_phi_deg: float | None = None
    duration: float | None = None
    peak_dynamic_torque_norm: float | None = None
    rms_dynamic_torque_norm: float | None = None
    max_rail_speed: float | None = None
    max_rail_accel: float | None = None
    max_dynamic_rail_force: float | None = None
    fastest: bool = False
    min_time: float | None = None
    no_traversal: NoTraversal | None = None
    no_traversal_x: tuple[float, float] | None = None
    binding_share: tuple[tuple[str, float], ...] | None = None
    smoothed_min_time: float | None = None
    smoothed_no_traversal: NoTraversal | None = None
    between_samples_ratio: float | None = None
    between_samples_at_u: float | None = None
    between_samples_at_x: float | None = None


def _fastest_figures(res: VariantResult) -> dict[str, Any]:
    """The :class:`VariantSummary` fields of the fastest traversal (:attr:`VariantResult.fastest`); {} without."""
    fast = res.fastest
    if fast is None:
        return {}
    binding = fast.profile.binding
    names = sorted({str(b) for b in binding if b})
    stop = fast.profile.no_traversal
    out: dict[str, Any] = {
        "fastest": True,
        "min_time": fast.min_time,
        "no_traversal": stop,
        "no_traversal_x": None if stop is None else _at_x(res, (stop.from_s, stop.to_s)),
        "binding_share": tuple((n, float(np.mean(binding == n))) for n in names),
    }
    if fast.between is not None:
        out["between_samples_ratio"] = fast.between.ratio
        out["between_samples_at_u"] = fast.between.u
        out["between_samples_at_x"] = fast.between.pose[0]
    if fast.smoothed is not None:
        out["smoothed_min_time"] = fast.smoothed.min_time
        out["smoothed_no_traversal"] = fast.smoothed.no_traversal
    return out


def _at_x(res: VariantResult, places: tuple[float, float]) -> tuple[float, float]:
    """x [m] of the samples at the places u ``places`` [m] (gridpoints of the fastest traversal)."""
    i = np.searchsorted(res.places, places)
    return float(res.poses[i[0], 0]), float(res.poses[i[1], 0])


def _timed_figures(res: VariantResult) -> dict[str, Any]:
    """The :class:`VariantSummary` fields of the schedule moving (:attr:`VariantResult.timed`); {} without timing."""
    moving = res.timed
    if moving is None:
        return {}
    tn = moving.torque_norm
    t = moving.motion.t
    out: dict[str, float | None] = {
        "duration": float(t[-1] - t[0]),
        "peak_dynamic_torque_norm": float(np.nanmax(tn)) if np.any(np.isfinite(tn)) else math.nan,
        "rms_dynamic_torque_norm": float(np.sqrt(time_weights(t) @ tn**2)),
    }
    manip = res.variant.manipulator
    if manip.dokr:
        k = manip.redundant_index
        out["max_rail_speed"] = float(np.nanmax(np.abs(moving.rates.rho_dot[:, k])))
        out["max_rail_accel"] = float(np.nanmax(np.abs(moving.rates.rho_ddot[:, k])))
        out["max_dynamic_rail_force"] = float(np.nanmax(np.abs(moving.efforts.force[:, k])))
    return out


class VariantResult(NamedTuple):
    """Everything computed for one variant along the trajectory (P points).

    Attributes:
        variant: the variant (name, manipulator, optimiser settings).
        poses: shape (P, 3) [m, m, rad].
        wrench: applied wrench, shape (3,) [N, N, N·m].
        rho: full rail vectors, shape (P, 3) [m] (0 for legs without a rail).
        legs: inverse kinematics at (poses, rho).
        efforts: actuator efforts there.
        objective: τᵀτ of the experiment's objective, shape (P,).
        indicators: singularity indicators, with the classification.
        optim: the optimiser's own result (None for the 3-RRR).
        seconds: wall time of the optimisation [s].
        sim: the MuJoCo checks (:class:`prrr.sim.checks.SimChecks`; none when MuJoCo did not run).
        tradeoff: for a method with a trade-off sweep (``path``), one :class:`TradeoffRow` per rail-step bound
            of :data:`prrr.optim.path.TRADEOFF_STEPS` and the experiment's own; None otherwise.
        s: path length from the first point, shape (P,) [m] (:attr:`Trajectory.samples`).
        u: the place that also advances on turns, shape (P,) [m] (:meth:`Trajectory.places`, L the
            platform's size R): s itself where the path does not turn.
        by_x: the path is a straight line along which x grows or falls (the paper's kind): places along
            it are also given by x; otherwise by s, or where the path turns by u, with φ.
        violations: the variant's ``constraints`` at its rails (:func:`prrr.core.constraints.violation`);
            None when it sets no limit. Where no rails in the box keep every limit the point is
            *infeasible* and the optimiser's rails are the least-violating ones it found. With timing,
            judged on the efforts with inertia and the rails' rates (:attr:`timed`).
        timed: the schedule moving along the timed trajectory (:class:`prrr.study.timed.TimedAnalysis`:
            rates, efforts with inertia); None where the experiment has no ``trajectory.timing``, or where
            under ``time_optimal`` the variant has no traversal.
        fastest: under ``time_optimal``, the fastest traversal of the schedule (:class:`prrr.study.fastest.Fastest`;
            :attr:`timed` moves along it); None otherwise.
    """

    variant: Variant
    poses: np.ndarray
    wrench: np.ndarray
    rho: np.ndarray
    legs: LegSolution
    efforts: Efforts
    objective: np.ndarray
    indicators: Indicators
    optim: OptimResult | None
    seconds: float
    sim: SimChecks = SimChecks()
    tradeoff: tuple[TradeoffRow, ...] | None = None
    s: np.ndarray | None = None
    u: np.ndarray | None = None
    by_x: bool = True
    violations: Violations | None = None
    timed: TimedAnalysis | None = None
    fastest: Fastest | None = None

    @property
    def path_length(self) -> np.ndarray:
        """s, shape (P,) [m]; without one given, the distance from the first point (a straight path's s)."""
        return self.s if self.s is not None else np.hypot(*(self.poses[:, :2] - self.poses[0, :2]).T)

    @property
    def places(self) -> np.ndarray:
        """u, shape (P,) [m]; without one given, s (:attr:`path_length`)."""
        return self.u if self.u is not None else self.path_length

    @property
    def turns(self) -> bool:
        """The platform turns along the path (φ is not constant): a place is then u, stated with φ."""
        return bool(len(self.poses)) and bool(np.ptp(self.poses[:, 2]) > 0)

    @property
    def along(self) -> tuple[np.ndarray, str]:
        """Where each point is along the path, for plots and tables: (x, ``"x"``) where the path is a
        line along x, (u, ``"u"``) where it turns, else (s, ``"s"``, which is u there); shape (P,) [m]."""
        if self.by_x:
            return self.poses[:, 0], "x"
        return (self.places, "u") if self.u is not None and self.turns else (self.path_length, "s")

    def place_text(self, first: int, last: int | None = None) -> str:
        """Point ``first`` (or the points ``first`` … ``last``) in words: ``x = 0.4 m``, and where the path
        turns with φ too, ``u = 0.2541..0.2584 m, φ 137..139°``."""
        where, at = self.along
        a, b = float(where[first]), float(where[first if last is None else last])
        text = f"{at} = {a:.4g} m" if a == b else f"{at} = {a:.4g}..{b:.4g} m"
        if not self.turns:
            return text
        pa, pb = (math.degrees(float(self.poses[k, 2])) for k in (first, first if last is None else last))
        return text + (f", φ {pa:.4g}°" if pa == pb else f", φ {pa:.4g}..{pb:.4g}°")

    @property
    def clearance(self) -> np.ndarray:
        """The link clearance at every point (:func:`prrr.core.clearance.link_clearance`), shape (P,) [m]; NaN
        where a leg cannot reach."""
        return link_clearance(self.variant.manipulator, self.legs)

    @property
    def torque_norm(self) -> np.ndarray:
        """‖τ‖ over the three revolute torques, shape (P,) [N·m]."""
        return np.linalg.norm(self.efforts.tau, axis=-1)

    @property
    def feasible(self) -> np.ndarray | None:
        """Points where every constraint holds, shape (P,) bool; None without constraints."""
        return None if self.violations is None else self.violations.feasible

    def infeasible_runs(self) -> list[tuple[int, int]]:
        """The runs of consecutive infeasible points as (first, last) point index; empty without constraints."""
        if self.violations is None:
            return []
        edges = np.diff(np.concatenate([[0], (~self.violations.feasible).astype(int), [0]]))
        starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1
        return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]

    def infeasible_stretches(self) -> list[tuple[float, float]]:
        """The runs of consecutive infeasible points as (first, last) place along the path [m] (x on a line
        along x, else s, or u where the path turns: :attr:`along`); empty without constraints."""
        x = self.along[0]
        return [(float(x[a]), float(x[b])) for a, b in self.infeasible_runs()]

    def infeasible_note(self) -> str:
        """One line naming the infeasible points, why there are no better rails, and the limits that bind
        there; '' when there are none."""
        runs = self.infeasible_runs()
        if not runs or self.violations is None:
            return ""
        bad = ~self.violations.feasible
        binding = sorted(set(self.violations.binding()[bad]))
        where = ", ".join(self.place_text(a, b) for a, b in runs)
        why = (
            "its optimiser found no rails keeping every constraint; the least-violating ones are reported"
            if self.variant.manipulator.dokr
            else "it has no rails to move: its one configuration breaks a limit there"
        )
        return (
            f"{self.variant.name}: {int(bad.sum())} of {len(bad)} points are infeasible ({why}) at {where}; "
            f"binding: {', '.join(binding)}"
        )

    @property
    def crossings(self) -> Crossings:
        """Sign changes of det J_x between consecutive points (:class:`Crossings`)."""
        return find_crossings(self.variant, self.poses, self.rho, self.indicators.det)

    @property
    def singular(self) -> np.ndarray:
        """Flagged points, shape (P,) bool: near-singular (Type I or II) at the sample, or on either side
        of a Type II crossing (:attr:`crossings`)."""
        return _flagged(self.indicators, self.crossings)

    @property
    def sign_lost_at(self) -> int | None:
        """The path optimiser's first point that no schedule within its bounds reaches keeping the sign of
        det J_x (:attr:`prrr.optim.base.OptimResult.sign_lost_at`); None where it kept the sign (or for
        another method)."""
        return None if self.optim is None else self.optim.sign_lost_at

    def between_note(self) -> str:
        """One line where the fastest traversal breaks a limit between its samples (more than
        :data:`BETWEEN_TOL`), with how much and where; '' otherwise."""
        fast = self.fastest
        if fast is None or fast.between is None or fast.between.ratio <= 1.0 + BETWEEN_TOL:
            return ""
        b = fast.between
        where = f"x = {b.pose[0]:.4g} m" if self.by_x else f"u = {b.u:.4g} m"
        how = "a singular pose" if not math.isfinite(b.ratio) else f"{b.ratio:.3g} times a limit"
        return (
            f"{self.variant.name}: its fastest traversal keeps the limits at the samples only: between them it "
            f"asks up to {how} (at {where}); a finer trajectory.step shows more of it"
        )

    def sign_note(self) -> str:
        """One line saying that no schedule within the bounds keeps the sign of det J_x, and where; '' otherwise."""
        p = self.sign_lost_at
        if p is None:
            return ""
        n = int(np.count_nonzero(~self.crossings.jump))
        return (
            f"{self.variant.name}: no rail schedule within the bounds (max_rail_step "
            f"{self.variant.optimizer.rail_step:g} m) keeps the sign of det J_x: none reaches "
            f"{self.place_text(p)} (point {p}) without a Type II crossing; the schedule with the fewest is returned "
            f"({n} crossing{'' if n == 1 else 's'}, flagged)"
        )

    def summary(self) -> VariantSummary:
        """The variant's figures (:class:`VariantSummary`)."""
        tn = self.torque_norm
        x = self.poses[:, 0]
        path, u, phi = self.path_length, self.places, np.degrees(self.poses[:, 2])
        finite = np.isfinite(tn)
        peak_i = int(np.nanargmax(np.where(finite, tn, -np.inf))) if finite.any() else 0
        crossings = self.crossings
        flips = crossings.at

        def midpoints(where: np.ndarray, at: np.ndarray) -> tuple[float, ...]:
            return tuple(float(0.5 * (where[i] + where[i + 1])) for i in at)

        clearance = self.clearance
        infeasible, stretches, stretches_phi, binding = None, None, None, None
        if self.violations is not None:
            bad = ~self.violations.feasible
            names = self.violations.binding()[bad]
            infeasible, stretches = int(bad.sum()), tuple(self.infeasible_stretches())
            if self.turns:
                stretches_phi = tuple((float(phi[a]), float(phi[b])) for a, b in self.infeasible_runs())
            binding = tuple((str(k), int(np.count_nonzero(names == k))) for k in sorted(set(names)))
        manip = self.variant.manipulator
        motion, force, evaluations, iterations = None, None, None, None
        sign_reported, sign_x, sign_s, sign_u, sign_phi = False, None, None, None, None
        if manip.dokr:
            k = manip.redundant_index
            motion = rail_motion(self.rho[:, k])
            force = float(np.nanmax(np.abs(self.efforts.force[:, k])))
            if self.optim is not None:
                evaluations, iterations = int(self.optim.evaluations), int(self.optim.iterations)
            if self.variant.optimizer.entry.keeps_sign:
                p = self.sign_lost_at
                sign_reported = True
                sign_x = None if p is None else float(x[p])
                sign_s = None if p is None else float(path[p])
                sign_u = None if p is None else float(u[p])
                sign_phi = None if p is None else float(phi[p])
        return VariantSummary(
            name=self.variant.name,
            redundant_legs=tuple(manip.redundant_legs),
            method=self.variant.optimizer.method if manip.dokr else "none",
            points=int(len(tn)),
            peak_torque_norm=float(tn[peak_i]),
            peak_at_x=float(x[peak_i]),
            peak_at_s=float(path[peak_i]),
            peak_at_u=float(u[peak_i]),
            peak_pose=tuple(float(v) for v in self.poses[peak_i]),
            mean_torque_norm=float(np.nanmean(tn)),
            max_abs_torque=float(np.nanmax(np.abs(self.efforts.tau))),
            peak_objective=float(np.nanmax(self.objective)),
            mean_objective=float(np.nanmean(self.objective)),
            near_singular_points=int(np.count_nonzero(self.singular)),
            type2_points=int(np.count_nonzero(self.indicators.kind == TYPE_II)),
            exactly_singular_points=int(np.count_nonzero(self.efforts.singular)),
            det_sign_changes_at_x=midpoints(x, flips),
            det_sign_changes_at_s=midpoints(path, flips),
            type2_crossings_at_x=midpoints(x, flips[~crossings.jump]),
            rail_jumps_at_x=midpoints(x, flips[crossings.jump]),
            type2_crossings_at_s=midpoints(path, flips[~crossings.jump]),
            rail_jumps_at_s=midpoints(path, flips[crossings.jump]),
            det_sign_changes_at_u=midpoints(u, flips),
            type2_crossings_at_u=midpoints(u, flips[~crossings.jump]),
            rail_jumps_at_u=midpoints(u, flips[crossings.jump]),
            det_sign_changes_at_phi_deg=midpoints(phi, flips),
            type2_crossings_at_phi_deg=midpoints(phi, flips[~crossings.jump]),
            rail_jumps_at_phi_deg=midpoints(phi, flips[crossings.jump]),
            min_abs_det=float(np.nanmin(np.abs(self.indicators.det))),
            max_cond=float(np.nanmax(self.indicators.cond)),
            min_link_clearance=float(np.nanmin(clearance)) if np.any(np.isfinite(clearance)) else math.nan,
            along=self.along[1],
            infeasible_points=infeasible,
            infeasible_stretches=stretches,
            infeasible_stretches_phi_deg=stretches_phi,
            binding_constraints=binding,
            rail_travel=None if motion is None else motion.travel,
            largest_rail_step=None if motion is None else motion.largest_step,
            max_abs_force=force,
            evaluations=evaluations,
            iterations=iterations,
            sign_reported=sign_reported,
            sign_lost_at_x=sign_x,
            sign_lost_at_s=sign_s,
            sign_lost_at_u=sign_u,
            sign_lost_at_phi_deg=sign_phi,
            **_timed_figures(self),
            **_fastest_figures(self),
        )


class StudyResult(NamedTuple):
    """All variants of one experiment.

    Attributes:
        experiment: the experiment that was run.
        variants: one :class:`VariantResult` per variant, in the experiment's order.
        seconds: wall time of the study [s].
    """

    experiment: Experiment
    variants: tuple[VariantResult, ...]
    seconds: float

    @property
    def names(self) -> tuple[str, ...]:
        """The variants' names, in the experiment's order."""
        return tuple(res.variant.name for res in self.variants)

    def variant(self, name: str) -> VariantResult:
        """The result of the variant called ``name``.

        Raises:
            KeyError: no variant has that name (the message lists those that exist).
        """
        for res in self.variants:
            if res.variant.name == name:
                return res
        raise KeyError(
            f"no variant {name!r} in the study {self.experiment.name!r}; its variants: {', '.join(self.names)}"
        )
