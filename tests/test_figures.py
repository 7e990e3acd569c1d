"""Figures for any set of variants: names and titles after the variants present, every text inside the
canvas, legends outside the data, plain log labels, stable colours, the whole workspace in view.

The checks look at the drawn figures through matplotlib's own geometry (window extents after an Agg
draw), and the expectations (file names, titles, the reachable region) are written out here from the
README's rules and from the legs' reach, not taken from the figure code.
"""

from __future__ import annotations

import itertools
import subprocess
import sys

import matplotlib
import numpy as np
import pytest
from figure_checks import ACROSS, legends
from matplotlib.colors import to_hex
from matplotlib.text import Text

from prrr.config.experiment import parse_experiment
from prrr.core.workspace import workspace_grid
from prrr.io import figures
from prrr.io.style import LEG_COLOURS, PAPER_COLOURS, REFERENCE, SINGULAR, variant_colour
from prrr.study.results import StudyResult
from prrr.study.study import run_study

PAPER_FOUR = ["3-RRR", "1-DOKR", "2-DOKR", "3-DOKR"]
PATHS = ["1-DOKR path", "2-DOKR path", "3-DOKR path"]
#: Variants that are not the paper's: a name that is no number-and-rest, and a long one.
OWN = ["rails 1+3", "a rather long variant name that could overflow a panel title"]

DOC = {
    "name": "figs",
    # 25 points across the 3-RRR's Type II singularity near x = 0.405 m and the 1-DOKR's near 0.401 m.
    "trajectory": {"start": [0.36, 0.144], "end": [0.432, 0.144], "step": 0.003},
    "variants": [
        {"name": "3-RRR", "redundant_legs": []},
        {"name": "1-DOKR", "redundant_legs": [1]},
        {"name": "2-DOKR", "redundant_legs": [1, 2]},
        {"name": "3-DOKR", "redundant_legs": [1, 2, 3]},
        {"name": "1-DOKR path", "redundant_legs": [1], "optimizer": {"method": "path"}},
        {"name": "2-DOKR path", "redundant_legs": [1, 2], "optimizer": {"method": "path"}},
        {
            "name": "3-DOKR path",
            "redundant_legs": [1, 2, 3],
            "optimizer": {"method": "path", "path": {"resolution": 11}},
        },
        {"name": OWN[0], "redundant_legs": [1, 3]},
        {"name": OWN[1], "redundant_legs": [2]},
    ],
    "optimizer": {"ga": {"generations": 40}, "path": {"resolution": 21}},
    "video": {"enabled": False},
}

#: Every subset of the paper's four, and sets with path-continuous and own variants.
COMBOS = [list(c) for k in range(1, 5) for c in itertools.combinations(PAPER_FOUR, k)] + [
    ["1-DOKR path"],
    ["3-RRR", "2-DOKR path"],
    ["2-DOKR", "2-DOKR path"],
    PAPER_FOUR + PATHS,
    [OWN[0]],
    ["3-RRR", *OWN],
    [OWN[1], "2-DOKR", OWN[0]],
]


@pytest.fixture(scope="module")
def study():
    exp = parse_experiment(DOC)
    return run_study(exp, mujoco=False)


def subset(study, names):
    by = {r.variant.name: r for r in study.variants}
    return StudyResult(study.experiment, tuple(by[n] for n in names), 0.0)


def is_redundant(name):
    return name != "3-RRR"


def is_path(name):
    return name.endswith(" path")


def expected_files(names):
    """The README's naming rule, written out: fig5 for the first per-point redundant variant, fig6 for the
    others; ``<k>dokr`` for the paper's k-DOKR, ``2_3dokr`` for two of them, own names in letters and digits."""
    own = {OWN[0]: "rails13", OWN[1]: "aratherlongvariantnamethatcouldoverflowapaneltitle"}
    files = {"fig2_workspace.png", "fig7_torque_norm_comparison.png"}
    if "3-RRR" in names:
        files.add("fig3_nonredundant_torques.png")
    if any(is_redundant(n) for n in names):
        files.add("fig4_rail_positions.png")
    red = [n for n in names if is_redundant(n) and not is_path(n)]

    def tag(group):
        if all(n in PAPER_FOUR for n in group):
            return "_".join(n[0] for n in group) + "dokr"
        return "_".join(own.get(n, n.replace("-", "").lower()) for n in group)

    if red:
        files.add(f"fig5_optimised_torques_{tag(red[:1])}.png")
    if red[1:]:
        files.add(f"fig6_optimised_torques_{tag(red[1:])}.png")
    if any(is_path(n) and n.replace(" path", "") in names for n in names):
        files.add("fig8_path_vs_per_point.png")
    if any(is_path(n) for n in names):
        files.add("fig9_path_tradeoff.png")
    return files


def title(ax) -> str:
    return " ".join(ax.get_title().split())


# --------------------------------------------------------------------------------------------------
# Geometric checks of a drawn figure
# --------------------------------------------------------------------------------------------------


def drawn(study, names, *builders, draw=True):
    """The figures of these variants that ``builders`` make (all by default), by file name."""
    out = {}
    for fname, _, build, args in figures._plan(subset(study, names)):
        if builders and build not in builders:
            continue
        fig = build(*args)
        if fig is not None:
            if draw:
                with matplotlib.rc_context(figures.STYLE):
                    fig.canvas.draw()
            out[fname] = fig
    return out


# --------------------------------------------------------------------------------------------------
# Tests
# --------------------------------------------------------------------------------------------------


#: Figures already built and checked, by what they show (a per-variant figure is the same in every
#: experiment): whether there was one.
_CHECKED: dict[tuple, bool] = {}


def _key(build, args) -> tuple:
    def names(a):
        if isinstance(a, StudyResult):
            return tuple(r.variant.name for r in a.variants)
        if isinstance(a, list):
            return tuple(a)
        return a.variant.name

    return (build.__name__, *map(names, args))


@pytest.mark.parametrize("names", COMBOS, ids=lambda c: "+".join(c))
def test_every_variant_combination(study, names):
    figs, files = {}, set()
    for fname, _, build, args in figures._plan(subset(study, names)):
        key = _key(build, args)
        if key not in _CHECKED:
            fig = build(*args)
            _CHECKED[key] = fig is not None
            if fig is not None:
                with matplotlib.rc_context(figures.STYLE):
                    fig.canvas.draw()
                figs[fname] = fig
        if _CHECKED[key]:
            files.add(fname)
    assert files == expected_files(names)
    for fname, fig in figs.items():
        where = f"{'+'.join(names)}: {fname}"
        for check in ACROSS:
            check(fig, where)
        # A figure names no variant that is not in the experiment ("vs 3-RRR" only with a 3-RRR).
        text = " ".join(t.get_text() for t in fig.findobj(Text))
        for other in PAPER_FOUR + PATHS + OWN:
            if other not in names and not any(other in n for n in names):
                assert other not in text, (where, other)
    red = [n for n in names if is_redundant(n) and not is_path(n)]
    versus = " vs 3-RRR" if "3-RRR" in names else ""
    for group in (red[:1], red[1:]):
        fig = figures.optimised_figure(subset(study, names), group)
        got = [title(ax) for ax in fig.axes] if fig is not None else []
        assert got == [f"{n}: optimised torques{versus}" for n in group]


def test_the_paper_file_names_stay():
    """The paper study's figures keep their names (REPRODUCTION.md cites them); the combinations test
    checks that the figures written are these."""
    assert {
        "fig2_workspace.png",
        "fig3_nonredundant_torques.png",
        "fig4_rail_positions.png",
        "fig5_optimised_torques_1dokr.png",
        "fig6_optimised_torques_2_3dokr.png",
        "fig7_torque_norm_comparison.png",
        "fig8_path_vs_per_point.png",
        "fig9_path_tradeoff.png",
    } == expected_files(PAPER_FOUR + PATHS)


def test_legends_explain_the_rail_points_and_the_near_singular_band(study):
    figs = drawn(study, PAPER_FOUR, figures.workspace_figure, figures.nonredundant_figure)
    labels = [t.get_text() for leg in legends(figs["fig2_workspace.png"]) for t in leg.get_texts()]
    assert any("rail points" in s and "A_i" in s for s in labels), labels
    for what in ("workspace", "Type II singularity locus", "trajectory", "base triangle", "rail travel"):
        assert any(what in s for s in labels), (what, labels)
    # The rail points are drawn as squares in the legs' colours, and the legend shows those squares.
    ws = figs["fig2_workspace.png"]
    squares = {to_hex(line.get_color()) for ax in ws.axes for line in ax.lines if line.get_marker() == "s"}
    assert squares == set(LEG_COLOURS)
    # fig3 shades the 3-RRR's near-singular points (it crosses the singularity) and says so.
    fig3 = figs["fig3_nonredundant_torques.png"]
    assert any(ax.patches for ax in fig3.axes)
    labels3 = [t.get_text() for leg in legends(fig3) for t in leg.get_texts()]
    assert figures.NEAR_SINGULAR in labels3
    bands = {to_hex(p.get_facecolor(), keep_alpha=False) for ax in fig3.axes for p in ax.patches}
    assert bands == {SINGULAR}


def test_each_variant_keeps_its_colour(study):
    """A variant's lines have its colour in every figure and every experiment; the 3-RRR is always REFERENCE."""
    seen: dict[str, set] = {}
    for names in (
        PAPER_FOUR + PATHS,
        ["3-RRR", "2-DOKR"],
        ["2-DOKR", "2-DOKR path"],
        [OWN[0], "3-RRR"],
        ["3-DOKR path"],
    ):
        made = drawn(study, names, figures.comparison_figure, figures.path_figure, figures.tradeoff_figure, draw=False)
        for fig in made.values():
            for ax in fig.axes:
                for line in ax.lines:
                    if line.get_label() in names:
                        seen.setdefault(line.get_label(), set()).add(to_hex(line.get_color()))
    assert set(seen) >= {"3-RRR", "2-DOKR", "2-DOKR path", "3-DOKR path", OWN[0]}
    for name, colours in seen.items():
        assert colours == {variant_colour(name)}, (name, colours)
    assert variant_colour("3-RRR") == REFERENCE
    assert len(set(PAPER_COLOURS.values())) == len(PAPER_COLOURS)
    assert not {c.lower() for c in PAPER_COLOURS.values()} & {c.lower() for c in (*LEG_COLOURS, SINGULAR)}


def test_own_variant_colours_are_the_same_in_every_process():
    names = ["mine", "rails 1+3", "ÿ variant", "x" * 60]
    code = f"from prrr.io.style import variant_colour; print([variant_colour(n) for n in {names!r}])"
    outs = set()
    for seed in ("0", "12345"):
        env = {"PYTHONHASHSEED": seed, "PATH": "/usr/bin:/bin"}
        proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
        assert proc.returncode == 0, proc.stderr
        outs.add(proc.stdout.strip())
    assert len(outs) == 1
    assert outs.pop() == str([variant_colour(n) for n in names])
    for n in names:
        assert variant_colour(n) not in (REFERENCE, SINGULAR)


def reach_box(manip, phi, rho):
    """Bounding box of the positions where all three legs can reach: each platform joint C_i within
    l1 + l2 of A_i, so P in the disc of radius l1 + l2 about A_i − R(φ) c_i; the discs' common part,
    sampled on their boundaries here."""
    c, s = np.cos(phi), np.sin(phi)
    corner = np.stack(
        [
            c * manip.platform_points[:, 0] - s * manip.platform_points[:, 1],
            s * manip.platform_points[:, 0] + c * manip.platform_points[:, 1],
        ],
        axis=-1,
    )
    A = manip.base_points + rho[:, None] * manip.rail_directions
    centre, radius = A - corner, manip.l1 + manip.l2
    t = np.linspace(0.0, 2.0 * np.pi, 20001)
    pts = (centre[:, None, :] + radius[:, None, None] * np.stack([np.cos(t), np.sin(t)], axis=-1)).reshape(-1, 2)
    inside = np.all(np.linalg.norm(pts[:, None, :] - centre[None], axis=-1) <= radius[None] + 1e-12, axis=1)
    pts = pts[inside]
    return pts.min(axis=0), pts.max(axis=0)


def test_workspace_figure_shows_the_whole_workspace(study):
    """The axes of fig2 cover every position the legs can reach (the paper's 2- and 3-DOKR reach beyond
    x = 0.55 m), and so does prrr.core.workspace's grid (no reachable cell on its border)."""
    fig = drawn(study, PAPER_FOUR, figures.workspace_figure)["fig2_workspace.png"]
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert len(shown) == 4
    for ax, res in zip(shown, subset(study, PAPER_FOUR).variants, strict=True):
        assert title(ax).startswith(res.variant.name)
        manip, rho = res.variant.manipulator, np.median(res.rho, axis=0)
        lo, hi = reach_box(manip, float(res.poses[0, 2]), rho)
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert x0 <= lo[0] and x1 >= hi[0] and y0 <= lo[1] and y1 >= hi[1], (res.variant.name, lo, hi, ax.get_xlim())
        grid = workspace_grid(manip, float(res.poses[0, 2]), rho, resolution=241)
        r = grid.reachable
        assert r.any() and not (r[0].any() or r[-1].any() or r[:, 0].any() or r[:, -1].any()), res.variant.name
        Y, X = np.meshgrid(grid.y, grid.x, indexing="ij")
        assert x0 <= X[r].min() and X[r].max() <= x1 and y0 <= Y[r].min() and Y[r].max() <= y1
    # The 2-DOKR at its median rails reaches beyond x = 0.55 m, where the figure used to stop.
    assert reach_box(study.variants[2].variant.manipulator, 0.0, np.median(study.variants[2].rho, axis=0))[1][0] > 0.56


def test_write_figures_writes_what_draw_figures_draws(study, tmp_path):
    names = ["2-DOKR", "3-RRR"]
    paths = figures.write_figures(subset(study, names), tmp_path)
    assert sorted(p.name for p in paths) == sorted(expected_files(names))
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # matplotlib's global settings are left as they were.
    assert matplotlib.rcParams["axes.grid"] == matplotlib.rcParamsDefault["axes.grid"]
