"""Keeping the sign of det J_x along a path schedule (:mod:`prrr.optim.path`, its module docstring).

A sign change of det J_x between two trajectory points is a Type II crossing. :func:`keep_sign` turns the
plain lattice optimum into the schedule of fewest sign changes (then the least criterion): integer keys
of sign changes (:func:`sign_keys`, capped window minima of :class:`~prrr.optim.window.WindowFilter`)
find the first point that no sign-keeping schedule reaches (:class:`LostPoints`, shared by the bounds of a
trade-off sweep), and the lexicographic DP (:func:`lexicographic`) the best schedule of least key.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from prrr.optim.lattice import INFEASIBLE, Box, Lattice, backtrack, lattice_dp, penalised_costs
from prrr.optim.window import WindowFilter

__all__ = [
    "Schedule",
    "crossings",
    "key_dtype",
    "sign_keys",
    "lexicographic",
    "LostPoints",
    "bisection_order",
    "keep_sign",
    "solve",
]


class Schedule(NamedTuple):
    """A lattice schedule: node indices, shape (P, k), and where the sign could not be kept (None: kept)."""

    nodes: np.ndarray
    sign_lost_at: int | None = None


def crossings(code: np.ndarray) -> np.ndarray:
    """Sign changes of det J_x between consecutive entries of sign codes (shape (P,) or (P, …)), bool (P − 1, …)."""
    s = np.where(code == INFEASIBLE, 0, code).astype(np.int8)
    return s[1:] * s[:-1] < 0


def key_dtype(largest: int) -> np.dtype:
    """The smallest unsigned integer type that holds ``largest``."""
    for t in (np.uint8, np.uint16, np.uint32):
        if largest <= np.iinfo(t).max:
            return np.dtype(t)
    return np.dtype(np.uint64)


def sign_keys(
    signs: Sequence[np.ndarray],
    w: tuple[int, ...],
    cap: int,
    infeasible: int,
    reverse: bool = False,
    stop_when_lost: bool = False,
) -> tuple[list[np.ndarray], int | None]:
    """Least key of a schedule through each node: ``infeasible`` per infeasible node passed, +1 per sign change.

    T_p[n] = weight_p[n] + min over the nodes n' of stage p − 1 within ``w`` of n of
    (T_{p−1}[n'] + [det J_x changes sign from n' to n]), T_0 = weight_0, weight = ``infeasible`` at
    infeasible nodes and 0 elsewhere, every key capped at ``cap`` (a node at ``cap`` is out of
    reach: with ``infeasible = cap`` infeasible nodes are never passed). ``reverse`` runs it from the
    last point back (the suffix keys). The minimum over n' splits by the sign of n: +1 targets take
    the window minimum of T + [sign −1], −1 targets of T + [sign +1], the others (undefined sign,
    infeasible) the smaller of the two; two integer filters per stage, one where only one sign is
    wanted.

    Returns (T for every stage in trajectory order, and, running forward, the first point at which every
    key is ≥ 1 (None when none is, or running backward)). ``stop_when_lost``: stop there, keeping no
    T (only the second is wanted).
    """
    P = len(signs)
    dims = signs[0].shape
    dtype = key_dtype(2 * cap + 2)
    order = range(P - 1, -1, -1) if reverse else range(P)
    filters = (WindowFilter(dims, w, dtype, cap), WindowFilter(dims, w, dtype, cap))
    # Whole arrays, not scalars: numpy's masked and scalar-broadcast integer operations are several
    # times slower than the elementwise ones on these sizes, so selections are products with masks.
    capped = np.full(dims, cap, dtype=dtype)
    weighted = infeasible < cap  # infeasible nodes may be passed (else they are out of reach)
    weight = np.full(dims, min(infeasible, cap), dtype=dtype)
    out: list[np.ndarray] = [None] * P  # type: ignore[list-item]
    lost, tp, sp = None, None, None
    for p in order:
        s = signs[p]
        bad = s == INFEASIBLE
        if tp is None:
            t = bad * weight
        else:
            plus, minus = s == 1, s == -1
            other = (s == 0) | bad if weighted else s == 0
            any_other = bool(np.any(other))
            found = []
            t = np.zeros(dims, dtype=dtype)
            for window, want, flip in ((filters[0], plus, -1), (filters[1], minus, 1)):
                if any_other or np.any(want):
                    np.add(tp, sp == flip, out=window.source)
                    found.append(window.run())
                    t += found[-1] * want
            if any_other:
                t += np.minimum(*found) * other
            t = t + bad * weight if weighted else np.maximum(t, bad * capped)
            np.minimum(t, capped, out=t)
        if not stop_when_lost:
            out[p] = t
        if not reverse and lost is None and not np.any(t == 0):
            lost = p
            if stop_when_lost:
                break
        tp, sp = t, s
    return out, lost


def lexicographic(
    costs: Sequence[np.ndarray],
    signs: Sequence[np.ndarray],
    w: tuple[int, ...],
    criterion: str,
    cap: int,
    infeasible: int,
) -> np.ndarray:
    """The lattice schedule of least key (:func:`sign_keys`), then least criterion: node indices (P, k).

    A node is *relevant* where its prefix key T and suffix key U (both counting its own weight) give
    T + U − weight = M, the least key of a whole schedule: every schedule of key M passes only
    relevant nodes, and reaches each by a *tight* prefix (one of key T; otherwise a better prefix to
    the same node would give a schedule of key < M). So D_p[n] = c_p[n] ⊕ the window minimum of
    D_{p−1} over the nodes n' whose arrival key T_{p−1}[n'] + [sign change n' → n] equals
    T_p[n] − weight_p[n]: one float filter per (sign of n, that level) among the relevant nodes of
    stage p (one or two per stage as a rule). Infeasible nodes cost 0 (with ``infeasible`` < cap:
    the least sum of the finite values breaks ties among schedules with the fewest infeasible points).
    ``cap`` must exceed M (a known schedule's key + 1).
    """
    P = len(costs)
    dims = costs[0].shape
    combine = np.add if criterion == "sum" else np.maximum
    suffix, _ = sign_keys(signs, w, cap, infeasible, reverse=True)
    prefix, _ = sign_keys(signs, w, cap, infeasible)
    least = int(prefix[-1].min())  # < cap: a schedule of key cap − 1 is known
    D = np.full((P,) + dims, np.inf)
    window = WindowFilter(dims, w)

    def arrival(p: int, target: int, box: Box = ()) -> np.ndarray:
        """Arrival keys from stage p's nodes (in ``box``) to a node of sign ``target`` (+1, −1; 0: no change)."""
        keys = prefix[p][box].astype(np.int64)
        return keys + (signs[p][box] == -target) if target else keys

    def required(p: int, box: Box | tuple[int, ...] = ()) -> np.ndarray:
        """The arrival key of a tight prefix to stage p's nodes (in ``box``, or the node of that index): their
        prefix key less their own weight."""
        return prefix[p][box].astype(np.int64) - np.where(signs[p][box] == INFEASIBLE, infeasible, 0)

    def sign_class(s: np.ndarray) -> np.ndarray:
        return np.where((s == 1) | (s == -1), s, 0)

    for p in range(P):
        s = signs[p]
        need = required(p)
        relevant = (prefix[p] < cap) & (suffix[p] < cap) & (need + suffix[p] == least)
        c = np.where(np.isfinite(costs[p]), costs[p], 0.0)
        if p == 0:
            D[0] = np.where(relevant, c, np.inf)
            continue
        cls = sign_class(s)
        for target in (1, -1, 0):
            group = relevant & (cls == target)
            if not np.any(group):
                continue
            a = arrival(p - 1, target)
            for level in np.flatnonzero(np.bincount(need[group], minlength=least + 1)):  # keys 0 … least
                where = group & (need == level)
                window.load(D[p - 1], where=a == level)
                np.copyto(D[p], combine(c, window.run()), where=where)
    flat = int(np.argmin(D[-1])) if dims else 0

    def candidates(q: int, box: Box, node: np.ndarray) -> np.ndarray:
        n = tuple(int(i) for i in node)
        target = int(sign_class(signs[q][n]))
        return np.where(arrival(q - 1, target, box) == int(required(q, n)), D[q - 1][box], np.inf)

    return backtrack(D, flat, w, candidates)


class LostPoints:
    """The first point that no sign-keeping schedule reaches, per half-widths w (:func:`sign_keys` capped at 1).

    Monotone in w: a schedule within a smaller bound is within a larger one, so the point (None: past
    the end) never comes earlier for a larger w (componentwise). A w between two known ones with the
    same point has that point too, and is not computed (the trade-off sweep asks in
    :func:`bisection_order`, so that on the paper's line two passes serve all its bounds).
    """

    def __init__(self, signs: Sequence[np.ndarray]) -> None:
        self.signs = signs
        self.known: dict[tuple[int, ...], int | None] = {}

    def __call__(self, w: tuple[int, ...]) -> int | None:
        if w not in self.known:
            rank = len(self.signs)  # None ranks past every point

            def key(v: int | None) -> int:
                return rank if v is None else v

            below = [v for u, v in self.known.items() if all(a <= b for a, b in zip(u, w, strict=True))]
            above = [v for u, v in self.known.items() if all(a >= b for a, b in zip(u, w, strict=True))]
            if below and above and key(max(below, key=key)) == key(min(above, key=key)):
                self.known[w] = max(below, key=key)
            else:
                self.known[w] = sign_keys(self.signs, w, 1, 1, stop_when_lost=True)[1]
        return self.known[w]


def bisection_order(n: int) -> list[int]:
    """0 … n − 1 as the first, the last, then the middles of the intervals between, breadth first."""
    if n <= 2:
        return list(range(n))
    order, spans = [0, n - 1], [(0, n - 1)]
    while spans:
        i, j = spans.pop(0)
        if j - i > 1:
            m = (i + j) // 2
            order.append(m)
            spans += [(i, m), (m, j)]
    return order


def keep_sign(
    nodes: np.ndarray,
    penalised: bool,
    costs: Callable[[], Sequence[np.ndarray]],
    signs: Sequence[np.ndarray] | None,
    w: tuple[int, ...],
    criterion: str,
    lost_points: LostPoints | None = None,
) -> Schedule:
    """The schedule that keeps the sign of det J_x, from the unrestricted optimum ``nodes``.

    Without signs (an objective without ``f.signed``) ``nodes`` as they are. If ``nodes`` change sign
    nowhere they are the answer. Otherwise the first point that no sign-keeping schedule reaches is
    found (:func:`sign_keys` capped at 1, stopping there); if there is none, the best sign-keeping
    schedule (:func:`lexicographic`, key = sign changes); if there is one, the schedule with the
    fewest sign changes, then the least criterion: ``nodes`` themselves when they change sign once
    (the fewest possible), else :func:`lexicographic`. ``penalised``: every schedule meets an
    infeasible node, and the order is fewest infeasible points, then fewest sign changes, then the
    least sum of the finite values. ``costs()`` gives the stored stage costs (called only when needed);
    ``lost_points`` the first points, shared by the bounds of a sweep.
    """
    if signs is None:
        return Schedule(nodes)
    P = len(signs)
    code = np.array([signs[p][tuple(nodes[p])] for p in range(P)])
    changes = int(np.count_nonzero(crossings(code)))
    if changes == 0:
        return Schedule(nodes)
    lost = (lost_points or LostPoints(signs))(w)
    if penalised:
        infeasible = P
        cap = int(np.count_nonzero(code == INFEASIBLE)) * P + changes + 1
    elif lost is None:
        infeasible = cap = 1
    elif changes == 1:
        return Schedule(nodes, lost)
    else:
        infeasible = cap = changes + 1
    return Schedule(lexicographic(costs(), signs, w, "sum" if penalised else criterion, cap, infeasible), lost)


def solve(
    costs: Sequence[np.ndarray],
    signs: Sequence[np.ndarray] | None,
    lat: Lattice,
    max_rail_step: float,
    criterion: str,
    lost_points: LostPoints | None = None,
    out: np.ndarray | None = None,
) -> Schedule:
    """Optimal lattice schedule over stored stage costs, with the fallback, keeping the sign of det J_x
    (``out``: the DP's buffer, as :func:`~prrr.optim.lattice.lattice_dp` takes it)."""
    w = lat.half_widths(max_rail_step)
    nodes, best = lattice_dp(costs, lat.dims, w, criterion, len(costs), out)
    penalised = not math.isfinite(best)
    if penalised:
        nodes, _ = lattice_dp(penalised_costs(costs), lat.dims, w, "sum", len(costs), out)
    return keep_sign(nodes, penalised, lambda: costs, signs, w, criterion, lost_points)
