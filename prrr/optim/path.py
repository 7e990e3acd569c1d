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
half-width w along each axis in turn (:func:`running_min`, by repeated doubling: log2(2w+1) + 1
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

Note: when max_rail_step is below the lattice spacing (upper − lower)/(resolution − 1), w = 0 and
the lattice admits only constant schedules; the refinement then moves the points only locally.
Choose ``resolution`` so that the spacing is at most max_rail_step (for 3-DOKR on the paper line
with a 1 mm bound, resolution 41 (1.25 mm) ends at a sum of τᵀτ of 16705 after refinement,
resolution 51 (1 mm) at 16327).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from prrr.errors import ConfigError
from prrr.optim.base import MemoryEstimate, ObjectiveFn, OptimProgress, OptimResult, check_box, is_int, nbytes

__all__ = [
    "PathSettings",
    "path_minimize",
    "path_sweep",
    "progress_total",
    "memory_estimate",
    "TRADEOFF_STEPS",
    "running_min",
    "schedule_stats",
    "max_step_from_speed",
]

CRITERIA = ("sum", "max")
#: Rail-step bounds [m] of the study's trade-off curve (:func:`path_sweep`; the experiment's own bound is added).
TRADEOFF_STEPS = (0.0, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, float("inf"))
#: Tolerance in lattice units when turning max_rail_step into a whole number of lattice steps.
_STEP_TOL = 1e-9
#: Refinement: scales h/2, h/4, … (h the lattice spacing), and sweeps per scale at most.
_REFINE_SCALES = 8
_REFINE_SWEEPS = 3
#: Refinement candidate offsets, in units of the current scale (plus both ends of the allowed interval).
_REFINE_OFFSETS = (-2.0, -1.0, 1.0, 2.0)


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
        d = self.max_rail_step
        if isinstance(d, bool) or not isinstance(d, int | float) or math.isnan(d) or d < 0:
            raise ConfigError(f"max_rail_step must be a number >= 0 [m] (math.inf for no bound), got {d!r}")
        object.__setattr__(self, "max_rail_step", float(d))
        for name, least in (("resolution", 2), ("chunk", 1)):
            v = getattr(self, name)
            if not is_int(v) or v < least:
                raise ConfigError(f"{name} must be an integer >= {least}, got {v!r}")
            object.__setattr__(self, name, int(v))
        if self.criterion not in CRITERIA:
            raise ConfigError(f"criterion must be one of {', '.join(CRITERIA)}, got {self.criterion!r}")
        if not isinstance(self.refine, bool):
            raise ConfigError(f"refine must be true or false, got {self.refine!r}")


def max_step_from_speed(speed: float, traversal_time: float, n_points: int) -> float:
    """The rail-step bound of a rail speed: speed · traversal_time / (n_points − 1) [m].

    Args:
        speed: largest rail speed [m/s] (≥ 0, may be ``inf``).
        traversal_time: time to travel the whole trajectory [s] (> 0), points equally spaced in time.
        n_points: trajectory points (≥ 2).
    """
    if isinstance(speed, bool) or not isinstance(speed, int | float) or math.isnan(speed) or speed < 0:
        raise ConfigError(f"rail speed must be a number >= 0 [m/s], got {speed!r}")
    if (
        isinstance(traversal_time, bool)
        or not isinstance(traversal_time, int | float)
        or not math.isfinite(traversal_time)
        or traversal_time <= 0
    ):
        raise ConfigError(f"traversal time must be a positive finite number [s], got {traversal_time!r}")
    if not is_int(n_points) or n_points < 2:
        raise ConfigError(f"n_points must be an integer >= 2, got {n_points!r}")
    return float(speed) * float(traversal_time) / (int(n_points) - 1)


def progress_total(settings: PathSettings, k: int, n_points: int) -> int:
    """The total that :func:`path_minimize` and :func:`path_sweep` count their progress to: P."""
    return int(n_points)


def memory_estimate(settings: PathSettings, k: int, n_points: int, evaluation_bytes: int) -> MemoryEstimate:
    """Peak memory of :func:`path_sweep` (and so of :func:`path_minimize`) [bytes], and the setting that sizes it.

    Args:
        settings: the settings; k: redundant rails; n_points: trajectory points P.
        evaluation_bytes: the objective's temporaries per candidate and point in one call
            (:data:`prrr.objective.EVALUATION_BYTES`).

    For G = resolution^k lattice nodes (float64): the node coordinates (twice while built), then the
    larger of two stages. Evaluation: P × G (the value function of :func:`path_minimize`, or the
    stored costs of :func:`path_sweep`) and, per objective call, the candidates of ``chunk``
    points, their values and the objective's temporaries. DP: the stored costs, a penalised copy
    (when no schedule avoids infeasible nodes) and the value function, 3 × P × G, and the DP's
    padded buffers, at most 9·G per axis.
    """
    P, G = int(n_points), int(settings.resolution) ** k
    n = min(P, int(settings.chunk))
    points = 2 * nbytes(G, k)
    chunk = n * G * (evaluation_bytes + 8 * (k + 2))
    evaluation = nbytes(P, G) + chunk
    dp = 3 * nbytes(P, G) + 9 * k * nbytes(G) + nbytes(G)
    key = "chunk" if evaluation > dp and chunk > nbytes(P, G) else "resolution"
    return MemoryEstimate(points + max(evaluation, dp), key)


# --------------------------------------------------------------------------------------------------
# Running minimum


def _window_min0(pad: np.ndarray, n: int, w: int, out: np.ndarray, s1: np.ndarray, s2: np.ndarray) -> None:
    """Running minimum along axis 0 of a padded buffer, written into ``out`` (the kernel of the DP).

    Args:
        pad: shape (n + 2w, ...): ``inf`` in the first and last w rows, the data between.
        n, w: data length and half-width (0 ≤ w ≤ n − 1).
        out: shape (n, ...), any strides (the DP passes a transposed view of its next buffer);
            out[i] = min(pad[i : i + 2w + 1]).
        s1, s2: scratch buffers, at least pad's shape.

    Repeated doubling: after level l, cur[j] = min(pad[j : j + 2^l]); the window of 2w + 1 rows is
    the union of two (overlapping) such spans. log2(2w + 1) + 1 vector operations over contiguous
    row slabs, whatever the layout of the other axes; w = n − 1 (the whole axis) is one reduction.
    """
    if w == 0:
        np.copyto(out, pad[:n])
        return
    if w >= n - 1:
        np.copyto(out, np.min(pad[w : w + n], axis=0, keepdims=True))
        return
    W = 2 * w + 1
    cur, ln, span, level = pad, n + 2 * w, 1, 0
    while 2 * span <= W:
        nxt = (s1, s2)[level % 2][: ln - span]
        np.minimum(cur[: ln - span], cur[span:ln], out=nxt)
        cur, ln, span, level = nxt, ln - span, 2 * span, level + 1
    np.minimum(cur[:n], cur[W - span : W - span + n], out=out)


def running_min(a: np.ndarray, w: int, axis: int = -1) -> np.ndarray:
    """Sliding-window minimum of half-width ``w`` along one axis.

    out[..., i, ...] = min of a[..., j, ...] over max(0, i−w) ≤ j ≤ min(n−1, i+w): the axis is
    padded with ``inf`` and filtered by repeated doubling (O(size · log w)), the kernel that
    :func:`path_minimize` runs on every axis of its lattice. ``inf`` entries are allowed.

    Args:
        a: float array with at least one axis.
        w: half-width in samples (≥ 0; w ≥ n − 1 is the minimum over the whole axis).
        axis: the axis to filter.

    Returns:
        the window minima, same shape as a, float64.
    """
    a = np.asarray(a, dtype=float)
    if not is_int(w) or w < 0:
        raise ConfigError(f"running_min half-width must be an integer >= 0, got {w!r}")
    if a.ndim == 0:
        raise ConfigError("running_min needs an array with at least one axis")
    x = np.moveaxis(a, axis, 0)
    n = x.shape[0]
    if n == 0:
        return a.copy()
    w = int(min(w, n - 1))
    pad = np.full((n + 2 * w,) + x.shape[1:], np.inf)
    pad[w : w + n] = x
    out = np.empty_like(x)
    _window_min0(pad, n, w, out, np.empty_like(pad), np.empty_like(pad))
    return np.ascontiguousarray(np.moveaxis(out, 0, axis))


# --------------------------------------------------------------------------------------------------
# Lattice and dynamic programming


class _Lattice:
    """The lattice over the rail box: per-axis nodes, spacing and node coordinates."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray, resolution: int):
        self.k = lower.size
        # A degenerate axis (lower == upper) has a single node.
        self.dims = tuple(1 if lo == hi else resolution for lo, hi in zip(lower, upper, strict=True))
        self.axes = [np.linspace(lo, hi, n) for lo, hi, n in zip(lower, upper, self.dims, strict=True)]
        self.spacing = np.array(
            [(hi - lo) / (n - 1) if n > 1 else 0.0 for lo, hi, n in zip(lower, upper, self.dims, strict=True)]
        )
        self.size = math.prod(self.dims)
        mesh = np.meshgrid(*self.axes, indexing="ij")
        # Node coordinates in C order of the lattice indices, shape (size, k) [m].
        self.points = np.stack([m.ravel() for m in mesh], axis=-1) if self.k else np.zeros((1, 0))

    def half_widths(self, max_rail_step: float) -> tuple[int, ...]:
        """Step bound in lattice steps per axis, w = ⌊max_rail_step / spacing + 1e-9⌋ ≤ n − 1."""
        out = []
        for h, n in zip(self.spacing, self.dims, strict=True):
            if n == 1 or not math.isfinite(max_rail_step):
                out.append(n - 1)
            else:
                out.append(int(min(n - 1, math.floor(max_rail_step / h + _STEP_TOL))))
        return tuple(out)


def _lattice_costs(
    f: ObjectiveFn,
    lat: _Lattice,
    n_points: int,
    chunk: int,
    progress: OptimProgress | None,
) -> Iterator[np.ndarray]:
    """Objective at every lattice node, one trajectory point at a time, shape ``lat.dims``.

    Evaluates ``chunk`` points per objective call; NaN counts as infeasible (inf). Progress:
    ``progress(points evaluated, n_points)`` after each call.
    """
    for start in range(0, n_points, chunk):
        idx = np.arange(start, min(start + chunk, n_points))
        rho = np.ascontiguousarray(np.broadcast_to(lat.points, (idx.size, lat.size, lat.k)))
        c = np.asarray(f(rho, idx), dtype=float)
        if c.shape != (idx.size, lat.size):
            raise ConfigError(f"objective returned shape {c.shape}, expected {(idx.size, lat.size)}")
        c = np.where(np.isnan(c), np.inf, c)
        for row in c:
            yield row.reshape(lat.dims)
        if progress is not None:
            progress(int(idx[-1]) + 1, n_points)


def _dp(
    costs: Iterable[np.ndarray], dims: tuple[int, ...], w: tuple[int, ...], criterion: str, n_points: int
) -> tuple[np.ndarray, float]:
    """Optimal lattice path over the stage costs; returns (node indices (P, k), optimal criterion).

    Forward: D_p = c_p ⊕ (window minimum of D_{p−1}), the window minimum one axis at a time with
    :func:`_window_min0`. Pass ``ax`` works on a padded buffer whose axes are rotated
    (ax, ax+1, …, k−1, 0, …, ax−1), so that it always filters the leading axis, and writes its
    result straight into the interior of the next pass's buffer (through a transposed view); after
    k passes the layout is the original one. Every D_p is kept (P × lattice float64).

    Backward: from the best final node, the predecessor at each stage is the argmin of D_{p−1} over
    the box around the current node: the minimum over the same set of floats as in the forward
    pass, hence exactly the value that D_p was built from (ties: first in C order).
    """
    k = len(dims)
    combine = np.add if criterion == "sum" else np.maximum
    D = np.empty((n_points,) + dims)
    # Padded buffer of pass ax: shape (n_ax + 2 w_ax, then the other axes in rotated order).
    pads, scratch = [], []
    for ax in range(k):
        rot = dims[ax:] + dims[:ax]
        pad = np.full((rot[0] + 2 * w[ax],) + rot[1:], np.inf)
        pads.append(pad)
        scratch.append((np.empty_like(pad), np.empty_like(pad)))
    M = np.empty(dims)
    # Pass ax writes into the interior of pass ax+1's buffer (M after the last pass), seen in
    # pass ax's axis order: moving the last axis first undoes one rotation.
    interiors = [pads[ax][w[ax] : w[ax] + dims[ax]] for ax in range(1, k)] + [M]
    targets = [np.moveaxis(t, -1, 0) for t in interiors] if k else []
    p = -1
    for p, c in enumerate(costs):
        if p == 0:
            D[0] = c
        else:
            for ax in range(k):
                _window_min0(pads[ax], dims[ax], w[ax], targets[ax], *scratch[ax])
            combine(c, M if k else D[p - 1], out=D[p, ...])
        if k:
            pads[0][w[0] : w[0] + dims[0]] = D[p]
    if p + 1 != n_points:
        raise ConfigError(f"expected costs at {n_points} trajectory points, got {p + 1}")
    flat = int(np.argmin(D[-1])) if k else 0
    best = float(D[-1].reshape(-1)[flat])
    node = np.array(np.unravel_index(flat, dims) if k else (), dtype=np.int64).reshape(k)
    nodes = np.empty((n_points, k), dtype=np.int64)
    nodes[-1] = node
    lo_lim = np.zeros(k, dtype=np.int64)
    hi_lim = np.array(dims, dtype=np.int64)
    wa = np.array(w, dtype=np.int64)
    for q in range(n_points - 1, 0, -1):
        lo = np.maximum(node - wa, lo_lim)
        hi = np.minimum(node + wa + 1, hi_lim)
        box = D[q - 1][tuple(slice(a, b) for a, b in zip(lo, hi, strict=True))]
        node = lo + np.array(np.unravel_index(int(np.argmin(box)), box.shape), dtype=np.int64).reshape(k)
        nodes[q - 1] = node
    return nodes, best


def _penalised(costs: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Stage costs with infeasible nodes priced above any finite schedule (fewest infeasible first)."""
    big = 1.0
    for c in costs:
        fin = np.abs(c[np.isfinite(c)])
        big += 2.0 * float(fin.max()) if fin.size else 0.0
    return [np.where(np.isfinite(c), c, big) for c in costs]


def _solve(costs: Sequence[np.ndarray], lat: _Lattice, max_rail_step: float, criterion: str) -> np.ndarray:
    """Optimal lattice schedule (node indices, shape (P, k)) over stored stage costs, with the fallback."""
    w = lat.half_widths(max_rail_step)
    nodes, best = _dp(costs, lat.dims, w, criterion, len(costs))
    if not math.isfinite(best):
        nodes, _ = _dp(_penalised(costs), lat.dims, w, "sum", len(costs))
    return nodes


# --------------------------------------------------------------------------------------------------
# Continuous refinement


def _refine(
    f: ObjectiveFn,
    rho: np.ndarray,
    value: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    max_rail_step: float,
    spacing: np.ndarray,
) -> int:
    """Coordinate-wise pattern search on each ρ(p), in place; returns the objective evaluations spent.

    Points of one parity move together (their step constraints involve only points of the other
    parity). A move of rail i at point p is tried at offsets of the current scale (h/2, h/4, … of
    the lattice spacing h) and at both ends of the interval that the box and the step bound to both
    neighbours allow; it is taken only if it lowers f_p strictly. Hence every f_p, their sum and
    their maximum are non-increasing and the constraint holds throughout.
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
                    vals = np.asarray(f(trial, pts), dtype=float)
                    vals = np.where(np.isnan(vals), np.inf, vals)
                    evaluations += vals.size
                    j = np.argmin(vals, axis=1)
                    v = vals[np.arange(pts.size), j]
                    better = v < value[pts]
                    if better.any():
                        rho[pts[better], ax] = cand[better, j[better]]
                        value[pts[better]] = v[better]
                        improved = True
            if not improved:
                break
    return evaluations


# --------------------------------------------------------------------------------------------------
# Public entry points


def _finish(
    f: ObjectiveFn,
    lat: _Lattice,
    nodes: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    settings: PathSettings,
    lattice_evaluations: int,
) -> OptimResult:
    P = nodes.shape[0]
    rho = np.empty((P, lat.k))
    for ax in range(lat.k):
        rho[:, ax] = lat.axes[ax][nodes[:, ax]]
    value = np.asarray(f(rho[:, None, :], np.arange(P)), dtype=float)[:, 0]
    value = np.where(np.isnan(value), np.inf, value)
    evaluations = lattice_evaluations + P
    if settings.refine and lat.k and P:
        evaluations += _refine(f, rho, value, lower, upper, settings.max_rail_step, lat.spacing)
    return OptimResult(rho, value, evaluations, P)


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
        f: the objective, ``f(rho (P', N, k), idx (P',)) -> (P', N)``, ``inf`` = infeasible.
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
        evaluations (lattice nodes × points, plus refinement); iterations = P (DP stages).

    The lattice costs are consumed point by point; memory is ``chunk`` × lattice size for the
    objective plus the value function D, 8 bytes per lattice node and point (P·resolution^k·8:
    127 MB for 41³ nodes over 231 points).
    If no lattice schedule avoids infeasible nodes, the objective is evaluated a second time for
    the fallback described in the module docstring.
    """
    if not isinstance(settings, PathSettings):
        raise ConfigError(f"settings must be a PathSettings, got {type(settings).__name__}")
    lower, upper = check_box(lower, upper, n_points)
    lat = _Lattice(lower, upper, settings.resolution)
    w = lat.half_widths(settings.max_rail_step)
    costs = _lattice_costs(f, lat, n_points, settings.chunk, progress)
    nodes, best = _dp(costs, lat.dims, w, settings.criterion, n_points)
    evaluations = n_points * lat.size
    if not math.isfinite(best):
        stored = list(_lattice_costs(f, lat, n_points, settings.chunk, None))
        evaluations += n_points * lat.size
        nodes, _ = _dp(_penalised(stored), lat.dims, w, "sum", n_points)
    return _finish(f, lat, nodes, lower, upper, settings, evaluations)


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
    (P × resolution^k float64). Each result's ``evaluations`` counts the shared lattice evaluation
    (P × lattice size) plus its own refinement. Progress as :func:`path_minimize` (the refinements
    after the lattice are not counted).
    """
    if not isinstance(settings, PathSettings):
        raise ConfigError(f"settings must be a PathSettings, got {type(settings).__name__}")
    lower, upper = check_box(lower, upper, n_points)
    all_settings = [dataclasses.replace(settings, max_rail_step=d) for d in max_rail_steps]
    lat = _Lattice(lower, upper, settings.resolution)
    stored = list(_lattice_costs(f, lat, n_points, settings.chunk, progress))
    out = []
    for s in all_settings:
        nodes = _solve(stored, lat, s.max_rail_step, s.criterion)
        out.append(_finish(f, lat, nodes, lower, upper, s, n_points * lat.size))
    return out


def schedule_stats(rho: np.ndarray) -> dict:
    """How far a rail schedule moves the rails.

    Args:
        rho: rail schedule, shape (P, k) [m].

    Returns:
        ``total_travel`` [m]: Σ over rails of Σ_p |ρ_i(p+1) − ρ_i(p)|; ``max_step`` [m]: the largest
        |ρ_i(p+1) − ρ_i(p)| over rails and points (0 for P < 2 or k = 0); ``travel_per_rail`` and
        ``max_step_per_rail``: the same per rail, shape (k,) [m].
    """
    rho = np.asarray(rho, dtype=float)
    if rho.ndim != 2:
        raise ConfigError(f"rail schedule must have shape (P, k) [m], got {rho.shape}")
    steps = np.abs(np.diff(rho, axis=0))
    per_rail = steps.sum(axis=0)
    max_per_rail = steps.max(axis=0) if steps.shape[0] else np.zeros(rho.shape[1])
    return {
        "total_travel": float(per_rail.sum()),
        "max_step": float(max_per_rail.max()) if max_per_rail.size else 0.0,
        "travel_per_rail": per_rail,
        "max_step_per_rail": max_per_rail,
    }
