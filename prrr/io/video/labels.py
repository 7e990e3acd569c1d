"""Where a label goes: clear of what the video draws of the mechanism, near the point it belongs to."""

from __future__ import annotations

import math

import numpy as np

from prrr.core.geometry import Manipulator

__all__ = ["mechanism_segments", "sample_segments", "label_box"]


def mechanism_segments(manip: Manipulator, joints: np.ndarray) -> np.ndarray:
    """What the video draws of the mechanism at one configuration, as world segments: every leg's two
    links A_i B_i and B_i C_i, the platform's edges, the redundant rails' travel and (as points) the rail
    origins O_i.

    Args:
        joints: (A, B, C) of the configuration shown, shape (3, 3, 2) [m] (joint kind, leg, xy).

    Returns:
        shape (S, 2, 2) [m]: S segments, each from a point to a point.
    """
    A, B, C = np.asarray(joints, dtype=float)
    segs = [(A[i], B[i]) for i in range(3)] + [(B[i], C[i]) for i in range(3)]
    segs += [(C[i], C[(i + 1) % 3]) for i in range(3)]
    base, u = manip.base_points, manip.rail_directions
    for leg in manip.redundant_legs:
        lo, hi = manip.rail_limits[leg - 1]
        segs.append((base[leg - 1] + lo * u[leg - 1], base[leg - 1] + hi * u[leg - 1]))
    segs += [(base[i], base[i]) for i in range(3)]
    return np.array(segs, dtype=float)


def sample_segments(segments: np.ndarray, step: float = 2.0) -> np.ndarray:
    """Points every ``step`` pixels along pixel segments of shape (S, 2, 2), shape (N, 2)."""
    segments = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
    if len(segments) == 0:
        return np.zeros((0, 2))
    p, d = segments[:, 0], segments[:, 1] - segments[:, 0]
    n = np.maximum(2, np.ceil(np.hypot(d[:, 0], d[:, 1]) / step).astype(int) + 1)  # points per segment
    seg = np.repeat(np.arange(len(segments)), n)
    j = np.arange(seg.size) - np.repeat(np.cumsum(n) - n, n)  # index along its segment, 0 … n − 1
    t = j * (1.0 / (n - 1))[seg]  # as np.linspace(0, 1, n) computes it, bit for bit
    t[np.cumsum(n) - 1] = 1.0
    return p[seg] + t[:, None] * d[seg]


#: Candidates in the first batch of :func:`label_box`.
_FIRST_BATCH = 32


def _nearest(dist: np.ndarray, k: int) -> np.ndarray:
    """The indices of the ``k`` least of ``dist`` (shape (N,), no NaN), in the order of
    ``np.argsort(dist, kind="stable")`` (ties by index), without sorting the rest: a frame's label is
    usually placed from the first batch, and the sort of every candidate was most of its cost."""
    if dist.size <= k:
        return np.argsort(dist, kind="stable")
    idx = np.flatnonzero(dist <= np.partition(dist, k - 1)[k - 1])  # increasing: a stable sort keeps ties by index
    return idx[np.argsort(dist[idx], kind="stable")][:k]


def label_box(
    size: tuple[float, float],
    obstacles: np.ndarray,
    anchor: np.ndarray,
    away: np.ndarray,
    area: tuple[float, float, float, float],
    clearance: float,
) -> tuple[float, float, float, float]:
    """Where a label goes: the box nearest to just beyond ``anchor`` along ``away`` that keeps
    ``clearance`` from every obstacle and lies inside ``area``.

    Args:
        size: the label's (width, height) [px].
        obstacles: pixel segments to keep clear of, shape (S, 2, 2) (a point is a segment of length 0).
        anchor: the point the label belongs to [px]; away: the preferred direction from it (unit vector).
        area: (x0, y0, x1, y1) [px] the box must lie in.
        clearance: distance kept from the obstacles [px].

    Returns:
        (x0, y0, x1, y1) [px]. Candidates are the centres of a grid over ``area`` (a quarter of the
        label's height apart), taken in order of distance from the preferred spot; when none keeps clear,
        the one nearest to it among those that touch the fewest obstacle points.
    """
    w, h = size
    ax0, ay0, ax1, ay1 = area
    pts = sample_segments(np.asarray(obstacles, dtype=float))
    step = max(2.0, 0.25 * h)
    xs = np.arange(ax0 + 0.5 * w, ax1 - 0.5 * w + 1e-9, step)
    ys = np.arange(ay0 + 0.5 * h, ay1 - 0.5 * h + 1e-9, step)
    if xs.size == 0 or ys.size == 0:
        cx, cy = np.asarray(anchor, dtype=float)
        return (cx - 0.5 * w, cy - 0.5 * h, cx + 0.5 * w, cy + 0.5 * h)
    X, Y = np.meshgrid(xs, ys)
    centres = np.stack([X.ravel(), Y.ravel()], axis=-1)
    want = np.asarray(anchor, dtype=float) + np.asarray(away, dtype=float) * (0.5 * math.hypot(w, h) + clearance)
    dist = np.hypot(*(centres - want).T)
    order = _nearest(dist, _FIRST_BATCH)
    best, best_hits = centres[order[0]], math.inf
    hw, hh = 0.5 * w + clearance, 0.5 * h + clearance
    # Candidates in growing batches (the preferred spot is usually clear): the same box as one batch.
    start, batch = 0, _FIRST_BATCH
    while start < len(centres):
        if len(order) < len(centres) and start + batch > len(order):  # past the first batch: the whole order
            order = np.argsort(dist, kind="stable")
        c = centres[order[start : start + batch]]
        start, batch = start + batch, min(2 * batch, 512)
        inside = (np.abs(pts[None, :, 0] - c[:, None, 0]) < hw) & (np.abs(pts[None, :, 1] - c[:, None, 1]) < hh)
        hits = inside.sum(axis=1)
        i = int(np.argmin(hits))
        if hits[i] < best_hits:
            best, best_hits = c[i], float(hits[i])
        if best_hits == 0:
            break
    cx, cy = best
    return (float(cx - 0.5 * w), float(cy - 0.5 * h), float(cx + 0.5 * w), float(cy + 0.5 * h))
