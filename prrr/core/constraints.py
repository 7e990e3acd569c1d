"""The limits of a real machine, as constraints every rail optimiser keeps (``constraints:`` section).

The ``singularity:`` section says what is *flagged*; ``constraints:`` is what the optimiser must *keep*.
Every limit is optional and none is set by default:

- ``cond_max``: cond of the dimensionless J_x (:func:`prrr.core.singularity.dimensionless_jx`) at most this;
- ``type1_min``: every leg's Type I indicator (:mod:`prrr.core.singularity`) at least this;
- ``elbow_min_deg``: the angle ψ_i between each leg's proximal and distal links (between the directions
  B_i − A_i and C_i − B_i: 0° stretched, 180° folded) within [elbow_min, 180° − elbow_min], for every leg,
  i.e. |sin ψ_i| ≥ sin(elbow_min);
- ``torque_max`` [N·m]: |τ_i| at most this (one number, or one per leg);
- ``rail_force_max`` [N]: |f_i| at most this on the actuated rails (one number, or one per leg);
- ``link_clearance_min`` [m]: the least distance between the links of different legs, and between the
  links and the platform's edges (:mod:`prrr.core.clearance`: the links in one layer, as centre lines),
  at least this; 0 keeps them from meeting at all;
- ``rail_speed_max`` [m/s] and ``rail_accel_max`` [m/s²]: |ρ̇_i| and |ρ̈_i| of the actuated rails at most
  this (one number, or one per leg). Rates exist only in time: these two need ``trajectory.timing`` and
  are judged on the timed schedule (:mod:`prrr.study.timed`; the ``dynamic`` method keeps them at every
  instant, :mod:`prrr.optim.dynamic_terms`); they are not pose limits (:data:`CONSTRAINT_NAMES`), so a
  quasi-static optimiser cannot keep them and the study reports where a schedule breaks them. With timing,
  ``torque_max`` and ``rail_force_max`` also apply to the efforts with inertia.

Violation: each limit's normalised excess, summed over limits and legs (0 where every limit holds):
max(0, cond/cond_max − 1), max(0, 1 − type1_i/type1_min), max(0, 1 − |sin ψ_i|/sin(elbow_min)),
max(0, |τ_i|/τ_max,i − 1), max(0, |f_i|/f_max,i − 1), max(0, 1 − d/d_min) of the clearance d (one
number per pose; for d_min = 0 its limit, 1 where the links meet and 0 elsewhere:
:func:`clearance_excess`). A pose is *feasible* where it is 0.

Here through the analytic core (:func:`violation`, what the study reports); the optimisers' fused kernels
compute the same number in the objective's own pass (:mod:`prrr.core.objective`).

Ranking: an optimiser ranks candidates by one number, :func:`ranked`: the objective where feasible, else
:data:`INFEASIBLE_BASE` · (1 + violation) (capped), which is above any feasible objective, so a feasible
candidate beats an infeasible one, between infeasible ones the smaller violation wins and between
feasible ones the objective, and ``inf`` (unreachable, exactly singular) stays the worst of all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from prrr.core.clearance import link_clearance
from prrr.core.geometry import Manipulator
from prrr.core.kinematics import LegSolution
from prrr.core.singularity import Indicators
from prrr.core.statics import Efforts
from prrr.core.validate import Context, number, number_list, show

__all__ = [
    "Constraints",
    "Violations",
    "violation",
    "clearance_excess",
    "rate_excess",
    "merged",
    "ranked",
    "INFEASIBLE_BASE",
    "VIOLATION_CAP",
    "CONSTRAINT_NAMES",
    "RATE_LIMIT_NAMES",
]

#: The ranking of an infeasible candidate starts here (above any feasible objective: τᵀτ is at most ~1e26
#: N²·m² before J_x counts as exactly singular).
INFEASIBLE_BASE = 1e290
#: Violations above this rank alike (so that a sum over 10⁶ points stays finite).
VIOLATION_CAP = 1e6
CONSTRAINT_NAMES = ("cond_max", "type1_min", "elbow_min_deg", "torque_max", "rail_force_max", "link_clearance_min")
#: The limits on the rails' rates (module docstring): of a timed schedule, not of a pose.
RATE_LIMIT_NAMES = ("rail_speed_max", "rail_accel_max")


def _per_leg(field: Context, value: object) -> tuple[float, float, float] | None:
    if value is None:
        return None
    if isinstance(value, list | tuple):
        if len(value) != 3:
            raise field.error(f"expected one number or a list of three (one per leg), got {show(list(value))}")
        a, b, c = number_list(field, list(value), 3, low=0.0, strict_low=True)
        return a, b, c
    v = number(field, value, low=0.0, strict_low=True, or_else="a list of 3 numbers (one per leg)")
    return (v, v, v)


@dataclass(frozen=True)
class Constraints:
    """The limits an optimiser keeps (see the module docstring); None: no such limit.

    Attributes:
        cond_max: > 1. type1_min: in (0, 1). elbow_min_deg: in (0, 90) [deg].
        torque_max: [N·m] and rail_force_max [N]: > 0, one number (as three) or three, per leg.
        link_clearance_min: >= 0 [m].
        rail_speed_max: [m/s] and rail_accel_max [m/s²]: > 0, one number (as three) or three, per leg.
    """

    cond_max: float | None = None
    type1_min: float | None = None
    elbow_min_deg: float | None = None
    torque_max: float | tuple[float, ...] | None = None
    rail_force_max: float | tuple[float, ...] | None = None
    link_clearance_min: float | None = None
    rail_speed_max: float | tuple[float, ...] | None = None
    rail_accel_max: float | tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        field = Context()
        if self.cond_max is not None:
            object.__setattr__(self, "cond_max", number(field.at("cond_max"), self.cond_max, low=1.0, strict_low=True))
        for key in ("type1_min", "elbow_min_deg"):
            value = getattr(self, key)
            if value is None:
                continue
            high = 1.0 if key == "type1_min" else 90.0
            v = number(field.at(key), value, low=0.0, strict_low=True)
            if not v < high:
                raise field.at(key).error(f"expected a number in (0, {high:g}), got {v}")
            object.__setattr__(self, key, v)
        for key in ("torque_max", "rail_force_max", *RATE_LIMIT_NAMES):
            object.__setattr__(self, key, _per_leg(field.at(key), getattr(self, key)))
        if self.link_clearance_min is not None:
            key = "link_clearance_min"
            object.__setattr__(self, key, number(field.at(key), self.link_clearance_min, low=0.0))

    @property
    def any(self) -> bool:
        """Some limit is set."""
        return any(getattr(self, k) is not None for k in CONSTRAINT_NAMES)

    @property
    def rates_any(self) -> bool:
        """Some limit on the rails' rates is set (:data:`RATE_LIMIT_NAMES`)."""
        return any(getattr(self, k) is not None for k in RATE_LIMIT_NAMES)

    @property
    def sin_elbow_min(self) -> float | None:
        """sin(elbow_min) (the bound on |sin ψ_i|), or None."""
        return None if self.elbow_min_deg is None else math.sin(math.radians(self.elbow_min_deg))


class Violations(NamedTuple):
    """Normalised excess of each limit at a batch of poses (0 where it holds; NaN where undefined).

    Attributes:
        parts: mapping of limit name (:data:`CONSTRAINT_NAMES`, only the limits set) to its excess
            summed over legs, shape (...).
        total: their sum, shape (...); inf where the pose is unreachable or exactly singular.
    """

    parts: dict
    total: np.ndarray

    @property
    def feasible(self) -> np.ndarray:
        """Every limit holds, shape (...) bool."""
        return self.total == 0.0

    def binding(self) -> np.ndarray:
        """Per pose the name of the limit with the largest excess ('' where feasible), shape (...) str."""
        names = list(self.parts)
        if not names:
            return np.full(np.shape(self.total), "", dtype=object)
        stack = np.stack([np.nan_to_num(self.parts[k], nan=np.inf) for k in names], axis=-1)
        out = np.array(names, dtype=object)[np.argmax(stack, axis=-1)]
        return np.where(self.feasible, "", out)


def violation(manip: Manipulator, legs: LegSolution, eff: Efforts, ind: Indicators, limits: Constraints) -> Violations:
    """The normalised violation of ``limits`` by given kinematics, efforts and indicators, batch shape (...)."""
    parts: dict[str, np.ndarray] = {}
    with np.errstate(all="ignore"):
        if limits.cond_max is not None:
            parts["cond_max"] = np.maximum(0.0, ind.cond / limits.cond_max - 1.0)
        if limits.type1_min is not None:
            parts["type1_min"] = np.sum(np.maximum(0.0, 1.0 - ind.type1 / limits.type1_min), axis=-1)
        if limits.elbow_min_deg is not None:
            e = (legs.B - legs.A) / manip.l1[:, None]
            sin_psi = np.abs(e[..., 0] * legs.n[..., 1] - e[..., 1] * legs.n[..., 0])
            parts["elbow_min_deg"] = np.sum(np.maximum(0.0, 1.0 - sin_psi / limits.sin_elbow_min), axis=-1)
        if limits.torque_max is not None:
            parts["torque_max"] = np.sum(np.maximum(0.0, np.abs(eff.tau) / np.array(limits.torque_max) - 1.0), axis=-1)
        if limits.rail_force_max is not None:
            excess = np.maximum(0.0, np.abs(eff.force) / np.array(limits.rail_force_max) - 1.0)
            parts["rail_force_max"] = np.sum(np.where(manip.redundant_mask, excess, 0.0), axis=-1)
        if limits.link_clearance_min is not None:
            parts["link_clearance_min"] = clearance_excess(link_clearance(manip, legs), limits.link_clearance_min)
        total = np.zeros(np.shape(ind.det))
        for v in parts.values():
            total = total + v
    bad = eff.singular | eff.unreachable
    return Violations(parts, np.where(bad | ~np.isfinite(total), np.inf, total))


def rate_excess(
    manip: Manipulator, rho_dot: np.ndarray, rho_ddot: np.ndarray, limits: Constraints
) -> dict[str, np.ndarray]:
    """The normalised excess of the rate limits (:data:`RATE_LIMIT_NAMES`, only those set) of a timed schedule.

    Args:
        rho_dot, rho_ddot: full rail rates and accelerations, shape (..., 3) [m/s, m/s²]; the legs without
            an actuated rail are not counted.

    Returns:
        name → Σ over the actuated rails of max(0, |ρ̇_i|/v_max,i − 1) (and of ρ̈ by a_max), shape (...).
    """
    parts: dict[str, np.ndarray] = {}
    for name, rate in (("rail_speed_max", rho_dot), ("rail_accel_max", rho_ddot)):
        bound = getattr(limits, name)
        if bound is not None:
            excess = np.maximum(0.0, np.abs(rate) / np.array(bound) - 1.0)
            parts[name] = np.sum(np.where(manip.redundant_mask, excess, 0.0), axis=-1)
    return parts


def merged(found: Violations, extra: dict[str, np.ndarray]) -> Violations:
    """``found`` with the further limits ``extra`` (name → excess, the same batch shape) added to its parts
    and total (inf stays inf)."""
    parts = {**found.parts, **extra}
    total = found.total
    for v in extra.values():
        total = total + v
    return Violations(parts, total)


def clearance_excess(distance: np.ndarray, limit: float) -> np.ndarray:
    """The normalised excess of ``link_clearance_min`` = ``limit`` [m] at clearances ``distance`` [m], shape (...).

    max(0, 1 − d/limit); for a limit of 0 its limit as the limit goes to 0: 1 where the links meet (d = 0),
    0 where they are apart (1 − sign d). NaN where d is.
    """
    distance = np.asarray(distance)
    if limit > 0.0:
        return np.maximum(0.0, 1.0 - distance * (1.0 / limit))
    return 1.0 - np.sign(distance)


def ranked(value: np.ndarray, total_violation: np.ndarray) -> np.ndarray:
    """The one number the optimisers rank by (module docstring): ``value`` where the violation is 0."""
    with np.errstate(all="ignore"):
        penalty = INFEASIBLE_BASE * (1.0 + np.minimum(total_violation, VIOLATION_CAP))
    return np.where(total_violation > 0.0, np.where(np.isfinite(value), penalty, np.inf), value)
