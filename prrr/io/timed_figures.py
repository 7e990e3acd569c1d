"""Figures of a timed study (``trajectory.timing``): what inertia adds to the efforts, and how fast the rails move.

Drawn only where the experiment is timed (every :class:`prrr.study.results.VariantResult` has ``timed``),
so an untimed study's figures are those of :mod:`prrr.io.figures` alone. They keep its conventions
(:mod:`prrr.io.drawing`): the abscissa along the path (x, s or u: :attr:`VariantResult.along`), a
variant's colour, a leg's colour, near-singular and infeasible stretches shaded, legends outside the
axes, and a log axis where the values span more than :data:`prrr.io.sweep_figures.LOG_SPAN`.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from prrr.io.drawing import (
    COLORS,
    Handle,
    _entries,
    _legend_below,
    _log,
    _new,
    _shade_singular,
    _styled,
    _suptitle,
    _title,
    _xaxis,
)
from prrr.io.style import variant_colour
from prrr.io.sweep_figures import scale_of
from prrr.study.results import StudyResult, VariantResult
from prrr.study.timed import TimedAnalysis

__all__ = [
    "dynamic_torques_figure",
    "rail_speeds_figure",
    "timed_variants",
    "DYNAMIC_TORQUES",
    "RAIL_SPEEDS",
    "REST_SPEED",
]

#: File names of the figures (the numbers follow :mod:`prrr.io.figures`' fig2 … fig9).
DYNAMIC_TORQUES = "fig10_static_vs_dynamic_torques.png"
RAIL_SPEEDS = "fig11_rail_speeds.png"
#: Rail speeds below this are drawn as a rail at rest (a gap on a log axis): the cubic through a rail
#: that keeps its place moves it by round-off alone (1e-15 m/s) [m/s].
REST_SPEED = 1e-3
#: Line styles: the quasi-static efforts dashed, those with inertia solid.
_STATIC, _MOVING = "--", "-"


def timed_variants(study: StudyResult) -> list[tuple[VariantResult, TimedAnalysis]]:
    """The variants with a timed analysis, each with it (all of a timed study, none of an untimed one)."""
    return [(r, r.timed) for r in study.variants if r.timed is not None]


def _grid(count: int, width: float, height: float) -> tuple[Figure, np.ndarray]:
    """A figure of ``count`` panels, at most three a row, each ``width`` × ``height`` inches."""
    ncol = min(3, count)
    nrow = -(-count // ncol)
    fig = _new(max(width * ncol, 6.0), height * nrow + 1.1)
    axes = fig.subplots(nrow, ncol, squeeze=False)
    for ax in axes.flat[count:]:
        ax.set_visible(False)
    return fig, axes


def _moving(speed: np.ndarray) -> np.ndarray:
    """``speed`` with a rail at rest (below :data:`REST_SPEED`) as NaN: a gap in the line."""
    return np.where(speed >= REST_SPEED, speed, np.nan)


def _num(value: float) -> str:
    """A torque in a title: three digits, whole numbers from 1000 up (31700, not 3.17e+04)."""
    return f"{value:.0f}" if abs(value) >= 1000 else f"{value:.3g}"


def _scale(axes: np.ndarray, values: list[np.ndarray]) -> None:
    """One y scale for the shown panels: log where the values span decades (shared), else each linear."""
    if scale_of(np.concatenate([v.ravel() for v in values])).kind == "log":
        for ax in axes.flat:
            if ax.get_visible():
                _log(ax)


def _style_entries(static: str, moving: str) -> tuple[list[Handle], list[str]]:
    """Neutral legend entries of the two line styles."""
    grey = "#444444"
    handles: list[Handle] = [Line2D([], [], color=grey, ls=_STATIC, lw=1.2), Line2D([], [], color=grey, ls=_MOVING)]
    return handles, [static, moving]


@_styled
def dynamic_torques_figure(study: StudyResult) -> Figure | None:
    """‖τ‖ quasi-static (dashed) and with inertia (solid) along the path, one panel per variant; None
    where the study is not timed."""
    shown = timed_variants(study)
    if not shown:
        return None
    fig, axes = _grid(len(shown), 3.6, 2.9)
    values = []
    for ax, (res, timed) in zip(axes.flat, shown, strict=False):
        x, colour = res.along[0], variant_colour(res.variant.name)
        static, moving = res.torque_norm, timed.torque_norm
        ax.plot(x, static, _STATIC, color=colour, lw=1.2, alpha=0.7)
        ax.plot(x, moving, _MOVING, color=colour, lw=1.4, label=res.variant.name)
        _shade_singular(ax, res)
        values += [static, moving]
        _xaxis(ax, res)
        ax.set_ylabel("‖τ‖ [N·m]")
        _title(ax, f"{res.variant.name}: peak {_num(np.nanmax(static))} N·m static, {_num(np.nanmax(moving))} moving")
    _scale(axes, values)
    duration = float(np.ptp(shown[0][1].motion.t))
    _suptitle(fig, f"Torque norm along the path: quasi-static against moving in {duration:.3g} s (with inertia)")
    style, words = _style_entries("dashed: quasi-static ‖τ‖ (no inertia)", "solid: ‖τ‖ with inertia, moving")
    handles, labels = _entries(axes)
    _legend_below(fig, style + handles, words + labels)
    return fig


def _rail_speeds(ax: Axes, res: VariantResult, timed: TimedAnalysis) -> list[np.ndarray]:
    """|ρ̇_i| of the variant's redundant rails against the place; returns the values drawn."""
    x, drawn = res.along[0], []
    for i in res.variant.manipulator.redundant_index:
        speed = _moving(np.abs(timed.rates.rho_dot[:, i]))
        ax.plot(x, speed, color=COLORS[f"tau{i + 1}"], lw=1.3, label=f"|ρ̇{i + 1}| (rail {i + 1})")
        drawn.append(speed)
    limit = res.variant.constraints.rail_speed_max
    if limit is not None:
        bound = np.broadcast_to(np.asarray(limit, dtype=float), (3,))
        for j, i in enumerate(res.variant.manipulator.redundant_index):
            ax.axhline(
                bound[i],
                color=COLORS[f"tau{i + 1}"],
                ls=":",
                lw=1.0,
                label="dotted: rail_speed_max" if j == 0 else None,
            )
        drawn.append(bound[list(res.variant.manipulator.redundant_index)])
    _shade_singular(ax, res)
    ax.set_xlim(float(np.min(x)), float(np.max(x)))  # the whole path, where the rails rest too
    _xaxis(ax, res)
    ax.set_ylabel("rail speed [m/s]")
    _title(ax, f"{res.variant.name} ({res.variant.optimizer.method})")
    return drawn


@_styled
def rail_speeds_figure(study: StudyResult) -> Figure | None:
    """The rails' speeds |ρ̇_i| along the path, one panel per redundant variant; None where the study is
    not timed or has no rail."""
    shown = [(r, t) for r, t in timed_variants(study) if r.variant.manipulator.dokr]
    if not shown:
        return None
    fig, axes = _grid(len(shown), 3.6, 2.7)
    values = [v for ax, (res, timed) in zip(axes.flat, shown, strict=False) for v in _rail_speeds(ax, res, timed)]
    _scale(axes, values)
    _suptitle(fig, f"Rail speeds along the path, moving (gaps: a rail at rest, below {1e3 * REST_SPEED:g} mm/s)")
    _legend_below(fig, *_entries(axes))
    return fig
