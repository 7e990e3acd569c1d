"""The lattice of the path optimiser (:mod:`prrr.optim.path`) and its dynamic programme.

:class:`Lattice` puts ``resolution`` nodes on every rail axis of the box; :func:`lattice_costs` evaluates
the objective on all of them, one trajectory point at a time (and the sign of det J_x with a
:class:`~prrr.optim.base.SignedObjectiveFn`); :func:`lattice_dp` finds the optimal lattice schedule under
the step bound, D_p = c_p ⊕ (window minimum of D_{p−1}), and :func:`backtrack` recovers it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Sequence

import numpy as np

from prrr.optim.base import LatticeObjectiveFn, ObjectiveFn, OptimProgress, SignedObjectiveFn
from prrr.optim.window import WindowFilter

__all__ = ["Lattice", "INFEASIBLE", "lattice_costs", "lattice_dp", "backtrack", "penalised_costs", "Box", "Candidates"]

#: Tolerance in lattice units when turning max_rail_step into a whole number of lattice steps.
_STEP_TOL = 1e-9

#: A box of lattice nodes: one slice per axis.
Box = tuple[slice, ...]
#: ``candidates(q, box, node)``: the values of stage q − 1 over ``box``, around ``node`` (node indices (k,))
#: of stage q, among which :func:`backtrack` takes the predecessor.
Candidates = Callable[[int, Box, np.ndarray], np.ndarray]


class Lattice:
    """The lattice over the rail box: per-axis nodes, spacing and node coordinates."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray, resolution: int) -> None:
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
        out: list[int] = []
        for h, n in zip(self.spacing, self.dims, strict=True):
            if n == 1 or not math.isfinite(max_rail_step):
                out.append(n - 1)
            else:
                out.append(int(min(n - 1, math.floor(max_rail_step / h + _STEP_TOL))))
        return tuple(out)


#: Sign code of a lattice node whose objective is ``inf`` (unreachable or singular), beside −1, 0, +1.
INFEASIBLE = 2


def lattice_costs(
    f: ObjectiveFn,
    lat: Lattice,
    n_points: int,
    chunk: int,
    progress: OptimProgress | None,
    signs: list[np.ndarray] | None = None,
) -> Iterator[np.ndarray]:
    """Objective at every lattice node, one trajectory point at a time, shape ``lat.dims``.

    Evaluates ``chunk`` points per objective call; NaN counts as infeasible (inf). Progress:
    ``progress(points evaluated, n_points)`` after each call. With a list ``signs`` and an objective
    that is a :class:`~prrr.optim.base.SignedObjectiveFn`, the sign codes of det J_x at every node are appended
    to it, one int8 array of shape ``lat.dims`` per point: −1, +1, 0 (undefined) or
    :data:`INFEASIBLE` where the objective is ``inf``.
    """
    grid = f.lattice if isinstance(f, LatticeObjectiveFn) and lat.k else None
    signed = f.signed if signs is not None and isinstance(f, SignedObjectiveFn) else None
    for start in range(0, n_points, chunk):
        idx = np.arange(start, min(start + chunk, n_points))
        sg: np.ndarray | None = None
        if grid is not None:
            c, sg = (np.asarray(a, dtype=float).reshape(idx.size, lat.size) for a in grid(lat.axes, idx))
            sg = sg if signed is not None else None
        else:
            rho = np.ascontiguousarray(np.broadcast_to(lat.points, (idx.size, lat.size, lat.k)))
            if signed is None:
                c = np.asarray(f(rho, idx), dtype=float)
            else:
                c, sg = (np.asarray(a, dtype=float) for a in signed(rho, idx))
                if sg.shape != c.shape:
                    raise ValueError(f"objective's signs have shape {sg.shape}, expected {c.shape}")
        if c.shape != (idx.size, lat.size):
            raise ValueError(f"objective returned shape {c.shape}, expected {(idx.size, lat.size)}")
        c = np.where(np.isnan(c), np.inf, c)
        if sg is not None and signs is not None:
            code = np.where(np.isfinite(c), np.sign(np.nan_to_num(sg)), INFEASIBLE).astype(np.int8)
            signs.extend(row.reshape(lat.dims) for row in code)
        for row in c:
            yield row.reshape(lat.dims)
        if progress is not None:
            progress(int(idx[-1]) + 1, n_points)


def lattice_dp(
    costs: Iterable[np.ndarray],
    dims: tuple[int, ...],
    w: tuple[int, ...],
    criterion: str,
    n_points: int,
    out: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    """Optimal lattice path over the stage costs; returns (node indices (P, k), optimal criterion).

    Forward: D_p = c_p ⊕ (window minimum of D_{p−1}), the window minimum one axis at a time
    (:class:`WindowFilter`). Every D_p is kept (P × lattice float64), in ``out`` (shape (P,) + dims)
    when given: a sweep of bounds passes one buffer to all its DPs, as writing fresh memory costs its
    page faults (on this hardware as much as the filter of a small window). Where every window is one
    node (w = 0) the minimum is D_{p−1} itself, and where every window spans its axis it is the least
    of D_{p−1}: the same floats, without the filter.

    Backward: from the best final node, the predecessor at each stage is the argmin of D_{p−1} over
    the box around the current node: the minimum over the same set of floats as in the forward
    pass, hence exactly the value that D_p was built from (ties: first in C order).
    """
    k = len(dims)
    combine = np.add if criterion == "sum" else np.maximum
    D = np.empty((n_points,) + dims) if out is None else out
    if D.shape != (n_points,) + dims or D.dtype != np.float64:
        raise ValueError(f"the DP's buffer must be float64 of shape {(n_points,) + dims}, got {D.dtype} {D.shape}")
    spans = all(wi >= n - 1 for wi, n in zip(w, dims, strict=True))
    window = None if spans or not any(w) else WindowFilter(dims, w)
    p = -1
    for p, c in enumerate(costs):
        if p == 0:
            D[0] = c
        elif window is not None:
            combine(c, window.run(), out=D[p, ...])
        else:
            combine(c, np.min(D[p - 1]) if spans else D[p - 1], out=D[p, ...])
        if window is not None:
            window.load(D[p])
    if p + 1 != n_points:
        raise ValueError(f"expected costs at {n_points} trajectory points, got {p + 1}")
    flat = int(np.argmin(D[-1])) if k else 0
    best = float(D[-1].reshape(-1)[flat])
    return backtrack(D, flat, w, lambda q, box, node: D[q - 1][box]), best


def backtrack(D: np.ndarray, flat: int, w: tuple[int, ...], candidates: Candidates) -> np.ndarray:
    """Node indices (P, k) of the path ending at flat index ``flat`` of the last stage.

    The predecessor of node n at stage q is the argmin (first in C order) of ``candidates(q, box, n)``,
    the values of stage q − 1 over the box of nodes within ``w`` of n (``box`` a tuple of slices).
    """
    n_points, dims = D.shape[0], D.shape[1:]
    k = len(dims)
    node = np.array(np.unravel_index(flat, dims) if k else (), dtype=np.int64).reshape(k)
    nodes = np.empty((n_points, k), dtype=np.int64)
    nodes[-1] = node
    lo_lim = np.zeros(k, dtype=np.int64)
    hi_lim = np.array(dims, dtype=np.int64)
    wa = np.array(w, dtype=np.int64)
    for q in range(n_points - 1, 0, -1):
        lo = np.maximum(node - wa, lo_lim)
        hi = np.minimum(node + wa + 1, hi_lim)
        box = tuple(slice(a, b) for a, b in zip(lo, hi, strict=True))
        vals = candidates(q, box, node)
        node = lo + np.array(np.unravel_index(int(np.argmin(vals)), vals.shape), dtype=np.int64).reshape(k)
        nodes[q - 1] = node
    return nodes


def penalised_costs(costs: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Stage costs with infeasible nodes priced above any finite schedule (fewest infeasible first)."""
    big = 1.0
    for c in costs:
        fin = np.abs(c[np.isfinite(c)])
        big += 2.0 * float(fin.max()) if fin.size else 0.0
    return [np.where(np.isfinite(c), c, big) for c in costs]
