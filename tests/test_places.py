"""Places along a path that turns (issue 24): u, φ wherever a place is stated, and the summary under constraints.

u is checked against its rule written here (the length of the polyline of poses in (x, y, L·φ), segment
by segment from math.dist and |Δφ|), s against u bit for bit where nothing turns, the CSV's places
against its own x, y, phi columns, the crossings against the sign changes of the CSV's det_jx column, and
the infeasible count and binding limits against a plain-Python evaluation of every limit at every row
(the joints rebuilt from the CSV's rails and angles).
"""

from __future__ import annotations

import csv
import itertools
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prrr.app.run import run_experiment
from prrr.config.experiment import parse_experiment
from prrr.core import paper
from prrr.core.trajectory import Arc, Line, Trajectory
from prrr.io.figures import nonredundant_figure
from prrr.io.summary import summary_table
from prrr.io.video import overlay, render
from prrr.study.variant import run_variant

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True)

#: The issue's own 3-PRRR: 0.6 m base, rails at 30/150/270° of ±0.05 m, 0.15 m platform, 0.25/0.25 m links.
MACHINE = {
    "base_side": 0.6,
    "platform_side": 0.15,
    "proximal": 0.25,
    "distal": 0.25,
    "rail_angles_deg": [30, 150, 270],
    "rail_limits": [[-0.05, 0.05]] * 3,
}
#: Its platform's size R: the circumradius s/√3 of the 0.15 m platform [m].
R = 0.15 / math.sqrt(3.0)
LIMITS = {"elbow_min_deg": 5.0, "cond_max": 50.0, "rail_force_max": 300.0}
#: A tighter set, under which some points are feasible and two limits bind along the turn.
TIGHT = {"elbow_min_deg": 5.0, "cond_max": 20.0, "torque_max": [3.0, 4.8, 3.5]}


def _doc(name: str, trajectory: dict, variants: list[dict]) -> dict:
    return {
        "name": name,
        "manipulator": MACHINE,
        "trajectory": trajectory,
        "load": {"force": 30.0, "direction": [0.0, -1.0]},
        "constraints": LIMITS,
        "variants": variants,
        "optimizer": {"method": "exhaustive", "exhaustive": {"resolution": 5, "refine_rounds": 2}},
        "mujoco": {"static_check": False, "replay": False},
        "video": {"enabled": False},
    }


def _run(tmp_path, doc: dict, capsys):
    out, source = tmp_path / doc["name"], tmp_path / "e.yaml"
    source.write_text("# the experiment is the test's mapping\n", encoding="utf-8")  # pose files are found beside it
    study = run_experiment(parse_experiment(doc, source=str(source)), out, progress=None, figures=False)
    with open(out / "trajectory.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    return study, rows, {v["name"]: v for v in summary["variants"]}, capsys.readouterr().err


def _column(rows: list[dict], variant: str, key: str) -> np.ndarray:
    return np.array([float(r[key]) if r[key] else np.nan for r in rows if r["variant"] == variant])


# --------------------------------------------------------------------------------------------------
# u itself
# --------------------------------------------------------------------------------------------------


@st.composite
def polylines(draw, turning: bool = True):
    """Waypoints (x, y, φ [deg]) with turns in place, moves at constant φ and both at once; steps."""
    n = draw(st.integers(2, 6))
    pts = [[draw(st.floats(0.1, 0.4)), draw(st.floats(0.1, 0.4)), 0.0]]
    for _ in range(n - 1):
        kind = draw(st.sampled_from(["move", "turn", "both"] if turning else ["move"]))
        x, y, phi = pts[-1]
        if kind != "turn":
            x, y = x + draw(st.floats(0.002, 0.1)) * draw(st.sampled_from([-1, 1])), y + draw(st.floats(-0.1, 0.1))
        if kind != "move":
            phi += draw(st.floats(0.5, 120.0)) * draw(st.sampled_from([-1, 1]))
        pts.append([x, y, phi])
    return pts, draw(st.sampled_from([0.001, 0.004, 0.03])), draw(st.sampled_from([0.5, 1.0, 6.0]))


def _trajectory(pts: list[list[float]], step: float, step_deg: float) -> Trajectory:
    poses = [(x, y, math.radians(phi)) for x, y, phi in pts]
    segments = tuple(Line(a, b) for a, b in itertools.pairwise(poses))
    return Trajectory(segments, step, math.radians(step_deg), "waypoints")


@SETTINGS
@given(polylines(), st.sampled_from([0.01, R, 0.3]))
def test_u_grows_strictly_and_is_the_length_in_x_y_L_phi(case, length):
    traj = _trajectory(*case)
    u, p = traj.places(length), traj.samples.poses
    assert u[0] == 0.0 and np.all(np.diff(u) > 0)
    # Each step of a straight segment: the chord in (x, y, L·φ) (φ is linear along the segment).
    step = np.hypot(np.hypot(*np.diff(p[:, :2], axis=0).T), length * np.diff(p[:, 2]))
    np.testing.assert_allclose(u, np.concatenate([[0.0], np.cumsum(step)]), rtol=1e-9, atol=1e-13)
    # At the last point: the sum over the waypoints' segments of √(ℓ² + (L·Δφ)²).
    pts = case[0]
    total = sum(
        math.hypot(math.dist(a[:2], b[:2]), length * math.radians(abs(b[2] - a[2]))) for a, b in itertools.pairwise(pts)
    )
    assert u[-1] == pytest.approx(total, rel=1e-12)


@SETTINGS
@given(polylines(turning=False), st.sampled_from([0.01, R, 0.3]), st.floats(-90, 90))
def test_u_is_s_bit_for_bit_where_nothing_turns(case, length, phi):
    pts, step, step_deg = case
    traj = _trajectory([[x, y, phi] for x, y, _ in pts], step, step_deg)
    assert not traj.turns
    np.testing.assert_array_equal(traj.places(length), traj.samples.s)


def test_u_is_s_bit_for_bit_on_the_paper_line_and_a_flat_arc_and_grows_on_a_turning_arc():
    line = Trajectory()
    np.testing.assert_array_equal(line.places(R), line.samples.s)
    assert line.samples.s[-1] == pytest.approx(paper.LINE_END[0] - paper.LINE_START[0], abs=1e-15)
    flat = Trajectory((Arc((0.3, 0.2), 0.05, 0.0, 3.0, 0.2, 0.2),), 0.002, form="arc")
    np.testing.assert_array_equal(flat.places(R), flat.samples.s)
    turning = Trajectory((Arc((0.3, 0.2), 0.05, 0.0, 3.0, 0.2, -0.5),), 0.002, form="arc")
    u, s = turning.places(R), turning.samples.s
    # φ linear in arc length: u is s scaled by √(1 + (R·Δφ/ℓ)²), ℓ = r·Δa.
    np.testing.assert_allclose(u, s * math.hypot(1.0, R * 0.7 / 0.15), rtol=1e-12, atol=1e-15)
    assert turning.turns and not flat.turns and not line.turns


def test_a_length_that_is_not_positive_is_a_programming_error():
    for bad in (0.0, -1.0, math.inf, math.nan, "0.1"):
        with pytest.raises(ValueError, match="expected a length L > 0"):
            Trajectory().places(bad)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------------
# The two cases
# --------------------------------------------------------------------------------------------------


def test_a_csv_path_ending_with_a_turn_in_place_gets_a_place_per_point(tmp_path, capsys):
    (tmp_path / "poses.csv").write_text(
        "x,y,phi_deg\n0.25,0.17,0\n0.28,0.17,-5\n0.30,0.20,-10\n0.30,0.22,-10\n0.30,0.22,15\n", encoding="utf-8"
    )
    doc = _doc("csv", {"file": "poses.csv"}, [{"name": "3-RRR", "redundant_legs": []}])
    study, rows, _, _ = _run(tmp_path, doc, capsys)
    x, y, phi, phi_deg, s, u = (_column(rows, "3-RRR", k) for k in ("x", "y", "phi", "phi_deg", "s", "u"))
    np.testing.assert_array_equal(phi_deg, np.degrees(phi))
    turn = (x == 0.30) & (y == 0.22)
    assert turn.sum() == 26 and np.all(s[turn] == s[turn][0])  # s stands still on the turn in place ...
    assert np.all(np.diff(u) > 0)  # ... u does not
    np.testing.assert_allclose(np.diff(u[turn]), R * np.abs(np.diff(phi[turn])), rtol=1e-12)
    # u from the CSV's own columns: the chord in (x, y, R·φ) of each step.
    step = np.hypot(np.hypot(np.diff(x), np.diff(y)), R * np.diff(phi))
    np.testing.assert_allclose(u, np.concatenate([[0.0], np.cumsum(step)]), rtol=1e-12, atol=1e-15)
    # The figures' abscissa is u, with φ on a top axis at u's ticks.
    (res,) = study.variants
    fig = nonredundant_figure(res)
    fig.canvas.draw()
    ax = fig.axes[0]
    assert ax.get_xlabel().startswith("place u along the path [m]") and f"R = {1e3 * R:.3g} mm" in ax.get_xlabel()
    (top,) = ax.child_axes
    assert top.get_xlabel() == "platform φ [°]"
    ticks = [t for t in top.get_xticklabels() if ax.get_xlim()[0] <= t.get_position()[0] <= ax.get_xlim()[1]]
    assert len(ticks) >= 3
    for t in ticks:
        assert t.get_text() == f"{np.interp(t.get_position()[0], u, phi_deg):.0f}"


def test_a_turn_in_place_states_u_and_phi_where_the_trouble_is(tmp_path, capsys):
    """The issue's waypoints: the 3-RRR's trouble is at φ ≈ 137–139°, all at s = 0."""
    doc = _doc(
        "turn",
        {"waypoints": [[0.3, 0.17, 0], [0.3, 0.17, 170]]},
        [{"name": "3-RRR", "redundant_legs": []}, {"name": "1-DOKR", "redundant_legs": [1]}],
    )
    study, rows, summary, err = _run(tmp_path, doc, capsys)
    phi_deg, s, u, det = (_column(rows, "3-RRR", k) for k in ("phi_deg", "s", "u", "det_jx"))
    assert len(u) == 171 and np.all(s == 0.0)
    np.testing.assert_allclose(u, R * np.radians(phi_deg), rtol=1e-12, atol=1e-15)
    feasible = _column(rows, "3-RRR", "feasible").astype(bool)
    np.testing.assert_allclose(phi_deg[~feasible], [137.0, 138.0, 139.0], atol=1e-9)
    rrr = summary["3-RRR"]
    # The crossings where det J_x of the CSV changes sign: midpoints of u and φ there.
    flips = np.flatnonzero(np.sign(det[:-1]) != np.sign(det[1:]))
    assert len(flips) == 1
    mid = lambda v: [0.5 * (v[i] + v[i + 1]) for i in flips]  # noqa: E731
    assert rrr["type2_crossings_at_s"] == [0.0]
    np.testing.assert_allclose(rrr["type2_crossings_at_u"], mid(u), rtol=1e-15)
    np.testing.assert_allclose(rrr["type2_crossings_at_phi_deg"], mid(phi_deg), rtol=1e-15)
    assert 137.0 < rrr["type2_crossings_at_phi_deg"][0] < 139.0
    assert rrr["infeasible_stretches_u"] == [[u[~feasible][0], u[~feasible][-1]]]
    np.testing.assert_allclose(rrr["infeasible_stretches_phi_deg"], [[137.0, 139.0]], atol=1e-9)
    k = int(np.nanargmax(np.hypot.reduce([_column(rows, "3-RRR", f"tau{i}") for i in (1, 2, 3)], axis=0)))
    assert rrr["peak_at_u"] == u[k] and 137.0 <= phi_deg[k] <= 139.0
    # The note says where (u and φ), and what is true of a variant without rails.
    (note,) = [line for line in err.splitlines() if line.startswith("prrr: note: 3-RRR")]
    assert "3 of 171 points are infeasible" in note and "its optimiser" not in note
    assert "it has no rails to move: its one configuration breaks a limit there" in note
    assert f"u = {u[~feasible][0]:.4g}..{u[~feasible][-1]:.4g} m, φ 137..139°" in note and "binding: cond_max" in note
    # The table: the peak by u and φ; the infeasible points and the binding limit.
    table = summary_table(study).splitlines()
    assert "at u [m]" in table[1] and "φ [°]" in table[1] and "infeasible" in table[1] and "binding" in table[1]
    cells = table[3].split()
    assert cells[:2] == ["3-RRR", "none"] and cells[3:5] == [f"{u[k]:.3f}", f"{phi_deg[k]:.1f}"]
    assert cells[7] == "3" and table[3].endswith("  cond_max (3)")


# --------------------------------------------------------------------------------------------------
# The summary under constraints, against every limit checked at every row
# --------------------------------------------------------------------------------------------------


def _excess(manip, row: dict, limits: dict) -> dict[str, float]:
    """Each limit's normalised excess at one CSV row (constraints' module docstring), in plain Python."""
    phi = float(row["phi"])
    c, s_ = math.cos(phi), math.sin(phi)
    out = {}
    if "cond_max" in limits:
        out["cond_max"] = max(0.0, float(row["cond_jx"]) / limits["cond_max"] - 1.0)
    if "elbow_min_deg" in limits:
        total = 0.0
        for i in range(3):
            rho = float(row[f"rho{i + 1}"])
            a = manip.base_points[i] + rho * manip.rail_directions[i]
            th = float(row[f"theta{i + 1}"])
            b = a + manip.l1[i] * np.array([math.cos(th), math.sin(th)])
            cp = manip.platform_points[i]
            cc = np.array([float(row["x"]) + c * cp[0] - s_ * cp[1], float(row["y"]) + s_ * cp[0] + c * cp[1]])
            e1, e2 = b - a, cc - b
            sin_psi = abs(e1[0] * e2[1] - e1[1] * e2[0]) / (math.hypot(*e1) * math.hypot(*e2))
            total += max(0.0, 1.0 - sin_psi / math.sin(math.radians(limits["elbow_min_deg"])))
        out["elbow_min_deg"] = total
    if "torque_max" in limits:
        cap = limits["torque_max"]
        out["torque_max"] = sum(max(0.0, abs(float(row[f"tau{i + 1}"])) / cap[i] - 1.0) for i in range(3))
    if "rail_force_max" in limits:
        f = [float(row[f"f{i + 1}"]) for i in range(3) if row[f"f{i + 1}"]]
        out["rail_force_max"] = sum(max(0.0, abs(v) / limits["rail_force_max"] - 1.0) for v in f)
    return out


def test_infeasible_points_and_binding_limits_are_those_of_every_limit_checked_at_every_row(tmp_path, capsys):
    doc = _doc(
        "limits",
        {"waypoints": [[0.3, 0.17, 0], [0.3, 0.17, 170]], "step_deg": 2.0},
        [
            {"name": "3-RRR", "redundant_legs": []},
            {"name": "tight 3-RRR", "redundant_legs": [], "constraints": TIGHT},
            {"name": "tight 1-DOKR", "redundant_legs": [1], "constraints": TIGHT},
        ],
    )
    study, rows, summary, err = _run(tmp_path, doc, capsys)
    table = summary_table(study).splitlines()
    binding_at = table[1].index("binding")
    for res in study.variants:
        name = res.variant.name
        limits = TIGHT if name.startswith("tight") else LIMITS
        mine = [r for r in rows if r["variant"] == name]
        excess = [_excess(res.variant.manipulator, r, limits) for r in mine]
        bad = [any(v > 1e-9 for v in e.values()) for e in excess]
        # No row within round-off of a limit (where the two computations could tell it apart), and the
        # plain check and the package's agree row by row.
        assert all(v == 0.0 or v > 1e-9 for e in excess for v in e.values()), name
        assert [r["feasible"] == "0" for r in mine] == bad, name
        counts: dict[str, int] = {}
        for e, b in zip(excess, bad, strict=True):
            if b:
                counts[max(e, key=e.get)] = counts.get(max(e, key=e.get), 0) + 1
        entry = summary[name]
        assert entry["infeasible_points"] == sum(bad) and entry["binding_constraints"] == counts, name
        line = next(t for t in table if t.startswith(name + " "))
        assert line.split()[7 + name.count(" ")] == str(sum(bad))
        ranked = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
        assert line[binding_at:] == (", ".join(f"{k} ({n})" for k, n in ranked) or "-"), name
    for name in ("tight 3-RRR", "tight 1-DOKR"):
        assert 0 < summary[name]["infeasible_points"] < 86, name
    assert summary["tight 3-RRR"]["infeasible_points"] > 10 and len(summary["tight 3-RRR"]["binding_constraints"]) >= 2
    notes = {line.split(":")[2].strip(): line for line in err.splitlines() if line.startswith("prrr: note:")}
    assert "its one configuration breaks a limit there" in notes["tight 3-RRR"]
    assert "its optimiser found no rails keeping every constraint" in notes["tight 1-DOKR"]


# --------------------------------------------------------------------------------------------------
# The video panel
# --------------------------------------------------------------------------------------------------


def test_the_video_panel_shows_phi_where_the_path_turns():
    doc = _doc("panel", {"waypoints": [[0.3, 0.17, 0], [0.3, 0.17, 40]], "step_deg": 4.0}, [{"name": "3-RRR"}])
    doc.pop("constraints")
    exp = parse_experiment(doc)
    res = run_variant(exp, exp.variants[0])
    flat = res._replace(poses=np.column_stack([res.poses[:, :2], np.zeros(len(res.poses))]))
    rows = {}
    for case in (res, flat):
        fr = render.framing(case.variant.manipulator, case.poses, 640, 480, arrow=0.12)
        _, pose, used = render.frame_qpos(case)
        ov = overlay.Overlay(case, fr, pose, used, 0.12)
        lay = ov.layout
        blank = np.full((480, 640, 3), 250, dtype=np.uint8)
        frame = ov.draw(blank, 7, np.zeros((3, 3, 2)))
        rows[case is res] = (lay, frame)
        if case is res:
            text = f"φ = {np.degrees(res.poses[7, 2]):.1f}°"
            assert text == "φ = 28.0°" and ov.fonts.text.getlength(text) <= fr.panel - 2 * lay.pad
            band = frame[lay.y_phi : lay.y_phi + ov.fonts.size, lay.x0 : 640 - lay.pad]
            assert (band.max(axis=-1) < 100).sum() > 20  # the φ row is written, in dark text
    (turning, _), (straight, _) = rows[True], rows[False]
    assert straight.y_phi is None and turning.y_phi == straight.y_source
    assert turning.y_source - straight.y_source == turning.y_phi - turning.y_x


def test_a_curved_path_that_does_not_turn_keeps_s(tmp_path, capsys):
    """An arc at constant φ: u is s in the CSV bit for bit, and the table and figures say s."""
    arc = {"arc": {"center": [0.3, 0.17], "radius": 0.03, "start_deg": 0, "end_deg": 90}, "phi_deg": 10, "step": 0.004}
    doc = _doc("flat", arc, [{"name": "3-RRR", "redundant_legs": []}])
    doc.pop("constraints")
    study, rows, summary, _ = _run(tmp_path, doc, capsys)
    assert [r["u"] for r in rows] == [r["s"] for r in rows] and len(rows) == 13
    assert summary["3-RRR"]["peak_at_u"] == summary["3-RRR"]["peak_at_s"]
    assert summary["3-RRR"]["type2_crossings_at_u"] == summary["3-RRR"]["type2_crossings_at_s"]
    table = summary_table(study).splitlines()
    assert "at s [m]" in table[1] and "φ [°]" not in table[1] and "infeasible" not in table[1]
    (res,) = study.variants
    assert res.along[1] == "s" and nonredundant_figure(res).axes[0].child_axes == []
