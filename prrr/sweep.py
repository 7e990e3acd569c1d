"""Running a design sweep: every design of a sweep file on an executor, stored as it finishes.

``run_design`` is the task a worker runs (a top-level function of plain arguments, so that a process pool
or a Dask worker on another machine can run it); :func:`run_sweep` expands nothing itself (see
:mod:`prrr.description.sweep`), sends the designs that are not stored yet to the executor
(:mod:`prrr.executor`), stores each outcome under its content hash as it arrives, and writes the outputs
(:mod:`prrr.outputs.sweep_tables`, ``sweep_figures``, ``sweep_report``) in design order, so that their
bytes do not depend on the executor, the number of workers or interruptions.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from prrr.description.experiment import parse_experiment
from prrr.description.schema import one_line
from prrr.description.sweep import Sweep
from prrr.executor import Executor, make_executor
from prrr.outputs.sweep_figures import write_sweep_figures
from prrr.outputs.sweep_report import sweep_markdown
from prrr.outputs.sweep_tables import (
    DesignStore,
    prepare_folder,
    sweep_table,
    write_sweep_csv,
    write_sweep_json,
    write_text_atomic,
)
from prrr.pipeline import Progress, run_variant
from prrr.progress import TqdmProgress
from prrr.results import VariantResult
from prrr.sweep_results import DesignOutcome, DesignResult, DesignRow, SweepResult

__all__ = ["run_design", "run_sweep", "design_row", "sim_problem", "notes"]


def sim_problem(res: VariantResult) -> str:
    """One line when a MuJoCo check of the variant failed or its replay went unstable, else ""."""
    sim = res.sim
    problems = [f"MuJoCo {name} failed: {error}" for name, _, error in sim.ran() if error is not None]
    if sim.replay is not None and not sim.replay.replay.stable:
        problems += [p for p in sim.replay.problems() if p.startswith("MuJoCo replay went unstable")]
    return one_line("; ".join(problems))


def design_row(res: VariantResult) -> DesignRow:
    """The sweep's figures of one variant's result (see :class:`prrr.sweep_results.DesignRow`)."""
    s = res.summary()
    return DesignRow(
        variant=res.variant.name,
        peak_torque_norm=s["peak_torque_norm"],
        mean_torque_norm=s["mean_torque_norm"],
        max_abs_torque=s["max_abs_torque"],
        max_rail_force=s.get("max_abs_force"),
        rail_travel=s.get("rail_travel", 0.0),
        near_singular_points=s["near_singular_points"],
        infeasible_points=s.get("infeasible_points"),
        error=sim_problem(res),
    )


def run_design(settings: Any, source: str) -> DesignOutcome:
    """Run one design: every variant, its optimiser and the MuJoCo checks its file enables (no video).

    The task of every executor. A variant that raises is recorded with its one-line error and the other
    variants go on; ``settings`` is the design's experiment mapping (already checked by the sweep).
    """
    t0 = time.perf_counter()
    exp = parse_experiment(settings, source=source)
    rows = []
    for variant in exp.variants:
        try:
            rows.append(design_row(run_variant(exp, variant, None, mujoco=True)))
        except Exception as exc:  # noqa: BLE001 - a design's failure is a result, the sweep goes on
            rows.append(DesignRow(variant.name, error=one_line(f"{type(exc).__name__}: {exc}")))
    return DesignOutcome(tuple(rows), time.perf_counter() - t0)


def run_sweep(
    sweep: Sweep,
    out: Path,
    executor: Executor | None = None,
    resume: bool = False,
    progress: bool | Progress = True,
    figures: bool = True,
    workers: int | None = None,
    dask: str | None = None,
) -> SweepResult:
    """Run every design of ``sweep`` not stored yet and write ``sweep.csv``, ``sweep.json``, ``sweep.md``
    and the figures into ``out``.

    Args:
        out: the sweep's folder (see :func:`prrr.outputs.sweep_tables.prepare_folder`).
        executor: where designs run; None makes one from ``workers`` and ``dask``
            (:func:`prrr.executor.make_executor`) and closes it at the end.
        resume: take designs already in ``out``'s store instead of running them again.
        progress: a bar over the designs on stderr (True), none (False), or a ``progress(label, done,
            total)`` callback.
        figures: write the PNG figures.

    On Ctrl-C (KeyboardInterrupt) the executor is stopped and the exception propagates: every design
    finished so far is in the store, for ``--resume``.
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
    bars: Any = TqdmProgress(progress) if isinstance(progress, bool) else progress
    total, done = len(sweep.runnable), len(outcomes)
    own = executor is None
    executor = executor if executor is not None else make_executor(workers, dask, preload=[__name__])
    try:
        bars("designs", done, total)
        tasks = [(d.settings, d.experiment.source) for d in todo]
        for i, outcome, error in executor.completed(run_design, tasks):
            design = todo[i]
            if error is not None:
                lost[design.key] = error
            else:
                store.write(design.key, outcome, design.settings)
                outcomes[design.key] = outcome
            done += 1
            bars("designs", done, total)
    finally:
        if isinstance(bars, TqdmProgress):
            bars.close()
        if own:
            executor.close()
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


def notes(result: SweepResult) -> list[str]:
    """One-line notes for the CLI: failed, skipped and lost designs."""
    out = []
    failed = result.failed
    if failed:
        first = next(r for r in failed[0].outcome.rows if r.error)
        out.append(
            f"{len(failed)} of {len(result.designs)} designs had a failing variant (see the error column of "
            f"sweep.csv), e.g. {failed[0].design.id} {first.variant}: {first.error}"
        )
    if result.count("skipped"):
        out.append(f"{result.count('skipped')} designs skipped as out of reach (on_unreachable: skip; see sweep.md)")
    if result.count("lost"):
        out.append(f"{result.count('lost')} designs were lost by the executor and not computed; rerun with --resume")
    return out
