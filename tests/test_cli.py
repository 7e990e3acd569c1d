"""The ``prrr`` command line: exit status, one-line errors on stderr, notes, and no work on bad input.

Exit status: 0 done, 2 an error the user can fix (one line, no traceback), 1 an internal error (one
line with the --debug hint), 130 interrupted. Every path is driven through ``prrr.app.cli.main(argv)``
with pytest's capture, and the most common one once through a real subprocess.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import prrr.app.render
import prrr.app.report
import prrr.app.run
from prrr.app.cli import EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_OK, EXIT_USER, main
from prrr.app.progress import TqdmProgress
from prrr.app.run import _expected, _stages
from prrr.config.experiment import load_experiment, parse_experiment
from prrr.errors import ConfigError
from prrr.io.report import REPORT_EXPERIMENTS

ROOT = Path(__file__).resolve().parent.parent

#: A three-point experiment that runs in well under a second with MuJoCo off.
TINY = """\
name: tiny
trajectory: {start: [0.30, 0.144], end: [0.302, 0.144]}
variants:
  - {name: 3-RRR, redundant_legs: []}
  - {name: 1-DOKR, redundant_legs: [1]}
optimizer: {ga: {population: 10, generations: 4}}
video: {enabled: false}
"""


def write(tmp_path: Path, text: str, name: str = "exp.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(err: str, *fragments: str) -> None:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("prrr: error: "), err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if the study is started at all (errors must come before any work)."""

    def boom(*args, **kwargs):
        raise AssertionError("the study ran although the input was refused")

    monkeypatch.setattr(prrr.app.run, "run_study", boom)


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("name: x\nmanipulatr: {}\n", ["exp.yaml: manipulatr: unknown key", "did you mean 'manipulator'"]),
        (
            "name: x\nmanipulator: {rail_limits: [[0, 0.1], [0.1, 0.05], [0, 0.1]]}\n",
            ["exp.yaml: manipulator.rail_limits[1]:", "got (0.1, 0.05)", "rho_min <= rho_max"],
        ),
        ("name: x\noptimizer: {ga: {population: ten}}\n", ["optimizer.ga.population", "integer", "'ten'"]),
        ("name: x\nmanipulator:\n  base_side: [0.5\n", ["exp.yaml: line 4, column 1: YAML syntax error"]),
        # Leg 1 reaches C1 = (x - s/2, y - s/(2*sqrt(3))) from O1 = (0, 0) while |O1 C1| <= l1 + l2 = 0.4 m:
        # x <= 0.1 + sqrt(0.4**2 - (0.144 - 0.057735)**2) = 0.490587 m, so 0.491 m is the first point lost.
        (
            "name: x\ntrajectory: {start: [0.25, 0.144], end: [0.6, 0.144]}\n",
            ["exp.yaml: trajectory:", "out of reach of variant '3-RRR'", "(x, y) = (0.491, 0.144) m: leg 1"],
        ),
    ],
)
def test_bad_experiment_one_line_exit_2_no_work(tmp_path, capsys, no_work, text, fragments):
    path = write(tmp_path, text)
    code, out, err = run_cli(capsys, "run", path, "--out", tmp_path / "out", "--quiet", "--no-mujoco")
    assert code == EXIT_USER
    assert out == ""
    assert_one_line_error(err, str(path), *fragments)
    assert not (tmp_path / "out").exists()


def test_missing_file_and_usage_errors_are_one_line(tmp_path, capsys, no_work):
    code, _, err = run_cli(capsys, "run", tmp_path / "nope.yaml")
    assert code == EXIT_USER
    assert_one_line_error(err, "nope.yaml: no such experiment file")
    code, _, err = run_cli(capsys, "run", "--bogus")
    assert code == EXIT_USER
    assert_one_line_error(err, "unrecognized arguments: --bogus", "--help")
    code, _, err = run_cli(capsys)
    assert code == EXIT_USER
    assert_one_line_error(err, "command")
    code, _, err = run_cli(capsys, "run", tmp_path)  # a folder, not a file
    assert code == EXIT_USER
    assert_one_line_error(err, "cannot read")


def test_debug_shows_the_traceback_in_either_position(tmp_path, no_work):
    path = write(tmp_path, "name: x\nmanipulatr: {}\n")
    for argv in (["--debug", "run", str(path)], ["run", str(path), "--debug"]):
        with pytest.raises(ConfigError, match="manipulatr"):
            main(argv)


def test_internal_error_exit_1_with_debug_hint(tmp_path, capsys, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("something inside broke\nover two lines")

    monkeypatch.setattr(prrr.app.run, "run_experiment", broken)
    path = write(tmp_path, TINY)
    code, out, err = run_cli(capsys, "run", path, "--out", tmp_path / "out", "--quiet")
    assert code == EXIT_INTERNAL and out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith("prrr: internal error: RuntimeError: something inside broke over two lines")
    assert "--debug" in lines[0]
    with pytest.raises(RuntimeError):
        main(["--debug", "run", str(path), "--out", str(tmp_path / "out"), "--quiet"])


def test_interrupt_exit_130_nothing_written(tmp_path, capsys, monkeypatch):
    def interrupted(*args, **kwargs):  # Ctrl-C once the variants are done, as the outputs are written
        raise KeyboardInterrupt

    monkeypatch.setattr(prrr.app.run, "_write_study", interrupted)
    path = write(tmp_path, TINY)
    code, _, err = run_cli(capsys, "run", path, "--out", tmp_path / "out", "--quiet", "--no-mujoco")
    assert code == EXIT_INTERRUPTED
    assert "interrupted" in err and "Traceback" not in err
    assert sorted(os.listdir(tmp_path)) == ["exp.yaml"]


def test_run_writes_results_and_summary(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = write(tmp_path, TINY)
    code, out, err = run_cli(capsys, "run", path, "--quiet", "--no-mujoco", "--no-figures")
    assert code == EXIT_OK, err
    assert err == ""
    assert "3-RRR" in out and "1-DOKR" in out and "results: results/tiny/" in out
    assert sorted(os.listdir(tmp_path / "results" / "tiny")) == ["summary.json", "trajectory.csv"]
    # The last line names what ran: no MuJoCo check (--no-mujoco), no video, no figure.
    assert re.fullmatch(r"results: results/tiny/ \(done in \d+\.\d s: optimisation and tables\)", out.splitlines()[-1])


def test_the_last_line_of_a_run_names_the_stages_that_ran():
    exp = parse_experiment(yaml.safe_load(TINY), "tiny.yaml")  # its file: static check and replay on
    assert _stages(_expected(exp, True, True, True)) == "optimisation, MuJoCo checks, videos, tables and figures"
    assert _stages(_expected(exp, False, True, False)) == "optimisation, tables and figures"
    assert _stages(_expected(exp, True, False, False)) == "optimisation, MuJoCo checks and tables"
    off = parse_experiment({**yaml.safe_load(TINY), "mujoco": {"static_check": False, "replay": False}}, "t.yaml")
    assert _stages(_expected(off, True, False, True)) == "optimisation, videos and tables"


def test_zero_load_note_on_stderr(tmp_path, capsys):
    path = write(tmp_path, TINY + "load: {force: 0}\n")
    code, out, err = run_cli(capsys, "run", path, "--out", tmp_path / "out", "--quiet", "--no-mujoco", "--no-figures")
    assert code == EXIT_OK
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("prrr: note: ")
    assert "load" in lines[0] and "zero" in lines[0]
    assert "results:" in out


def test_existing_folder_not_overwritten_with_or_without_force(tmp_path, capsys):
    """A folder holding anything prrr did not write is never replaced: --force does not delete it either."""
    path = write(tmp_path, TINY)
    out_dir = tmp_path / "mine"
    out_dir.mkdir()
    (out_dir / "thesis.tex").write_text("precious")
    argv = ["run", path, "--out", out_dir, "--quiet", "--no-mujoco", "--no-figures", "--no-video"]
    for extra in ([], ["--force"]):
        code, _, err = run_cli(capsys, *argv, *extra)
        assert code == EXIT_USER
        assert_one_line_error(err, str(out_dir), "thesis.tex", "not even --force")
        assert sorted(os.listdir(out_dir)) == ["thesis.tex"]
        assert (out_dir / "thesis.tex").read_text() == "precious"
        assert sorted(os.listdir(tmp_path)) == ["exp.yaml", "mine"]
    (out_dir / "thesis.tex").unlink()  # an empty folder is in nobody's way
    code, _, err = run_cli(capsys, *argv)
    assert code == EXIT_OK, err
    assert sorted(os.listdir(out_dir)) == ["summary.json", "trajectory.csv"]
    # A complete earlier prrr run of the same name is replaced without --force.
    code, _, err = run_cli(capsys, *argv)
    assert code == EXIT_OK, err
    assert sorted(os.listdir(tmp_path)) == ["exp.yaml", "mine"]


def test_unwritable_output_is_a_user_error(tmp_path, capsys):
    path = write(tmp_path, TINY)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, _, err = run_cli(capsys, "run", path, "--out", blocker / "sub", "--quiet", "--no-mujoco", "--no-figures")
    assert code == EXIT_USER
    assert_one_line_error(err, str(blocker))


def test_console_script_in_a_subprocess(tmp_path):
    """The real process: exit 2, one line on stderr, nothing on stdout, no traceback."""
    path = write(tmp_path, "name: x\nload: {force: -3}\n")
    proc = subprocess.run(
        [sys.executable, "-m", "prrr.app.cli", "run", str(path), "--quiet"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=60,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == EXIT_USER, proc.stderr
    assert proc.stdout == ""
    assert_one_line_error(proc.stderr, f"{path}: load.force: expected a number >= 0.0, got -3.0")


# --------------------------------------------------------------------------------------------------
# prrr render: where the video goes (`--out rrr.avi` once made a folder, and an MP4 was overwritten).


@pytest.fixture
def fake_render(monkeypatch):
    """Render without MuJoCo or GL: the study and the encoder replaced, writing b"new video" to each target."""
    written: list[Path] = []

    def run_variant(exp, variant, progress=None, mujoco=False, log=None):
        return variant

    def render_variant(res, path, video, progress=None, inertia=None):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_bytes(b"new video")
        written.append(Path(path))
        return path

    monkeypatch.setattr(prrr.app.render, "run_variant", run_variant)
    monkeypatch.setattr(prrr.app.render, "render_variant", render_variant)
    monkeypatch.setattr(prrr.app.render, "gl_backend", lambda: "egl")
    return written


@pytest.mark.parametrize("name", ["rrr.avi", "rrr.MP4.gif", "results.v2"])
def test_render_refuses_a_video_path_that_is_not_mp4(tmp_path, capsys, fake_render, name):
    path = write(tmp_path, TINY)
    code, out, err = run_cli(capsys, "render", path, "--variant", "3-RRR", "--out", tmp_path / name, "--quiet")
    assert code == EXIT_USER and out == ""
    assert_one_line_error(err, f"--out {tmp_path / name}", "ending in .mp4", "a folder (a path without a suffix)")
    assert sorted(os.listdir(tmp_path)) == ["exp.yaml"] and fake_render == []


def test_render_overwrites_an_mp4_only_with_force(tmp_path, capsys, fake_render):
    path = write(tmp_path, TINY)
    video = tmp_path / "rrr.mp4"
    video.write_bytes(b"my earlier video")
    argv = ["render", path, "--variant", "3-RRR", "--out", video, "--quiet"]
    code, _, err = run_cli(capsys, *argv)
    assert code == EXIT_USER
    assert_one_line_error(err, f"{video} exists", "--force")
    assert video.read_bytes() == b"my earlier video" and fake_render == []
    # A folder: each <variant>.mp4 that exists is named, and nothing is rendered.
    folder = tmp_path / "videos"
    folder.mkdir()
    (folder / "1-DOKR.mp4").write_bytes(b"old")
    code, _, err = run_cli(capsys, "render", path, "--out", folder, "--quiet")
    assert code == EXIT_USER
    assert_one_line_error(err, str(folder / "1-DOKR.mp4"), "--force")
    assert "3-RRR" not in err and sorted(os.listdir(folder)) == ["1-DOKR.mp4"] and fake_render == []
    code, out, err = run_cli(capsys, *argv, "--force")
    assert code == EXIT_OK, err
    assert out.splitlines() == [str(video)] and video.read_bytes() == b"new video"
    code, out, err = run_cli(capsys, "render", path, "--out", folder, "--quiet", "--force")
    assert code == EXIT_OK, err
    assert sorted(os.listdir(folder)) == ["1-DOKR.mp4", "3-RRR.mp4"]
    assert (folder / "1-DOKR.mp4").read_bytes() == b"new video"


# --------------------------------------------------------------------------------------------------
# What the command line tells a new user: every argument in --help, a near file name, report stages.


@pytest.mark.parametrize("command", ["run", "render", "sweep", "report", "models"])
def test_help_describes_every_argument(capsys, command):
    from prrr.app.cli import _parser

    sub = next(a for a in _parser()._actions if a.dest == "command").choices[command]
    with pytest.raises(SystemExit) as done:
        main([command, "--help"])
    assert done.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert sub.description and " ".join(sub.description.split()) in text
    for action in sub._actions:
        assert action.help and action.help != argparse.SUPPRESS, f"{command} {action.dest} has no help"
        name = action.option_strings[-1] if action.option_strings else action.dest
        assert name in text, name
        assert " ".join(action.help.split()) in text, action.help


def test_a_near_file_name_is_suggested(tmp_path, capsys, no_work):
    write(tmp_path, TINY, "paper.yaml")
    code, _, err = run_cli(capsys, "run", tmp_path / "paper.yml")
    assert code == EXIT_USER
    assert_one_line_error(err, "paper.yml: no such experiment file", f"did you mean {str(tmp_path / 'paper.yaml')!r}?")
    code, _, err = run_cli(capsys, "run", tmp_path / "zzz.yaml")
    assert code == EXIT_USER and "did you mean" not in err


def test_report_stages_name_their_experiment(tmp_path, capsys, monkeypatch):
    """`prrr report` runs several experiments: each progress label starts with the experiment's name."""
    path = write(tmp_path, TINY)
    exp = load_experiment(path)
    bars = TqdmProgress()
    prrr.app.run.run_experiment(exp, tmp_path / "out", progress=bars, mujoco=False, figures=False, video=False)
    bars.close()
    plain = capsys.readouterr().err
    assert "1-DOKR" in plain and "tiny: " not in plain
    prrr.app.run.run_experiment(
        exp, tmp_path / "out", progress=bars, mujoco=False, figures=False, video=False, label="tiny"
    )
    bars.close()
    err = capsys.readouterr().err
    assert "tiny: 1-DOKR" in err
    # report() hands each experiment's name to run_experiment and says which one it is running.
    calls = []

    def record(exp, folder, **kwargs):
        calls.append((exp.name, kwargs.get("label")))
        raise KeyboardInterrupt

    monkeypatch.setattr(prrr.app.report, "run_experiment", record)
    lines: list[str] = []
    with pytest.raises(KeyboardInterrupt):
        prrr.app.report.report(tmp_path / "results", tmp_path / "R.md", progress=bars, log=lines.append)
    bars.close()
    first = load_experiment(ROOT / "experiments" / f"{REPORT_EXPERIMENTS[0]}.yaml").name
    assert calls == [(first, first)]
    assert lines == [f"prrr report: running {first} ({tmp_path / 'results' / first}/ has no results)"]
