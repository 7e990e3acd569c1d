"""The sliding-window minimum of the path optimiser (:mod:`prrr.optim.path`), along one axis and over a lattice.

:func:`running_min` filters one axis of an array by repeated doubling (log2(2w + 1) + 1 vector
operations, one reduction when the window spans the axis); :class:`WindowFilter` runs that kernel on
every axis of a lattice in turn, its padded buffers kept between calls: the minimum over a box of
nodes within w lattice steps is separable, so the dynamic programmes never take a minimum over pairs
of nodes.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from prrr.optim.base import check_count

__all__ = ["running_min", "WindowFilter"]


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
    :func:`prrr.optim.path.path_minimize` runs on every axis of its lattice. ``inf`` entries are allowed.

    Args:
        a: float array with at least one axis.
        w: half-width in samples (≥ 0; w ≥ n − 1 is the minimum over the whole axis).
        axis: the axis to filter.

    Returns:
        the window minima, same shape as a, float64.
    """
    a = np.asarray(a, dtype=float)
    check_count("running_min half-width", w, 0)
    if a.ndim == 0:
        raise ValueError("running_min needs an array with at least one axis")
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


class _Pass(NamedTuple):
    """One axis of a :class:`WindowFilter`: its input buffer (padded by ``pad`` along ``ax``), its target
    (the next pass's input, or the filter's ``out``) and its scratch buffers."""

    ax: int
    pad: int
    buf: np.ndarray
    target: np.ndarray
    scratch: tuple[np.ndarray, ...]


class WindowFilter:
    """Separable window minimum over the lattice (half-widths ``w`` per axis), its buffers kept between calls.

    :meth:`load` writes the input into ``source``; :meth:`run` returns the window minimum (the array
    ``out``, overwritten by the next run). Every buffer keeps the lattice's axis order (C order), so that
    each operation runs over long contiguous stretches of memory (on this hardware a NumPy operation on
    rows of 51 elements costs about five times the same operation on contiguous data, and one that writes
    through a transposed view about four times):

    - the last axis first: ``source`` is the interior of a buffer padded with ``fill`` along that axis,
      filtered as one flat array (:func:`_window_min0` on the flattened buffer: each window stays inside
      its row's padded extent), the rows of the result then copied into the next pass's buffer;
    - then each other axis in turn, on a buffer padded along that axis alone (slabs of whole rows),
      :func:`_window_min0` on a view with that axis first, writing straight into the interior of the
      next pass's buffer (``out`` after the last pass).

    A half-width of 0 leaves its axis as it is; one that spans the axis (w = n − 1) is one reduction. The
    padding is ``fill`` (``inf`` for values, the cap for the integer keys of
    :func:`prrr.optim.sign_keeping.sign_keys`).
    """

    def __init__(
        self, dims: tuple[int, ...], w: tuple[int, ...], dtype: type | np.dtype = float, fill: float = np.inf
    ) -> None:
        self.dims, self.w, self.k = dims, w, len(dims)
        self.out = np.empty(dims, dtype=dtype)
        axes = [ax for ax in ((self.k - 1, *range(self.k - 1)) if self.k else ()) if w[ax] > 0]
        pads = [w[ax] if w[ax] < dims[ax] - 1 else 0 for ax in axes]
        bufs = []
        for ax, pad in zip(axes, pads, strict=True):
            shape = list(dims)
            shape[ax] += 2 * pad
            bufs.append(np.full(shape, fill, dtype=dtype))
        interiors = [self._interior(buf, ax, pad) for buf, ax, pad in zip(bufs, axes, pads, strict=True)]
        self.source = interiors[0] if interiors else self.out
        self._passes = [
            _Pass(ax, pad, buf, target, tuple(np.empty_like(buf) for _ in range(3 if ax == self.k - 1 else 2)))
            for ax, pad, buf, target in zip(axes, pads, bufs, (interiors + [self.out])[1:], strict=True)
        ]

    def _interior(self, buf: np.ndarray, ax: int, pad: int) -> np.ndarray:
        index = [slice(None)] * self.k
        index[ax] = slice(pad, pad + self.dims[ax])
        return buf[tuple(index)]

    def load(self, a: np.ndarray, where: np.ndarray | None = None, fill: float = np.inf) -> None:
        """Take ``a`` (shape ``dims``) as the next input; with ``where``, ``fill`` elsewhere."""
        if where is None:
            np.copyto(self.source, a)
        else:
            self.source.fill(fill)
            np.copyto(self.source, a, where=where)

    def run(self) -> np.ndarray:
        """The window minimum of the loaded input, shape ``dims`` (a buffer of this filter)."""
        for ax, pad, buf, target, scratch in self._passes:
            n = self.dims[ax]
            if not pad:  # the window spans the axis
                np.copyto(target, np.min(buf, axis=ax, keepdims=True))
            elif ax == self.k - 1:
                # Flat: res[j] = min(buf[j : j + 2·pad + 1]); row r's column i lands at r·(n + 2·pad) + i.
                res, s1, s2 = scratch
                m = buf.size - 2 * pad
                _window_min0(buf.reshape(-1), m, pad, res.reshape(-1)[:m], s1.reshape(-1), s2.reshape(-1))
                np.copyto(target, res[..., :n])
            else:
                s1, s2 = (np.moveaxis(s, ax, 0) for s in scratch)
                _window_min0(np.moveaxis(buf, ax, 0), n, pad, np.moveaxis(target, ax, 0), s1, s2)
        return self.out
