"""The study: every variant of an experiment optimised and analysed along the trajectory.

This module only orchestrates; the numbers come from :mod:`prrr.statics` (efforts),
:mod:`prrr.singularity` (indicators), :mod:`prrr.optim` (rail positions) and :mod:`prrr.sim` (MuJoCo).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from prrr.experiment import Experiment, Variant
from prrr.fastobjective import fast_rail_objective
from prrr.kinematics import LegSolution, inverse_kinematics
from prrr.optim.base import OptimResult
from prrr.optim.exhaustive import exhaustive_minimize
from prrr.optim.ga import ga_minimize
from prrr.optim.path import path_sweep
from prrr.singularity import TYPE_II, Indicators, indicators
from prrr.statics import Efforts, efforts, objective

__all__ = ["VariantResult", "StudyResult", "optimise_rails", "run_variant", "run_study", "TRADEOFF_STEPS"]

#: Rail-step bounds [m] of the path optimiser's trade-off curve (the experiment's own bound is added).
TRADEOFF_STEPS = (0.0, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, float("inf"))

Progress = Callable[[str, int, int], None]
"""progress(label, done, total): ``done`` of ``total`` units of work finished so far (a running count);
called as work advances (the CLI feeds a tqdm bar)."""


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
        sim: MuJoCo results by name (``static``, ``replay``, ``dynamics``), filled by the runner.
        tradeoff: for the ``path`` method, one dict per rail-step bound of :data:`TRADEOFF_STEPS`
            (``max_rail_step`` [m], ``peak_torque_norm``, ``mean_torque_norm`` [N·m], ``rail_travel``,
            ``largest_rail_step`` [m]); None otherwise.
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
    sim: dict
    tradeoff: list | None = None

    @property
    def torque_norm(self) -> np.ndarray:
        """‖τ‖ over the three revolute torques, shape (P,) [N·m]."""
        return np.linalg.norm(self.efforts.tau, axis=-1)

    @property
    def singular(self) -> np.ndarray:
        """Near-singular (Type I or II) points, shape (P,) bool."""
        return self.indicators.kind != 0

    def summary(self) -> dict[str, Any]:
        """Per-variant figures for the summary table and ``summary.json`` (SI units)."""
        tn = self.torque_norm
        x = self.poses[:, 0]
        finite = np.isfinite(tn)
        peak_i = int(np.nanargmax(np.where(finite, tn, -np.inf))) if finite.any() else 0
        det = self.indicators.det
        flips = np.nonzero(np.sign(det[1:]) * np.sign(det[:-1]) < 0)[0]
        out: dict[str, Any] = {
            "name": self.variant.name,
            "redundant_legs": list(self.variant.manipulator.redundant_legs),
            "method": self.variant.optimizer.method if self.variant.manipulator.dokr else "none",
            "points": int(len(tn)),
            "peak_torque_norm": float(tn[peak_i]),
            "peak_at_x": float(x[peak_i]),
            "mean_torque_norm": float(np.nanmean(tn)),
            "max_abs_torque": float(np.nanmax(np.abs(self.efforts.tau))),
            "peak_objective": float(np.nanmax(self.objective)),
            "mean_objective": float(np.nanmean(self.objective)),
            "near_singular_points": int(np.count_nonzero(self.singular)),
            "type2_points": int(np.count_nonzero(self.indicators.kind == TYPE_II)),
            "exactly_singular_points": int(np.count_nonzero(self.efforts.singular)),
            "det_sign_changes_at_x": [float(0.5 * (x[i] + x[i + 1])) for i in flips],
            "min_abs_det": float(np.nanmin(np.abs(det))),
            "max_cond": float(np.nanmax(self.indicators.cond)),
            "seconds": round(self.seconds, 6),
        }
        if self.variant.manipulator.dokr:
            k = self.variant.manipulator.redundant_index
            r = self.rho[:, k]
            steps = np.abs(np.diff(r, axis=0))
            out["rail_travel"] = float(steps.sum())
            out["largest_rail_step"] = float(steps.max()) if steps.size else 0.0
            out["max_abs_force"] = float(np.nanmax(np.abs(self.efforts.force[:, k])))
            if self.optim is not None:
                out["evaluations"] = int(self.optim.evaluations)
                out["iterations"] = int(self.optim.iterations)
        return out


class StudyResult(NamedTuple):
    """All variants of one experiment."""

    experiment: Experiment
    variants: tuple[VariantResult, ...]
    seconds: float


def optimise_rails(
    variant: Variant, poses: np.ndarray, wrench: np.ndarray, progress: Callable[[int], None] | None = None
) -> tuple[OptimResult, list[tuple[float, OptimResult]] | None]:
    """Optimal redundant rail positions along the trajectory for one variant.

    Returns:
        (result, sweep): the optimiser's result (rho of shape (P, k)); for the ``path`` method also the
        schedules for every bound of :data:`TRADEOFF_STEPS` as (max_rail_step, result), from one
        lattice evaluation; None for the other methods.
    """
    manip, spec = variant.manipulator, variant.optimizer
    f = fast_rail_objective(manip, poses, wrench, spec.objective, spec.characteristic_length)
    k = manip.redundant_index
    lower, upper = manip.rho_lower[k], manip.rho_upper[k]
    n = len(poses)
    if spec.method == "ga":
        return ga_minimize(f, lower, upper, n, spec.ga, np.random.default_rng(spec.seed), progress), None
    if spec.method == "exhaustive":
        return exhaustive_minimize(f, lower, upper, n, spec.exhaustive, progress), None
    steps = sorted(set(TRADEOFF_STEPS) | {spec.path.max_rail_step})
    sweep = path_sweep(f, lower, upper, n, steps, spec.path, progress)
    chosen = sweep[steps.index(spec.path.max_rail_step)]
    return chosen, list(zip(steps, sweep, strict=True))


def run_variant(exp: Experiment, variant: Variant, progress: Callable[[int], None] | None = None) -> VariantResult:
    """Optimise (for a redundant variant) and analyse one variant along the experiment's trajectory."""
    poses, wrench = exp.poses(), exp.wrench()
    manip = variant.manipulator
    t0 = time.perf_counter()
    sweep = None
    if manip.dokr:
        opt, sweep = optimise_rails(variant, poses, wrench, progress)
        rho = manip.full_rho(opt.rho)
    else:
        opt, rho = None, np.zeros((len(poses), 3))
    seconds = time.perf_counter() - t0
    legs = inverse_kinematics(manip, poses, rho)
    eff = efforts(manip, legs, wrench)
    obj = objective(manip, eff, variant.optimizer.objective, variant.optimizer.characteristic_length)
    ind = indicators(manip, legs, exp.thresholds)
    tradeoff = None
    if sweep is not None:
        tradeoff = []
        for step, result in sweep:
            r = manip.full_rho(result.rho)
            tn = np.linalg.norm(efforts(manip, inverse_kinematics(manip, poses, r), wrench).tau, axis=-1)
            moves = np.abs(np.diff(result.rho, axis=0))
            tradeoff.append(
                {
                    "max_rail_step": step,
                    "peak_torque_norm": float(np.nanmax(tn)),
                    "mean_torque_norm": float(np.nanmean(tn)),
                    "rail_travel": float(moves.sum()),
                    "largest_rail_step": float(moves.max()) if moves.size else 0.0,
                }
            )
    return VariantResult(variant, poses, wrench, rho, legs, eff, obj, ind, opt, seconds, {}, tradeoff)


def run_study(exp: Experiment, progress: Progress | None = None, mujoco: bool = True) -> StudyResult:
    """Run every variant of ``exp``, then the MuJoCo checks its ``mujoco`` section asks for.

    Args:
        exp: the experiment.
        progress: ``progress(label, done, total)`` callback, or None.
        mujoco: False skips every MuJoCo check whatever the file says.
    """
    t0 = time.perf_counter()
    results = []
    for variant in exp.variants:
        total = _iterations(variant, len(exp.poses()))
        cumulative = variant.optimizer.method == "path"
        count = [0]

        def tick(n: int, _name=variant.name, _total=total, _cumulative=cumulative, _count=count) -> None:
            # GA and exhaustive report increments, the path optimiser a running count.
            _count[0] = n if _cumulative else _count[0] + n
            if progress is not None:
                progress(_name, _count[0], _total)

        results.append(run_variant(exp, variant, tick))
    if mujoco:
        from prrr.simulate import simulate_variant

        for res in results:
            simulate_variant(exp, res, progress)
    return StudyResult(exp, tuple(results), time.perf_counter() - t0)


def _iterations(variant: Variant, n_points: int) -> int:
    """The total the optimiser's progress counts to (generations, rounds or points)."""
    spec = variant.optimizer
    if not variant.manipulator.dokr:
        return 0
    if spec.method == "ga":
        return spec.ga.generations
    if spec.method == "exhaustive":
        return spec.exhaustive.refine_rounds + 1
    return n_points
