"""A variant's fastest traversal (``trajectory.timing: {profile: time_optimal}``): its rails' path, timed.

Once a variant's rails are chosen, its schedule is a path: the platform's pose x(u) and the rails ρ(u)
over the place u (:mod:`prrr.core.timing`). :func:`fastest` times it from rest to rest as fast as the
variant's limits allow (:func:`prrr.optim.time_optimal.time_optimal`): ``constraints`` ``torque_max`` and,
with rails, ``rail_force_max`` on the efforts with inertia, and (optional) ``rail_speed_max``,
``rail_accel_max`` and the timing's ``speed_max`` (:func:`time_limits`). The rails over u are the C² cubic
through the schedule's samples (:func:`prrr.optim.time_optimal.rail_path`), whatever the optimiser: a
schedule whose rails jump between samples (the per-point GA) is timed as it is, and each jump costs time
(the rail has to cover it under its speed, acceleration and force limits). Such a schedule is also timed
smoothed (:func:`smoothed_rails`: the least-squares spline of the ``dynamic`` method's starts, here over
u) and reported beside it.

The engine keeps the limits at the samples, which is all a sampled parametrisation sees. Between them
:func:`between_samples` judges the same profile (ṡ² linear in u and s̈ constant on each interval, as the
engine's discretisation says) at :data:`BETWEEN` points inside every interval of the path resampled that
much finer: the largest effort or rate over its limit there (above 1 where the profile breaks a limit
between samples; ``inf`` where the motion passes a singular pose, a Type II crossing between samples).

The platform passes a corner of its path (:func:`prrr.core.timing.corners`) at rest: there x'(u) turns
at once, which only a stop allows. At a corner's sample the efforts count the leaving segment's direction.

A ``dynamic`` schedule needs a motion to be chosen along (its objective is the efforts with inertia):
:func:`seed_motion` gives it the fastest traversal of its own quasi-static start (the path DP at its
``start_resolution``) run :data:`SEED_SLOWER` times slower, and keeps the limits at rest too (every point of
a traversal must hold there); then its schedule is timed by :func:`fastest` like any other.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from prrr.config.experiment import Experiment, Variant
from prrr.core.dynamics import dynamic_efforts
from prrr.core.inertia import MassModel
from prrr.core.kinematics import inverse_kinematics
from prrr.core.splines import evaluate, fit_coefficients, interpolant, spline_basis
from prrr.core.timing import Motion, corners, derivatives, motion_of
from prrr.core.trajectory import Trajectory
from prrr.optim import dynamic, path
from prrr.optim.base import ObjectiveFn
from prrr.optim.time_optimal import TimeLimits, TimeOptimal, rail_path, time_optimal

__all__ = [
    "BETWEEN",
    "Between",
    "between_samples",
    "SEED_SLOWER",
    "SMOOTH_COEFFICIENTS",
    "Fastest",
    "time_limits",
    "smoothed_rails",
    "fastest",
    "seed_motion",
]


class Between(NamedTuple):
    """How a profile keeps its limits between the samples (:func:`between_samples`).

    Attributes:
        ratio: the largest |value| / limit there (≤ 1: kept; ``inf``: a singular pose passed).
        u, pose: where, the place [m] and the pose (x, y, φ) [m, m, rad] of that point of the finer path.
    """

    ratio: float
    u: float
    pose: tuple[float, float, float]


#: How much slower than its start's fastest a ``dynamic`` schedule's seed motion runs (time × this): at the
#: fastest the start keeps its limits with no room, and any other schedule along it breaks one; with room,
#: the method can find rails that need less and so are faster once timed.
SEED_SLOWER = 1.25
#: Points per interval at which :func:`between_samples` judges a profile between the samples.
BETWEEN = 8
#: B-splines per rail of a smoothed per-point schedule: the ``dynamic`` method's default freedom.
SMOOTH_COEFFICIENTS = dynamic.DynamicSettings().coefficients


class Fastest(NamedTuple):
    """A variant's fastest traversal of its schedule (P samples).

    Attributes:
        profile: the time-optimal profile over the samples' places u (:class:`~prrr.optim.time_optimal.TimeOptimal`:
            ``min_time`` [s], or None with ``no_traversal``; ``binding`` per sample).
        motion: the platform's motion along it (:class:`prrr.core.timing.Motion`; ü at a sample is that of the
            interval leaving it, the last sample's of the interval reaching it), None without a traversal.
        rho_dot, rho_ddot: the rails' rates along it, full vectors, shape (P, 3) [m/s, m/s²] (0 for legs
            without a rail), None without a traversal.
        smoothed: for a schedule whose method chooses each point alone (:attr:`prrr.optim.Optimiser.per_pose`),
            the profile of the same schedule smoothed (:func:`smoothed_rails`); else None.
        accel_in, rho_ddot_in: the platform's and the rails' accelerations at each sample with the ü of the
            interval reaching it (ü jumps at the samples; the first sample's is its own), shape (P, 3) each
            [m/s², rad/s²; m/s²]; None without a traversal.
        between: how the limits hold between the samples (:func:`between_samples`), None without a traversal.
    """

    profile: TimeOptimal
    motion: Motion | None
    rho_dot: np.ndarray | None
    rho_ddot: np.ndarray | None
    smoothed: TimeOptimal | None = None
    accel_in: np.ndarray | None = None
    rho_ddot_in: np.ndarray | None = None
    between: Between | None = None

    def rails_rates(self, k: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """(ρ̇, ρ̈) of the rails ``k`` (indices), shape (P, len(k)) each [m/s, m/s²]; None without a traversal."""
        if self.rho_dot is None or self.rho_ddot is None:
            return None
        return self.rho_dot[:, k], self.rho_ddot[:, k]

    @property
    def min_time(self) -> float | None:
        """The least time of the traversal [s], None where there is none."""
        return self.profile.min_time


def time_limits(variant: Variant, speed_max: float | None) -> TimeLimits:
    """The limits the variant's traversal keeps: its ``constraints``' and the timing's ``speed_max`` [m/s]."""
    c = variant.constraints
    return TimeLimits(
        torque_max=c.torque_max,
        rail_force_max=c.rail_force_max,
        rail_speed_max=c.rail_speed_max,
        rail_accel_max=c.rail_accel_max,
        speed_max=speed_max,
    )


def smoothed_rails(variant: Variant, u: np.ndarray, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A schedule smoothed: the least-squares spline over u of :data:`SMOOTH_COEFFICIENTS` cubic B-splines per
    rail, in the rails' box (:func:`prrr.core.splines.fit_coefficients`).

    Args:
        variant: the variant (its redundant rails and their box); u: places, shape (P,) [m], increasing.
        rho: full rail vectors, shape (P, 3) [m].

    Returns:
        (ρ, ρ', ρ'') at the samples, full vectors, shape (P, 3) each [m, m/m, m/m²].
    """
    manip = variant.manipulator
    k = manip.redundant_index
    basis = spline_basis(u, SMOOTH_COEFFICIENTS, 3, rest=False)
    z = fit_coefficients(basis, rho[:, k], manip.rho_lower[k], manip.rho_upper[k])
    out = [np.array(rho, dtype=float), np.zeros_like(rho), np.zeros_like(rho)]
    for d, m in enumerate((basis.value, basis.rate, basis.accel)):
        out[d][:, k] = m @ z
    return out[0], out[1], out[2]


def _profile(
    exp: Experiment,
    variant: Variant,
    mass: MassModel,
    poses: np.ndarray,
    rails: tuple[np.ndarray, np.ndarray, np.ndarray],
    wrench: np.ndarray,
) -> TimeOptimal:
    """The time-optimal profile of the path (poses, rails (ρ, ρ', ρ'') over u) of one variant."""
    manip, traj = variant.manipulator, exp.trajectory
    length = manip.platform_radius
    u = np.array(traj.places(length))
    d1, d2 = derivatives(traj, length)
    rest_at = np.searchsorted(u, corners(traj, length))
    speed_max = exp.timing.speed_max if exp.timing is not None else None
    limits = time_limits(variant, speed_max)
    return time_optimal(manip, mass, poses, d1, d2, *rails, wrench, limits, u, rest_at)


def fastest(
    exp: Experiment, variant: Variant, mass: MassModel, poses: np.ndarray, rho: np.ndarray, wrench: np.ndarray
) -> Fastest:
    """The fastest traversal of the variant's schedule (module docstring).

    Args:
        exp: the experiment (its trajectory and ``timing.speed_max``); variant: one of its variants.
        mass: the machine's mass model; poses: the samples' poses, shape (P, 3) [m, m, rad].
        rho: the schedule, full rail vectors, shape (P, 3) [m]; wrench: the load, shape (3,) or (P, 3).
    """
    manip = variant.manipulator
    u = np.array(exp.trajectory.places(manip.platform_radius))
    rails = rail_path(manip, u, rho)
    profile = _profile(exp, variant, mass, poses, rails, wrench)
    smoothed = None
    if manip.dokr and variant.optimizer.entry.per_pose:
        smoothed = _profile(exp, variant, mass, poses, smoothed_rails(variant, u, rho), wrench)
    if profile.min_time is None:
        return Fastest(profile, None, None, None, smoothed)
    u_ddot = np.append(profile.s_ddot, profile.s_ddot[-1])
    moving = motion_of(exp.trajectory, manip.platform_radius, profile.t, profile.s_dot, u_ddot)
    _, r1, r2 = rails
    sd = profile.s_dot[:, None]
    u_in = np.insert(profile.s_ddot, 0, profile.s_ddot[0])[:, None]
    p1, p2 = derivatives(exp.trajectory, manip.platform_radius)
    accel_in, rho_ddot_in = p1 * u_in + p2 * sd * sd, r1 * u_in + r2 * sd * sd
    rho_ddot = r1 * u_ddot[:, None] + r2 * sd * sd
    judged = between_samples(exp, variant, mass, rho, profile)
    return Fastest(profile, moving, r1 * sd, rho_ddot, smoothed, accel_in, rho_ddot_in, judged)


def seed_motion(
    exp: Experiment,
    variant: Variant,
    mass: MassModel,
    poses: np.ndarray,
    wrench: np.ndarray,
    static: ObjectiveFn,
) -> Motion | None:
    """The motion a ``dynamic`` schedule is chosen along under ``time_optimal``: the fastest traversal of the
    path DP's quasi-static schedule of ``static`` at the method's ``start_resolution``, run :data:`SEED_SLOWER`
    times slower; None where it has no traversal.

    Args:
        static: the variant's quasi-static objective at ``poses`` (its rail problem's).
    """
    manip = variant.manipulator
    settings = variant.optimizer.settings
    assert isinstance(settings, dynamic.DynamicSettings)
    k = manip.redundant_index
    start = dynamic.start_settings(settings)
    rho = manip.full_rho(path.path_minimize(static, manip.rho_lower[k], manip.rho_upper[k], len(poses), start).rho)
    profile = fastest(exp, variant, mass, poses, rho, wrench).profile
    if profile.min_time is None:
        return None
    c = SEED_SLOWER
    u_ddot = np.append(profile.s_ddot, profile.s_ddot[-1]) / (c * c)
    return motion_of(exp.trajectory, manip.platform_radius, c * profile.t, profile.s_dot / c, u_ddot)


def between_samples(
    exp: Experiment, variant: Variant, mass: MassModel, rho: np.ndarray, profile: TimeOptimal
) -> Between:
    """The largest |value| / limit of the profile between the samples (module docstring): every effort with
    inertia and rail rate at :data:`BETWEEN` points per interval of the path resampled as finely.

    Args:
        exp, variant, mass: as :func:`fastest`'s; rho: the schedule, full rail vectors, shape (P, 3) [m].
        profile: its time-optimal profile over the samples' places u (with a traversal).

    Returns:
        :class:`Between`: the ratio (≤ 1 where every limit holds there too; ``inf`` where the path passes a
        singular pose) and where.
    """
    manip, traj = variant.manipulator, exp.trajectory
    length = manip.platform_radius
    fine = Trajectory(traj.segments, traj.step / BETWEEN, traj.step_phi / BETWEEN, traj.form)
    u, uf = profile.s, np.array(fine.places(length))
    i = np.clip(np.searchsorted(u, uf, side="right") - 1, 0, len(u) - 2)
    x = profile.s_dot**2
    xf = x[i] + (uf - u[i]) / (u[i + 1] - u[i]) * (x[i + 1] - x[i])  # ṡ² is linear in u on an interval
    sd, sdd = np.sqrt(np.maximum(xf, 0.0))[:, None], profile.s_ddot[i][:, None]
    k = manip.redundant_index
    rails = np.tile(np.asarray(rho[0], dtype=float), (len(uf), 1))
    rd, rdd = np.zeros_like(rails), np.zeros_like(rails)
    if k.size:
        knots, coef = interpolant(u, rho[:, k], rest=False)  # the same rails over u as rail_path's
        r0, r1, r2 = (evaluate(knots, 3, coef, np.clip(uf, u[0], u[-1]), d) for d in range(3))
        rails[:, k], rd[:, k], rdd[:, k] = r0, r1 * sd, r1 * sdd + r2 * sd * sd
    p1, p2 = derivatives(fine, length)
    poses = fine.samples.poses
    legs = inverse_kinematics(manip, poses, rails)
    e = dynamic_efforts(manip, mass, poses, legs, p1 * sd, p1 * sdd + p2 * sd * sd, rd, rdd, exp.load.wrench(fine))
    limits = time_limits(variant, exp.timing.speed_max if exp.timing is not None else None)
    ratios = [np.abs(e.tau) / np.asarray(limits.torque_max)]
    if k.size:
        ratios.append(np.abs(e.force[:, k]) / np.asarray(limits.rail_force_max, dtype=float)[k])
        for rate, bound in ((rd, limits.rail_speed_max), (rdd, limits.rail_accel_max)):
            if bound is not None:
                ratios.append(np.abs(rate[:, k]) / np.take(bound, k))
    if limits.speed_max is not None:
        ratios.append(sd / limits.speed_max)
    per = np.max(np.column_stack([r.reshape(len(poses), -1) for r in ratios]), axis=1)
    per = np.where(np.isfinite(per), per, np.inf)  # NaN efforts: a singular pose on the way
    j = int(np.argmax(per))
    return Between(float(per[j]), float(uf[j]), (float(poses[j, 0]), float(poses[j, 1]), float(poses[j, 2])))
