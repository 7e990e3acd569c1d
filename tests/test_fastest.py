"""``timing.profile: time_optimal`` through the study (prrr.study.fastest), judged independently of its engine.

- The fastest motion keeps every limit: the efforts with inertia recomputed by MuJoCo's inverse dynamics at
  its exact states (the dynamics check), within 0.5 %, and a limit is reached (≥ 99 %); the same motion
  uniformly 3 % faster breaks a limit (dynamic_efforts at ṡ·1.03, s̈·1.03²).
- The 3-RRR has no traversal near its singularity at x = 0.405 m (its static torques there exceed the
  limit, recomputed by the statics), stated in summary.json as min_time null and no_traversal.
- A platform speed limit alone: the least time is at least U/speed_max and ṡ never exceeds it.
- A corner of a waypoints path is passed at rest.
- A dynamic schedule chosen under time_optimal holds every point at rest (its static efforts).
- Every method × rail set runs under time_optimal; bad input is refused by key, exit 2, nothing written.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest
import yaml

from prrr.app.cli import EXIT_USER, main
from prrr.config.experiment import parse_experiment
from prrr.core.dynamics import dynamic_efforts
from prrr.core.statics import efforts
from prrr.core.timing import derivatives
from prrr.errors import ConfigError
from prrr.io.summary import variant_dict
from prrr.io.tables import BINDING_COLUMN, trajectory_rows
from prrr.optim.time_optimal import rail_path
from prrr.study.study import run_study
from prrr.study.variant import run_variant

LIMITS = {"torque_max": 20.0, "rail_force_max": 150.0, "rail_speed_max": 1.0, "rail_accel_max": 20.0}


def doc(variants: list[dict[str, Any]], step: float = 0.005, **timing: Any) -> dict[str, Any]:
    return {
        "name": "fastest-test",
        "trajectory": {
            "start": [0.25, 0.144],
            "end": [0.48, 0.144],
            "step": step,
            "timing": {"profile": "time_optimal", **timing},
        },
        "constraints": dict(LIMITS),
        "variants": variants,
        "mujoco": {"static_check": False, "replay": False, "dynamics": True},
        "video": {"enabled": False},
    }


RRR = {"name": "3-RRR", "redundant_legs": []}
PATH2 = {"name": "2-DOKR path", "redundant_legs": [1, 2], "optimizer": {"method": "path"}}
GA2 = {"name": "2-DOKR", "redundant_legs": [1, 2], "optimizer": {"ga": {"generations": 20}}}
DYN2 = {"name": "2-DOKR dynamic", "redundant_legs": [1, 2], "optimizer": {"method": "dynamic"}}


@pytest.fixture(scope="module")
def study():
    exp = parse_experiment(doc([RRR, PATH2, GA2, DYN2]), "fastest.yaml")
    return run_study(exp, log=lambda line: None)


def ratios(exp, res, c: float = 1.0) -> float:
    """max |value| / limit over the samples and limits of the fastest profile run c times faster (ṡ·c, s̈·c²),
    with either interval's s̈ at each sample: the platform's and rails' chain rule and dynamic_efforts."""
    prof, manip = res.fastest.profile, res.variant.manipulator
    length = manip.platform_radius
    d1, d2 = derivatives(exp.trajectory, length)
    rho, r1, r2 = rail_path(manip, prof.s, res.rho)
    mass = exp.inertia.model(manip)
    k = manip.redundant_index
    sd = prof.s_dot[:, None] * c
    worst = 0.0
    for sdd in (np.append(prof.s_ddot, prof.s_ddot[-1]), np.insert(prof.s_ddot, 0, prof.s_ddot[0])):
        a = sdd[:, None] * c * c
        rd, rdd = r1 * sd, r1 * a + r2 * sd**2
        e = dynamic_efforts(manip, mass, res.poses, res.legs, d1 * sd, d1 * a + d2 * sd**2, rd, rdd, res.wrench)
        worst = max(worst, float(np.max(np.abs(e.tau))) / LIMITS["torque_max"])
        if k.size:
            worst = max(worst, float(np.max(np.abs(e.force[:, k]))) / LIMITS["rail_force_max"])
            worst = max(worst, float(np.max(np.abs(rd[:, k]))) / LIMITS["rail_speed_max"])
            worst = max(worst, float(np.max(np.abs(rdd[:, k]))) / LIMITS["rail_accel_max"])
    return worst


def test_the_3rrr_has_no_traversal_where_its_static_torque_breaks_the_limit(study):
    res = study.variant("3-RRR")
    assert res.fastest.min_time is None and res.timed is None
    stop = res.fastest.profile.no_traversal
    assert stop.limit == "torque_max"
    summary = variant_dict(res.summary())
    assert summary["min_time"] is None
    where = summary["no_traversal"]
    assert where["from_x"] <= 0.405 <= where["to_x"]
    assert (where["from_s"], where["to_s"]) == (stop.from_s, stop.to_s)
    static = np.max(np.abs(efforts(res.variant.manipulator, res.legs, res.wrench).tau), axis=1)
    inside = (res.poses[:, 0] >= where["from_x"]) & (res.poses[:, 0] <= where["to_x"])
    assert static[inside][0] > LIMITS["torque_max"] and static[inside][-1] > LIMITS["torque_max"]
    assert np.all(static[res.poses[:, 0] < where["from_x"]] <= LIMITS["torque_max"])
    assert res.sim.dynamics is None and res.sim.dynamics_error is None  # nothing moves: nothing to judge


@pytest.mark.parametrize("name", ["2-DOKR path", "2-DOKR", "2-DOKR dynamic"])
def test_the_fastest_motion_keeps_every_limit_in_mujoco_and_reaches_one(study, name):
    res = study.variant(name)
    assert res.fastest.min_time is not None
    check = res.sim.dynamics
    assert check is not None
    k = res.variant.manipulator.redundant_index
    mj = max(np.nanmax(np.abs(check.tau)) / LIMITS["torque_max"], np.nanmax(np.abs(check.force[:, k])) / 150.0)
    assert mj <= 1.005
    assert ratios(study.experiment, res) >= 0.99  # some limit is reached (an effort's or a rail rate's)
    assert res.violations is not None and res.violations.feasible.all()


@pytest.mark.parametrize("name", ["2-DOKR path", "2-DOKR dynamic"])
def test_three_percent_faster_breaks_a_limit(study, name):
    res = study.variant(name)
    assert ratios(study.experiment, res) <= 1.0 + 1e-9
    assert ratios(study.experiment, res, 1.03) > 1.0


def test_the_summary_csv_and_motion_agree_on_the_least_time(study):
    res = study.variant("2-DOKR path")
    t = res.timed.motion.t
    assert res.summary().min_time == pytest.approx(t[-1], rel=0, abs=0)
    dt = np.diff(res.fastest.profile.s) * 2.0 / (res.fastest.profile.s_dot[1:] + res.fastest.profile.s_dot[:-1])
    assert t[-1] == pytest.approx(np.sum(dt), rel=1e-12)  # the trapezoid in ṡ of a constant s̈: exact
    header, rows = trajectory_rows(res)
    col = header.index(BINDING_COLUMN)
    binding = [row[col] for row in rows]
    assert binding == list(res.fastest.profile.binding)
    assert set(binding) - {""} and set(binding) - {""} <= {"torque_max", "rail_force_max", "rail_accel_max"}
    assert rows[0][header.index("t")] == 0.0 and rows[-1][header.index("t")] == t[-1]


def test_a_per_point_schedule_is_also_timed_smoothed(study):
    res = study.variant("2-DOKR")
    smoothed = res.fastest.smoothed
    assert smoothed is not None
    out = variant_dict(res.summary())
    assert "smoothed_min_time" in out
    assert out["smoothed_min_time"] == smoothed.min_time
    assert study.variant("2-DOKR path").fastest.smoothed is None


def test_a_dynamic_schedule_under_time_optimal_holds_every_point_at_rest(study):
    res = study.variant("2-DOKR dynamic")
    static = efforts(res.variant.manipulator, res.legs, res.wrench)
    assert np.max(np.abs(static.tau)) <= LIMITS["torque_max"]
    k = res.variant.manipulator.redundant_index
    assert np.max(np.abs(static.force[:, k])) <= LIMITS["rail_force_max"]


def test_a_platform_speed_limit_alone_bounds_the_time_from_below():
    big = {key: 1e6 for key in LIMITS}
    speed = 0.05
    exp = parse_experiment({**doc([PATH2], step=0.01, speed_max=speed), "constraints": big}, "v.yaml")
    res = run_variant(exp, exp.variants[0], log=lambda line: None)
    prof = res.fastest.profile
    total = float(prof.s[-1])
    assert np.max(prof.s_dot) <= speed * (1 + 1e-12)
    assert res.fastest.min_time >= total / speed
    # At cruise from the first interval's end to the last's start; on those two, s̈ constant from rest
    # (ṡ² linear in s): 2Δ/speed each. The huge limits leave the ramps nothing else.
    step = np.diff(prof.s)
    expected = (total - step[0] - step[-1]) / speed + 2 * (step[0] + step[-1]) / speed
    assert res.fastest.min_time == pytest.approx(expected, rel=1e-6)
    assert set(prof.binding) - {""} == {"speed_max"}


def test_a_corner_is_passed_at_rest():
    d = doc([PATH2], step=0.01)
    d["trajectory"] = {"waypoints": [[0.25, 0.144, 0], [0.33, 0.144, 0], [0.33, 0.2, 0]], "step": 0.01,
                       "timing": {"profile": "time_optimal"}}  # fmt: skip
    exp = parse_experiment(d, "corner.yaml")
    res = run_variant(exp, exp.variants[0], log=lambda line: None)
    prof = res.fastest.profile
    corner = int(np.argmin(np.abs(prof.s - 0.08)))
    assert prof.s[corner] == pytest.approx(0.08)
    assert prof.s_dot[corner] == 0.0 and prof.binding[corner] == "corner"
    assert np.all(prof.s_dot[1:corner] > 0) and np.all(prof.s_dot[corner + 1 : -1] > 0)


METHODS = [
    {"method": "ga", "ga": {"generations": 5, "population": 10}},
    {"method": "path", "path": {"resolution": 7}},
    {"method": "exhaustive", "exhaustive": {"resolution": 5}},
    {"method": "dynamic", "dynamic": {"screen": 4, "restarts": 1, "iterations": 20, "start_resolution": 5}},
]


@pytest.mark.parametrize("legs", [[1], [2, 3], [1, 2, 3]])
@pytest.mark.parametrize("optimizer", METHODS, ids=lambda o: o["method"])
def test_every_method_and_rail_set_runs_under_time_optimal(legs, optimizer, tmp_path):
    d = doc([{"name": "v", "redundant_legs": legs, "optimizer": optimizer}], step=0.02, speed_max=1.0)
    d["mujoco"] = {"static_check": False, "replay": False, "dynamics": False}
    exp = parse_experiment(d, "combo.yaml")
    res = run_variant(exp, exp.variants[0], log=lambda line: None)
    fast = res.fastest
    assert (fast.min_time is None) == (fast.profile.no_traversal is not None) == (res.timed is None)
    if fast.min_time is not None:
        assert ratios(exp, res) <= 1.0 + 1e-9
    json.dumps(variant_dict(res.summary()))


@pytest.mark.parametrize(
    ("change", "key"),
    [
        (lambda d: d["constraints"].pop("torque_max"), "constraints.torque_max"),
        (lambda d: d["constraints"].pop("rail_force_max"), "constraints.rail_force_max"),
        (lambda d: d["trajectory"]["timing"].update(duration=1.0), "trajectory.timing.duration"),
        (lambda d: d["trajectory"]["timing"].update(speed_max=0.0), "trajectory.timing.speed_max"),
        (lambda d: d["trajectory"]["timing"].update(speed_max=float("nan")), "trajectory.timing.speed_max"),
        (lambda d: d["constraints"].update(torque_max=-1.0), "constraints.torque_max"),
        (lambda d: d["constraints"].update(rail_speed_max=float("inf")), "constraints.rail_speed_max"),
        (lambda d: d["trajectory"].update(timing={"duration": 1.0, "speed_max": 1.0}), "trajectory.timing.speed_max"),
    ],
)
def test_bad_input_is_refused_by_key_and_nothing_is_written(change, key, tmp_path, capsys):
    d = doc([RRR, PATH2])
    change(d)
    with pytest.raises(ConfigError) as err:
        parse_experiment(d, "bad.yaml")
    assert key in str(err.value)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(d), encoding="utf-8")
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == EXIT_USER
    assert key in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_rail_free_variant_needs_no_rail_force_limit():
    d = doc([RRR])
    d["constraints"].pop("rail_force_max")
    assert parse_experiment(d, "ok.yaml").variants[0].constraints.rail_force_max is None


@pytest.mark.parametrize(
    "variant", [DYN2, {"name": "3-DOKR path", "redundant_legs": [1, 2, 3], "optimizer": {"method": "path"}}]
)
def test_the_forward_replay_follows_the_fastest_traversal_within_a_millimetre_where_regular(variant):
    """On the shipped file's grid (231 points; on a coarse one the efforts between samples go unbounded)."""
    exp = parse_experiment(doc([variant], step=0.001), "fine.yaml")
    res = run_variant(exp, exp.variants[0], mujoco=True, log=lambda line: None)
    judged = res.sim.dynamics.timed
    assert judged.max_rel_error <= 1e-9  # MuJoCo's inverse dynamics at the exact states: the analytic efforts
    assert np.nanmax(judged.replay.tracking_error[~res.singular]) <= 1e-3


@pytest.mark.parametrize("name", ["2-DOKR path", "2-DOKR dynamic"])
def test_between_samples_judges_the_samples_too_and_its_note_says_where(study, name):
    """The finer path holds the samples themselves, so the ratio between samples is at least the largest at
    the samples (recomputed here by ratios()); where it is above 1 the variant's note says how much and where."""
    res = study.variant(name)
    between = res.fastest.between
    assert between.ratio >= ratios(study.experiment, res) * (1 - 1e-9)
    assert res.poses[0, 0] <= between.pose[0] <= res.poses[-1, 0]
    note = res.between_note()
    if between.ratio > 1.005:
        assert f"x = {between.pose[0]:.4g} m" in note and f"{between.ratio:.3g} times" in note
    else:
        assert note == ""
    assert variant_dict(res.summary())["between_samples"]["ratio"] == between.ratio
