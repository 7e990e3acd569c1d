"""``prrr sweep``: every design of a sweep file on an executor, into the sweep's folder.

Each design (:func:`prrr.study.design.run_design`) is stored under its content hash as it finishes
(:class:`prrr.io.sweep_tables.DesignStore`), and the outputs are written in design order, so that their
bytes depend neither on the executor, nor on the number of workers, nor on interruptions (``--resume``).
"""

from __future__ import annotations

import time
from contextlib import nullcontext
from pathlib import Path

from prrr.app.console import Interrupted, default_experiment, note
from prrr.app.progress import TqdmProgress
from prrr.config.sweep import Design, Sweep, load_sweep
from prrr.io.sweep_figures import write_sweep_figures
from prrr.io.sweep_report import sweep_markdown
from prrr.io.sweep_tables import (
    DesignStore,
    prepare_folder,
    sweep_table,
    write_sweep_csv,
    write_sweep_json,
    write_text_atomic,
)
from prrr.progress import Progress
from prrr.study.design import run_design
from prrr.study.executor import Executor, make_executor
from prrr.study.sweep_results import DesignOutcome, DesignResult, SweepResult

__all__ = ["run_sweep", "sweep_notes", "sweep_command"]


def run_sweep(
    sweep: Sweep,
    out: Path,
    executor: Executor | None = None,
    resume: bool = False,
    progress: Progress | None = None,
    figures: bool = True,
    workers: int | None = None,
    dask: str | None = None,
) -> SweepResult:
    """Run every design of ``sweep`` not stored yet and write ``sweep.csv``, ``sweep.json``, ``sweep.md``
    and the figures into ``out``.

    Args:
        out: the sweep's folder (see :func:`prrr.io.sweep_tables.prepare_folder`).
        executor: where designs run; None makes one from ``workers`` and ``dask``
            (:func:`prrr.study.executor.make_executor`) and closes it at the end.
        resume: take designs already in ``out``'s store instead of running them again.
        progress: ``progress("designs", done, total)`` as designs finish, or None.
        figures: write the PNG figures.

    On a signal (a KeyboardInterrupt: :mod:`prrr.app.signals`) the executor is stopped and the exception
    propagates: every design finished so far is in the store, for ``--resume``.
    """
    t0 = time.perf_counter()
    out = Path(out)
    prepare_folder(out, resume)
    store = DesignStore(out / "designs")
    outcomes: dict[str, DesignOutcome] = {}
    stored: set[str] = set()
    if resume:
        for d in sweep.runnable:
            found = store.read(d.key)
            if found is not None:
                outcomes[d.key] = found
                stored.add(d.key)
    todo = [d for d in sweep.runnable if d.key not in outcomes]
    lost: dict[str, str] = {}
    total, done = len(sweep.runnable), len(outcomes)
    own = executor is None
    executor = executor if executor is not None else make_executor(workers, dask, preload=["prrr.study.design"])
    with executor if own else nullcontext(executor):  # one made here is closed here (stopped on an error)
        if progress is not None:
            progress("designs", done, total)
        tasks = [(d.settings, _source(d)) for d in todo]
        for i, outcome, error in executor.completed(run_design, tasks):
            design = todo[i]
            if error is not None:
                lost[design.key] = error
            else:
                store.write(design.key, outcome, design.settings)
                outcomes[design.key] = outcome
            done += 1
            if progress is not None:
                progress("designs", done, total)
    designs = []
    for d in sweep.designs:
        if d.skipped is not None:
            designs.append(DesignResult(d, None, "skipped", d.skipped))
        elif d.key in lost:
            designs.append(DesignResult(d, None, "lost", lost[d.key]))
        else:
            designs.append(DesignResult(d, outcomes[d.key], "stored" if d.key in stored else "done"))
    result = SweepResult(sweep, tuple(designs), executor.description, executor.workers, time.perf_counter() - t0)
    table = sweep_table(result)
    write_sweep_csv(out / "sweep.csv", table)
    write_text_atomic(out / "sweep.md", sweep_markdown(sweep, table))
    if figures:
        write_sweep_figures(table, out)
    write_sweep_json(out / "sweep.json", result)
    return result


def _source(design: Design) -> str:
    """The experiment file of a design that runs (a skipped one has none)."""
    if design.experiment is None:
        raise ValueError(f"design {design.id} is skipped: it has no experiment to run")
    return design.experiment.source


def sweep_notes(result: SweepResult) -> list[str]:
    """One-line notes for the CLI: failed, skipped and lost designs."""
    out = []
    failed = result.failed
    if failed:
        rows = failed[0].outcome.rows if failed[0].outcome is not None else ()
        first = next(r for r in rows if r.error)
        out.append(
            f"{len(failed)} of {len(result.designs)} designs had a failing variant (see the error column of "
            f"sweep.csv), e.g. {failed[0].design.id} {first.variant}: {first.error}"
        )
    if result.count("skipped"):
        out.append(f"{result.count('skipped')} designs skipped as out of reach (on_unreachable: skip; see sweep.md)")
    if result.count("lost"):
        out.append(f"{result.count('lost')} designs were lost by the executor and not computed; rerun with --resume")
    return out


def sweep_command(
    path: Path | None,
    out: Path | None,
    resume: bool,
    quiet: bool,
    figures: bool,
    workers: int | None,
    dask: str | None,
) -> None:
    """``prrr sweep``: the designs' notes (the first three kinds), the sweep's notes and where the results are.

    Raises:
        Interrupted: a signal (Ctrl-C, SIGTERM, SIGHUP); the designs finished so far are stored, for
            ``--resume``.
    """
    sweep = load_sweep(path or default_experiment().with_name("sweep_rails.yaml"))
    design_notes = list(dict.fromkeys(n for d in sweep.runnable if d.experiment for n in d.experiment.notes))
    for message in design_notes[:3]:
        note(message)
    if len(design_notes) > 3:
        note(f"and {len(design_notes) - 3} more notes of the same kind")
    out = out or Path("results") / sweep.name
    try:
        with TqdmProgress() as bars:
            result = run_sweep(
                sweep,
                out,
                resume=resume,
                progress=None if quiet else bars,
                figures=figures,
                workers=workers,
                dask=dask,
            )
    except KeyboardInterrupt as exc:
        raise Interrupted(
            exc, f"the designs finished so far are stored in {out}/designs/: rerun with --resume to continue"
        ) from None
    for message in sweep_notes(result):
        note(message)
    print(
        f"{sweep.name}: {len(sweep.designs)} designs ({result.count('done')} run, {result.count('stored')} "
        f"from the store, {result.count('skipped')} skipped) on {result.executor} in {result.seconds:.1f} s"
    )
    print(f"results: {out}/")
