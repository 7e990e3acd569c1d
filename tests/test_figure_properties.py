"""Every figure the project writes, rendered once and checked for what a reader needs (tests/figure_checks.py).

The figures are those the public writers save: a workspace map's (``write_map_figures``), a sweep's
(``write_sweep_figures``) and a study's with its MuJoCo checks (``write_figures``; a timed study's own
figures too, the fastest traversal's among them), each caught at its ``savefig`` and drawn there at the
saving resolution instead of being encoded. The data are small but hold what makes a figure hard to
draw: four map panels side by side, a variant whose sweep value is constant, sweep values that span
decades, Pareto designs whose labels would fall on one another, a variant without a traversal.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from figure_checks import ALL, MIN_CONTRAST, contrast
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.text import Annotation

from prrr.config.experiment import parse_experiment
from prrr.io import sweep_figures
from prrr.io.figures import write_figure, write_figures, write_variant_figures
from prrr.io.maps import write_map_figures
from prrr.io.sweep_figures import write_sweep_figures
from prrr.io.sweep_tables import SweepRow, SweepTable
from prrr.io.timed_figures import DYNAMIC_TORQUES, FASTEST, RAIL_SPEEDS
from prrr.study.study import run_study
from prrr.study.sweep_results import METRICS, TIMED_METRICS
from prrr.study.workspace import workspace_maps

#: The paper's four variants on a coarse map of the shipped workspace file's grid, with the path drawn over it.
MAP = {
    "name": "ws",
    "load": {"direction": [-1, 0]},
    "trajectory": {"start": [0.25, 0.144], "end": [0.48, 0.144], "step": 0.023},
    "workspace": {"x": [-0.1, 0.65], "y": [-0.22, 0.5], "step": 0.05},
}
#: Ten points across the 3-RRR's Type II singularity: every figure of a study (the MuJoCo checks' of one variant).
STUDY = {
    "name": "figs",
    "trajectory": {"start": [0.36, 0.144], "end": [0.432, 0.144], "step": 0.008},
    "variants": [
        {"name": "3-RRR", "redundant_legs": []},
        {"name": "1-DOKR", "redundant_legs": [1]},
        {"name": "2-DOKR", "redundant_legs": [1, 2]},
        {"name": "2-DOKR path", "redundant_legs": [1, 2], "optimizer": {"method": "path"}},
    ],
    "optimizer": {"ga": {"generations": 20}, "path": {"resolution": 11}},
    "video": {"enabled": False},
}
#: The same points moving in 0.1 s: the timed study's own figures (fig10, fig11), with a rail speed limit drawn.
TIMED = {
    **STUDY,
    "name": "figs-timed",
    "trajectory": {**STUDY["trajectory"], "timing": {"duration": 0.1, "profile": "minimum_jerk"}},
    "variants": [
        *STUDY["variants"][:3],
        {
            "name": "2-DOKR path",
            "redundant_legs": [1, 2],
            "optimizer": {"method": "path"},
            "constraints": {"rail_speed_max": 0.5},
        },
    ],
}
#: The same points as fast as the limits allow (fig12): a 3-RRR without a traversal near its singularity,
#: a per-point GA timed as it is and smoothed, a path schedule.
FASTEST_STUDY = {
    **STUDY,
    "name": "figs-fastest",
    "trajectory": {**STUDY["trajectory"], "timing": {"profile": "time_optimal"}},
    "constraints": {"torque_max": 20.0, "rail_force_max": 150.0, "rail_speed_max": 1.0, "rail_accel_max": 20.0},
    "variants": [STUDY["variants"][0], *STUDY["variants"][2:]],
}
#: The sweep figures of a variant moving, empty in an untimed sweep.
UNTIMED = (None,) * len(TIMED_METRICS)
RAILS = ["[0.05, 0.1]", "[0.0, 0.1]", "[0.05, 0.15]", "[0.0, 0.15]", "[0.0, 0.2]", "[0.05, 0.25]"]
LEGS = ["[1]", "[2]", "[3]", "[1, 2]", "[1, 3]", "[2, 3]", "[1, 2, 3]"]
#: (rail travel [m], peak ‖τ‖ [N·m]) of the shipped sweep's Pareto designs: two at one rail travel
#: three decades apart, pairs a few millimetres of travel and hundredths of N·m from each other.
FRONT = {
    (0, 0): (0.1, 351.7),
    (1, 3): (0.10008, 9.193),
    (4, 5): (0.621, 8.704),
    (4, 3): (0.707, 8.676),
    (5, 5): (4.263, 8.482),
    (4, 6): (4.303, 8.480),
    (5, 6): (6.566, 8.262),
}


def sweep() -> SweepTable:
    """Two parameters swept as a grid, a 3-RRR that no swept value changes and a DOKR spread over decades."""
    rng = np.random.default_rng(7)
    rows = []
    for i, rails in enumerate(RAILS):
        for j, legs in enumerate(LEGS):
            design = f"d{i}{j}"
            rrr = (1077.57, 26.7, 878.9, None, 0.0, 4, None, *UNTIMED)
            travel, peak = FRONT.get(
                (i, j), (rng.uniform(0.11, 7.2), float(np.exp(rng.uniform(np.log(9.4), np.log(160)))))
            )
            dokr = (peak, peak / 2, peak * 0.8, 20 * peak, travel, int(rng.integers(0, 3)), None, *UNTIMED)
            rows += [
                SweepRow(design, (rails, legs), "3-RRR", rrr, ""),
                SweepRow(design, (rails, legs), "DOKR", dokr, ""),
            ]
    assert len(METRICS) == len(rows[0].metrics)
    return SweepTable(("manipulator.rail_limits", "variants[1].redundant_legs"), tuple(rows))


def timed_sweep() -> SweepTable:
    """The traversal time swept: a 3-RRR whose peak barely moves, schedules whose peak with inertia falls
    by three decades as the time grows, and one that stays low (the shipped sweep_duration's kinds)."""
    rows = []
    for k, duration in enumerate(["0.25", "0.5", "1.0", "2.3"]):
        static = (12.7, 6.5, 10.5, 58.7, 0.1, 2, None)
        moving = {
            "3-RRR": (1087.5 - k, 141.0 + 5 * k, None, None),
            "DOKR path": (38500.0 / 10**k, 2200.0 / 8**k, 1.4 / 2**k, 4.1e5 / 10**k),
            "DOKR dynamic": (21.7 - k, 8.7 - k / 4, 1.35 / 2**k, 217.0 - 40 * k),
        }
        rows += [SweepRow(f"d{k}", (duration,), name, (*static, *m), "") for name, m in moving.items()]
    return SweepTable(("trajectory.timing.duration",), tuple(rows))


@pytest.fixture(scope="module")
def drawn(tmp_path_factory) -> dict[str, Figure]:
    """Every figure the writers save, by file name, drawn at its saving resolution."""
    saved: dict[str, Figure] = {}

    def savefig(fig: Figure, path, **kw) -> None:
        assert Path(path).name not in saved, path
        if kw.get("dpi") not in (None, "figure"):
            fig.set_dpi(kw["dpi"])
        fig.canvas.draw()
        saved[Path(path).name] = fig

    folder = tmp_path_factory.mktemp("figures")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Figure, "savefig", savefig)
        write_map_figures(workspace_maps(parse_experiment(MAP, "ws.yaml")), folder)
        write_sweep_figures(sweep(), folder)
        sweep_figures._save(sweep_figures.timed_figure(timed_sweep(), 0), folder / "sweep_duration_moving.png")
        write_figures(run_study(parse_experiment(STUDY), mujoco=False), folder, variants=False)
        one = parse_experiment({**STUDY, "variants": STUDY["variants"][1:2]})
        write_variant_figures(run_study(one, mujoco=True).variants[0], folder)
        timed = run_study(parse_experiment(TIMED), mujoco=False)
        for name in (DYNAMIC_TORQUES, RAIL_SPEEDS):
            write_figure(timed, folder, name)
        write_figure(run_study(parse_experiment(FASTEST_STUDY), mujoco=False), folder, FASTEST)
    for fig in saved.values():
        if not isinstance(fig.canvas, FigureCanvasAgg):  # a pyplot figure closed after saving
            FigureCanvasAgg(fig)
            fig.canvas.draw()
    return saved


def test_every_figure_of_the_project_is_drawn(drawn):
    maps = {"workspace_regions.png", "workspace_torque.png", "workspace_rails.png"}
    sweeps = {
        "sweep_manipulator_rail_limits.png",
        "sweep_variants_1_redundant_legs.png",
        "sweep_heatmap.png",
        "sweep_pareto.png",
        "sweep_duration_moving.png",
    }
    study = {f"fig{k}" for k in range(2, 13)} | {"mujoco_1-DOKR"}
    assert maps | sweeps <= set(drawn)
    assert study == {n[:-4] if n.startswith("mujoco") else n.split("_")[0] for n in set(drawn) - maps - sweeps}


@pytest.mark.parametrize("check", ALL, ids=lambda c: c.__name__)
def test_property(drawn, check):
    """Each property on every figure; the failure lists every figure that breaks it."""
    failures = []
    for name, fig in drawn.items():
        try:
            check(fig, name)
        except AssertionError as exc:
            failures.append(str(exc))
    assert not failures, "\n".join(failures)


def pareto_front(table: SweepTable) -> list[tuple[float, float, str]]:
    """The designs no other beats in both rail travel and peak ‖τ‖, by brute force over every pair."""
    pts = {}
    for r in table.rows:  # of designs at one point, the first
        pts.setdefault((r.number("rail_travel"), r.number("peak_torque_norm")), f"{r.design} {r.variant}")

    def beaten(p):
        return any(q[0] <= p[0] and q[1] <= p[1] and q != p for q in pts)

    return [(*p, name) for p, name in pts.items() if not beaten(p)]


def test_every_pareto_design_is_labelled_at_its_point(drawn):
    (ax,) = [a for a in drawn["sweep_pareto.png"].axes if a.get_lines()]
    labels = {t.get_text(): t.xy for t in ax.texts if isinstance(t, Annotation)}
    front = pareto_front(sweep())
    assert len(front) == len(FRONT) + 1
    assert set(labels) == {name for *_, name in front}
    for x, y, name in front:
        assert labels[name] == pytest.approx((x, y), rel=1e-12), name
    assert ax.get_yscale() == "log" and math.isclose(max(y for _, y, _ in front), 1077.57)


def test_a_number_on_any_colour_is_readable():
    """Black or white on every colour of the maps' and sweeps' colour maps, and on greys: WCAG's 4.5."""
    from prrr.io.style import text_on  # here, so that the figures' checks above run on code without it

    colours = [
        matplotlib.colormaps[name](t) for name in ("viridis", "viridis_r", "coolwarm") for t in np.linspace(0, 1, 257)
    ]
    colours += [(g, g, g, 1.0) for g in np.linspace(0, 1, 101)]
    worst = min(contrast(matplotlib.colors.to_rgb(text_on(c[:3])), c) for c in colours)
    assert worst >= MIN_CONTRAST
    # the other of black and white would not do: the choice matters
    other = {"#000000": (1.0, 1.0, 1.0), "#ffffff": (0.0, 0.0, 0.0)}
    assert min(contrast(other[text_on(c[:3])], c) for c in colours) < 2.0


#: The rule as the issue states it: a log scale where the largest value is more than 30 times the smallest.
@pytest.mark.parametrize(
    "values, scale",
    [
        ([1.0, 10.0], ("linear", 0.0)),
        ([8.0, 8.0 * 30.0], ("linear", 0.0)),
        ([8.0, 8.0 * 30.0 * 1.01, math.nan], ("log", 0.0)),
        ([8.26, 352.0, 1077.57], ("log", 0.0)),
        ([0.0, 0.1, 7.2], ("symlog", 0.1)),
        ([0.0, 0.0, 4.0], ("linear", 0.0)),
        ([-50.0, 0.5], ("symlog", 0.5)),
        ([], ("linear", 0.0)),
    ],
)
def test_the_log_scale_rule(values, scale):
    from prrr.io.sweep_figures import scale_of  # here, so that the figures' checks above run on code without it

    assert tuple(scale_of(values)) == scale
