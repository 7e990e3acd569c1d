"""``prrr workspace``: maps of reachability, optimal rails and singularities over a grid of poses.

Independent checks: the study's own optimisation along its path (bit for bit), an exact reach test
written here from the quadratic |w − ρu|² = r² (not the project's reach test), an annulus of known
area, and the CSV read back as text.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from prrr.app.cli import main
from prrr.config.experiment import parse_experiment, resolved_settings
from prrr.config.workspace import WorkspaceSpec
from prrr.core.constraints import violation
from prrr.core.geometry import Manipulator
from prrr.core.kinematics import inverse_kinematics, platform_points
from prrr.core.reach import closest_rails, nearest_reaching
from prrr.core.singularity import dimensionless_jx, indicators
from prrr.core.statics import efforts
from prrr.errors import ConfigError
from prrr.io.maps import MAP_COLUMNS, load_map_summary, write_map_csv, write_maps
from prrr.io.report import workspace_section
from prrr.study.executor import LocalPool
from prrr.study.variant import run_variant
from prrr.study.workspace import areas, map_poses, workspace_maps

ROOT = Path(__file__).resolve().parent.parent
BASE = {"name": "ws", "load": {"direction": [-1, 0]}}


def experiment(**kw):
    return parse_experiment({**BASE, **kw}, "ws.yaml")


# --------------------------------------------------------------------------------------------------
# The study's values on the study's path


def test_ga_map_of_the_path_is_the_study_bit_for_bit():
    exp = experiment(
        optimizer={"method": "ga"}, trajectory={"start": [0.25, 0.144], "end": [0.48, 0.144], "step": 0.01}
    )
    for v in exp.variants:
        study = run_variant(exp, v)
        m = map_poses(v, exp.poses(), exp.wrench(), exp.thresholds, chunk=len(exp.poses()))
        assert m.reachable.all() and m.feasible.all()
        np.testing.assert_array_equal(m.rho, study.rho)
        np.testing.assert_array_equal(m.objective, study.objective)
        np.testing.assert_array_equal(m.tau, study.efforts.tau)
        np.testing.assert_array_equal(m.cond, study.indicators.cond)


def test_exhaustive_grid_through_the_path_gives_the_study_values_there():
    """A grid whose middle row is the path, chunked: per-pose optimisation is the same at the shared poses."""
    traj = {"start": [0.25, 0.144], "end": [0.48, 0.144], "step": 0.023}
    exp = experiment(
        optimizer={"method": "exhaustive"},
        variants=[{"name": "3-RRR", "redundant_legs": []}, {"name": "2-DOKR", "redundant_legs": [1, 2]}],
        trajectory=traj,
        workspace={"x": [0.25, 0.48], "y": [0.121, 0.167], "step": 0.023},
    )
    row = np.isclose(exp.workspace.poses().reshape(-1, 3)[:, 1], 0.144)
    assert row.sum() == len(exp.poses())
    for v in exp.variants:
        m = map_poses(v, exp.workspace.poses(), exp.wrench(), exp.thresholds, chunk=7)
        study = run_variant(exp, v)
        np.testing.assert_allclose(m.poses[row], study.poses, atol=1e-12)
        np.testing.assert_array_equal(m.rho[row], study.rho)
        np.testing.assert_array_equal(m.objective[row], study.objective)


def test_results_do_not_depend_on_the_workers():
    exp = experiment(
        variants=[{"name": "1-DOKR", "redundant_legs": [1]}],
        workspace={"x": [0.1, 0.4], "y": [0.05, 0.3], "step": 0.05},
    )
    v = exp.variants[0]
    poses = exp.workspace.poses()
    one = map_poses(v, poses, exp.wrench(), exp.thresholds, executor=None, chunk=8)
    with LocalPool(2, preload=["prrr.study.workspace"]) as pool:
        two = map_poses(v, poses, exp.wrench(), exp.thresholds, executor=pool, chunk=8)
    for a, b in zip(one[1:-1], two[1:-1], strict=True):
        np.testing.assert_array_equal(a, b)


# --------------------------------------------------------------------------------------------------
# Reachability: an exact test written here


def exact_reach(manip: Manipulator, poses: np.ndarray) -> np.ndarray:
    """Some ρ_i in the box with |l1 − l2| ≤ |C_i − A_i(ρ_i)| ≤ l1 + l2 (and > 0), for every leg, shape (P,).

    The squared distance is the quadratic ρ² − 2ρ(w·u) + |w|² (w = C_i − O_i), so the feasible set of
    ρ is a union of intervals whose ends are the box ends or roots of |w − ρu|² = r² for r the two
    radii; it is non-empty exactly when one of those candidates (or a midpoint between two) is feasible.
    """
    C, _ = platform_points(manip, poses)
    out = np.ones(len(poses), dtype=bool)
    for p in range(len(poses)):
        for i in range(3):
            w = C[p, i] - manip.base_points[i]
            u = manip.rail_directions[i]
            lo, hi = (manip.rho_lower[i], manip.rho_upper[i]) if manip.redundant_mask[i] else (0.0, 0.0)
            r_lo, r_hi = abs(manip.l1[i] - manip.l2[i]), manip.l1[i] + manip.l2[i]
            b, c0 = float(w @ u), float(w @ w)
            cands = [lo, hi]
            for r in (r_lo, r_hi):
                disc = b * b - (c0 - r * r)
                if disc >= 0:
                    cands += [b - math.sqrt(disc), b + math.sqrt(disc)]
            cands = sorted(min(max(c, lo), hi) for c in cands)
            cands += [(a + z) / 2 for a, z in zip(cands, cands[1:], strict=False)]

            def ok(rho, w=w, u=u, r_lo=r_lo, r_hi=r_hi):
                d = math.dist(w, rho * u)
                return r_lo - 1e-12 <= d <= r_hi + 1e-12 and d > 0

            out[p] &= any(ok(c) for c in cands)
    return out


@pytest.mark.parametrize("legs", [[], [1], [2, 3], [1, 2, 3]])
def test_reachable_flags_agree_with_an_exact_reach_test(legs):
    exp = experiment(
        variants=[{"name": "v", "redundant_legs": legs}],
        workspace={"x": [-0.1, 0.6], "y": [-0.1, 0.55], "step": 0.02},
    )
    v = exp.variants[0]
    poses = exp.workspace.poses().reshape(-1, 3)
    m = map_poses(v, poses, exp.wrench(), exp.thresholds)
    expected = exact_reach(v.manipulator, poses)
    # The exact test and the map may differ only on the boundary, to 1e-12 m; there are no such poses here.
    np.testing.assert_array_equal(m.reachable, expected)
    assert 0 < expected.sum() < len(poses)
    if not legs:  # the 3-RRR: the inverse kinematics at ρ = 0
        np.testing.assert_array_equal(m.reachable, inverse_kinematics(v.manipulator, poses, np.zeros(3)).ok)
    # Wherever the map says reachable, the rails it chose reach; wherever feasible, they are in the box.
    chosen = m.feasible
    assert chosen.sum() >= 0.99 * m.reachable.sum()
    legs_at = inverse_kinematics(v.manipulator, poses[chosen], m.rho[chosen])
    assert legs_at.ok.all()
    mask = v.manipulator.redundant_mask
    assert np.all(m.rho[chosen][:, mask] >= v.manipulator.rho_lower[mask])
    assert np.all(m.rho[chosen][:, mask] <= v.manipulator.rho_upper[mask])
    assert np.all(m.rho[chosen][:, ~mask] == 0.0)


# --------------------------------------------------------------------------------------------------
# Areas


def test_area_of_a_3rrr_where_one_reach_annulus_binds():
    """Leg 1 (l1 = 0.2, l2 = 0.1) reaches an annulus 0.1 ≤ |P − c| ≤ 0.3; legs 2 and 3 (1.2 m reach) contain it."""
    exp = experiment(
        manipulator={"proximal": [0.2, 0.6, 0.6], "distal": [0.1, 0.6, 0.6]},
        variants=[{"name": "3-RRR", "redundant_legs": []}],
        trajectory={"start": [0.05, 0.2], "end": [0.1, 0.2], "step": 0.01},
        workspace={"x": [-0.5, 0.5], "y": [-0.5, 0.5], "step": 0.002},
    )
    v = exp.variants[0]
    manip = v.manipulator
    poses = exp.workspace.poses().reshape(-1, 3)
    # centre of leg 1's annulus of P at φ = 0: C1 = P + p1, so P ∈ O1 − p1 + annulus
    c = manip.base_points[0] - manip.platform_points[0]
    r = np.hypot(*(poses[:, :2] - c).T)
    annulus = (r >= 0.1) & (r <= 0.3)
    C, _ = platform_points(manip, poses[annulus])
    assert np.all(np.hypot(*(C[:, 1:] - manip.base_points[1:]).transpose(2, 0, 1)) < 1.2)  # legs 2, 3 never bind
    m = map_poses(v, poses, exp.wrench(), exp.thresholds)
    (a,) = areas(m, exp.workspace, exp.thresholds.cond_max)
    assert a.reachable == pytest.approx(math.pi * (0.3**2 - 0.1**2), rel=5e-3)
    assert a.singularity_free <= a.reachable and a.within_torque is None
    (b,) = areas(m, exp.workspace, exp.thresholds.cond_max, torque_max=1e9)
    assert b.within_torque == b.singularity_free


def test_area_per_orientation_and_spec_grid():
    spec = WorkspaceSpec((0.0, 0.5), (0.0, 0.5), 0.005, (0.0, 0.1))
    assert spec.shape == (2, 101, 101)
    assert spec.axis("x")[-1] == 0.5 and spec.axis("x")[30] == 0.15
    assert spec.cell_area == pytest.approx(2.5e-5)


# --------------------------------------------------------------------------------------------------
# The CSV


def test_unreachable_rows_have_empty_cells_never_zeros(tmp_path):
    exp = experiment(workspace={"x": [-0.2, 0.7], "y": [-0.2, 0.6], "step": 0.1})
    maps = workspace_maps(exp)
    write_map_csv(tmp_path / "workspace.csv", maps)
    with open(tmp_path / "workspace.csv", encoding="utf-8", newline="") as fh:
        reader = csv.reader(fh)
        assert tuple(next(reader)) == MAP_COLUMNS
        rows = list(reader)
    assert len(rows) == 4 * math.prod(exp.workspace.shape)
    seen = {"0": 0, "1": 0}
    col = {c: i for i, c in enumerate(MAP_COLUMNS)}
    for row in rows:
        seen[row[col["reachable"]]] += 1
        if row[col["reachable"]] == "0":
            assert all(cell == "" for cell in row[col["rho1"] :]), row
        elif row[col["feasible"]] == "1":
            v = next(v for v in exp.variants if v.name == row[0])
            for name in ("rho1", "rho2", "rho3", "tau1", "tau2", "tau3", "objective", "cond_jx"):
                assert row[col[name]] != ""
            for i in range(3):
                assert (row[col[f"f{i + 1}"]] != "") == bool(v.manipulator.redundant_mask[i])
    assert seen["0"] > 0 and seen["1"] > 0


# --------------------------------------------------------------------------------------------------
# The file and the command


@pytest.mark.parametrize(
    "change, where",
    [
        ({"load": {}}, "ws.yaml: load.direction: 'against_motion' has no meaning"),
        ({"workspace": {"x": [0.5, 0.0], "y": [0, 1], "step": 0.1}}, "ws.yaml: workspace.x: expected [min, max]"),
        ({"workspace": {"x": [0, 1], "y": [0, 1], "step": 2}}, "ws.yaml: workspace.step: expected a step no longer"),
        ({"workspace": {"x": [0, 1], "y": [0, 1], "step": 0}}, "ws.yaml: workspace.step: expected a number > 0"),
        ({"workspace": {"x": [0, 1], "y": [0, 1]}}, "ws.yaml: workspace.step: missing required key"),
        ({"workspace": {"x": [0, 1], "y": [0, 1], "step": 0.1, "phi_deg": []}}, "ws.yaml: workspace.phi_deg: expected"),
        ({"workspace": {"x": [0, 1], "y": [0, 1], "step": 0.1, "z": 1}}, "ws.yaml: workspace.z: unknown key"),
        ({"workspace": {"x": [0, 1], "y": [0, 1], "step": 0.0001}}, "ws.yaml: workspace.step: the grid has"),
        (
            {"workspace": {"x": [0, 1], "y": [0, 1], "step": 0.1}, "optimizer": {"method": "path"}},
            "ws.yaml: optimizer.method: variant '1-DOKR': 'path' optimises along an ordered trajectory",
        ),
        (
            {
                "workspace": {"x": [0, 1], "y": [0, 1], "step": 0.1},
                "variants": [{"name": "a", "redundant_legs": [1], "optimizer": {"method": "path"}}],
            },
            "ws.yaml: variants[0].optimizer.method: variant 'a'",
        ),
    ],
)
def test_bad_workspace_files_are_refused_at_their_key_path(change, where):
    data = {**BASE, "workspace": {"x": [0, 0.5], "y": [0, 0.5], "step": 0.1}, **change}
    with pytest.raises(ConfigError) as err:
        parse_experiment(data, "ws.yaml")
    assert str(err.value).startswith(where), str(err.value)


def test_prrr_workspace_writes_its_folder_and_refuses_a_file_without_the_section(tmp_path, capsys):
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump({**BASE, "workspace": {"x": [0.0, 0.5], "y": [0.0, 0.45], "step": 0.15}}))
    out = tmp_path / "out"
    assert main(["workspace", str(path), "--out", str(out), "--quiet", "--workers", "1"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "summary.json", "workspace.csv", "workspace.md",
        "workspace_rails.png", "workspace_regions.png", "workspace_torque.png",
    ]  # fmt: skip
    md = (out / "workspace.md").read_text()
    assert "| 3-RRR |" in md and "| 3-DOKR |" in md
    # the same folder again is replaced; a folder with foreign files is not
    assert main(["workspace", str(path), "--out", str(out), "--quiet", "--workers", "1", "--no-figures"]) == 2
    assert "figures" in capsys.readouterr().err
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    assert main(["workspace", str(path), "--out", str(tmp_path / "other"), "--quiet"]) == 2
    plain = tmp_path / "plain.yaml"
    plain.write_text(yaml.safe_dump({"name": "plain"}))
    capsys.readouterr()
    assert main(["workspace", str(plain), "--out", str(tmp_path / "o2"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "plain.yaml: workspace: missing" in err
    assert not (tmp_path / "o2").exists()


def test_areas_report_section_and_path_margins_from_the_csv(tmp_path):
    """The summary's areas and path figures, and the report section, recomputed from workspace.csv by brute force."""
    traj = {"start": [0.25, 0.144], "end": [0.48, 0.144], "step": 0.023}
    exp = experiment(trajectory=traj, workspace={"x": [0.0, 0.5], "y": [0.0, 0.45], "step": 0.025})
    maps = workspace_maps(exp)
    write_maps(maps, tmp_path, figures=False)
    summary = load_map_summary(tmp_path)
    with open(tmp_path / "workspace.csv", encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    cond_max, cell = exp.thresholds.cond_max, 0.025**2
    section = "\n".join(workspace_section(summary))
    base_free = None
    for v in exp.variants:
        mine = [r for r in rows if r["variant"] == v.name]
        reach = sum(r["reachable"] == "1" for r in mine)
        free = [r for r in mine if r["feasible"] == "1" and float(r["cond_jx"]) <= cond_max]
        (a,) = summary["variants"][v.name]["areas"]
        assert a["reachable"] == pytest.approx(reach * cell, rel=1e-12)
        assert a["singularity_free"] == pytest.approx(len(free) * cell, rel=1e-12)
        on_border = [
            r for r in mine if r["reachable"] == "1" and (r["x"] in ("0.0", "0.5") or r["y"] in ("0.0", "0.45"))
        ]
        assert summary["variants"][v.name]["reachable_on_border"] == len(on_border) > 0
        base_free = base_free or len(free)
        assert f"| {v.name} | {reach * cell:.4f} | {len(free) * cell:.4f} |" in section
        assert f"{len(free) / base_free:.3f} |" in section
        # the path: nearest grid pose by brute force, margin to the nearest pose that is not singularity-free
        free_xy = {(float(r["x"]), float(r["y"])) for r in free}
        reach_xy = {(float(r["x"]), float(r["y"])) for r in mine if r["reachable"] == "1"}
        grid = [(float(r["x"]), float(r["y"])) for r in mine]
        near = [min(grid, key=lambda g, p=p: math.dist(g, p[:2])) for p in exp.poses()]
        path = summary["path"][v.name]
        assert path["reachable_nearest"] == sum(g in reach_xy for g in near)
        assert path["singularity_free_nearest"] == sum(g in free_xy for g in near)
        others = [g for g in grid if g not in free_xy]
        assert path["margin"] == pytest.approx(min(math.dist(g, p[:2]) for g in others for p in exp.poses()))
    assert "**confirm**" in section or "**do not confirm**" in section
    assert "so the areas are those within the grid" in section


def test_a_general_machine_maps_with_exact_reach_and_rails_in_its_box():
    """The shipped general machine (base not equilateral, rails off its sides, negative limits)."""
    data = yaml.safe_load((ROOT / "experiments" / "general_machine.yaml").read_text())
    data.update(load={"force": 46.46, "direction": [0.6, -0.8]}, optimizer={"method": "ga"})
    data.update(workspace={"x": [-0.3, 0.8], "y": [-0.3, 0.8], "step": 0.05, "phi_deg": [0, 20]})
    data.pop("mujoco", None), data.pop("video", None)
    exp = parse_experiment(data, "general.yaml")
    maps = workspace_maps(exp)
    poses = exp.workspace.poses().reshape(-1, 3)
    for v, m in zip(exp.variants, maps.maps, strict=True):
        np.testing.assert_array_equal(m.reachable, exact_reach(v.manipulator, poses))
        ok, mask = m.feasible, v.manipulator.redundant_mask
        assert ok.sum() >= 0.98 * m.reachable.sum() > 0
        assert inverse_kinematics(v.manipulator, poses[ok], m.rho[ok]).ok.all()
        assert np.all(
            (m.rho[ok][:, mask] >= v.manipulator.rho_lower[mask])
            & (m.rho[ok][:, mask] <= v.manipulator.rho_upper[mask])
        )


# --------------------------------------------------------------------------------------------------
# Constraints: what the map calls feasible is what a study calls feasible

LIMITS = {"elbow_min_deg": 5.0, "cond_max": 50.0, "rail_force_max": 300.0, "torque_max": [8.0, 8.0, 6.0]}


def kept_by_brute_force(manip: Manipulator, poses: np.ndarray, rho: np.ndarray, wrench, limits: dict) -> np.ndarray:
    """Every limit of ``limits`` at the rails, from the analytic core written out here: the elbow angle from
    the joint positions, cond J_x by SVD of the dimensionless Jacobian, |τ| and |f| of the efforts."""
    legs = inverse_kinematics(manip, poses, rho)
    eff = efforts(manip, legs, wrench)
    e, n = legs.B - legs.A, legs.C - legs.B
    cos = np.sum(e * n, axis=-1) / (np.linalg.norm(e, axis=-1) * np.linalg.norm(n, axis=-1))
    psi = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    s = np.linalg.svd(np.nan_to_num(dimensionless_jx(manip, legs)), compute_uv=False)
    ok = legs.ok & np.all(np.isfinite(eff.tau), axis=-1)
    ok &= np.all((psi >= limits["elbow_min_deg"] - 1e-9) & (psi <= 180.0 - limits["elbow_min_deg"] + 1e-9), axis=-1)
    with np.errstate(divide="ignore"):  # an exactly singular J_x: cond = inf, out of the limit
        ok &= s[..., 0] / s[..., -1] <= limits["cond_max"] * (1 + 1e-9)
    ok &= np.all(np.abs(eff.tau) <= np.array(limits["torque_max"]) * (1 + 1e-9), axis=-1)
    rails = manip.redundant_mask
    ok &= np.all(np.where(rails, np.abs(eff.force) <= limits["rail_force_max"] * (1 + 1e-9), True), axis=-1)
    return ok


def read_csv(path: Path) -> list[dict]:
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("warm", [True, False])
def test_every_feasible_row_keeps_every_constraint_and_infeasible_rows_least_violate(tmp_path, warm):
    """Recomputed from workspace.csv's rails by the analytic core; with warm starts, an infeasible row's rails
    violate no more (to 0.1 %) than the least-violating rails of a lattice over the box (a brute force)."""
    exp = experiment(
        constraints=LIMITS,
        variants=[
            {"name": "3-RRR", "redundant_legs": []},
            {"name": "2-DOKR", "redundant_legs": [1, 2]},
            {"name": "3-DOKR", "redundant_legs": [1, 2, 3]},
        ],
        workspace={"x": [0.0, 0.5], "y": [0.0, 0.45], "step": 0.05, "warm_start": warm},
    )
    maps = workspace_maps(exp)
    write_maps(maps, tmp_path, figures=False)
    rows = read_csv(tmp_path / "workspace.csv")
    summary = load_map_summary(tmp_path)
    wrench = exp.wrench()
    seen = {"feasible": 0, "infeasible": 0}
    for v in exp.variants:
        mine = [r for r in rows if r["variant"] == v.name]
        manip = v.manipulator
        poses = np.array([[float(r["x"]), float(r["y"]), float(r["phi"])] for r in mine])
        found = np.array([r["rho1"] != "" for r in mine])
        feasible = np.array([r["feasible"] == "1" for r in mine])
        rho = np.array([[float(r[f"rho{i}"]) if r[f"rho{i}"] else 0.0 for i in (1, 2, 3)] for r in mine])
        kept = kept_by_brute_force(manip, poses, rho, wrench, LIMITS)
        np.testing.assert_array_equal(feasible, found & kept)
        per_leg = {k: [x] * 3 if k == "rail_force_max" else x for k, x in LIMITS.items()}
        assert summary["variants"][v.name]["constraints"] == per_leg
        assert summary["variants"][v.name]["infeasible_poses"] == int((found & ~feasible).sum())
        seen["feasible"] += int(feasible.sum())
        # the least-violating rails at the infeasible rows, against a lattice of 9 points per rail (the
        # warm-started map polishes them; without warm starts they are the per-point GA's, as in a study)
        bad = np.flatnonzero(found & ~feasible)
        seen["infeasible"] += bad.size
        bad = bad if warm else bad[:0]
        k = manip.redundant_index
        axes = [np.linspace(manip.rho_lower[i], manip.rho_upper[i], 9) for i in k]
        lattice = (
            np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(k)) if len(k) else np.zeros((1, 0))
        )
        for g in bad:
            full = manip.full_rho(np.vstack([rho[g, k], lattice]))
            legs = inverse_kinematics(manip, poses[g], full)
            eff = efforts(manip, legs, wrench)
            total = violation(manip, legs, eff, indicators(manip, legs, exp.thresholds), v.constraints).total
            assert total[1:].min() > 0.0  # no lattice rails are feasible either
            assert total[0] <= total[1:].min() * (1 + 1e-3), (v.name, poses[g])
    assert seen["feasible"] > 0 and seen["infeasible"] > 0


def test_with_constraints_a_map_of_the_study_path_is_the_study_bit_for_bit():
    exp = experiment(
        optimizer={"method": "ga"},
        constraints={"elbow_min_deg": 5, "cond_max": 50, "rail_force_max": 300},
        trajectory={"start": [0.25, 0.144], "end": [0.48, 0.144], "step": 0.01},
    )
    for v in exp.variants:
        study = run_variant(exp, v)
        m = map_poses(v, exp.poses(), exp.wrench(), exp.thresholds, chunk=len(exp.poses()))
        np.testing.assert_array_equal(m.rho, study.rho)
        np.testing.assert_array_equal(m.objective, study.objective)
        feasible = np.ones(len(m.poses), bool) if study.feasible is None else study.feasible
        np.testing.assert_array_equal(m.feasible, feasible)
        if study.violations is not None:
            np.testing.assert_array_equal(m.violation, study.violations.total)


def test_the_torque_area_is_a_direct_count_and_workspace_md_shows_it(tmp_path):
    limit = [6.0, 7.0, 5.0]
    exp = experiment(
        constraints={"torque_max": limit},
        variants=[{"name": "3-RRR", "redundant_legs": []}, {"name": "3-DOKR", "redundant_legs": [1, 2, 3]}],
        workspace={"x": [0.0, 0.5], "y": [0.0, 0.45], "step": 0.025},
    )
    maps = workspace_maps(exp)
    write_maps(maps, tmp_path, figures=False)
    rows = read_csv(tmp_path / "workspace.csv")
    summary = load_map_summary(tmp_path)
    md = (tmp_path / "workspace.md").read_text()
    assert "within torque_max [m²]" in md and "3-DOKR: 6, 7, 5" in md
    cond_max = exp.thresholds.cond_max
    for v in exp.variants:
        count = sum(
            r["variant"] == v.name
            and r["feasible"] == "1"
            and float(r["cond_jx"]) <= cond_max
            and all(abs(float(r[f"tau{i + 1}"])) <= limit[i] for i in range(3))
            for r in rows
        )
        (a,) = summary["variants"][v.name]["areas"]
        assert a["within_torque"] == pytest.approx(count * 0.025**2, rel=1e-12) and count > 0
        assert f"| {v.name} | {a['reachable']:.5f} | {a['singularity_free']:.5f} | {count * 0.025**2:.5f} |" in md


# --------------------------------------------------------------------------------------------------
# The warm-started search (the default of prrr workspace)


def test_warm_started_map_of_a_grid_through_the_path_is_within_the_quality_tolerance_of_the_study():
    """On the path's row of a grid, the warm-started GA map is within 0.1 % of the study's per-point GA, or
    better (its polish finds lower values than the GA's 16-bit strings): the tolerance the docs state."""
    traj = {"start": [0.25, 0.144], "end": [0.48, 0.144], "step": 0.01}
    exp = experiment(
        trajectory=traj,
        workspace={"x": [0.15, 0.55], "y": [0.084, 0.204], "step": 0.01},
    )
    row = (
        np.isclose(exp.workspace.poses().reshape(-1, 3)[:, 1], 0.144)
        & (exp.workspace.poses().reshape(-1, 3)[:, 0] >= 0.25 - 1e-9)
        & (exp.workspace.poses().reshape(-1, 3)[:, 0] <= 0.48 + 1e-9)
    )
    assert row.sum() == len(exp.poses())
    for v, m in zip(exp.variants, workspace_maps(exp).maps, strict=True):
        study = run_variant(exp, v)
        np.testing.assert_allclose(m.poses[row], study.poses, atol=1e-12)
        assert np.all(m.objective[row] <= study.objective * (1 + 1e-3)), v.name


def test_warm_started_map_is_near_the_exhaustive_optimum():
    """≥ 99 % of sampled reachable poses within 0.1 % of the exhaustive reference (here all of them)."""
    exp = experiment(
        variants=[{"name": "3-DOKR", "redundant_legs": [1, 2, 3]}],
        workspace={"x": [0, 0.5], "y": [0, 0.5], "step": 0.02},
    )
    v = exp.variants[0]
    m = workspace_maps(exp).maps[0]
    picked = np.random.default_rng(3).choice(np.flatnonzero(m.reachable), size=40, replace=False)
    ref_exp = experiment(variants=[{"name": "3-DOKR", "redundant_legs": [1, 2, 3]}], optimizer={"method": "exhaustive"})
    ref = map_poses(ref_exp.variants[0], m.poses[picked], exp.wrench(), exp.thresholds)
    assert np.all(np.isfinite(ref.objective))
    rel = (m.objective[picked] - ref.objective) / ref.objective
    assert np.mean(rel <= 1e-3) >= 0.99 and np.all(rel <= 1e-3), np.sort(rel)[-3:]
    assert v.manipulator.dokr == 3


def test_warm_started_map_does_not_depend_on_the_workers_or_the_chunks_run_here():
    exp = experiment(
        variants=[{"name": "2-DOKR", "redundant_legs": [1, 2]}],
        workspace={"x": [0.0, 0.5], "y": [0.0, 0.45], "step": 0.025, "phi_deg": [0, 10]},
    )
    v, grid = exp.variants[0], exp.workspace.poses()
    one = map_poses(v, grid, exp.wrench(), exp.thresholds, executor=None, chunk=40, warm_start=True)
    with LocalPool(2, preload=["prrr.study.workspace"]) as pool:
        two = map_poses(v, grid, exp.wrench(), exp.thresholds, executor=pool, chunk=40, warm_start=True)
    for a, b in zip(one[1:-1], two[1:-1], strict=True):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ConfigError, match="needs a grid of poses"):
        map_poses(v, grid.reshape(-1, 3), exp.wrench(), warm_start=True)


def test_warm_start_is_a_workspace_key_and_false_maps_every_pose_on_its_own():
    ws = {"x": [0.1, 0.4], "y": [0.05, 0.3], "step": 0.05}
    on = experiment(variants=[{"name": "1-DOKR", "redundant_legs": [1]}], workspace=ws)
    off = experiment(variants=[{"name": "1-DOKR", "redundant_legs": [1]}], workspace={**ws, "warm_start": False})
    assert on.workspace.warm_start and not off.workspace.warm_start
    assert resolved_settings(off)["workspace"]["warm_start"] is False
    cold = workspace_maps(off).maps[0]
    direct = map_poses(off.variants[0], off.workspace.poses().reshape(-1, 3), off.wrench(), off.thresholds)
    np.testing.assert_array_equal(cold.rho, direct.rho)
    with pytest.raises(ConfigError, match=r"ws.yaml: workspace.warm_start: expected true or false"):
        experiment(workspace={**ws, "warm_start": "yes"})


def test_nearest_reaching_rails_agree_with_the_exact_reach_test_and_a_brute_force_search():
    exp = experiment(variants=[{"name": "v", "redundant_legs": [1, 3]}])
    manip = exp.variants[0].manipulator
    rng = np.random.default_rng(7)
    poses = np.column_stack([rng.uniform(-0.2, 0.7, 400), rng.uniform(-0.3, 0.6, 400), rng.uniform(-0.5, 0.5, 400)])
    rho = np.where(manip.redundant_mask, rng.uniform(-0.05, 0.2, (400, 3)), 0.0)
    near = nearest_reaching(manip, poses, rho)
    ok = np.all(np.isfinite(near), axis=-1)
    np.testing.assert_array_equal(ok, exact_reach(manip, poses))
    assert 0 < ok.sum() < len(poses)
    assert inverse_kinematics(manip, poses[ok], near[ok]).ok.all()
    lo, hi = manip.rho_lower, manip.rho_upper
    for p in np.flatnonzero(ok)[:60]:
        for i in np.flatnonzero(manip.redundant_mask):
            grid = np.linspace(lo[i], hi[i], 4001)
            full = np.tile(near[p], (grid.size, 1))
            full[:, i] = grid
            reach = inverse_kinematics(manip, poses[p], full).reachable[:, i]
            # no rail of the grid that reaches is nearer than the answer (to the grid's spacing)
            assert abs(near[p, i] - rho[p, i]) <= np.abs(grid[reach] - rho[p, i]).min() + (hi[i] - lo[i]) / 4000
            if reach[np.argmin(np.abs(grid - rho[p, i]))] and lo[i] <= rho[p, i] <= hi[i]:
                assert near[p, i] == rho[p, i]
    np.testing.assert_array_equal(near[ok][:, 1], 0.0)
    # closest_rails: no rail position of a fine grid brings A_i nearer to C_i
    best = closest_rails(manip, poses[:50])
    C, _ = platform_points(manip, poses[:50])
    for i in range(3):
        grid = np.linspace(best[:, i].min() - 0.5, best[:, i].max() + 0.5, 20001)
        A = manip.base_points[i] + grid[:, None] * manip.rail_directions[i]
        d = np.hypot(*(C[:, None, i, :] - A[None]).transpose(2, 0, 1))
        at = np.hypot(*(C[:, i] - (manip.base_points[i] + best[:, i, None] * manip.rail_directions[i])).T)
        assert np.all(at <= d.min(axis=1) + 1e-12)


def test_the_memory_check_counts_one_chunk_per_worker(monkeypatch, tmp_path):
    from prrr.config import memory as module
    from prrr.core.objective import EVALUATION_BYTES
    from prrr.optim import OPTIMISERS

    exp = experiment(
        variants=[{"name": "3-DOKR", "redundant_legs": [1, 2, 3]}],
        workspace={"x": [0.0, 0.5], "y": [0.0, 0.45], "step": 0.01},
    )
    spec = exp.variants[0].optimizer
    need = OPTIMISERS["ga"].memory(spec.of("ga"), 3, 512, EVALUATION_BYTES).bytes
    monkeypatch.setattr(module, "memory_limit", lambda: 3 * need)
    module.check_map_memory(exp, 3)
    with LocalPool(4) as pool, pytest.raises(ConfigError) as err:
        workspace_maps(exp, pool)  # refused before any task starts a worker
    assert str(err.value).startswith("ws.yaml: optimizer.ga.population: the ga optimiser of variant '3-DOKR'")
    assert "4 at once (one per worker)" in str(err.value) and "or fewer workers" in str(err.value)
