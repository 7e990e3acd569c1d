"""A timed study's figures (prrr.io.timed_figures): drawn only where the study is timed, and drawing what
they say: the quasi-static ‖τ‖ and, against MuJoCo's inverse dynamics at the exact states, ‖τ‖ with
inertia; the rails' speeds where they move; under ``time_optimal``, each variant's fastest ṡ under its
maximum-velocity curve, whose time and stops are recomputed from what is drawn. Their layout is checked
with every figure's (tests/test_figure_properties.py)."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.lines import Line2D

from prrr.config.experiment import parse_experiment
from prrr.io import figures
from prrr.io.timed_figures import (
    BINDING_MARKS,
    DYNAMIC_TORQUES,
    FASTEST,
    RAIL_SPEEDS,
    REST_SPEED,
    dynamic_torques_figure,
    fastest_figure,
    rail_speeds_figure,
)
from prrr.optim.time_optimal import LIMIT_NAMES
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


#: Across the 3-RRR's Type II singularity, as fast as 20 N·m motors and 150 N, 1 m/s, 20 m/s² rails allow:
#: the 3-RRR cannot hold the load near x = 0.405 m; the per-point GA's rails jump and are smoothed too.
FAST = {
    "name": "fastest-figs",
    "trajectory": {
        "start": [0.36, 0.144],
        "end": [0.432, 0.144],
        "step": 0.005,
        "timing": {"profile": "time_optimal"},
    },
    "constraints": {"torque_max": 20.0, "rail_force_max": 150.0, "rail_speed_max": 1.0, "rail_accel_max": 20.0},
    "variants": DOC["variants"],
    "optimizer": DOC["optimizer"],
    "video": {"enabled": False},
}


@pytest.fixture(scope="module")
def fast():
    return run_study(parse_experiment(FAST), mujoco=False)


def test_only_a_time_optimal_study_has_the_fastest_figure(timed, fast):
    assert all(r.fastest is None for r in timed.variants)  # timed, but along minimum_jerk
    assert FASTEST not in figures.figure_names(timed) and fastest_figure(timed) is None
    names = figures.figure_names(fast)
    assert names.index(FASTEST) < names.index("mujoco_3-RRR.png")
    assert fastest_figure(fast) is not None
    assert set(BINDING_MARKS) == set(LIMIT_NAMES)  # every limit the profile may name has its mark


def _seconds(title: str) -> float:
    """The first time in a panel title, ``2-DOKR: 0.4243 s; …`` [s]."""
    return float(title.replace("\n", " ").split(": ")[1].split(" s")[0])


def test_the_fastest_speeds_are_drawn_under_their_ceiling_with_their_time(fast):
    fig = fastest_figure(fast)
    panels = _panels(fig)
    assert set(panels) == {"3-RRR", "2-DOKR", "2-DOKR path"}
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    for name in ("2-DOKR", "2-DOKR path"):
        ax, res = panels[name], fast.variant(name)
        x = res.poses[:, 0]
        solid = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-"]
        dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
        assert len(solid) == len(dashed) == 1
        sd = np.asarray(solid[0].get_ydata(), dtype=float)
        np.testing.assert_array_equal(solid[0].get_xdata(), x)
        assert sd[0] == sd[-1] == 0.0 and np.all(sd >= 0.0) and np.all(sd[:-1] + sd[1:] > 0.0)  # rest to rest
        assert np.all(sd <= np.asarray(dashed[0].get_ydata()) * (1 + 1e-9))  # under the maximum-velocity curve
        # the title's time is that of the drawn profile: on a straight line ds = |dx|, and with s̈ constant
        # between samples (ṡ² linear in s) each interval takes 2 Δs / (ṡ_i + ṡ_{i+1})
        time = np.sum(2.0 * np.abs(np.diff(x)) / (sd[:-1] + sd[1:]))
        assert _seconds(ax.get_title()) == pytest.approx(time, rel=1e-3)
        # each binding limit marked by its own marker at the samples where it binds, on the profile
        binding = res.fastest.profile.binding
        marked = {ln.get_marker(): ln for ln in ax.get_lines() if ln.get_linestyle() == "None"}
        assert set(marked) == {BINDING_MARKS[str(b)][0] for b in set(binding) if b}
        for limit in {str(b) for b in binding if b}:
            line = marked[BINDING_MARKS[limit][0]]
            np.testing.assert_array_equal(line.get_xdata(), x[binding == limit])
            np.testing.assert_array_equal(line.get_ydata(), sd[binding == limit])
            assert f"binds: {limit}" in legend
    # the per-point GA's schedule smoothed: its own profile, dotted, and its time in the title
    ax, res = panels["2-DOKR"], fast.variant("2-DOKR")
    (dotted,) = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
    sd = np.asarray(dotted.get_ydata(), dtype=float)
    time = np.sum(2.0 * np.abs(np.diff(res.poses[:, 0])) / (sd[:-1] + sd[1:]))
    said = ax.get_title().replace("\n", " ").split("smoothed ")[1]
    assert float(said.split(" s")[0]) == pytest.approx(time, rel=1e-3)
    assert not [ln for ln in panels["2-DOKR path"].get_lines() if ln.get_linestyle() == ":"]


def test_where_the_load_breaks_a_limit_at_rest_there_is_no_traversal(fast):
    fig = fastest_figure(fast)
    ax, res = _panels(fig)["3-RRR"], fast.variant("3-RRR")
    assert "no traversal" in ax.get_title()
    assert not [ln for ln in ax.get_lines() if ln.get_linestyle() == "-" and len(ln.get_xdata())]
    (said,) = [t.get_text().replace("\n", " ") for t in ax.texts]
    assert "no traversal" in said and "torque_max" in said
    # at rest the motors hold the load alone: the quasi-static torques, against the 20 N·m limit
    x = res.poses[:, 0]
    over = ~(np.max(np.abs(res.efforts.tau), axis=1) <= FAST["constraints"]["torque_max"])
    assert over.any() and not over.all()
    bands = [p for p in ax.patches if p.get_label() == "no traversal (a limit breaks even at rest)"]
    assert len(bands) == 1
    lo, hi = bands[0].get_x(), bands[0].get_x() + bands[0].get_width()
    # the band holds the first run of samples over the limit, whole, and no sample of its edges is under it
    run = np.flatnonzero(over)
    run = run[: np.argmax(np.diff(np.append(run, run[-1] + 2)) > 1) + 1]
    assert np.all((x[run] > lo) & (x[run] < hi))
    inside = (x > lo) & (x < hi)
    assert np.array_equal(np.flatnonzero(inside), run)
    assert f"x\N{NO-BREAK SPACE}=\N{NO-BREAK SPACE}{x[run[0]]:.3f}–{x[run[-1]]:.3f} m" in said


def test_the_suptitle_names_the_limits_of_the_variants(fast):
    title = fastest_figure(fast)._suptitle.get_text().replace("\n", " ")
    nb = "\N{NO-BREAK SPACE}"
    for said in ("torque_max 20 N·m", "rail_force_max 150 N", "rail_speed_max 1 m/s", "rail_accel_max 20 m/s²"):
        assert said.replace(" ", nb) in title
