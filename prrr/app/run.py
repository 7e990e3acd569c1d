"""``prrr run``: an experiment into its results folder: tables, summary, figures and videos, atomically.

The study (:func:`prrr.study.study.run_study`) runs the variants on an executor; then the tables are
written here and every figure and video is a task of its own on the same executor (:func:`_write_study`),
the videos first, so that the tasks left at the end are the short ones and no core waits for a long one.
The files are the same bytes for any number of workers.
"""

from __future__ import annotations

import time
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path

from prrr.app.console import default_experiment, note
from prrr.app.progress import TqdmProgress
from prrr.config.experiment import Experiment, VideoSpec, load_experiment
from prrr.core.inertia import MassDescription
from prrr.errors import RenderError
from prrr.io.figures import figure_names, write_figure, write_variant_figures
from prrr.io.folders import Contents, atomic_folder
from prrr.io.names import slug
from prrr.io.summary import summary_dict, summary_table
from prrr.io.tables import write_csv, write_summary
from prrr.io.video import render_variant
from prrr.progress import Progress
from prrr.study.executor import Executor, Serial, gather, make_executor
from prrr.study.results import StudyResult, VariantResult
from prrr.study.study import run_study
from prrr.study.variant import Log, to_stderr

__all__ = ["run_experiment", "write_study", "run_command"]


@dataclass(frozen=True)
class _Video:
    """One variant's video, as a task (see :func:`_write_study`)."""

    res: VariantResult
    path: Path
    spec: VideoSpec
    inertia: MassDescription

    def __call__(self, progress: Progress | None) -> str | None:
        try:
            render_variant(self.res, self.path, self.spec, progress, self.inertia)
        except RenderError as exc:
            return f"video skipped: {exc}"
        return None


@dataclass(frozen=True)
class _VariantFigures:
    """One variant's own figures (its MuJoCo checks), as a task."""

    res: VariantResult
    folder: Path

    def __call__(self, progress: Progress | None) -> str | None:
        write_variant_figures(self.res, self.folder)
        return None


@dataclass(frozen=True)
class _StudyFigure:
    """One figure comparing the variants, as a task."""

    study: StudyResult
    folder: Path
    name: str

    def __call__(self, progress: Progress | None) -> str | None:
        write_figure(self.study, self.folder, self.name)
        return None


_Output = _Video | _VariantFigures | _StudyFigure


def _write_output(output: _Output, progress: Progress | None) -> str | None:
    """Write one output (a task of :func:`_write_study`); a one-line note when it could not, else None."""
    return output(progress)


def run_experiment(
    exp: Experiment,
    out: Path,
    force: bool = False,
    progress: Progress | None = None,
    mujoco: bool = True,
    video: bool | None = None,
    figures: bool = True,
    log: Log | None = None,
    label: str = "",
    workers: int | None = 1,
) -> StudyResult:
    """Run ``exp`` and write ``trajectory.csv``, ``summary.json``, figures and videos into ``out``, atomically.

    Args:
        out: results folder; written completely or not at all (see :func:`prrr.io.folders.atomic_folder`).
        force: replace a fuller earlier run (one with videos, MuJoCo checks, figures or variants that
            this run would not write again); never the experiment file, the working directory or
            anything prrr did not write (see :func:`prrr.io.folders.check_target`).
        progress: ``progress(label, done, total)`` of each stage, or None.
        mujoco: run the MuJoCo checks the file enables (False: none).
        video: write the videos (None: as the file says).
        figures: write the PNG figures.
        log: where one-line notes go (MuJoCo problems, a video that could not be rendered); default stderr.
        label: put in front of every progress stage's label (``prrr report`` names the experiment).
        workers: processes running the variants (and their figures and videos) in parallel, None for all
            cores; 1 runs them one after the other in this process. The files are the same bytes either way.
    """
    want_video = video if video is not None else exp.video.enabled
    shown = _labelled(progress, label)
    with (
        _folder(exp, out, force, mujoco, figures, want_video) as tmp,
        make_executor(workers, preload=[__name__]) as executor,
    ):
        study = run_study(exp, shown, mujoco=mujoco, log=log, executor=executor)
        _write_study(study, tmp, executor, figures, want_video, shown, log)
    return study


def write_study(
    study: StudyResult,
    out: Path,
    force: bool = False,
    progress: Progress | None = None,
    video: bool | None = None,
    figures: bool = True,
    log: Log | None = None,
    workers: int | None = 1,
) -> None:
    """Write a study computed already into ``out``, atomically: the files :func:`run_experiment` writes for
    it, byte for byte (the MuJoCo checks are those the study ran).

    Args:
        out, force, progress, video, figures, log: as :func:`run_experiment`'s.
        workers: processes drawing the variants' figures and videos (None: all cores; 1: in this process).
    """
    exp = study.experiment
    want_video = video if video is not None else exp.video.enabled
    mujoco = any(res.sim.ran() for res in study.variants)
    with (
        _folder(exp, out, force, mujoco, figures, want_video) as tmp,
        make_executor(workers, preload=[__name__]) as executor,
    ):
        _write_study(study, tmp, executor, figures, want_video, progress, log)


def _labelled(progress: Progress | None, label: str) -> Progress | None:
    """``progress`` with ``<label>: `` in front of every stage's label (none for an empty ``label``)."""
    if progress is None or not label:
        return progress
    inner = progress

    def shown(stage: str, done: int, total: int) -> None:
        inner(f"{label}: {stage}", done, total)

    return shown


def _write_study(
    study: StudyResult,
    folder: Path,
    executor: Executor,
    figures: bool,
    video: bool,
    progress: Progress | None,
    log: Log | None,
) -> None:
    """The study's tables, then (``video``, ``figures``) its videos and figures, one task each on ``executor``:
    the videos first (the longest tasks), then the figures comparing the variants, then each variant's own.
    The notes of outputs that could not be written (a video without OpenGL) go to ``log``, each once."""
    write_csv(folder / "trajectory.csv", study.variants)
    write_summary(folder / "summary.json", summary_dict(study))
    exp = study.experiment
    outputs: list[_Output] = []
    if video:
        outputs += [
            _Video(res, folder / f"{slug(res.variant.name)}.mp4", exp.video, exp.inertia) for res in study.variants
        ]
    if figures:
        outputs += [_StudyFigure(study, folder, name) for name in figure_names(study, variants=False)]
        outputs += [_VariantFigures(res, folder) for res in study.variants]
    if not outputs:
        return
    here = isinstance(executor, Serial)  # a task in this process draws its own stages (a video's frames)
    label = " and ".join(["videos"] * video + ["figures"] * figures)
    notes = gather(executor, _write_output, [(o, progress if here else None) for o in outputs], label, progress)
    for message in dict.fromkeys(notes):
        if message is not None:
            (log or to_stderr)(f"prrr: {message}")


def _folder(
    exp: Experiment, out: Path, force: bool, mujoco: bool, figures: bool, video: bool
) -> AbstractContextManager[Path]:
    """The temporary folder that becomes ``out`` once a run of ``exp`` has written it (keeping its file)."""
    source = Path(exp.source)
    keep = (source,) if source.is_file() else ()
    return atomic_folder(Path(out), force=force, keep=keep, expected=_expected(exp, mujoco, figures, video))


def _expected(exp: Experiment, mujoco: bool, figures: bool, video: bool) -> Contents:
    """What :func:`run_experiment` will write for ``exp`` (to compare with a folder it would replace)."""
    names = frozenset(v.name for v in exp.variants)
    enabled = {"static": exp.mujoco.static_check, "replay": exp.mujoco.replay, "dynamics": exp.mujoco.dynamics}
    checks = frozenset((c, n) for c, on in enabled.items() if on and mujoco for n in names)
    return Contents(names, checks, figures, frozenset(f"{slug(n)}.mp4" for n in names) if video else frozenset())


def run_command(
    path: Path | None,
    out: Path | None,
    force: bool,
    quiet: bool,
    mujoco: bool,
    video: bool | None,
    figures: bool,
    workers: int | None,
) -> None:
    """``prrr run``: the experiment at ``path`` (default ``experiments/paper.yaml``) into ``out`` (default
    ``results/<name>/``); prints the summary table and where the results are."""
    exp = load_experiment(path or default_experiment())
    for message in exp.notes:
        note(message)
    out = out or Path("results") / exp.name
    t0 = time.perf_counter()
    with TqdmProgress() as bars:
        study = run_experiment(
            exp,
            out,
            force=force,
            progress=None if quiet else bars,
            mujoco=mujoco,
            video=video,
            figures=figures,
            log=bars.write,
            workers=workers,
        )
    print(summary_table(study))
    stages = _stages(_expected(exp, mujoco, figures, video if video is not None else exp.video.enabled))
    print(f"results: {out}/ (done in {time.perf_counter() - t0:.1f} s: {stages})")


def _stages(contents: Contents) -> str:
    """What a run did, for its last line: ``optimisation, MuJoCo checks, videos, tables and figures``, less
    what it did not do."""
    done = ["optimisation"] + ["MuJoCo checks"] * bool(contents.checks) + ["videos"] * bool(contents.videos)
    done += ["tables"] + ["figures"] * contents.figures
    return f"{', '.join(done[:-1])} and {done[-1]}"
