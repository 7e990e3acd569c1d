"""Shared fixtures of the test suite: the paper's set-up and seeded random configurations.

Everything random goes through a seeded ``numpy.random.Generator``, so every run draws the same numbers.
"""

from __future__ import annotations

import contextlib
import itertools
import math
from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
import pytest

from prrr.core import paper
from prrr.core.geometry import Manipulator
from prrr.core.kinematics import inverse_kinematics
from prrr.core.trajectory import Trajectory
from prrr.errors import ConfigError

#: The paper's line (prrr.core.paper): x from 0.25 to 0.48 m in 1 mm steps (231 points),
#: y = 0.144 m, φ = 0, shape (231, 3) [m, m, rad].
PAPER_LINE = Trajectory.line(paper.LINE_START, paper.LINE_END, paper.LINE_STEP, paper.LINE_PHI).poses()
PAPER_X = PAPER_LINE[:, 0]
PAPER_Y = paper.LINE_START[1]
#: The paper's load: 46.46 N applied to the platform along −x [N, N, N·m].
PAPER_WRENCH = np.array(paper.WRENCH)

#: All eight working modes, written out here rather than taken from the package.
ALL_MODES = ("+++", "++-", "+-+", "+--", "-++", "-+-", "--+", "---")
#: All eight redundancy sets (subsets of {1, 2, 3}).
ALL_REDUNDANCY = tuple(c for k in range(4) for c in itertools.combinations((1, 2, 3), k))


@contextlib.contextmanager
def raises_programming_error(kind: type[Exception], match: str) -> Iterator[pytest.ExceptionInfo]:
    """``pytest.raises(kind, match=match)`` that also refuses a :class:`ConfigError` (a ValueError too): a wrong
    shape or type handed to a function is a programming error (exit 1), not the user's mistake (exit 2)."""
    with pytest.raises(kind, match=match) as info:
        yield info
    assert not isinstance(info.value, ConfigError), f"a ConfigError, expected a plain {kind.__name__}: {info.value}"


def paper_line_poses() -> np.ndarray:
    """The paper's 231 poses, shape (231, 3) [m, m, rad] (a fresh copy)."""
    return PAPER_LINE.copy()


class Configs(NamedTuple):
    """A batch of assembled configurations drawn at random.

    Attributes:
        pose: shape (n, 3) [m, m, rad]; rho: full rail vectors, shape (n, 3) [m]; theta: IK angles,
        shape (n, 3) [rad].
    """

    pose: np.ndarray
    rho: np.ndarray
    theta: np.ndarray


def own_columns(legs) -> list[tuple[str, int]]:
    """[(kind, leg index 0-based)] in the order ρ_i, θ_i for a redundant leg, θ_i otherwise (written from the
    the docs' statement of the column order, independently of prrr.core.jacobians.joint_columns)."""
    cols = []
    for i in range(3):
        if i + 1 in legs:
            cols.append(("rho", i))
        cols.append(("theta", i))
    return cols


def own_dimensionless_jx(manip: Manipulator, B: np.ndarray, C: np.ndarray, P: np.ndarray) -> np.ndarray:
    """J_x written from scratch: rows [n_i, z·((C_i − P) × n_i)/R], n_i = (C_i − B_i)/|C_i − B_i|.

    Args:
        B, C: shape (..., 3, 2) [m]; P: shape (..., 2) [m].

    Returns:
        shape (..., 3, 3), R = s/√3 the platform circumradius.
    """
    d = C - B
    n = d / np.linalg.norm(d, axis=-1, keepdims=True)
    r = C - P[..., None, :]
    M = np.empty(n.shape[:-2] + (3, 3))
    M[..., :2] = n
    M[..., 2] = (r[..., 0] * n[..., 1] - r[..., 1] * n[..., 0]) / (manip.platform_side / math.sqrt(3.0))
    return M


def sample_configs(
    manip: Manipulator, rng: np.random.Generator, n: int, spread: float = 0.06, margin: float = 0.08
) -> Configs:
    """Draw ``n`` well-conditioned assembled configurations around the base centroid.

    Poses are uniform in a square of half-width ``spread`` [m] about the centroid and φ ∈ [−0.3, 0.3] rad;
    the redundant rails are uniform within their limits (the others at 0). Kept only where every leg
    reaches and |det| of the dimensionless J_x (built here, not by the package) and the sine of every
    leg's link angle exceed ``margin``, so that finite differences are well conditioned.
    """
    centre = np.array([manip.base_side / 2.0, manip.base_side * math.sqrt(3.0) / 6.0])
    m = 40 * n
    pose = np.empty((m, 3))
    pose[:, :2] = centre + rng.uniform(-spread, spread, size=(m, 2))
    pose[:, 2] = rng.uniform(-0.3, 0.3, size=m)
    rho = np.zeros((m, 3))
    for leg in manip.redundant_legs:
        lo, hi = manip.rail_limits[leg - 1]
        rho[:, leg - 1] = rng.uniform(lo, hi, size=m)
    legs = inverse_kinematics(manip, pose, rho)
    with np.errstate(invalid="ignore"):
        det = np.linalg.det(own_dimensionless_jx(manip, legs.B, legs.C, pose[:, :2]))
        e = np.stack([np.cos(legs.theta), np.sin(legs.theta)], axis=-1)
        sin_links = np.abs(e[..., 0] * legs.n[..., 1] - e[..., 1] * legs.n[..., 0])
    good = np.all(legs.reachable, axis=-1) & (np.abs(det) > margin) & np.all(sin_links > margin, axis=-1)
    idx = np.nonzero(good)[0][:n]
    assert idx.size == n, f"only {idx.size} of {n} good configurations for {manip}"
    return Configs(pose[idx], rho[idx], legs.theta[idx])


@pytest.fixture
def rng() -> np.random.Generator:
    """A fresh, seeded generator per test."""
    return np.random.default_rng(20240515)


@pytest.fixture
def paper_manip() -> Manipulator:
    """The paper's 3-RRR (S = 0.5, s = 0.2, l1 = l2 = 0.2 m), default working mode."""
    return Manipulator(
        base_side=paper.BASE_SIDE,
        platform_side=paper.PLATFORM_SIDE,
        proximal=paper.PROXIMAL,
        distal=paper.DISTAL,
        rail_limits=paper.RAIL_LIMITS,
    )


@pytest.fixture
def paper_line() -> np.ndarray:
    """The paper's line, shape (231, 3)."""
    return paper_line_poses()
