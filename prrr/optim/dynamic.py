"""The dynamic optimiser: rail schedules smooth in time that need the least effort with inertia.

The problem (:class:`~prrr.optim.dynamic_terms.DynamicProblem`): a timed path of P samples, the k redundant
rails free within their box, the objective computed on the efforts with inertia (time mean, or the peak)
and every limit kept (:mod:`prrr.optim.dynamic_terms`). The schedules are clamped B-splines of the rails
over the samples' times (:mod:`prrr.core.splines`: continuous rate and acceleration, at rest at both ends
when the problem says so), so the unknowns are their free coefficients z (m, k), and

- the rails' box holds at every instant as bounds on z, the rate and acceleration limits as linear rows
  on the hulls' coefficients (D1 E z, D2 E z), also at every instant;
- the objective's gradient is exact: ∂J/∂z_j = Σ_p w_p (Vᵀ ∂g_p/∂ρ_j + Rᵀ ∂g_p/∂ρ̇_j + Aᵀ ∂g_p/∂ρ̈_j) with
  the spline's sample matrices V, R, A and the analytic derivatives of the efforts
  (:mod:`prrr.core.schedule_jacobian`); the limits' rows likewise;
- ``peak`` is solved in its epigraph form: minimise s subject to s ∓ τ_i(p) ≥ 0 at every sample;
- the solver is SciPy's SLSQP (a sequential quadratic program on the exact gradients: tens of variables,
  dense rows), in scaled variables (z in [0, 1] per rail, the objective divided by its start's). Measured
  against IPOPT (CasADi 3.8.2, a limited-memory Hessian, the same callbacks, rows and starts, the 3-DOKR on
  the paper's line in 0.25 s: ``python -m benchmarks.solver_choice``): SLSQP took 0.41-0.61 s of CPU per
  start against IPOPT's 0.73-1.26 s, and ended lower (122.5 against 127.1 N²·m²; 136.0 against 141.8-148.1
  under a 0.5 m/s rail speed limit); IPOPT would pay off only with the model written in CasADi's symbols
  (exact Hessians), a second copy of the dynamics.

:func:`dynamic_minimize` starts from given quasi-static schedules (the path DP's, the GA's), each smoothed
into the spline space by least squares (:func:`prrr.core.splines.fit_coefficients`), and from
``settings.restarts`` seeded random smooth schedules screened among ``settings.screen``; it returns the best
schedule by :func:`~prrr.optim.dynamic_terms.score`'s rank among the solver's results, the smoothed starts
and the given schedules as they are (their C² interpolant, :func:`prrr.core.splines.interpolant`), so it is
never worse than any of them evaluated with inertia. Deterministic for a given ``rng`` seed.

SciPy and threadpoolctl (dependencies of the package) are imported when :func:`dynamic_minimize` runs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from prrr.core.splines import SplineBasis, evaluate, fit_coefficients, interpolant, spline_basis
from prrr.core.validate import Context, integer, number
from prrr.optim import ga, path
from prrr.optim.base import RAIL_STEP, MemoryEstimate, ObjectiveFn, OptimProgress, OptimResult, nbytes
from prrr.optim.dynamic_terms import DynamicProblem, PointTerms, ScheduleScore, point_terms, ranks, score

__all__ = [
    "DynamicSettings",
    "DynamicResult",
    "TimedObjective",
    "dynamic_minimize",
    "minimise",
    "progress_total",
    "registry_total",
    "memory_estimate",
    "schedule_of",
    "start_settings",
]

_FIELD = Context()
#: Random values per rail of a screened schedule (:attr:`DynamicSettings.screen`).
NODES = 4
#: Screened schedules closer than this to a better one (RMS of their coefficients' difference, a share of
#: each rail's range) are not restarted from.
APART = 0.25
#: Candidates × samples per evaluation of the screen: about 80 arrays of 3·k times this many float64
#: temporaries (the efforts' derivatives), 18 MB for three rails.
SCREEN_POINTS = 4096
#: The scaled objective of a schedule that passes through an undefined sample (unreachable or singular):
#: far above the start's 1, so that the solver's line search steps back.
_UNDEFINED = 1e6


@dataclass(frozen=True)
class DynamicSettings:
    """Settings of :func:`dynamic_minimize`.

    Attributes:
        coefficients: B-splines per rail n (≥ 6): the schedule's freedom (n − 4 free at rest).
        degree: of the splines, 3 (cubic: continuous ρ̇, ρ̈) or 5 (quintic: a continuous jerk too).
        iterations: SLSQP iterations per start (≥ 1).
        tolerance: SLSQP's ``ftol`` on the objective divided by its start's (> 0).
        screen: seeded random smooth schedules judged at once (≥ 0): each rail through ``NODES`` random
            values in its box, spread evenly over the coefficients.
        restarts: how many of them the solver also starts from (0 ≤ restarts ≤ screen): the best, then
            the best of those unlike every one chosen (:data:`APART`): the objective with inertia has several
            basins, and a quasi-static schedule need not lie in the best.
        start_resolution: lattice nodes per rail of the path DP whose quasi-static schedule the registry's
            method starts from (:func:`minimise`; ≥ 2): a start needs no fine lattice, the solver refines it.
    """

    coefficients: int = 12
    degree: int = 3
    iterations: int = 200
    tolerance: float = 1e-9
    screen: int = 64
    restarts: int = 2
    start_resolution: int = 21

    def __post_init__(self) -> None:
        def put(name: str, value: object) -> None:
            object.__setattr__(self, name, value)

        put("coefficients", integer(_FIELD.at("coefficients"), self.coefficients, low=6))
        degree = integer(_FIELD.at("degree"), self.degree, low=3, high=5)
        if degree == 4:
            raise _FIELD.at("degree").error("expected 3 (cubic) or 5 (quintic), got 4")
        put("degree", degree)
        put("iterations", integer(_FIELD.at("iterations"), self.iterations, low=1))
        put("tolerance", number(_FIELD.at("tolerance"), self.tolerance, low=0.0, strict_low=True))
        put("screen", integer(_FIELD.at("screen"), self.screen, low=0))
        put("restarts", integer(_FIELD.at("restarts"), self.restarts, low=0, high=self.screen))
        put("start_resolution", integer(_FIELD.at("start_resolution"), self.start_resolution, low=2))


class DynamicResult(NamedTuple):
    """The best timed schedule found.

    Attributes:
        rho, rho_dot, rho_ddot: the redundant rails at the samples, shape (P, k) [m, m/s, m/s²].
        coefficients: the spline's full coefficients c, shape (n, k) [m]; knots (n + degree + 1,) [s] and
            degree: ρ(t) = Σ c_j N_j(t) between the samples too (:func:`prrr.core.splines.evaluate`).
        score: its :class:`~prrr.optim.dynamic_terms.ScheduleScore` (objective, violation, efforts).
        start: which start it came from (the given starts in order, then the restarts).
        source: ``optimised`` (the solver's end), ``smoothed`` (a start smoothed into the spline space) or
            ``as_is`` (a given schedule itself, :func:`prrr.core.splines.interpolant`: no better was found).
        start_scores: the smoothed starts' scores, in the given order; as_is_scores: the given schedules'.
        evaluations: schedules evaluated with their derivatives; iterations: SLSQP iterations in all.
    """

    rho: np.ndarray
    rho_dot: np.ndarray
    rho_ddot: np.ndarray
    coefficients: np.ndarray
    knots: np.ndarray
    degree: int
    score: ScheduleScore
    start: int
    source: str
    start_scores: tuple[ScheduleScore, ...]
    as_is_scores: tuple[ScheduleScore, ...]
    evaluations: int
    iterations: int


class _Candidate(NamedTuple):
    """A schedule the result may be: its samples, spline, score and where it came from."""

    schedule: tuple[np.ndarray, np.ndarray, np.ndarray]
    knots: np.ndarray
    coefficients: np.ndarray
    degree: int
    score: ScheduleScore
    start: int
    source: str


def progress_total(settings: DynamicSettings, starts: int) -> int:
    """What :func:`dynamic_minimize` counts its progress to: one unit per start."""
    return int(starts) + settings.restarts


def schedule_of(basis: SplineBasis, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ρ, ρ̇, ρ̈ at the samples, shape (P, k) each, of the free coefficients z (m, k)."""
    return basis.value @ z, basis.rate @ z, basis.accel @ z


class _Program:
    """One SLSQP problem in scaled variables x = (z − lower)/(upper − lower) (flattened (m, k), then s for
    ``peak``): its memoised evaluation, objective, rows and their exact Jacobians."""

    def __init__(self, problem: DynamicProblem, basis: SplineBasis, start: np.ndarray) -> None:
        self.problem, self.basis = problem, basis
        self.m, self.k = basis.size, problem.manip.dokr
        self.lo, self.span = problem.lower, problem.upper - problem.lower
        self.stack = np.stack([basis.value, basis.rate, basis.accel])  # (3, P, m)
        self.peak = problem.kind == "peak"
        self.evaluations = 0
        self._x: np.ndarray | None = None
        self._terms: PointTerms | None = None
        first = self._at(self.x_of(start))
        value = np.nanmax(first.value) if self.peak else float(np.dot(problem.weights, first.value))
        self.scale = float(value) if np.isfinite(value) and value > 0 else 1.0
        self.linear = self._hulls()

    def x_of(self, z: np.ndarray, s: float = 1.0) -> np.ndarray:
        x = ((z - self.lo) / self.span).ravel()
        return np.append(x, s) if self.peak else x

    def z_of(self, x: np.ndarray) -> np.ndarray:
        return self.lo + self.span * x[: self.m * self.k].reshape(self.m, self.k)

    def _at(self, x: np.ndarray) -> PointTerms:
        if self._x is None or not np.array_equal(x, self._x):
            self._terms = point_terms(self.problem, *schedule_of(self.basis, self.z_of(x)))
            self._x = x.copy()
            self.evaluations += 1
        assert self._terms is not None
        return self._terms

    def _chain(self, d: np.ndarray) -> np.ndarray:
        """Derivatives in q (P, r, k, 3) → in x (P·r, m·k): row r at sample p has B_q[p, :] ⊗ ∂G/∂q (no sum
        over samples), summed over q = ρ, ρ̇, ρ̈."""
        out = np.zeros(d.shape[:2] + (self.m, self.k))
        for q in range(3):
            out += self.stack[q][:, None, :, None] * d[:, :, None, :, q]
        out *= self.span
        return out.reshape(d.shape[0] * d.shape[1], self.m * self.k)

    def _defined(self, t: PointTerms) -> bool:
        return bool(np.all(np.isfinite(t.jacobian.efforts.tau)))

    def objective(self, x: np.ndarray) -> float:
        if self.peak:
            return float(x[-1])
        t = self._at(x)
        return float(np.dot(self.problem.weights, t.value)) / self.scale if self._defined(t) else _UNDEFINED

    def gradient(self, x: np.ndarray) -> np.ndarray:
        if self.peak:
            return np.append(np.zeros(self.m * self.k), 1.0)
        t = self._at(x)
        if not self._defined(t):
            return np.zeros(x.shape)
        weighted = self.problem.weights[:, None, None] * t.value_q
        grad = sum(self.stack[q].T @ weighted[:, :, q] for q in range(3))  # Σ_q B_qᵀ ∂J/∂q, (m, k)
        return (grad * self.span).ravel() / self.scale

    def _values(self, t: PointTerms) -> np.ndarray:
        """Every nonlinear row (the epigraph's for ``peak`` without s, then the limits'), shape (P, r)."""
        if not self.peak:
            return t.rows
        tau = t.jacobian.efforts.tau / self.scale
        return np.concatenate([-tau, tau, t.rows], 1)

    def rows(self, x: np.ndarray) -> np.ndarray:
        t = self._at(x)
        if not self._defined(t):
            return -np.ones(self._count(t))
        rows = self._values(t)
        if self.peak:
            rows[:, :6] += x[-1]
        return rows.ravel()

    def rows_jacobian(self, x: np.ndarray) -> np.ndarray:
        t = self._at(x)
        if not self._defined(t):
            return np.zeros((self._count(t), x.size))
        if not self.peak:
            return self._chain(t.rows_q)
        d = t.jacobian.tau / self.scale
        dx = self._chain(np.concatenate([-d, d, t.rows_q], 1))
        epigraph = np.zeros((t.rows.shape[0], 6 + t.rows.shape[1]))
        epigraph[:, :6] = 1.0
        return np.concatenate([dx, epigraph.reshape(-1, 1)], 1)

    def _count(self, t: PointTerms) -> int:
        return t.rows.size + (6 * t.rows.shape[0] if self.peak else 0)

    def _hulls(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The rate and acceleration limits on the hulls as L x + l ≥ 0 (rows scaled by the limit), or None."""
        blocks, offsets = [], []
        for hull, bound in ((self.basis.rate_hull, self.problem.speed), (self.basis.accel_hull, self.problem.accel)):
            if bound is None:
                continue
            for j in range(self.k):
                h = hull / bound[j]
                g = np.zeros((h.shape[0], self.m, self.k))
                g[:, :, j] = h * self.span[j]
                base = h @ np.full(self.m, self.lo[j])
                for sign in (1.0, -1.0):
                    blocks.append(-sign * g.reshape(h.shape[0], -1))
                    offsets.append(1.0 - sign * base)
        if not blocks:
            return None
        mat = np.concatenate(blocks)
        if self.peak:
            mat = np.concatenate([mat, np.zeros((mat.shape[0], 1))], 1)
        return mat, np.concatenate(offsets)


def _solve(
    problem: DynamicProblem, basis: SplineBasis, z0: np.ndarray, settings: DynamicSettings
) -> tuple[np.ndarray, int, int]:
    """One SLSQP run from z0: the coefficients it ends at, its evaluations and iterations."""
    from scipy.optimize import minimize  # imported where it runs: a study without it never loads SciPy

    prog = _Program(problem, basis, z0)
    x0 = prog.x_of(z0)
    bounds = [(0.0, 1.0)] * (prog.m * prog.k) + ([(0.0, None)] if prog.peak else [])
    constraints: list[dict[str, Any]] = []
    if prog.linear is not None:
        mat, off = prog.linear
        constraints.append({"type": "ineq", "fun": lambda x: mat @ x + off, "jac": lambda x: mat})
    if prog.peak or (problem.limits is not None and problem.limits.any):
        constraints.append({"type": "ineq", "fun": prog.rows, "jac": prog.rows_jacobian})
    res = minimize(
        prog.objective, x0, jac=prog.gradient, method="SLSQP", bounds=bounds, constraints=constraints,
        options={"maxiter": settings.iterations, "ftol": settings.tolerance},
    )  # fmt: skip
    x = np.clip(np.asarray(res.x, dtype=float), 0.0, 1.0)
    return prog.z_of(x), prog.evaluations, int(res.nit)


def _screened(
    problem: DynamicProblem, basis: SplineBasis, settings: DynamicSettings, rng: np.random.Generator
) -> list[np.ndarray]:
    """The ``restarts`` best of ``screen`` seeded random smooth schedules' coefficients (m, k), best first."""
    if settings.restarts == 0:
        return []
    m, k = basis.size, problem.manip.dokr
    lo, hi = problem.lower, problem.upper
    nodes = lo + (hi - lo) * rng.random((settings.screen, NODES, k))
    at = np.linspace(0.0, NODES - 1.0, m)
    left = np.minimum(np.floor(at).astype(int), NODES - 2)
    w = (at - left)[None, :, None]
    z = (1.0 - w) * nodes[:, left] + w * nodes[:, left + 1]  # (screen, m, k)
    chunk = max(1, SCREEN_POINTS // basis.value.shape[0])  # candidates per call: bounded temporaries

    def judged(part: np.ndarray) -> np.ndarray:
        return ranks(problem, *(np.einsum("pm,nmk->npk", b, part) for b in (basis.value, basis.rate, basis.accel)))

    rank = np.concatenate([judged(z[i : i + chunk]) for i in range(0, len(z), chunk)])
    order = np.argsort(rank, kind="stable")
    unit = (z - lo) / (hi - lo)
    chosen: list[int] = []
    for i in order:  # the best first, then the best of those unlike every one chosen (other basins, likely)
        if all(np.sqrt(np.mean((unit[i] - unit[j]) ** 2)) >= APART for j in chosen):
            chosen.append(int(i))
        if len(chosen) == settings.restarts:
            break
    return [z[i] for i in chosen]


def dynamic_minimize(
    problem: DynamicProblem,
    starts: Sequence[np.ndarray],
    settings: DynamicSettings,
    rng: np.random.Generator,
    progress: OptimProgress | None = None,
) -> DynamicResult:
    """The best smooth timed schedule of the redundant rails from quasi-static starts (module docstring).

    Args:
        problem: the timed path, the objective and the limits.
        starts: schedules to start from, shape (P, k) each [m] (at least one): the path DP's and the GA's,
            say; each is smoothed into the spline space first.
        settings: :class:`DynamicSettings`.
        rng: draws the restarts' perturbations (``settings.restarts``).
        progress: ``progress(done, total)`` after each start, total :func:`progress_total`.

    Returns:
        :class:`DynamicResult`: never worse (by rank) than the smoothed starts, evaluated with inertia.
    """
    if not starts:
        raise ValueError("dynamic_minimize needs at least one start schedule of shape (P, k) [m]")
    import scipy.optimize  # noqa: F401 - loaded before the limit below, which covers only loaded libraries
    from threadpoolctl import threadpool_limits

    # One BLAS thread: the solver's arrays are tiny, and BLAS threads on a busy machine made SLSQP 20-50x
    # slower (they spin waiting for cores); a fixed count also fixes the rounding, whatever the machine.
    with threadpool_limits(limits=1, user_api="blas"):
        return _minimize(problem, starts, settings, rng, progress)


def _minimize(
    problem: DynamicProblem,
    starts: Sequence[np.ndarray],
    settings: DynamicSettings,
    rng: np.random.Generator,
    progress: OptimProgress | None,
) -> DynamicResult:
    want = (problem.times.size, problem.manip.dokr)
    if any(np.shape(s) != want for s in starts):
        raise ValueError(f"start schedules must have shape {want} [m], got {[np.shape(s) for s in starts]}")
    basis = spline_basis(problem.times, settings.coefficients, settings.degree, problem.rest)
    lo, hi = problem.lower, problem.upper
    given = [_as_is(problem, np.asarray(s, dtype=float), i) for i, s in enumerate(starts)]
    zs = [fit_coefficients(basis, np.asarray(s, dtype=float), lo, hi) for s in starts]
    smoothed = [_in_basis(problem, basis, z, i, "smoothed") for i, z in enumerate(zs)]
    zs += _screened(problem, basis, settings, rng)
    total = progress_total(settings, len(starts))
    best = min(given + smoothed, key=lambda c: c.score.rank)  # the first of equals
    evaluations = iterations = 0
    for i, z0 in enumerate(zs):
        z, ev, it = _solve(problem, basis, z0, settings)
        evaluations, iterations = evaluations + ev, iterations + it
        end = _in_basis(problem, basis, z, i, "optimised")
        if end.score.rank < best.score.rank:
            best = end
        if progress is not None:
            progress(i + 1, total)
    if progress is not None and len(zs) < total:  # fewer screened schedules unlike each other than restarts
        progress(total, total)
    return DynamicResult(
        *best.schedule, best.coefficients, best.knots, best.degree, best.score, best.start, best.source,
        tuple(c.score for c in smoothed), tuple(c.score for c in given), evaluations, iterations,
    )  # fmt: skip


def _in_basis(problem: DynamicProblem, basis: SplineBasis, z: np.ndarray, start: int, source: str) -> _Candidate:
    schedule = schedule_of(basis, z)
    return _Candidate(schedule, basis.knots, basis.tie @ z, basis.degree, score(problem, *schedule), start, source)


def _as_is(problem: DynamicProblem, rho: np.ndarray, start: int) -> _Candidate:
    """A given schedule as it is: the C² cubic through its samples (at rest where the problem is)."""
    knots, coef = interpolant(problem.times, rho, problem.rest)
    schedule = tuple(evaluate(knots, 3, coef, problem.times, d) for d in range(3))
    return _Candidate(
        (rho, schedule[1], schedule[2]), knots, coef, 3, score(problem, rho, *schedule[1:]), start, "as_is"
    )


# The registry's method (:data:`prrr.optim.OPTIMISERS` ``dynamic``): the one signature of every optimiser,
# with the timed problem carried by the objective it is handed.

#: Quasi-static schedules :func:`minimise` starts from: the path DP's and the GA's.
QUASI_STATIC_STARTS = 2


class TimedObjective:
    """A variant's quasi-static objective (an :data:`~prrr.optim.base.ObjectiveFn`, with whatever else it
    gives: ``signed``, ``lattice``) and its timed problem, which the ``dynamic`` method needs.

    Attributes:
        static: the quasi-static objective at the samples' poses (its starts' problem).
        problem: the timed problem (:class:`~prrr.optim.dynamic_terms.DynamicProblem`).
    """

    def __init__(self, static: ObjectiveFn, problem: DynamicProblem) -> None:
        self.static = static
        self.problem = problem

    def __call__(self, rho: np.ndarray, idx: np.ndarray) -> np.ndarray:
        return self.static(rho, idx)

    def __getattr__(self, name: str) -> Any:
        if name in ("static", "problem"):  # not set yet (unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.static, name)


def registry_total(settings: DynamicSettings, k: int, n_points: int) -> int:
    """What :func:`minimise` counts its progress to: the quasi-static starts, then :func:`progress_total`."""
    return QUASI_STATIC_STARTS + progress_total(settings, QUASI_STATIC_STARTS)


def start_settings(settings: DynamicSettings) -> path.PathSettings:
    """The path DP's settings of the quasi-static start :func:`minimise` solves first (``start_resolution``)."""
    return path.PathSettings(max_rail_step=RAIL_STEP, resolution=settings.start_resolution)


def memory_estimate(settings: DynamicSettings, k: int, n_points: int, evaluation_bytes: int) -> MemoryEstimate:
    """The larger of its starts' peaks (the path DP on its coarse lattice, the GA) and of its screen's
    temporaries (:data:`SCREEN_POINTS` × 80 arrays of 3·k float64)."""
    starts = [
        path.memory_estimate(start_settings(settings), k, n_points, evaluation_bytes),
        ga.memory_estimate(ga.GASettings(), k, n_points, evaluation_bytes),
    ]
    own = MemoryEstimate(nbytes(SCREEN_POINTS, 80, 3 * max(k, 1)), "screen")
    return max([*starts, own], key=lambda m: m.bytes)


def minimise(
    f: ObjectiveFn,
    lower: np.ndarray,
    upper: np.ndarray,
    n_points: int,
    settings: DynamicSettings,
    rng: np.random.Generator,
    progress: OptimProgress | None = None,
) -> OptimResult:
    """The registry's ``dynamic`` method: the path DP's and the GA's quasi-static schedules of ``f``, then
    :func:`dynamic_minimize` of ``f.problem`` from them.

    Args:
        f: a :class:`TimedObjective` (the study makes one where the experiment has ``trajectory.timing``).
        lower, upper: the rail box, shape (k,) [m]; n_points: P.
        settings: :class:`DynamicSettings`; rng: the GA's and the restarts' random numbers.
        progress: ``progress(done, total)`` up to :func:`registry_total`.

    Returns:
        the :class:`~prrr.optim.base.OptimResult` with the schedule's own ``rates``; ``value`` is the point
        objective with inertia at each sample.

    Raises:
        TypeError: ``f`` carries no timed problem.
    """
    if not isinstance(f, TimedObjective):
        raise TypeError("the dynamic method needs a timed problem: a TimedObjective (trajectory.timing)")
    total = registry_total(settings, len(lower), n_points)
    tick = (lambda done, _total: progress(done, total)) if progress is not None else None
    starts = [
        path.path_minimize(f.static, lower, upper, n_points, start_settings(settings), rng).rho,
        ga.ga_minimize(f.static, lower, upper, n_points, ga.GASettings(), rng).rho,
    ]
    if tick is not None:
        tick(QUASI_STATIC_STARTS, total)
    shifted = (lambda done, _total: tick(QUASI_STATIC_STARTS + done, total)) if tick is not None else None
    res = dynamic_minimize(f.problem, starts, settings, rng, shifted)
    return OptimResult(
        rho=res.rho,
        value=res.score.point_value,
        evaluations=res.evaluations,
        iterations=res.iterations,
        rates=(res.rho_dot, res.rho_ddot),
    )
