"""prrr installed as a wheel (not editable): the shipped experiments come with it, and nothing points
into the source checkout or into site-packages.

The package is built and installed from a copy of the sources into a temporary folder with pip; the
installed copy then runs from an empty working directory with only that folder and the dependencies on
its path (``python -S``: no ``.pth`` files, so the editable install of the checkout cannot be found).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """A folder holding prrr installed (non-editable) from a copy of the sources."""
    tmp = tmp_path_factory.mktemp("install")
    src = tmp / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    shutil.copytree(ROOT / "prrr", src / "prrr", ignore=shutil.ignore_patterns("__pycache__"))
    site = tmp / "site"
    cmd = [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-compile", "--target", str(site), str(src)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return site


def _run(site: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    deps = sysconfig.get_paths()["purelib"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), deps]), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-S", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def test_installed_copy_is_the_one_imported_and_ships_the_experiments(installed, tmp_path):
    code = (
        "import prrr, prrr.app.cli; from prrr.config.experiment import EXPERIMENTS_DIR; "
        "from prrr.io.report import REPORT_EXPERIMENTS; "
        "print(prrr.__file__); print(prrr.app.cli.default_experiment().resolve()); "
        "print(all((EXPERIMENTS_DIR / f'{n}.yaml').is_file() for n in REPORT_EXPERIMENTS))"
    )
    done = _run(installed, tmp_path, "-c", code)
    assert done.returncode == 0, done.stderr
    module, default, shipped = done.stdout.split("\n")[:3]
    assert Path(module).is_relative_to(installed)
    assert Path(default) == (installed / "prrr" / "experiments" / "paper.yaml").resolve()
    assert shipped == "True"
    # The shipped files are the repository's, byte for byte.
    for path in (ROOT / "experiments").glob("*.yaml"):
        assert (installed / "prrr" / "experiments" / path.name).read_bytes() == path.read_bytes()
    # And the JSON Schemas their first lines point at (../schemas/<kind>.schema.json).
    schemas = sorted((ROOT / "prrr" / "schemas").glob("*.schema.json"))
    assert len(schemas) == 3
    for path in schemas:
        assert (installed / "prrr" / "schemas" / path.name).read_bytes() == path.read_bytes()


def test_prrr_run_without_arguments_from_an_installed_wheel(installed, tmp_path):
    cwd = tmp_path / "empty"
    cwd.mkdir()
    out = tmp_path / "out"
    done = _run(
        installed,
        cwd,
        "-m",
        "prrr.app.cli",
        "run",
        "--no-mujoco",
        "--no-video",
        "--no-figures",
        "--quiet",
        "--out",
        str(out),
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["experiment"] == "paper"
    assert [v["name"] for v in summary["variants"]][:4] == ["3-RRR", "1-DOKR", "2-DOKR", "3-DOKR"]
    assert list(cwd.iterdir()) == []  # nothing written into the working directory but what was asked


def test_working_directory_experiments_come_first_and_models_go_there(installed, tmp_path):
    (tmp_path / "experiments").mkdir()
    (tmp_path / "experiments" / "paper.yaml").write_text(
        "name: local\ntrajectory: {start: [0.30, 0.144], end: [0.302, 0.144]}\nvariants: [{name: only}]\n"
    )
    done = _run(
        installed, tmp_path, "-m", "prrr.app.cli", "run", "--no-mujoco", "--no-video", "--no-figures", "--quiet"
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "results" / "local" / "summary.json").read_text())
    assert [v["name"] for v in summary["variants"]] == ["only"]
    done = _run(installed, tmp_path, "-m", "prrr.app.cli", "models")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (tmp_path / "models").iterdir()) == [
        "1dokr.xml",
        "2dokr.xml",
        "3dokr.xml",
        "3rrr.xml",
    ]
    assert not (installed / "models").exists() and not (installed / "prrr" / "models").exists()


def test_the_distribution_is_prrr_sim_and_still_gives_import_prrr_and_the_prrr_command(installed):
    """`prrr` on PyPI is another project: the distribution is `prrr-sim`; the package and command keep their name."""
    from importlib import metadata

    import prrr

    (dist,) = metadata.distributions(path=[str(installed)])
    assert dist.metadata["Name"] == "prrr-sim" and dist.version == prrr.__version__
    (script,) = [e for e in dist.entry_points if e.group == "console_scripts"]
    assert (script.name, script.value) == ("prrr", "prrr.app.cli:main")
    assert {"cluster", "frames", "docs", "test"} <= set(dist.metadata.get_all("Provides-Extra") or [])
    assert any(str(f) == "prrr/__init__.py" for f in dist.files or [])
