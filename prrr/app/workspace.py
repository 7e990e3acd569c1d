"""``prrr workspace``: every variant's map over the experiment's ``workspace:`` grid, into its results folder."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from prrr.app.console import default_experiment, note
from prrr.app.progress import TqdmProgress
from prrr.config.experiment import Experiment, load_experiment
from prrr.errors import ConfigError
from prrr.io.folders import Contents, atomic_folder
from prrr.io.maps import write_maps
from prrr.progress import Progress
from prrr.study.executor import make_executor
from prrr.study.workspace import MapEstimate, WorkspaceMaps, workspace_maps

__all__ = ["map_workspace", "workspace_command", "estimate_line"]


def map_workspace(
    exp: Experiment,
    out: Path,
    force: bool = False,
    progress: Progress | None = None,
    figures: bool = True,
    workers: int | None = None,
    estimate: Callable[[MapEstimate], None] | None = None,
) -> WorkspaceMaps:
    """Map every variant over ``exp``'s ``workspace:`` grid into ``out``, atomically.

    Writes ``workspace.csv``, ``summary.json``, ``workspace.md`` and (``figures``) the map figures
    (:mod:`prrr.io.maps`); the folder rules are ``prrr run``'s (:func:`prrr.io.folders.atomic_folder`).

    Args:
        progress: ``progress(label, done, total)`` of each variant's map, or None.
        workers: processes for the optimisation (None: every CPU this process may use).
        estimate: given the estimate of a large map's time as it starts
            (:func:`prrr.study.workspace.map_estimate`), or None.
    """
    if exp.workspace is None:
        raise ConfigError(
            f"{exp.source}: workspace: missing; prrr workspace needs a workspace: section "
            "(see docs/tutorials/workspace-maps.md)"
        )
    source = Path(exp.source)
    keep = (source,) if source.is_file() else ()
    expected = Contents(frozenset(), frozenset(), figures, frozenset())
    with atomic_folder(Path(out), force=force, keep=keep, expected=expected) as tmp:
        with make_executor(workers, preload=["prrr.study.workspace"]) as executor:
            maps = workspace_maps(exp, executor, progress, estimate)
        write_maps(maps, tmp, figures=figures)
    return maps


def workspace_command(
    path: Path | None, out: Path | None, force: bool, quiet: bool, figures: bool, workers: int | None
) -> None:
    """``prrr workspace``: prints per variant how many poses are reachable and feasible, and where the results are;
    with progress, a large map's estimated time as it starts (:func:`estimate_line`)."""
    exp = load_experiment(path or default_experiment("workspace.yaml"))
    for message in exp.notes:
        note(message)
    out = out or Path("results") / f"{exp.name}-workspace"
    with TqdmProgress() as bars:
        maps = map_workspace(
            exp,
            out,
            force=force,
            progress=None if quiet else bars,
            figures=figures,
            workers=workers,
            estimate=None if quiet else lambda e: bars.write(estimate_line(e)),
        )
    for m in maps.maps:
        print(f"{m.name}: {int(m.reachable.sum())} of {len(m.poses)} poses reachable, {int(m.feasible.sum())} feasible")
    print(f"results: {out}/ ({maps.seconds:.1f} s)")


def estimate_line(estimate: MapEstimate) -> str:
    """``prrr: 2-DOKR: about 12 min for 1,234,567 reachable poses on 2 workers (...)``, one line."""
    e, seconds = estimate, estimate.seconds
    if seconds < 100:
        about = f"{seconds:.0f} s"
    else:
        about = f"{seconds / 60:.0f} min" if seconds < 6000 else f"{seconds / 3600:.1f} h"
    return (
        f"prrr: {e.name}: about {about} for {e.poses:,} reachable poses on {e.workers} worker"
        f"{'s' if e.workers > 1 else ''} (a sample of {e.sample_poses:,} of them took {e.sample_seconds:.1f} s)"
    )
