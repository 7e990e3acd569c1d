"""Benchmark of the stages of the real paper run: ``prrr run --no-video --no-mujoco`` on ``experiments/paper.yaml``.

Run: ``.venv/bin/python -m benchmarks.bench_paper [--repeats N]``, or as figure 4f of ``python -m benchmarks``
(:func:`bench_paper_stages`; quick mode: the first points of the line, without figures). Two measurements,
interleaved:

- the command itself, as a user runs it (a new process: start, imports, the pool on all cores, the
  seven variants, tables and figures): its wall time (target ≤ 8 s, issue "Time and progress") and the CPU
  time of all its processes (the fork server's workers included: the command runs under a launcher that
  is their subreaper, :func:`_measured`), the figure that load on a shared machine leaves comparable;
- the same run in one process (``workers=1``), every stage timed in wall and CPU time: each variant's
  optimisation and analysis (:func:`prrr.study.variant.run_variant`), and inside the path variants' trade-off
  sweep (:func:`prrr.optim.path.path_sweep`: the lattice costs, one DP per distinct lattice half-width with
  its sign pass, the evaluation and refinement of every bound's schedule), the tables and the figures.
  The stages are the package's own functions, wrapped with timers while the run lasts.

In full mode each repeat also runs the whole command (``prrr run`` with the MuJoCo checks and the seven
videos, as the README's first command runs it), its wall time (target ≤ 60 s) and CPU time measured alike.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import ctypes
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from benchmarks.timing import stats
from prrr.config.experiment import EXPERIMENTS_DIR, parse_experiment, read_document

__all__ = ["bench_paper_stages", "SECTIONS", "summary_rows", "TARGETS"]

TARGETS = {"analysis_seconds": 8.0, "whole_seconds": 60.0}

#: (module, attribute, stage label) of the functions timed in the one-process run; a label with ``{}`` takes
#: the first argument's variant name.
_STAGES = (
    ("prrr.study.study", "run_variant", "variant {}"),
    ("prrr.optim.path", "lattice_costs", "path sweeps: lattice costs (with the signs of det J_x)"),
    ("prrr.optim.path", "solve", "path sweeps: DPs and sign passes"),
    ("prrr.optim.path", "_finish", "path sweeps: schedules evaluated and refined"),
    ("prrr.app.run", "_write_study", "outputs (tables, figures, videos)"),
    ("prrr.app.run", "write_figure", "figures comparing the variants"),
    ("prrr.app.run", "write_variant_figures", "each variant's own figures"),
)


class _Clock:
    """Wall and CPU seconds spent in each stage (nested stages count in both)."""

    def __init__(self) -> None:
        self.wall: dict[str, float] = {}
        self.cpu: dict[str, float] = {}

    def wrap(self, fn: Callable[..., Any], label: str) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            name = label.format(getattr(args[1], "name", "?")) if "{}" in label else label
            t, c = time.perf_counter(), time.process_time()
            try:
                out = fn(*args, **kwargs)
                if hasattr(out, "__next__"):  # a generator (the lattice costs): time its consumption
                    out = list(out)
                return out
            finally:
                self.wall[name] = self.wall.get(name, 0.0) + time.perf_counter() - t
                self.cpu[name] = self.cpu.get(name, 0.0) + time.process_time() - c

        return timed


@contextlib.contextmanager
def _timed_stages(clock: _Clock) -> Iterator[None]:
    import importlib

    saved = []
    for module, attr, label in _STAGES:
        mod = importlib.import_module(module)
        saved.append((mod, attr, getattr(mod, attr)))
        setattr(mod, attr, clock.wrap(getattr(mod, attr), label))
    try:
        yield
    finally:
        for mod, attr, fn in saved:
            setattr(mod, attr, fn)


def _experiment_file(points: int, folder: Path) -> Path:
    """``experiments/paper.yaml``, or its first ``points`` points written into ``folder``."""
    if points >= 231:
        return EXPERIMENTS_DIR / "paper.yaml"
    import yaml

    data = copy.deepcopy(read_document(EXPERIMENTS_DIR / "paper.yaml"))
    data["trajectory"]["end"] = [round(0.25 + 0.001 * (points - 1), 12), 0.144]
    path = folder / "paper_start.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def _command(source: Path, out: Path, figures: bool, whole: bool = False) -> tuple[float, float]:
    """(wall, CPU) [s] of ``prrr run SOURCE --no-video --no-mujoco`` (``whole``: with the MuJoCo checks and the
    videos the file asks for) in a new process (all cores), the CPU time summed over every process it starts
    (:func:`_measured`, in a launcher process of its own)."""
    cmd = [sys.executable, "-m", "prrr", "run", str(source), "--out", str(out), "--force", "--quiet"]
    cmd += ([] if whole else ["--no-video", "--no-mujoco"]) + ([] if figures else ["--no-figures"])
    launcher = [sys.executable, "-m", "benchmarks.bench_paper", "--measure", *cmd]
    done = subprocess.run(launcher, check=True, capture_output=True, text=True, timeout=1800)
    measured = json.loads(done.stdout.strip().splitlines()[-1])
    return measured["wall"], measured["cpu"]


def _measured(cmd: list[str]) -> dict[str, float]:
    """Run ``cmd``; its wall time and the CPU time (user + system) [s] of it and of all its descendants.

    The pool's workers are children of its fork server, which may outlive the command by a moment: this
    process is made their subreaper (Linux ``PR_SET_CHILD_SUBREAPER``), so that they are reparented to it,
    and it waits for every one before reading its children's resource usage."""
    ctypes.CDLL(None, use_errno=True).prctl(36, 1, 0, 0, 0)  # 36: PR_SET_CHILD_SUBREAPER
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    with contextlib.suppress(ChildProcessError):
        while True:
            os.waitpid(-1, 0)
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return {"wall": wall, "cpu": use.ru_utime + use.ru_stime}


def _staged(source: Path, out: Path, figures: bool) -> tuple[float, float, _Clock]:
    """(wall, CPU) [s] of the same run in this process, one worker, and the stages' clock."""
    from prrr.app.run import run_experiment
    from prrr.config.experiment import load_experiment

    clock = _Clock()
    exp = load_experiment(source)
    t, c = time.perf_counter(), time.process_time()
    with _timed_stages(clock):
        run_experiment(exp, out, True, None, mujoco=False, video=False, figures=figures, log=lambda m: None)
    return time.perf_counter() - t, time.process_time() - c, clock


def bench_paper_stages(config, log) -> dict:
    """The paper run without video and MuJoCo: the command on all cores, and its stages in one process."""
    from prrr.study.executor import default_workers

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        source = _experiment_file(config.paper_points, folder)
        exp = parse_experiment(read_document(source), str(source))
        repeats = max(1, config.slow_repeats)
        figures = config.paper_points >= 231  # quick mode proves the harness runs: no figures (seconds each)
        log(f"paper stages: {config.paper_points} points, command on {default_workers()} cores, {repeats} repeats")
        command: list[float] = []
        command_cpu: list[float] = []
        walls: list[float] = []
        cpus: list[float] = []
        stage_wall: dict[str, list[float]] = {}
        stage_cpu: dict[str, list[float]] = {}
        whole: list[float] = []
        whole_cpu: list[float] = []
        for _ in range(repeats):  # interleaved: a change of load hits both alike
            wall, cpu = _command(source, folder / "command", figures)
            command.append(wall)
            command_cpu.append(cpu)
            if figures:  # full mode: the whole run too, as the README's first command runs it
                wall, cpu = _command(source, folder / "whole", figures, whole=True)
                whole.append(wall)
                whole_cpu.append(cpu)
            wall, cpu, clock = _staged(source, folder / "staged", figures)
            walls.append(wall)
            cpus.append(cpu)
            for name in clock.wall:
                stage_wall.setdefault(name, []).append(clock.wall[name])
                stage_cpu.setdefault(name, []).append(clock.cpu[name])
    fig: dict[str, Any] = {
        "title": "The paper run's stages (prrr run --no-video --no-mujoco, experiments/paper.yaml)",
        "points": config.paper_points,
        "figures": figures,
        "variants": [v.name for v in exp.variants],
        "workers": default_workers(),
        "command_seconds": stats(command),
        "command_cpu_seconds": stats(command_cpu),
        "load": os.getloadavg(),
        "one_process": {"wall": stats(walls), "cpu": stats(cpus)},
        "stages": {name: {"wall": stats(stage_wall[name]), "cpu": stats(stage_cpu[name])} for name in stage_wall},
        "note": "the command: a new process, imports and the pool's start included (CPU: all its processes); "
        "the stages: wall and CPU "
        "time in one process (workers=1), nested stages counted in both (a path variant holds its sweeps)",
    }
    if config.paper_points >= 231:
        med = fig["command_seconds"]["median"]
        target = TARGETS["analysis_seconds"]
        fig["target"] = {"value": target, "kind": "<=", "met": bool(med <= target)}
    if whole:
        fig["whole_seconds"], fig["whole_cpu_seconds"] = stats(whole), stats(whole_cpu)
        target = TARGETS["whole_seconds"]
        fig["whole_target"] = {"value": target, "kind": "<=", "met": bool(stats(whole)["median"] <= target)}
    return fig


def _s(st: dict, fmt: str = ".3g") -> str:
    return f"{st['median']:{fmt}} ({st['min']:{fmt}}–{st['max']:{fmt}}, n={st['repeats']})"


def _section(fig: dict) -> list[str]:
    out = [
        f"{fig['points']} points, variants {', '.join(fig['variants'])}"
        f"{'' if fig['figures'] else ' (quick mode: --no-figures)'}. The command on {fig['workers']} cores: "
        f"**{_s(fig['command_seconds'])} s** wall, {_s(fig['command_cpu_seconds'])} s CPU (all its processes; "
        f"load average {fig['load'][0]:.1f} at the end). In one process (one worker): "
        f"{_s(fig['one_process']['wall'])} s wall, {_s(fig['one_process']['cpu'])} s CPU.",
        "",
        "| stage (one process) | wall [s] | CPU [s] |",
        "|---|---|---|",
    ]
    out += [f"| {name} | {_s(st['wall'])} | {_s(st['cpu'])} |" for name, st in fig["stages"].items()]
    out.append("")
    if "target" in fig:
        t = fig["target"]
        out.append(f"Target (the command) {t['kind']} {t['value']:g} s: **{'met' if t['met'] else 'MISSED'}**.")
    if "whole_target" in fig:
        t = fig["whole_target"]
        out.append(
            f"The whole `prrr run` (MuJoCo checks and videos, a new process on {fig['workers']} cores): "
            f"**{_s(fig['whole_seconds'])} s** wall, {_s(fig['whole_cpu_seconds'])} s CPU; target {t['kind']} "
            f"{t['value']:g} s: **{'met' if t['met'] else 'MISSED'}**."
        )
    out.append(f"({fig['note']})")
    return out


SECTIONS = {"paper_stages": ("4f. The paper run's stages (no video, no MuJoCo)", _section)}


def summary_rows(figures: dict[str, Any], add) -> None:
    """The row of this figure in the targets table (``add(figure, measured, target, ok)``)."""
    f = figures.get("paper_stages", {})
    if "command_seconds" in f:
        add(
            f"`prrr run --no-video --no-mujoco` ({f['points']} points), {f['workers']} workers",
            f"{f['command_seconds']['median']:.1f} s ({f['command_cpu_seconds']['median']:.1f} CPU s; one process: "
            f"{f['one_process']['cpu']['median']:.1f} CPU s)",
            "≤ 8 s",
            f["target"]["met"] if "target" in f else None,
        )
    if "whole_seconds" in f:
        add(
            f"`prrr run` ({f['points']} points, MuJoCo checks and videos), {f['workers']} workers",
            f"{f['whole_seconds']['median']:.1f} s ({f['whole_cpu_seconds']['median']:.1f} CPU s)",
            "≤ 60 s",
            f["whole_target"]["met"],
        )


def main() -> int:
    from benchmarks.suite import FULL

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=FULL.slow_repeats)
    ap.add_argument("--points", type=int, default=231)
    ap.add_argument("--measure", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)  # the launcher of _command
    args = ap.parse_args()
    if args.measure is not None:
        print(json.dumps(_measured(args.measure)))
        return 0
    import dataclasses

    fig = bench_paper_stages(dataclasses.replace(FULL, slow_repeats=args.repeats, paper_points=args.points), print)
    print("\n".join(_section(fig)))
    return 0 if fig.get("target", {}).get("met", True) else 1


if __name__ == "__main__":
    sys.exit(main())
