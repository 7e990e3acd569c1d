"""What a researcher's own input hit (issue 24, "Input"): a spreadsheet's CSV, an arc of many turns, and refusals
that name what else a key takes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from prrr.config.experiment import load_experiment, parse_experiment
from prrr.errors import ConfigError

BASE = {"name": "x", "variants": [{"name": "a", "redundant_legs": [1]}]}
POSES = [(0.30, 0.144, 0.0), (0.31, 0.144, 5.0), (0.31, 0.150, -10.0)]


def refusal(doc: dict) -> str:
    with pytest.raises(ConfigError) as info:
        parse_experiment({**BASE, **doc}, source="exp.yaml")
    return str(info.value)


@pytest.mark.parametrize("bom", [b"", b"\xef\xbb\xbf"])
@pytest.mark.parametrize("newline", [b"\n", b"\r\n"])
def test_a_csv_saved_by_a_spreadsheet_is_read(tmp_path, bom, newline):
    """Excel's "CSV UTF-8" starts with a byte-order mark: the file gives the poses its rows say, as waypoints would."""
    rows = [b"x,y,phi_deg"] + [f"{x},{y},{p}".encode() for x, y, p in POSES]
    (tmp_path / "poses.csv").write_bytes(bom + newline.join(rows) + newline)
    (tmp_path / "exp.yaml").write_text("name: x\ntrajectory: {file: poses.csv, step: 0.002}\nvariants: [{name: a}]\n")
    exp = load_experiment(tmp_path / "exp.yaml")
    same = parse_experiment({**BASE, "trajectory": {"waypoints": [list(p) for p in POSES], "step": 0.002}})
    np.testing.assert_array_equal(exp.poses(), same.poses())
    assert exp.poses()[0].tolist() == [0.30, 0.144, 0.0]


def test_a_bad_byte_after_a_byte_order_mark_is_named_at_its_place_in_the_file(tmp_path):
    (tmp_path / "poses.csv").write_bytes(b"\xef\xbb\xbfx,y,phi_deg\n\xff\n")
    (tmp_path / "exp.yaml").write_text("name: x\ntrajectory: {file: poses.csv}\n")
    with pytest.raises(ConfigError, match=r"poses\.csv is not a UTF-8 text file \(byte 15\)"):
        load_experiment(tmp_path / "exp.yaml")


@pytest.mark.parametrize(("start", "end", "turns"), [(0, 3600, 10), (90, -450, 1.5), (0, 360, None), (10, 20, None)])
def test_an_arc_of_more_than_one_turn_loads_with_a_note_naming_the_key_and_the_turns(start, end, turns):
    arc = {"center": [0.3, 0.144], "radius": 0.01, "start_deg": start, "end_deg": end}
    exp = parse_experiment({**BASE, "trajectory": {"arc": arc, "step": 0.002}}, source="exp.yaml")
    notes = [n for n in exp.notes if "trajectory.arc" in n]
    # The arc is sampled whole: its points span |end - start| about the centre, at most `step` apart.
    poses = exp.poses()
    angles = np.unwrap(np.arctan2(poses[:, 1] - 0.144, poses[:, 0] - 0.3))
    assert math.degrees(angles[-1] - angles[0]) == pytest.approx(end - start, abs=1e-9)
    assert len(poses) == math.ceil(0.01 * math.radians(abs(end - start)) / 0.002 - 1e-9) + 1
    if turns is None:
        assert not notes
        return
    (note,) = notes
    span = abs(end - start)
    assert note == (
        f"exp.yaml: trajectory.arc: the arc runs {span:g} deg from start_deg to end_deg, "
        f"{turns:g} turns about its centre"
    )


@pytest.mark.parametrize(
    ("doc", "expected"),
    [
        (
            {
                "workspace": {"x": [0, 0.5], "y": [0, 0.5], "step": 0.1, "phi_deg": "0,20"},
                "load": {"direction": [1, 0]},
            },
            "exp.yaml: workspace.phi_deg: expected a number or a list of numbers [deg], got '0,20'",
        ),
        (
            {"load": {"force": [0, -30]}},
            "exp.yaml: load.force: expected a number, the force's magnitude [N] (its direction is load.direction: "
            "'against_motion' or a vector [ux, uy]), got [0, -30]",
        ),
        ({"load": {"direction": 1}}, "exp.yaml: load.direction: expected 'against_motion' or a vector [ux, uy], got 1"),
        (
            {"load": {"direction": "against"}},
            "exp.yaml: load.direction: expected 'against_motion' or a vector [ux, uy], got 'against' "
            "(did you mean 'against_motion'?)",
        ),
        (
            {"manipulator": {"distal": "0.2"}},
            "exp.yaml: manipulator.distal: expected a number or a list of 3 numbers [m], got '0.2'",
        ),
        (
            {"constraints": {"torque_max": "4 N·m"}},
            "exp.yaml: constraints.torque_max: expected a number or a list of 3 numbers (one per leg), got '4 N·m'",
        ),
        (
            {
                "trajectory": {
                    "arc": {"center": [0.3, 0.1], "radius": 0.01, "start_deg": 0, "end_deg": 9},
                    "phi_deg": "5",
                }
            },
            "exp.yaml: trajectory.phi_deg: expected a number or a list [start, end] of numbers [deg], got '5'",
        ),
    ],
)
def test_a_refusal_names_what_else_the_key_takes(doc, expected):
    assert refusal(doc) == expected


def test_a_list_where_a_list_is_allowed_is_read():
    """The alternatives the refusals name are accepted."""
    exp = parse_experiment(
        {
            **BASE,
            "workspace": {"x": [0, 0.5], "y": [0, 0.5], "step": 0.1, "phi_deg": [0, 20]},
            "load": {"force": 30, "direction": [0, -1]},
            "constraints": {"torque_max": [4, 5, 6]},
        }
    )
    assert exp.workspace.phi == (0.0, math.radians(20)) and exp.load.direction == (0.0, -1.0)
    np.testing.assert_array_equal(exp.wrench(), [0.0, -30.0, 0.0])
    assert exp.constraints.torque_max == (4.0, 5.0, 6.0)


def test_prrr_run_prints_the_note_of_a_ten_turn_arc(tmp_path, capsys):
    from prrr.app.cli import main

    path = tmp_path / "arc.yaml"
    path.write_text(
        "name: arc\ntrajectory:\n  arc: {center: [0.3, 0.144], radius: 0.005, start_deg: 0, end_deg: 3600}\n"
        "  step: 0.004\nvariants: [{name: 3-RRR, redundant_legs: []}]\n",
        encoding="utf-8",
    )
    args = [
        "run",
        str(path),
        "--out",
        str(tmp_path / "out"),
        "--no-mujoco",
        "--no-video",
        "--no-figures",
        "--quiet",
        "--workers",
        "1",
    ]
    assert main(args) == 0
    notes = [line for line in capsys.readouterr().err.splitlines() if "trajectory.arc" in line]
    assert notes == [
        f"prrr: note: {path}: trajectory.arc: the arc runs 3600 deg from start_deg to end_deg, "
        "10 turns about its centre"
    ]
