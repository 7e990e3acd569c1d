"""The MuJoCo checks of a study: typed results, failures reported per variant, replay problems said aloud."""

from __future__ import annotations

import numpy as np
import pytest

import prrr.study.checks as simulate
from prrr.config.experiment import parse_experiment
from prrr.errors import SimulationError
from prrr.io.figures import write_figures
from prrr.io.summary import summary_dict, summary_table
from prrr.io.tables import write_csv
from prrr.io.video import frame_qpos
from prrr.sim.checks import ReplayCheck, SimChecks, StaticCheck
from prrr.sim.settings import REPLAY_TOL, STATIC_TOL, TRACK_TOL
from prrr.study.study import run_study

SHORT = {"start": [0.30, 0.144], "end": [0.303, 0.144], "step": 0.001}


def _exp(**mujoco):
    timed = dict(SHORT, timing={"duration": 0.5, "profile": "constant"})  # the dynamics check needs times
    return parse_experiment(
        {
            "name": "t",
            "trajectory": timed if mujoco.get("dynamics") else SHORT,
            "variants": [{"name": "3-RRR"}, {"name": "1-DOKR", "redundant_legs": [1]}],
            "mujoco": {"static_check": True, "replay": False, **mujoco},
        }
    )


def test_static_check_agrees_and_is_summarised():
    study = run_study(_exp())
    for res in study.variants:
        st = res.sim.static
        assert isinstance(st, StaticCheck) and res.sim.replay is None and res.sim.dynamics is None
        scaled = np.concatenate(
            [
                np.abs(st.tau - res.efforts.tau) / np.maximum(1.0, np.abs(res.efforts.tau)),
                np.abs(st.force - res.efforts.force) / np.maximum(1.0, np.abs(res.efforts.force)),
            ],
            axis=1,
        )
        err = np.max(scaled)
        assert st.max_error == pytest.approx(err, rel=1e-12, abs=1e-18)
        assert st.within_tolerance and err <= STATIC_TOL and st.points_compared == len(res.poses)
        assert res.poses[np.argmax(np.max(scaled, axis=1)), 0] == st.max_error_at_x
        # summary.json carries the same figures under the same keys.
        (v,) = [v for v in summary_dict(study)["variants"] if v["name"] == res.variant.name]
        assert v["mujoco_static"] == {
            "max_error": st.max_error,
            "max_error_at_x": st.max_error_at_x,
            "points_compared": len(res.poses),
            "tolerance": STATIC_TOL,
            "within_tolerance": True,
        }
        assert "mujoco_replay" not in v and "mujoco_dynamics" not in v


def test_a_failing_model_is_reported_for_that_variant_only(monkeypatch, capsys, tmp_path):
    real = simulate._static

    def broken(exp, res, progress=None):
        if res.variant.name == "1-DOKR":
            raise SimulationError("model does not compile: fake failure")
        return real(exp, res, progress)

    monkeypatch.setattr(simulate, "_static", broken)
    study = run_study(_exp())
    err = capsys.readouterr().err
    assert err.splitlines() == ["prrr: 1-DOKR: MuJoCo static failed: model does not compile: fake failure"]
    ok, bad = study.variants
    assert ok.sim.static is not None and ok.sim.static_error is None
    assert bad.sim == SimChecks(static_error="model does not compile: fake failure")
    variants = summary_dict(study)["variants"]
    assert variants[1]["mujoco_static"] == {"error": "model does not compile: fake failure"}
    assert "FAILED" in summary_table(study).splitlines()[4]
    write_csv(tmp_path / "t.csv", study.variants)
    lines = (tmp_path / "t.csv").read_text().splitlines()
    header = lines[0].split(",")
    col = header.index("tau1_mj")
    rows = [line.split(",") for line in lines[1:]]
    assert all(r[col] != "" for r in rows if r[0] == "3-RRR")
    assert all(r[col] == "" for r in rows if r[0] == "1-DOKR")


def test_replay_check_compares_with_the_reached_configuration():
    notes = []
    study = run_study(_exp(static_check=False, replay=True), log=notes.append)
    assert notes == []  # a regular stretch of the line: nothing to report
    table = summary_table(study)
    assert "*" not in table
    for res in study.variants:
        rp = res.sim.replay
        assert isinstance(rp, ReplayCheck) and res.sim.static is None
        assert rp.replay.stable and rp.points_compared == len(res.poses) and rp.points_left_out == 0
        # Regular stretch of the line: the reached pose is the planned one to servo compliance, and the
        # simulated efforts equal the analytic ones of the reached configuration within 2 %.
        assert rp.off_line_points == 0 and rp.max_rel_error <= REPLAY_TOL and rp.within_tolerance
        np.testing.assert_allclose(rp.replay.pose, res.poses, atol=TRACK_TOL)
        tau, an = rp.replay.tau, res.efforts.tau
        np.testing.assert_allclose(tau, an, rtol=REPLAY_TOL, atol=REPLAY_TOL * np.abs(an).max())
        assert rp.problems() == [] and res.sim.problems() == []


def test_replay_problems_are_logged_one_line_each_and_marked_in_the_table(capsys):
    """A tracking tolerance of 1 nm and a settling tolerance no servo reaches in one hold: every point is
    off the line and none settles. Each problem is one ``prrr: <variant>: MuJoCo replay ...`` line, and the
    table's replay column is starred, with the counts of the points left out under it."""
    tol = 1e-9
    settings = {"track_tol": tol, "settle_tol": 1e-13, "settle_time": 0.05, "max_settle_time": 0.05}
    exp = _exp(static_check=False, replay=True, replay_settings=settings)
    study = run_study(exp)
    lines = capsys.readouterr().err.splitlines()
    R = exp.variants[0].manipulator.platform_radius
    table = summary_table(study).splitlines()
    for res in study.variants:
        rp = res.sim.replay
        # Off the line and unsettled, counted from the replay's own record, independently of the check.
        d = rp.replay.pose - res.poses
        off = np.hypot(d[:, 0], d[:, 1]) + R * np.abs(d[:, 2]) > tol
        n = len(res.poses)
        assert off.all() and rp.off_line_points == n
        assert not rp.replay.settled.any() and rp.unsettled_points == n and rp.points_compared == 0
        mine = [line for line in lines if line.startswith(f"prrr: {res.variant.name}: ")]
        assert len(mine) == 3 and all(line.startswith(f"prrr: {res.variant.name}: MuJoCo replay ") for line in mine)
        x0 = f"first at x = {res.poses[0, 0]:.4g} m"
        assert f"MuJoCo replay left the line by more than {tol:g} m at {n} point(s) ({x0}" in mine[1]
        assert mine[0].endswith(f"did not settle at {n} point(s) ({x0}); they are left out of the comparison")
        assert mine[2].startswith(f"prrr: {res.variant.name}: MuJoCo replay compared no point with the statics")
        # summary.json says the same.
        (v,) = [v for v in summary_dict(study)["variants"] if v["name"] == res.variant.name]
        s = v["mujoco_replay"]
        assert s["off_line_points"] == n and s["unsettled_points"] == n and s["points_compared"] == 0
        assert s["max_rel_error"] is None and s["within_tolerance"] is False
        # The table: no comparison -> "-", starred, and the legend gives the count.
        (row,) = [r for r in table if r.startswith(f"{res.variant.name} ")]
        assert row.split()[-3:-1] == ["-*", "-"]  # replay and off line; the link clearance follows
        assert f"  {res.variant.name}: {n} of {n} ({n} not settled, 0 with cond(J_x) > 100)" in table
    assert len(lines) == 6
    assert "*: points left out of the replay comparison (a point can have both reasons):" in table


def test_replay_problem_lines_from_the_typed_check():
    """Each recorded problem gives its own sentence; a partial comparison stars the table's number."""
    study = run_study(_exp(static_check=False, replay=True))
    res = study.variants[0]
    rp = res.sim.replay
    n = len(res.poses)
    settled = np.arange(n) != 2
    same = np.arange(n) < 3
    rr = rp.replay._replace(settled=settled, same_mode=same, stable=False, warnings=["MuJoCo warning X"])
    bad = rp._replace(
        replay=rr,
        compared=rp.compared & settled,
        points_compared=n - 1,
        unsettled_points=1,
        mode_changes=1,
        max_rel_error=0.5,
        within_tolerance=False,
    )
    x = res.poses[:, 0]
    assert bad.problems() == [
        "MuJoCo replay went unstable: MuJoCo warning X",
        f"MuJoCo replay did not settle at 1 point(s) (first at x = {x[2]:.4g} m); they are left out of the comparison",
        f"MuJoCo replay left the working mode at 1 point(s) (first at x = {x[3]:.4g} m); its efforts there are "
        "compared with those of the configuration it reached",
        f"MuJoCo replay disagrees with the statics: relative error 0.5 at x = {rp.max_rel_error_at_x:.4g} m "
        f"(tolerance {REPLAY_TOL:g})",
    ]
    starred = study._replace(variants=(res._replace(sim=res.sim._replace(replay=bad)),))
    table = summary_table(starred)
    assert "UNSTABLE*" in table and f"  3-RRR: 1 of {n} (1 not settled, 0 with cond(J_x) > 100)" in table
    good = study._replace(variants=(res,))
    assert f"{rp.max_rel_error:.1e} ({rp.max_rel_error_at_x:.3f})" in summary_table(good)


def _fingerprint(obj) -> list:
    """Every array and number reachable from a result (NamedTuples, tuples, lists), as bytes and values."""
    if isinstance(obj, np.ndarray):
        return [(obj.dtype.str, obj.shape, obj.tobytes())]
    if isinstance(obj, tuple | list):
        return [item for value in obj for item in _fingerprint(value)]
    if isinstance(obj, dict):
        return [item for key, value in obj.items() for item in [key, *_fingerprint(value)]]
    return [repr(obj)]


def test_outputs_leave_the_results_as_built(tmp_path):
    """Writing the CSV, summary, table, figures and choosing the video's frames changes no result."""
    study = run_study(_exp(replay=True, dynamics=True), log=lambda note: None)
    assert all(r.sim.static and r.sim.replay and r.sim.dynamics for r in study.variants)
    before = [_fingerprint(r[1:]) for r in study.variants]  # every field but the (frozen) variant
    write_csv(tmp_path / "t.csv", study.variants)
    summary_dict(study)
    summary_table(study)
    write_figures(study, tmp_path)
    for r in study.variants:
        frame_qpos(r)
    assert [_fingerprint(r[1:]) for r in study.variants] == before
