"""One variant of an experiment, from its settings to its typed result: rails, analysis, MuJoCo checks.

Data flow one way: the experiment (:mod:`prrr.config.experiment`) → the variant's rail problem
(:mod:`prrr.study.problem`, solved by its :mod:`prrr.optim` method) → the analytic core at those rails
(:mod:`prrr.core.kinematics`, :mod:`prrr.core.statics`, :mod:`prrr.core.singularity`) → the MuJoCo checks
(:mod:`prrr.study.checks`) → one :class:`prrr.study.results.VariantResult`.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

import numpy as np

from prrr.config.experiment import Experiment, Variant
from prrr.core.constraints import violation
from prrr.core.geometry import Manipulator
from prrr.core.kinematics import inverse_kinematics
from prrr.core.objective import objective_of
from prrr.core.rails import rail_motion
from prrr.core.singularity import Thresholds, indicators
from prrr.core.statics import efforts
from prrr.core.timing import Timing, motion
from prrr.optim.base import OptimResult
from prrr.progress import Progress, Tick, stage
from prrr.sim.checks import SimChecks
from prrr.study.checks import simulate_variant
from prrr.study.fastest import fastest, seed_motion
from prrr.study.problem import rail_problem, static_objective
from prrr.study.results import TradeoffRow, VariantAnalysis, VariantResult
from prrr.study.timed import Timed, timed_analysis, timed_of

__all__ = ["Log", "optimise_rails", "analyse", "tradeoff_rows", "run_variant", "variant_notes", "to_stderr"]

Log = Callable[[str], None]
"""``log(line)``: where a study's one-line notes go."""

#: The peak speed of u [m/s] of the minimum-jerk motion a ``dynamic`` schedule is chosen along under
#: ``time_optimal`` where its quasi-static start has no traversal: slow, so nearly the statics.
SLOW_SEED_SPEED = 0.05


def optimise_rails(
    variant: Variant, poses: np.ndarray, wrench: np.ndarray, progress: Tick | None = None, timed: Timed | None = None
) -> tuple[OptimResult, list[tuple[float, OptimResult]] | None]:
    """Optimal redundant rail positions along the trajectory for one variant, by its method's registry entry.

    Args:
        variant: the variant (its manipulator's redundant rails and its optimiser settings).
        poses: trajectory poses, shape (P, 3) [m, m, rad]; wrench: applied wrench, shape (3,) or (P, 3).
        progress: ``tick(done, total)``, a running count (see :mod:`prrr.progress`).
        timed: the experiment's timing (:func:`prrr.study.timed.timed_of`), which a timed method needs.

    Returns:
        (result, sweep): the optimiser's result (rho of shape (P, k)); for a method with a trade-off
        sweep (``path``: :data:`prrr.optim.path.TRADEOFF_STEPS` and the experiment's own bound) also
        every swept value's result as (value, result), from one evaluation; None for the others.
    """
    problem = rail_problem(variant, poses, wrench, timed)
    entry, settings, rng = problem.entry, problem.settings, np.random.default_rng(problem.seed)
    if entry.tradeoff is None:
        return problem.minimise(rng, progress), None
    own = getattr(settings, entry.tradeoff.setting)
    values = sorted(set(entry.tradeoff.values) | {own})
    sweep = entry.tradeoff.run(
        problem.f, problem.lower, problem.upper, problem.n_points, settings, rng, progress, values
    )
    return sweep[values.index(own)], list(zip(values, sweep, strict=True))


def analyse(
    variant: Variant, poses: np.ndarray, wrench: np.ndarray, rho: np.ndarray, thresholds: Thresholds
) -> VariantAnalysis:
    """The analytic core at the variant's rails: kinematics, efforts, objective, indicators, constraints.

    Args:
        poses: shape (P, 3) [m, m, rad]; wrench: shape (3,) [N, N, N·m]; rho: full rails, shape (P, 3) [m].
        thresholds: the near-singularity thresholds of the experiment.
    """
    manip = variant.manipulator
    legs = inverse_kinematics(manip, poses, rho)
    eff = efforts(manip, legs, wrench)
    obj = objective_of(manip, eff, variant.optimizer.objective, variant.optimizer.characteristic_length)
    ind = indicators(manip, legs, thresholds)
    limits = violation(manip, legs, eff, ind, variant.constraints) if variant.constraints.any else None
    return VariantAnalysis(
        variant=variant,
        poses=poses,
        wrench=wrench,
        rho=rho,
        legs=legs,
        efforts=eff,
        objective=obj,
        indicators=ind,
        violations=limits,
    )


def tradeoff_rows(
    manip: Manipulator, poses: np.ndarray, wrench: np.ndarray, sweep: list[tuple[float, OptimResult]]
) -> tuple[TradeoffRow, ...]:
    """One :class:`TradeoffRow` per swept bound: the torques along the schedule and what it does to the rails.

    Args:
        manip: the manipulator; poses: shape (P, 3); wrench: shape (3,).
        sweep: (bound [m], the optimiser's result there) of :func:`optimise_rails`.
    """
    rows = []
    for step, result in sweep:
        rho = manip.full_rho(result.rho)
        tn = np.linalg.norm(efforts(manip, inverse_kinematics(manip, poses, rho), wrench).tau, axis=-1)
        motion = rail_motion(result.rho)
        rows.append(
            TradeoffRow(
                max_rail_step=step,
                peak_torque_norm=float(np.nanmax(tn)),
                mean_torque_norm=float(np.nanmean(tn)),
                rail_travel=motion.travel,
                largest_rail_step=motion.largest_step,
            )
        )
    return tuple(rows)


def run_variant(
    exp: Experiment,
    variant: Variant,
    progress: Progress | None = None,
    mujoco: bool = False,
    log: Log | None = None,
) -> VariantResult:
    """Optimise (for a redundant variant), analyse and (``mujoco``) check one variant along the trajectory.

    Args:
        exp: the experiment (trajectory, load, thresholds, MuJoCo settings).
        variant: one of ``exp.variants``.
        progress: ``progress(label, done, total)`` (the optimiser's stage is the variant's name), or None.
        mujoco: also run the MuJoCo checks that ``exp.mujoco`` enables.
        log: where its notes go (:func:`variant_notes`); default stderr.
    """
    poses, wrench = exp.poses(), exp.wrench()
    manip = variant.manipulator
    optimal = exp.timing is not None and exp.timing.optimal
    timed = _seeded(exp, variant, poses, wrench) if optimal else timed_of(exp)
    t0 = time.perf_counter()
    opt, sweep = None, None
    if manip.dokr:
        opt, sweep = optimise_rails(variant, poses, wrench, stage(progress, variant.name), timed)
        rho = manip.full_rho(opt.rho)
    else:
        rho = np.zeros((len(poses), 3))
    seconds = time.perf_counter() - t0
    fast = fastest(exp, variant, exp.inertia.model(manip), poses, rho, wrench) if optimal else None
    analysis = analyse(variant, poses, wrench, rho, exp.thresholds)
    own = None if opt is None else opt.rates
    if fast is not None:  # the schedule moves along its own fastest motion, at its path's rates
        timed = None if fast.motion is None else Timed(fast.motion, exp.inertia.model(manip), True)
        own = fast.rails_rates(manip.redundant_index)
    if timed is not None:
        moving = timed_analysis(variant, timed, poses, analysis.legs, analysis.indicators, rho, wrench, own)
        analysis = analysis._replace(violations=moving.violations, timed=moving)
    analysis = analysis._replace(fastest=fast)
    sim = simulate_variant(exp, analysis, progress) if mujoco else SimChecks()
    res = VariantResult(
        variant=variant,
        poses=poses,
        wrench=wrench,
        rho=rho,
        legs=analysis.legs,
        efforts=analysis.efforts,
        objective=analysis.objective,
        indicators=analysis.indicators,
        optim=opt,
        seconds=seconds,
        sim=sim,
        tradeoff=None if sweep is None else tradeoff_rows(manip, poses, wrench, sweep),
        s=exp.trajectory.samples.s,
        u=exp.trajectory.places(manip.platform_radius),
        by_x=exp.trajectory.by_x,
        violations=analysis.violations,
        timed=analysis.timed,
        fastest=fast,
    )
    for note in variant_notes(res):
        (log or to_stderr)(note)
    return res


def _seeded(exp: Experiment, variant: Variant, poses: np.ndarray, wrench: np.ndarray) -> Timed | None:
    """Under ``time_optimal``, the motion a timed method chooses its rails along
    (:func:`prrr.study.fastest.seed_motion`, else a slow one of :data:`SLOW_SEED_SPEED`); None for other methods."""
    manip = variant.manipulator
    if not (manip.dokr and variant.optimizer.entry.timed):
        return None
    mass = exp.inertia.model(manip)
    seed = seed_motion(exp, variant, mass, poses, wrench, static_objective(variant, poses, wrench))
    if seed is None:
        seed = motion(exp.trajectory, Timing(speed=SLOW_SEED_SPEED), manip.platform_radius)
    return Timed(seed, mass, True, hold=True)


def variant_notes(res: VariantResult) -> list[str]:
    """A variant's notes, in order: a ``prrr: note:`` line for infeasible points and one for a path schedule
    that cannot keep the sign of det J_x, then one ``prrr: <variant>: MuJoCo ...`` line per MuJoCo problem
    (:meth:`prrr.sim.checks.SimChecks.problems`)."""
    notes = [f"prrr: note: {note}" for note in (res.infeasible_note(), res.sign_note(), res.between_note()) if note]
    return notes + [f"prrr: {res.variant.name}: {problem}" for problem in res.sim.problems()]


def to_stderr(message: str) -> None:
    """The default :data:`Log`: one line on stderr."""
    print(message, file=sys.stderr)
