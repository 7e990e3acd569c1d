"""The manipulator description: a frozen dataclass that checks itself.

Conventions (see README.md):

- Base: equilateral triangle of side ``base_side`` S with O1 = (0, 0), O2 = (S, 0),
  O3 = (S/2, S·√3/2), in the fixed frame [m].
- Platform: equilateral triangle of side ``platform_side`` s centred on P = (x, y). At φ = 0 it is
  similar and parallel to the base (C1 lower left, C2 lower right, C3 top); φ rotates it about P,
  counter-clockwise positive [rad].
- Rails: rail i starts at O_i and runs along the unit vector u_i = (cos α_i, sin α_i); the base
  joint of leg i is A_i = O_i + ρ_i·u_i. Default α = (0°, 120°, 240°): along the base sides
  O1→O2, O2→O3, O3→O1.
- Leg i: actuated revolute at A_i, angle θ_i of the proximal link (length l1_i) from the x axis,
  passive revolute at B_i = A_i + l1_i·(cos θ_i, sin θ_i), distal link (length l2_i) to C_i,
  passive revolute on the platform.
- Working mode: one character per leg, ``+`` or ``-``. ``+`` puts the elbow B_i on the left of the
  directed line A_i→C_i (counter-clockwise side), i.e. θ_i = ψ_i + γ_i with ψ_i the direction of
  A_i→C_i and γ_i ∈ [0, π] the interior angle at A_i; ``-`` puts it on the right (θ_i = ψ_i − γ_i).
  Equivalently sign(z·((C_i − A_i) × (B_i − A_i))) is the mode's sign.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from prrr.description import paper
from prrr.description.schema import Context, number, number_list, plain, show
from prrr.errors import ConfigError

__all__ = ["Manipulator", "DEFAULT_WORKING_MODE", "WORKING_MODES"]

#: The paper's working mode (see :data:`prrr.description.paper.WORKING_MODE`).
DEFAULT_WORKING_MODE = paper.WORKING_MODE

#: All eight working modes, in a fixed order.
WORKING_MODES = tuple(a + b + c for a in "+-" for b in "+-" for c in "+-")


#: Relative key paths of a description's fields: a file loader puts its file and key path in front.
_FIELD = Context()


def _lengths(ctx: Context, value: Any) -> tuple[float, float, float]:
    """A positive length, or a list of three, per leg [m]."""
    value = plain(value)
    if isinstance(value, list | tuple):
        if len(value) != 3:
            raise ctx.error(f"expected a number or a list of 3 numbers [m], got {show(value)}")
        return tuple(number_list(ctx, value, 3, low=0.0, strict_low=True))  # type: ignore[return-value]
    return (number(ctx, value, low=0.0, strict_low=True),) * 3


def _rail_limits(ctx: Context, value: Any, side: float, default: bool) -> tuple[tuple[float, float], ...]:
    """One pair (ρ_min, ρ_max) for every leg, or three pairs, on a base side of ``side`` [m]."""
    value = plain(value)
    three = isinstance(value, list | tuple) and len(value) == 3 and all(isinstance(p, list | tuple) for p in value)
    if not three and not (isinstance(value, list | tuple) and len(value) == 2):
        raise ctx.error(f"expected one pair (rho_min, rho_max) or three pairs [m], got {show(value)}")
    pairs = (
        [tuple(number_list(ctx.at(i), p, 2)) for i, p in enumerate(value)]
        if three
        else [tuple(number_list(ctx, value, 2))]
    )
    for i, (lo, hi) in enumerate(pairs):
        where = ctx.at(i) if three else ctx
        if lo > hi:
            raise where.error(f"expected (rho_min, rho_max) with rho_min <= rho_max, got ({lo}, {hi})")
        if lo < 0 or hi > side:
            if default:
                raise where.error(
                    f"the default rail limits {value} m do not fit on a base side of {side} m; "
                    f"expected rail_limits within [0, {side}] m, given explicitly"
                )
            raise where.error(
                f"expected rail limits within [0, {side}] m (a rail runs along a base side of {side} m), "
                f"got ({lo}, {hi})"
            )
    return tuple(pairs) if three else tuple(pairs) * 3  # type: ignore[return-value]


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


@dataclass(frozen=True)
class Manipulator:
    """A 3-RRR or 3-PRRR planar parallel manipulator; the defaults are the paper's (:mod:`prrr.description.paper`).

    Every field is checked on construction (and again by :meth:`replace`); a :class:`ConfigError` names
    the field's key path (``rail_limits[1]: expected ...``), which an experiment file's loader prefixes
    with the file and the section.

    Attributes:
        base_side: side S of the base triangle [m].
        platform_side: side s of the platform triangle [m].
        proximal: proximal (actuated) link lengths l1, shape (3,) [m]; a scalar broadcasts.
        distal: distal link lengths l2, shape (3,) [m]; a scalar broadcasts.
        rail_angles: rail directions α_i, shape (3,) [rad].
        rail_limits: per-leg (ρ_min, ρ_max) [m]; one pair broadcasts to all legs.
        redundant_legs: 1-based indices of the legs whose rail is actuated (any subset of
            {1, 2, 3}; empty is the 3-RRR).
        working_mode: elbow sign per leg, e.g. ``"+++"`` (see module docstring).
    """

    base_side: float = paper.BASE_SIDE
    platform_side: float = paper.PLATFORM_SIDE
    proximal: Any = paper.PROXIMAL
    distal: Any = paper.DISTAL
    rail_angles: Any = paper.RAIL_ANGLES
    rail_limits: Any = paper.RAIL_LIMITS
    redundant_legs: Any = ()
    working_mode: str = DEFAULT_WORKING_MODE

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        for name in ("base_side", "platform_side"):
            put(name, number(_FIELD.at(name), getattr(self, name), low=0.0, strict_low=True))
        put("proximal", _lengths(_FIELD.at("proximal"), self.proximal))
        put("distal", _lengths(_FIELD.at("distal"), self.distal))
        put("rail_angles", tuple(number_list(_FIELD.at("rail_angles"), self.rail_angles, 3)))
        default_limits = self.rail_limits is paper.RAIL_LIMITS
        put("rail_limits", _rail_limits(_FIELD.at("rail_limits"), self.rail_limits, self.base_side, default_limits))
        put("redundant_legs", _legs(_FIELD.at("redundant_legs"), self.redundant_legs))
        mode = self.working_mode
        if not isinstance(mode, str) or len(mode) != 3 or set(mode) - {"+", "-"}:
            raise _FIELD.at("working_mode").error(
                f"expected three characters of '+' or '-' (one per leg), e.g. '+++', got {show(mode)}"
            )

    # ----------------------------------------------------------------------------------------------
    # Derived constants (pure functions of the description), shapes in the names' docstrings.

    def replace(self, **changes: Any) -> Manipulator:
        """A copy with some fields changed (checked again on construction)."""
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
    def base_points(self) -> np.ndarray:
        """Rail origins O_i, shape (3, 2) [m]."""
        s = self.base_side
        return np.array([[0.0, 0.0], [s, 0.0], [s / 2.0, s * math.sqrt(3.0) / 2.0]])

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
    def platform_points(self) -> np.ndarray:
        """Platform vertices C_i' in the platform frame (about P), shape (3, 2) [m]."""
        s = self.platform_side
        h = s / (2.0 * math.sqrt(3.0))
        return np.array([[-s / 2.0, -h], [s / 2.0, -h], [0.0, 2.0 * h]])

    @property
    def platform_radius(self) -> float:
        """Circumradius s/√3 of the platform [m]: the length that makes J_x dimensionless."""
        return self.platform_side / math.sqrt(3.0)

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
            raise ConfigError(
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
