"""Maps of a variant over a grid of platform poses, with the rails optimised at every pose (``prrr workspace``).

:func:`map_poses` / :func:`workspace_maps`: per variant and pose, reachability over the rail box, the rails
chosen there (each pose the study's rail problem, :func:`prrr.study.problem.rail_problem`, its constraints
kept; on a grid by default the warm-started search of :mod:`prrr.optim.warm`) and what they give;
:func:`areas` sums them into areas. The chunks of a map run on an executor (:mod:`prrr.study.executor`)
and the map is the same bit for bit whatever it is. The workspace at fixed rails (the study's figure) is
:func:`prrr.core.workspace.workspace_grid`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from prrr.config.experiment import Experiment, Variant, check_map_memory
from prrr.config.workspace import CHUNK_POSES, WorkspaceSpec
from prrr.core.constraints import violation
from prrr.core.geometry import Manipulator
from prrr.core.kinematics import inverse_kinematics
from prrr.core.objective import objective_of
from prrr.core.reach import reachable_somewhere
from prrr.core.singularity import TYPE_I, TYPE_II, Thresholds, indicators
from prrr.core.statics import efforts
from prrr.errors import ConfigError
from prrr.optim import per_pose_methods
from prrr.optim.warm import WARM, PoseCount, RailsFound, Runner, chunk_rng, here, warm_search
from prrr.progress import Progress, Tick, stage
from prrr.study.executor import Executor
from prrr.study.problem import RailProblem, rail_problem

__all__ = [
    "PoseMap",
    "VariantPoses",
    "WorkspaceMaps",
    "Areas",
    "MapEstimate",
    "SAMPLE_SIDE",
    "ESTIMATE_POSES",
    "map_poses",
    "map_estimate",
    "workspace_maps",
    "areas",
]

#: A map's time is estimated (:func:`map_estimate`) from a block of SAMPLE_SIDE × SAMPLE_SIDE of its poses
#: (four level-0 strides of the warm search each way: its levels in their proportions), mapped and timed
#: in this process first, when the map has ESTIMATE_POSES reachable poses or more: the sample then costs
#: at most 1/64 of the map.
SAMPLE_SIDE = 32
ESTIMATE_POSES = 64 * SAMPLE_SIDE**2


class PoseMap(NamedTuple):
    """One variant at a batch of poses, its redundant rails optimised at each (G poses, flattened).

    Entries where the pose is unreachable, or where the optimiser found no rails that reach it (and are
    regular), are NaN (``reachable``/``found``/``feasible``/``near_singular`` are False there). Where rails
    were found but they break a constraint (``feasible`` False), the entries are those of the
    least-violating rails found, as in a study.

    Attributes:
        name: the variant's name.
        poses: shape (G, 3) [m, m, rad].
        reachable: some rails in the box reach the pose in the working mode (for a 3-RRR: at ρ = 0),
            exactly (:func:`prrr.core.reach.reachable_somewhere`), shape (G,) bool.
        rho: the chosen full rail vector, shape (G, 3) [m] (0 for a leg without a rail).
        tau: revolute torques, shape (G, 3) [N·m]; force: prismatic forces, shape (G, 3) [N].
        objective: the experiment's objective there, shape (G,) [N²·m²].
        cond: cond of the dimensionless J_x, shape (G,); type1: Type I indicators, shape (G, 3).
        near_singular: Type I or Type II near-singular by the experiment's thresholds, shape (G,) bool.
        found: the optimiser found rails that reach the pose with a finite objective, shape (G,) bool.
        feasible: found, and the rails keep every constraint of the variant
            (:func:`prrr.core.constraints.violation` at the chosen rails is 0), shape (G,) bool.
        violation: that total normalised violation, shape (G,) (0 where feasible; NaN where not found).
        binding: per pose the limit exceeded most ('' where feasible or not found), shape (G,) str.
        evaluations: objective evaluations spent by the optimiser; seconds: wall time of the map [s].
    """

    name: str
    poses: np.ndarray
    reachable: np.ndarray
    rho: np.ndarray
    tau: np.ndarray
    force: np.ndarray
    objective: np.ndarray
    cond: np.ndarray
    type1: np.ndarray
    near_singular: np.ndarray
    found: np.ndarray
    feasible: np.ndarray
    violation: np.ndarray
    binding: np.ndarray
    evaluations: int
    seconds: float

    def singularity_free(self, cond_max: float) -> np.ndarray:
        """Feasible with cond J_x ≤ ``cond_max`` at the chosen rails, shape (G,) bool."""
        with np.errstate(invalid="ignore"):
            return self.feasible & (self.cond <= cond_max)


@dataclass(frozen=True)
class VariantPoses:
    """One variant's rail problem at any poses under one wrench (:class:`prrr.optim.warm.PoseProblems`);
    it pickles, so that a map's jobs carry it to the workers.

    Attributes:
        variant: the variant; wrench: the applied wrench, shape (3,) [N, N, N·m].
    """

    variant: Variant
    wrench: np.ndarray

    @property
    def manipulator(self) -> Manipulator:
        return self.variant.manipulator

    def at(self, poses: np.ndarray) -> RailProblem:
        """The study's rail problem at ``poses``, shape (P, 3) [m, m, rad]."""
        return rail_problem(self.variant, poses, self.wrench)


def _optimise_chunk(problems: VariantPoses, poses: np.ndarray, chunk: int) -> RailsFound:
    """A job of a map without warm starts: the variant's optimiser over chunk ``chunk`` of the poses, each
    pose a trajectory point."""
    problem = problems.at(poses)
    res = problem.minimise(chunk_rng(problem.seed, chunk))
    return RailsFound(res.rho, res.value, res.evaluations)


def map_poses(
    variant: Variant,
    poses: np.ndarray,
    wrench: np.ndarray,
    thresholds: Thresholds | None = None,
    executor: Executor | None = None,
    chunk: int | None = None,
    progress: Tick | None = None,
    warm_start: bool = False,
) -> PoseMap:
    """Reachability, optimal rails and what they give, for one variant at every pose of a batch.

    Without ``warm_start``, each pose is optimised as a trajectory point of the variant's optimiser (its
    rail problem, :func:`prrr.study.problem.rail_problem`: the same objective, constraints, settings and
    memory rules as ``prrr run``), in fixed chunks of ``chunk`` reachable poses (chunk c drawing from
    :func:`prrr.optim.warm.chunk_rng`).

    With ``warm_start``, ``poses`` is a grid (n_phi, ny, nx, 3) and neighbouring poses help each other,
    level by level, by :func:`prrr.optim.warm.warm_search` (the variant's optimiser on a coarse sub-grid,
    the other poses polished from their solved neighbours' rails).

    Either way the chunks run on ``executor`` and the map is the same bit for bit whatever it is and
    however many workers it has; the efforts, objective, indicators and constraint violation at the chosen
    rails come from the analytic core, as in the study.

    Args:
        variant: the variant (a per-pose optimiser: ``ga`` or ``exhaustive``; any for a 3-RRR).
        poses: shape (G, 3) [m, m, rad], or with ``warm_start`` a grid (n_phi, ny, nx, 3) (rows along y,
            columns along x); wrench: applied wrench, shape (3,) [N, N, N·m].
        thresholds: near-singularity thresholds (None: the defaults).
        executor: where the chunks run (None: in this process).
        chunk: reachable poses per optimisation chunk (None: :data:`~prrr.config.workspace.CHUNK_POSES`,
            with warm starts :attr:`prrr.optim.warm.WarmSettings.warm_chunk`).
        progress: ``progress(done, total)`` in poses.
        warm_start: use the grid's neighbours (above).

    Raises:
        ConfigError: a redundant variant whose method is not per pose; warm starts without a grid.
    """
    t0 = time.perf_counter()
    manip = variant.manipulator
    poses = np.asarray(poses, dtype=float)
    if warm_start and poses.ndim != 4:
        raise ConfigError(f"a warm-started map needs a grid of poses (n_phi, ny, nx, 3), got shape {poses.shape}")
    grid, flat = poses, poses.reshape(-1, 3)
    wrench = np.asarray(wrench, dtype=float)
    G = len(flat)
    reachable = np.all(reachable_somewhere(manip, flat), axis=-1)
    rho = np.full((G, 3), np.nan)
    evaluations = 0
    idx = np.flatnonzero(reachable)
    count = PoseCount(G - len(idx), G, progress)
    run: Runner = here if executor is None else executor.map
    if not manip.dokr:
        rho[idx] = 0.0
        count.add(len(idx))
    else:
        if not variant.optimizer.entry.per_pose:
            raise ConfigError(
                f"variant {variant.name!r}: a workspace map optimises each pose on its own; "
                f"expected a method in {per_pose_methods()}, got {variant.optimizer.method!r}"
            )
        count.add(0)
        problems = VariantPoses(variant, wrench)
        if warm_start:
            shape = grid.shape[:-1]
            found = warm_search(problems, grid, reachable.reshape(shape), run, chunk, progress, WARM)
        else:
            found = _per_pose(problems, flat, idx, run, CHUNK_POSES if chunk is None else chunk, count)
        good = np.isfinite(found.value)
        rho[good] = manip.full_rho(found.rho[good])
        evaluations = found.evaluations
    return _pose_map(variant, flat, reachable, rho, wrench, thresholds, evaluations, t0)


def _per_pose(
    problems: VariantPoses, poses: np.ndarray, idx: np.ndarray, run: Runner, size: int, count: PoseCount
) -> RailsFound:
    """The variant's optimiser at the poses ``idx`` of ``poses`` (G, 3), in chunks of ``size`` (each a job,
    its poses counted as it comes back); rails (G, k) [m], NaN elsewhere."""
    starts = range(0, len(idx), size)
    jobs = [(problems, poses[idx[s : s + size]], c) for c, s in enumerate(starts)]
    rho, value = np.full((len(poses), problems.manipulator.dokr), np.nan), np.full(len(poses), np.inf)
    evaluations = 0
    for s, part in zip(starts, run(_optimise_chunk, jobs), strict=True):
        rho[idx[s : s + size]], value[idx[s : s + size]] = part.rho, part.value
        evaluations += part.evaluations
        count.add(len(part.value))
    return RailsFound(rho, value, evaluations)


def _pose_map(
    variant: Variant,
    poses: np.ndarray,
    reachable: np.ndarray,
    rho: np.ndarray,
    wrench: np.ndarray,
    thresholds: Thresholds | None,
    evaluations: int,
    t0: float,
) -> PoseMap:
    """The :class:`PoseMap` of the chosen full rails ``rho`` (G, 3) [m] (NaN: none) at ``poses`` (G, 3),
    from the analytic core; ``t0`` the map's start (``time.perf_counter``)."""
    manip, spec = variant.manipulator, variant.optimizer
    ok = np.all(np.isfinite(rho), axis=-1)
    legs = inverse_kinematics(manip, poses, np.where(ok[:, None], rho, 0.0))
    eff = efforts(manip, legs, wrench)
    objective = objective_of(manip, eff, spec.objective, spec.characteristic_length)
    ind = indicators(manip, legs, thresholds or Thresholds())
    found = ok & legs.ok & np.isfinite(objective) & np.all(np.isfinite(eff.tau), axis=-1)
    viol = violation(manip, legs, eff, ind, variant.constraints)
    near = found & ((ind.kind == TYPE_I) | (ind.kind == TYPE_II))

    def keep(a: np.ndarray) -> np.ndarray:
        return np.where(found.reshape(found.shape + (1,) * (a.ndim - 1)), a, np.nan)

    return PoseMap(
        name=variant.name,
        poses=poses,
        reachable=reachable,
        rho=keep(rho),
        tau=keep(eff.tau),
        force=keep(eff.force),
        objective=keep(objective),
        cond=keep(ind.cond),
        type1=keep(ind.type1),
        near_singular=near,
        found=found,
        feasible=found & viol.feasible,
        violation=keep(viol.total),
        binding=np.where(found, viol.binding(), ""),
        evaluations=evaluations,
        seconds=time.perf_counter() - t0,
    )


class MapEstimate(NamedTuple):
    """How long a variant's map will take, from a sample of its grid mapped and timed on its own.

    Attributes:
        name: the variant's name.
        poses: the map's reachable poses (the ones optimised).
        sample_poses: the sample's reachable poses; sample_seconds: the sample's wall time [s].
        workers: the processes the map's jobs run on.
    """

    name: str
    poses: int
    sample_poses: int
    sample_seconds: float
    workers: int

    @property
    def seconds(self) -> float:
        """The map's wall time [s]: the sample's time per reachable pose, times the map's reachable poses,
        shared by the workers (a map has hundreds of jobs at each stage: they keep every worker busy)."""
        return self.sample_seconds / self.sample_poses * self.poses / self.workers


def _sample(grid: np.ndarray, reachable: np.ndarray, side: int) -> np.ndarray:
    """The ``side`` × ``side`` block of ``grid`` (n_phi, ny, nx, 3) (smaller where the grid is) centred on
    the median row and column of the reachable poses (``reachable``, (n_phi, ny, nx)) of the orientation
    with the most: shape (1, rows, columns, 3)."""
    o = int(np.argmax(reachable.sum(axis=(1, 2))))
    rows, columns = np.nonzero(reachable[o])
    ny, nx = reachable.shape[1:]
    r0 = int(np.clip(np.median(rows) - side // 2, 0, max(ny - side, 0))) if rows.size else 0
    c0 = int(np.clip(np.median(columns) - side // 2, 0, max(nx - side, 0))) if columns.size else 0
    return grid[o : o + 1, r0 : r0 + side, c0 : c0 + side]


def map_estimate(
    variant: Variant,
    grid: np.ndarray,
    reachable: np.ndarray,
    wrench: np.ndarray,
    thresholds: Thresholds | None,
    warm_start: bool,
    workers: int,
    clock: Callable[[], float] = time.perf_counter,
) -> MapEstimate | None:
    """The time :func:`map_poses` will take over ``grid``, from a :data:`SAMPLE_SIDE`-square block of it
    (around the middle of its reachable poses) mapped the same way in this process and timed by ``clock``.

    Args:
        grid: the map's poses, shape (n_phi, ny, nx, 3) [m, m, rad]; reachable: its reachable ones, shape
            (n_phi, ny, nx) bool; wrench, thresholds, warm_start: the map's (see :func:`map_poses`).
        workers: the processes the map's jobs will run on.
        clock: seconds, increasing (``time.perf_counter``).

    Returns:
        None for a map of fewer than :data:`ESTIMATE_POSES` reachable poses, or of a variant without
        redundant rails (nothing to optimise: its map takes little time), or a sample with none reachable.
    """
    poses = int(reachable.sum())
    if not variant.manipulator.dokr or poses < ESTIMATE_POSES:
        return None
    block = _sample(grid, reachable, SAMPLE_SIDE)
    sample = block if warm_start else block.reshape(-1, 3)
    t0 = clock()
    done = map_poses(variant, sample, wrench, thresholds, warm_start=warm_start)
    seconds = clock() - t0
    found = int(done.reachable.sum())
    return MapEstimate(variant.name, poses, found, seconds, workers) if found else None


class WorkspaceMaps(NamedTuple):
    """Every variant's map over an experiment's ``workspace:`` grid.

    Attributes:
        experiment: the experiment (its ``workspace`` is the grid).
        maps: one :class:`PoseMap` per variant, in the experiment's order; poses in the order of
            ``experiment.workspace.poses()`` flattened (orientation, then y, then x).
        seconds: wall time [s].
    """

    experiment: Experiment
    maps: tuple[PoseMap, ...]
    seconds: float


def workspace_maps(
    exp: Experiment,
    executor: Executor | None = None,
    progress: Progress | None = None,
    estimate: Callable[[MapEstimate], None] | None = None,
) -> WorkspaceMaps:
    """The maps of every variant of ``exp`` over its ``workspace:`` grid (see :func:`map_poses`).

    Args:
        executor: where the optimisation's chunks run (None: in this process); the memory check counts one
            chunk per worker (:func:`prrr.config.experiment.check_map_memory`).
        progress: ``progress(variant name, done, total)`` in poses, a stage per variant.
        estimate: called at the start of each variant's map with :func:`map_estimate`'s estimate of its
            time, where there is one (a large map of a redundant variant); None: none is made.

    Raises:
        ConfigError: ``exp`` has no ``workspace:`` section; the optimisers of the executor's workers would
            need more memory than the limit.
    """
    if exp.workspace is None:
        raise ConfigError(f"{exp.source}: workspace: missing; a workspace map needs a workspace: section")
    check_map_memory(exp, 1 if executor is None else executor.workers)
    t0 = time.perf_counter()
    grid, warm = exp.workspace.poses(), exp.workspace.warm_start
    poses = grid if warm else grid.reshape(-1, 3)
    wrench = exp.wrench()
    workers = 1 if executor is None else executor.workers
    maps = []
    for v in exp.variants:
        tick = stage(progress, v.name)
        if estimate is not None and v.manipulator.dokr:
            flat = grid.reshape(-1, 3)
            if tick is not None:
                tick(0, len(flat))  # the variant's stage starts with its estimate
            reachable = np.all(reachable_somewhere(v.manipulator, flat), axis=-1).reshape(grid.shape[:-1])
            found = map_estimate(v, grid, reachable, wrench, exp.thresholds, warm, workers)
            if found is not None:
                estimate(found)
        maps.append(map_poses(v, poses, wrench, exp.thresholds, executor, None, tick, warm))
    return WorkspaceMaps(exp, tuple(maps), time.perf_counter() - t0)


class Areas(NamedTuple):
    """Areas of one variant's map at one orientation [m²] (grid poses × step²).

    Attributes:
        reachable: some rails reach; singularity_free: feasible (every constraint of the variant kept)
        with cond J_x ≤ cond_max at the chosen rails; within_torque: singularity-free with every
        |τ_i| ≤ ``torque_max`` (None when no torque_max is given).
    """

    reachable: float
    singularity_free: float
    within_torque: float | None


def areas(
    m: PoseMap, spec: WorkspaceSpec, cond_max: float, torque_max: float | tuple[float, ...] | None = None
) -> list[Areas]:
    """The :class:`Areas` of ``m`` at each orientation of ``spec`` (``m`` over ``spec.poses()``).

    Args:
        torque_max: the bound on |τ_i| [N·m], one number or one per leg (a variant's
            ``constraints.torque_max``), or None.
    """
    n_phi = spec.shape[0]
    free = m.singularity_free(cond_max).reshape(n_phi, -1)
    reach = m.reachable.reshape(n_phi, -1)
    within = None
    if torque_max is not None:
        with np.errstate(invalid="ignore"):
            keeps = np.all(np.abs(m.tau) <= np.asarray(torque_max, dtype=float), axis=-1)
        within = (free.reshape(-1) & keeps).reshape(n_phi, -1)
    a = spec.cell_area
    return [
        Areas(
            float(reach[i].sum() * a),
            float(free[i].sum() * a),
            None if within is None else float(within[i].sum() * a),
        )
        for i in range(n_phi)
    ]
