"""The Python API (prrr.api, given by ``prrr``): the command line's results and files, from Python.

One small experiment (five points, a 2-DOKR, the MuJoCo static check, a tiny video) is run once by
``prrr run`` and once by ``prrr.run_study``; the folder ``Study.write`` makes is compared with the command
line's byte for byte, and ``Study.to_frame`` with the command line's ``trajectory.csv`` and with the typed
results.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import prrr
from prrr.app.cli import EXIT_OK, main
from prrr.errors import ConfigError

SMALL = {
    "name": "small",
    "trajectory": {"start": [0.30, 0.144], "end": [0.304, 0.144]},
    "optimizer": {"seed": 3, "ga": {"population": 12, "generations": 20}},
    "variants": [{"name": "2-DOKR", "redundant_legs": [1, 2]}],
    "mujoco": {"static_check": True, "replay": False},
    "video": {"enabled": True, "width": 96, "height": 64},
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> tuple[Path, Path, prrr.Study]:
    """The experiment file, the folder ``prrr run`` wrote and the API's study of the same file."""
    tmp = tmp_path_factory.mktemp("api")
    path = tmp / "small.yaml"
    path.write_text(yaml.safe_dump(SMALL, sort_keys=False), encoding="utf-8")
    cli = tmp / "cli"
    assert main(["run", str(path), "--out", str(cli), "--workers", "1", "--quiet"]) == EXIT_OK
    return path, cli, prrr.run_study(path, workers=1)


def test_import_prrr_does_not_import_the_api_until_asked():
    code = (
        "import sys, prrr; print([m for m in ('prrr.api', 'prrr.app', 'matplotlib', 'mujoco', 'yaml', 'pandas') "
        "if m in sys.modules])"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert done.stdout.strip() == "[]"
    import prrr.api

    assert prrr.run_study is prrr.api.run_study and prrr.Study is prrr.api.Study  # given on first use
    with pytest.raises(AttributeError, match="no attribute 'run_studies'"):
        prrr.run_studies  # noqa: B018 - the lookup is the test


def test_help_names_the_api():
    import pydoc

    text = pydoc.render_doc(prrr, renderer=pydoc.plaintext)
    for name in ("load_experiment", "run_study", "map_workspace", "run_sweep", "Study"):
        assert name in prrr.__all__ and name in dir(prrr)
        assert f"{name}" in text
    assert "def run_study" in text or "run_study(experiment" in text  # listed as a function, with its signature


def test_write_makes_the_files_of_prrr_run_byte_for_byte(runs, tmp_path):
    _, cli, study = runs
    api = study.write(tmp_path / "api", workers=1)
    names = sorted(p.name for p in cli.iterdir())
    assert {"trajectory.csv", "summary.json", "2-DOKR.mp4", "mujoco_2-DOKR.png"} <= set(names)
    assert any(n.startswith("fig2") for n in names)
    assert sorted(p.name for p in api.iterdir()) == names
    for name in names:
        assert (api / name).read_bytes() == (cli / name).read_bytes(), name


def test_write_follows_the_folder_rules_and_the_flags(runs, tmp_path):
    _, cli, study = runs
    out = tmp_path / "tables"
    study.write(out, figures=False, video=False)
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "trajectory.csv"]
    assert (out / "trajectory.csv").read_bytes() == (cli / "trajectory.csv").read_bytes()
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("precious")
    with pytest.raises(prrr.PrrrError, match="notes.txt"):
        study.write(mine, figures=False, video=False, force=True)
    assert (mine / "notes.txt").read_text() == "precious"


def test_to_frame_is_the_csv_and_the_typed_results(runs):
    pandas = pytest.importorskip("pandas")
    _, cli, study = runs
    frame = study.to_frame()
    pandas.testing.assert_frame_equal(frame, pandas.read_csv(cli / "trajectory.csv"), check_exact=True)
    for res in study.variants:
        rows = frame[frame["variant"] == res.variant.name]
        assert len(rows) == len(res.poses)
        np.testing.assert_array_equal(rows[["x", "y", "phi"]].to_numpy(), res.poses)
        np.testing.assert_array_equal(rows[["rho1", "rho2", "rho3"]].to_numpy(), res.rho)
        np.testing.assert_array_equal(rows[["theta1", "theta2", "theta3"]].to_numpy(), res.legs.theta)
        np.testing.assert_array_equal(rows[["tau1", "tau2", "tau3"]].to_numpy(), res.efforts.tau)
        np.testing.assert_array_equal(rows[["tau1_mj", "tau2_mj", "tau3_mj"]].to_numpy(), res.sim.static.tau)
        np.testing.assert_array_equal(rows["singular"].to_numpy(), res.singular.astype(int))
    # f of a leg without a rail is empty (NaN), of an actuated rail a number [N]
    dokr = frame[frame["variant"] == "2-DOKR"]
    assert dokr[["f1", "f2"]].notna().all().all() and dokr["f3"].isna().all()


def test_to_frame_without_pandas_says_what_to_install(runs, monkeypatch):
    _, _, study = runs
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ModuleNotFoundError
    with pytest.raises(ModuleNotFoundError, match=r"prrr-sim\[frames\]"):
        study.to_frame()


def test_variant_by_name_and_an_unknown_name(runs):
    _, _, study = runs
    assert study.variant("2-DOKR") is study.variants[0]
    assert study.names == ("2-DOKR",)
    with pytest.raises(KeyError, match=r"no variant '2-dokr' in the study 'small'; its variants: 2-DOKR\"$"):
        study.variant("2-dokr")


def test_a_mapping_gives_the_numbers_of_its_file(runs):
    path, _, study = runs
    mapping = yaml.safe_load(path.read_text(encoding="utf-8"))
    again = prrr.run_study(prrr.load_experiment(mapping), mujoco=False, workers=1)
    for a, b in zip(study.variants, again.variants, strict=True):
        np.testing.assert_array_equal(a.rho, b.rho)
        np.testing.assert_array_equal(a.efforts.tau, b.efforts.tau)
    assert all(not res.sim.ran() for res in again.variants)  # mujoco=False ran no check


def _poses_csv(folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "poses.csv").write_text("x,y,phi_deg\n0.30,0.144,0\n0.302,0.145,2\n", encoding="utf-8")


def test_a_mappings_pose_file_is_read_from_base_dir(tmp_path, monkeypatch):
    _poses_csv(tmp_path / "data")
    doc = {"name": "from_file", "trajectory": {"file": "poses.csv"}, "variants": [{"name": "3-RRR"}]}
    exp = prrr.load_experiment(doc, base_dir=tmp_path / "data")
    (tmp_path / "data" / "exp.yaml").write_text(yaml.safe_dump(doc), encoding="utf-8")
    from_file = prrr.load_experiment(tmp_path / "data" / "exp.yaml")  # a file's own folder
    np.testing.assert_array_equal(exp.poses(), from_file.poses())
    assert exp.poses()[-1].tolist() == [0.302, 0.145, np.radians(2.0)]
    monkeypatch.chdir(tmp_path)  # without base_dir: the working directory, which has no poses.csv
    with pytest.raises(ConfigError, match="no such pose file poses.csv"):
        prrr.load_experiment(doc)
    monkeypatch.chdir(tmp_path / "data")
    np.testing.assert_array_equal(prrr.load_experiment(doc).poses(), exp.poses())
    with pytest.raises(ValueError, match="base_dir is for a mapping"):
        prrr.load_experiment(tmp_path / "data" / "exp.yaml", base_dir=tmp_path)


def test_map_workspace_and_run_sweep_are_the_commands(tmp_path):
    doc = {
        "name": "grid",
        "load": {"direction": [-1.0, 0.0]},
        "optimizer": {"seed": 2, "ga": {"population": 8, "generations": 5}},
        "variants": [{"name": "3-RRR"}, {"name": "1-DOKR", "redundant_legs": [1]}],
        "workspace": {"x": [0.2, 0.3], "y": [0.1, 0.2], "step": 0.05, "warm_start": False},
    }
    path = tmp_path / "grid.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    maps = prrr.map_workspace(doc, workers=1)
    assert [m.name for m in maps.maps] == ["3-RRR", "1-DOKR"] and len(maps.maps[0].poses) == 9
    args = ["workspace", str(path), "--out", str(tmp_path / "cli"), "--workers", "1", "--no-figures", "--quiet"]
    assert main(args) == EXIT_OK
    written = prrr.map_workspace(path, tmp_path / "api", workers=1, figures=False)
    assert (tmp_path / "api" / "workspace.csv").read_bytes() == (tmp_path / "cli" / "workspace.csv").read_bytes()
    for a, b in zip(maps.maps, written.maps, strict=True):
        np.testing.assert_array_equal(a.rho, b.rho)  # the mapping and the file: the same maps

    sweep = {
        "name": "tiny",
        "trajectory": {"start": [0.25, 0.144], "end": [0.26, 0.144], "step": 0.005},
        "mujoco": {"static_check": False, "replay": False},
        "optimizer": {"seed": 7, "ga": {"population": 10, "generations": 10}},
        "variants": [{"name": "3-RRR", "redundant_legs": []}, {"name": "DOKR", "redundant_legs": [1]}],
        "sweep": {"parameters": {"load.force": [10.0, 20.0]}},
    }
    spath = tmp_path / "tiny.yaml"
    spath.write_text(yaml.safe_dump(sweep, sort_keys=False), encoding="utf-8")
    result = prrr.run_sweep(spath, tmp_path / "sweep_api", workers=1, figures=False)
    assert [d.status for d in result.designs] == ["done", "done"]
    assert (
        main(["sweep", str(spath), "--out", str(tmp_path / "sweep_cli"), "--workers", "1", "--no-figures", "--quiet"])
        == 0
    )
    assert (tmp_path / "sweep_api" / "sweep.csv").read_bytes() == (tmp_path / "sweep_cli" / "sweep.csv").read_bytes()
    # the statics are linear in the load: twice the force, twice the 3-RRR's torques (its rails are fixed)
    peaks = [d.outcome.rows[0].peak_torque_norm for d in result.designs]
    assert peaks[1] == pytest.approx(2 * peaks[0], rel=1e-12)


def test_progress_true_draws_the_bars_and_a_callable_gets_the_stages(capsys):
    doc = {**SMALL, "mujoco": {"static_check": False, "replay": False}, "video": {"enabled": False}}
    doc["variants"] = [{"name": "1-DOKR", "redundant_legs": [1]}]
    seen: list[tuple[str, int, int]] = []
    prrr.run_study(doc, workers=1, progress=lambda label, done, total: seen.append((label, done, total)))
    assert seen and seen[-1][1] == seen[-1][2] > 0  # the optimiser's stage, counted to its end
    assert capsys.readouterr().err == ""
    prrr.run_study(doc, workers=1, progress=True)
    err = capsys.readouterr().err
    assert "started" in err and "finished" in err  # stderr is no terminal here: the plain lines
