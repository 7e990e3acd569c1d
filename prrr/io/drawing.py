"""The figures' shared drawing: their rcParams, canvas and saving, titles that fit, log axes labelled
with plain numbers, legends outside the axes, the abscissa along the path and its shaded stretches.

:mod:`prrr.io.figures` (a study's figures) and :mod:`prrr.io.timed_figures` (a timed study's) draw with
these, so that every figure of a study follows one convention (see :mod:`prrr.io.figures`).
"""

from __future__ import annotations

import functools
import textwrap
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, ParamSpec, TypeVar

import matplotlib
import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogFormatter
from matplotlib.typing import RcKeyType

from prrr.io.style import LEG_COLOURS, SINGULAR
from prrr.study.results import VariantResult

#: Colour of each revolute torque τ_i (its leg's colour).
COLORS = {f"tau{i + 1}": c for i, c in enumerate(LEG_COLOURS)}
DPI = 150
STYLE: dict[RcKeyType, Any] = {
    "figure.dpi": DPI,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 9,
    "legend.fontsize": 8,
    "svg.hashsalt": "prrr",
}
#: What the red band and the red marks are.
NEAR_SINGULAR = "near-singular (Type I or II)"
_LEGEND_PT = 8.0  # legend font size [pt]
_TITLE_PT = 9.0  # axes and figure title size [pt]


_P = ParamSpec("_P")
_R = TypeVar("_R")
#: A legend entry's handle: an artist, or several drawn side by side (:class:`HandlerTuple`).
Handle = Artist | tuple[Artist, ...]


def _styled(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """Run ``fn`` under the figures' rcParams (so matplotlib's global settings are left alone)."""

    @functools.wraps(fn)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with matplotlib.rc_context(STYLE):
            return fn(*args, **kwargs)

    return wrapper


def _new(width: float, height: float) -> Figure:
    """A figure of ``width`` × ``height`` inches with constrained layout, on the Agg canvas."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


@_styled
def _save(fig: Figure | None, path: Path) -> Path | None:
    if fig is None:
        return None
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    return path


def _wrap(text: str, width_in: float, size: float = _TITLE_PT) -> str:
    """``text`` broken into lines that fit ``width_in`` inches at ``size`` pt (about 0.6 em a character)."""
    chars = max(12, int(0.95 * width_in * 72.0 / (0.6 * size)))
    return textwrap.fill(text, chars, break_on_hyphens=False)


def _title(ax: Axes, text: str) -> None:
    fig = ax.figure
    if not isinstance(fig, Figure):
        raise TypeError(f"expected axes on a Figure (see _new), got {type(fig).__name__}")
    width = ax.get_position().width * fig.get_figwidth()
    ax.set_title(_wrap(text, width), fontsize=_TITLE_PT)


def _suptitle(fig: Figure, text: str) -> None:
    fig.suptitle(_wrap(text, fig.get_figwidth()), fontsize=_TITLE_PT)


class _PlainLog(LogFormatter):
    """Log-axis tick labels as plain numbers (1, 10, 100, 0.01, 3, 6), never 10^k or 5×10^0."""

    def __call__(self, x: float, pos: int | None = None) -> str:
        return f"{x:g}" if super().__call__(x, pos) else ""


def _log(ax: Axes, axis: str = "y") -> None:
    """A log ``axis`` labelled with plain numbers."""
    (ax.set_yscale if axis == "y" else ax.set_xscale)("log")
    a = ax.yaxis if axis == "y" else ax.xaxis
    a.set_major_formatter(_PlainLog())
    a.set_minor_formatter(_PlainLog(labelOnlyBase=False))


def _entries(axes: Axes | np.ndarray) -> tuple[list[Handle], list[str]]:
    """The legend handles and labels of ``axes`` (one, or an array of them), each label once."""
    handles: list[Handle] = []
    labels: list[str] = []
    for ax in [axes] if isinstance(axes, Axes) else axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    return handles, labels


def _legend_right(
    ax: Axes, handles: Sequence[Handle] | None = None, labels: Sequence[str] | None = None, **kw: Any
) -> None:
    """The legend of ``ax`` outside it, to its right."""
    if handles is None or labels is None:
        handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, **kw)


def _legend_below(fig: Figure, handles: Sequence[Handle], labels: Sequence[str], **kw: Any) -> None:
    """One legend for the whole figure, below its axes, in as many columns as fit its width."""
    if not handles:
        return
    col = (max(len(s) for s in labels) * 0.62 * _LEGEND_PT + 40.0) / 72.0  # one entry's width [in]
    ncol = int(np.clip(int(0.95 * fig.get_figwidth() / col), 1, len(handles)))
    # matplotlib's stub of Figure.legend omits the tuples of artists that HandlerTuple draws as one entry.
    fig.legend(handles, labels, loc="outside lower center", ncol=ncol, frameon=False, **kw)  # type: ignore[call-overload]


def _along(res: VariantResult) -> np.ndarray:
    """Abscissa of a variant's points in every figure along the path (``res.along``): x or s [m]."""
    return res.along[0]


def _xlabel(res: VariantResult) -> str:
    """The abscissa of plots along the path: x on a line along x (the paper's), u on a path that turns,
    else the path length s (which is u there)."""
    at = res.along[1]
    if at == "x":
        return "platform x [m]"
    if at == "s":
        return "path length s from the first point [m]"
    radius = 1e3 * res.variant.manipulator.platform_radius
    return f"place u along the path [m]: length in (x, y, R·φ), R = {radius:.3g} mm"


def _xaxis(ax: Axes, res: VariantResult, label: bool = True, phi: bool = True) -> None:
    """The abscissa of ``ax`` along the path: its label (``label``), and where the path turns (``phi``) a
    top axis giving φ at the ticks of u, since u alone does not say how far the platform has turned."""
    if label:
        ax.set_xlabel(_xlabel(res))
    if phi and res.along[1] == "u":
        u, deg = res.along[0], np.degrees(res.poses[:, 2])
        digits = int(np.clip(1 - np.floor(np.log10(np.ptp(deg))), 0, 3))  # 0 for a turn of 10° or more
        top = ax.secondary_xaxis("top")
        top.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{float(np.interp(v, u, deg)):.{digits}f}"))
        top.set_xlabel("platform φ [°]")


def _shade(ax: Axes, x: np.ndarray, mask: np.ndarray, color: str, label: str | None = None) -> None:
    """Shade the runs of consecutive points where ``mask`` holds (half a step either side)."""
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return
    dx = np.median(np.abs(np.diff(x))) if len(x) > 1 else 0.001
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    for j, (a, b) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        lo, hi = sorted((x[a], x[b - 1]))
        ax.axvspan(lo - dx / 2, hi + dx / 2, color=color, alpha=0.12, lw=0, label=label if j == 0 else None)


#: Legend entry of the points where no rails keep a variant's constraints.
INFEASIBLE = "infeasible (constraints)"


def _shade_singular(ax: Axes, res: VariantResult) -> None:
    """Shade the near-singular points of a variant along the trajectory, and (grey, legend entry
    ``infeasible (constraints)``) the points where no rails keep its constraints."""
    _shade(ax, _along(res), res.singular, SINGULAR, NEAR_SINGULAR)
    if res.feasible is not None:
        _shade(ax, _along(res), ~res.feasible, "#555555", INFEASIBLE)
