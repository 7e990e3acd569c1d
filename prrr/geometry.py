"""The manipulator description: a frozen dataclass that checks itself.

Conventions (see ``../shared/paper/NOTES.md`` and README.md):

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

from prrr.errors import ConfigError

__all__ = ["Manipulator", "DEFAULT_WORKING_MODE", "WORKING_MODES"]

#: The 3-RRR working mode that meets Type II singularities from x ≈ 0.405 m on the paper's line,
#: as the paper reports; see README.md ("Which working mode") and tests/test_working_mode.py.
DEFAULT_WORKING_MODE = "+++"

#: All eight working modes, in a fixed order.
WORKING_MODES = tuple(a + b + c for a in "+-" for b in "+-" for c in "+-")


def _three_positive(name: str, value: Any) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ConfigError(f"{name} must be a number or a list of three numbers, got {value!r}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ConfigError(f"{name} must be positive and finite [m], got {arr.tolist()}")
    return tuple(float(v) for v in arr)  # type: ignore[return-value]


@dataclass(frozen=True)
class Manipulator:
    """A 3-RRR or 3-PRRR planar parallel manipulator.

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

    base_side: float = 0.5
    platform_side: float = 0.2
    proximal: Any = 0.2
    distal: Any = 0.2
    rail_angles: Any = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)
    rail_limits: Any = (0.05, 0.10)
    redundant_legs: Any = ()
    working_mode: str = DEFAULT_WORKING_MODE

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        for name in ("base_side", "platform_side"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConfigError(f"{name} must be a number [m], got {value!r}")
            if not math.isfinite(value) or value <= 0:
                raise ConfigError(f"{name} must be positive and finite [m], got {value!r}")
            put(name, float(value))
        put("proximal", _three_positive("proximal", self.proximal))
        put("distal", _three_positive("distal", self.distal))

        angles = np.asarray(self.rail_angles, dtype=float)
        if angles.shape != (3,) or not np.all(np.isfinite(angles)):
            raise ConfigError(f"rail_angles must be three finite angles [rad], got {self.rail_angles!r}")
        put("rail_angles", tuple(float(a) for a in angles))

        limits = np.asarray(self.rail_limits, dtype=float)
        if limits.shape == (2,):
            limits = np.tile(limits, (3, 1))
        if limits.shape != (3, 2) or not np.all(np.isfinite(limits)):
            raise ConfigError(
                f"rail_limits must be one pair (rho_min, rho_max) or three pairs [m], got {self.rail_limits!r}"
            )
        for i, (lo, hi) in enumerate(limits):
            if lo > hi:
                raise ConfigError(f"rail_limits of leg {i + 1} must satisfy rho_min <= rho_max, got ({lo}, {hi})")
            if lo < 0 or hi > self.base_side:
                raise ConfigError(
                    f"rail_limits of leg {i + 1} must lie on the base side, within [0, {self.base_side}] m, "
                    f"got ({lo}, {hi})"
                )
        put("rail_limits", tuple((float(lo), float(hi)) for lo, hi in limits))

        legs = self.redundant_legs
        try:
            legs_t = tuple(sorted(int(v) for v in legs))
        except (TypeError, ValueError):
            raise ConfigError(f"redundant_legs must be a list of leg numbers 1, 2, 3, got {legs!r}") from None
        if any(isinstance(v, bool) or int(v) != v for v in legs) or any(v not in (1, 2, 3) for v in legs_t):
            raise ConfigError(f"redundant_legs must be a subset of {{1, 2, 3}}, got {legs!r}")
        if len(set(legs_t)) != len(legs_t):
            raise ConfigError(f"redundant_legs lists a leg twice: {legs!r}")
        put("redundant_legs", legs_t)

        if (
            not isinstance(self.working_mode, str)
            or len(self.working_mode) != 3
            or set(self.working_mode)
            - {
                "+",
                "-",
            }
        ):
            raise ConfigError(
                f"working_mode must be three characters of '+' or '-' (one per leg), e.g. '+++', "
                f"got {self.working_mode!r}"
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
