"""The one orchestrator: running an experiment, all of it or one variant, from file to results.

Data flow one way: :mod:`prrr.description` (the experiment) → the analytic core (:mod:`prrr.kinematics`,
:mod:`prrr.statics`, :mod:`prrr.singularity`) → :mod:`prrr.optim` (rail positions) → :mod:`prrr.sim`
(MuJoCo checks) → typed :mod:`prrr.results` → :mod:`prrr.outputs` (tables, figures, video, report), which
only write. Nothing below this module imports it.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from prrr.constraints import violation
from prrr.description.experiment import EXPERIMENTS_DIR, Experiment, Variant, load_experiment
from prrr.errors import ConfigError, RenderError
from prrr.kinematics import inverse_kinematics
from prrr.objective import fast_rail_objective, objective_of
from prrr.optim import OPTIMISERS
from prrr.optim.base import OptimProgress, OptimResult
from prrr.outputs.figures import write_figures
from prrr.outputs.folders import Contents, atomic_folder
from prrr.outputs.maps import load_map_summary, write_maps
from prrr.outputs.report import REPORT_EXPERIMENTS, WORKSPACE_EXPERIMENT, write_report
from prrr.outputs.summary import summary_dict
from prrr.outputs.tables import Results, load_results, write_csv, write_summary
from prrr.outputs.video import gl_backend, render_variant, slug
from prrr.progress import TqdmProgress
from prrr.results import StudyResult, VariantResult
from prrr.sim.checks import SimChecks, simulate_variant
from prrr.singularity import indicators
from prrr.statics import efforts
from prrr.workspace import WorkspaceMaps, workspace_maps

__all__ = [
    "optimise_rails",
    "run_variant",
    "run_study",
    "run_experiment",
    "render_videos",
    "report",
    "map_workspace",
    "Progress",
]

Progress = Callable[[str, int, int], None]
"""progress(label, done, total): ``done`` of ``total`` units of work finished so far (a running count);
called as work advances (the CLI feeds :class:`prrr.progress.TqdmProgress`: a bar on a terminal, plain lines
elsewhere)."""


def optimise_rails(
    variant: Variant, poses: np.ndarray, wrench: np.ndarray, progress: OptimProgress | None = None
) -> tuple[OptimResult, list[tuple[float, OptimResult]] | None]:
    """Optimal redundant rail positions along the trajectory for one variant, by its method's registry entry.

    Args:
        variant: the variant (its manipulator's redundant rails and its optimiser settings).
        poses: trajectory poses, shape (P, 3) [m, m, rad]; wrench: applied wrench, shape (3,) or (P, 3).
        progress: ``progress(done, total)``, a running count (see :mod:`prrr.optim.base`).

    Returns:
        (result, sweep): the optimiser's result (rho of shape (P, k)); for a method with a trade-off
        sweep (``path``: :data:`prrr.optim.path.TRADEOFF_STEPS` and the experiment's own bound) also
        every swept value's result as (value, result), from one evaluation; None for the others.
    """
    manip, spec = variant.manipulator, variant.optimizer
    entry = OPTIMISERS[spec.method]
    settings = getattr(spec, spec.method)
    f = fast_rail_objective(manip, poses, wrench, spec.objective, spec.characteristic_length, variant.constraints)
    k = manip.redundant_index
    lower, upper = manip.rho_lower[k], manip.rho_upper[k]
    n, rng = len(poses), np.random.default_rng(spec.seed)
    if entry.tradeoff is None:
        return entry.minimise(f, lower, upper, n, settings, rng, progress), None
    own = getattr(settings, entry.tradeoff.setting)
    values = sorted(set(entry.tradeoff.values) | {own})
    sweep = entry.tradeoff.run(f, lower, upper, n, settings, rng, progress, values)
    return sweep[values.index(own)], list(zip(values, sweep, strict=True))


def run_variant(
    exp: Experiment,
    variant: Variant,
    progress: Progress | None = None,
    mujoco: bool = False,
    log: Callable[[str], None] | None = None,
) -> VariantResult:
    """Optimise (for a redundant variant) and analyse one variant along the experiment's trajectory.

    Args:
        exp: the experiment (trajectory, load, thresholds, MuJoCo settings).
        variant: one of ``exp.variants``.
        progress: ``progress(label, done, total)``, or None.
        mujoco: also run the MuJoCo checks that ``exp.mujoco`` enables.
        log: where the one-line notes of MuJoCo problems go (``prrr: <variant>: MuJoCo ...``, one per
            failed check and per replay problem); default stderr.
    """
    log = log or _stderr
    tick = _optimiser_progress(variant, progress)
    poses, wrench = exp.poses(), exp.wrench()
    manip = variant.manipulator
    t0 = time.perf_counter()
    sweep = None
    if manip.dokr:
        opt, sweep = optimise_rails(variant, poses, wrench, tick)
        rho = manip.full_rho(opt.rho)
    else:
        opt, rho = None, np.zeros((len(poses), 3))
    seconds = time.perf_counter() - t0
    legs = inverse_kinematics(manip, poses, rho)
    eff = efforts(manip, legs, wrench)
    obj = objective_of(manip, eff, variant.optimizer.objective, variant.optimizer.characteristic_length)
    ind = indicators(manip, legs, exp.thresholds)
    limits = violation(manip, legs, eff, ind, variant.constraints) if variant.constraints.any else None
    tradeoff = None
    if sweep is not None:
        tradeoff = []
        for step, result in sweep:
            r = manip.full_rho(result.rho)
            tn = np.linalg.norm(efforts(manip, inverse_kinematics(manip, poses, r), wrench).tau, axis=-1)
            moves = np.abs(np.diff(result.rho, axis=0))
            tradeoff.append(
                {
                    "max_rail_step": step,
                    "peak_torque_norm": float(np.nanmax(tn)),
                    "mean_torque_norm": float(np.nanmean(tn)),
                    "rail_travel": float(moves.sum()),
                    "largest_rail_step": float(moves.max()) if moves.size else 0.0,
                }
            )
    traj = exp.trajectory
    res = VariantResult(
        variant,
        poses,
        wrench,
        rho,
        legs,
        eff,
        obj,
        ind,
        opt,
        seconds,
        SimChecks(),
        tradeoff,
        traj.samples.s,
        traj.by_x,
        limits,
    )
    note = res.infeasible_note()
    if note:
        log(f"prrr: note: {note}")
    if not mujoco:
        return res
    sim = simulate_variant(exp, res, progress)
    for problem in sim.problems():
        log(f"prrr: {variant.name}: {problem}")
    return res._replace(sim=sim)


def _stderr(message: str) -> None:
    print(message, file=sys.stderr)


def run_study(
    exp: Experiment,
    progress: Progress | None = None,
    mujoco: bool = True,
    log: Callable[[str], None] | None = None,
) -> StudyResult:
    """Run every variant of ``exp``, then the MuJoCo checks its ``mujoco`` section asks for.

    Args:
        exp: the experiment.
        progress: ``progress(label, done, total)`` callback, or None.
        mujoco: False skips every MuJoCo check whatever the file says.
        log: where MuJoCo problems are noted (see :func:`run_variant`); default stderr.
    """
    t0 = time.perf_counter()
    results = tuple(run_variant(exp, variant, progress, mujoco=mujoco, log=log) for variant in exp.variants)
    return StudyResult(exp, results, time.perf_counter() - t0)


def _optimiser_progress(variant: Variant, progress: Progress | None) -> OptimProgress | None:
    """The optimiser's ``progress(done, total)`` as ``progress(variant name, done, total)``."""
    if progress is None:
        return None
    return lambda done, total: progress(variant.name, done, total)


def run_experiment(
    exp: Experiment,
    out: Path,
    force: bool = False,
    progress: bool = True,
    mujoco: bool = True,
    video: bool | None = None,
    figures: bool = True,
    log: Callable[[str], None] | None = None,
    label: str = "",
) -> StudyResult:
    """Run ``exp`` and write ``trajectory.csv``, ``summary.json`` and figures into ``out``, atomically.

    Args:
        out: results folder; written completely or not at all (see :func:`prrr.outputs.folders.atomic_folder`).
        force: replace a fuller earlier run (one with videos, MuJoCo checks, figures or variants that
            this run would not write again); never the experiment file, the working directory or
            anything prrr did not write (see :func:`prrr.outputs.folders.check_target`).
        progress: show each stage's progress on stderr (:class:`prrr.progress.TqdmProgress`).
        mujoco: run the MuJoCo checks the file enables (False: none).
        video: write the videos (None: as the file says).
        figures: write the PNG figures.
        log: where one-line notes go (MuJoCo problems, a missing GL backend); default stderr.
        label: put in front of every progress stage's label (``prrr report`` names the experiment).
    """
    bars = TqdmProgress(progress)
    log = log or bars.write  # notes (e.g. MuJoCo problems) on their own lines, not inside a bar
    want_video = video if video is not None else exp.video.enabled
    source = Path(exp.source)
    keep = (source,) if source.is_file() else ()
    tick = (lambda stage, done, total: bars(f"{label}: {stage}", done, total)) if label else bars
    with atomic_folder(Path(out), force=force, keep=keep, expected=_expected(exp, mujoco, figures, want_video)) as tmp:
        try:
            study = run_study(exp, tick, mujoco=mujoco, log=log)
        finally:
            bars.close()
        write_csv(tmp / "trajectory.csv", study.variants)
        write_summary(tmp / "summary.json", summary_dict(study))
        if figures:
            write_figures(study, tmp)
        if want_video:
            try:
                for res in study.variants:
                    render_variant(res, tmp / f"{slug(res.variant.name)}.mp4", exp.video, progress)
            except RenderError as exc:
                log(f"prrr: video skipped: {exc}")
    return study


def _expected(exp: Experiment, mujoco: bool, figures: bool, video: bool) -> Contents:
    """What :func:`run_experiment` will write for ``exp`` (to compare with a folder it would replace)."""
    names = frozenset(v.name for v in exp.variants)
    enabled = {"static": exp.mujoco.static_check, "replay": exp.mujoco.replay, "dynamics": exp.mujoco.dynamics}
    checks = frozenset((c, n) for c, on in enabled.items() if on and mujoco for n in names)
    return Contents(names, checks, figures, frozenset(f"{slug(n)}.mp4" for n in names) if video else frozenset())


def map_workspace(
    exp: Experiment,
    out: Path,
    force: bool = False,
    progress: bool = True,
    figures: bool = True,
    workers: int | None = None,
) -> WorkspaceMaps:
    """``prrr workspace``: map every variant over ``exp``'s ``workspace:`` grid into ``out``, atomically.

    Writes ``workspace.csv``, ``summary.json``, ``workspace.md`` and (``figures``) the map figures
    (:mod:`prrr.outputs.maps`); the folder rules are ``prrr run``'s (:func:`prrr.outputs.folders.atomic_folder`).

    Args:
        workers: processes for the optimisation (None: every CPU this process may use).
    """
    if exp.workspace is None:
        raise ConfigError(f"{exp.source}: workspace: missing; prrr workspace needs a workspace: section (see README)")
    source = Path(exp.source)
    keep = (source,) if source.is_file() else ()
    workers = workers if workers is not None else len(os.sched_getaffinity(0))
    expected = Contents(frozenset(), frozenset(), figures, frozenset())
    bars = TqdmProgress(progress)
    with atomic_folder(Path(out), force=force, keep=keep, expected=expected) as tmp:
        try:
            maps = workspace_maps(exp, workers, bars)
        finally:
            bars.close()
        write_maps(maps, tmp, figures=figures)
    return maps


def render_videos(
    exp: Experiment, variant: str | None, out: Path | None, progress: bool = True, force: bool = False
) -> list[Path]:
    """``prrr render``: run the chosen variant(s) and their MuJoCo replay, and render them.

    Args:
        exp: the experiment.
        variant: a variant name, or None for every variant.
        out: an ``.mp4`` file (one variant only), or a folder (a path without a suffix, or an existing
            folder) that gets ``<variant>.mp4`` for each; None is ``results/<exp.name>/``.
        progress: progress bars on stderr.
        force: overwrite MP4 files that exist (without it they are refused, before any work).

    Returns:
        The MP4 files written.

    Raises:
        ConfigError: unknown variant (the message lists the valid names), an ``.mp4`` file for
            several variants, a file name with another suffix (e.g. ``.avi``), an MP4 that exists
            (without ``force``), or a target that is a folder or a link.
        RenderError: no GL backend could start.
    """
    names = [v.name for v in exp.variants]
    if variant is not None and variant not in names:
        raise ConfigError(f"unknown variant {variant!r}; the variants of {exp.name} are: {', '.join(names)}")
    chosen = [v for v in exp.variants if variant is None or v.name == variant]
    out = Path("results") / exp.name if out is None else Path(out)
    if out.suffix and out.suffix.lower() != ".mp4" and not out.is_dir():
        raise ConfigError(
            f"--out {out}: a video is written as MP4, so expected a file name ending in .mp4, "
            "or a folder (a path without a suffix) for one <variant>.mp4 per variant"
        )
    if out.suffix.lower() == ".mp4" and not out.is_dir():
        if len(chosen) != 1:
            raise ConfigError(
                f"--out {out} is one MP4 file but {len(chosen)} variants would be rendered; "
                f"pick one with --variant ({', '.join(names)}) or give a folder"
            )
        targets = [out]
    else:
        targets = [out / f"{slug(v.name)}.mp4" for v in chosen]
    for target in targets:
        if target.is_symlink() or target.is_dir():
            raise ConfigError(f"{target} exists and is {'a link' if target.is_symlink() else 'a folder'}, not an MP4")
    existing = [str(t) for t in targets if t.exists()]
    if existing and not force:
        raise ConfigError(
            f"{', '.join(existing)} exist{'s' if len(existing) == 1 else ''}; pass --force to overwrite, "
            "or choose another --out"
        )
    sim_exp = dataclasses.replace(
        exp, mujoco=dataclasses.replace(exp.mujoco, static_check=False, replay=True, dynamics=False)
    )
    gl_backend()
    paths = []
    for v, target in zip(chosen, targets, strict=True):
        bars = TqdmProgress(progress)
        try:
            res = run_variant(sim_exp, v, bars, mujoco=True, log=bars.write)
        finally:
            bars.close()
        paths.append(render_variant(res, target, exp.video, progress))
    return paths


def report(
    results_root: Path = Path("results"),
    out: Path = Path("REPRODUCTION.md"),
    progress: bool = True,
    experiments: Path | None = None,
) -> Path:
    """``prrr report``: run the report's experiments whose results are missing, then write the report.

    When the experiments folder has ``workspace.yaml``, the report also has its workspace section, from
    ``<results_root>/<its name>-workspace/`` (mapped first when missing).

    The missing experiments run as ``prrr run --no-video`` would (the report uses no video).

    Args:
        results_root: where the results folders are (``<root>/<experiment name>/``).
        out: the Markdown file to write.
        progress: progress bars while running missing experiments.
        experiments: folder holding the experiment files of :data:`REPORT_EXPERIMENTS`.
    """
    results_root = Path(results_root)
    experiments = Path(experiments) if experiments is not None else EXPERIMENTS_DIR
    results: dict[str, Results] = {}
    for name in REPORT_EXPERIMENTS:
        exp = load_experiment(experiments / f"{name}.yaml")
        folder = results_root / exp.name
        if not (folder / "summary.json").is_file():
            if progress:
                print(f"prrr report: running {exp.name} ({folder}/ has no results)", file=sys.stderr)
            run_experiment(exp, folder, progress=progress, video=False, label=exp.name)
        results[name] = load_results(folder)
    workspace = None
    if (experiments / f"{WORKSPACE_EXPERIMENT}.yaml").is_file():
        ws_exp = load_experiment(experiments / f"{WORKSPACE_EXPERIMENT}.yaml")
        folder = results_root / f"{ws_exp.name}-workspace"
        if not (folder / "summary.json").is_file():
            if progress:
                print(f"prrr report: mapping {ws_exp.name} ({folder}/ has no results)", file=sys.stderr)
            map_workspace(ws_exp, folder, progress=progress)
        workspace = load_map_summary(folder)
    return write_report(results, load_experiment(experiments / "paper.yaml"), out, workspace)
