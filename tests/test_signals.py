"""Every command stops cleanly on a signal: SIGINT, SIGTERM or SIGHUP sent to the prrr process alone (as
``kill``, ``timeout``, schedulers and container runtimes send them) and Ctrl-C sent to its process group
(as a terminal sends it). Within 5 s every process it started (its pool's workers and fork server, its
Dask cluster's workers, an ffmpeg writing a video) is gone; it exits 128 + the signal's number (130, 143,
129); the last line of stderr, and the only one saying so, is ``prrr: interrupted...``; there is no
traceback (neither its own nor a worker's); nothing is half-written; a sweep's finished designs stay in
its store for ``--resume``.

Each case is a real ``python -m prrr`` in a session of its own. The test waits until it is working (a
stage's ``started`` line on its stderr, and where the case says so its workers, its ffmpeg or a stored
design among what it has made), sends the signal, and watches the session through /proc until no process
of it is left. Every wait polls and is bounded; the cases of a command run side by side; a case that
goes wrong is cleaned up by the pids of its session.
"""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import NamedTuple

import pytest
import yaml

from prrr.app.signals import SIGNALS, Stop, exit_status, stopping
from prrr.errors import RenderError
from prrr.io.sweep_tables import DesignStore
from prrr.io.video import gl

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads the processes from /proc")

START = 240.0  # s: the most a case may take to be working, on a loaded 2-core machine
GONE = 5.0  # s: the most every process of a case may take to end after the signal
POLL = 0.05  # s

GA = {"population": 60, "generations": 400}  # long enough never to finish before the signal
RUN = {
    "name": "sig",
    "trajectory": {"start": [0.25, 0.144], "end": [0.48, 0.144], "step": 0.001},
    "variants": [
        {"name": "3-RRR", "redundant_legs": []},
        {"name": "1-DOKR", "redundant_legs": [1]},
        {"name": "2-DOKR", "redundant_legs": [1, 2]},
        {"name": "3-DOKR", "redundant_legs": [1, 2, 3]},
    ],
    "optimizer": {"ga": GA},
    "mujoco": {"static_check": False, "replay": False},
    "video": {"enabled": False},
}
# The videos follow the variants (quick ones here); slow frames: ffmpeg lives long.
VIDEO = {
    **RUN,
    "variants": RUN["variants"][:2],
    "optimizer": {"ga": {"population": 10, "generations": 5}},
    "video": {"enabled": True, "width": 1600, "height": 1200},
}
RENDER = {
    "name": "sigrender",
    "trajectory": {"start": [0.30, 0.144], "end": [0.34, 0.144], "step": 0.001},
    "variants": [{"name": "3-RRR", "redundant_legs": []}],
    "mujoco": {"static_check": False, "replay": True},
    "video": {"enabled": True, "width": 1600, "height": 1200},
}
WORKSPACE = {
    **RUN,
    "variants": [{"name": "3-RRR", "redundant_legs": []}, {"name": "2-DOKR", "redundant_legs": [1, 2]}],
    "optimizer": {"ga": {"population": 60, "generations": 200}},
    "load": {"force": 46.46, "direction": [-1, 0]},
    "workspace": {"x": [-0.1, 0.65], "y": [-0.22, 0.5], "step": 0.004, "phi_deg": 0},
}
SWEEP = {
    "name": "sigsweep",
    "trajectory": {"start": [0.25, 0.144], "end": [0.27, 0.144], "step": 0.001},
    "variants": [{"name": "3-RRR", "redundant_legs": []}, {"name": "DOKR", "redundant_legs": [1]}],
    "optimizer": {"ga": {"population": 30, "generations": 100}},
    "mujoco": {"static_check": False, "replay": False},
    "sweep": {
        "parameters": {
            "manipulator.rail_limits": [[0.05, 0.1], [0.0, 0.1], [0.05, 0.15], [0.0, 0.15], [0.0, 0.2], [0.05, 0.25]],
            "variants[1].redundant_legs": [[1], [2], [3], [1, 2], [1, 3], [2, 3], [1, 2, 3]],
        }
    },
}


def _gl_available() -> bool:
    try:
        gl.gl_context(16, 16)
    except RenderError:
        return False
    return True


needs_gl = pytest.mark.skipif(not _gl_available(), reason="no OpenGL backend (install libegl1 libegl-mesa0)")


def session(sid: int) -> dict[int, str]:
    """The live processes of session ``sid``: pid → its command line (zombies left out)."""
    found = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            cmdline = Path(f"/proc/{entry}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if int(fields[3]) == sid and fields[0] not in "ZX":
            found[int(entry)] = cmdline or stat[stat.index("(") + 1 : stat.rindex(")")]
    return found


class Seen(NamedTuple):
    """What a case shows of itself while it runs."""

    err: str
    processes: dict[int, str]
    folder: Path


Ready = Callable[[Seen], bool]


def started(label: str) -> Ready:
    return lambda seen: f"{label}: started" in seen.err


def with_workers(label: str, n: int, kind: str = "multiprocessing.forkserver") -> Ready:
    """The stage has started and ``n`` processes of ``kind`` work for it (a fork server's children)."""

    def ready(seen: Seen) -> bool:
        ours = [c for c in seen.processes.values() if kind in c]
        return started(label)(seen) and len(ours) >= n + (kind == "multiprocessing.forkserver")

    return ready


def with_ffmpeg(label: str) -> Ready:
    return lambda seen: started(label)(seen) and any("ffmpeg" in c for c in seen.processes.values())


def with_design(label: str = "designs") -> Ready:
    return lambda seen: started(label)(seen) and any((seen.folder / "out" / "designs").glob("*.json"))


class Case(NamedTuple):
    name: str
    args: list[str]  # after `python -m prrr`, run in the case's folder (holding exp.yaml)
    doc: dict
    signum: int
    group: bool  # Ctrl-C: the signal to the process group, else to the prrr process alone
    ready: Ready


class Outcome(NamedTuple):
    code: int | None
    err: str
    ended: float  # s from the signal until the session had no process left
    left: dict[int, str]  # processes still there after GONE seconds (killed since)
    files: list[str]  # every file and folder left in the case's folder (but exp.yaml and the stderr file)


def _hangup_default() -> None:
    """A command started from a terminal: SIGHUP at its default, even where the test runner inherited it
    ignored (``nohup``), which the command rightly keeps ignored (test_a_sighup_ignored_as_nohup_does_...)."""
    signal.signal(HUP, signal.SIG_DFL)


def run_case(case: Case, folder: Path) -> Outcome:
    folder.mkdir()
    (folder / "exp.yaml").write_text(yaml.safe_dump(case.doc, sort_keys=False), encoding="utf-8")
    env = {**os.environ, "MPLBACKEND": "Agg", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    with open(folder / "stderr.txt", "w", encoding="utf-8") as err_file:
        proc = subprocess.Popen(
            [sys.executable, "-m", "prrr", *case.args],
            cwd=folder,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=err_file,
            start_new_session=True,
            preexec_fn=_hangup_default,
        )
    err = lambda: (folder / "stderr.txt").read_text(encoding="utf-8", errors="replace")  # noqa: E731
    try:
        deadline = time.monotonic() + START
        while not case.ready(Seen(err(), session(proc.pid), folder)):
            if proc.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"{case.name}: never working (exit {proc.poll()}):\n{err()[-2000:]}")
            time.sleep(POLL)
        t0 = time.monotonic()
        (os.killpg if case.group else os.kill)(proc.pid, case.signum)
        while session(proc.pid) and time.monotonic() - t0 < GONE:
            time.sleep(POLL)
        ended = time.monotonic() - t0
        left = session(proc.pid)
    finally:
        for pid in session(proc.pid):
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
        proc.wait(30)
    files = sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.name not in ("exp.yaml", "stderr.txt"))
    return Outcome(proc.returncode, err(), ended, left, files)


def check(case: Case, out: Outcome) -> None:
    """What every interrupted command must show (module docstring)."""
    name, lines = case.name, out.err.strip().splitlines()
    assert not out.left, f"{name}: still there {GONE} s after the signal: {out.left}"
    assert out.ended <= GONE, name
    assert out.code == 128 + case.signum, f"{name}: exit {out.code}\n{out.err}"
    assert "Traceback" not in out.err and "KeyboardInterrupt" not in out.err, f"{name}:\n{out.err}"
    said = [line for line in lines if line.startswith("prrr: interrupted")]
    assert said == lines[-1:], f"{name}: {lines[-3:]}"
    by = "" if case.signum == signal.SIGINT else f" by {signal.Signals(case.signum).name}"
    assert said[0].startswith(f"prrr: interrupted{by}"), (name, said)
    # The stage it stopped says so.
    assert re.search(r": interrupted \(\d+/\d+\) after \d+\.\d\d s$", out.err, re.M), f"{name}:\n{out.err}"
    half = [f for f in out.files if f.endswith((".partial", ".tmp", ".part.mp4", ".old")) or ".partial/" in f]
    assert not half, f"{name}: half-written {half}"


def run_all(cases: list[Case], tmp_path: Path) -> list[tuple[Case, Outcome]]:
    """The cases side by side (three at a time), each in its folder under ``tmp_path``."""
    with ThreadPoolExecutor(3) as pool:
        outcomes = list(pool.map(lambda c: run_case(c, tmp_path / c.name), cases))
    for case, out in zip(cases, outcomes, strict=True):
        check(case, out)
    return list(zip(cases, outcomes, strict=True))


INT, TERM, HUP = signal.SIGINT, signal.SIGTERM, signal.SIGHUP


@pytest.fixture
def hangup_default():
    """SIGHUP at its default during the test, as from a terminal (see :func:`_hangup_default`), then as it was."""
    old = signal.signal(HUP, signal.SIG_DFL)
    yield
    signal.signal(HUP, old)


def test_each_signal_raises_stop_once_and_the_handlers_come_back(hangup_default):
    before = {s: signal.getsignal(s) for s in SIGNALS}
    for signum in SIGNALS:
        with pytest.raises(Stop) as info, stopping():
            signal.raise_signal(signum)
        assert isinstance(info.value, KeyboardInterrupt) and info.value.signum == signum
        assert exit_status(info.value) == 128 + signum and exit_status(KeyboardInterrupt()) == 130
    cleaned = []
    with pytest.raises(Stop) as info, stopping():
        try:
            signal.raise_signal(TERM)
        finally:  # the clean-up the first one started: the next ones do not cut it short
            signal.raise_signal(INT)
            signal.raise_signal(HUP)
            cleaned.append(True)
    assert info.value.signum == TERM and cleaned == [True]
    assert {s: signal.getsignal(s) for s in SIGNALS} == before


def test_a_sighup_ignored_as_nohup_does_stays_ignored():
    old = signal.signal(HUP, signal.SIG_IGN)
    try:
        with stopping():
            signal.raise_signal(HUP)  # nothing happens
            assert signal.getsignal(HUP) == signal.SIG_IGN
        assert signal.getsignal(HUP) == signal.SIG_IGN
    finally:
        signal.signal(HUP, old)


@needs_gl
def test_run_stops_on_every_signal(tmp_path):
    run = ["run", "exp.yaml", "--out", "out", "--no-figures"]
    cases = [
        Case("int-1", [*run, "--workers", "1"], RUN, INT, False, started("3-DOKR")),
        Case("term-2", [*run, "--workers", "2"], RUN, TERM, False, with_workers("variants", 2)),
        Case("ctrl-c-2", [*run, "--workers", "2"], RUN, INT, True, with_workers("variants", 2)),
        # The workers rendering the videos (ffmpeg their children).
        Case("hup-2-video", [*run, "--workers", "2"], VIDEO, HUP, False, with_ffmpeg("videos")),
    ]
    for case, out in run_all(cases, tmp_path):
        assert out.files == [], (case.name, out.files)  # no results folder, no temporary one
        assert out.err.strip().splitlines()[-1].endswith("no results were written"), case.name


@needs_gl
def test_render_stops_on_every_signal(tmp_path):
    render = ["render", "exp.yaml", "--out", "videos"]
    cases = [
        Case("int", render, RENDER, INT, False, with_ffmpeg("3-RRR video")),
        Case("term", render, RENDER, TERM, False, started("3-RRR replay")),
        Case("hup", render, RENDER, HUP, False, with_ffmpeg("3-RRR video")),
        Case("ctrl-c", render, RENDER, INT, True, with_ffmpeg("3-RRR video")),
    ]
    for case, out in run_all(cases, tmp_path):
        assert not any(f.endswith(".mp4") for f in out.files), (case.name, out.files)
        assert out.err.strip().endswith("no video written, none half-written"), case.name


def test_workspace_stops_on_every_signal(tmp_path):
    ws = ["workspace", "exp.yaml", "--out", "out", "--no-figures"]
    cases = [
        Case("int-2", [*ws, "--workers", "2"], WORKSPACE, INT, False, with_workers("2-DOKR", 2)),
        Case("term-1", [*ws, "--workers", "1"], WORKSPACE, TERM, False, started("2-DOKR")),
        Case("hup-2", [*ws, "--workers", "2"], WORKSPACE, HUP, False, with_workers("2-DOKR", 2)),
        Case("ctrl-c-2", [*ws, "--workers", "2"], WORKSPACE, INT, True, with_workers("2-DOKR", 2)),
    ]
    for case, out in run_all(cases, tmp_path):
        assert out.files == [], (case.name, out.files)


def test_sweep_stops_on_every_signal_and_keeps_its_finished_designs(tmp_path):
    sweep = ["sweep", "exp.yaml", "--out", "out", "--no-figures"]
    dask = [*sweep, "--workers", "2", "--dask", "local"]
    cases = [
        Case("int-1", [*sweep, "--workers", "1"], SWEEP, INT, False, with_design()),
        Case("term-2", [*sweep, "--workers", "2"], SWEEP, TERM, False, with_design()),
        Case("hup-2", [*sweep, "--workers", "2"], SWEEP, HUP, False, with_design()),
        Case("ctrl-c-2", [*sweep, "--workers", "2"], SWEEP, INT, True, with_design()),
    ]
    if importlib.util.find_spec("distributed") is not None:  # the cluster extra
        # Its workers get the Ctrl-C too (and must not print a traceback); the parent stops the cluster.
        cases.append(Case("ctrl-c-dask", dask, SWEEP, INT, True, with_design()))
    for case, out in run_all(cases, tmp_path):
        stored = sorted((tmp_path / case.name / "out" / "designs").glob("*.json"))
        assert stored and not (tmp_path / case.name / "out" / "sweep.csv").exists(), case.name
        for path in stored:  # each whole, as --resume reads it back
            assert DesignStore(path.parent).read(path.stem) is not None, (case.name, path.name)
            json.loads(path.read_text(encoding="utf-8"))
        assert "rerun with --resume" in out.err.strip().splitlines()[-1], case.name


def test_report_stops_on_every_signal(tmp_path):
    report = ["report", "--results", "results", "--out", "REPRODUCTION.md"]
    ready = started("paper: 3-DOKR path")  # its first experiment, in this process
    cases = [
        Case("int", report, RUN, INT, False, ready),
        Case("term", report, RUN, TERM, False, ready),
        Case("hup", report, RUN, HUP, False, ready),
        Case("ctrl-c", report, RUN, INT, True, ready),
    ]
    for case, out in run_all(cases, tmp_path):
        assert out.files in ([], ["results"]), (case.name, out.files)  # no report, no results folder begun
        assert "no report was written" in out.err.strip().splitlines()[-1], case.name
