"""A timed study's figures (prrr.io.timed_figures): drawn only where the study is timed, and drawing what
they say: the quasi-static ‖τ‖ and, against MuJoCo's inverse dynamics at the exact states, ‖τ‖ with
inertia; the rails' speeds where they move. Their layout is checked with every figure's
(tests/test_figure_properties.py)."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.lines import Line2D

from prrr.config.experiment import parse_experiment
from prrr.io import figures
from prrr.io.timed_figures import (
    DYNAMIC_TORQUES,
    RAIL_SPEEDS,
    REST_SPEED,
    dynamic_torques_figure,
    rail_speeds_figure,
)
from prrr.study.study import run_study

DOC = {
    "name": "timed-figs",
    # across the 3-RRR's Type II singularity near x = 0.405 m, moving in 0.15 s
    "trajectory": {
        "start": [0.36, 0.144],
        "end": [0.432, 0.144],
        "step": 0.006,
        "timing": {"duration": 0.15, "profile": "minimum_jerk"},
    },
    "variants": [
        {"name": "3-RRR", "redundant_legs": []},
        {"name": "2-DOKR", "redundant_legs": [1, 2]},
        {"name": "2-DOKR path", "redundant_legs": [1, 2], "optimizer": {"method": "path"}},
    ],
    "optimizer": {"ga": {"generations": 20}, "path": {"resolution": 11}},
    "mujoco": {"static_check": False, "replay": False, "dynamics": True},
    "video": {"enabled": False},
}


@pytest.fixture(scope="module")
def timed():
    return run_study(parse_experiment(DOC), mujoco=True)


def _panels(fig):
    """The shown data axes by title's variant name (the text before the colon, or before " (")."""
    return {ax.get_title().replace("\n", " ").split(":")[0].split(" (")[0]: ax for ax in fig.axes if ax.get_lines()}


def test_only_a_timed_study_has_them(timed):
    still = {k: v for k, v in DOC["trajectory"].items() if k != "timing"}
    doc = {k: v for k, v in DOC.items() if k != "mujoco"}
    untimed = run_study(parse_experiment({**doc, "trajectory": still}), mujoco=False)
    assert all(r.timed is None for r in untimed.variants)
    assert DYNAMIC_TORQUES not in figures.figure_names(untimed) and RAIL_SPEEDS not in figures.figure_names(untimed)
    assert dynamic_torques_figure(untimed) is None and rail_speeds_figure(untimed) is None
    names = figures.figure_names(timed)
    assert names.index(DYNAMIC_TORQUES) < names.index(RAIL_SPEEDS) < names.index("mujoco_3-RRR.png")


def test_the_torques_are_the_statics_and_mujocos_with_inertia(timed):
    fig = dynamic_torques_figure(timed)
    panels = _panels(fig)
    assert set(panels) == {"3-RRR", "2-DOKR", "2-DOKR path"}
    for res in timed.variants:
        ax = panels[res.variant.name]
        dashed = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
        solid = [line for line in ax.get_lines() if line.get_linestyle() == "-"]
        assert len(dashed) == len(solid) == 1
        for line in (*dashed, *solid):
            np.testing.assert_array_equal(line.get_xdata(), res.poses[:, 0])
        # the quasi-static norm of the statics, recomputed from the efforts' torques
        np.testing.assert_allclose(dashed[0].get_ydata(), np.sqrt(np.sum(res.efforts.tau**2, axis=1)), rtol=1e-14)
        # with inertia: MuJoCo's inverse dynamics at the exact states, an independent model of the machine
        mj = res.sim.dynamics
        assert mj is not None
        np.testing.assert_allclose(solid[0].get_ydata(), np.linalg.norm(mj.tau, axis=1), rtol=1e-6)
    # inertia matters: somewhere the moving norm differs from the static one
    ax = panels["2-DOKR"]
    assert np.max(np.abs(ax.get_lines()[0].get_ydata() - ax.get_lines()[1].get_ydata())) > 1e-3


def test_the_rail_speeds_are_the_rails_rates_where_they_move(timed):
    fig = rail_speeds_figure(timed)
    panels = _panels(fig)
    assert set(panels) == {"2-DOKR", "2-DOKR path"}  # the 3-RRR has no rail
    for name, ax in panels.items():
        res = timed.variant(name)
        assert res.timed is not None
        lines = [line for line in ax.get_lines() if isinstance(line, Line2D)]
        assert [line.get_label() for line in lines] == ["|ρ̇1| (rail 1)", "|ρ̇2| (rail 2)"]
        for i, line in enumerate(lines):
            speed = np.abs(res.timed.rates.rho_dot[:, i])
            y = np.asarray(line.get_ydata(), dtype=float)
            moving = speed >= REST_SPEED
            np.testing.assert_array_equal(y[moving], speed[moving])
            assert np.isnan(y[~moving]).all()
        # the whole path is in view, where the rails rest too
        assert ax.get_xlim() == pytest.approx((res.poses[:, 0].min(), res.poses[:, 0].max()))
