"""Results of a curved path: the CSV's s column, where the summary places the peak, the figures' abscissa.

The CSV is read with the csv module; s is recomputed from its own x, y columns (the arc's polar angle
times its radius) and the peak from its own τ columns.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from prrr.app.run import run_experiment
from prrr.config.experiment import parse_experiment
from prrr.core.objective import objective_values
from prrr.io.summary import summary_table
from prrr.study.variant import run_variant

CENTER, RADIUS = (0.27, 0.2), 0.05
ARC = {
    "name": "arc",
    "manipulator": {"proximal": 0.25, "distal": 0.25},
    "trajectory": {
        "arc": {"center": list(CENTER), "radius": RADIUS, "start_deg": 200, "end_deg": 20},
        "phi_deg": [0, -20],
        "step": 0.005,
    },
    "variants": [{"name": "3-RRR", "redundant_legs": []}, {"name": "2", "redundant_legs": [2]}],
    "optimizer": {"ga": {"population": 10, "generations": 5}},
    "mujoco": {"static_check": False, "replay": False},
    "video": {"enabled": False},
}


@pytest.fixture(scope="module")
def arc_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("arc") / "arc"
    study = run_experiment(parse_experiment(ARC, source="arc.yaml"), out, progress=None, mujoco=False, figures=True)
    with open(out / "trajectory.csv", newline="") as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
        header = list(reader.fieldnames or [])
    return study, out, header, rows, json.loads((out / "summary.json").read_text())


def test_s_is_the_path_length_from_the_first_point(arc_run):
    _, _, header, rows, _ = arc_run
    assert header[:7] == ["variant", "x", "y", "phi", "phi_deg", "s", "u"]
    for name in ("3-RRR", "2"):
        r = [row for row in rows if row["variant"] == name]
        x, y, s = (np.array([float(v[k]) for v in r]) for k in ("x", "y", "s"))
        angle = np.unwrap(np.arctan2(y - CENTER[1], x - CENTER[0]))
        np.testing.assert_allclose(s, RADIUS * np.abs(angle - angle[0]), rtol=0, atol=1e-12)
        assert s[0] == 0.0 and s[-1] == pytest.approx(RADIUS * math.radians(180), rel=1e-12)


def test_the_peak_is_placed_by_s_u_and_pose(arc_run):
    study, _, _, rows, summary = arc_run
    for v in summary["variants"]:
        r = [row for row in rows if row["variant"] == v["name"]]
        tn = [math.hypot(*(float(row[f"tau{i}"]) for i in (1, 2, 3))) for row in r]
        k = int(np.argmax(tn))
        assert v["peak_at_s"] == float(r[k]["s"])
        assert v["peak_at_u"] == float(r[k]["u"])
        assert v["peak_pose"] == [float(r[k][c]) for c in ("x", "y", "phi")]
        assert v["peak_torque_norm"] == pytest.approx(tn[k], rel=1e-12)
    # The arc turns the platform (0° to -20°): the table places the peak by u, with φ.
    table = summary_table(study)
    assert "at u [m]" in table and "φ [°]" in table and "at x [m]" not in table and "at s [m]" not in table
    peak = summary["variants"][0]
    assert f"{peak['peak_at_u']:.3f}{math.degrees(peak['peak_pose'][2]):>8.1f}" in table.splitlines()[3]


def test_figures_are_drawn_along_s(arc_run):
    _, out, _, _, _ = arc_run
    for name in ("fig2_workspace.png", "fig3_nonredundant_torques.png", "fig7_torque_norm_comparison.png"):
        assert (out / name).stat().st_size > 1000, name
    study = arc_run[0]
    res = study.variants[0]
    where, name = res.along
    assert name == "u" and np.all(np.diff(where) > 0)  # the arc turns the platform


def test_a_line_along_x_keeps_x():
    line = dict(ARC, trajectory={"start": [0.25, 0.144], "end": [0.27, 0.144], "step": 0.005})
    exp = parse_experiment(line)
    assert exp.trajectory.by_x
    arc = parse_experiment(ARC)
    assert not arc.trajectory.by_x
    vertical = parse_experiment(dict(ARC, trajectory={"start": [0.25, 0.14], "end": [0.25, 0.16], "step": 0.005}))
    assert not vertical.trajectory.by_x


@pytest.mark.parametrize("method", ["ga", "exhaustive", "path"])
def test_every_optimiser_on_a_general_machine(method):
    """Rails within their (negative) limits, and no worse than the box's corners and centre at any point
    (lattice points of the exhaustive and path searches; the GA, a heuristic with a small population
    here, to 1e-3)."""

    doc = {
        "name": "g",
        "manipulator": {
            "base_points": [[0.0, 0.0], [0.56, 0.04], [0.22, 0.52]],
            "platform_points": [[-0.07, -0.045], [0.085, -0.035], [-0.015, 0.075]],
            "proximal": [0.22, 0.2, 0.21],
            "distal": [0.2, 0.22, 0.2],
            "rail_angles_deg": [75, 165, -60],
            "rail_limits": [[-0.05, 0.05], [-0.04, 0.06], [-0.06, 0.03]],
        },
        "trajectory": {
            "arc": {"center": [0.27, 0.2], "radius": 0.06, "start_deg": -90, "end_deg": -60},
            "phi_deg": [-10, -5],
            "step": 0.01,
        },
        "variants": [{"name": "12", "redundant_legs": [1, 2]}],
        "optimizer": {
            "method": method,
            "ga": {"population": 20, "generations": 30},
            "exhaustive": {"resolution": 21, "refine_rounds": 20},
            "path": {"resolution": 11, "max_rail_step": 1.0},
        },
        "mujoco": {"static_check": False, "replay": False},
        "video": {"enabled": False},
    }
    exp = parse_experiment(doc)
    res = run_variant(exp, exp.variants[0])
    manip = res.variant.manipulator
    lo, hi = manip.rho_lower[:2], manip.rho_upper[:2]
    assert np.all(res.rho[:, :2] >= lo - 1e-15) and np.all(res.rho[:, :2] <= hi + 1e-15)
    np.testing.assert_array_equal(res.rho[:, 2], 0.0)
    poses, wrench = exp.poses(), np.broadcast_to(exp.wrench(), exp.poses().shape)
    found = objective_values(manip, poses, res.rho, wrench)
    np.testing.assert_allclose(found, res.objective, rtol=1e-9)
    for r1 in (lo[0], 0.5 * (lo[0] + hi[0]), hi[0]):
        for r2 in (lo[1], 0.5 * (lo[1] + hi[1]), hi[1]):
            other = objective_values(manip, poses, np.array([r1, r2, 0.0]), wrench)
            assert np.all(found <= other * (1 + (1e-3 if method == "ga" else 1e-9)) + 1e-12)
