"""Time along a trajectory: when each sample is passed, and the platform's velocity and acceleration there.

A :class:`Timing` says how the place u along the path (:meth:`prrr.core.trajectory.Trajectory.places`,
the arc length in (x, y, L·φ), L = the platform's size R; u = s where the path does not turn, so a turn in
place is timed too) runs from 0 to its total U in time:

- ``constant``: u̇ = U/T throughout (it starts and ends moving: the paper's quasi-static line, timed);
- ``trapezoidal``: u̇ rises at ``accel`` from rest to a cruise speed, holds it, and falls at ``accel`` to
  rest (one value for speeding up and slowing down; where the ramps meet, a triangle);
- ``minimum_jerk``: u = U·(10τ³ − 15τ⁴ + 6τ⁵), τ = t/T (rest to rest, continuous acceleration, the least
  integral of squared jerk); the default, since it needs nothing but the duration or the speed;
- ``times``: the times of the trajectory's corner points (a ``file``'s ``t`` column, or one per waypoint):
  u over t is the C² cubic through them at rest at both ends (:func:`prrr.core.splines.interpolant`: knots
  at the rows, u̇ = ü = 0 at the first and last), refused where it would run backwards.

- ``time_optimal``: the fastest motion from rest to rest that the variant's actuators allow, under its
  ``constraints`` and an optional platform speed limit ``speed_max`` [m/s]: a motion of each variant's
  own, found once its rails are (:mod:`prrr.optim.time_optimal`, :mod:`prrr.study.fastest`); it has no
  ``duration``, ``speed`` or ``accel``, and :func:`motion` cannot give it: :func:`motion_of` builds it
  from the variant's profile u̇(u), ü(u).

``duration`` T [s] or ``speed`` [m/s], exactly one (not for ``time_optimal``): ``speed`` is the largest u̇
of the motion (the constant's, the trapezoid's cruise, the minimum-jerk peak 1.875·U/T). ``accel`` [m/s²]
is ü's magnitude on the trapezoid's ramps. A speed the ramps cannot reach within U, or a duration too short
for ``accel``, is refused with the reachable bound (:meth:`Timing.plan`).

:func:`motion` gives the samples' times and the platform's twist and acceleration exactly, from the
segments' derivatives in u: ẋ = x'(u)·u̇, ẍ = x'(u)·ü + x''(u)·u̇² (a line: x' constant, x'' = 0; an arc:
its curvature), no finite differences. A sample's derivative is that of the segment leaving it (the last
sample's: the segment reaching it), as :attr:`prrr.core.trajectory.Samples.tangents` is. Where consecutive
segments meet at an angle (:func:`corners`: a waypoint's corner) the direction of x'(u) jumps, so a motion
that passes the corner at speed has a velocity that jumps there, and an unbounded acceleration; the motion
reports the leaving segment's values, which is honest only where the platform is at rest at the corner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from prrr.core.splines import evaluate, interpolant
from prrr.core.trajectory import Arc, Line, Trajectory
from prrr.core.validate import Context, choice, number

__all__ = [
    "PROFILES",
    "TIME_OPTIMAL",
    "DEFAULT_PROFILE",
    "MIN_ROWS",
    "Timing",
    "Plan",
    "Motion",
    "motion",
    "motion_of",
    "derivatives",
    "corners",
]

#: The profile whose motion is each variant's fastest (module docstring).
TIME_OPTIMAL = "time_optimal"
#: The profiles a file names (``trajectory.timing.profile``).
PROFILES = ("constant", "trapezoidal", "minimum_jerk", TIME_OPTIMAL)
#: The profile of a timing that names none: at rest at both ends, and it needs no accel.
DEFAULT_PROFILE = "minimum_jerk"
#: Fewest timed rows: with two, the interpolant at rest has a double knot and its acceleration jumps.
MIN_ROWS = 3
#: Peak of the minimum-jerk speed over its mean: max 30τ²(1 − τ)² at τ = 1/2.
_JERK_PEAK = 1.875
#: Directions of x'(u) closer than this (unit vectors in (x, y, L·φ)) are one direction: no corner.
_CORNER_TOL = 1e-9
#: Bisection steps of an inversion of u(t) (2^-60 of the interval: to the last bit).
_BISECT = 60
_FIELD = Context()


class Plan(NamedTuple):
    """A profile resolved on a path of total place U.

    Attributes:
        duration: T [s]. speed: the largest u̇ [m/s]. ramp: the trapezoid's ramp time [s] (0 otherwise).
    """

    duration: float
    speed: float
    ramp: float


@dataclass(frozen=True)
class Timing:
    """When each sample of a trajectory is passed (module docstring).

    Attributes:
        profile: one of :data:`PROFILES` (default :data:`DEFAULT_PROFILE`); not given with ``times``.
        duration: T [s] (> 0), or None where ``speed`` or ``times`` is given.
        speed: the largest u̇ [m/s] (> 0), or None.
        accel: ü on the ramps [m/s²] (> 0), for ``trapezoidal`` only (required there).
        times: times of the trajectory's corner points [s] (its segments' ends, in order; a file's ``t``
            column), strictly increasing, at least :data:`MIN_ROWS`; alone, without the other fields.
        speed_max: for ``time_optimal`` only: the largest u̇ the platform may reach [m/s] (> 0), or None.
    """

    profile: str = DEFAULT_PROFILE
    duration: float | None = None
    speed: float | None = None
    accel: float | None = None
    times: tuple[float, ...] | None = None
    speed_max: float | None = None

    def __post_init__(self) -> None:
        if self.times is not None:
            self._check_times()
            return
        choice(_FIELD.at("profile"), self.profile, PROFILES)
        if self.profile == TIME_OPTIMAL:
            self._check_time_optimal()
            return
        if self.speed_max is not None:
            raise _FIELD.at("speed_max").error(
                f"speed_max goes with the time_optimal profile only (a limit on its motion), not {self.profile}"
            )
        if self.duration is not None and self.speed is not None:
            raise _FIELD.at("speed").error("give duration or speed, not both")
        if self.duration is None and self.speed is None:
            raise _FIELD.error("expected a duration [s] or a speed [m/s]")
        for name in ("duration", "speed", "accel"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, number(_FIELD.at(name), getattr(self, name), low=0.0, strict_low=True))
        if self.profile == "trapezoidal" and self.accel is None:
            raise _FIELD.at("accel").error("the trapezoidal profile needs accel [m/s²], the ramps' acceleration")
        if self.profile != "trapezoidal" and self.accel is not None:
            raise _FIELD.at("accel").error(f"accel goes with the trapezoidal profile only, not {self.profile}")

    @property
    def optimal(self) -> bool:
        """The motion is each variant's fastest (``time_optimal``): found with its rails, not from the file."""
        return self.profile == TIME_OPTIMAL

    def _check_time_optimal(self) -> None:
        for name in ("duration", "speed", "accel"):
            if getattr(self, name) is not None:
                raise _FIELD.at(name).error(
                    f"the time_optimal profile finds its own motion: give no {name} "
                    "(a platform speed limit is speed_max)"
                )
        if self.speed_max is not None:
            value = number(_FIELD.at("speed_max"), self.speed_max, low=0.0, strict_low=True)
            object.__setattr__(self, "speed_max", value)

    def _check_times(self) -> None:
        for name in ("duration", "speed", "accel", "speed_max"):
            if getattr(self, name) is not None:
                raise _FIELD.at(name).error("the times of the rows set the motion: give no duration, speed or accel")
        if self.profile != DEFAULT_PROFILE:
            raise _FIELD.at("profile").error("the times of the rows set the motion: give no profile")
        times = tuple(number(_FIELD.at("times").at(i), t) for i, t in enumerate(self.times or ()))
        if len(times) < MIN_ROWS:
            raise _FIELD.at("times").error(
                f"expected at least {MIN_ROWS} timed rows (the rates need a C² interpolant), got {len(times)}"
            )
        for i in range(1, len(times)):
            if not times[i] > times[i - 1]:
                raise (
                    _FIELD.at("times")
                    .at(i)
                    .error(
                        f"expected a time after the previous row's ({times[i - 1]:.6g} s): times must increase, "
                        f"got {times[i]:.6g} s"
                    )
                )
        object.__setattr__(self, "times", times)

    def plan(self, total: float) -> Plan:
        """The profile on a path of total place U = ``total`` [m] (> 0).

        Raises:
            ConfigError: at ``accel``, a trapezoid whose speed or duration ``accel`` cannot reach, with the bound.
        """
        if not (isinstance(total, float | int) and 0.0 < total < math.inf):
            raise ValueError(f"expected a path of total place U > 0 [m], got {total!r}")
        if self.times is not None:
            return Plan(self.times[-1] - self.times[0], math.nan, 0.0)
        if self.optimal:
            raise ValueError("a time_optimal timing has no plan: its motion is each variant's (prrr.study.fastest)")
        if self.profile == "trapezoidal":
            return self._trapezoid(float(total))
        peak = _JERK_PEAK if self.profile == "minimum_jerk" else 1.0
        if self.duration is not None:
            return Plan(self.duration, peak * total / self.duration, 0.0)
        assert self.speed is not None
        return Plan(peak * total / self.speed, self.speed, 0.0)

    def _trapezoid(self, total: float) -> Plan:
        a = self.accel
        assert a is not None
        if self.speed is not None:
            v = self.speed
            if v * v > a * total:
                raise _FIELD.at("accel").error(
                    f"with accel {a:.6g} m/s² the place reaches at most {math.sqrt(a * total):.6g} m/s over the "
                    f"path's {total:.6g} m, not the speed {v:.6g} m/s: expected accel >= {v * v / total:.6g} m/s²"
                )
            return Plan(total / v + v / a, v, v / a)
        t = self.duration
        assert t is not None
        if a * t * t < 4.0 * total:
            raise _FIELD.at("accel").error(
                f"with accel {a:.6g} m/s² the path's {total:.6g} m takes at least {2.0 * math.sqrt(total / a):.6g} s, "
                f"more than the duration {t:.6g} s: expected accel >= {4.0 * total / (t * t):.6g} m/s²"
            )
        v = 2.0 * total / (t + math.sqrt(max(t * t - 4.0 * total / a, 0.0)))  # the smaller root: ramps fit in T
        return Plan(t, v, v / a)


class Motion(NamedTuple):
    """The platform's motion at every trajectory sample.

    Attributes:
        t: the samples' times, shape (P,) [s], strictly increasing (from 0; a ``times`` timing's own).
        twist: (ẋ, ẏ, φ̇), shape (P, 3) [m/s, m/s, rad/s].
        accel: (ẍ, ÿ, φ̈), shape (P, 3) [m/s², m/s², rad/s²].
        u: the samples' places, shape (P,) [m]; u_dot, u_ddot: u̇ [m/s] and ü [m/s²] there, shape (P,).
        step: the common time step h = T/(P − 1) [s] where the samples are equally spaced in time by
            construction (a constant profile on one segment: t = h·k), else None.
    """

    t: np.ndarray
    twist: np.ndarray
    accel: np.ndarray
    u: np.ndarray
    u_dot: np.ndarray
    u_ddot: np.ndarray
    step: float | None


def _starts(trajectory: Trajectory) -> np.ndarray:
    """Index of the first sample of every segment, and P − 1 (the last sample), shape (n_segments + 1,)."""
    return np.concatenate([[0], np.cumsum(trajectory.parts())])


def derivatives(trajectory: Trajectory, length: float) -> tuple[np.ndarray, np.ndarray]:
    """pose'(u) and pose''(u) at every sample, shape (P, 3) each [m/m, rad/m; per m], from the segment
    leaving it (the last sample's: the segment reaching it); L = ``length`` [m] weighs φ in u."""
    poses = trajectory.samples.poses
    starts = _starts(trajectory)
    d1, d2 = np.zeros_like(poses), np.zeros_like(poses)
    for i, seg in enumerate(trajectory.segments):
        end = starts[i + 1] + (1 if i == len(trajectory.segments) - 1 else 0)
        at = slice(starts[i], end)
        combined = math.hypot(seg.length, length * seg.turn)  # du per unit of the segment's parameter
        if isinstance(seg, Line):
            d1[at] = (np.array(seg.end) - np.array(seg.start)) / combined
        else:
            w = (seg.end_angle - seg.start_angle) / combined  # dθ/du of the polar angle
            rx, ry = poses[at, 0] - seg.center[0], poses[at, 1] - seg.center[1]
            d1[at, 0], d1[at, 1] = -ry * w, rx * w
            d1[at, 2] = (seg.phi_end - seg.phi_start) / combined
            d2[at, 0], d2[at, 1] = -rx * w * w, -ry * w * w
    return d1, d2


def corners(trajectory: Trajectory, length: float) -> np.ndarray:
    """The places u [m] where consecutive segments meet at an angle: pose'(u) (a unit vector in
    (x, y, L·φ)) changes direction there, so the velocity of a motion through them at speed jumps.

    Args:
        trajectory: the path; length: L [m] (> 0), the platform's size R.

    Returns:
        u of every corner, shape (C,), increasing; empty for one segment or a smooth chain.
    """
    u = trajectory.places(length)
    starts = _starts(trajectory)
    out = []
    for i in range(1, len(trajectory.segments)):
        before, after = _ends(trajectory.segments[i - 1], length), _ends(trajectory.segments[i], length)
        if np.linalg.norm(before[1] - after[0]) > _CORNER_TOL:
            out.append(u[starts[i]])
    return np.array(out, dtype=float)


def _ends(seg: Line | Arc, length: float) -> tuple[np.ndarray, np.ndarray]:
    """The unit direction of pose'(u) in (x, y, L·φ) at a segment's start and end, shape (3,) each."""
    combined = math.hypot(seg.length, length * seg.turn)
    if isinstance(seg, Line):
        d = np.array([seg.end[0] - seg.start[0], seg.end[1] - seg.start[1], length * (seg.end[2] - seg.start[2])])
        return d / combined, d / combined
    w = (seg.end_angle - seg.start_angle) / combined
    dphi = length * (seg.phi_end - seg.phi_start) / combined
    return tuple(  # type: ignore[return-value]
        np.array([-seg.radius * math.sin(a) * w, seg.radius * math.cos(a) * w, dphi])
        for a in (seg.start_angle, seg.end_angle)
    )


def motion(trajectory: Trajectory, timing: Timing, length: float) -> Motion:
    """The samples' times and the platform's velocity and acceleration there (module docstring).

    Args:
        trajectory: the path and its samples.
        timing: how the place u runs in time; a ``times`` timing needs one time per segment end.
        length: L [m] (> 0), the platform's size R (:attr:`prrr.core.geometry.Manipulator.platform_radius`).

    Returns:
        :class:`Motion`, exact (closed forms of the profile, derivatives of the segments).

    Raises:
        ConfigError: a profile ``accel`` cannot meet (:meth:`Timing.plan`); ``times`` whose interpolant runs
            backwards (at ``times``).
        ValueError: ``times`` of another count than the segment ends; a ``time_optimal`` timing.
    """
    if timing.optimal:
        raise ValueError("a time_optimal motion is each variant's: prrr.study.fastest finds it (motion_of)")
    u = trajectory.places(length)
    total = float(u[-1])
    if timing.times is not None:
        t, u_dot, u_ddot = _rows(trajectory, timing.times, u)
        step = None
    else:
        plan = timing.plan(total)
        t, u_dot, u_ddot = _profile(timing, plan, u, total)
        step = None
        if timing.profile == "constant" and len(trajectory.segments) == 1:  # equal parts of one segment
            step = plan.duration / (len(u) - 1)
            t = step * np.arange(len(u))
        t[-1] = plan.duration
    return _along(trajectory, length, t, u_dot, u_ddot, step)


def motion_of(trajectory: Trajectory, length: float, t: np.ndarray, u_dot: np.ndarray, u_ddot: np.ndarray) -> Motion:
    """The motion of a profile given at the samples: their times t, u̇ and ü, shape (P,) each [s, m/s, m/s²]
    (a time-optimal traversal's); twist and acceleration exactly from the segments, as :func:`motion`'s."""
    arrays = [np.asarray(a, dtype=float) for a in (t, u_dot, u_ddot)]
    p = trajectory.count
    if any(a.shape != (p,) for a in arrays):
        raise ValueError(f"t, u_dot and u_ddot must have shape ({p},), got {[a.shape for a in arrays]}")
    return _along(trajectory, length, arrays[0], arrays[1], arrays[2], None)


def _along(
    trajectory: Trajectory, length: float, t: np.ndarray, u_dot: np.ndarray, u_ddot: np.ndarray, step: float | None
) -> Motion:
    d1, d2 = derivatives(trajectory, length)
    twist = d1 * u_dot[:, None]
    accel = d1 * u_ddot[:, None] + d2 * (u_dot * u_dot)[:, None]
    return Motion(t, twist, accel, np.array(trajectory.places(length)), u_dot, u_ddot, step)


def _profile(timing: Timing, plan: Plan, u: np.ndarray, total: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, u̇, ü) of a profile at the places ``u`` (P,): its closed form, inverted for t."""
    T, profile = plan.duration, timing.profile
    if profile == "constant":
        return u * (T / total), np.full(len(u), total / T), np.zeros(len(u))
    if profile == "minimum_jerk":
        shape = u / total
        lo, hi = np.zeros_like(shape), np.ones_like(shape)
        for _ in range(_BISECT):  # 10τ³ − 15τ⁴ + 6τ⁵ increases on [0, 1]
            mid = 0.5 * (lo + hi)
            below = mid**3 * (10.0 + mid * (-15.0 + 6.0 * mid)) < shape
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        tau = 0.5 * (lo + hi)
        tau[0], tau[-1] = 0.0, 1.0
        return (
            tau * T,
            total / T * 30.0 * tau**2 * (1.0 - tau) ** 2,
            total / T**2 * 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau),
        )
    v, ramp, a = plan.speed, plan.ramp, timing.accel
    assert a is not None
    reach = 0.5 * v * ramp  # u at the end of the first ramp
    up, down = u < reach, u > total - reach
    t = np.where(up, np.sqrt(2.0 * u / a), u / v + 0.5 * ramp)
    t = np.where(down, T - np.sqrt(np.maximum(2.0 * (total - u) / a, 0.0)), t)
    u_dot = np.where(up, a * t, np.where(down, a * (T - t), v))
    u_ddot = np.where(up, a, np.where(down, -a, 0.0))
    return t, u_dot, u_ddot


def _rows(trajectory: Trajectory, times: tuple[float, ...], u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, u̇, ü) at the samples from the times of the segments' ends: u(t) the C² cubic through them at
    rest, inverted sample by sample by bisection within its rows' interval."""
    starts = _starts(trajectory)
    if len(times) != len(starts):
        raise ValueError(f"expected one time per segment end ({len(starts)}), got {len(times)}")
    rows_t = np.asarray(times, dtype=float)
    knots, coef = interpolant(rows_t, u[starts][:, None], rest=True)
    edges, pieces = _pieces(knots, coef[:, 0])
    _check_forward(edges, pieces, rows_t)
    row = np.minimum(np.searchsorted(starts, np.arange(len(u)), side="right") - 1, len(times) - 2)
    lo, hi = rows_t[row], rows_t[row + 1]
    for _ in range(_BISECT):
        mid = 0.5 * (lo + hi)
        below = _piecewise(edges, pieces, mid, 0) < u
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    t = 0.5 * (lo + hi)
    t[starts] = rows_t  # the rows' own times, exactly
    return t, _piecewise(edges, pieces, t, 1), _piecewise(edges, pieces, t, 2)


def _pieces(knots: np.ndarray, coef: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A cubic spline as polynomials: the edges of its knot intervals (m + 1,) and, per interval, u and its
    first three derivatives at the interval's start (m, 4)."""
    edges = np.unique(knots)
    lo, mid = edges[:-1], 0.5 * (edges[:-1] + edges[1:])
    column = coef[:, None]
    taylor = [evaluate(knots, 3, column, lo, d)[:, 0] for d in range(3)]
    taylor.append(evaluate(knots, 3, column, mid, 3)[:, 0])  # constant on the interval
    return edges, np.column_stack(taylor)


def _piecewise(edges: np.ndarray, pieces: np.ndarray, t: np.ndarray, derivative: int) -> np.ndarray:
    """The ``derivative``-th derivative (0, 1, 2) of the piecewise cubic at times ``t`` (T,)."""
    i = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(pieces) - 1)
    h = t - edges[i]
    c = pieces[i]
    if derivative == 0:
        return c[:, 0] + h * (c[:, 1] + h * (c[:, 2] / 2.0 + h * c[:, 3] / 6.0))
    if derivative == 1:
        return c[:, 1] + h * (c[:, 2] + h * c[:, 3] / 2.0)
    return c[:, 2] + h * c[:, 3]


def _check_forward(edges: np.ndarray, pieces: np.ndarray, rows_t: np.ndarray) -> None:
    """Refuse times whose interpolant has u̇ < 0 somewhere (the path run backwards between two rows).

    On every knot interval u̇ = a + b·h + c·h²/2 is a quadratic: its least value is at an end or at its vertex."""
    width = np.diff(edges)
    a, b, c = pieces[:, 1], pieces[:, 2], pieces[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(c > 0, -b / c, 0.0)
    vertex = np.clip(vertex, 0.0, width)
    least = np.minimum(a + vertex * (b + vertex * c / 2.0), a + width * (b + width * c / 2.0))
    least = np.minimum(least, a)
    scale = float(np.max(np.abs(pieces[:, 1]))) or 1.0
    bad = np.flatnonzero(least < -1e-12 * scale)
    if bad.size:
        i = int(np.clip(np.searchsorted(rows_t, edges[bad[0]], side="right") - 1, 0, len(rows_t) - 2))
        raise (
            _FIELD.at("times")
            .at(i + 1)
            .error(
                f"the times of rows {i + 1} and {i + 2} ({rows_t[i]:.6g} s, {rows_t[i + 1]:.6g} s) ask the path to run "
                "backwards between them (the C² interpolant of u over t has u̇ < 0 there): space the times more "
                "evenly along the path"
            )
        )
