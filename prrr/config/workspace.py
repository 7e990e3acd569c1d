"""The ``workspace:`` section of an experiment file: the grid of poses that ``prrr workspace`` maps.

    workspace:
      x: [min, max]      # m
      y: [min, max]      # m
      step: 0.005        # m, grid spacing along x and y
      phi_deg: 0         # a number or a list of platform orientations [deg]
      warm_start: true   # neighbouring poses seed each other (false: every pose on its own, as prrr run)

The grid runs from ``min`` in steps of ``step`` up to ``max`` (included when ``max − min`` is a whole
number of steps, to 1e-9 of a step). The manipulator, load, variants, optimiser and thresholds of
the map are the experiment's; the load must have a fixed direction (a map has no motion, so
``against_motion`` means nothing there) and every variant a per-pose optimiser
(:attr:`prrr.optim.Optimiser.per_pose`: ``ga`` or ``exhaustive``; ``path`` needs an ordered
trajectory). With ``warm_start`` (the default) the experiment's optimiser runs on a coarse sub-grid and
the other poses start from their solved neighbours' rails (:func:`prrr.study.workspace.map_poses`);
without it every pose is optimised on its own, as a trajectory point of ``prrr run``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from prrr.core.validate import Context, boolean, check_keys, number, number_list, plain, show

__all__ = [
    "WorkspaceSpec",
    "parse_workspace",
    "WORKSPACE_KEYS",
    "WORKSPACE_REQUIRED",
    "DEFAULT_PHI_DEG",
    "MAX_GRID_POSES",
    "CHUNK_POSES",
]

#: The keys of the ``workspace:`` section, and those it must have.
WORKSPACE_KEYS = ("x", "y", "step", "phi_deg", "warm_start")
WORKSPACE_REQUIRED = ("x", "y", "step")
#: The orientation of a map without ``phi_deg`` [deg].
DEFAULT_PHI_DEG = 0.0

#: The most grid poses (all orientations together) one map may have: 4 million (a 2001 × 2001 grid).
MAX_GRID_POSES = 4_000_000

#: Poses per optimisation chunk of a map (:func:`prrr.study.workspace.map_poses`). The chunks are fixed by
#: the poses' order alone (never by the number of workers), and chunk c draws from its own generator
#: (:func:`prrr.optim.warm.chunk_rng`), so a map is the same bit for bit whatever the workers. The
#: memory check of an experiment file with a ``workspace:`` counts a chunk as this many trajectory points.
CHUNK_POSES = 512


@dataclass(frozen=True)
class WorkspaceSpec:
    """A grid of platform poses.

    Attributes:
        x, y: (min, max) of the grid [m].
        step: grid spacing [m].
        phi: platform orientations [rad], one map each.
        warm_start: neighbouring poses seed each other's optimisation (:func:`prrr.study.workspace.map_poses`).
    """

    x: tuple[float, float]
    y: tuple[float, float]
    step: float
    phi: tuple[float, ...]
    warm_start: bool = True

    def axis(self, which: str) -> np.ndarray:
        """Grid abscissae (``"x"``) or ordinates (``"y"``), shape (n,) [m]."""
        lo, hi = self.x if which == "x" else self.y
        n = int(math.floor((hi - lo) / self.step + 1e-9)) + 1
        return np.round(lo + self.step * np.arange(n), 12)  # 0.15, not 0.15000000000000002

    @property
    def shape(self) -> tuple[int, int, int]:
        """(n_phi, ny, nx)."""
        return len(self.phi), len(self.axis("y")), len(self.axis("x"))

    def poses(self) -> np.ndarray:
        """Every grid pose, shape (n_phi, ny, nx, 3) [m, m, rad]."""
        x, y = self.axis("x"), self.axis("y")
        P, Y, X = np.meshgrid(np.asarray(self.phi), y, x, indexing="ij")
        return np.stack([X, Y, P], axis=-1)

    @property
    def cell_area(self) -> float:
        """Area each grid pose stands for [m²]: step²."""
        return self.step**2


def _interval(ctx: Context, value: Any) -> tuple[float, float]:
    lo, hi = number_list(ctx, value, 2)
    if not lo < hi:
        raise ctx.error(f"expected [min, max] with min < max [m], got {[lo, hi]}")
    return lo, hi


def parse_workspace(ctx: Context, data: Any) -> WorkspaceSpec:
    """Check the ``workspace:`` mapping and build the :class:`WorkspaceSpec` (ConfigError at its key path)."""
    data = check_keys(ctx, data, WORKSPACE_KEYS, required=WORKSPACE_REQUIRED)
    x = _interval(ctx.at("x"), data["x"])
    y = _interval(ctx.at("y"), data["y"])
    step = number(ctx.at("step"), data["step"], low=0.0, strict_low=True)
    if step > min(x[1] - x[0], y[1] - y[0]):
        raise ctx.at("step").error(
            f"expected a step no longer than the grid's sides ({min(x[1] - x[0], y[1] - y[0]):g} m), got {step}"
        )
    raw = plain(data.get("phi_deg", DEFAULT_PHI_DEG))
    where = ctx.at("phi_deg")
    if isinstance(raw, list | tuple):
        if not raw:
            raise where.error("expected a number or a non-empty list of numbers [deg], got []")
        degrees = [number(where.at(i), v) for i, v in enumerate(raw)]
        if len(set(degrees)) != len(degrees):
            raise where.error(f"expected distinct orientations, got {show(raw)}")
    else:
        degrees = [number(where, raw, or_else="a list of numbers [deg]")]
    warm = boolean(ctx.at("warm_start"), data.get("warm_start", WorkspaceSpec.warm_start))
    spec = WorkspaceSpec(x, y, step, tuple(math.radians(d) for d in degrees), warm)
    n = math.prod(spec.shape)
    if n > MAX_GRID_POSES:
        raise ctx.at("step").error(
            f"the grid has {n} poses ({' x '.join(map(str, spec.shape))} orientations x y x x), "
            f"more than {MAX_GRID_POSES}: expected a larger step"
        )
    return spec
