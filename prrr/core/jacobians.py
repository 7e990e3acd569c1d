"""Jacobians of the 3-RRR and 3-PRRR, Eqs. (6) and (10)–(12) of the paper, corrected (docs/conventions.md).

Differentiating the loop closures f_i = ½(|C_i − B_i|² − l2_i²) = 0 in time gives

    J_x·ẋ + J_q·q̇ = 0,   ẋ = [ẋ, ẏ, φ̇],

with row i of J_x = [l2_i n_iᵀ, l2_i z·(r_i × n_i)] and, in row i of J_q, λ_i = l1_i l2_i n_iᵀ[sin θ_i,
−cos θ_i] in the column of θ_i and ξ_i = −l2_i n_iᵀ[cos α_i, sin α_i] in the column of ρ_i. The
columns of J_q run leg by leg: ρ_i then θ_i for a redundant leg, θ_i alone otherwise. The overall
Jacobian J = −J_x⁻¹ J_q maps joint rates to the platform twist, ẋ = J q̇.

Homogenisation by a characteristic length L (optional) measures the platform rotation as L·φ and
the joint angles as L·θ, so that every coordinate is a length: the φ column of J_x and the θ columns
of J_q are divided by L.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from prrr.core.geometry import Manipulator
from prrr.core.kinematics import LegSolution

__all__ = ["Jacobians", "jacobians", "joint_columns", "cross2", "SINGULAR_DET"]

#: |det| of the dimensionless J_x (rows divided by l2_i, rotation column by the platform size R = max |C_i − P|)
#: at or below which a pose counts as exactly Type II singular: J and the efforts are NaN there.
SINGULAR_DET = 1e-12


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z component of the planar cross product a × b, shape (...)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


class Jacobians(NamedTuple):
    """Jacobian matrices and their entries at a batch of configurations.

    Attributes:
        Jx: shape (..., 3, 3): rows [l2 nᵀ, l2 z·(r × n)].
        Jq: shape (..., 3, m), m = 3 + k, columns leg by leg (ρ_i, θ_i) or (θ_i).
        J: shape (..., 3, m): −Jx⁻¹ Jq (NaN where Jx is exactly singular, see :data:`SINGULAR_DET`).
        lam: λ_i, shape (..., 3) [m²].
        xi: ξ_i, shape (..., 3) [m] (computed for every leg; only redundant legs use it).
    """

    Jx: np.ndarray
    Jq: np.ndarray
    J: np.ndarray
    lam: np.ndarray
    xi: np.ndarray


def joint_columns(manip: Manipulator) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Names and positions of the joint-rate columns.

    Returns:
        (names, theta_cols, rho_cols): names like ``["rho1", "theta1", "theta2", "theta3"]``;
        ``theta_cols`` shape (3,) the column of each θ_i; ``rho_cols`` shape (k,) the column of
        each redundant ρ_i, in the order of ``manip.redundant_legs``.
    """
    names: list[str] = []
    theta_cols, rho_cols = [], []
    for i in range(3):
        if i + 1 in manip.redundant_legs:
            rho_cols.append(len(names))
            names.append(f"rho{i + 1}")
        theta_cols.append(len(names))
        names.append(f"theta{i + 1}")
    return names, np.array(theta_cols), np.array(rho_cols, dtype=int)


def jacobians(manip: Manipulator, legs: LegSolution, length: float | None = None) -> Jacobians:
    """J_x, J_q and J at the configurations of an inverse-kinematic solution.

    Args:
        manip: the manipulator.
        legs: from :func:`prrr.core.kinematics.inverse_kinematics`, batch shape (...).
        length: characteristic length L [m] for homogenisation, or ``None`` for SI entries.

    Returns:
        :class:`Jacobians` with batch shape (...).
    """
    l1, l2 = manip.l1, manip.l2
    n, r, theta = legs.n, legs.r, legs.theta
    Jx = np.empty(n.shape[:-2] + (3, 3))
    Jx[..., :2] = l2[:, None] * n
    Jx[..., 2] = l2 * cross2(r, n)
    lam = l1 * l2 * (n[..., 0] * np.sin(theta) - n[..., 1] * np.cos(theta))
    u = manip.rail_directions
    xi = -l2 * (n[..., 0] * u[:, 0] + n[..., 1] * u[:, 1])
    _, theta_cols, rho_cols = joint_columns(manip)
    m = 3 + manip.dokr
    Jq = np.zeros(n.shape[:-2] + (3, m))
    rows = np.arange(3)
    Jq[..., rows, theta_cols] = lam
    ridx = manip.redundant_index
    if ridx.size:
        Jq[..., ridx, rho_cols] = xi[..., ridx]
    if length is not None:
        Jx[..., 2] /= length
        Jq[..., rows, theta_cols] /= length
    with np.errstate(all="ignore"):
        scale = np.prod(l2) * (manip.platform_radius if length is None else manip.platform_radius / length)
        det = np.linalg.det(np.nan_to_num(Jx)) / scale
        ok = np.all(np.isfinite(Jx), axis=(-2, -1)) & (np.abs(det) > SINGULAR_DET)
        safe = np.where(ok[..., None, None], Jx, np.eye(3))
        J = -np.linalg.solve(safe, Jq)
    J = np.where(ok[..., None, None], J, np.nan)
    return Jacobians(Jx, Jq, J, lam, xi)
