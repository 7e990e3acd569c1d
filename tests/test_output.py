"""Results on disk: the CSV schema README.md documents, its numbers re-derived from the CSV alone, and
atomic writing (a failed run leaves nothing, an unrelated folder is never overwritten).

The CSV is read back with the csv module only (not prrr.study.results), and every number checked here is
recomputed from other columns of the same file with formulas written in this file: τᵀτ from the τ
columns, loop closure |C_i − B_i| = l2 from (x, y, φ, ρ, θ), and the free-body balance of the
platform from the torques (two-force distal links). The replay's reference torques are recomputed from
its reached configuration's columns with the analytic core (not the code path that wrote them).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

import prrr.app.run
import prrr.io.figures
from prrr.app.run import run_experiment
from prrr.config.experiment import parse_experiment
from prrr.core import paper
from prrr.core.kinematics import LegSolution, platform_points
from prrr.core.statics import efforts
from prrr.errors import PrrrError
from prrr.io.folders import atomic_folder, is_prrr_results
from prrr.io.tables import fmt

ROOT = Path(__file__).resolve().parent.parent
S, s_, L1, L2 = paper.BASE_SIDE, paper.PLATFORM_SIDE, paper.PROXIMAL, paper.DISTAL
PHI_DEG = 4.0
F = np.array([-paper.FORCE, 0.0, 0.0])  # the default load, against the motion (+x)
LENGTH = 0.2

DOC = {
    "name": "schema",
    "trajectory": {"start": [0.27, 0.15], "end": [0.29, 0.15], "step": 0.002, "phi_deg": PHI_DEG},
    "variants": [
        {"name": "3-RRR", "redundant_legs": []},
        {"name": "leg 2", "redundant_legs": [2]},
        {"name": "legs 1+3 all", "redundant_legs": [1, 3], "optimizer": {"objective": "all"}},
        {"name": "3-DOKR", "redundant_legs": [1, 2, 3], "optimizer": {"method": "exhaustive"}},
    ],
    "optimizer": {"ga": {"population": 12, "generations": 8}, "exhaustive": {"resolution": 9, "refine_rounds": 4}},
    "mujoco": {"static_check": False, "replay": False},
}
RAILS = {"3-RRR": (), "leg 2": (2,), "legs 1+3 all": (1, 3), "3-DOKR": (1, 2, 3)}


def readme_columns() -> tuple[list[str], list[str], list[str]]:
    """The trajectory.csv columns as README.md's results table lists them: (base, static check, replay)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    row = next(line for line in text.splitlines() if line.startswith("| `trajectory.csv`"))
    groups = re.findall(r"`([^`]*)`", row)[1:]  # drop the file name itself

    def expand(group: str) -> list[str]:
        names = []
        for item in (g.strip() for g in group.split(",")):
            if m := re.fullmatch(r"(\w+?)1\.\.3", item):
                names += [f"{m[1]}{i}" for i in (1, 2, 3)]
            elif "*" in item:
                names += [item.replace("*", str(i)) for i in (1, 2, 3)]
            else:
                names.append(item)
        return names

    # groups: the base columns, then "(static check)" columns, then "(replay; ...)" columns.
    assert "(static check)" in row and "(replay" in row
    return expand(groups[0]), expand(groups[1]), expand(groups[2])


def read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path, encoding="utf-8", newline="") as fh:
        reader = csv.DictReader(fh)
        return list(reader.fieldnames or []), list(reader)


def num(cell: str) -> float:
    return float(cell) if cell != "" else math.nan


@pytest.fixture(scope="module")
def schema_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("schema") / "schema"
    run_experiment(
        parse_experiment(DOC, source="schema.yaml"), out, progress=None, mujoco=False, figures=False, video=False
    )
    return read_csv(out / "trajectory.csv")


def test_columns_are_readmes_without_mujoco(schema_run):
    header, rows = schema_run
    base, _, _ = readme_columns()
    assert base[:7] == ["variant", "x", "y", "phi", "phi_deg", "s", "u"] and base[-2:] == ["singular", "singularity"]
    assert header == base
    assert [r["variant"] for r in rows] == [v["name"] for v in DOC["variants"] for _ in range(11)]


MJ_DOC = {
    "name": "mj",
    "trajectory": {"start": [0.3, 0.144], "end": [0.301, 0.144]},
    "variants": [{"name": "3-RRR", "redundant_legs": []}, {"name": "2", "redundant_legs": [2]}],
    "optimizer": {"ga": {"population": 6, "generations": 2}},
    "mujoco": {
        "static_check": True,
        "replay": True,
        "replay_settings": {"settle_time": 0.01, "max_settle_time": 0.02, "initial_settle_time": 0.02},
    },
}


@pytest.fixture(scope="module")
def mujoco_run(tmp_path_factory):
    """MJ_DOC run with MuJoCo: (header, rows) of its trajectory.csv."""
    out = tmp_path_factory.mktemp("mj") / "mj"
    run_experiment(parse_experiment(MJ_DOC), out, progress=None, figures=False, video=False, log=lambda note: None)
    return read_csv(out / "trajectory.csv")


def test_columns_are_readmes_with_mujoco(mujoco_run):
    header, rows = mujoco_run
    base, static, replay = readme_columns()
    assert header == base + static + replay
    for r in rows:
        legs = RAILS.get(r["variant"], (2,) if r["variant"] == "2" else ())
        for i in (1, 2, 3):
            empty = i not in legs
            for col in (f"f{i}", f"f{i}_mj", f"f{i}_sim"):
                assert (r[col] == "") == empty, (col, r)


def test_replay_reference_torques_recomputed_from_the_csv(mujoco_run):
    """``tau*_ref`` from the replay's own columns alone (reached pose, rails and actuated angles) with the
    analytic core: A_i from ρ_i, B_i = A_i + l1 (cos θ_i, sin θ_i), C_i from the pose, n_i along B_i C_i."""
    _, rows = mujoco_run
    exp = parse_experiment(MJ_DOC)
    checked = 0
    for variant in exp.variants:
        manip = variant.manipulator
        mine = [r for r in rows if r["variant"] == variant.name]

        def cols(name: str, mine=mine) -> np.ndarray:
            return np.array([[float(r[name.replace("*", str(i))]) for i in (1, 2, 3)] for r in mine])

        pose = np.array([[float(r["x_sim"]), float(r["y_sim"]), float(r["phi_sim"])] for r in mine])
        rho, theta, ref = cols("rho*_sim"), cols("theta*_sim"), cols("tau*_ref")
        assert np.all(np.abs(theta) <= math.pi)  # rad, not degrees
        np.testing.assert_array_equal(rho[:, ~manip.redundant_mask], 0.0)  # fixed legs: ρ = 0
        A = manip.rail_points(rho)
        B = A + manip.l1[:, None] * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        C, r = platform_points(manip, pose)
        n = (C - B) / np.linalg.norm(C - B, axis=-1, keepdims=True)
        legs = LegSolution(theta, A, B, C, n, r, np.linalg.norm(C - A, axis=-1), np.ones((len(mine), 3), bool))
        tau = efforts(manip, legs, exp.wrench()).tau
        scale = np.max(np.abs(ref), axis=1, keepdims=True)
        assert np.all(np.abs(tau - ref) <= 1e-8 * scale), np.max(np.abs(tau - ref) / scale)
        # And the reached configuration is the planned one to servo compliance (a regular stretch).
        planned = np.array([[float(r[c]) for c in ("x", "y", "phi")] for r in mine])
        np.testing.assert_allclose(pose, planned, atol=1e-4)
        np.testing.assert_allclose(theta, cols("theta*"), atol=1e-3)
        np.testing.assert_allclose(rho, cols("rho*"), atol=1e-5)
        checked += len(mine)
    assert checked == len(rows) == 4


def test_units_rails_and_empty_forces(schema_run):
    _, rows = schema_run
    for r in rows:
        legs = RAILS[r["variant"]]
        # phi in rad: the file gave degrees.
        assert float(r["phi"]) == pytest.approx(math.radians(PHI_DEG), abs=1e-15)
        assert 0.27 - 1e-12 <= float(r["x"]) <= 0.29 + 1e-12 and float(r["y"]) == 0.15
        for i in (1, 2, 3):
            rho, f = r[f"rho{i}"], r[f"f{i}"]
            if i in legs:
                assert 0.05 <= float(rho) <= 0.10 and f != ""
            else:
                assert rho == "0.0" and f == ""
            assert -math.pi < float(r[f"theta{i}"]) <= math.pi  # rad, not degrees
        assert r["singular"] in ("0", "1")


def test_objective_is_tau_t_tau_recomputed_from_the_csv(schema_run):
    _, rows = schema_run
    for r in rows:
        tau = np.array([float(r[f"tau{i}"]) for i in (1, 2, 3)])
        f = np.array([num(r[f"f{i}"]) for i in (1, 2, 3)])
        expected = float(tau @ tau)
        if r["variant"] == "legs 1+3 all":  # objective: all adds L²·fᵀf over the actuated rails
            expected += LENGTH**2 * float(np.nansum(f**2))
        assert float(r["objective"]) == pytest.approx(expected, rel=1e-12)


def test_loop_closure_from_csv_columns(schema_run):
    """B_i = A_i + l1 (cos θ_i, sin θ_i) lies at l2 from C_i: x, y, φ, ρ, θ are one assembled configuration."""
    _, rows = schema_run
    base = np.array([[0.0, 0.0], [S, 0.0], [S / 2, S * math.sqrt(3) / 2]])
    u = np.array([[math.cos(a), math.sin(a)] for a in np.radians([0.0, 120.0, 240.0])])
    h = s_ / (2 * math.sqrt(3))
    local = np.array([[-s_ / 2, -h], [s_ / 2, -h], [0.0, 2 * h]])
    for r in rows:
        x, y, phi = float(r["x"]), float(r["y"]), float(r["phi"])
        R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
        for i in range(3):
            A = base[i] + float(r[f"rho{i + 1}"]) * u[i]
            th = float(r[f"theta{i + 1}"])
            B = A + L1 * np.array([math.cos(th), math.sin(th)])
            C = np.array([x, y]) + R @ local[i]
            assert np.linalg.norm(C - B) == pytest.approx(L2, abs=1e-12)


def test_free_body_balance_from_csv_torques(schema_run):
    """The CSV's torques and rail forces hold the platform against F (derived here, not with the package).

    Distal link i is a two-force member pushing the platform with q_i n_i (n_i from B_i to C_i). The
    proximal link's moment balance about A_i gives τ_i = q_i l1 (e_i × n_i); the slider's balance
    along its rail gives f_i = q_i (n_i · u_i); the platform's balance Σ q_i n_i + F = 0 and
    Σ r_i × q_i n_i + M = 0.
    """
    _, rows = schema_run
    base = np.array([[0.0, 0.0], [S, 0.0], [S / 2, S * math.sqrt(3) / 2]])
    u = np.array([[math.cos(a), math.sin(a)] for a in np.radians([0.0, 120.0, 240.0])])
    h = s_ / (2 * math.sqrt(3))
    local = np.array([[-s_ / 2, -h], [s_ / 2, -h], [0.0, 2 * h]])
    checked = 0
    for r in rows:
        if r["singular"] == "1":
            continue
        x, y, phi = float(r["x"]), float(r["y"]), float(r["phi"])
        R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
        force, moment = F[:2].copy(), F[2]
        scale = 0.0
        for i in range(3):
            A = base[i] + float(r[f"rho{i + 1}"]) * u[i]
            th = float(r[f"theta{i + 1}"])
            e = np.array([math.cos(th), math.sin(th)])
            ri = R @ local[i]
            n = (np.array([x, y]) + ri - (A + L1 * e)) / L2
            q = float(r[f"tau{i + 1}"]) / (L1 * (e[0] * n[1] - e[1] * n[0]))
            force += q * n
            moment += ri[0] * q * n[1] - ri[1] * q * n[0]
            scale = max(scale, abs(q))
            if r[f"f{i + 1}"] != "":
                assert float(r[f"f{i + 1}"]) == pytest.approx(q * float(n @ u[i]), rel=1e-9, abs=1e-9 * abs(q))
        assert np.all(np.abs(force) <= 1e-9 * scale) and abs(moment) <= 1e-9 * scale
        checked += 1
    assert checked >= 40


def test_fmt_cells():
    assert fmt(0.1) == "0.1" and float(fmt(1 / 3)) == 1 / 3  # repr round-trips exactly
    assert fmt(float("nan")) == "" and fmt(None) == ""
    assert fmt(True) == "1" and fmt(np.bool_(False)) == "0"
    assert fmt(np.float64(2.5)) == "2.5" and fmt(3) == "3"


# --------------------------------------------------------------------------------------------------
# Atomic folders.

TINY = {
    "name": "tiny",
    "trajectory": {"start": [0.3, 0.144], "end": [0.302, 0.144]},
    "variants": [{"name": "3-RRR", "redundant_legs": []}, {"name": "1-DOKR", "redundant_legs": [1]}],
    "optimizer": {"ga": {"population": 8, "generations": 3}},
    "mujoco": {"static_check": False, "replay": False},
}


def listing(folder: Path) -> list[str]:
    return sorted(os.listdir(folder))


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_failed_figure_leaves_nothing(tmp_path, monkeypatch):
    """A figure writer that raises midway (some figures already written): no target, no temp folder."""
    calls = []

    def first(study, path):
        calls.append(path)
        Path(path).write_bytes(b"half a figure")
        return path

    def broken(*args, **kwargs):
        raise RuntimeError("figure writer failed")

    monkeypatch.setattr(prrr.io.figures, "fig_workspace", first)
    monkeypatch.setattr(prrr.io.figures, "fig_nonredundant", broken)
    exp = parse_experiment(TINY)
    with pytest.raises(RuntimeError, match="figure writer failed"):
        run_experiment(exp, tmp_path / "out", progress=None, mujoco=False, video=False)
    assert calls, "the figure writer was not reached"
    assert listing(tmp_path) == []

    # Over a previous complete run: the old results stay exactly as they were.
    run_experiment(exp, tmp_path / "out", progress=None, mujoco=False, figures=False, video=False)
    before = snapshot(tmp_path / "out")
    with pytest.raises(RuntimeError):
        run_experiment(exp, tmp_path / "out", progress=None, mujoco=False, video=False)
    assert listing(tmp_path) == ["out"]
    assert snapshot(tmp_path / "out") == before


def test_interrupt_inside_the_folder_removes_it(tmp_path):
    with pytest.raises(KeyboardInterrupt), atomic_folder(tmp_path / "res") as tmp:
        (tmp / "trajectory.csv").write_text("partial")
        raise KeyboardInterrupt
    assert listing(tmp_path) == []


def test_success_renames_into_place(tmp_path):
    with atomic_folder(tmp_path / "a" / "res") as tmp:
        assert tmp.parent == tmp_path / "a" and tmp.name.endswith(".partial")
        (tmp / "x.txt").write_text("done")
        assert not (tmp_path / "a" / "res").exists()  # nothing at the target until complete
    assert listing(tmp_path / "a") == ["res"]
    assert (tmp_path / "a" / "res" / "x.txt").read_text() == "done"


def test_refuses_unrelated_folder_or_file_before_any_work(tmp_path, monkeypatch):
    def boom(*args, **kwargs):
        raise AssertionError("work started")

    monkeypatch.setattr(prrr.app.run, "run_study", boom)
    exp = parse_experiment(TINY)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    # A summary.json that prrr did not write does not make a folder replaceable.
    (mine / "summary.json").write_text(json.dumps({"experiment": "someone else's"}))
    afile = tmp_path / "afile"
    afile.write_text("keep too")
    for target in (mine, afile):
        for force in (False, True):  # --force never deletes what prrr did not write
            with pytest.raises(PrrrError, match=f"{target.name} (holds files prrr did not write|exists and is a file)"):
                run_experiment(exp, target, force=force, progress=None, mujoco=False, video=False)
    assert listing(mine) == ["notes.txt", "summary.json"] and afile.read_text() == "keep too"
    assert listing(tmp_path) == ["afile", "mine"]


def test_force_replaces_only_prrr_files_and_previous_run_is_replaced(tmp_path):
    exp = parse_experiment(TINY)
    # Files of prrr's kinds with no summary.json of prrr (e.g. videos of `prrr render`): only with force.
    target = tmp_path / "mine"
    target.mkdir()
    (target / "3-RRR.mp4").write_bytes(b"a video")
    with pytest.raises(PrrrError, match=r"3-RRR\.mp4.*--force"):
        run_experiment(exp, target, progress=None, mujoco=False, figures=False, video=False)
    assert listing(target) == ["3-RRR.mp4"]
    run_experiment(exp, target, force=True, progress=None, mujoco=False, figures=False, video=False)
    assert listing(target) == ["summary.json", "trajectory.csv"]
    assert is_prrr_results(target)
    # A file, a folder with other files in it: not even force replaces them.
    afile = tmp_path / "afile"
    afile.write_text("old")
    with pytest.raises(PrrrError, match="is a file"):
        run_experiment(exp, afile, force=True, progress=None, mujoco=False, figures=False, video=False)
    assert afile.read_text() == "old"
    # A complete earlier run is replaced without --force, by the new one.
    (target / "stale.png").write_bytes(b"old figure")
    run_experiment(exp, target, progress=None, mujoco=False, figures=True, video=False)
    assert "stale.png" not in listing(target) and "summary.json" in listing(target)
    assert listing(tmp_path) == ["afile", "mine"]


def test_summary_settings_are_the_resolved_settings(tmp_path):
    """summary.json once held only the keys the file wrote: now every setting that produced the results,
    enough to run the same experiment again from summary.json alone."""
    exp = parse_experiment(DOC, source="schema.yaml")
    run_experiment(exp, tmp_path / "out", progress=None, mujoco=False, figures=False, video=False)
    settings = json.loads((tmp_path / "out" / "summary.json").read_text())["settings"]
    # Keys the file did not write, with the values the run used.
    assert settings["video"]["enabled"] is True and settings["video"]["width"] == 640
    assert settings["load"] == {"force": paper.FORCE, "direction": "against_motion", "moment": 0.0}
    assert settings["manipulator"]["rail_limits"] == list(paper.RAIL_LIMITS)
    assert settings["optimizer"]["ga"]["population"] == 12 and settings["optimizer"]["ga"]["bits"] == 16
    assert settings["variants"][2] == {
        "name": "legs 1+3 all",
        "redundant_legs": [1, 3],
        "optimizer": {"objective": "all"},
    }
    assert settings["trajectory"]["phi_deg"] == PHI_DEG
    again = parse_experiment(settings, source="schema.yaml")
    assert dataclasses.replace(again, raw=None) == dataclasses.replace(exp, raw=None)
