"""Figures of a sweep (PNG), drawn from its table (:class:`prrr.io.sweep_tables.SweepTable`).

- ``sweep_<key path>.png``: each metric against each swept parameter, one line per variant (with more
  than one parameter swept, the best value over the others at each value of this one);
- ``sweep_<key path>_moving.png``: where the designs are timed, the figures of the variants moving (peak
  and RMS ‖τ‖ with inertia, rail speed and force) against each swept parameter, such as
  ``trajectory.timing.duration`` (log-log where both span decades);
- ``sweep_heatmap.png``: with two parameters swept as a grid, peak ‖τ‖ over both, one panel per variant
  (a variant whose value no design changes is one colour, its value in the title);
- ``sweep_pareto.png``: every design and variant at (rail travel, peak ‖τ‖), and the Pareto front with
  each of its designs labelled where the label meets no other.

An axis or colour scale whose values span decades is logarithmic (:func:`scale_of`); legends lie
outside the axes; a number on a coloured cell is black or white, whichever stands out
(:func:`prrr.io.style.text_on`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colorbar import Colorbar
from matplotlib.colors import ListedColormap, LogNorm, Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, NullFormatter
from matplotlib.transforms import Bbox

from prrr.io.drawing import DPI, _legend_below, _PlainLog
from prrr.io.names import key_slug
from prrr.io.style import text_on, variant_colour
from prrr.io.sweep_report import HEADS
from prrr.io.sweep_tables import SweepRow, SweepTable
from prrr.study.sweep_results import METRICS, TIMED_METRICS

__all__ = ["write_sweep_figures", "PLOTTED", "LOG_SPAN", "scale_of"]

#: The metrics drawn against each parameter: every sweep metric but the count of infeasible points and
#: those of a variant moving (:func:`timed_figure` draws these).
PLOTTED = tuple(m for m in METRICS if m != "infeasible_points" and m not in TIMED_METRICS)

#: Nonzero values whose largest magnitude is more than this many times their smallest are drawn on a
#: log scale: on a linear one all but the largest would crowd into its bottom thirtieth.
LOG_SPAN = 30.0
#: The flat colour of a heatmap panel whose value no design changes.
CONSTANT = "#c6dbef"
LABEL_PT = 7.0  # Pareto labels [pt]
#: Where a Pareto label may go, tried in this order: directions (from the point) and distances [pt].
_DIRECTIONS = ((1, 1), (1, 0), (1, -1), (0, 1), (-1, 1), (-1, 0), (0, -1), (-1, -1))
_DISTANCES = (2.0, 7.0, 13.0, 20.0, 28.0, 38.0, 50.0, 65.0)
_LEADER_PT = 6.0  # a label this far from its point or farther is joined to it by a line [pt]


class Scale(NamedTuple):
    """How an axis or colour scale shows a set of values: ``linear``, ``log``, or ``symlog`` (log beyond
    ``linthresh``, linear within it, for values that span decades and include zero)."""

    kind: str
    linthresh: float = 0.0


def scale_of(values: Sequence[float] | np.ndarray) -> Scale:
    """The scale for ``values`` (NaN ignored): log where the nonzero magnitudes span more than
    :data:`LOG_SPAN`, symlog when zero or a negative value is among them, else linear."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    nonzero = np.abs(v[v != 0])
    if nonzero.size < 2 or nonzero.max() <= LOG_SPAN * nonzero.min():
        return Scale("linear")
    return Scale("log") if (v > 0).all() else Scale("symlog", float(nonzero.min()))


def _plain(value: float, pos: int | None = None) -> str:
    return f"{value:g}"


def _set_scale(ax: Axes, axis: str, values: Sequence[float] | np.ndarray) -> None:
    """``axis`` ("x" or "y") of ``ax`` on :func:`scale_of` ``values``, a log one labelled with plain numbers."""
    scale = scale_of(values)
    if scale.kind == "linear":
        return
    a: Axis = ax.xaxis if axis == "x" else ax.yaxis
    setter = ax.set_xscale if axis == "x" else ax.set_yscale
    if scale.kind == "log":
        setter("log")
        a.set_major_formatter(_PlainLog())
        a.set_minor_formatter(_PlainLog(labelOnlyBase=False))
    else:
        setter("symlog", linthresh=scale.linthresh, linscale=0.5)
        a.set_major_formatter(FuncFormatter(_plain))
        a.set_minor_formatter(NullFormatter())


def _new(width: float, height: float) -> Figure:
    """A figure of ``width`` × ``height`` inches at the saving resolution, laid out by constrained layout."""
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure | None, path: Path) -> Path | None:
    if fig is None:
        return None
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    return path


def _numbers(labels: list[str]) -> list[float] | None:
    """The labels as numbers when every one is a plain number, else None (the axis is then categorical)."""
    out = []
    for label in labels:
        try:
            v = json.loads(label)
        except ValueError:
            return None
        if isinstance(v, bool) or not isinstance(v, int | float):
            return None
        out.append(float(v))
    return out


def _best(rows: list[SweepRow], metric: str) -> float:
    """The lowest finite ``metric`` of ``rows``; NaN where none has one."""
    values = [v for r in rows if math.isfinite(v := r.number(metric))]
    return min(values) if values else math.nan


def parameter_figure(table: SweepTable, k: int, metrics: tuple[str, ...] = PLOTTED) -> Figure:
    """Each of ``metrics`` (six, or four: :data:`TIMED_METRICS`) against the k-th swept parameter, one line
    per variant."""
    labels = list(dict.fromkeys(r.values[k] for r in table.rows))
    numbers = _numbers(labels)
    x = numbers if numbers is not None else list(range(len(labels)))
    ncol = 3 if len(metrics) > 4 else 2
    fig = _new(11 if ncol == 3 else 8.5, 6.6)
    axes = fig.subplots(-(-len(metrics) // ncol), ncol, sharex=True)
    for ax, metric in zip(axes.flat, metrics, strict=True):
        drawn: list[float] = []
        for name in table.variants:
            rows = table.computed(name)
            y = [_best([r for r in rows if r.values[k] == label], metric) for label in labels]
            if not np.isfinite(y).any():
                continue
            ax.plot(x, y, "o-", color=variant_colour(name), label=name, ms=4, lw=1.2)
            drawn += y
        ax.set_ylabel(HEADS[metric])
        _set_scale(ax, "y", drawn)
        if numbers is None:
            ax.set_xticks(x, labels, rotation=30, ha="right", fontsize=7)
    if numbers is not None:
        _set_scale(axes.flat[0], "x", numbers)  # the axes share x
    for ax in axes[-1]:
        ax.set_xlabel(table.paths[k])
    handles = [Line2D([], [], marker="o", color=variant_colour(n), ms=4, lw=1.2) for n in table.variants]
    _legend_below(fig, handles, list(table.variants))
    note = " (best over the other swept parameters)" if len(table.paths) > 1 else ""
    what = "moving (with inertia)" if metrics == TIMED_METRICS else "metrics"
    fig.suptitle(f"Sweep: {what} against {table.paths[k]}{note}", fontsize=10)
    return fig


def timed_figure(table: SweepTable, k: int) -> Figure | None:
    """The figures of the variants moving (:data:`TIMED_METRICS`: peak and RMS ‖τ‖ with inertia, rail speed
    and force) against the k-th swept parameter, e.g. ``trajectory.timing.duration``; None where no design
    is timed."""
    if not any(m in table.columns for m in TIMED_METRICS):
        return None
    return parameter_figure(table, k, TIMED_METRICS)


def _cell(value: float) -> str:
    """A heatmap number: three significant digits, whole numbers from 1000 up (1078, not 1.08e+03)."""
    return f"{value:.0f}" if abs(value) >= 1000 else f"{value:.3g}"


def _heat_panel(fig: Figure, ax: Axes, grid: np.ndarray, title: str, head: str) -> None:
    """One variant's panel: its cells coloured by value (one flat colour for a constant), each numbered."""
    finite = grid[np.isfinite(grid)]
    constant = finite.size > 0 and finite.min() == finite.max()
    if constant:
        ax.imshow(np.ma.masked_invalid(grid), cmap=ListedColormap([CONSTANT]), aspect="auto")
        ax.set_title(f"{title}\n{head} constant: {_cell(float(finite[0]))}", fontsize=9)
    else:
        scale = scale_of(finite)
        norm = LogNorm() if scale.kind == "log" else Normalize()
        im = ax.imshow(np.ma.masked_invalid(grid), cmap="viridis_r", norm=norm, aspect="auto")
        ax.set_title(title, fontsize=9)
        bar: Colorbar = fig.colorbar(im, ax=ax, shrink=0.8, label=head)
        if scale.kind == "log":
            bar.ax.yaxis.set_major_formatter(_PlainLog())
            bar.ax.yaxis.set_minor_formatter(_PlainLog(labelOnlyBase=False))
    image = ax.images[0]
    for (i, j), v in np.ndenumerate(grid):
        if np.isfinite(v):
            colour = text_on(tuple(image.to_rgba(v)))
            ax.text(j, i, _cell(v), ha="center", va="center", fontsize=6, color=colour)
    ax.grid(False)


def heatmap_figure(table: SweepTable, metric: str = "peak_torque_norm") -> Figure | None:
    """``metric`` over the two swept parameters, one panel per variant (two parameters only)."""
    if len(table.paths) != 2 or not table.variants:
        return None
    rows_l = list(dict.fromkeys(r.values[0] for r in table.rows))
    cols_l = list(dict.fromkeys(r.values[1] for r in table.rows))
    names = table.variants
    fig = _new(0.6 * len(cols_l) * len(names) + 2.5 * len(names), 0.45 * len(rows_l) + 2.2)
    axes = np.atleast_1d(fig.subplots(1, len(names)))
    for ax, name in zip(axes, names, strict=True):
        grid = np.full((len(rows_l), len(cols_l)), np.nan)
        for r in table.computed(name):
            grid[rows_l.index(r.values[0]), cols_l.index(r.values[1])] = r.number(metric)
        _heat_panel(fig, ax, grid, name, HEADS[metric])
        ax.set_xticks(range(len(cols_l)), cols_l, rotation=30, ha="right", fontsize=7)
        ax.set_yticks(range(len(rows_l)), rows_l, fontsize=7)
        ax.set_xlabel(table.paths[1])
        ax.set_ylabel(table.paths[0])
    return fig


def _inside(box: Bbox, frame: Bbox) -> bool:
    return frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1


def _label_box(point: np.ndarray, w: float, h: float, direction: tuple[int, int], distance: float) -> Bbox:
    """The box [px] of a ``w`` × ``h`` label ``distance`` px from ``point`` towards ``direction``, the box's
    corner (or edge middle) nearest the point there."""
    ux, uy = direction
    x0 = point[0] + ux * distance - (w if ux < 0 else w / 2 if ux == 0 else 0.0)
    y0 = point[1] + uy * distance - (h if uy < 0 else h / 2 if uy == 0 else 0.0)
    return Bbox.from_bounds(x0, y0, w, h)


def _label_points(fig: Figure, ax: Axes, points: np.ndarray, texts: list[str], avoid: np.ndarray) -> None:
    """Label each of ``points`` (data coordinates, shape (n, 2)) with its text where the label's box stays
    inside the axes and meets no other label, and where possible covers none of ``avoid`` (the markers,
    data coordinates, shape (m, 2)); a label away from its point is joined to it by a thin line.

    The axes must be laid out (its figure drawn) first: labels are placed in its final pixels.
    """
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    frame = ax.get_window_extent(renderer)
    px, marks = ax.transData.transform(points), ax.transData.transform(avoid)
    pt = fig.dpi / 72.0
    radius = 3.0 * pt  # a marker's half width [px]
    placed: list[Bbox] = []
    for point, xy, text in zip(px, points, texts, strict=True):
        probe = ax.text(0, 0, text, fontsize=LABEL_PT)
        w, h = probe.get_window_extent(renderer).size
        probe.remove()
        best: tuple[int, Bbox, float] | None = None
        for distance in _DISTANCES:
            for direction in _DIRECTIONS:
                box = _label_box(point, w, h, direction, distance * pt)
                if not _inside(box, frame) or any(box.overlaps(b) for b in placed):
                    continue
                near = (np.abs(marks[:, 0] - box.x0 - w / 2) < w / 2 + radius) & (
                    np.abs(marks[:, 1] - box.y0 - h / 2) < h / 2 + radius
                )
                if best is None or int(near.sum()) < best[0]:
                    best = (int(near.sum()), box, distance)
            if best is not None and best[0] == 0:
                break
        if best is None:  # no free place: at its point, where the figure shows the collision
            best = (0, _label_box(point, w, h, (1, 1), 0.0), 0.0)
        _, box, distance = best
        offset = ((box.x0 - point[0]) / pt, (box.y0 - point[1]) / pt)
        arrow = {"arrowstyle": "-", "lw": 0.5, "color": "#666666", "shrinkA": 0, "shrinkB": 2}
        label = ax.annotate(
            text,
            tuple(xy),
            xytext=offset,
            textcoords="offset points",
            ha="left",
            va="bottom",
            fontsize=LABEL_PT,
            arrowprops=arrow if distance >= _LEADER_PT else None,
            annotation_clip=False,
        )
        label.set_in_layout(False)
        placed.append(box)


def pareto_figure(table: SweepTable) -> Figure | None:
    """Peak ‖τ‖ against rail travel for every design and variant, with the Pareto front labelled."""
    rows = table.computed()
    if not rows:
        return None
    fig = _new(8.5, 5.0)
    ax = fig.subplots()
    everything = np.array([(r.number("rail_travel"), r.number("peak_torque_norm")) for r in rows])
    for name in table.variants:
        pts = everything[[r.variant == name for r in rows]]
        if len(pts):
            ax.plot(pts[:, 0], pts[:, 1], "o", color=variant_colour(name), ms=4, alpha=0.7, label=name)
    front = table.pareto()
    fxy = np.array([(r.number("rail_travel"), r.number("peak_torque_norm")) for r in front])
    if front:
        ax.step(fxy[:, 0], fxy[:, 1], where="post", color="k", lw=1, label="Pareto front")
    _set_scale(ax, "x", everything[:, 0])
    _set_scale(ax, "y", everything[:, 1])
    ax.set_xlabel(HEADS["rail_travel"])
    ax.set_ylabel(HEADS["peak_torque_norm"])
    ax.set_title("Sweep: peak torque against rail travel", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    ax.margins(0.08)
    if front:
        fig.canvas.draw()  # the layout and limits the labels are placed in
        _label_points(fig, ax, fxy, [f"{r.design} {r.variant}" for r in front], everything)
    return fig


def write_sweep_figures(table: SweepTable, folder: Path) -> list[Path]:
    """Every figure of a sweep into ``folder``; returns the files written."""
    folder = Path(folder)
    paths: list[Path | None] = [
        _save(parameter_figure(table, k), folder / f"sweep_{key_slug(p)}.png") for k, p in enumerate(table.paths)
    ]
    paths += [
        _save(timed_figure(table, k), folder / f"sweep_{key_slug(p)}_moving.png") for k, p in enumerate(table.paths)
    ]
    paths += [
        _save(heatmap_figure(table), folder / "sweep_heatmap.png"),
        _save(pareto_figure(table), folder / "sweep_pareto.png"),
    ]
    return [p for p in paths if p is not None]
