"""Trajectories: the platform's path and orientation, as segments, sampled into poses.

A trajectory is a chain of segments in (x, y, φ) — straight lines (the ``line`` form, a ``waypoints``
polyline, the rows of a ``file``) or one circular ``arc`` — sampled so that consecutive points differ by
at most ``step`` [m] in position and at most ``step_phi`` [rad] in orientation: each segment is cut
into n equal parts, n the smallest whole number that meets both bounds, and both ends of every segment
are trajectory points (the end of one segment is the start of the next, listed once). Along a segment
φ is linear in the segment's parameter, i.e. in arc length; a segment with no translation (a pure
rotation) is valid.

The direction of travel at a point (``tangents``) is that of the segment leaving it (the last point
takes the segment reaching it): the unit tangent of the line, or of the circle in the arc's sense. A
point whose segment does not translate has none.

Places along the path. ``s`` [m] is the path length of P from the first point: it stands still where the
platform only turns, so it cannot tell apart the points of a turn in place. ``u`` [m]
(:meth:`Trajectory.places`) is the arc length of the curve of poses in (x, y, L·φ): a segment of length
ℓ that turns by Δφ adds √(ℓ² + (L·Δφ)²), spread over its points as φ is (in proportion to the segment's
parameter), so u grows strictly along any path, turn or not. L [m] is a characteristic length of the
machine; prrr takes the platform's size R (:attr:`prrr.core.geometry.Manipulator.platform_radius`, the
circumradius of an equilateral platform): for a platform whose joints lie at R about P with their
centroid at P (the equilateral one), each small step of u is the root-mean-square of the steps its three
joints make. Where the path does not turn, u is s bit for bit.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from prrr.core import paper
from prrr.core.validate import Context, choice, number, number_list

__all__ = ["Line", "Arc", "Trajectory", "Samples", "FORMS", "DEFAULT_STEP_DEG", "MAX_POINTS"]

#: The four ways an experiment file gives a trajectory.
FORMS = ("line", "waypoints", "arc", "file")
#: Largest change of φ between consecutive points unless the file says otherwise [deg].
DEFAULT_STEP_DEG = 1.0
#: Most trajectory points a trajectory may have (a step far too small for the path is refused).
MAX_POINTS = 1_000_000
#: Relative key paths of the dataclasses' own fields (see :class:`prrr.core.validate.Context`).
_FIELD = Context()
#: A step count within this fraction of a whole number is that whole number (a length written as a
#: whole number of steps, computed another way, may miss it by an ulp).
_WHOLE = 1e-9


@dataclass(frozen=True)
class Line:
    """A straight segment from ``start`` to ``end`` (x, y, φ) [m, m, rad], φ linear along it."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]

    def __post_init__(self) -> None:
        for name in ("start", "end"):
            object.__setattr__(self, name, tuple(number_list(_FIELD.at(name), getattr(self, name), 3)))

    @property
    def length(self) -> float:
        """Length of the segment [m]."""
        return math.dist(self.start[:2], self.end[:2])

    @property
    def turn(self) -> float:
        """|Δφ| over the segment [rad]."""
        return abs(self.end[2] - self.start[2])

    @property
    def start_pose(self) -> tuple[float, float, float]:
        """(x, y, φ) at the start [m, m, rad]."""
        return self.start

    @property
    def end_pose(self) -> tuple[float, float, float]:
        """(x, y, φ) at the end [m, m, rad]."""
        return self.end


@dataclass(frozen=True)
class Arc:
    """A circular segment: centre (x, y) [m], radius r > 0 [m], polar angles of its ends [rad]
    (counter-clockwise when ``end_angle`` > ``start_angle``), φ from ``phi_start`` to ``phi_end`` [rad]
    linear in arc length."""

    center: tuple[float, float]
    radius: float
    start_angle: float
    end_angle: float
    phi_start: float
    phi_end: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", tuple(number_list(_FIELD.at("center"), self.center, 2)))
        object.__setattr__(self, "radius", number(_FIELD.at("radius"), self.radius, low=0.0, strict_low=True))
        for name in ("start_angle", "end_angle", "phi_start", "phi_end"):
            object.__setattr__(self, name, number(_FIELD.at(name), getattr(self, name)))

    @property
    def length(self) -> float:
        """Arc length r·|a1 − a0| [m]."""
        return self.radius * abs(self.end_angle - self.start_angle)

    @property
    def turn(self) -> float:
        """|Δφ| over the segment [rad]."""
        return abs(self.phi_end - self.phi_start)

    def _at(self, angle: float, phi: float) -> tuple[float, float, float]:
        return (self.center[0] + self.radius * math.cos(angle), self.center[1] + self.radius * math.sin(angle), phi)

    @property
    def start_pose(self) -> tuple[float, float, float]:
        """(x, y, φ) at the start [m, m, rad]."""
        return self._at(self.start_angle, self.phi_start)

    @property
    def end_pose(self) -> tuple[float, float, float]:
        """(x, y, φ) at the end [m, m, rad]."""
        return self._at(self.end_angle, self.phi_end)


class Samples(NamedTuple):
    """A sampled trajectory.

    Attributes:
        poses: (x, y, φ), shape (P, 3) [m, m, rad].
        s: path length from the first point, shape (P,) [m].
        tangents: unit direction of travel, shape (P, 2); NaN where the point's segment does not translate.
        segment: index of the segment each point starts (the last point: the last segment), shape (P,) int.
    """

    poses: np.ndarray
    s: np.ndarray
    tangents: np.ndarray
    segment: np.ndarray


def _snap(values: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Coordinates within round-off (8 ulp of ``scale``) of a multiple of 1e-12 are snapped to it, so that
    0.25 + 0.001·k is written 0.253, not 0.25300000000000006; others are kept as computed (a start given to
    full precision stays the first point bit for bit)."""
    snapped = np.round(values, 12)
    tol = 8.0 * np.finfo(float).eps * scale
    return np.where(np.abs(snapped - values) <= tol, snapped, values)


def _parts(length: float, turn: float, step: float, step_phi: float) -> int:
    """Number of equal parts of a segment so that each is ≤ step long and turns ≤ step_phi."""
    n = 1
    for amount, bound in ((length, step), (turn, step_phi)):
        ratio = amount / bound
        n = max(n, math.ceil(ratio - _WHOLE * max(ratio, 1.0)))
    return n


def _sample_line(seg: Line, n: int, step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points k = 0 … n of a line: (poses (n+1, 3), distances from its start (n+1,), tangent (2,))."""
    start, end = np.array(seg.start[:2]), np.array(seg.end[:2])
    length = seg.length
    k = np.arange(n + 1)
    if length > 0:
        u = (end - start) / length
        # A whole number of steps: point k is start + k·step·u exactly (the paper's line); otherwise the
        # length is cut into n equal parts.
        spacing = step if abs(length / step - n) <= _WHOLE * n else length / n
        dist = spacing * k
        xy = _snap(start + dist[:, None] * u, np.abs(start) + dist[:, None] * np.abs(u))
        xy[0] = start  # the snap may move a start given within round-off of 1e-12 (0.10000000000000002)
        dist = _snap(dist, dist)
        dist[-1] = length
    else:
        u = np.full(2, np.nan)
        xy = np.broadcast_to(start, (n + 1, 2)).copy()
        dist = np.zeros(n + 1)
    xy[-1] = end
    phi0, phi1 = seg.start[2], seg.end[2]
    phi = np.full(n + 1, phi0) if phi1 == phi0 else phi0 + (phi1 - phi0) * (k / n)
    phi[-1] = phi1
    return np.column_stack([xy, phi]), dist, u


def _sample_arc(seg: Arc, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points k = 0 … n of an arc: (poses (n+1, 3), distances from its start (n+1,), tangents (n+1, 2))."""
    t = np.arange(n + 1) / n
    a = seg.start_angle + (seg.end_angle - seg.start_angle) * t
    a[-1] = seg.end_angle
    c, s = np.cos(a), np.sin(a)
    xy = np.column_stack([seg.center[0] + seg.radius * c, seg.center[1] + seg.radius * s])
    sense = 1.0 if seg.end_angle > seg.start_angle else -1.0
    tangent = sense * np.column_stack([-s, c])
    phi = seg.phi_start + (seg.phi_end - seg.phi_start) * t
    phi[-1] = seg.phi_end
    return np.column_stack([xy, phi]), seg.length * t, tangent


@dataclass(frozen=True)
class Trajectory:
    """The platform's path and orientation: a chain of segments, and how finely to sample it.

    Attributes:
        segments: the segments in order (each one starts where the previous one ends); at least one,
            each moving or turning the platform.
        step: largest distance between consecutive points [m] (> 0).
        step_phi: largest change of φ between consecutive points [rad] (> 0).
        form: how it was given (one of :data:`FORMS`); the ``line`` form's step is no longer than the line.
    """

    segments: tuple[Line | Arc, ...] = (Line((*paper.LINE_START, paper.LINE_PHI), (*paper.LINE_END, paper.LINE_PHI)),)
    step: float = paper.LINE_STEP
    step_phi: float = math.radians(DEFAULT_STEP_DEG)
    form: str = "line"

    def __post_init__(self) -> None:
        step = number(_FIELD.at("step"), self.step, low=0.0, strict_low=True)
        step_phi = number(_FIELD.at("step_phi"), self.step_phi, low=0.0, strict_low=True)
        choice(_FIELD.at("form"), self.form, FORMS)
        segments = tuple(self.segments)
        if not segments:
            raise _FIELD.at("segments").error("expected at least one segment")
        for i, seg in enumerate(segments):
            where = _FIELD.at("segments").at(i)
            if not isinstance(seg, Line | Arc):
                raise where.error(f"expected a Line or an Arc, got {type(seg).__name__}")
            if seg.length == 0 and seg.turn == 0:
                raise where.error("expected a segment that moves or turns the platform, got one that does neither")
            if i and tuple(segments[i - 1].end_pose) != tuple(seg.start_pose):
                raise where.error("expected the segment to start where the previous one ends")
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "step", step)
        object.__setattr__(self, "step_phi", step_phi)
        length = self.length
        if self.form == "line" and step > length + 1e-9 * step:  # a step equal to the length, to round-off
            raise _FIELD.at("step").error(f"expected a step no longer than the path ({length:.6g} m), got {step} m")
        count = self.count
        if count > MAX_POINTS:
            raise _FIELD.at("step").error(
                f"expected at most {MAX_POINTS} trajectory points, got {count:.3g} ({length:.6g} m in steps of "
                f"{step} m, turning {math.degrees(sum(seg.turn for seg in segments)):.6g} deg in steps of "
                f"{math.degrees(step_phi):.6g} deg)"
            )

    @classmethod
    def line(
        cls,
        start: Sequence[float] = paper.LINE_START,
        end: Sequence[float] = paper.LINE_END,
        step: float = paper.LINE_STEP,
        phi: float = paper.LINE_PHI,
        step_phi: float = math.radians(DEFAULT_STEP_DEG),
    ) -> Trajectory:
        """A straight line from ``start`` to ``end`` (x, y) [m] at constant orientation ``phi`` [rad]."""
        x0, y0 = number_list(_FIELD.at("start"), start, 2)
        x1, y1 = number_list(_FIELD.at("end"), end, 2)
        phi = number(_FIELD.at("phi"), phi)
        if not math.dist((x0, y0), (x1, y1)) > 0:
            raise _FIELD.at("end").error(f"expected an end point other than the start {[x0, y0]}, got {[x1, y1]}")
        return cls((Line((x0, y0, phi), (x1, y1, phi)),), step, step_phi, form="line")

    @property
    def length(self) -> float:
        """Path length [m]."""
        return float(sum(seg.length for seg in self.segments))

    @property
    def is_straight_line(self) -> bool:
        """One translating straight segment at constant orientation (the paper's kind of path), where a
        point is also placed by its x."""
        seg = self.segments[0]
        return len(self.segments) == 1 and isinstance(seg, Line) and seg.length > 0 and seg.turn == 0

    @property
    def turns(self) -> bool:
        """Some segment turns the platform: places along the path are then u (:meth:`places`), with φ."""
        return any(seg.turn > 0 for seg in self.segments)

    @property
    def by_x(self) -> bool:
        """A straight line along which x changes: places on it are also given by x (the paper's line)."""
        seg = self.segments[0]
        return self.is_straight_line and isinstance(seg, Line) and seg.start[0] != seg.end[0]

    def parts(self) -> list[int]:
        """Equal parts of each segment: the fewest that meet both ``step`` and ``step_phi``."""
        return [_parts(seg.length, seg.turn, self.step, self.step_phi) for seg in self.segments]

    @property
    def count(self) -> int:
        """Number of points P."""
        return sum(self.parts()) + 1

    @functools.cached_property
    def samples(self) -> Samples:
        """The trajectory's points (see the module docstring), computed once."""
        poses, dist, tangents, segment = [], [], [], []
        s0 = 0.0
        parts = self.parts()
        for i, (seg, n) in enumerate(zip(self.segments, parts, strict=True)):
            if isinstance(seg, Line):
                p, d, u = _sample_line(seg, n, self.step)
                t = np.broadcast_to(u, (n + 1, 2))
            else:
                p, d, t = _sample_arc(seg, n)
            keep = slice(None) if i == len(parts) - 1 else slice(0, n)
            poses.append(p[keep])
            dist.append(s0 + d[keep] if s0 else d[keep])
            tangents.append(t[keep])
            segment.append(np.full(len(p[keep]), i))
            s0 += seg.length
        out = Samples(np.concatenate(poses), np.concatenate(dist), np.concatenate(tangents), np.concatenate(segment))
        for arr in out:
            arr.flags.writeable = False
        return out

    def poses(self) -> np.ndarray:
        """Poses (x, y, φ), shape (P, 3) [m, m, rad] (a fresh copy)."""
        return self.samples.poses.copy()

    def places(self, length: float) -> np.ndarray:
        """u, the arc length of the poses in (x, y, L·φ) from the first point (module docstring), shape (P,) [m].

        Args:
            length: L [m] (> 0), the length that turns a rotation [rad] into a distance: prrr passes the
                platform's size R (:attr:`prrr.core.geometry.Manipulator.platform_radius`).

        Returns:
            u, strictly increasing; ``samples.s`` bit for bit until the first segment that turns (all of
            it where none does). A read-only array.
        """
        if not (isinstance(length, int | float) and 0.0 < length < math.inf):
            raise ValueError(f"expected a length L > 0 [m], got {length!r}")
        s = self.samples.s
        u = s.copy()
        extra = 0.0  # u − s where the current segment starts (0 until a segment turns)
        start = 0
        parts = self.parts()
        for i, (seg, n) in enumerate(zip(self.segments, parts, strict=True)):
            count = n + 1 if i == len(parts) - 1 else n
            at = slice(start, start + count)
            if seg.turn > 0:
                combined = math.hypot(seg.length, length * seg.turn)
                # φ, and u with it, advances by equal parts k/n of the segment (see _sample_line/_sample_arc).
                u[at] = (s[start] + extra) + combined * (np.arange(count) / n)
                extra += combined - seg.length
            elif extra:
                u[at] = s[at] + extra
            start += count
        u.flags.writeable = False
        return u
