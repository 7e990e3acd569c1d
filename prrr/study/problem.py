"""The rail problem of a variant at a batch of poses, built in one place for every caller.

:func:`rail_problem` gives what a variant's optimiser minimises at some poses: the variant's objective
with its constraints (ranked feasibility first, :func:`prrr.core.objective.fast_rail_objective`), the box of its
redundant rails, and its method's registry entry (:data:`prrr.optim.OPTIMISERS`) and settings. The study
(:func:`prrr.study.variant.optimise_rails`) and the workspace maps (:mod:`prrr.study.workspace`) both solve it, so that
a pose of a map is the same problem as a point of a study.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from prrr.config.experiment import Variant
from prrr.core.objective import fast_rail_objective
from prrr.optim import Optimiser
from prrr.optim.base import OptimProgress, OptimResult, SignedObjectiveFn
from prrr.optim.dynamic import TimedObjective
from prrr.study.timed import Timed, timed_problem

__all__ = ["RailProblem", "rail_problem", "static_objective"]


class RailProblem(NamedTuple):
    """One variant's rail optimisation at P poses (each a trajectory point of its optimiser).

    Attributes:
        f: the objective (:class:`prrr.optim.base.SignedObjectiveFn`: with the sign of det J_x), the
            variant's constraints ranked in.
        lower, upper: the box of the redundant rails, shape (k,) [m].
        n_points: P.
        entry: the registry entry of the variant's method; settings: its settings.
        seed: the variant's ``optimizer.seed``.
    """

    f: SignedObjectiveFn
    lower: np.ndarray
    upper: np.ndarray
    n_points: int
    entry: Optimiser[Any]
    settings: object
    seed: int

    def minimise(self, rng: np.random.Generator, progress: OptimProgress | None = None) -> OptimResult:
        """The method's ``minimise`` on this problem (see :mod:`prrr.optim`)."""
        return self.entry.minimise(self.f, self.lower, self.upper, self.n_points, self.settings, rng, progress)


def rail_problem(variant: Variant, poses: np.ndarray, wrench: np.ndarray, timed: Timed | None = None) -> RailProblem:
    """The rail problem of ``variant`` at ``poses`` (shape (P, 3) [m, m, rad]) under ``wrench`` ((3,) or (P, 3)).

    A method that needs the timing (:attr:`prrr.optim.Optimiser.timed`) gets its objective with the timed
    problem (:class:`prrr.optim.dynamic.TimedObjective`) from ``timed`` (the experiment's; the parser
    refuses such a method without ``trajectory.timing``).
    """
    manip, spec = variant.manipulator, variant.optimizer
    f: SignedObjectiveFn = static_objective(variant, poses, wrench)
    k = manip.redundant_index
    entry = spec.entry
    if entry.timed:
        if timed is None:
            raise ValueError(f"{variant.name}: the {spec.method} method needs the experiment's timing")
        f = TimedObjective(f, timed_problem(variant, timed, poses, wrench))
    return RailProblem(f, manip.rho_lower[k], manip.rho_upper[k], len(poses), entry, spec.settings, spec.seed)


def static_objective(variant: Variant, poses: np.ndarray, wrench: np.ndarray) -> SignedObjectiveFn:
    """The variant's quasi-static objective at ``poses`` (P, 3) under ``wrench``, its constraints ranked in."""
    spec = variant.optimizer
    return fast_rail_objective(
        variant.manipulator, poses, wrench, spec.objective, spec.characteristic_length, variant.constraints
    )
