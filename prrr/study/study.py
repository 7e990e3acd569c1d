"""A whole experiment: every variant on an executor.

One path for any executor (:mod:`prrr.study.executor`): each variant is a task; in this process
(:class:`~prrr.study.executor.Serial`) a task reports its own stages, on a pool the progress counts
finished variants. This layer knows nothing of outputs: the command line writes them once the study is
back (:mod:`prrr.app.run`), as tasks of their own.
"""

from __future__ import annotations

import time

from prrr.config.experiment import Experiment
from prrr.progress import Progress
from prrr.study.executor import Executor, Serial, gather
from prrr.study.results import StudyResult, VariantResult
from prrr.study.variant import Log, run_variant, to_stderr, variant_notes

__all__ = ["run_study"]


def run_study(
    exp: Experiment,
    progress: Progress | None = None,
    mujoco: bool = True,
    log: Log | None = None,
    executor: Executor | None = None,
) -> StudyResult:
    """Run every variant of ``exp``, with the MuJoCo checks its ``mujoco`` section asks for.

    The variants are handed out dearest first (path optimisers, then more redundant rails), so that the
    slowest does not start last; the results are the same whatever the executor and its workers, and
    come back in the experiment's order.

    Args:
        exp: the experiment.
        progress: ``progress(label, done, total)``, or None. In this process each variant's own stages
            (its optimiser, its replay); on a pool the finished variants (the stage ``variants``).
        mujoco: False skips every MuJoCo check whatever the file says.
        log: where the notes go, once every variant is back, in the experiment's order
            (:func:`prrr.study.variant.variant_notes`); default stderr.
        executor: where the variants run (None: one after the other in this process).
    """
    t0 = time.perf_counter()
    executor = executor if executor is not None else Serial()
    here = isinstance(executor, Serial)  # a task run in this process may draw its own progress
    order = sorted(
        range(len(exp.variants)),
        key=lambda i: (exp.variants[i].optimizer.entry.per_pose, -exp.variants[i].manipulator.dokr, i),
    )
    tasks = [(exp, i, mujoco, progress if here else None) for i in order]
    done = gather(executor, _variant_task, tasks, "variants", None if here else progress)
    by_index = dict(zip(order, done, strict=True))
    results = tuple(by_index[i] for i in range(len(order)))
    log = log or to_stderr
    for res in results:
        for note in variant_notes(res):
            log(note)
    return StudyResult(exp, results, time.perf_counter() - t0)


def _variant_task(exp: Experiment, index: int, mujoco: bool, progress: Progress | None) -> VariantResult:
    """One variant of a study as a worker runs it; the notes are the caller's."""
    return run_variant(exp, exp.variants[index], progress, mujoco=mujoco, log=_silent)


def _silent(message: str) -> None:
    """A worker's ``log``: :func:`run_study` notes what the results it gets back say."""
