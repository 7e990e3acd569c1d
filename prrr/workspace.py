"""Workspaces on grids of platform poses.

- :func:`workspace_grid`: reachability and det J_x at fixed rails (the study's workspace figure).
- :func:`map_poses` / :func:`workspace_maps`: per variant and pose, reachability over the rail box,
  the rails the experiment's optimiser chooses there and what they give (``prrr workspace``);
  :func:`areas` sums them into areas.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from typing import NamedTuple

import numpy as np

from prrr.description.experiment import Experiment, Variant, reachable_somewhere
from prrr.description.workspace import CHUNK_POSES, PER_POSE_METHODS, WorkspaceSpec
from prrr.errors import ConfigError
from prrr.geometry import Manipulator
from prrr.kinematics import inverse_kinematics
from prrr.objective import fast_rail_objective, objective_of
from prrr.optim import OPTIMISERS
from prrr.optim.base import OptimResult
from prrr.singularity import TYPE_I, TYPE_II, Thresholds, dimensionless_jx, indicators
from prrr.statics import efforts

__all__ = [
    "WorkspaceGrid",
    "workspace_grid",
    "CHUNK_POSES",
    "PoseMap",
    "WorkspaceMaps",
    "Areas",
    "chunk_rng",
    "map_poses",
    "workspace_maps",
    "areas",
]


class WorkspaceGrid(NamedTuple):
    """The workspace at fixed φ and fixed rails.

    Attributes:
        x: grid abscissae, shape (nx,) [m]; y: ordinates, shape (ny,) [m].
        reachable: all three legs reach, shape (ny, nx) bool.
        det: det of the dimensionless J_x, shape (ny, nx); NaN where unreachable. Its zero level set is the
            Type II singularity locus.
    """

    x: np.ndarray
    y: np.ndarray
    reachable: np.ndarray
    det: np.ndarray


def workspace_grid(
    manip: Manipulator, phi: float = 0.0, rho: np.ndarray | None = None, resolution: int = 301, margin: float = 0.05
) -> WorkspaceGrid:
    """Evaluate reachability and det J_x over a grid covering the base points, the rails' limits and every
    reachable position.

    A platform position P is reachable only where each platform joint C_i = P + R(φ)c_i lies within
    l1 + l2 of its base joint A_i, that is where P lies in the disc of radius l1 + l2 about A_i − R(φ)c_i;
    the grid covers the intersection of those discs' bounding boxes, so every reachable position.

    Args:
        phi: platform orientation [rad].
        rho: full rail vector, shape (3,) [m], or None for the 3-RRR base.
        resolution: grid points per axis.
        margin: extra border around the base and the reachable region [m].
    """
    ends = np.concatenate(
        [manip.base_points, manip.rail_points(manip.rho_lower), manip.rail_points(manip.rho_upper)], axis=0
    )
    c, s = np.cos(phi), np.sin(phi)
    corners = manip.platform_points @ np.array([[c, s], [-s, c]])  # R(φ) c_i, shape (3, 2)
    centres = manip.rail_points(np.zeros(3) if rho is None else np.asarray(rho, dtype=float)) - corners
    reach = (manip.l1 + manip.l2)[:, None]
    reach_lo, reach_hi = (centres - reach).max(axis=0), (centres + reach).min(axis=0)
    lo = np.minimum(ends.min(axis=0), reach_lo) - margin
    hi = np.maximum(ends.max(axis=0), reach_hi) + margin
    x = np.linspace(lo[0], hi[0], resolution)
    y = np.linspace(lo[1], hi[1], resolution)
    X, Y = np.meshgrid(x, y)
    poses = np.stack([X, Y, np.full_like(X, phi)], axis=-1)
    legs = inverse_kinematics(manip, poses, rho)
    with np.errstate(all="ignore"):
        det = np.linalg.det(np.nan_to_num(dimensionless_jx(manip, legs)))
    det = np.where(legs.ok, det, np.nan)
    return WorkspaceGrid(x, y, legs.ok, det)


# --------------------------------------------------------------------------------------------------
# Maps over a grid of poses, with the rails optimised at every pose (``prrr workspace``)


class PoseMap(NamedTuple):
    """One variant at a batch of poses, its redundant rails optimised at each (G poses, flattened).

    Entries where the pose is unreachable, or where the optimiser found no feasible rails, are NaN
    (``reachable``/``feasible``/``near_singular`` are False there).

    Attributes:
        name: the variant's name.
        poses: shape (G, 3) [m, m, rad].
        reachable: some rails in the box reach the pose in the working mode (for a 3-RRR: at ρ = 0),
            exactly (:func:`prrr.description.experiment.reachable_somewhere`), shape (G,) bool.
        rho: the chosen full rail vector, shape (G, 3) [m] (0 for a leg without a rail).
        tau: revolute torques, shape (G, 3) [N·m]; force: prismatic forces, shape (G, 3) [N].
        objective: the experiment's objective there, shape (G,) [N²·m²].
        cond: cond of the dimensionless J_x, shape (G,); type1: Type I indicators, shape (G, 3).
        near_singular: Type I or Type II near-singular by the experiment's thresholds, shape (G,) bool.
        feasible: reachable and the optimiser found rails with a finite objective, shape (G,) bool.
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
    feasible: np.ndarray
    evaluations: int
    seconds: float

    def singularity_free(self, cond_max: float) -> np.ndarray:
        """Feasible with cond J_x ≤ ``cond_max`` at the chosen rails, shape (G,) bool."""
        with np.errstate(invalid="ignore"):
            return self.feasible & (self.cond <= cond_max)


def chunk_rng(seed: int, chunk: int) -> np.random.Generator:
    """The generator of optimisation chunk ``chunk``: the study's own (``default_rng(seed)``) for chunk 0,
    ``default_rng([seed, chunk])`` for the others; so a map of a study's trajectory poses in one chunk
    is the study's optimisation, bit for bit."""
    return np.random.default_rng(seed if chunk == 0 else [seed, chunk])


def _optimise_chunk(variant: Variant, poses: np.ndarray, wrench: np.ndarray, chunk: int) -> OptimResult:
    """The variant's optimiser (by the registry) over one chunk of poses, each pose a trajectory point."""
    manip, spec = variant.manipulator, variant.optimizer
    entry = OPTIMISERS[spec.method]
    f = fast_rail_objective(manip, poses, wrench, spec.objective, spec.characteristic_length)
    k = manip.redundant_index
    settings = getattr(spec, spec.method)
    rng = chunk_rng(spec.seed, chunk)
    return entry.minimise(f, manip.rho_lower[k], manip.rho_upper[k], len(poses), settings, rng, None)


def map_poses(
    variant: Variant,
    poses: np.ndarray,
    wrench: np.ndarray,
    thresholds: Thresholds | None = None,
    workers: int = 1,
    chunk: int = CHUNK_POSES,
    progress: Callable[[int, int], None] | None = None,
) -> PoseMap:
    """Reachability, optimal rails and what they give, for one variant at every pose of a batch.

    Each pose is optimised as a trajectory point of the variant's optimiser (its registry entry, so
    the same settings and memory rules as ``prrr run``), in fixed chunks of ``chunk`` reachable poses
    (chunk c drawing from :func:`chunk_rng`); the chunks run on ``workers`` processes. The efforts,
    objective and indicators at the chosen rails come from the analytic core, as in the study.

    Args:
        variant: the variant (a per-pose optimiser: ``ga`` or ``exhaustive``; any for a 3-RRR).
        poses: shape (G, 3) [m, m, rad]; wrench: applied wrench, shape (3,) [N, N, N·m].
        thresholds: near-singularity thresholds (None: the defaults).
        workers: processes (1: in this process).
        chunk: reachable poses per optimisation chunk.
        progress: ``progress(done, total)`` in poses.

    Raises:
        ConfigError: a redundant variant whose method is not per pose.
    """
    t0 = time.perf_counter()
    manip, spec = variant.manipulator, variant.optimizer
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    wrench = np.asarray(wrench, dtype=float)
    G = len(poses)
    reachable = np.all(reachable_somewhere(manip, poses), axis=-1)
    rho = np.full((G, 3), np.nan)
    evaluations = 0
    idx = np.flatnonzero(reachable)
    if not manip.dokr:
        rho[idx] = 0.0
        if progress is not None:
            progress(G, G)
    else:
        if spec.method not in PER_POSE_METHODS:
            raise ConfigError(
                f"variant {variant.name!r}: a workspace map optimises each pose on its own; "
                f"expected a method in {PER_POSE_METHODS}, got {spec.method!r}"
            )
        starts = list(range(0, len(idx), chunk))
        jobs = [(variant, poses[idx[s : s + chunk]], wrench, c) for c, s in enumerate(starts)]
        done = G - len(idx)
        if progress is not None:
            progress(done, G)
        results = _run_chunks(jobs, workers, lambda n: progress(n, G) if progress is not None else None, done)
        for s, res in zip(starts, results, strict=True):
            sel = idx[s : s + chunk]
            good = np.isfinite(res.value)
            rho[sel[good]] = manip.full_rho(res.rho[good])
            evaluations += res.evaluations
    ok = np.all(np.isfinite(rho), axis=-1)
    legs = inverse_kinematics(manip, poses, np.where(ok[:, None], rho, 0.0))
    eff = efforts(manip, legs, wrench)
    objective = objective_of(manip, eff, spec.objective, spec.characteristic_length)
    ind = indicators(manip, legs, thresholds or Thresholds())
    feasible = ok & legs.ok & np.isfinite(objective) & np.all(np.isfinite(eff.tau), axis=-1)
    near = feasible & ((ind.kind == TYPE_I) | (ind.kind == TYPE_II))

    def keep(a: np.ndarray) -> np.ndarray:
        mask = feasible.reshape(feasible.shape + (1,) * (a.ndim - 1))
        return np.where(mask, a, np.nan)

    return PoseMap(
        variant.name,
        poses,
        reachable,
        keep(rho),
        keep(eff.tau),
        keep(eff.force),
        keep(objective),
        keep(ind.cond),
        keep(ind.type1),
        near,
        feasible,
        evaluations,
        time.perf_counter() - t0,
    )


def _run_chunks(jobs: list[tuple], workers: int, tick: Callable[[int], None], done: int) -> list[OptimResult]:
    """The chunks' results in order, on ``workers`` processes (1: here); ``tick(done)`` after each."""
    if workers <= 1 or len(jobs) <= 1:
        out = []
        for job in jobs:
            out.append(_optimise_chunk(*job))
            done += len(job[1])
            tick(done)
        return out
    ctx = multiprocessing.get_context("spawn")  # no fork of a process that may hold threads; workers are children
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx) as pool:
        futures = [pool.submit(_optimise_chunk, *job) for job in jobs]
        for fut, job in zip(futures, jobs, strict=True):
            fut.result()
            done += len(job[1])
            tick(done)
        return [fut.result() for fut in futures]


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
    exp: Experiment, workers: int = 1, progress: Callable[[str, int, int], None] | None = None
) -> WorkspaceMaps:
    """The maps of every variant of ``exp`` over its ``workspace:`` grid (see :func:`map_poses`).

    Raises:
        ConfigError: ``exp`` has no ``workspace:`` section.
    """
    if exp.workspace is None:
        raise ConfigError(f"{exp.source}: workspace: missing; a workspace map needs a workspace: section")
    t0 = time.perf_counter()
    poses = exp.workspace.poses().reshape(-1, 3)
    wrench = exp.wrench()
    maps = []
    for v in exp.variants:
        tick = None if progress is None else (lambda d, t, name=v.name: progress(name, d, t))
        maps.append(map_poses(v, poses, wrench, exp.thresholds, workers, progress=tick))
    return WorkspaceMaps(exp, tuple(maps), time.perf_counter() - t0)


class Areas(NamedTuple):
    """Areas of one variant's map at one orientation [m²] (grid poses × step²).

    Attributes:
        reachable: some rails reach; singularity_free: feasible with cond J_x ≤ cond_max at the
        chosen rails; within_torque: singularity-free with every |τ_i| ≤ ``torque_max`` (None when
        no torque_max is given).
    """

    reachable: float
    singularity_free: float
    within_torque: float | None


def areas(m: PoseMap, spec: WorkspaceSpec, cond_max: float, torque_max: float | None = None) -> list[Areas]:
    """The :class:`Areas` of ``m`` at each orientation of ``spec`` (``m`` over ``spec.poses()``)."""
    n_phi = spec.shape[0]
    free = m.singularity_free(cond_max).reshape(n_phi, -1)
    reach = m.reachable.reshape(n_phi, -1)
    within = None
    if torque_max is not None:
        with np.errstate(invalid="ignore"):
            within = (free.reshape(-1) & np.all(np.abs(m.tau) <= torque_max, axis=-1)).reshape(n_phi, -1)
    a = spec.cell_area
    return [
        Areas(
            float(reach[i].sum() * a),
            float(free[i].sum() * a),
            None if within is None else float(within[i].sum() * a),
        )
        for i in range(n_phi)
    ]
