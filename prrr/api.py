"""Whole studies from Python: what the ``prrr`` commands do, returning the typed results they write.

- :func:`~prrr.api.load_experiment`: an experiment file, or a mapping of its keys, checked (``prrr run``
  reads files the same way);
- :func:`~prrr.api.run_study`: every variant of an experiment (``prrr run``), as a :class:`~prrr.api.Study`,
  which gives one variant by name (:meth:`~prrr.api.Study.variant`), the ``trajectory.csv`` table as a
  pandas ``DataFrame`` (:meth:`~prrr.api.Study.to_frame`) and writes the files of ``prrr run``
  (:meth:`~prrr.api.Study.write`);
- :func:`~prrr.api.map_workspace`: the maps of ``prrr workspace``; :func:`~prrr.api.load_sweep` and
  :func:`~prrr.api.run_sweep`: the designs of ``prrr sweep``.

A tutorial with examples: ``docs/tutorials/python.md``.

The options are the command line's: ``mujoco`` (``--no-mujoco``), ``workers`` (``--workers``; here 1 by
default, this process, where the command line takes all cores), ``progress`` (bars on stderr, as without
``--quiet``; off by default here). The numbers are the command line's, bit for bit, whatever the number of
workers.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from prrr.app.progress import TqdmProgress
from prrr.app.run import write_study
from prrr.app.sweep import run_sweep as _sweep_into
from prrr.app.workspace import map_workspace as _map_into
from prrr.config.experiment import Experiment, parse_experiment
from prrr.config.experiment import load_experiment as _load_file
from prrr.config.sweep import Sweep, parse_sweep
from prrr.config.sweep import load_sweep as _load_sweep_file
from prrr.io.tables import trajectory_csv
from prrr.progress import Progress
from prrr.study import study as _study
from prrr.study.executor import make_executor
from prrr.study.results import StudyResult
from prrr.study.sweep_results import SweepResult
from prrr.study.variant import Log
from prrr.study.workspace import WorkspaceMaps, workspace_maps

if TYPE_CHECKING:
    import pandas

__all__ = ["Study", "load_experiment", "run_study", "map_workspace", "load_sweep", "run_sweep"]

#: An experiment given to the API: an :class:`~prrr.config.specs.Experiment`, a file's path, or a mapping of
#: its keys (read with :func:`~prrr.api.load_experiment`).
ExperimentLike = Experiment | str | Path | Mapping[str, Any]
#: What a ``progress`` argument takes: True draws the command line's bars on stderr, False (or None) nothing,
#: and a callable ``progress(label, done, total)`` (:data:`prrr.progress.Progress`) gets every stage.
ProgressLike = bool | Progress | None

_FRAMES_MISSING = (
    "Study.to_frame needs pandas, which prrr does not install by itself: pip install 'prrr-sim[frames]' "
    "(or pip install pandas)"
)


def load_experiment(source: str | Path | Mapping[str, Any], base_dir: str | Path | None = None) -> Experiment:
    """An experiment, checked: from a YAML file, or from a mapping of the file's keys.

    Args:
        source: the path of an experiment file, or a mapping with the keys of one (``{"name": "mine",
            "trajectory": {...}, ...}``; every key but ``name`` has the default of ``experiments/paper.yaml``).
        base_dir: where a relative ``trajectory.file`` of a mapping is read from; None: the working directory.
            A file's relative ``trajectory.file`` is always read from the file's own folder.

    Raises:
        ConfigError: a missing or unreadable file, or a key or value the experiment file refuses (the message
            names the file, or ``<memory>`` for a mapping, and the key path).
        ValueError: ``base_dir`` with a file's path (a file's own folder is its base).
    """
    if isinstance(source, Mapping):
        return parse_experiment(dict(source), base_dir=base_dir)
    if base_dir is not None:
        raise ValueError("base_dir is for a mapping; a file's relative trajectory.file is read from its own folder")
    return _load_file(source)


def load_sweep(source: str | Path | Mapping[str, Any]) -> Sweep:
    """A sweep, expanded into its designs and checked: from a sweep file, or a mapping of its keys.

    Raises:
        ConfigError: as ``prrr sweep`` refuses the file (naming the design and the key path).
    """
    if isinstance(source, Mapping):
        return parse_sweep(dict(source))
    return _load_sweep_file(source)


def _experiment(experiment: ExperimentLike) -> Experiment:
    return experiment if isinstance(experiment, Experiment) else load_experiment(experiment)


@contextmanager
def _progress(progress: ProgressLike) -> Iterator[tuple[Progress | None, Log | None]]:
    """The ``progress`` callback and ``log`` of a ``progress`` argument (the bars closed at the end)."""
    if progress is True:
        bars = TqdmProgress()
        try:
            yield bars, bars.write
        finally:
            bars.close()
    else:
        yield (progress or None), None


class Study(StudyResult):
    """A study's result (:class:`prrr.study.results.StudyResult`: ``experiment``, ``variants``, ``seconds``),
    with what a notebook asks of it.

    :meth:`~prrr.api.Study.variant` gives one :class:`~prrr.study.results.VariantResult` by name (its poses,
    path length ``s``, rails ``rho``, joint angles ``legs.theta``, ``efforts``, ``objective``, ``indicators``,
    ``feasible``, ``crossings``, MuJoCo checks ``sim``, and :meth:`~prrr.study.results.VariantResult.summary`);
    :meth:`~prrr.api.Study.to_frame` the ``trajectory.csv`` table; :meth:`~prrr.api.Study.write` the results
    folder of ``prrr run``.
    """

    __slots__ = ()

    def to_frame(self) -> pandas.DataFrame:
        """The ``trajectory.csv`` of the study as a pandas ``DataFrame``: its columns, in its order, and its
        values, each the float64 the CSV's text reads back to exactly (SI units; an empty cell is NaN; the
        flags ``singular`` (and ``feasible``, where every variant has constraints) are integers 0/1, as
        ``pandas.read_csv`` reads that file).

        Raises:
            ModuleNotFoundError: pandas is not installed (the ``frames`` extra).
        """
        try:
            import pandas
        except ModuleNotFoundError as exc:
            raise ModuleNotFoundError(_FRAMES_MISSING, name="pandas") from exc
        header, *rows = csv.reader(io.StringIO(trajectory_csv(self.variants)))
        return pandas.DataFrame({name: _column([row[j] for row in rows]) for j, name in enumerate(header)})

    def write(
        self,
        folder: str | Path,
        figures: bool = True,
        video: bool | None = None,
        force: bool = False,
        workers: int | None = 1,
        progress: ProgressLike = False,
    ) -> Path:
        """Write the results folder of ``prrr run --out folder``: the same files, byte for byte.

        Args:
            folder: the results folder, written completely or not at all, with the rules of ``prrr run``
                (a folder holding anything prrr does not write is refused, a fuller earlier run replaced
                only with ``force``).
            figures: write the PNG figures (``--no-figures``: False).
            video: write the MP4 videos (None: as the experiment's ``video.enabled`` says).
            workers: processes drawing the figures and videos (None: all cores; 1: in this process).
            progress: see :func:`~prrr.api.run_study`.

        Returns:
            ``folder``, as a :class:`~pathlib.Path`.

        Raises:
            PrrrError: the folder may not be replaced (the message says why).
        """
        with _progress(progress) as (shown, log):
            write_study(
                self, Path(folder), force=force, progress=shown, video=video, figures=figures, log=log, workers=workers
            )
        return Path(folder)


def _column(cells: list[str]) -> np.ndarray | list[str]:
    """One CSV column as ``pandas.read_csv`` types it: whole numbers (the flags), else numbers (an empty cell
    NaN; Python's ``float``, exact for the shortest round-trip text the CSV holds), else text."""
    try:
        return np.array([int(c) for c in cells], dtype=np.int64)
    except ValueError:
        pass
    try:
        return np.array([float(c) if c else np.nan for c in cells], dtype=np.float64)
    except ValueError:
        return cells


def run_study(
    experiment: ExperimentLike, mujoco: bool = True, workers: int | None = 1, progress: ProgressLike = False
) -> Study:
    """Run every variant of an experiment, as ``prrr run`` does, and write nothing.

    Args:
        experiment: an :class:`~prrr.config.specs.Experiment`, or what :func:`~prrr.api.load_experiment` reads.
        mujoco: run the MuJoCo checks the experiment's ``mujoco:`` section enables (``--no-mujoco``: False).
        workers: processes running the variants (1, the default: one after the other in this process; None:
            all cores, the command line's default). The results are the same bit for bit either way.
            Worker processes start by importing the caller's ``__main__``: a script that asks for more than
            one puts its calls under ``if __name__ == "__main__":`` (a notebook needs nothing).
        progress: True draws the command line's progress bars on stderr; a callable gets
            ``progress(label, done, total)``; False nothing. Notes (``prrr: note: ...``) go to stderr.

    Returns:
        The :class:`~prrr.api.Study`.
    """
    exp = _experiment(experiment)
    with _progress(progress) as (shown, log), make_executor(workers, preload=["prrr.study.study"]) as executor:
        result = _study.run_study(exp, shown, mujoco=mujoco, log=log, executor=executor)
    return Study._make(result)


def map_workspace(
    experiment: ExperimentLike,
    out: str | Path | None = None,
    workers: int | None = 1,
    progress: ProgressLike = False,
    figures: bool = True,
    force: bool = False,
) -> WorkspaceMaps:
    """Map every variant over the experiment's ``workspace:`` grid, as ``prrr workspace`` does.

    Args:
        experiment: as :func:`~prrr.api.run_study`'s; it must have a ``workspace:`` section.
        out: the results folder to write (``workspace.csv``, ``summary.json``, ``workspace.md``, the figures),
            with ``prrr workspace``'s rules; None writes nothing.
        workers: processes for the optimisation (1, the default: this process; None: every usable CPU, as the
            command line); the maps do not depend on it. More than one: see :func:`~prrr.api.run_study`.
        progress: as :func:`~prrr.api.run_study`'s.
        figures: write the PNG figures (``--no-figures``: False), when ``out`` is given.
        force: replace a fuller earlier map folder (``--force``), when ``out`` is given.

    Returns:
        The maps (:class:`prrr.study.workspace.WorkspaceMaps`: one :class:`~prrr.study.workspace.PoseMap`
        per variant).
    """
    exp = _experiment(experiment)
    with _progress(progress) as (shown, _):
        if out is not None:
            return _map_into(exp, Path(out), force=force, progress=shown, figures=figures, workers=workers)
        with make_executor(workers, preload=["prrr.study.workspace"]) as executor:
            return workspace_maps(exp, executor, shown)


def run_sweep(
    sweep: Sweep | str | Path | Mapping[str, Any],
    out: str | Path,
    workers: int | None = 1,
    dask: str | None = None,
    resume: bool = False,
    progress: ProgressLike = False,
    figures: bool = True,
) -> SweepResult:
    """Run every design of a sweep into its folder, as ``prrr sweep`` does.

    Args:
        sweep: a :class:`~prrr.config.sweep.Sweep`, or what :func:`~prrr.api.load_sweep` reads.
        out: the sweep's folder (``sweep.csv``, ``sweep.json``, ``sweep.md``, the figures, and ``designs/``, the
            store of finished designs that ``resume`` reads).
        workers: local worker processes (1, the default: this process; None: all cores, as the command line);
            with ``dask="local"``, the LocalCluster's. More than one: see :func:`~prrr.api.run_study`.
        dask: None for the local pool, ``"local"`` for a new Dask LocalCluster, else a scheduler's address
            (``tcp://host:8786``); needs the ``cluster`` extra.
        resume: keep the designs an interrupted sweep stored, run the others.
        progress: as :func:`~prrr.api.run_study`'s (one stage, ``designs``).
        figures: write the PNG figures.

    Returns:
        The sweep's result (:class:`prrr.study.sweep_results.SweepResult`); the same ``sweep.csv`` on any
        executor with any number of workers.
    """
    expanded = sweep if isinstance(sweep, Sweep) else load_sweep(sweep)
    with _progress(progress) as (shown, _):
        return _sweep_into(
            expanded, Path(out), resume=resume, progress=shown, figures=figures, workers=workers, dask=dask
        )
