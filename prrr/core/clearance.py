"""Link clearance: how close the legs' links come to each other and to the platform, batch-first.

The model puts every link and the platform in one layer (one plane), so that two of them crossing is a
collision. Each body is its centre line between the axes of its joints (see :mod:`prrr.core.geometry`):

- the *proximal* link of leg i is the segment A_i–B_i (base joint to elbow), the *distal* link B_i–C_i
  (elbow to platform joint);
- the platform is its outline, the triangle of its joints: the edges C_1C_2, C_2C_3, C_3C_1.

The clearance at a configuration is the least distance over the :data:`PAIRS` of these segments that can
collide (24):

- every two links of different legs (12): proximal–proximal, proximal–distal, distal–distal;
- each proximal link and every platform edge (9): a proximal link has no joint on the platform;
- each distal link and the platform edge opposite its own joint C_i (3): the two edges that end at C_i
  meet the link at its joint, at distance 0 by construction.

Left out, and why:

- two links of the same leg: they share the elbow B_i (distance 0 always); the leg folding onto itself
  is what ``constraints.elbow_min_deg`` guards;
- the rails: they belong to the base, under the layer of the links (a carriage runs on its rail and
  carries its proximal link's joint A_i on top), so a link passes over a rail; a proximal link even
  starts on its own rail;
- a link wholly inside the platform's outline without touching an edge: a proximal link only gets there
  through an edge (it is checked against all three), and a distal link lies inside only where it turns
  into the platform at its own joint, an angle at the joint that no distance measures.

The distance is between centre lines: for bars of width w, a limit of at least w keeps them apart. For a
machine built in layers (its proximal links, its distal links or its platform on layers of their own) the
check is conservative: it also keeps apart bodies of different layers, which could pass over each other.

One distance serves both callers (:func:`segment_distance2`, the closest points of two segments in closed
form): :func:`link_clearance` for the analysis (every pair at once, along a pair axis) and the optimisers'
fused kernel (:func:`prrr.core.objective.fast_rail_objective`), which evaluates only the pairs that move
with the candidate rails (:func:`moving_pairs`) and computes the others once per trajectory point.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from prrr.core.geometry import Manipulator
from prrr.core.kinematics import LegSolution

__all__ = [
    "SEGMENTS",
    "PAIRS",
    "Xy",
    "Segment",
    "segment_distance2",
    "least_distance2",
    "moving_pairs",
    "link_clearance",
    "leg_segments",
    "edge_segments",
    "fused_segments",
    "PointClearance",
]

#: The segments, by index: proximal links 0–2 (A_i–B_i), distal links 3–5 (B_i–C_i), platform edges 6–8
#: (C_1C_2, C_2C_3, C_3C_1).
SEGMENTS = (
    "proximal 1", "proximal 2", "proximal 3",
    "distal 1", "distal 2", "distal 3",
    "edge C1C2", "edge C2C3", "edge C3C1",
)  # fmt: skip
#: A point or vector (x, y) [m] as components, arrays broadcasting together.
Xy = tuple[np.ndarray, np.ndarray]
#: The edge opposite each leg's platform joint C_i (a segment index).
_OPPOSITE = (7, 8, 6)
#: The platform joint each edge ends at, start to end.
_EDGE_ENDS = ((0, 1), (1, 2), (2, 0))


def _pairs() -> tuple[tuple[int, int], ...]:
    """The pairs that can collide (module docstring); a platform edge comes first in its pairs."""
    links = [(a, b) for a in range(6) for b in range(a + 1, 6) if a % 3 != b % 3]
    edges = [(e, i) for i in range(3) for e in (6, 7, 8)] + [(_OPPOSITE[i], 3 + i) for i in range(3)]
    return tuple(links + edges)


#: The 24 pairs (first, second) of :data:`SEGMENTS` whose least distance is the clearance. The second
#: segment of a pair is a link (of positive length); the first may be a platform edge of length 0.
PAIRS = _pairs()


class Segment(NamedTuple):
    """A segment p + s·w, s in [0, 1], in components that broadcast together.

    Attributes:
        px, py: its start [m]; wx, wy: its end minus its start [m].
        ww: |w|² [m²]; inv_ww: 1/|w|² [1/m²] (0 for a segment of length 0). Scalars where the length is a
            constant of the machine (a link, a platform edge).
    """

    px: np.ndarray
    py: np.ndarray
    wx: np.ndarray
    wy: np.ndarray
    ww: np.ndarray | float
    inv_ww: np.ndarray | float


def segment_distance2(a: Segment, b: Segment) -> np.ndarray:
    """Squared distance between two segments, in closed form [m²]; 0 where they meet.

    The closest points (Ericson, *Real-Time Collision Detection*, 5.1.9): the parameter s on ``a`` of the
    two lines' closest pair, clamped to [0, 1]; then t on ``b`` of the point closest to a(s), and where t
    had to be clamped, s again for that end of ``b``. Parallel segments take any s in [0, 1] first, which
    gives the same distance. In the plane two lines that are not parallel meet, so where neither s nor t
    was clamped the segments cross: the distance is 0 exactly there, not the round-off of the closest
    points (lines within about 1e-6 rad of parallel keep the computed distance).

    Args:
        a: the first segment; it may have length 0 (``inv_ww`` 0).
        b: the second; of positive length.

    Returns:
        The broadcast shape of the components [m²]; NaN where one is NaN.
    """
    rx, ry = a.px - b.px, a.py - b.py
    c = a.wx * rx + a.wy * ry
    f = b.wx * rx + b.wy * ry
    e = a.wx * b.wx + a.wy * b.wy
    lengths = a.ww * b.ww
    det = lengths - e * e  # |w_a|²|w_b|² − (w_a·w_b)² ≥ 0: 0 for parallel segments
    num = e * f - c * b.ww
    s = np.minimum(np.maximum(num / np.maximum(det, 1e-300), 0.0), 1.0)
    t = (e * s + f) * b.inv_ww
    before, after = t < 0.0, t > 1.0
    crossing = (det > 1e-12 * lengths) & (num >= 0.0) & (num <= det) & ~before & ~after
    s_start = np.minimum(np.maximum(c * -a.inv_ww, 0.0), 1.0)  # a's point closest to b's start
    s_end = np.minimum(np.maximum((e - c) * a.inv_ww, 0.0), 1.0)  # ... to b's end
    s = np.where(before, s_start, np.where(after, s_end, s))
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    dx = rx + s * a.wx - t * b.wx
    dy = ry + s * a.wy - t * b.wy
    return np.asarray(np.where(crossing, 0.0, dx * dx + dy * dy))


def least_distance2(segments: dict[int, Segment], pairs: tuple[tuple[int, int], ...]) -> np.ndarray | None:
    """The least squared distance over ``pairs`` of ``segments`` (by :data:`SEGMENTS` index) [m²]; None for no pair.

    One whole-batch evaluation per pair, keeping the running minimum: the memory of a few arrays of the
    batch's shape whatever the number of pairs (the fused kernel's candidates are millions).
    """
    out: np.ndarray | None = None
    for i, j in pairs:
        d2 = segment_distance2(segments[i], segments[j])
        out = d2 if out is None else np.minimum(out, d2)
    return out


def moving_pairs(manip: Manipulator) -> tuple[tuple[int, int], ...]:
    """The :data:`PAIRS` with a link of a leg on a rail of ``manip``: those that move with the candidate rails
    (the others, between platform edges and links of legs without a rail, are fixed at each pose)."""
    moving = {int(i) for i in manip.redundant_index}
    return tuple(p for p in PAIRS if any(s < 6 and s % 3 in moving for s in p))


def link_clearance(manip: Manipulator, legs: LegSolution) -> np.ndarray:
    """The clearance (module docstring): the least distance over :data:`PAIRS`, shape (...) [m].

    Args:
        manip: the manipulator (its link lengths and platform edges).
        legs: :func:`prrr.core.kinematics.inverse_kinematics` at the poses and rails, batch shape (...);
            NaN where a leg cannot reach, and so is the clearance there.

    Every pair at once, along a pair axis of length 24.
    """
    start = np.concatenate([legs.A, legs.B, legs.C], axis=-2)  # (..., 9, 2)
    end = np.concatenate([legs.B, legs.C, legs.C[..., [e for _, e in _EDGE_ENDS], :]], axis=-2)
    first, second = (list(side) for side in zip(*PAIRS, strict=True))
    plat = manip.platform_points
    edge = np.array([np.sum((plat[j] - plat[i]) ** 2) for i, j in _EDGE_ENDS])
    ww = np.concatenate([manip.l1**2, manip.l2**2, edge])  # the lengths: constants of the machine
    inv_ww = np.divide(1.0, ww, out=np.zeros(9), where=ww > 0.0)

    def side(index: list[int]) -> Segment:
        p, w = start[..., index, :], end[..., index, :] - start[..., index, :]
        return Segment(p[..., 0], p[..., 1], w[..., 0], w[..., 1], ww[index], inv_ww[index])

    return np.sqrt(np.min(segment_distance2(side(first), side(second)), axis=-1))


def leg_segments(c: Xy, d: Xy, n: Xy, l1: float, l2: float) -> tuple[Segment, Segment]:
    """A leg's proximal and distal links from what the fused kernel has: its platform joint C, d = C − A and
    the distal direction n = (C − B)/l2 (components broadcasting together) and its link lengths [m].

    A = C − d, B = C − l2·n: the proximal link runs from A along d − l2·n, the distal one from B along l2·n.
    """
    bx, by = l2 * n[0], l2 * n[1]
    proximal = Segment(c[0] - d[0], c[1] - d[1], d[0] - bx, d[1] - by, l1 * l1, 1.0 / (l1 * l1))
    distal = Segment(c[0] - bx, c[1] - by, bx, by, l2 * l2, 1.0 / (l2 * l2))
    return proximal, distal


def edge_segments(manip: Manipulator, c: list[Xy]) -> list[Segment]:
    """The platform edges C_1C_2, C_2C_3, C_3C_1 from the platform joints ``c`` ((x, y) per joint [m])."""
    plat = manip.platform_points
    out = []
    for i, j in _EDGE_ENDS:
        ww = float(np.sum((plat[j] - plat[i]) ** 2))  # rotating the platform keeps it
        out.append(Segment(c[i][0], c[i][1], c[j][0] - c[i][0], c[j][1] - c[i][1], ww, 1.0 / ww if ww > 0.0 else 0.0))
    return out


def _link_segments(manip: Manipulator, joints: Sequence[Xy], links: dict[int, tuple[Xy, Xy]]) -> dict[int, Segment]:
    """The links of the legs in ``links`` (index → (d, n)), by :data:`SEGMENTS` index (:func:`leg_segments`)."""
    out = {}
    for i, (d, n) in links.items():
        out[i], out[3 + i] = leg_segments(joints[i], d, n, float(manip.l1[i]), float(manip.l2[i]))
    return out


def fused_segments(manip: Manipulator, joints: Sequence[Xy], links: dict[int, tuple[Xy, Xy]]) -> dict[int, Segment]:
    """The platform edges and the links of the legs in ``links``, by :data:`SEGMENTS` index, from the fused
    kernel's quantities: the platform joints C (one (x, y) per leg [m]) and per leg index (d = C − A, the
    distal direction n) (:func:`leg_segments`), components broadcasting together."""
    out = dict(zip((6, 7, 8), edge_segments(manip, list(joints)), strict=True))
    return out | _link_segments(manip, joints, links)


def _take(segment: Segment, idx: np.ndarray | slice) -> Segment:
    """The segment at the trajectory points ``idx`` (its per-point components of shape (P, 1) indexed)."""
    ww, inv_ww = (a[idx] if isinstance(a, np.ndarray) else a for a in segment[4:])
    return Segment(segment.px[idx], segment.py[idx], segment.wx[idx], segment.wy[idx], ww, inv_ww)


def _expand(segment: Segment, axis: int) -> Segment:
    """The segment with a new axis of length 1 at ``axis`` of its array components."""
    ww, inv_ww = (np.expand_dims(a, axis) if isinstance(a, np.ndarray) else a for a in segment[4:])
    px, py, wx, wy = (np.expand_dims(a, axis) for a in segment[:4])
    return Segment(px, py, wx, wy, ww, inv_ww)


def _ends_box(seg: Segment) -> np.ndarray:
    """The bounding box (x_lo, x_hi, y_lo, y_hi) of each of a batch of segments, shape (..., 4) [m]."""
    x0, y0 = np.asarray(seg.px), np.asarray(seg.py)
    x1, y1 = x0 + seg.wx, y0 + seg.wy
    return np.stack([np.minimum(x0, x1), np.maximum(x0, x1), np.minimum(y0, y1), np.maximum(y0, y1)], axis=-1)


def _row_box(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The bounding box (x_lo, x_hi, y_lo, y_hi) of points (x, y) (P', N) over each row, shape (P', 4) [m]."""
    return np.stack([np.min(x, axis=1), np.max(x, axis=1), np.min(y, axis=1), np.max(y, axis=1)], axis=-1)


def _hull(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The bounding box of two boxes (..., 4)."""
    return np.stack([np.minimum(a[..., 0], b[..., 0]), np.maximum(a[..., 1], b[..., 1]),
                     np.minimum(a[..., 2], b[..., 2]), np.maximum(a[..., 3], b[..., 3])], axis=-1)  # fmt: skip


class _Lattice(NamedTuple):
    """The distinct rail values of one row of candidates (the same in every row), for :class:`PointClearance`.

    Attributes:
        row: the candidates, shape (N, k) [m].
        first: per moving leg, the first candidate of each distinct value of its rail, shape (n_i,).
        which: per moving leg (i,) and pair of them (i, j), every candidate's distinct value (index) or pair of
            values (flat index into (n_i, n_j)), shape (N,).
    """

    row: np.ndarray
    first: dict[int, np.ndarray]
    which: dict[tuple[int, ...], np.ndarray]


#: Candidates per row from which the fused clearance looks for a lattice (:class:`PointClearance`).
GRID_MIN = 4096
#: Candidates per block of the fused clearance's pairwise evaluation (:class:`PointClearance`): its temporaries
#: are those of a block (some 10 MB), whatever the number of candidates.
BLOCK = 1 << 15


class PointClearance:
    """The squared link clearance of many candidate rails at the points of a trajectory (the fused kernel's).

    Built once per trajectory: the segments that do not move with the rails (the platform edges and the
    links of the legs without a rail) and the least distance of the pairs among them, per point. A call
    evaluates the :func:`moving_pairs`, grouped by the rails they depend on: one leg's links against what
    does not move, or the links of two legs against each other.

    A group's distances depend on its one or two rails alone. Where every row of a call holds the same
    candidates, at least :data:`GRID_MIN` of them, with few distinct values per rail (a lattice: the path
    optimiser's, the exhaustive search's), a group is evaluated once per distinct value (or pair of values)
    and gathered, the same arithmetic on the same numbers, so the same bits as evaluating every candidate;
    the distinct values of the last candidates seen are kept for the next call.

    Args:
        manip: the manipulator.
        joints: per leg its platform joint C (x, y), each of shape (P, 1) [m].
        fixed: per leg without a rail (index) its (d = C − A, distal direction n) (x, y) components,
            shape (P, 1) each.
        limit: ``constraints.link_clearance_min`` [m]: distances from it up are not needed exactly.
    """

    def __init__(self, manip: Manipulator, joints: Sequence[Xy], fixed: dict[int, tuple[Xy, Xy]], limit: float) -> None:
        self._manip = manip
        self._limit = float(limit)
        self._joints = list(joints)
        self._still = fused_segments(manip, joints, fixed)
        self._rails = [int(i) for i in manip.redundant_index]
        moving = moving_pairs(manip)
        self._fixed = least_distance2(self._still, tuple(p for p in PAIRS if p not in moving))
        self._box = np.full((len(joints[0][0]), 9, 4), np.nan)  # per point the still segments' boxes
        for i, seg in self._still.items():
            self._box[:, i] = _ends_box(seg)[:, 0]
        groups: dict[tuple[int, ...], list[tuple[int, int]]] = {}
        for pair in moving:
            legs = tuple(sorted({s % 3 for s in pair if s < 6 and s % 3 in self._rails}))
            groups.setdefault(legs, []).append(pair)
        self._groups = [
            (legs, tuple(pairs)) for legs, pairs in sorted(groups.items(), key=lambda g: (-len(g[0]), g[0]))
        ]
        self._seen: _Lattice | None = None

    def __call__(self, idx: np.ndarray, rho: np.ndarray, links: dict[int, tuple[Xy, Xy]]) -> np.ndarray:
        """The squared clearance [m²] at the points ``idx`` (P',) of candidate rails ``rho`` (P', N, k) [m] whose
        moving legs (index → (d, n), components of shape (P', N)) are ``links``, where it is below limit²;
        elsewhere some number ≥ limit² (``inf`` for the pairs a row's bounding boxes keep apart). Shape (P', N),
        or (P', 1) without a rail; NaN where a leg cannot reach."""
        still = {i: _take(s, idx) for i, s in self._still.items()}
        joints = [(x[idx], y[idx]) for x, y in self._joints]
        lattice = self._lattice(rho)
        out = None if self._fixed is None else self._fixed[idx]
        full: list[tuple[int, int]] = []
        folded: set[int] = set()  # legs whose own pairs went with a pair of legs' grid
        for legs, pairs in self._groups:  # the pairs of two legs first, then those of one
            if folded.issuperset(legs) and len(legs) == 1:
                continue
            if lattice is None or math.prod(lattice.first[i].size for i in legs) * 4 > rho.shape[1]:
                full += pairs
                continue
            if len(legs) == 2:
                pairs += tuple(
                    p
                    for one, ps in self._groups
                    if len(one) == 1 and one[0] in legs and one[0] not in folded
                    for p in ps
                )
                folded.update(legs)
            d2 = self._grid(legs, pairs, still, joints, links, lattice)
            out = d2 if out is None else np.minimum(out, d2)
        if full:
            out = self._apart(full, still, joints, links, idx, out, rho.shape[:2])
        assert out is not None  # every machine has some pair
        return out

    def _apart(
        self,
        pairs: list[tuple[int, int]],
        still: dict[int, Segment],
        joints: list[Xy],
        links: dict[int, tuple[Xy, Xy]],
        idx: np.ndarray,
        out: np.ndarray | None,
        shape: tuple[int, ...],
    ) -> np.ndarray:
        """``out`` lowered by the squared distances of ``pairs``, each evaluated only at the rows (points) where
        the bounding boxes of its segments over the row's candidates come closer than the limit, in blocks of
        at most :data:`BLOCK` candidates (the memory of the links' segments and a pair's temporaries)."""
        rows, n = shape
        box = self._box[idx]
        for i in self._rails:
            (dx, dy), (nx, ny) = links[i]
            (cx, cy), l2 = joints[i], float(self._manip.l2[i])
            a, b = _row_box(cx - dx, cy - dy), _row_box(cx - l2 * nx, cy - l2 * ny)  # A and B over each row
            box[:, i], box[:, 3 + i] = (
                _hull(a, b),
                _hull(b, np.stack([cx[:, 0], cx[:, 0], cy[:, 0], cy[:, 0]], axis=-1)),
            )
        first, second = (list(side) for side in zip(*pairs, strict=True))
        p, q = box[:, first], box[:, second]
        gap = np.maximum(np.maximum(p[..., 0] - q[..., 1], q[..., 0] - p[..., 1]),
                         np.maximum(p[..., 2] - q[..., 3], q[..., 2] - p[..., 3]))  # fmt: skip
        near = ~(gap > self._limit) if self._limit == 0.0 else ~(gap >= self._limit)  # NaN: near
        out = np.full(shape, np.inf) if out is None else np.array(np.broadcast_to(out, shape))
        step_rows, step_cols = max(1, BLOCK // n), min(n, BLOCK)
        for r in range(0, rows, step_rows):
            block = near[r : r + step_rows]
            todo = [m for m in range(len(pairs)) if block[:, m].any()]
            for c in range(0, n, step_cols) if todo else ():
                at = (slice(r, r + step_rows), slice(c, c + step_cols))
                seg = {i: _take(s, at[0]) for i, s in still.items()}
                mine = {i: ((d[0][at], d[1][at]), (e[0][at], e[1][at])) for i, (d, e) in links.items()}
                seg |= _link_segments(self._manip, [(x[at[0]], y[at[0]]) for x, y in joints], mine)
                part = out[at]
                for m in todo:
                    i, j = pairs[m]
                    near_rows = np.flatnonzero(block[:, m])
                    if near_rows.size == block.shape[0]:
                        np.minimum(part, segment_distance2(seg[i], seg[j]), out=part)
                    else:
                        d2 = segment_distance2(_take(seg[i], near_rows), _take(seg[j], near_rows))
                        part[near_rows] = np.minimum(part[near_rows], d2)
        return out

    def _grid(
        self,
        legs: tuple[int, ...],
        pairs: tuple[tuple[int, int], ...],
        still: dict[int, Segment],
        joints: list[Xy],
        links: dict[int, tuple[Xy, Xy]],
        lattice: _Lattice,
    ) -> np.ndarray:
        """The squared distances of ``pairs``, which depend on the rails of ``legs`` alone (one or two), over the
        distinct values of those rails (a grid (P', n_i) or (P', n_i, n_j)), gathered to every candidate."""
        axes = len(legs)
        segments = {i: _expand(s, -1) for i, s in still.items()} if axes == 2 else dict(still)
        grid_joints = [(x[..., None], y[..., None]) for x, y in joints] if axes == 2 else joints
        for a, i in enumerate(legs):
            first = lattice.first[i]
            (dx, dy), (nx, ny) = links[i]
            d, n = (dx[:, first], dy[:, first]), (nx[:, first], ny[:, first])
            if axes == 2:
                d, n = ((x[:, :, None], y[:, :, None]) if a == 0 else (x[:, None, :], y[:, None, :]) for x, y in (d, n))
            segments |= _link_segments(self._manip, grid_joints, {i: (d, n)})
        d2 = least_distance2(segments, pairs)
        assert d2 is not None
        flat = lattice.which[legs] if axes == 2 else lattice.which[(legs[0],)]
        return np.take(
            np.broadcast_to(d2, d2.shape[:1] + tuple(lattice.first[i].size for i in legs)).reshape(d2.shape[0], -1),
            flat,
            axis=1,
        )

    def _lattice(self, rho: np.ndarray) -> _Lattice | None:
        """The distinct rail values of candidates ``rho`` (P', N, k) where every row holds the same ones, at least
        :data:`GRID_MIN` of them; else None. Those of the last candidates seen are kept for the next call."""
        rows, n = rho.shape[:2]
        if n < GRID_MIN or (
            rows > 1 and rho.strides[0] != 0 and not np.array_equal(rho, np.broadcast_to(rho[:1], rho.shape))
        ):
            return None
        row = rho[0]
        if self._seen is not None and self._seen.row.shape == row.shape and np.array_equal(self._seen.row, row):
            return self._seen
        first, inverse = {}, {}
        for j, i in enumerate(self._rails):
            # By the bits: values that compare equal but differ (0.0 and -0.0) stay apart.
            _, first[i], inv = np.unique(row[:, j].view(np.int64), return_index=True, return_inverse=True)
            inverse[i] = inv.reshape(-1)
        which: dict[tuple[int, ...], np.ndarray] = {(i,): inverse[i] for i in self._rails}
        for i, j in itertools.combinations(self._rails, 2):
            which[(i, j)] = inverse[i] * first[j].size + inverse[j]
        self._seen = _Lattice(row.copy(), first, which)
        return self._seen
