"""Singularity indicators of the 3-RRR and 3-PRRR.

- Type II (direct, "force-unconstrained"): J_x loses rank. Indicator: det of the dimensionless J_x
  whose rows are [n_iᵀ, z·(r_i × n_i)/R] (each row divided by l2_i, the rotation column by the
  platform size R = max_i |C_i − P|, the circumradius s/√3 of an equilateral platform, so every entry
  lies in [−1, 1]), and its 2-norm condition number.
- Type I (inverse): leg i's row of J_q vanishes. For a non-redundant leg the indicator is
  |λ_i|/(l1_i l2_i) = |sin| of the angle between the proximal and distal links; for a redundant leg it
  is max(|λ_i|/(l1_i l2_i), |ξ_i|/l2_i), zero only when neither the hinge nor the rail can move the
  leg's distal link along itself.

A pose is classified by thresholds stated in :class:`Thresholds`: Type II near-singular when
cond(J_x) > ``cond_max`` (or J_x exactly singular), Type I near-singular when a leg's indicator is below
``type1_min``; regular otherwise. Type II takes precedence when both hold. A pose that a leg cannot
reach is classified ``unreachable`` (its indicators are NaN).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from prrr.description.schema import Context, number
from prrr.geometry import Manipulator
from prrr.jacobians import cross2
from prrr.kinematics import LegSolution

__all__ = [
    "Thresholds",
    "Indicators",
    "indicators",
    "dimensionless_jx",
    "REGULAR",
    "TYPE_I",
    "TYPE_II",
    "UNREACHABLE",
    "CLASS_NAMES",
    "SignChanges",
    "sign_changes",
]

REGULAR, TYPE_I, TYPE_II, UNREACHABLE = 0, 1, 2, 3
CLASS_NAMES = ("regular", "type I", "type II", "unreachable")


@dataclass(frozen=True)
class Thresholds:
    """Where a pose counts as near-singular.

    Attributes:
        cond_max: Type II when cond(dimensionless J_x) exceeds this.
        type1_min: Type I when a leg's dimensionless Type I indicator falls below this.
    """

    cond_max: float = 100.0
    type1_min: float = 1e-2

    def __post_init__(self) -> None:
        field = Context()
        object.__setattr__(self, "cond_max", number(field.at("cond_max"), self.cond_max, low=1.0, strict_low=True))
        type1_min = number(field.at("type1_min"), self.type1_min, low=0.0, strict_low=True)
        if not type1_min < 1.0:
            raise field.at("type1_min").error(f"expected a number < 1.0, got {type1_min}")
        object.__setattr__(self, "type1_min", type1_min)


class Indicators(NamedTuple):
    """Singularity indicators at a batch of poses.

    Attributes:
        det: det of the dimensionless J_x, shape (...); its sign flips across a Type II locus.
        cond: 2-norm condition number of the dimensionless J_x, shape (...); inf when singular.
        type1: per-leg Type I indicator, shape (..., 3), in [0, 1].
        kind: classification, shape (...) int: 0 regular, 1 Type I, 2 Type II, 3 unreachable.
    """

    det: np.ndarray
    cond: np.ndarray
    type1: np.ndarray
    kind: np.ndarray


def dimensionless_jx(manip: Manipulator, legs: LegSolution) -> np.ndarray:
    """J_x with rows divided by l2_i and the rotation column by the platform size R = max |C_i − P|, (..., 3, 3)."""
    M = np.empty(legs.n.shape[:-2] + (3, 3))
    M[..., :2] = legs.n
    M[..., 2] = cross2(legs.r, legs.n) / manip.platform_radius
    return M


def indicators(manip: Manipulator, legs: LegSolution, thresholds: Thresholds = Thresholds()) -> Indicators:
    """Type I and Type II indicators and the classification of each pose.

    Args:
        manip: the manipulator (its redundant legs decide the Type I indicator).
        legs: from :func:`prrr.kinematics.inverse_kinematics`, batch shape (...).
        thresholds: classification thresholds.
    """
    M = dimensionless_jx(manip, legs)
    with np.errstate(all="ignore"):
        finite = np.all(np.isfinite(M), axis=(-2, -1))
        det = np.where(finite, np.linalg.det(np.where(finite[..., None, None], M, np.eye(3))), np.nan)
        sv = np.linalg.svd(np.where(finite[..., None, None], M, np.eye(3)), compute_uv=False)
        cond = np.where(sv[..., -1] > 0, sv[..., 0] / sv[..., -1], np.inf)
    cond = np.where(finite, cond, np.nan)
    sin_links = legs.n[..., 0] * np.sin(legs.theta) - legs.n[..., 1] * np.cos(legs.theta)
    u = manip.rail_directions
    along_rail = legs.n[..., 0] * u[:, 0] + legs.n[..., 1] * u[:, 1]
    type1 = np.where(manip.redundant_mask, np.maximum(np.abs(sin_links), np.abs(along_rail)), np.abs(sin_links))
    kind = np.full(det.shape, REGULAR)
    kind = np.where(np.any(type1 < thresholds.type1_min, axis=-1), TYPE_I, kind)
    kind = np.where(~(cond <= thresholds.cond_max) & finite, TYPE_II, kind)
    kind = np.where(legs.ok, kind, UNREACHABLE)
    return Indicators(det, cond, type1, kind)


class SignChanges(NamedTuple):
    """Where det J_x changes sign along a sequence of poses.

    Attributes:
        index: shape (k,) int: det changes sign between pose ``index[j]`` and ``index[j] + 1``
            (a zero or NaN det on either side is not counted as a change).
        at: shape (k,): the midpoints of the positions ``s`` of those two poses (e.g. x [m]).
    """

    index: np.ndarray
    at: np.ndarray


def sign_changes(det: np.ndarray, s: np.ndarray) -> SignChanges:
    """Sign changes of ``det`` (shape (P,)) between consecutive poses at positions ``s`` (shape (P,))."""
    det, s = np.asarray(det), np.asarray(s)
    index = np.nonzero(np.sign(det[1:]) * np.sign(det[:-1]) < 0)[0]
    return SignChanges(index, 0.5 * (s[index] + s[index + 1]))
