"""What the dynamic optimiser minimises and keeps, on the efforts with inertia, and its exact derivatives.

A timed rail schedule (ρ, ρ̇, ρ̈ of the k redundant rails at the P samples of a timed path) is judged by

- its objective: for ``revolute`` and ``all`` the time mean of the point objective of
  :mod:`prrr.core.objective` (Σ τ_i², + L² Σ f_i²) on the efforts with inertia, by the trapezoid rule on
  the samples' times (:func:`time_weights`; at constant speed, nearly the paper's mean over points); for
  ``peak`` the largest max_i |τ_i| over the samples;
- its violation: at every sample the normalised excess of each limit of :mod:`prrr.core.constraints` (the
  same formulas as :func:`prrr.core.constraints.violation`, with ``torque_max`` and ``rail_force_max`` on the
  efforts with inertia), plus max(0, |ρ̇_j|/v_max − 1) and max(0, |ρ̈_j|/a_max − 1) of the rail rate limits,
  summed over the samples; ranked feasibility first as every optimiser ranks
  (:func:`prrr.core.constraints.ranked`), :func:`score`.

For a gradient solver (:mod:`prrr.optim.dynamic`), :func:`point_terms` gives the point objective's
derivatives ∂g/∂q and the limits as smooth inequality rows G ≥ 0 with ∂G/∂q, q = (ρ_j, ρ̇_j, ρ̈_j), from
:func:`prrr.core.schedule_jacobian.schedule_jacobian`: ``torque_max`` and ``rail_force_max`` as 1 ∓ e/e_max,
``elbow_min_deg`` and ``type1_min`` as indicator/limit − 1 on the redundant legs (a leg without a rail does
not move with the schedule: its rows cannot change and are left to the score), ``cond_max`` as
1 − cond/cond_max with d cond = cond (dσ_1/σ_1 − dσ_3/σ_3), dσ = u_iᵀ (da_i) v for a perturbed row a_i
(the singular vectors of the unit-free J_x). tests/test_dynamic_optim.py checks them against finite
differences and the score against :func:`prrr.core.constraints.violation` through the general model.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from prrr.core.constraints import Constraints, ranked
from prrr.core.geometry import Manipulator
from prrr.core.objective import check_objective
from prrr.core.schedule_jacobian import ScheduleJacobian, schedule_jacobian
from prrr.core.schedules import ScheduleEfforts, TimedPath

__all__ = ["DynamicProblem", "ScheduleScore", "PointTerms", "time_weights", "score", "ranks", "point_terms"]


def _per_rail(name: str, value: float | tuple[float, ...] | None, legs: np.ndarray) -> np.ndarray | None:
    """A rate limit as one number per redundant rail, shape (k,), from one number or three (per leg)."""
    if value is None:
        return None
    arr = np.asarray(value, dtype=float)
    arr = np.full(3, float(arr)) if arr.ndim == 0 else arr
    if arr.shape != (3,) or not np.all(arr > 0):
        raise ValueError(f"{name} must be > 0, one number or three (one per leg), got {value!r}")
    return arr[legs]


#: The limits at rest (:attr:`DynamicProblem.rest_path`) are kept with this much room, relative: the solver
#: meets its rows to ~1e-9, and a time-optimal traversal needs every point within its limits at rest.
HOLD_MARGIN = 1e-6


@dataclass(frozen=True, eq=False)
class DynamicProblem:
    """A timed path of P samples, and what a schedule of its redundant rails minimises and keeps.

    Attributes:
        manip: the manipulator (k = dokr ≥ 1 redundant rails, their box ``rho_lower``/``rho_upper``).
        path: :func:`prrr.core.schedules.timed_path` of the samples (poses, rates, the load).
        times: the samples' times, shape (P,) [s], increasing.
        kind: the objective (:data:`prrr.core.objective.OBJECTIVES`); length: L [m] of ``all``.
        limits: the constraints kept (:class:`prrr.core.constraints.Constraints`), or None.
        rail_speed_max: |ρ̇| at most this [m/s] (one number, or one per leg), or None.
        rail_accel_max: |ρ̈| at most this [m/s²] (one number, or one per leg), or None.
        rest: the rails start and end at rest (ρ̇ = ρ̈ = 0 at both ends), as the platform does unless its
            timing is at constant speed.
        rest_path: the same poses and load at rest (:func:`prrr.core.schedules.timed_path` with zero rates),
            or None: where given, ``torque_max`` and ``rail_force_max`` hold there too, with the rails at
            rest (a schedule a time-optimal traversal will time must hold every point at rest).
    """

    manip: Manipulator
    path: TimedPath
    times: np.ndarray
    kind: str = "revolute"
    length: float = 0.2
    limits: Constraints | None = None
    rail_speed_max: float | tuple[float, ...] | None = None
    rail_accel_max: float | tuple[float, ...] | None = None
    rest: bool = True
    rest_path: TimedPath | None = None
    weights: np.ndarray = field(init=False)
    speed: np.ndarray | None = field(init=False)
    accel: np.ndarray | None = field(init=False)

    def __post_init__(self) -> None:
        check_objective(self.kind)
        times = np.asarray(self.times, dtype=float)
        if self.manip.dokr == 0:
            raise ValueError(f"{self.manip.name}: no redundant rail, so no schedule to optimise")
        if times.shape != (self.path.pose.shape[0],) or times.size < 2 or not np.all(np.diff(times) > 0):
            raise ValueError(f"times must be increasing, shape ({self.path.pose.shape[0]},) [s], got {times.shape}")
        legs = self.manip.redundant_index
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "weights", time_weights(times))
        object.__setattr__(self, "speed", _per_rail("rail_speed_max", self.rail_speed_max, legs))
        object.__setattr__(self, "accel", _per_rail("rail_accel_max", self.rail_accel_max, legs))

    @property
    def lower(self) -> np.ndarray:
        """The redundant rails' lower limits, shape (k,) [m]."""
        return self.manip.rho_lower[self.manip.redundant_index]

    @property
    def upper(self) -> np.ndarray:
        """The redundant rails' upper limits, shape (k,) [m]."""
        return self.manip.rho_upper[self.manip.redundant_index]


def time_weights(times: np.ndarray) -> np.ndarray:
    """The trapezoid rule's weights of the samples divided by the duration, shape (P,) (they sum to 1):
    Σ_p w_p g_p is the time mean of g."""
    dt = np.diff(times)
    w = np.zeros(times.shape)
    w[:-1] += 0.5 * dt
    w[1:] += 0.5 * dt
    return w / (times[-1] - times[0])


class ScheduleScore(NamedTuple):
    """A timed schedule judged with inertia (module docstring).

    Attributes:
        value: the objective (time mean or peak) [N²·m², or N·m for ``peak``]; inf where some sample is
            unreachable or singular.
        violation: the total normalised violation (0: feasible); inf where some sample is undefined.
        rank: :func:`prrr.core.constraints.ranked` of the two: what the optimiser compares.
        point_value: the point objective at each sample, shape (P,); NaN where undefined.
        point_violation: the violation at each sample, shape (P,); inf where undefined.
        efforts: the efforts with inertia, :class:`~prrr.core.schedules.ScheduleEfforts` of shape (P,).
    """

    value: float
    violation: float
    rank: float
    point_value: np.ndarray
    point_violation: np.ndarray
    efforts: ScheduleEfforts


def _point_objective(problem: DynamicProblem, tau: np.ndarray, force: np.ndarray) -> np.ndarray:
    if problem.kind == "peak":
        return np.max(np.abs(tau), axis=-1)
    value = np.sum(tau**2, axis=-1)
    if problem.kind == "all":
        value = value + problem.length**2 * np.sum(force**2, axis=-1)
    return value


def _cond(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """cond of the unit-free J_x (rows (..., 3, 3)), its singular values and vectors (NaN rows: identity)."""
    finite = np.all(np.isfinite(rows), axis=(-2, -1))
    u, s, vt = np.linalg.svd(np.where(finite[..., None, None], rows, np.eye(3)))
    with np.errstate(divide="ignore"):
        cond = np.where(s[..., -1] > 0, s[..., 0] / s[..., -1], np.inf)
    return np.where(finite, cond, np.nan), s, u, vt


def _indicators(problem: DynamicProblem, jac: ScheduleJacobian) -> tuple[np.ndarray, np.ndarray]:
    """|sin ψ_i| of every leg and the Type I indicator (max with |n·u| on the redundant legs), (..., P, 3) each."""
    sine = np.abs(jac.link_sine)
    type1 = sine.copy()
    red = problem.manip.redundant_index
    type1[..., red] = np.maximum(sine[..., red], np.abs(jac.along_rail))
    return sine, type1


def _violation(problem: DynamicProblem, jac: ScheduleJacobian, rd: np.ndarray, rdd: np.ndarray) -> np.ndarray:
    """The normalised excess at each sample, shape (..., P) (:func:`prrr.core.constraints.violation`'s formulas)."""
    total = np.zeros(rd.shape[:-1])
    lim = problem.limits
    with np.errstate(invalid="ignore"):
        if lim is not None and lim.any:
            sine, type1 = _indicators(problem, jac)
            if lim.cond_max is not None:
                total = total + np.maximum(0.0, _cond(jac.rows)[0] / lim.cond_max - 1.0)
            if lim.type1_min is not None:
                total = total + np.sum(np.maximum(0.0, 1.0 - type1 / lim.type1_min), axis=-1)
            if lim.sin_elbow_min is not None:
                total = total + np.sum(np.maximum(0.0, 1.0 - sine / lim.sin_elbow_min), axis=-1)
            total = total + _effort_excess(problem, jac.efforts.tau, jac.efforts.force)
        for rate, bound in ((rd, problem.speed), (rdd, problem.accel)):
            if bound is not None:
                total = total + np.sum(np.maximum(0.0, np.abs(rate) / bound - 1.0), axis=-1)
    eff = jac.efforts
    bad = eff.singular | eff.unreachable | eff.leg_singular
    return np.where(bad | ~np.isfinite(total), np.inf, total)


def _effort_excess(problem: DynamicProblem, tau: np.ndarray, force: np.ndarray) -> np.ndarray:
    """The normalised excess of ``torque_max`` and ``rail_force_max`` of efforts (..., P, 3), shape (..., P)."""
    lim, red = problem.limits, problem.manip.redundant_index
    total = np.zeros(tau.shape[:-1])
    if lim is None:
        return total
    with np.errstate(invalid="ignore"):
        if lim.torque_max is not None:
            total = total + np.sum(np.maximum(0.0, np.abs(tau) / np.array(lim.torque_max) - 1.0), axis=-1)
        if lim.rail_force_max is not None:
            excess = np.abs(force[..., red]) / np.array(lim.rail_force_max)[red] - 1.0
            total = total + np.sum(np.maximum(0.0, excess), axis=-1)
    return total


def _at_rest(problem: DynamicProblem, rho: np.ndarray) -> ScheduleJacobian | None:
    """The efforts (and derivatives in ρ only) of the rails ``rho`` (..., P, k) held at rest on
    :attr:`DynamicProblem.rest_path`; None without one."""
    if problem.rest_path is None or problem.limits is None:
        return None
    still = np.zeros_like(np.asarray(rho, dtype=float))
    return schedule_jacobian(problem.manip, problem.rest_path, rho, still, still)


class _Judged(NamedTuple):
    point: np.ndarray  # (..., P)
    excess: np.ndarray  # (..., P)
    value: np.ndarray  # (...)
    violation: np.ndarray  # (...)
    rank: np.ndarray  # (...)
    efforts: ScheduleEfforts


def _judge(problem: DynamicProblem, rho: np.ndarray, rho_dot: np.ndarray, rho_ddot: np.ndarray) -> _Judged:
    rd, rdd = np.asarray(rho_dot, dtype=float), np.asarray(rho_ddot, dtype=float)
    jac = schedule_jacobian(problem.manip, problem.path, rho, rd, rdd)
    point = _point_objective(problem, jac.efforts.tau, jac.efforts.force)
    excess = _violation(problem, jac, rd, rdd)
    still = _at_rest(problem, rho)
    if still is not None:
        excess = excess + _effort_excess(problem, still.efforts.tau, still.efforts.force)
    defined = np.all(np.isfinite(point), axis=-1)
    with np.errstate(invalid="ignore"):
        value = np.max(point, axis=-1) if problem.kind == "peak" else point @ problem.weights
        violation = np.sum(excess, axis=-1)
    value, violation = np.where(defined, value, np.inf), np.where(defined, violation, np.inf)
    return _Judged(point, excess, value, violation, ranked(value, violation), jac.efforts)


def ranks(problem: DynamicProblem, rho: np.ndarray, rho_dot: np.ndarray, rho_ddot: np.ndarray) -> np.ndarray:
    """The rank (:attr:`ScheduleScore.rank`) of candidate schedules at once, rails (..., P, k) each -> (...)."""
    return _judge(problem, rho, rho_dot, rho_ddot).rank


def score(problem: DynamicProblem, rho: np.ndarray, rho_dot: np.ndarray, rho_ddot: np.ndarray) -> ScheduleScore:
    """The objective, violation and rank of one timed schedule, rails (P, k) each [m, m/s, m/s²]."""
    j = _judge(problem, rho, rho_dot, rho_ddot)
    return ScheduleScore(float(j.value), float(j.violation), float(j.rank), j.point, j.excess, j.efforts)


class PointTerms(NamedTuple):
    """Per-sample pieces for a gradient solver (module docstring), from one evaluation.

    Attributes:
        jacobian: the efforts and their derivatives (:class:`~prrr.core.schedule_jacobian.ScheduleJacobian`).
        value: the point objective g, shape (P,); value_q: ∂g/∂q, shape (P, k, 3) (zero for ``peak``,
            whose epigraph rows are built from the torques by the solver).
        rows: the limits' inequality rows G ≥ 0 at each sample, shape (P, r); rows_q: ∂G/∂q, shape
            (P, r, k, 3); r = 0 without limits.
    """

    jacobian: ScheduleJacobian
    value: np.ndarray
    value_q: np.ndarray
    rows: np.ndarray
    rows_q: np.ndarray


def _effort_rows(values: np.ndarray, deriv: np.ndarray, bound: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """1 − e/e_max ≥ 0 and 1 + e/e_max ≥ 0 per effort: values (P, n), deriv (P, n, k, 3), bound (n,)."""
    scaled, ds = values / bound, deriv / bound[:, None, None]
    return np.concatenate([1.0 - scaled, 1.0 + scaled], -1), np.concatenate([-ds, ds], 1)


def _geometry_rows(problem: DynamicProblem, jac: ScheduleJacobian) -> list[tuple[np.ndarray, np.ndarray]]:
    """The rows of ``elbow_min_deg``, ``type1_min`` and ``cond_max`` (those set), with their derivatives."""
    lim, red = problem.limits, problem.manip.redundant_index
    assert lim is not None
    k, n = len(red), jac.rows.shape[0]
    out: list[tuple[np.ndarray, np.ndarray]] = []

    def on_rho(d: np.ndarray) -> np.ndarray:
        """(P, r, k) derivatives in ρ → (P, r, k, 3) with zeros in ρ̇ and ρ̈."""
        full = np.zeros(d.shape + (3,))
        full[..., 0] = d
        return full

    sign = np.sign(jac.link_sine[:, red])
    sine_rho = sign * jac.link_sine_rho  # ∂|sin ψ_j|/∂ρ_j, (P, k)
    diag = np.eye(k)[None]  # rail j moves leg j's rows only
    if lim.sin_elbow_min is not None:
        value = np.abs(jac.link_sine[:, red]) / lim.sin_elbow_min - 1.0
        out.append((value, on_rho(diag * (sine_rho / lim.sin_elbow_min)[:, :, None])))
    if lim.type1_min is not None:
        along = np.abs(jac.along_rail)
        use = along > np.abs(jac.link_sine[:, red])
        ind = np.where(use, along, np.abs(jac.link_sine[:, red]))
        d = np.where(use, np.sign(jac.along_rail) * jac.along_rail_rho, sine_rho)
        out.append((ind / lim.type1_min - 1.0, on_rho(diag * (d / lim.type1_min)[:, :, None])))
    if lim.cond_max is not None:
        cond, s, u, vt = _cond(jac.rows)
        dsig = np.zeros((n, 2, k))
        for j, i in enumerate(red):  # dσ = u[i] (da_i · v) for the largest and the smallest singular value
            for slot, col in enumerate((0, 2)):
                dsig[:, slot, j] = u[:, i, col] * np.einsum("pc,pc->p", jac.rows_rho[:, j], vt[:, col])
        dcond = cond[:, None] * (dsig[:, 0] / s[:, :1] - dsig[:, 1] / s[:, 2:])
        out.append(((1.0 - cond / lim.cond_max)[:, None], on_rho((-dcond / lim.cond_max)[:, None, :])))
    return out


def point_terms(problem: DynamicProblem, rho: np.ndarray, rho_dot: np.ndarray, rho_ddot: np.ndarray) -> PointTerms:
    """The point objective, the limits' rows and their derivatives at one schedule, rails (P, k) each."""
    jac = schedule_jacobian(problem.manip, problem.path, rho, rho_dot, rho_ddot)
    tau, force = jac.efforts.tau, jac.efforts.force
    value = _point_objective(problem, tau, force)
    n, k = value.shape[0], problem.manip.dokr
    value_q = np.zeros((n, k, 3))
    if problem.kind != "peak":
        value_q = 2.0 * np.einsum("pi,pijd->pjd", tau, jac.tau)
        if problem.kind == "all":
            value_q = value_q + 2.0 * problem.length**2 * np.einsum("pi,pijd->pjd", force, jac.force)
    pieces: list[tuple[np.ndarray, np.ndarray]] = []
    lim, red = problem.limits, problem.manip.redundant_index
    if lim is not None and lim.any:
        if lim.torque_max is not None:
            pieces.append(_effort_rows(tau, jac.tau, np.array(lim.torque_max)))
        if lim.rail_force_max is not None:
            pieces.append(_effort_rows(force[:, red], jac.force[:, red], np.array(lim.rail_force_max)[red]))
        pieces += _geometry_rows(problem, jac)
        still = _at_rest(problem, rho)
        if still is not None:
            only_rho = np.array([1.0, 0.0, 0.0])  # the rails at rest: their rates are not the schedule's
            room = 1.0 - HOLD_MARGIN
            if lim.torque_max is not None:
                bound = np.array(lim.torque_max) * room
                pieces.append(_effort_rows(still.efforts.tau, still.tau * only_rho, bound))
            if lim.rail_force_max is not None:
                bound = np.array(lim.rail_force_max)[red] * room
                pieces.append(_effort_rows(still.efforts.force[:, red], still.force[:, red] * only_rho, bound))
    rows = np.concatenate([p[0] for p in pieces], 1) if pieces else np.zeros((n, 0))
    rows_q = np.concatenate([p[1] for p in pieces], 1) if pieces else np.zeros((n, 0, k, 3))
    return PointTerms(jac, value, value_q, rows, rows_q)
