"""A sweep of timed designs (``trajectory.timing``): the traversal time swept through ``prrr sweep``, the
figures of the variants moving in its rows, recomputed from ``prrr run`` of the same design (its
``trajectory.csv`` reduced by hand) and read against its ``summary.json``; untimed sweeps keep their files."""

from __future__ import annotations

import copy
import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from prrr.app.cli import EXIT_OK, main
from prrr.app.sweep import run_sweep
from prrr.config.experiment import load_experiment
from prrr.config.sweep import load_sweep, parse_sweep
from prrr.io.sweep_tables import read_sweep_csv, sweep_table
from prrr.study.executor import Serial
from prrr.study.sweep_results import TIMED_METRICS

ROOT = Path(__file__).resolve().parent.parent
DURATIONS = [0.2, 1.5]
BASE = {
    "name": "tiny-timed",
    "trajectory": {
        "start": [0.25, 0.144],
        "end": [0.27, 0.144],
        "step": 0.005,
        "timing": {"duration": 1.0, "profile": "minimum_jerk"},
    },
    "mujoco": {"static_check": False, "replay": False},
    "optimizer": {"seed": 7, "path": {"resolution": 11}},
    "variants": [
        {"name": "3-RRR", "redundant_legs": []},
        {"name": "DOKR path", "redundant_legs": [1, 2], "optimizer": {"method": "path"}},
    ],
    "sweep": {"parameters": {"trajectory.timing.duration": DURATIONS}},
}


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _column(rows: list[dict[str, str]]):
    """A reader of ``rows``' columns as float arrays."""
    return lambda name: np.array([float(r[name]) for r in rows])


def test_the_shipped_sweep_moves_paper_fasts_line_from_a_quarter_second_to_the_papers_time():
    sweep = load_sweep(ROOT / "experiments" / "sweep_duration.yaml")
    fast = load_experiment(ROOT / "experiments" / "paper_fast.yaml")
    assert sweep.spec.paths == ("trajectory.timing.duration",)
    assert [d.values[0] for d in sweep.designs] == [0.25, 0.5, 1.0, 2.3]
    for d in sweep.designs:
        exp = d.experiment
        assert exp is not None and exp.load == fast.load and exp.manipulator == fast.manipulator
        motion = exp.motion()
        assert motion is not None and motion.t[-1] - motion.t[0] == pytest.approx(d.values[0], rel=1e-12)
        assert motion.u_dot[0] == motion.u_dot[-1] == 0.0  # from rest to rest
        methods = {
            (v.manipulator.redundant_legs, v.optimizer.method if v.manipulator.dokr else "none") for v in exp.variants
        }
        assert methods == {
            ((), "none"),
            ((1, 2), "path"),
            ((1, 2), "dynamic"),
            ((1, 2, 3), "path"),
            ((1, 2, 3), "dynamic"),
        }


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("timed-sweep")
    sweep = parse_sweep(copy.deepcopy(BASE), "s.yaml")
    result = run_sweep(sweep, tmp / "sweep", executor=Serial(), progress=None)
    return sweep, result, tmp


def test_the_rows_are_prrr_run_of_the_design_reduced_by_hand(swept):
    sweep, _, tmp = swept
    rows = _rows(tmp / "sweep" / "sweep.csv")
    assert set(TIMED_METRICS) <= set(rows[0])
    for design in sweep.designs:
        exp_file = tmp / f"{design.id}.yaml"
        exp_file.write_text(yaml.safe_dump(design.settings, sort_keys=False), encoding="utf-8")
        out = tmp / f"run-{design.id}"
        assert main(["run", str(exp_file), "--out", str(out), "--quiet", "--no-figures", "--no-video"]) == EXIT_OK
        traj = _rows(out / "trajectory.csv")
        summary = {v["name"]: v for v in json.loads((out / "summary.json").read_text())["variants"]}
        for variant, legs in (("3-RRR", ()), ("DOKR path", (1, 2))):
            mine = [r for r in traj if r["variant"] == variant]
            col = _column(mine)
            norm = np.sqrt(sum(col(f"tau{i}_dyn") ** 2 for i in (1, 2, 3)))
            t = col("t")
            assert t[-1] - t[0] == pytest.approx(design.values[0], rel=1e-12)
            rms = math.sqrt(np.sum(np.diff(t) * (norm[1:] ** 2 + norm[:-1] ** 2) / 2) / (t[-1] - t[0]))
            row = next(r for r in rows if r["design"] == design.id and r["variant"] == variant)
            assert float(row["peak_dynamic_torque_norm"]) == pytest.approx(norm.max(), rel=1e-12)
            assert float(row["rms_dynamic_torque_norm"]) == pytest.approx(rms, rel=1e-9)
            if legs:
                speed = max(np.abs(col(f"rho{i}_d")).max() for i in legs)
                force = max(np.abs(col(f"f{i}_dyn")).max() for i in legs)
                assert float(row["max_rail_speed"]) == pytest.approx(speed, rel=1e-12)
                assert float(row["max_dynamic_rail_force"]) == pytest.approx(force, rel=1e-12)
            else:
                assert row["max_rail_speed"] == row["max_dynamic_rail_force"] == ""
            for m in TIMED_METRICS:  # the variant's summary, as the sweep's row
                assert (row[m] == "") == (m not in summary[variant]), (variant, m)
                if row[m]:
                    assert float(row[m]) == summary[variant][m], (variant, m)
    # the designs differ in their motion alone: the same statics, other efforts with inertia
    by = {(r["design"], r["variant"]): r for r in rows}
    for variant in ("3-RRR", "DOKR path"):
        assert by[("d0", variant)]["peak_torque_norm"] == by[("d1", variant)]["peak_torque_norm"]
        assert by[("d0", variant)]["rms_dynamic_torque_norm"] != by[("d1", variant)]["rms_dynamic_torque_norm"]


def test_the_csv_reads_back_and_the_moving_figure_is_written(swept):
    _, result, tmp = swept
    assert read_sweep_csv(tmp / "sweep" / "sweep.csv") == sweep_table(result)
    assert (tmp / "sweep" / "sweep_trajectory_timing_duration_moving.png").is_file()
    stored = [json.loads(p.read_text()) for p in sorted((tmp / "sweep" / "designs").glob("*.json"))]
    assert len(stored) == len(DURATIONS)
    assert all(set(TIMED_METRICS) <= set(row) for s in stored for row in s["rows"] if row["variant"] == "DOKR path")


def test_an_untimed_sweep_has_no_moving_columns_files_or_store_keys(tmp_path):
    doc = copy.deepcopy(BASE)
    del doc["trajectory"]["timing"]
    doc["sweep"] = {"parameters": {"manipulator.rail_limits": [[0.05, 0.1], [0.0, 0.2]]}}
    run_sweep(parse_sweep(doc, "s.yaml"), tmp_path / "sweep", executor=Serial(), progress=None)
    header = (tmp_path / "sweep" / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header == [
        "design", "manipulator.rail_limits", "variant", "peak_torque_norm", "mean_torque_norm", "max_abs_torque",
        "max_rail_force", "rail_travel", "near_singular_points", "error",
    ]  # fmt: skip
    assert not list((tmp_path / "sweep").glob("*_moving.png"))
    for path in (tmp_path / "sweep" / "designs").glob("*.json"):
        for row in json.loads(path.read_text())["rows"]:
            assert list(row) == [
                "variant", "peak_torque_norm", "mean_torque_norm", "max_abs_torque", "max_rail_force",
                "rail_travel", "near_singular_points", "infeasible_points", "error",
            ]  # fmt: skip
