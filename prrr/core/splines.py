"""Clamped B-splines over the samples' times: rail schedules with continuous rate and acceleration.

A rail schedule of the moving machine is ρ(t) = Σ_j c_j N_j(t) with N_j the B-splines of degree p ≥ 3 on
a clamped knot vector over [t_0, t_{P−1}] (p + 1 knots at each end, the interior ones uniform in time), so
that ρ, ρ̇ and ρ̈ are continuous. What an optimiser needs of it is linear in the coefficients c (n, k), one
column per rail:

- the samples: ρ = V c, ρ̇ = R c, ρ̈ = A c at the P times, matrices (P, n) (:class:`SplineBasis`);
- the hulls: ρ̇ and ρ̈ are splines of degree p − 1 and p − 2 whose coefficients are D1 c and D2 c
  (D1 (n − 1, n), D2 (n − 2, n)); a B-spline lies within the range of its coefficients (its basis is
  non-negative and sums to one), so bounds on c, D1 c and D2 c hold at every instant, not only at the
  samples;
- at rest at both ends (``rest``): ρ̇ = ρ̈ = 0 at t_0 and t_{P−1} exactly when c_0 = c_1 = c_2 and
  c_{n−3} = c_{n−2} = c_{n−1} (the first derivatives of a clamped spline at an end involve only its first
  coefficients), written as c = E z with z the m = n − 4 free coefficients and E (n, m) copying them.

A quasi-static schedule as it is (:func:`interpolant`): the C² cubic through every sample, with knots at the
samples, at rest (ρ̇ = ρ̈ = 0 at both ends: two more knots, in the first and the last interval) or with
ρ̈ = 0 at both ends (the natural spline) — the rates and accelerations that such a schedule asks.

The basis is Cox–de Boor's recursion on arrays, and its derivatives the B-spline derivative formula
d/dt Σ c_j N_{j,p} = Σ p (c_{j+1} − c_j)/(t_{j+p+1} − t_{j+1}) N_{j+1,p−1}; tests/test_splines.py checks them
against SciPy's ``BSpline`` and finite differences.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "SplineBasis",
    "clamped_knots",
    "bspline_basis",
    "derivative_matrix",
    "spline_basis",
    "fit_coefficients",
    "evaluate",
    "interpolant",
]


class SplineBasis(NamedTuple):
    """Linear maps from free coefficients z (m, k) to a schedule's samples and hulls.

    Attributes:
        knots: the clamped knot vector, shape (n + p + 1,) [s]; degree: p.
        tie: E, shape (n, m): the full coefficients c = E z (the identity without ``rest``).
        value, rate, accel: shape (P, m): ρ = value @ z [m], ρ̇ = rate @ z [m/s], ρ̈ = accel @ z [m/s²] at
            the samples' times.
        rate_hull, accel_hull: shape (n − 1, m) and (n − 2, m): the coefficients of ρ̇ [m/s] and ρ̈ [m/s²]
            as splines of degree p − 1 and p − 2; their extremes bound ρ̇ and ρ̈ over the whole interval.
    """

    knots: np.ndarray
    degree: int
    tie: np.ndarray
    value: np.ndarray
    rate: np.ndarray
    accel: np.ndarray
    rate_hull: np.ndarray
    accel_hull: np.ndarray

    @property
    def size(self) -> int:
        """m, the free coefficients per rail."""
        return int(self.tie.shape[1])


def clamped_knots(start: float, end: float, n: int, degree: int) -> np.ndarray:
    """The clamped knot vector of ``n`` B-splines of ``degree`` over [start, end], interior knots uniform.

    Returns:
        shape (n + degree + 1,) [s]: degree + 1 copies of each end and n − degree − 1 interior knots.
    """
    if not (n > degree >= 1 and end > start):
        raise ValueError(f"need n > degree >= 1 and end > start, got n={n}, degree={degree}, [{start}, {end}]")
    inner = np.linspace(start, end, n - degree + 1)
    return np.concatenate([np.full(degree, start), inner, np.full(degree, end)])


def bspline_basis(knots: np.ndarray, degree: int, t: np.ndarray) -> np.ndarray:
    """The B-splines N_{j,p}(t) on ``knots``, shape (T, n) with n = len(knots) − degree − 1.

    Intervals are half-open [t_i, t_{i+1}) except the last non-empty one, which is closed, so that the
    basis sums to one on the whole of [knots[0], knots[−1]]; zero outside it.
    """
    knots, t = np.asarray(knots, dtype=float), np.atleast_1d(np.asarray(t, dtype=float))
    last = int(np.nonzero(knots[1:] > knots[:-1])[0][-1])  # the last non-empty interval
    left, right = knots[:-1], knots[1:]
    b = ((t[:, None] >= left) & (t[:, None] < right)).astype(float)
    b[:, last] = np.where((t >= knots[last]) & (t <= knots[last + 1]), 1.0, b[:, last])
    for p in range(1, degree + 1):
        n = len(knots) - p - 1
        lo, hi = knots[:n], knots[p : p + n]
        lo1, hi1 = knots[1 : n + 1], knots[p + 1 : p + 1 + n]
        with np.errstate(divide="ignore", invalid="ignore"):
            wa = np.where(hi > lo, (t[:, None] - lo) / (hi - lo), 0.0)
            wb = np.where(hi1 > lo1, (hi1 - t[:, None]) / (hi1 - lo1), 0.0)
        b = wa * b[:, :n] + wb * b[:, 1 : n + 1]
    return b


def derivative_matrix(knots: np.ndarray, degree: int) -> np.ndarray:
    """D, shape (n − 1, n): D c are the coefficients of the derivative (degree − 1, on ``knots[1:-1]``)."""
    knots = np.asarray(knots, dtype=float)
    n = len(knots) - degree - 1
    span = knots[degree + 1 : degree + n] - knots[1:n]
    d = np.zeros((n - 1, n))
    j = np.arange(n - 1)
    d[j, j], d[j, j + 1] = -degree / span, degree / span
    return d


def _rest_tie(n: int) -> np.ndarray:
    """E, shape (n, n − 4): c_0 = c_1 = c_2 = z_0 and c_{n−3} = c_{n−2} = c_{n−1} = z_{m−1}."""
    m = n - 4
    e = np.zeros((n, m))
    e[:3, 0] = 1.0
    e[3 : n - 3, 1 : m - 1] = np.eye(n - 6)
    e[n - 3 :, m - 1] = 1.0
    return e


def spline_basis(times: np.ndarray, coefficients: int, degree: int = 3, rest: bool = True) -> SplineBasis:
    """The clamped spline basis of ``coefficients`` B-splines of ``degree`` over the samples' ``times``.

    Args:
        times: the samples' times, shape (P,) [s], increasing (P ≥ 2).
        coefficients: n, B-splines per rail (n ≥ degree + 1; with ``rest``, n ≥ 6: two free ends at least).
        degree: p ≥ 3 (cubic: continuous ρ̇ and ρ̈; quintic, 5, adds a continuous jerk).
        rest: the rails start and end at rest (ρ̇ = ρ̈ = 0 at both ends, :func:`_rest_tie`).

    Returns:
        :class:`SplineBasis`.
    """
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size < 2 or not np.all(np.diff(times) > 0):
        raise ValueError(f"times must be increasing, shape (P,) with P >= 2 [s], got shape {times.shape}")
    if degree < 3:
        raise ValueError(f"degree must be >= 3 (continuous rail acceleration), got {degree}")
    if coefficients < degree + 1 or (rest and coefficients < 6):
        raise ValueError(f"need coefficients >= degree + 1 (and >= 6 at rest), got {coefficients}")
    knots = clamped_knots(times[0], times[-1], coefficients, degree)
    d1 = derivative_matrix(knots, degree)
    d2 = derivative_matrix(knots[1:-1], degree - 1) @ d1
    tie = _rest_tie(coefficients) if rest else np.eye(coefficients)
    value = bspline_basis(knots, degree, times) @ tie
    rate = bspline_basis(knots[1:-1], degree - 1, times) @ d1 @ tie
    accel = bspline_basis(knots[2:-2], degree - 2, times) @ d2 @ tie
    return SplineBasis(knots, degree, tie, value, rate, accel, d1 @ tie, d2 @ tie)


def fit_coefficients(basis: SplineBasis, samples: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The free coefficients z (m, k) whose schedule is nearest ``samples`` (least squares), in the box.

    A quasi-static schedule, which may jump between points, smoothed into the spline space: the least-squares
    fit of ``samples`` (P, k) [m] at the basis's times, its coefficients clipped into [lower, upper] (k,) [m],
    so that the schedule keeps the rails' limits at every instant.
    """
    samples = np.asarray(samples, dtype=float)
    if samples.ndim != 2 or samples.shape[0] != basis.value.shape[0]:
        raise ValueError(f"samples must have shape ({basis.value.shape[0]}, k) [m], got {samples.shape}")
    z, *_ = np.linalg.lstsq(basis.value, samples, rcond=None)
    return np.clip(z, lower, upper)


def evaluate(
    knots: np.ndarray, degree: int, coefficients: np.ndarray, t: np.ndarray, derivative: int = 0
) -> np.ndarray:
    """The spline Σ c_j N_j and its ``derivative``-th derivative at times ``t`` (T,): shape (T, k) for
    coefficients (n, k)."""
    knots, c = np.asarray(knots, dtype=float), np.asarray(coefficients, dtype=float)
    for _ in range(derivative):
        c = derivative_matrix(knots, degree) @ c
        knots, degree = knots[1:-1], degree - 1
    return bspline_basis(knots, degree, t) @ c


def interpolant(times: np.ndarray, samples: np.ndarray, rest: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The C² cubic through every sample (module docstring): its knots (n + 4,) [s] and coefficients (n, k).

    Args:
        times: the samples' times, shape (P,) [s], increasing (P ≥ 2).
        samples: the schedule, shape (P, k) [m].
        rest: ρ̇ = ρ̈ = 0 at both ends (n = P + 4); else ρ̈ = 0 there (n = P + 2, the natural spline).
    """
    times, samples = np.asarray(times, dtype=float), np.asarray(samples, dtype=float)
    if times.ndim != 1 or times.size < 2 or not np.all(np.diff(times) > 0):
        raise ValueError(f"times must be increasing, shape (P,) with P >= 2 [s], got shape {times.shape}")
    if samples.ndim != 2 or samples.shape[0] != times.size:
        raise ValueError(f"samples must have shape ({times.size}, k) [m], got {samples.shape}")
    inner = times[1:-1]
    if rest:
        inner = np.concatenate([[0.5 * (times[0] + times[1])], inner, [0.5 * (times[-2] + times[-1])]])
    knots = np.concatenate([np.full(4, times[0]), inner, np.full(4, times[-1])])
    ends = times[[0, -1]]
    unit = np.eye(len(knots) - 4)
    rows = [evaluate(knots, 3, unit, times)]
    rows += [evaluate(knots, 3, unit, ends, 1)] if rest else []
    rows.append(evaluate(knots, 3, unit, ends, 2))
    zeros = np.zeros((2 * (len(rows) - 1), samples.shape[1]))
    return knots, np.linalg.solve(np.concatenate(rows), np.concatenate([samples, zeros]))
