"""Constraints (``constraints:``): what the optimisers keep.

Every limit is re-checked here from the CSV's own columns (pose, rails, angles, torques, forces) with
the analytic core and formulas written in this file (the elbow angle by arccos of the link directions,
cond by numpy's SVD of a J_x written in conftest), never by the fused kernel the optimisers ran; the
optima are compared with brute-force lattice searches through the analytic core.
"""

from __future__ import annotations

import csv
import math

import matplotlib.pyplot as plt
import numpy as np
import pytest
import yaml
from conftest import PAPER_WRENCH, own_dimensionless_jx

from prrr.app.cli import EXIT_USER, main
from prrr.app.run import run_experiment
from prrr.config.experiment import parse_experiment, resolved_settings
from prrr.core.constraints import INFEASIBLE_BASE, Constraints, ranked, violation
from prrr.core.geometry import Manipulator
from prrr.core.kinematics import inverse_kinematics
from prrr.core.objective import fast_objective_values, fast_rail_objective, objective_values
from prrr.core.singularity import indicators
from prrr.core.statics import efforts
from prrr.errors import ConfigError
from prrr.io.figures import _torques
from prrr.io.tables import fmt, trajectory_rows
from prrr.study.variant import run_variant

LIMITS = {"elbow_min_deg": 5.0, "cond_max": 50.0, "rail_force_max": 300.0, "torque_max": 6.0, "type1_min": 0.05}


def _random_inputs(rng: np.random.Generator, n: int):
    pose = np.stack([rng.uniform(0.15, 0.35, n), rng.uniform(0.05, 0.25, n), rng.uniform(-0.5, 0.5, n)], axis=-1)
    rho = rng.uniform(0.0, 0.15, (n, 3))
    wrench = rng.normal(size=(n, 3)) * [50.0, 50.0, 5.0]
    return pose, rho, wrench


def _analytic(manip, pose, rho, wrench, limits, kind="revolute"):
    legs = inverse_kinematics(manip, pose, rho)
    eff = efforts(manip, legs, wrench)
    viol = violation(manip, legs, eff, indicators(manip, legs), limits)
    return objective_values(manip, pose, rho, wrench, kind), viol


@pytest.mark.parametrize("legs", [(), (1,), (2, 3), (1, 2, 3)])
@pytest.mark.parametrize("kind", ["revolute", "all", "peak"])
def test_fused_violation_is_the_analytic_one(legs, kind):
    rng = np.random.default_rng(len(legs) + 7 * len(kind))
    manip = Manipulator(redundant_legs=legs)
    pose, rho, wrench = _random_inputs(rng, 4000)
    rho = np.where(manip.redundant_mask, rho, 0.0)
    limits = Constraints(**LIMITS)
    with np.errstate(all="ignore"):
        value, viol = _analytic(manip, pose, rho, wrench, limits, kind)
    got = fast_objective_values(manip, pose, rho, wrench, kind, 0.2, limits)
    feasible = viol.total == 0.0
    reach = np.isfinite(value)
    assert 0.02 < np.mean(feasible) < 0.9 and np.mean(~feasible & reach) > 0.05  # both kinds exercised
    np.testing.assert_array_equal(np.isinf(got), ~reach | ~np.isfinite(viol.total))
    clear = reach & ((viol.total == 0.0) | (viol.total > 1e-6))  # leave out the boundary itself
    np.testing.assert_array_equal((got < INFEASIBLE_BASE)[clear], feasible[clear])
    np.testing.assert_allclose(got[clear & feasible], value[clear & feasible], rtol=1e-10)
    bad = clear & ~feasible & np.isfinite(viol.total)
    np.testing.assert_allclose(got[bad] / INFEASIBLE_BASE - 1.0, np.minimum(viol.total[bad], 1e6), rtol=1e-6)


def test_peak_objective_is_the_largest_torque():
    manip = Manipulator(redundant_legs=(1,))
    rng = np.random.default_rng(3)
    pose, rho, wrench = _random_inputs(rng, 500)
    with np.errstate(all="ignore"):
        tau = efforts(manip, inverse_kinematics(manip, pose, rho), wrench).tau
        got = fast_objective_values(manip, pose, rho, wrench, "peak")
    ok = np.isfinite(got)
    assert ok.mean() > 0.2
    np.testing.assert_allclose(got[ok], np.max(np.abs(tau[ok]), axis=-1), rtol=1e-10)


def test_ranking_is_feasibility_first():
    value = np.array([5.0, 1e20, 3.0, 7.0, np.inf])
    viol = np.array([0.0, 0.0, 0.2, 0.1, 0.0])
    order = np.argsort(ranked(value, viol))
    assert order.tolist() == [0, 1, 3, 2, 4]


def _doc(method: str, limits: dict, legs=((1,), (1, 2)), **traj) -> dict:
    return {
        "name": "limits",
        "trajectory": {"start": [0.33, 0.144], "end": [0.36, 0.144], "step": 0.003, **traj},
        "variants": [{"name": f"{len(v)}-DOKR", "redundant_legs": list(v)} for v in legs],
        "optimizer": {"method": method, "exhaustive": {"resolution": 61, "refine_rounds": 40}},
        "constraints": limits,
        "mujoco": {"static_check": False, "replay": False},
        "video": {"enabled": False},
    }


def _csv(path):
    with open(path, encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _own_limits(manip: Manipulator, rows) -> dict:
    """Each limit's value per row, from the CSV's columns only (own formulas, and numpy's SVD)."""
    get = lambda cols: np.array([[float(r[c]) if r[c] else 0.0 for c in cols] for r in rows])  # noqa: E731
    x = get(("x", "y", "phi"))
    rho, theta = get(("rho1", "rho2", "rho3")), get(("theta1", "theta2", "theta3"))
    tau, force = get(("tau1", "tau2", "tau3")), get(("f1", "f2", "f3"))
    A = manip.base_points + rho[..., None] * manip.rail_directions
    B = A + manip.l1[:, None] * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
    loc = manip.platform_points
    C = x[:, None, :2] + np.stack(
        [c[:, None] * loc[:, 0] - s[:, None] * loc[:, 1], s[:, None] * loc[:, 0] + c[:, None] * loc[:, 1]], axis=-1
    )
    e = (B - A) / np.linalg.norm(B - A, axis=-1, keepdims=True)
    n = (C - B) / np.linalg.norm(C - B, axis=-1, keepdims=True)
    psi = np.degrees(np.arccos(np.clip(np.sum(e * n, axis=-1), -1.0, 1.0)))
    return {
        "elbow": psi,
        "cond": np.linalg.cond(own_dimensionless_jx(manip, B, C, x[:, :2])),
        "tau": np.abs(tau),
        "force": np.abs(force),
        "closure": np.abs(np.linalg.norm(C - B, axis=-1) - manip.l2),
    }


@pytest.mark.parametrize("method", ["ga", "exhaustive", "path"])
def test_every_limit_holds_at_every_feasible_row(tmp_path, method):
    limits = {"elbow_min_deg": 5.0, "cond_max": 50.0, "rail_force_max": 60.0, "torque_max": 12.0}
    exp = parse_experiment(_doc(method, limits))
    run_experiment(exp, tmp_path / "out", progress=None, figures=False)
    rows = _csv(tmp_path / "out" / "trajectory.csv")
    for v in exp.variants:
        mine = [r for r in rows if r["variant"] == v.name]
        own = _own_limits(v.manipulator, mine)
        assert np.all(own["closure"] < 1e-9)
        feasible = np.array([r["feasible"] == "1" for r in mine])
        holds = (
            np.all((own["elbow"] >= 5.0 - 1e-9) & (own["elbow"] <= 175.0 + 1e-9), axis=-1)
            & (own["cond"] <= 50.0 * (1 + 1e-9))
            & np.all(own["tau"] <= 12.0 * (1 + 1e-9), axis=-1)
            & np.all(own["force"] <= 60.0 * (1 + 1e-9), axis=-1)
        )
        assert feasible.any()
        assert np.all(holds[feasible]), v.name
        strict = (
            np.all((own["elbow"] > 5.0 + 1e-6) & (own["elbow"] < 175.0 - 1e-6), axis=-1)
            & (own["cond"] < 50.0 * (1 - 1e-6))
            & np.all(own["tau"] < 12.0 * (1 - 1e-6), axis=-1)
            & np.all(own["force"] < 60.0 * (1 - 1e-6), axis=-1)
        )
        assert not np.any(strict[~feasible]), v.name  # a row marked infeasible breaks some limit


def _lattice(manip, poses, limits, n=20001, kind="revolute"):
    """Brute force over the 1-rail box: per point the best feasible objective and the least violation."""
    grid = np.linspace(manip.rho_lower[0], manip.rho_upper[0], n)
    best, least = [], []
    for pose in poses:
        rho = np.zeros((n, 3))
        rho[:, 0] = grid
        with np.errstate(all="ignore"):
            value, viol = _analytic(manip, pose[None], rho, PAPER_WRENCH, limits, kind)
        ok = viol.total == 0.0
        best.append(np.min(value[ok]) if ok.any() else np.nan)
        least.append(np.min(viol.total))
    return np.array(best), np.array(least)


@pytest.mark.parametrize("method", ["exhaustive", "ga"])
def test_an_active_limit_gives_the_boundary_optimum_of_a_brute_force_search(method):
    """At x = 0.360 and 0.363 m the 1-DOKR optimum is rail 1 at its upper end, where leg 3's torque is
    largest (|τ3| ≈ 9.2 and 9.7 N·m; its smallest over the rail ≈ 8.9 and 9.35 N·m): a limit of 9.4 N·m on
    leg 3 leaves the first point alone and moves the second's optimum onto the boundary |τ3| = 9.4."""
    traj = {"start": [0.36, 0.144], "end": [0.363, 0.144], "step": 0.003}
    limits = {"torque_max": [100.0, 100.0, 9.4]}
    free = parse_experiment(_doc("exhaustive", {}, legs=((1,),)) | {"trajectory": traj})
    res_free = run_variant(free, free.variants[0])
    exp = parse_experiment(_doc(method, limits, legs=((1,),)) | {"trajectory": traj})
    res = run_variant(exp, exp.variants[0])
    manip = exp.variants[0].manipulator
    best, _ = _lattice(manip, exp.poses(), Constraints(**limits))
    assert np.all(np.isfinite(best)) and np.all(res.feasible)
    tau_free = _own_limits(manip, _rows_of(res_free))["tau"][:, 2]
    tau = _own_limits(manip, _rows_of(res))["tau"][:, 2]
    active = tau_free > 9.4
    assert active.tolist() == [False, True]
    np.testing.assert_allclose(tau[active], 9.4, rtol=1e-4)  # on the boundary
    assert np.all(res.objective[active] > res_free.objective[active] * (1 + 1e-6))  # the limit costs something
    np.testing.assert_allclose(res.objective[~active], res_free.objective[~active], rtol=1e-6)
    np.testing.assert_allclose(res.objective, best, rtol=1e-4)
    assert np.all(res.objective <= best * (1 + 1e-6))


def _rows_of(res) -> list[dict]:
    """A result's CSV rows as the csv module reads them (strings)."""
    header, rows = trajectory_rows(res)
    return [{k: fmt(v) for k, v in zip(header, row, strict=True)} for row in rows]


def test_infeasible_points_are_flagged_with_their_least_violating_rails(tmp_path, capsys):
    limits = {"torque_max": 0.5}  # below what any rail position needs on this stretch
    exp = parse_experiment(_doc("exhaustive", limits, legs=((1,),)))
    study = run_experiment(exp, tmp_path / "out", progress=None, figures=False)
    err = capsys.readouterr().err
    (res,) = study.variants
    assert not res.feasible.any()
    notes = [line for line in err.splitlines() if line.startswith("prrr: note: 1-DOKR")]
    assert len(notes) == 1 and "11 of 11 points are infeasible" in notes[0] and "torque_max" in notes[0]
    rows = _csv(tmp_path / "out" / "trajectory.csv")
    assert [r["feasible"] for r in rows] == ["0"] * 11
    _, least = _lattice(exp.variants[0].manipulator, exp.poses(), Constraints(**limits), n=4001)
    own = _own_limits(exp.variants[0].manipulator, rows)
    reported = np.sum(np.maximum(0.0, own["tau"] / 0.5 - 1.0), axis=-1)
    assert np.all(reported <= least * (1 + 1e-4))
    s = res.summary()
    assert s.infeasible_points == 11 and dict(s.binding_constraints) == {"torque_max": 11}
    assert s.along == "x" and s.infeasible_stretches == ((0.33, 0.36),)


def test_without_constraints_nothing_changes():
    exp = parse_experiment({"name": "x"})
    assert not exp.constraints.any and all(not v.constraints.any for v in exp.variants)
    assert "constraints" not in resolved_settings(exp)
    f0 = fast_rail_objective(exp.variants[1].manipulator, exp.poses(), exp.wrench())
    f1 = fast_rail_objective(exp.variants[1].manipulator, exp.poses(), exp.wrench(), limits=Constraints())
    rho = np.linspace(0.05, 0.1, 7)[None, :, None].repeat(len(exp.poses()), 0)
    idx = np.arange(len(exp.poses()))
    np.testing.assert_array_equal(f0(rho, idx), f1(rho, idx))


def test_variant_constraints_override_the_files_and_round_trip():
    doc = _doc("ga", {"cond_max": 50, "torque_max": [5, 6, 7], "link_clearance_min": 0.01})
    doc["variants"][1]["constraints"] = {"cond_max": None, "rail_force_max": 100, "link_clearance_min": 0}
    exp = parse_experiment(doc)
    a, b = (v.constraints for v in exp.variants)
    assert a == Constraints(cond_max=50.0, torque_max=(5.0, 6.0, 7.0), link_clearance_min=0.01)
    assert b == Constraints(torque_max=(5.0, 6.0, 7.0), rail_force_max=(100.0,) * 3, link_clearance_min=0.0)
    again = parse_experiment(resolved_settings(exp))
    assert again.constraints == exp.constraints and [v.constraints for v in again.variants] == [a, b]


BAD_LIMITS = [
    ({"cond_max": 1.0}, "constraints.cond_max", "> 1.0"),
    ({"cond_max": math.inf}, "constraints.cond_max", "finite"),
    ({"type1_min": 1.0}, "constraints.type1_min", "(0, 1)"),
    ({"type1_min": 0}, "constraints.type1_min", "> 0.0"),
    ({"elbow_min_deg": 90}, "constraints.elbow_min_deg", "(0, 90)"),
    ({"elbow_min_deg": -5}, "constraints.elbow_min_deg", "> 0.0"),
    ({"torque_max": -1}, "constraints.torque_max", "> 0.0"),
    ({"torque_max": [1, 2]}, "constraints.torque_max", "list of three"),
    ({"rail_force_max": [1, 2, float("nan")]}, "constraints.rail_force_max[2]", "finite"),
    ({"rail_force_max": "big"}, "constraints.rail_force_max", "expected a number"),
    ({"torgue_max": 3}, "constraints.torgue_max", "did you mean 'torque_max'"),
    ({"link_clearance_min": -0.01}, "constraints.link_clearance_min", ">= 0.0"),
    ({"link_clearance_min": math.inf}, "constraints.link_clearance_min", "finite"),
    ({"link_clearance_min": float("nan")}, "constraints.link_clearance_min", "finite"),
    ({"link_clearance_min": [0.01]}, "constraints.link_clearance_min", "expected a number"),
]


@pytest.mark.parametrize("limits, path, expect", BAD_LIMITS)
def test_bad_constraints_are_refused_with_the_key_path(limits, path, expect):
    with pytest.raises(ConfigError) as info:
        parse_experiment(_doc("ga", limits), source="c.yaml")
    message = str(info.value)
    assert message.startswith(f"c.yaml: {path}"), message
    assert expect in message and "\n" not in message


@pytest.mark.parametrize("limits, path, expect", BAD_LIMITS)
def test_prrr_run_refuses_bad_constraints_with_exit_2_before_any_work(limits, path, expect, tmp_path, capsys):
    file = tmp_path / "c.yaml"
    file.write_text(yaml.safe_dump(_doc("ga", limits)), encoding="utf-8")
    code = main(["run", str(file), "--out", str(tmp_path / "out"), "--quiet"])
    out, err = capsys.readouterr()
    assert code == EXIT_USER and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"prrr: error: {file}: {path}"), err
    assert expect in lines[0] and not (tmp_path / "out").exists()


def test_a_variants_bad_constraint_names_its_path():
    doc = _doc("ga", {})
    doc["variants"][0]["constraints"] = {"elbow_min": 5}
    with pytest.raises(ConfigError, match=r"^c\.yaml: variants\[0\]\.constraints\.elbow_min: .*'elbow_min_deg'"):
        parse_experiment(doc, source="c.yaml")


def test_figures_shade_the_infeasible_points():
    exp = parse_experiment(_doc("exhaustive", {"torque_max": 0.5}, legs=((1,),)))
    res = run_variant(exp, exp.variants[0], log=lambda message: None)
    fig, ax = plt.subplots()
    _torques(ax, res)
    spans = [p for p in ax.patches if p.get_label() == "infeasible (constraints)"]
    assert len(spans) == 1
    x0, x1 = spans[0].get_x(), spans[0].get_x() + spans[0].get_width()
    assert x0 < 0.33 < 0.36 < x1  # the whole stretch: every point is infeasible
    plt.close(fig)
