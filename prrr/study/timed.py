"""A variant's rail schedule in time: its rails' rates, the efforts with inertia, and the limits on both.

With ``trajectory.timing`` (:mod:`prrr.core.timing`) every sample has a time and the platform a twist and
an acceleration there. A schedule then moves its rails too. Their rates are the schedule's own where
its optimiser made it smooth in time (the ``dynamic`` method's spline). Any other schedule's come from
the C² cubic through its samples over the samples' times (:func:`prrr.core.splines.interpolant`): at rest
at both ends unless the platform moves at constant speed, where the spline is natural. A per-point
schedule whose rails jump between two samples is therefore judged moving as what it is: a rail that
has to cover the jump in one time step.

From the rates, :func:`prrr.core.dynamics.dynamic_efforts` gives the efforts with the inertia of
carriages, links, platform and armatures under the load: the statics bit for bit where everything is
at rest. The variant's ``constraints`` are judged on these efforts (``torque_max``, ``rail_force_max``)
and on the rails' rates (``rail_speed_max``, ``rail_accel_max``: :func:`prrr.core.constraints.rate_excess`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from prrr.config.experiment import Experiment, Variant
from prrr.core.constraints import Violations, merged, rate_excess, violation
from prrr.core.dynamics import DynamicEfforts, Rates, dynamic_efforts, joint_rates
from prrr.core.inertia import MassModel
from prrr.core.kinematics import LegSolution
from prrr.core.schedules import timed_path
from prrr.core.singularity import Indicators
from prrr.core.splines import evaluate, interpolant
from prrr.core.statics import Efforts
from prrr.core.timing import Motion
from prrr.optim.dynamic_terms import DynamicProblem

__all__ = ["Timed", "TimedAnalysis", "timed_of", "rail_rates", "timed_analysis", "timed_problem"]


class Timed(NamedTuple):
    """What a timed experiment gives every variant, computed once.

    Attributes:
        motion: the platform's motion at the samples (:func:`prrr.core.timing.motion`).
        mass: the machine's mass model (the experiment's ``manipulator.inertia``).
        rest: the motion starts and ends at rest (u̇ = 0 at both ends), so the rails do too.
        hold: a schedule chosen along it must also keep ``torque_max`` and ``rail_force_max`` at rest at every
            sample (the motion is a ``time_optimal`` seed: the schedule will be timed afresh, and every point of
            a traversal must hold at rest, :mod:`prrr.optim.time_optimal`).
    """

    motion: Motion
    mass: MassModel
    rest: bool
    hold: bool = False


def timed_of(exp: Experiment) -> Timed | None:
    """The experiment's :class:`Timed`, or None where it has no ``trajectory.timing`` (quasi-static)."""
    m = exp.motion()
    if m is None:
        return None
    rest = bool(m.u_dot[0] == 0.0 and m.u_dot[-1] == 0.0)
    return Timed(m, exp.inertia.model(exp.manipulator), rest)


def timed_problem(variant: Variant, timed: Timed, poses: np.ndarray, wrench: np.ndarray) -> DynamicProblem:
    """The variant's timed rail problem (:class:`prrr.optim.dynamic_terms.DynamicProblem`): its objective and
    limits on the efforts with inertia along the timed samples ``poses`` (P, 3) under ``wrench``."""
    manip, spec, limits = variant.manipulator, variant.optimizer, variant.constraints
    m = timed.motion
    path = timed_path(manip, timed.mass, poses, m.twist, m.accel, wrench)
    still = np.zeros_like(m.twist)
    rest_path = timed_path(manip, timed.mass, poses, still, still, wrench) if timed.hold else None
    return DynamicProblem(
        manip,
        path,
        m.t,
        kind=spec.objective,
        length=spec.characteristic_length,
        limits=limits if limits.any else None,
        rail_speed_max=limits.rail_speed_max,
        rail_accel_max=limits.rail_accel_max,
        rest=timed.rest,
        rest_path=rest_path,
    )


class TimedAnalysis(NamedTuple):
    """A variant's schedule along the timed trajectory (P samples).

    Attributes:
        motion: the platform's times, twists and accelerations (:class:`prrr.core.timing.Motion`).
        rates: every joint's rates and accelerations (:class:`prrr.core.dynamics.Rates`; the rails' are
            ``rates.rho_dot`` and ``rates.rho_ddot``, shape (P, 3) [m/s, m/s²], 0 for legs without a rail).
        efforts: the efforts with inertia (:class:`prrr.core.dynamics.DynamicEfforts`), shape (P, 3) each.
        violations: the variant's constraints on them and on the rails' rates; None when it sets no limit.
        own_rates: the rails' rates are the optimiser's own (a schedule smooth in time), not the cubic
            through its samples.
    """

    motion: Motion
    rates: Rates
    efforts: DynamicEfforts
    violations: Violations | None
    own_rates: bool

    @property
    def torque_norm(self) -> np.ndarray:
        """‖τ‖ with inertia over the three revolute torques, shape (P,) [N·m]."""
        return np.linalg.norm(self.efforts.tau, axis=-1)


def rail_rates(times: np.ndarray, rho: np.ndarray, rest: bool) -> tuple[np.ndarray, np.ndarray]:
    """ρ̇ and ρ̈ at the samples of the C² cubic through the schedule ``rho`` (module docstring).

    Args:
        times: shape (P,) [s], increasing; rho: the redundant rails, shape (P, k) [m].
        rest: the rails start and end at rest (the platform does); else the natural spline.

    Returns:
        (ρ̇, ρ̈), shape (P, k) each [m/s, m/s²].
    """
    knots, coef = interpolant(times, rho, rest)
    return evaluate(knots, 3, coef, times, 1), evaluate(knots, 3, coef, times, 2)


def timed_analysis(
    variant: Variant,
    timed: Timed,
    poses: np.ndarray,
    legs: LegSolution,
    indicators: Indicators,
    rho: np.ndarray,
    wrench: np.ndarray,
    own: tuple[np.ndarray, np.ndarray] | None = None,
) -> TimedAnalysis:
    """The variant's schedule ``rho`` moving along ``motion`` (module docstring).

    Args:
        variant: the variant (its manipulator and constraints).
        timed: the experiment's motion at the P samples and mass model.
        poses: shape (P, 3) [m, m, rad]; legs: inverse kinematics at the poses and rails.
        indicators: the singularity indicators there (of the geometry: the same at rest or moving).
        rho: full rail vectors, shape (P, 3) [m]; wrench: the load, shape (3,) or (P, 3) [N, N, N·m].
        own: the optimiser's own (ρ̇, ρ̈) of the redundant rails, shape (P, k) each, or None.
    """
    manip = variant.manipulator
    k = manip.redundant_index
    rho_dot, rho_ddot = np.zeros_like(rho), np.zeros_like(rho)
    if manip.dokr:
        rd, rdd = own if own is not None else rail_rates(timed.motion.t, rho[:, k], timed.rest)
        rho_dot[:, k], rho_ddot[:, k] = rd, rdd
    m = timed.motion
    rates = joint_rates(manip, legs, m.twist, m.accel, rho_dot, rho_ddot)
    eff = dynamic_efforts(manip, timed.mass, poses, legs, m.twist, m.accel, rho_dot, rho_ddot, wrench)
    limits = variant.constraints
    found = None
    if limits.any or limits.rates_any:
        moving = Efforts(eff.tau, eff.force, eff.tension, eff.singular | eff.leg_singular, eff.unreachable)
        at_poses = violation(manip, legs, moving, indicators, limits)
        found = merged(at_poses, rate_excess(manip, rho_dot, rho_ddot, limits))
    return TimedAnalysis(m, rates, eff, found, own is not None)
