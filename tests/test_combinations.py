"""Every optimiser method with every redundancy set, alone and together, runs through to the figures.

A short line, MuJoCo off, small optimiser settings: what is checked is that each combination is a
valid experiment that runs, writes its figures and tables, and reports what it ran (the numbers
themselves are checked elsewhere).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from prrr.app.run import run_experiment
from prrr.config.experiment import parse_experiment

METHODS = ("ga", "exhaustive", "path")
#: The redundancy sets: none, one leg, two, three.
SETS = ((), (2,), (1, 3), (1, 2, 3))
SMALL = {
    "ga": {"population": 6, "generations": 3, "elite": 1},
    "exhaustive": {"resolution": 4, "refine_rounds": 1, "starts": 1},
    "path": {"resolution": 4, "max_rail_step": 0.01},
}


def _variant(method: str, legs: tuple[int, ...]) -> dict:
    return {
        "name": f"{method} {''.join(map(str, legs)) or 'none'}",
        "redundant_legs": list(legs),
        "optimizer": {"method": method},
    }


#: Each method with each redundancy set alone (the 3-RRR runs no optimiser: once).
ALONE = [[_variant("ga", ())]] + [[_variant(m, legs)] for m in METHODS for legs in SETS if legs]
#: Together: every set under ``path`` alone (no per-point optimum to compare with, the case that once
#: crashed the workspace figure), and every method with every set in one study. (Per-point methods with
#: every set together are the shipped studies' shape, which test_report runs with figures.)
TOGETHER = [[_variant("path", legs) for legs in SETS], [_variant(m, legs) for m in METHODS for legs in SETS]]


def _name(variants: list[dict]) -> str:
    return variants[0]["name"] if len(variants) == 1 else f"{len(variants)} variants, from {variants[0]['name']}"


@pytest.mark.parametrize("variants", ALONE + TOGETHER, ids=_name)
def test_combination_runs_with_figures(variants, tmp_path):
    doc = {
        "name": "combo",
        "trajectory": {"start": [0.30, 0.144], "end": [0.302, 0.144], "step": 0.001},
        "variants": variants,
        "optimizer": SMALL,
        "mujoco": {"static_check": False, "replay": False},
        "video": {"enabled": False},
    }
    out = tmp_path / "out"
    study = run_experiment(parse_experiment(doc), out, progress=None, mujoco=False, video=False, figures=True)
    assert [r.variant.name for r in study.variants] == [v["name"] for v in variants]
    for res, v in zip(study.variants, variants, strict=True):
        assert res.variant.manipulator.redundant_legs == tuple(v["redundant_legs"])
        assert res.variant.optimizer.method == v["optimizer"]["method"]
        assert res.rho.shape == (3, 3) and np.all(np.isfinite(res.objective))
        # Rails without an actuator stay at 0; the others inside their limits.
        free = ~res.variant.manipulator.redundant_mask
        assert np.all(res.rho[:, free] == 0.0)
        k = res.variant.manipulator.redundant_index
        assert np.all((res.rho[:, k] >= 0.05) & (res.rho[:, k] <= 0.10))
    summary = json.loads((out / "summary.json").read_text())
    assert [v["name"] for v in summary["variants"]] == [v["name"] for v in variants]
    figures = sorted(p.name for p in out.glob("*.png"))
    assert "fig2_workspace.png" in figures and "fig7_torque_norm_comparison.png" in figures
    redundant = [v for v in variants if v["redundant_legs"]]
    assert ("fig4_rail_positions.png" in figures) == bool(redundant)
    assert ("fig9_path_tradeoff.png" in figures) == any(v["optimizer"]["method"] == "path" for v in redundant)


TIMED_METHODS = (*METHODS, "dynamic")
#: Each timing's shape: every profile, and waypoints with their own times.
TIMINGS = (
    {"duration": 0.2, "profile": "constant"},
    {"speed": 0.1, "profile": "trapezoidal", "accel": 2.0},
    {"duration": 0.15, "profile": "minimum_jerk"},
)
TIMED_SMALL = {
    **SMALL,
    "dynamic": {"coefficients": 6, "iterations": 5, "screen": 2, "restarts": 1, "start_resolution": 3},
}


#: Every method under the first timing (with figures), and every timing under the dynamic method.
TIMED_CASES = [(m, TIMINGS[0]) for m in TIMED_METHODS] + [("dynamic", t) for t in TIMINGS[1:]]


@pytest.mark.parametrize(("method", "timing"), TIMED_CASES, ids=lambda v: v if isinstance(v, str) else v["profile"])
def test_timed_combination_runs_with_the_judge(method, timing, tmp_path):
    """Every method with every redundancy set in one timed study, under rate and effort limits, with
    MuJoCo's judge: it runs, writes its timed columns, and every variant is judged moving."""
    variants = [_variant(method, legs) for legs in SETS]
    doc = {
        "name": "timed-combo",
        "trajectory": {"start": [0.30, 0.144], "end": [0.31, 0.144], "step": 0.001, "timing": timing},
        "variants": variants,
        "optimizer": TIMED_SMALL,
        "constraints": {"rail_speed_max": 0.5, "torque_max": 50.0},
        "mujoco": {"static_check": False, "replay": False, "dynamics": True},
        "video": {"enabled": False},
    }
    out = tmp_path / "out"
    figures = timing is TIMINGS[0]
    study = run_experiment(parse_experiment(doc), out, progress=None, mujoco=True, video=False, figures=figures)
    for res in study.variants:
        assert res.timed is not None and res.sim.dynamics is not None
        assert res.timed.own_rates == (method == "dynamic" and bool(res.variant.manipulator.dokr))
        assert res.sim.dynamics.timed.within_tolerance, res.variant.name
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert {"t", "tau1_dyn", "rho1_d", "tau1_dyn_mj", "track_fwd"} <= set(header)
    summary = json.loads((out / "summary.json").read_text())
    assert all("peak_dynamic_torque_norm" in v and "mujoco_dynamics" in v for v in summary["variants"])
