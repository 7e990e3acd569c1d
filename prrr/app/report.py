"""``prrr report``: ``REPRODUCTION.md`` from the results of the report's experiments, running those missing."""

from __future__ import annotations

from pathlib import Path

from prrr.app.console import Interrupted
from prrr.app.progress import TqdmProgress
from prrr.app.run import run_experiment
from prrr.app.sweep import run_sweep
from prrr.app.workspace import map_workspace
from prrr.config.experiment import EXPERIMENTS_DIR, load_experiment
from prrr.config.sweep import load_sweep
from prrr.io.dynamics_report import DURATION_SWEEP
from prrr.io.maps import load_map_summary
from prrr.io.report import REPORT_EXPERIMENTS, REPORT_SWEEP, WORKSPACE_EXPERIMENT, ReportResults, write_report
from prrr.io.sweep_tables import SweepTable, read_sweep_csv
from prrr.io.tables import Results, load_results
from prrr.progress import Progress
from prrr.study.variant import Log

__all__ = ["report", "report_command"]


def report(
    results_root: Path = Path("results"),
    out: Path = Path("REPRODUCTION.md"),
    progress: Progress | None = None,
    experiments: Path | None = None,
    log: Log | None = None,
) -> Path:
    """Run the report's experiments (and sweep) whose results are missing, then write the report.

    When the experiments folder has ``workspace.yaml``, the report also has its workspace section, from
    ``<results_root>/<its name>-workspace/`` (mapped first when missing).

    The missing experiments run as ``prrr run --no-video`` would (the report uses no video).

    Args:
        results_root: where the results folders are (``<root>/<experiment name>/``).
        out: the Markdown file to write.
        progress: ``progress(label, done, total)`` while running missing experiments (each stage's label
            starts with the experiment's name), or None.
        experiments: folder holding the experiment files of :data:`REPORT_EXPERIMENTS` and the sweep file
            :data:`REPORT_SWEEP` (its results in ``<root>/<its name>/``, run on all cores when missing), and
            where it has it :data:`prrr.io.dynamics_report.DURATION_SWEEP` (likewise).
        log: where the lines go: one per experiment it runs (with a ``progress``), the notes of those runs,
            and a ``prrr: note:`` line per section left out of the report; None: nowhere.
    """
    say = log or _nowhere
    results_root = Path(results_root)
    experiments = Path(experiments) if experiments is not None else EXPERIMENTS_DIR
    results: dict[str, Results] = {}
    for name in REPORT_EXPERIMENTS:
        exp = load_experiment(experiments / f"{name}.yaml")
        folder = results_root / exp.name
        if not (folder / "summary.json").is_file():
            if progress is not None:
                say(f"prrr report: running {exp.name} ({folder}/ has no results)")
            run_experiment(exp, folder, progress=progress, video=False, log=say, label=exp.name)
        results[name] = load_results(folder)
    workspace = None
    if (experiments / f"{WORKSPACE_EXPERIMENT}.yaml").is_file():
        ws_exp = load_experiment(experiments / f"{WORKSPACE_EXPERIMENT}.yaml")
        folder = results_root / f"{ws_exp.name}-workspace"
        if not (folder / "summary.json").is_file():
            if progress is not None:
                say(f"prrr report: mapping {ws_exp.name} ({folder}/ has no results)")
            map_workspace(ws_exp, folder, progress=progress)
        workspace = load_map_summary(folder)
    table = _swept(experiments / f"{REPORT_SWEEP}.yaml", results_root, progress, say)
    durations = None
    if (experiments / f"{DURATION_SWEEP}.yaml").is_file():
        durations = _swept(experiments / f"{DURATION_SWEEP}.yaml", results_root, progress, say)
    paper = load_experiment(experiments / "paper.yaml")
    return write_report(
        ReportResults(**results),
        paper,
        out,
        workspace,
        sweep=table,
        durations=durations,
        log=lambda msg: say(f"prrr: note: {msg}"),
    )


def _swept(path: Path, results_root: Path, progress: Progress | None, say: Log) -> SweepTable:
    """The table of the sweep file ``path``, from ``<results_root>/<its name>/sweep.csv``, run when missing."""
    sweep = load_sweep(path)
    folder = results_root / sweep.name
    if not (folder / "sweep.csv").is_file():
        if progress is not None:
            say(f"prrr report: running the sweep {sweep.name} ({folder}/ has no sweep.csv)")
        run_sweep(sweep, folder, progress=progress)
    return read_sweep_csv(folder / "sweep.csv")


def _nowhere(message: str) -> None:
    """The default ``log`` of :func:`report`: the caller did not ask for its lines."""


def report_command(results: Path, out: Path, quiet: bool) -> None:
    """``prrr report``: its lines on stderr, then the report's path on stdout.

    Raises:
        Interrupted: a signal; each experiment (and the sweep's designs) finished before it is kept.
    """
    try:
        with TqdmProgress() as bars:
            path = report(results, out, progress=None if quiet else bars, log=bars.write)
    except KeyboardInterrupt as exc:
        raise Interrupted(
            exc, f"no report was written; the results finished so far are kept in {results}/: rerun to go on"
        ) from None
    print(path)
