"""Path-continuous rail schedules: the best schedule a real rail can follow.

The paper optimises every trajectory point on its own, so its optimal rail positions may jump from
one end of a rail to the other between two points 1 mm apart. Here the whole schedule
ρ(0), …, ρ(P−1) (shape (P, k) [m]) is optimised at once,

    minimise  Σ_p f_p(ρ(p))        (criterion ``sum``)   or   max_p f_p(ρ(p))   (``max``)
    subject to  lower ≤ ρ(p) ≤ upper  and  |ρ_i(p+1) − ρ_i(p)| ≤ max_rail_step  for every rail i,

exactly on a lattice over the rail box, by dynamic programming over the trajectory points:

    D_0 = c_0,   D_p = c_p ⊕ min_{j ∈ box(i, w)} D_{p−1}[j]      (⊕ = + for ``sum``, max for ``max``)

with c_p the objective at point p on every lattice node and box(i, w) the nodes within w lattice
steps of node i along every axis, w = ⌊max_rail_step / spacing + 1e-9⌋ (per axis). The box is a
product of intervals, so the minimum over it is separable: a running (sliding-window) minimum of
half-width w along each axis in turn (:func:`~prrr.optim.window.running_min`, by repeated doubling: log2(2w+1) + 1
vector operations per axis, one reduction when the window spans the axis), never a minimum over
pairs of nodes. Every D_p is kept (float64), and the optimal lattice path is recovered backwards
from the best final node, each predecessor being the argmin of D_{p−1} over the box around the
current node (the forward pass keeps no argmin: on this hardware the index bookkeeping cost
several times the filter itself). Then each ρ(p) is refined locally in continuous ρ
(coordinate-wise pattern search, even and odd points alternately), accepting only moves that lower
f_p, stay in the box and keep the step bound to both neighbours, so the criterion never increases.

If every lattice schedule meets an infeasible node (``inf``) somewhere, the DP is solved again with
infeasible nodes priced above any finite schedule: the schedule with the fewest infeasible points
is returned, ties broken by the smallest sum of the finite values (for both criteria); its
``value`` holds ``inf`` at those points.

Type II crossings: with a :class:`~prrr.optim.base.SignedObjectiveFn` (the study's objective is one),
the schedule keeps the sign of det J_x: a transition to a node of the other sign is excluded, so a
schedule that changes sign between two points (passing a Type II singularity between them, whatever
the samples say) is taken only where every schedule within the bounds does. Then the result has the
fewest sign changes, then the least criterion, and its ``sign_lost_at`` names the first point that no
sign-keeping schedule from point 0 reaches. (Fewest infeasible points still come first, then sign
changes, then the sum of the finite values.) This costs little over the plain DP, which runs first:

- its schedule changes sign nowhere: it is the answer;
- else a pass of integer keys capped at 1 (:func:`~prrr.optim.sign_keeping.sign_keys`, two uint8 window
  minima per stage, stopping at the first point no sign-keeping schedule reaches; in a sweep, monotone
  in the bound, so a bound between two with the same point is not computed) finds that point; if the
  schedule changes sign once and there is such a point, it has the fewest changes possible and is the
  answer (the paper's line: every rail position has one sign at the start and the other one later);
- else the lexicographic DP (:func:`~prrr.optim.sign_keeping.lexicographic`: keys of sign changes
  forward and backward, then the criterion over the nodes of least total key, through tight
  transitions only) gives it.

The refinement keeps the count: it refuses a move that makes det J_x change sign between a point and
its neighbours more often than before.

Note: when max_rail_step is below the lattice spacing (upper − lower)/(resolution − 1), w = 0 and
the lattice admits only constant schedules; the refinement then moves the points only locally.
Choose ``resolution`` so that the spacing is at most max_rail_step (for 3-DOKR on the paper line
with a 1 mm bound, resolution 41 (1.25 mm) ends at a sum of τᵀτ of 16705 after refinement,
resolution 51 (1 mm) at 16327).

The pieces have modules of their own: the window minimum (:mod:`prrr.optim.window`), the lattice and its
DP (:mod:`prrr.optim.lattice`), keeping the sign (:mod:`prrr.optim.sign_keeping`); this module holds the
settings, the continuous refinement and the entry points.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Generator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from prrr.core.validate import Context, boolean, choice, integer, number
from prrr.optim.base import (
    MemoryEstimate,
    ObjectiveFn,
    OptimProgress,
    OptimResult,
    SignedObjectiveFn,
    check_box,
    check_count,
    nbytes,
)
from prrr.optim.lattice import Lattice, lattice_costs, lattice_dp, penalised_costs
from prrr.optim.sign_keeping import LostPoints, Schedule, bisection_order, keep_sign, key_dtype, solve
from prrr.optim.window import running_min

__all__ = [
    "PathSettings",
    "path_minimize",
    "path_sweep",
    "progress_total",
    "memory_estimate",
    "TRADEOFF_STEPS",
    "SPEED_KEYS",
    "running_min",
    "max_step_from_speed",
    "speed_keys",
]

CRITERIA = ("sum", "max")
#: Rail-step bounds [m] of the study's trade-off curve (:func:`path_sweep`; the experiment's own bound is added).
TRADEOFF_STEPS = (0.0, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, float("inf"))
#: Refinement: scales h/2, h/4, … (h the lattice spacing), and sweeps per scale at most.
_REFINE_SCALES = 8
_REFINE_SWEEPS = 3
#: Refinement candidate offsets, in units of the current scale (plus both ends of the allowed interval).
_REFINE_OFFSETS = (-2.0, -1.0, 1.0, 2.0)
#: Keys of the experiment file's ``optimizer.path`` section besides the settings' fields: a rail speed
#: [m/s] and the time to travel the trajectory [s], which give ``max_rail_step`` (:func:`speed_keys`).
SPEED_KEYS = ("rail_speed", "traversal_time")
#: Relative key paths of the settings' own fields (see :class:`prrr.core.validate.Context`).
_FIELD = Context()


@dataclass(frozen=True)
class PathSettings:
    """Settings of :func:`path_minimize`.

    Attributes:
        max_rail_step: largest |ρ_i(p+1) − ρ_i(p)| of every rail between consecutive trajectory
            points [m]; ``math.inf`` leaves the rails free (the per-point optimum on the lattice).
        resolution: lattice nodes per rail axis over [lower, upper] (≥ 2).
        criterion: ``sum`` (minimise the sum of the objective along the path) or ``max`` (minimise
            its maximum: the minimax schedule).
        refine: refine the lattice schedule locally in continuous ρ, keeping the step bound.
        chunk: trajectory points per objective call (each call evaluates every lattice node at
            ``chunk`` points), which bounds the objective's memory.

    Memory: the DP keeps its value function, P × resolution^k float64, and :func:`path_sweep` (what
    the study runs) also the lattice costs, P × resolution^k more, and a penalised copy when no
    schedule avoids infeasible nodes (:func:`memory_estimate`: 127 MB per copy for 41³ nodes over
    231 points). An experiment file whose estimate exceeds :func:`prrr.optim.base.memory_limit`
    (min(8 GiB, half of MemAvailable)) is refused.
    """

    max_rail_step: float
    resolution: int = 41
    criterion: str = "sum"
    refine: bool = True
    chunk: int = 1

    def __post_init__(self) -> None:
        def put(name: str, value: object) -> None:
            object.__setattr__(self, name, value)

        put("max_rail_step", number(_FIELD.at("max_rail_step"), self.max_rail_step, low=0.0, allow_inf=True))
        put("resolution", integer(_FIELD.at("resolution"), self.resolution, low=2))
        put("chunk", integer(_FIELD.at("chunk"), self.chunk, low=1))
        choice(_FIELD.at("criterion"), self.criterion, CRITERIA)
        boolean(_FIELD.at("refine"), self.refine)


def max_step_from_speed(speed: float, traversal_time: float, n_points: int) -> float:
    """The rail-step bound of a rail speed: speed · traversal_time / (n_points − 1) [m].

    Args:
        speed: largest rail speed [m/s] (≥ 0, may be ``inf``).
        traversal_time: time to travel the whole trajectory [s] (> 0), points equally spaced in time.
        n_points: trajectory points (≥ 2).

    Raises:
        ValueError, TypeError: values out of those ranges (the experiment file's are checked by
            :func:`speed_keys`).
    """
    if isinstance(speed, bool) or not isinstance(speed, int | float) or math.isnan(speed) or speed < 0:
        raise ValueError(f"rail speed must be a number >= 0 [m/s], got {speed!r}")
    if (
        isinstance(traversal_time, bool)
        or not isinstance(traversal_time, int | float)
        or not math.isfinite(traversal_time)
        or traversal_time <= 0
    ):
        raise ValueError(f"traversal time must be a positive finite number [s], got {traversal_time!r}")
    return float(speed) * float(traversal_time) / (check_count("n_points", n_points, 2) - 1)


def speed_keys(ctx: Context, section: dict[str, Any], n_points: int) -> dict[str, Any]:
    """An ``optimizer.path`` section with ``rail_speed`` [m/s] and ``traversal_time`` [s] (:data:`SPEED_KEYS`)
    instead of ``max_rail_step``: the same section with the bound per point (:func:`max_step_from_speed`
    over ``n_points`` trajectory points, at least 2). A section without them is returned as it is.

    Raises:
        ConfigError: at ``ctx`` (the section's key path): one key without the other, either of them with
            ``max_rail_step``, or a bad value.
    """
    if not any(key in section for key in SPEED_KEYS):
        return section
    for key in SPEED_KEYS:
        if key not in section:
            raise ctx.at(key).error("rail_speed and traversal_time go together (or give max_rail_step)")
    if "max_rail_step" in section:
        raise ctx.at("max_rail_step").error("give either max_rail_step or rail_speed with traversal_time, not both")
    section = dict(section)
    speed = number(ctx.at("rail_speed"), section.pop("rail_speed"), low=0.0, allow_inf=True)
    time = number(ctx.at("traversal_time"), section.pop("traversal_time"), low=0.0, strict_low=True)
    section["max_rail_step"] = max_step_from_speed(speed, time, max(n_points, 2))
    return section


def progress_total(settings: PathSettings, k: int, n_points: int) -> int:
    """The total that :func:`path_minimize` and :func:`path_sweep` count their progress to: P."""
    return int(n_points)


def memory_estimate(settings: PathSettings, k: int, n_points: int, evaluation_bytes: int) -> MemoryEstimate:
    """Peak memory of :func:`path_sweep` (and so of :func:`path_minimize`) [bytes], and the setting that sizes it.

    Args:
        settings: the settings; k: redundant rails; n_points: trajectory points P.
        evaluation_bytes: the objective's temporaries per candidate and point in one call
            (:data:`prrr.core.objective.EVALUATION_BYTES`).

    For G = resolution^k lattice nodes (float64): the node coordinates (twice while built), then the
    larger of two stages. Evaluation: P × G (the value function of :func:`path_minimize`, or the
    stored costs of :func:`path_sweep`), the signs of det J_x (1 byte per node and point) and, per
    objective call, the candidates of ``chunk`` points, their values and the objective's
    temporaries. DP: the stored costs and signs, then either a penalised copy (when no schedule
    avoids infeasible nodes) and the value function, or (when the best schedule changes the sign of
    det J_x and another may change it less often) the value function and two integer keys per node
    and point (:func:`~prrr.optim.sign_keeping.lexicographic`), and the window filter's padded buffers
    (at most 9·G per axis, and 3·G more), and a few arrays of G.
    """
    P, G = int(n_points), int(settings.resolution) ** k
    n = min(P, int(settings.chunk))
    points = 2 * nbytes(G, k)
    chunk = n * G * (evaluation_bytes + 8 * (k + 2))
    signs = nbytes(P, G, itemsize=1)
    evaluation = nbytes(P, G) + signs + chunk
    keys = 2 * nbytes(P, G, itemsize=key_dtype(2 * (P * P + P) + 2).itemsize)
    dp = nbytes(P, G) + signs + max(2 * nbytes(P, G), nbytes(P, G) + keys) + (9 * k + 3) * nbytes(G) + 8 * nbytes(G)
    key = "chunk" if evaluation > dp and chunk > nbytes(P, G) else "resolution"
    return MemoryEstimate(points + max(evaluation, dp), key)


# --------------------------------------------------------------------------------------------------
# Continuous refinement


def _evaluate(f: ObjectiveFn, rho: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Objective values (NaN as inf) and, for a :class:`~prrr.optim.base.SignedObjectiveFn`, the sign of
    det J_x (0 where the value is inf), shape (P', N) each; the signs are None for another objective."""
    sg: np.ndarray | None = None
    if isinstance(f, SignedObjectiveFn):
        vals, sg = (np.asarray(a, dtype=float) for a in f.signed(rho, idx))
    else:
        vals = np.asarray(f(rho, idx), dtype=float)
    vals = np.where(np.isnan(vals), np.inf, vals)
    if sg is not None:
        sg = np.where(np.isfinite(vals), np.sign(np.nan_to_num(sg)), 0.0)
    return vals, sg


#: What a refinement asks the objective: candidates (P', N, k) [m] at trajectory points (P',); and what
#: it is answered: their values and signs (:func:`_evaluate`).
_Ask = tuple[np.ndarray, np.ndarray]
_Answer = tuple[np.ndarray, np.ndarray | None]


def _refinement(
    rho: np.ndarray,
    value: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    max_rail_step: float,
    spacing: np.ndarray,
    sign: np.ndarray | None = None,
) -> Generator[_Ask, _Answer, int]:
    """Coordinate-wise pattern search on each ρ(p), in place; returns the objective evaluations spent.

    A generator: it yields the candidates it needs evaluated (``(trial, points)``) and is sent their
    :func:`_evaluate` (``(values, signs)``), so that :func:`_lockstep` evaluates the refinements of a
    sweep's bounds in one objective call per step (a candidate's value does not depend on its company).

    Points of one parity move together (their step constraints involve only points of the other
    parity). A move of rail i at point p is tried at offsets of the current scale (h/2, h/4, … of
    the lattice spacing h) and at both ends of the interval that the box and the step bound to both
    neighbours allow; it is taken only if it lowers f_p strictly. Hence every f_p, their sum and
    their maximum are non-increasing and the constraint holds throughout. With ``sign`` (shape (P,),
    the sign of det J_x at each point, 0 where undefined; updated in place, the objective then is a
    :class:`~prrr.optim.base.SignedObjectiveFn`) a move is also refused if it makes det J_x change sign
    between p and its neighbours more often than before: the number of sign changes never grows, and a
    schedule that keeps the sign keeps it.
    """
    P, k = rho.shape
    evaluations = 0
    offsets = np.array(_REFINE_OFFSETS)
    d = max_rail_step
    for r in range(_REFINE_SCALES):
        scale = spacing / 2.0 ** (r + 1)
        for _ in range(_REFINE_SWEEPS):
            improved = False
            for ax in range(k):
                if scale[ax] == 0.0:
                    continue
                for parity in (0, 1):
                    pts = np.arange(parity, P, 2)
                    if pts.size == 0:
                        continue
                    x = rho[pts, ax]
                    lo = np.full(pts.size, lower[ax])
                    hi = np.full(pts.size, upper[ax])
                    if math.isfinite(d):
                        for nb in (pts - 1, pts + 1):
                            has = (nb >= 0) & (nb < P)
                            y = rho[np.clip(nb, 0, P - 1), ax]
                            lo = np.where(has, np.maximum(lo, y - d), lo)
                            hi = np.where(has, np.minimum(hi, y + d), hi)
                    cand = np.concatenate([x[:, None] + scale[ax] * offsets, lo[:, None], hi[:, None]], axis=1)
                    cand = np.minimum(np.maximum(cand, lo[:, None]), hi[:, None])
                    # An empty interval (a lattice step a rounding error over the bound): stay put.
                    cand = np.where((lo <= hi)[:, None], cand, x[:, None])
                    trial = np.repeat(rho[pts][:, None, :], cand.shape[1], axis=1)
                    trial[:, :, ax] = cand
                    vals, sg = yield trial, pts
                    if sign is not None and sg is not None:
                        left = np.where(pts > 0, sign[np.maximum(pts - 1, 0)], 0.0)[:, None]
                        right = np.where(pts < P - 1, sign[np.minimum(pts + 1, P - 1)], 0.0)[:, None]
                        before = (sign[pts][:, None] * left < 0).astype(int) + (sign[pts][:, None] * right < 0)
                        after = (sg * left < 0).astype(int) + (sg * right < 0)
                        vals = np.where(after > before, np.inf, vals)
                    evaluations += vals.size
                    j = np.argmin(vals, axis=1)
                    v = vals[np.arange(pts.size), j]
                    better = v < value[pts]
                    if better.any():
                        rho[pts[better], ax] = cand[better, j[better]]
                        value[pts[better]] = v[better]
                        if sign is not None and sg is not None:
                            sign[pts[better]] = sg[better, j[better]]
                        improved = True
            if not improved:
                break
    return evaluations


def _lockstep(f: ObjectiveFn, runs: Sequence[Generator[_Ask, _Answer, int]]) -> list[int]:
    """Run refinements (:func:`_refinement`) side by side, one objective call per step for all that still
    ask; returns each one's evaluations."""
    spent = [0] * len(runs)
    asked: dict[int, _Ask] = {}

    def step(i: int, answer: _Answer | None) -> None:
        try:
            asked[i] = next(runs[i]) if answer is None else runs[i].send(answer)
        except StopIteration as done:
            spent[i] = done.value
            asked.pop(i, None)

    for i in range(len(runs)):
        step(i, None)
    while asked:
        order = list(asked)
        trial = np.concatenate([asked[i][0] for i in order])
        vals, sg = _evaluate(f, trial, np.concatenate([asked[i][1] for i in order]))
        cuts = np.cumsum([asked[i][1].size for i in order])[:-1]
        signs = np.split(sg, cuts) if sg is not None else [None] * len(order)
        for i, v, s in zip(order, np.split(vals, cuts), signs, strict=True):
            step(i, (v, s))
    return spent


# --------------------------------------------------------------------------------------------------
# Public entry points


def _finish(
    f: ObjectiveFn,
    lat: Lattice,
    schedules: Sequence[Schedule],
    lower: np.ndarray,
    upper: np.ndarray,
    settings: Sequence[PathSettings],
    lattice_evaluations: int,
) -> list[OptimResult]:
    """The results of lattice schedules, each with its settings (its bound, whether to refine): evaluated at
    their nodes, then refined (:func:`_refinement`), all of them in the same objective calls."""
    if not schedules:
        return []
    P, n = schedules[0].nodes.shape[0], len(schedules)
    rhos = []
    for schedule in schedules:
        rho = np.empty((P, lat.k))
        for ax in range(lat.k):
            rho[:, ax] = lat.axes[ax][schedule.nodes[:, ax]]
        rhos.append(rho)
    values, signs = _evaluate(f, np.concatenate([r[:, None, :] for r in rhos]), np.tile(np.arange(P), n))
    value = np.split(values[:, 0], n)
    sign = [None] * n if signs is None else np.split(signs[:, 0], n)
    refined = [i for i in range(n) if settings[i].refine and lat.k and P]
    runs = [
        _refinement(rhos[i], value[i], lower, upper, settings[i].max_rail_step, lat.spacing, sign[i]) for i in refined
    ]
    spent = dict(zip(refined, _lockstep(f, runs), strict=True))
    return [
        OptimResult(rhos[i], value[i], lattice_evaluations + P + spent.get(i, 0), P, schedules[i].sign_lost_at)
        for i in range(n)
    ]


def path_minimize(
    f: ObjectiveFn,
    lower: np.ndarray,
    upper: np.ndarray,
    n_points: int,
    settings: PathSettings,
    rng: np.random.Generator | None = None,
    progress: OptimProgress | None = None,
) -> OptimResult:
    """The best rail schedule under a rail-step bound, by dynamic programming on a lattice.

    Args:
        f: the objective, ``f(rho (P', N, k), idx (P',)) -> (P', N)``, ``inf`` = infeasible; for a
            :class:`~prrr.optim.base.SignedObjectiveFn` the schedule keeps the sign of det J_x (module docstring).
        lower, upper: rail box, shape (k,) [m] (k = 0 allowed: the result is the objective along
            the trajectory).
        n_points: trajectory points P (the objective is called with indices 0 … P−1).
        settings: step bound, lattice resolution, criterion, refinement and chunk size.
        rng: unused (the DP is deterministic); taken so that every optimiser has one signature.
        progress: ``progress(done, total)`` with total = P: the trajectory points whose lattice
            costs are evaluated, after each chunk.

    Returns:
        rho (P, k) [m] with |Δρ_i| ≤ max_rail_step between consecutive points (up to rounding:
        1e-9 lattice spacing) and within [lower, upper]; value (P,) the objective there;
        evaluations (lattice nodes × points, plus refinement); iterations = P (DP stages);
        sign_lost_at: where no schedule within the bounds keeps the sign of det J_x (else None).

    The lattice costs are consumed point by point; memory is ``chunk`` × lattice size for the
    objective plus the value function D, 8 bytes per lattice node and point (P·resolution^k·8:
    127 MB for 41³ nodes over 231 points), and the signs of det J_x, 1 byte per node and point.
    If no lattice schedule avoids infeasible nodes, or the best one changes the sign of det J_x
    and another may change it less often, the objective is evaluated a second time, stored.
    """
    if not isinstance(settings, PathSettings):
        raise TypeError(f"settings must be a PathSettings, got {type(settings).__name__}")
    lower, upper = check_box(lower, upper, n_points)
    lat = Lattice(lower, upper, settings.resolution)
    w = lat.half_widths(settings.max_rail_step)
    signs: list[np.ndarray] = []
    costs = lattice_costs(f, lat, n_points, settings.chunk, progress, signs)
    buffer = np.empty((n_points,) + lat.dims)  # the DP's, shared by the fallback's second DP
    nodes, best = lattice_dp(costs, lat.dims, w, settings.criterion, n_points, buffer)
    evaluations = n_points * lat.size
    stored: list[np.ndarray] = []

    def again() -> list[np.ndarray]:
        nonlocal evaluations
        if not stored:
            stored.extend(lattice_costs(f, lat, n_points, settings.chunk, None))
            evaluations += n_points * lat.size
        return stored

    penalised = not math.isfinite(best)
    if penalised:
        nodes, _ = lattice_dp(penalised_costs(again()), lat.dims, w, "sum", n_points, buffer)
    schedule = keep_sign(nodes, penalised, again, signs or None, w, settings.criterion)
    return _finish(f, lat, [schedule], lower, upper, [settings], evaluations)[0]


def path_sweep(
    f: ObjectiveFn,
    lower: np.ndarray,
    upper: np.ndarray,
    n_points: int,
    settings: PathSettings,
    rng: np.random.Generator | None = None,
    progress: OptimProgress | None = None,
    *,
    max_rail_steps: Sequence[float],
) -> list[OptimResult]:
    """:func:`path_minimize` for several step bounds, evaluating the lattice only once.

    For trade-off curves (peak or mean objective against max_rail_step). The arguments are those
    of :func:`path_minimize`, and ``settings.max_rail_step`` is replaced by each entry of
    ``max_rail_steps`` [m]; the rest of ``settings`` applies to all. The lattice costs are stored
    (P × resolution^k float64), and the signs of det J_x (1 byte per node and point); the DPs share one
    buffer, bounds with the same half-widths on the lattice share one lattice schedule, and the bounds'
    refinements run side by side, one objective call per step for all (:func:`_lockstep`): the same
    results as :func:`path_minimize` for each bound, bit for bit. Each result's ``evaluations`` counts the
    shared lattice evaluation (P × lattice size) plus its own refinement.
    Progress as :func:`path_minimize` (the refinements after the lattice are not counted).
    """
    if not isinstance(settings, PathSettings):
        raise TypeError(f"settings must be a PathSettings, got {type(settings).__name__}")
    lower, upper = check_box(lower, upper, n_points)
    all_settings = [dataclasses.replace(settings, max_rail_step=d) for d in max_rail_steps]
    lat = Lattice(lower, upper, settings.resolution)
    signs: list[np.ndarray] = []
    stored = list(lattice_costs(f, lat, n_points, settings.chunk, progress, signs))
    lost_points = LostPoints(signs) if signs else None
    buffer = np.empty((n_points,) + lat.dims)  # the DP's, one for every bound
    # The lattice schedule depends on the bound only through the half-widths (and on the criterion).
    schedules: dict[tuple[tuple[int, ...], str], Schedule] = {}
    by_step = sorted(range(len(all_settings)), key=lambda i: all_settings[i].max_rail_step)
    for j in bisection_order(len(by_step)):  # each bound on its own: the order only saves sign passes
        s = all_settings[by_step[j]]
        key = (lat.half_widths(s.max_rail_step), s.criterion)
        if key not in schedules:
            schedules[key] = solve(stored, signs or None, lat, s.max_rail_step, s.criterion, lost_points, buffer)
    del stored, buffer, signs, lost_points  # the refinements need none of them
    keys = [(lat.half_widths(s.max_rail_step), s.criterion) for s in all_settings]
    return _finish(f, lat, [schedules[key] for key in keys], lower, upper, all_settings, n_points * lat.size)
