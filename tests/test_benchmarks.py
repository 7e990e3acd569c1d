"""The benchmark harness runs end to end on tiny sizes, and what it compares is right.

No timing is asserted (CI machines vary); what is checked: the scalar reference of figure 1 computes
the same objective as the package (else a speed-up would compare different numbers), the peers of
figures 2-3 solve the same problem (their answers re-evaluate to the values they report and reach the
exhaustive optimum), the stall rule is the GA's, and the harness writes a complete report, skipping a
missing peer with a note instead of failing.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks import suite  # noqa: E402
from benchmarks.__main__ import run  # noqa: E402
from benchmarks.peers import PeerSettings, _Stall, available, run_peer  # noqa: E402
from benchmarks.scalar import scalar_objective  # noqa: E402
from prrr.core.geometry import Manipulator  # noqa: E402
from prrr.core.objective import fast_rail_objective, objective_values  # noqa: E402
from prrr.optim.exhaustive import exhaustive_minimize  # noqa: E402
from prrr.optim.ga import GASettings  # noqa: E402

TINY = suite.Config(
    mode="tiny",
    repeats=1,
    slow_repeats=1,
    statics_candidates=2,
    scalar_candidates=20,
    ga_points=(0, 100, 200),
    peer_points={"deap": (100,), "pymoo": (100,), "scipy_de": (100,)},
    escalations=0,
    study_points=11,
    replay_points=2,
    video_stride=100,
    path_resolution=5,
    sweep_designs=2,
    sweep_points=3,
    dask_designs=2,
    paper_points=3,
    constrained_points=5,
    workspace_grid=9,
    workspace_sample=4,
    paper_repeats=1,
)


@pytest.mark.parametrize("legs", [(), (1,), (2, 3), (1, 2, 3)])
@pytest.mark.parametrize("kind", ["revolute", "all"])
def test_scalar_reference_equals_package_objective(legs, kind, rng):
    manip = Manipulator(redundant_legs=legs)
    n = 60
    poses = np.stack([rng.uniform(0.22, 0.30, n), rng.uniform(0.12, 0.17, n), rng.uniform(-0.3, 0.3, n)], axis=-1)
    rho = manip.full_rho(rng.uniform(0.05, 0.10, (n, manip.dokr)))
    wrench = np.array([-46.46, 12.0, 0.8])
    ref = objective_values(manip, poses, rho, wrench, kind)
    got = np.array([scalar_objective(manip, p, r, wrench, kind) for p, r in zip(poses, rho, strict=True)])
    assert np.array_equal(np.isfinite(ref), np.isfinite(got))
    fin = np.isfinite(ref)
    assert fin.sum() > n // 2
    np.testing.assert_allclose(got[fin], ref[fin], rtol=1e-9)


def test_scalar_reference_infeasible_and_zero_load():
    manip = Manipulator(redundant_legs=(1,))
    far = np.array([0.9, 0.9, 0.0])  # no leg reaches
    assert scalar_objective(manip, far, np.array([0.07, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])) == math.inf
    centre = np.array([0.25, 0.144, 0.0])
    assert scalar_objective(manip, centre, np.array([0.07, 0.0, 0.0]), np.zeros(3)) == 0.0


def test_stall_rule_is_the_gas():
    s = PeerSettings(GASettings(tolerance=1e-3), stall_generations=2, generations=10)
    rule = _Stall(s)
    # improvements of 50 %, then 0.05 % (below tolerance: stalled), then none: stop after 2 stalls.
    assert [rule.update(v) for v in (10.0, 5.0, 4.9975, 4.9975)] == [False, False, False, True]
    capped = _Stall(PeerSettings(GASettings(), stall_generations=100, generations=3))
    assert [capped.update(10.0 - g) for g in range(3)] == [False, False, True]


@pytest.mark.parametrize("peer", ["deap", "pymoo", "scipy_de"])
def test_peer_solves_the_same_problem(peer):
    if not available(peer):
        pytest.skip(f"{peer} not installed (bench extra)")
    manip = Manipulator(redundant_legs=(1, 2))
    poses = suite.paper_poses()[[0, 100]]
    f = fast_rail_objective(manip, poses, suite.PAPER_WRENCH)
    lo, hi = manip.rho_lower[:2], manip.rho_upper[:2]
    settings = PeerSettings.like(GASettings())
    if peer == "scipy_de":
        settings = settings.escalated(2)
    res = run_peer(peer, f, lo, hi, np.arange(2), settings)
    assert res.rho.shape == (2, 2) and np.all(res.rho >= lo) and np.all(res.rho <= hi)
    again = np.array([f(res.rho[p][None, None], np.array([p]))[0, 0] for p in range(2)])
    np.testing.assert_allclose(again, res.value, rtol=1e-12)
    best = exhaustive_minimize(f, lo, hi, 2).value
    assert np.all(res.value <= best * (1 + suite.QUALITY_TOL))
    assert res.evaluations > 0 and np.all(res.generations >= 1)
    # Seeded: the same call gives the same answer.
    np.testing.assert_array_equal(run_peer(peer, f, lo, hi, np.arange(2), settings).value, res.value)


def _check_stats(st):
    assert st["repeats"] >= 1
    assert 0 < st["min"] <= st["median"] <= st["max"] < math.inf


def test_harness_tiny_run_writes_a_complete_report(tmp_path, monkeypatch):
    # pymoo "not installed": the harness must skip it with a note, never fail (CI has no bench extra).
    monkeypatch.setattr(suite, "available", lambda name: name != "pymoo" and available(name))
    results = run(quick=True, out=tmp_path, config=TINY, log=lambda msg: None)
    md = (tmp_path / "BENCHMARKS.md").read_text(encoding="utf-8")
    data = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))
    assert data["mode"] == "tiny" and data["figures"].keys() == results["figures"].keys()
    figs = data["figures"]
    assert {"statics", "ga", "study", "static_check", "replay", "video", "path"} <= figs.keys()
    errors = {k: f["error"] for k, f in figs.items() if "error" in f}
    assert not errors
    for name in ("objective.objective_values", "objective.fast_objective_values"):
        _check_stats(figs["statics"]["speedup"][name])
        assert figs["statics"]["agreement_with_scalar"][name]["max_rel_difference"] < 1e-9
    assert "skipped" in figs["ga"]["peers"]["pymoo"] and any("pymoo" in n for n in figs["ga"]["notes"])
    for peer in ("deap", "scipy_de"):
        if available(peer):
            _check_stats(figs["ga"]["speedup"][peer])
            assert figs["ga"]["peers"][peer]["point_indices"] == [100]
    assert set(figs["ga"]["prrr"]["share"]) == {"1-DOKR", "2-DOKR", "3-DOKR"}
    _check_stats(figs["study"]["seconds"])
    assert figs["static_check"]["max_abs_tau_difference"] < 1e-6
    assert figs["replay"]["steps"] > 0
    _check_stats(figs["replay"]["steps_per_second"]["replay"])
    assert "skipped" in figs["video"] or figs["video"]["frames"] == 1
    _check_stats(figs["path"]["seconds"])
    for name in ("sweep_workers", "dask_overhead", "paper_run"):  # the same results on every contender
        assert "skipped" in figs[name] or figs[name]["identical_csv"] is True, name
    ws = figs["workspace"]
    assert ws["identical_on_1_worker"] is True and ws["poses"] == 81 and "target" not in ws
    assert set(ws["runs"]) == {"warm start", "warm start, 1 worker", "per-point GA"}
    assert all(r["cpu_seconds"] > 0 for rs in ws["runs"].values() for r in rs)
    assert "## 7. Workspace map (prrr workspace)" in md
    _check_stats(figs["sweep_workers"]["speedup"])
    _check_stats(figs["dask_overhead"]["seconds"]["dask"])
    assert "skipped" in figs["paper_run"] or figs["paper_run"]["seconds"]["1 worker"]["repeats"] == 1
    stages = figs["paper_stages"]
    _check_stats(stages["command_seconds"])
    _check_stats(stages["command_cpu_seconds"])
    assert stages["points"] == 3 and "target" not in stages and not stages["figures"]
    timed = {
        "variant 3-DOKR path",
        "path sweeps: lattice costs (with the signs of det J_x)",
        "outputs (tables, figures, videos)",
    }
    assert timed | {"path sweeps: DPs and sign passes", "path sweeps: schedules evaluated and refined"} <= set(
        stages["stages"]
    )
    assert all(st["cpu"]["median"] > 0 for name, st in stages["stages"].items() if name in timed)
    con = figs["constrained"]
    _check_stats(con["seconds"])
    assert set(con["quality"]) == {"1-DOKR", "2-DOKR", "3-DOKR"} and con["points"] == 5
    assert all(0 <= q["within"] <= q["feasible"] <= 5 for q in con["quality"].values())
    dyn = figs["dynamic_optim"]
    assert [r["variant"] for r in dyn["runs"]] == ["3-DOKR"]  # outside full mode
    for r in dyn["runs"]:  # never worse than the quasi-static schedules with inertia, as they are or smoothed
        assert r["value"] <= min(*r["quasi_static_as_is"].values(), *r["quasi_static_smoothed"].values())
    assert all(q["found"] <= q["reference"] * 1.005 for q in dyn["quality"])
    _check_stats(dyn["study"]["cpu_seconds"])
    assert dyn["study"]["variant"] == "3-DOKR dynamic" and dyn["study"]["peak_dynamic_torque_norm"] > 0
    assert "## 9. Dynamic rail optimiser" in md
    sections = (
        "## Targets",
        "## 1.",
        "## 2-3.",
        "## 4a.",
        "## 4e.",
        "## 4f.",
        "## 5a.",
        "## 5c.",
        "## 6.",
        "## 9.",
        "Load average",
    )
    for section in (*sections, "CPU:"):
        assert section in md
    assert "pymoo | skipped" in md


def test_command_cpu_counts_the_processes_it_leaves_behind():
    """The paper benchmark's CPU time of a command includes a process that outlives it (as the pool's
    workers may outlive prrr by a moment): a parent that starts a busy child and exits at once."""
    busy = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.4: pass"
    parent = f"import subprocess, sys; subprocess.Popen([sys.executable, '-c', {busy!r}])"
    cmd = [sys.executable, "-m", "benchmarks.bench_paper", "--measure", sys.executable, "-c", parent]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=Path(__file__).resolve().parent.parent)
    measured = json.loads(out.stdout.strip().splitlines()[-1])
    assert measured["cpu"] >= 0.4
