"""Optimisers of the redundant rail positions along a trajectory, and the one registry of them.

:data:`OPTIMISERS` maps the experiment file's ``optimizer.method`` to an :class:`Optimiser`, which carries
everything the method is: its settings dataclass and their defaults, its functions, whether it treats
every pose on its own, its optional trade-off sweep and the extra keys of its settings section. The
experiment file (its methods, the ``optimizer.<name>:`` sections, the memory check), the study and the
outputs all go through the entry, so that a new method is one module and one entry here. Every entry has
one signature and one progress convention (:mod:`prrr.optim.base`):

    minimise(f, lower, upper, n_points, settings, rng, progress) -> OptimResult

with ``f`` an :data:`~prrr.optim.base.ObjectiveFn`, the rail box ``lower``/``upper`` of shape (k,) [m],
``rng`` a ``numpy.random.Generator`` (used by the GA only; the others are deterministic) and
``progress(done, total)`` a running count up to ``total(settings, k, n_points)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np

from prrr.core.validate import Context
from prrr.optim import dynamic, exhaustive, ga, path
from prrr.optim.base import RAIL_STEP, MemoryEstimate, ObjectiveFn, OptimProgress, OptimResult

__all__ = ["OPTIMISERS", "Optimiser", "Tradeoff", "Minimiser", "per_pose_methods", "timed_methods"]

#: A method's settings dataclass.
S = TypeVar("S")

Minimiser = Callable[
    [ObjectiveFn, np.ndarray, np.ndarray, int, S, np.random.Generator, OptimProgress | None], OptimResult
]
"""``minimise(f, lower, upper, n_points, settings, rng, progress) -> OptimResult`` (the module docstring)."""


@dataclass(frozen=True)
class Tradeoff(Generic[S]):
    """An optimiser's trade-off sweep: its results for several values of one setting, from one evaluation.

    Attributes:
        setting: the settings field swept (e.g. ``max_rail_step``).
        values: the values the study sweeps (the experiment's own value is added).
        run: ``run(f, lower, upper, n_points, settings, rng, progress, values) -> list[OptimResult]``,
            one result per value, in order; progress as the optimiser's.
    """

    setting: str
    values: tuple[float, ...]
    run: Callable[
        [ObjectiveFn, np.ndarray, np.ndarray, int, S, np.random.Generator, OptimProgress | None, Sequence[float]],
        list[OptimResult],
    ]


@dataclass(frozen=True)
class Optimiser(Generic[S]):
    """One optimisation method.

    Attributes:
        name: the experiment file's ``optimizer.method`` (and the name of its settings section).
        settings: the frozen settings dataclass (``optimizer.<name>:`` in the experiment file), which
            checks its own fields (:mod:`prrr.core.validate`).
        default: the settings of an experiment file that gives none.
        minimise: see the module docstring.
        total: ``total(settings, k, n_points)``, what ``progress`` counts to.
        memory: ``memory(settings, k, n_points, evaluation_bytes)``, the estimated peak
            (:class:`~prrr.optim.base.MemoryEstimate`) of what the study runs with this method.
        per_pose: it treats every trajectory point on its own (so it can map a workspace grid, and its
            rails may jump between points); False: it optimises the schedule along the ordered trajectory.
        tradeoff: an optional :class:`Tradeoff` sweep (the study then runs it instead of ``minimise``).
        keys: keys of its settings section besides the settings' fields, which ``parse`` turns into fields.
        parse: ``parse(ctx, section, n_points) -> section``: the section (a mapping of its keys, checked
            against the fields and ``keys``) with ``keys`` replaced by fields, for ``n_points`` trajectory
            points; ConfigError at ``ctx`` (the section's key path).
        rail_step: ``rail_step(settings)``, the bound [m] its schedules keep on every rail's step between
            consecutive points; None: it sets none (see :meth:`followed_step`).
        keeps_sign: its results say where no schedule within its bounds keeps the sign of det J_x
            (:attr:`~prrr.optim.base.OptimResult.sign_lost_at`).
        timed: it needs ``trajectory.timing``: its ``f`` is a :class:`prrr.optim.dynamic.TimedObjective`
            (the quasi-static objective and the timed problem), and its schedules are smooth in time.
    """

    name: str
    settings: type[S]
    default: S
    minimise: Minimiser[S]
    total: Callable[[S, int, int], int]
    memory: Callable[[S, int, int, int], MemoryEstimate]
    per_pose: bool
    tradeoff: Tradeoff[S] | None = None
    keys: tuple[str, ...] = ()
    parse: Callable[[Context, dict[str, Any], int], dict[str, Any]] | None = None
    rail_step: Callable[[S], float] | None = None
    keeps_sign: bool = False
    timed: bool = False

    def followed_step(self, settings: S) -> float:
        """The largest rail step between consecutive points [m] that a rail follows in this method's
        schedules: its own bound (``rail_step``) where it has one, else :data:`~prrr.optim.base.RAIL_STEP`.
        A sign change of det J_x across a larger step is the rails jumping, not the motion crossing."""
        return RAIL_STEP if self.rail_step is None else self.rail_step(settings)


def _path_tradeoff(
    f: ObjectiveFn,
    lower: np.ndarray,
    upper: np.ndarray,
    n_points: int,
    settings: path.PathSettings,
    rng: np.random.Generator,
    progress: OptimProgress | None,
    values: Sequence[float],
) -> list[OptimResult]:
    return path.path_sweep(f, lower, upper, n_points, settings, rng, progress, max_rail_steps=values)


def _path_rail_step(settings: path.PathSettings) -> float:
    return settings.max_rail_step


def _smooth_rail_step(settings: dynamic.DynamicSettings) -> float:
    # A schedule smooth in time never jumps: a sign change of det J_x along it is a crossing.
    return math.inf


OPTIMISERS: dict[str, Optimiser[Any]] = {
    "ga": Optimiser(
        "ga", ga.GASettings, ga.GASettings(), ga.ga_minimize, ga.progress_total, ga.memory_estimate, per_pose=True
    ),
    "exhaustive": Optimiser(
        "exhaustive",
        exhaustive.ExhaustiveSettings,
        exhaustive.ExhaustiveSettings(),
        exhaustive.exhaustive_minimize,
        exhaustive.progress_total,
        exhaustive.memory_estimate,
        per_pose=True,
    ),
    "path": Optimiser(
        "path",
        path.PathSettings,
        # A lattice spacing of 1 mm on the paper's 50 mm rails: the default bound is one lattice step.
        path.PathSettings(max_rail_step=RAIL_STEP, resolution=51),
        path.path_minimize,
        path.progress_total,
        path.memory_estimate,
        per_pose=False,
        tradeoff=Tradeoff("max_rail_step", path.TRADEOFF_STEPS, _path_tradeoff),
        keys=path.SPEED_KEYS,
        parse=path.speed_keys,
        rail_step=_path_rail_step,
        keeps_sign=True,
    ),
    "dynamic": Optimiser(
        "dynamic",
        dynamic.DynamicSettings,
        dynamic.DynamicSettings(),
        dynamic.minimise,
        dynamic.registry_total,
        dynamic.memory_estimate,
        per_pose=False,
        rail_step=_smooth_rail_step,
        timed=True,
    ),
}


def timed_methods() -> tuple[str, ...]:
    """The methods that need ``trajectory.timing`` (:attr:`Optimiser.timed`), in the registry's order."""
    return tuple(name for name, entry in OPTIMISERS.items() if entry.timed)


def per_pose_methods() -> tuple[str, ...]:
    """The methods that treat every pose on its own (:attr:`Optimiser.per_pose`), in the registry's order."""
    return tuple(name for name, entry in OPTIMISERS.items() if entry.per_pose)
