"""The manipulator description: a frozen dataclass that checks itself.

Conventions (see docs/conventions.md), fixed frame, SI units:

- Base: the rail origins O_i, ``base_points`` of shape (3, 2) [m]. The equilateral shorthand
  ``base_side`` S builds O1 = (0, 0), O2 = (S, 0), O3 = (S/2, S·√3/2) (the paper's frame).
- Platform: the platform joints C_i in the platform frame (about the reference point P, at φ = 0),
  ``platform_points`` of shape (3, 2) [m]; φ rotates them about P, counter-clockwise positive [rad].
  The shorthand ``platform_side`` s builds an equilateral triangle centred on P, similar and parallel
  to the shorthand base at φ = 0 (C1 lower left, C2 lower right, C3 top).
- Rails: rail i starts at O_i and runs along the unit vector u_i = (cos α_i, sin α_i), anywhere; the
  base joint of leg i is A_i = O_i + ρ_i·u_i, with ρ_i in the leg's ``rail_limits`` (negative values
  allowed: a rail may extend on both sides of O_i). A leg without an actuated rail has ρ_i = 0, its
  fixed revolute at O_i. Default α: along the base sides O1→O2, O2→O3, O3→O1 (for the shorthand
  exactly the paper's (0°, 120°, 240°)).
- Leg i: actuated revolute at A_i, angle θ_i of the proximal link (length l1_i) from the x axis,
  passive revolute at B_i = A_i + l1_i·(cos θ_i, sin θ_i), distal link (length l2_i) to C_i,
  passive revolute on the platform.
- Working mode: one character per leg, ``+`` or ``-``. ``+`` puts the elbow B_i on the left of the
  directed line A_i→C_i (counter-clockwise side), i.e. θ_i = ψ_i + γ_i with ψ_i the direction of
  A_i→C_i and γ_i ∈ [0, π] the interior angle at A_i; ``-`` puts it on the right (θ_i = ψ_i − γ_i).
  Equivalently sign(z·((C_i − A_i) × (B_i − A_i))) is the mode's sign.
- Platform size R (``platform_radius``): max_i |C_i − P| [m], the length that makes the rotation
  column of J_x dimensionless; for the equilateral platform it is the circumradius s/√3, to the bit.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from prrr.core import paper
from prrr.core.validate import Context, number, number_list, plain, show

__all__ = ["Manipulator", "DEFAULT_WORKING_MODE", "WORKING_MODES", "equilateral_base", "equilateral_platform"]

#: The paper's working mode (see :data:`prrr.core.paper.WORKING_MODE`).
DEFAULT_WORKING_MODE = paper.WORKING_MODE

#: All eight working modes, in a fixed order.
WORKING_MODES = tuple(a + b + c for a in "+-" for b in "+-" for c in "+-")


#: Relative key paths of a description's fields: a file loader puts its file and key path in front.
_FIELD = Context()


def equilateral_base(side: float) -> np.ndarray:
    """The shorthand base: O1 = (0, 0), O2 = (S, 0), O3 = (S/2, S·√3/2), shape (3, 2) [m]."""
    return np.array([[0.0, 0.0], [side, 0.0], [side / 2.0, side * math.sqrt(3.0) / 2.0]])


def equilateral_platform(side: float) -> np.ndarray:
    """The shorthand platform of side s centred on P (C1 lower left, C2 lower right, C3 top), shape (3, 2) [m]."""
    h = side / (2.0 * math.sqrt(3.0))
    return np.array([[-side / 2.0, -h], [side / 2.0, -h], [0.0, 2.0 * h]])


def _points(ctx: Context, value: Any) -> np.ndarray:
    """Three points [[x, y], [x, y], [x, y]] [m], as a read-only float64 array of shape (3, 2)."""
    value = plain(value)
    if not isinstance(value, list | tuple) or len(value) != 3:
        got = f"{len(value)} points" if isinstance(value, list | tuple) else show(value)
        raise ctx.error(f"expected three points [[x, y], [x, y], [x, y]] [m], got {got}")
    arr = np.array([number_list(ctx.at(i), p, 2) for i, p in enumerate(value)])
    arr.flags.writeable = False
    return arr


def _lengths(ctx: Context, value: Any) -> tuple[float, float, float]:
    """A positive length, or a list of three, per leg [m]."""
    value = plain(value)
    if isinstance(value, list | tuple):
        if len(value) != 3:
            raise ctx.error(f"expected a number or a list of 3 numbers [m], got {show(value)}")
        a, b, c = number_list(ctx, value, 3, low=0.0, strict_low=True)
        return a, b, c
    return (number(ctx, value, low=0.0, strict_low=True, or_else="a list of 3 numbers [m]"),) * 3


def _rail_limits(ctx: Context, value: Any) -> tuple[tuple[float, float], ...]:
    """One pair (ρ_min, ρ_max) for every leg, or three pairs [m]: any finite numbers, ρ_min ≤ ρ_max."""
    value = plain(value)
    three = isinstance(value, list | tuple) and len(value) == 3 and all(isinstance(p, list | tuple) for p in value)
    if not three and not (isinstance(value, list | tuple) and len(value) == 2):
        raise ctx.error(f"expected one pair (rho_min, rho_max) or three pairs [m], got {show(value)}")
    pairs = [number_list(ctx.at(i), p, 2) for i, p in enumerate(value)] if three else [number_list(ctx, value, 2)]
    for i, (lo, hi) in enumerate(pairs):
        if lo > hi:
            where = ctx.at(i) if three else ctx
            raise where.error(f"expected (rho_min, rho_max) with rho_min <= rho_max, got ({lo}, {hi})")
    out = tuple((lo, hi) for lo, hi in pairs)
    return out if three else out * 3


def _legs(ctx: Context, value: Any) -> tuple[int, ...]:
    """Distinct leg numbers from 1, 2, 3, sorted."""
    value = plain(value)
    if (
        not isinstance(value, list | tuple)
        or any(isinstance(v, bool) or not isinstance(v, int) or v not in (1, 2, 3) for v in value)
        or len(set(value)) != len(value)
    ):
        raise ctx.error(f"expected a list of distinct leg numbers from 1, 2, 3, got {show(value)}")
    return tuple(sorted(value))


@dataclass(frozen=True, eq=False)
class Manipulator:
    """A 3-RRR or 3-PRRR planar parallel manipulator in its general form; the defaults are the paper's
    (:mod:`prrr.core.paper`).

    The base and the platform are each given by their points or by the equilateral shorthand (a side),
    not both (unless they agree bit for bit, as after :meth:`replace`); with neither, the paper's sides.
    Equality and hashing are on the general form, so the shorthand equals its explicit points.

    Every field is checked on construction (and again by :meth:`replace`); a :class:`ConfigError` names
    the field's key path (``rail_limits[1]: expected ...``), which an experiment file's loader prefixes
    with the file and the section.

    Attributes:
        base_side: side S of the equilateral base [m] when the base was given by it, else ``None``.
        platform_side: side s of the equilateral platform [m] when given by it, else ``None``.
        proximal: proximal (actuated) link lengths l1, shape (3,) [m]; a scalar broadcasts.
        distal: distal link lengths l2, shape (3,) [m]; a scalar broadcasts.
        rail_angles: rail directions α_i, shape (3,) [rad]; ``None``: along the base sides O1→O2,
            O2→O3, O3→O1 (the paper's 0°, 120°, 240° for the shorthand base).
        rail_limits: per-leg (ρ_min, ρ_max) [m], any finite numbers with ρ_min ≤ ρ_max; one pair
            broadcasts to all legs.
        redundant_legs: 1-based indices of the legs whose rail is actuated (any subset of
            {1, 2, 3}; empty is the 3-RRR).
        working_mode: elbow sign per leg, e.g. ``"+++"`` (see module docstring).
        base_points: rail origins O_i, read-only array of shape (3, 2) [m].
        platform_points: platform joints C_i in the platform frame (about P, at φ = 0), read-only
            array of shape (3, 2) [m].
    """

    base_side: float | None = None
    platform_side: float | None = None
    proximal: Any = paper.PROXIMAL
    distal: Any = paper.DISTAL
    rail_angles: Any = None
    rail_limits: Any = paper.RAIL_LIMITS
    redundant_legs: Any = ()
    working_mode: str = DEFAULT_WORKING_MODE
    base_points: Any = None
    platform_points: Any = None

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        for side_key, points_key, default, shorthand in (
            ("base_side", "base_points", paper.BASE_SIDE, equilateral_base),
            ("platform_side", "platform_points", paper.PLATFORM_SIDE, equilateral_platform),
        ):
            side, points = getattr(self, side_key), getattr(self, points_key)
            if side is None and points is None:
                side = default
            if side is not None:
                side = number(_FIELD.at(side_key), side, low=0.0, strict_low=True)
            if points is None:
                points = shorthand(side)
            points = _points(_FIELD.at(points_key), points)
            if side is not None and not np.array_equal(points, shorthand(side)):
                raise _FIELD.at(points_key).error(f"give {points_key} or {side_key}, not both")
            put(side_key, side)
            put(points_key, points)
        if not self.platform_radius > 0:
            raise _FIELD.at("platform_points").error(
                "expected a platform with a size: the points all lie at the reference point P"
            )
        put("proximal", _lengths(_FIELD.at("proximal"), self.proximal))
        put("distal", _lengths(_FIELD.at("distal"), self.distal))
        if self.rail_angles is None:
            angles: tuple[float, ...]
            if self.base_side is not None:
                angles = paper.RAIL_ANGLES
            else:
                side = np.roll(self.base_points, -1, axis=0) - self.base_points
                if np.any(np.all(side == 0, axis=-1)):
                    raise _FIELD.at("rail_angles").error(
                        "expected rail angles: two base points coincide, so there is no base side to run along"
                    )
                angles = tuple(float(a) for a in np.arctan2(side[:, 1], side[:, 0]))
            put("rail_angles", angles)
        put("rail_angles", tuple(number_list(_FIELD.at("rail_angles"), self.rail_angles, 3)))
        put("rail_limits", _rail_limits(_FIELD.at("rail_limits"), self.rail_limits))
        put("redundant_legs", _legs(_FIELD.at("redundant_legs"), self.redundant_legs))
        mode = self.working_mode
        if not isinstance(mode, str) or len(mode) != 3 or set(mode) - {"+", "-"}:
            raise _FIELD.at("working_mode").error(
                f"expected three characters of '+' or '-' (one per leg), e.g. '+++', got {show(mode)}"
            )

    def _key(self) -> tuple:
        """What the manipulator is (its general form): equality and hash."""
        return (
            self.base_points.tobytes(),
            self.platform_points.tobytes(),
            self.proximal,
            self.distal,
            self.rail_angles,
            self.rail_limits,
            self.redundant_legs,
            self.working_mode,
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Manipulator):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    # ----------------------------------------------------------------------------------------------
    # Derived constants (pure functions of the description), shapes in the names' docstrings.

    def replace(self, **changes: Any) -> Manipulator:
        """A copy with some fields changed (checked again on construction).

        Changing a side rebuilds its points, changing points drops its side: the form given counts.
        """
        for side_key, points_key in (("base_side", "base_points"), ("platform_side", "platform_points")):
            if side_key in changes and points_key not in changes:
                changes[points_key] = None
            elif points_key in changes and side_key not in changes:
                changes[side_key] = None
        return dataclasses.replace(self, **changes)

    @property
    def dokr(self) -> int:
        """Degree of kinematic redundancy: the number of actuated rails."""
        return len(self.redundant_legs)

    @property
    def name(self) -> str:
        """``3-RRR`` or ``k-DOKR 3-PRRR``."""
        return "3-RRR" if self.dokr == 0 else f"{self.dokr}-DOKR 3-PRRR"

    @property
    def redundant_mask(self) -> np.ndarray:
        """Boolean mask of legs with an actuated rail, shape (3,)."""
        return np.array([i + 1 in self.redundant_legs for i in range(3)])

    @property
    def redundant_index(self) -> np.ndarray:
        """0-based indices of the redundant legs, shape (k,)."""
        return np.array([i - 1 for i in self.redundant_legs], dtype=int)

    @property
    def elbow_signs(self) -> np.ndarray:
        """Working mode as signs +1/−1, shape (3,)."""
        return np.array([1.0 if c == "+" else -1.0 for c in self.working_mode])

    @property
    def l1(self) -> np.ndarray:
        """Proximal lengths, shape (3,) [m]."""
        return np.array(self.proximal)

    @property
    def l2(self) -> np.ndarray:
        """Distal lengths, shape (3,) [m]."""
        return np.array(self.distal)

    @property
    def base_centroid(self) -> np.ndarray:
        """Centroid of the base triangle, shape (2,) [m]."""
        return self.base_points.mean(axis=0)

    @property
    def rail_directions(self) -> np.ndarray:
        """Unit vectors u_i along the rails, shape (3, 2)."""
        a = np.array(self.rail_angles)
        return np.stack([np.cos(a), np.sin(a)], axis=-1)

    @property
    def platform_radius(self) -> float:
        """Platform size R = max_i |C_i − P| [m]: the length that makes the rotation column of J_x
        dimensionless (the circumradius s/√3 of the equilateral platform, to the last bit)."""
        c = self.platform_points
        return float(np.max(np.hypot(c[:, 0], c[:, 1])))

    @property
    def rail_extent(self) -> np.ndarray:
        """Span of each rail to draw, (ρ_start, ρ_end) per leg, shape (3, 2) [m]: the rail limits and
        O_i (ρ = 0); for the shorthand base with its default rails, the whole base side."""
        lo = np.minimum(self.rho_lower, 0.0)
        hi = np.maximum(self.rho_upper, 0.0)
        if self.base_side is not None and self.rail_angles == paper.RAIL_ANGLES:
            hi = np.maximum(hi, self.base_side)
        return np.stack([lo, hi], axis=-1)

    @property
    def rho_lower(self) -> np.ndarray:
        """Lower rail limits, shape (3,) [m]."""
        return np.array([lo for lo, _ in self.rail_limits])

    @property
    def rho_upper(self) -> np.ndarray:
        """Upper rail limits, shape (3,) [m]."""
        return np.array([hi for _, hi in self.rail_limits])

    def full_rho(self, rho_redundant: np.ndarray) -> np.ndarray:
        """Scatter rail positions of the redundant legs into a full rail vector.

        Args:
            rho_redundant: shape (..., k) [m], k = ``dokr``, ordered as ``redundant_legs``.

        Returns:
            shape (..., 3) [m], zero for legs without an actuated rail.
        """
        rho_redundant = np.asarray(rho_redundant, dtype=float)
        if rho_redundant.shape[-1:] != (self.dokr,):
            raise ValueError(
                f"{self.name} has {self.dokr} redundant rails, got rail positions of shape {rho_redundant.shape}"
            )
        out = np.zeros(rho_redundant.shape[:-1] + (3,))
        out[..., self.redundant_index] = rho_redundant
        return out

    def rail_points(self, rho: np.ndarray) -> np.ndarray:
        """Base joints A_i = O_i + ρ_i·u_i.

        Args:
            rho: full rail vector, shape (..., 3) [m].

        Returns:
            shape (..., 3, 2) [m].
        """
        rho = np.asarray(rho, dtype=float)
        return self.base_points + rho[..., None] * self.rail_directions
