"""The MuJoCo glue of the study: failures are reported per variant, and the summaries say what they measured."""

from __future__ import annotations

import numpy as np
import pytest

import prrr.sim.checks as simulate
from prrr.description.experiment import parse_experiment
from prrr.errors import SimulationError
from prrr.outputs.tables import write_csv
from prrr.pipeline import run_study

SHORT = {"start": [0.30, 0.144], "end": [0.303, 0.144], "step": 0.001}


def _exp(**mujoco):
    return parse_experiment(
        {
            "name": "t",
            "trajectory": SHORT,
            "variants": [{"name": "3-RRR"}, {"name": "1-DOKR", "redundant_legs": [1]}],
            "mujoco": {"static_check": True, "replay": False, **mujoco},
        }
    )


def test_static_check_agrees_and_is_summarised():
    study = run_study(_exp())
    for res in study.variants:
        st = res.sim["static"]
        err = np.max(np.abs(st["tau"] - res.efforts.tau) / np.maximum(1.0, np.abs(res.efforts.tau)))
        assert st["summary"]["max_error"] == pytest.approx(err, rel=1e-12, abs=1e-18)
        assert st["summary"]["within_tolerance"] and err <= 1e-6


def test_a_failing_model_is_reported_for_that_variant_only(monkeypatch, capsys, tmp_path):
    real = simulate._CHECKS["static"]

    def broken(exp, res, progress=None):
        if res.variant.name == "1-DOKR":
            raise SimulationError("model does not compile: fake failure")
        return real(exp, res, progress)

    monkeypatch.setitem(simulate._CHECKS, "static", broken)
    study = run_study(_exp())
    err = capsys.readouterr().err
    assert "1-DOKR: MuJoCo static failed: model does not compile: fake failure" in err
    ok, bad = study.variants
    assert "tau" in ok.sim["static"] and bad.sim["static"] == {
        "summary": {"error": "model does not compile: fake failure"}
    }
    write_csv(tmp_path / "t.csv", study.variants)
    lines = (tmp_path / "t.csv").read_text().splitlines()
    header = lines[0].split(",")
    col = header.index("tau1_mj")
    rows = [line.split(",") for line in lines[1:]]
    assert all(r[col] != "" for r in rows if r[0] == "3-RRR")
    assert all(r[col] == "" for r in rows if r[0] == "1-DOKR")


def test_replay_summary_compares_with_the_reached_configuration():
    study = run_study(_exp(static_check=False, replay=True))
    for res in study.variants:
        rp = res.sim["replay"]
        s = rp["summary"]
        assert s["stable"] and s["points_compared"] == len(res.poses)
        # Regular stretch of the line: the reached pose is the planned one to servo compliance, and the
        # simulated efforts equal the analytic ones of the reached configuration within 2 %.
        assert s["off_line_points"] == 0 and s["max_rel_error"] <= 0.02
        np.testing.assert_allclose(rp["pose"], res.poses, atol=1e-3)
        np.testing.assert_allclose(rp["tau"], res.efforts.tau, rtol=0.02, atol=0.02 * np.abs(res.efforts.tau).max())
