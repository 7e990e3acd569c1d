"""What every rail optimiser takes and returns.

An optimiser sees the problem only through an :data:`ObjectiveFn`: it knows nothing of the
mechanism. ``f(rho, idx)`` evaluates the objective of candidate rail positions ``rho`` of shape
(P', N, k) [m] (N candidates at each of P' trajectory points, k redundant rails) at the trajectory
points ``idx`` (int array of shape (P',)) and returns shape (P', N); ``inf`` marks an infeasible
candidate (unreachable or singular). Optimisers may call it with any subset of points and any N, so
that they can chunk to bound memory.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

__all__ = ["ObjectiveFn", "OptimResult", "rail_objective"]

ObjectiveFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


class OptimResult(NamedTuple):
    """Optimised rail positions along the trajectory.

    Attributes:
        rho: best rail positions, shape (P, k) [m].
        value: objective there, shape (P,).
        evaluations: objective evaluations spent (candidates × points).
        iterations: generations (GA), refinement rounds (exhaustive) or DP stages (path).
    """

    rho: np.ndarray
    value: np.ndarray
    evaluations: int
    iterations: int


def rail_objective(
    manip, poses: np.ndarray, wrench: np.ndarray, kind: str = "revolute", length: float = 0.2
) -> ObjectiveFn:
    """The objective of the paper (Eq. 15) over a trajectory, as an :data:`ObjectiveFn`.

    Args:
        manip: a :class:`prrr.geometry.Manipulator` with k ≥ 0 redundant legs.
        poses: trajectory poses, shape (P, 3) [m, m, rad].
        wrench: applied wrench per point, shape (P, 3) or (3,) [N, N, N·m].
        kind: ``revolute`` or ``all`` (see :mod:`prrr.statics`).
        length: characteristic length for ``all`` [m].
    """
    from prrr.statics import objective_values

    poses = np.asarray(poses, dtype=float)
    wrench = np.broadcast_to(np.asarray(wrench, dtype=float), poses.shape)

    def f(rho: np.ndarray, idx: np.ndarray) -> np.ndarray:
        idx = np.asarray(idx)
        full = manip.full_rho(rho)  # (P', N, 3)
        return objective_values(manip, poses[idx][:, None, :], full, wrench[idx][:, None, :], kind, length)

    return f
