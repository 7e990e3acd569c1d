"""The ``prrr`` command line: exit status, one-line errors on stderr, notes, and no work on bad input.

Exit status: 0 done, 2 an error the user can fix (one line, no traceback), 1 an internal error (one
line with the --debug hint), 130 interrupted. Every path is driven through ``prrr.cli.main(argv)``
with pytest's capture, and the most common one once through a real subprocess.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import prrr.pipeline
from prrr.cli import EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_OK, EXIT_USER, main
from prrr.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent

#: A three-point experiment that runs in well under a second with MuJoCo off.
TINY = """\
name: tiny
trajectory: {start: [0.30, 0.144], end: [0.302, 0.144]}
variants:
  - {name: 3-RRR, redundant_legs: []}
  - {name: 1-DOKR, redundant_legs: [1]}
optimizer: {ga: {population: 10, generations: 4}}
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

    monkeypatch.setattr(prrr.pipeline, "run_study", boom)
    monkeypatch.setattr(prrr.pipeline, "run_study", boom)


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

    monkeypatch.setattr(prrr.pipeline, "run_experiment", broken)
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
    real = prrr.pipeline.run_study

    def interrupted(*args, **kwargs):
        real(*args, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(prrr.pipeline, "run_study", interrupted)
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


def test_zero_load_note_on_stderr(tmp_path, capsys):
    path = write(tmp_path, TINY + "load: {force: 0}\n")
    code, out, err = run_cli(capsys, "run", path, "--out", tmp_path / "out", "--quiet", "--no-mujoco", "--no-figures")
    assert code == EXIT_OK
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("prrr: note: ")
    assert "load" in lines[0] and "zero" in lines[0]
    assert "results:" in out


def test_existing_folder_not_overwritten_without_force(tmp_path, capsys):
    path = write(tmp_path, TINY)
    out_dir = tmp_path / "mine"
    out_dir.mkdir()
    (out_dir / "thesis.tex").write_text("precious")
    argv = ["run", path, "--out", out_dir, "--quiet", "--no-mujoco", "--no-figures"]
    code, _, err = run_cli(capsys, *argv)
    assert code == EXIT_USER
    assert_one_line_error(err, str(out_dir), "--force")
    assert sorted(os.listdir(out_dir)) == ["thesis.tex"]
    assert sorted(os.listdir(tmp_path)) == ["exp.yaml", "mine"]
    code, _, err = run_cli(capsys, *argv, "--force")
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
        [sys.executable, "-m", "prrr.cli", "run", str(path), "--quiet"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=60,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == EXIT_USER, proc.stderr
    assert proc.stdout == ""
    assert_one_line_error(proc.stderr, f"{path}: load.force: expected a number >= 0.0, got -3.0")
