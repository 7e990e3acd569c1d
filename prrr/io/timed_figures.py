"""Figures of a timed study (``trajectory.timing``): what inertia adds to the efforts, how fast the rails
move, and (``profile: time_optimal``) how fast each variant can go.

Drawn only where the experiment is timed (every :class:`prrr.study.results.VariantResult` has ``timed``),
so an untimed study's figures are those of :mod:`prrr.io.figures` alone. They keep its conventions
(:mod:`prrr.io.drawing`): the abscissa along the path (x, s or u: :attr:`VariantResult.along`), a
variant's colour, a leg's colour, near-singular and infeasible stretches shaded, legends outside the
axes, and a log axis where the values span more than :data:`prrr.io.sweep_figures.LOG_SPAN`. The fastest
traversal's figure (:func:`fastest_figure`) is drawn where some variant has one
(:attr:`VariantResult.fastest`), the variants without a traversal included.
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
    _shade,
    _shade_singular,
    _styled,
    _suptitle,
    _title,
    _wrap,
    _xaxis,
)
from prrr.io.style import variant_colour
from prrr.io.sweep_figures import scale_of
from prrr.optim.time_optimal import LIMIT_NAMES, NoTraversal, TimeOptimal
from prrr.study.results import StudyResult, VariantResult
from prrr.study.timed import TimedAnalysis

__all__ = [
    "dynamic_torques_figure",
    "rail_speeds_figure",
    "fastest_figure",
    "fastest_limits",
    "fastest_variants",
    "timed_variants",
    "DYNAMIC_TORQUES",
    "RAIL_SPEEDS",
    "FASTEST",
    "BINDING_MARKS",
    "NO_TRAVERSAL",
    "REST_SPEED",
]

#: File names of the figures (the numbers follow :mod:`prrr.io.figures`' fig2 … fig9).
DYNAMIC_TORQUES = "fig10_static_vs_dynamic_torques.png"
RAIL_SPEEDS = "fig11_rail_speeds.png"
FASTEST = "fig12_fastest.png"
#: Rail speeds below this are drawn as a rail at rest (a gap on a log axis): the cubic through a rail
#: that keeps its place moves it by round-off alone (1e-15 m/s) [m/s].
REST_SPEED = 1e-3
#: Line styles: the quasi-static efforts dashed, those with inertia solid.
_STATIC, _MOVING = "--", "-"
#: How the fastest traversal marks the samples where a limit binds: (marker, colour) by limit name
#: (:data:`prrr.optim.time_optimal.LIMIT_NAMES`); neither a leg's colour nor the singular red.
BINDING_MARKS = {
    "torque_max": ("o", "#6a3d9a"),
    "rail_force_max": ("s", "#b15928"),
    "rail_accel_max": ("^", "#c79a00"),
    "rail_speed_max": ("v", "#17becf"),
    "speed_max": ("D", "#444444"),
    "corner": ("X", "#000000"),
}
#: Colour of the stretch where a variant has no traversal (even at rest a limit breaks there).
NO_TRAVERSAL = "#2166ac"
#: Line styles of the fastest traversal: its profile ṡ, its maximum-velocity curve, the smoothed schedule's ṡ.
_PROFILE, _CEILING, _SMOOTHED = "-", "--", ":"
#: Keeps a limit's name, value and unit on one line of a wrapped title (textwrap breaks at ASCII spaces only).
_NBSP = "\N{NO-BREAK SPACE}"
#: The limits of a fastest traversal as the suptitle names them: (key, unit, only with rails).
_LIMIT_UNITS = (
    ("torque_max", "N·m", False),
    ("rail_force_max", "N", True),
    ("rail_speed_max", "m/s", True),
    ("rail_accel_max", "m/s²", True),
)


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


def fastest_variants(study: StudyResult) -> list[VariantResult]:
    """The variants with a fastest traversal (:attr:`VariantResult.fastest`: all under ``time_optimal``)."""
    return [r for r in study.variants if r.fastest is not None]


def _seconds(profile: TimeOptimal) -> str:
    """The least time of a profile in a title: ``0.3418 s``, or ``no traversal``."""
    return "no traversal" if profile.min_time is None else f"{profile.min_time:.4g} s"


def _stretch(res: VariantResult, stop: NoTraversal) -> tuple[float, float]:
    """The abscissa (``res.along``) [m] of a no-traversal stretch's ends, given as places u."""
    x = res.along[0]
    lo, hi = np.interp([stop.from_s, stop.to_s], res.places, x)
    return float(min(lo, hi)), float(max(lo, hi))


def _stop_text(res: VariantResult, stop: NoTraversal) -> str:
    """Where and why a traversal does not exist: ``torque_max breaks at rest, x = 0.386–0.419 m``."""
    lo, hi = _stretch(res, stop)
    where = f"{res.along[1]} = {lo:.3f} m" if lo == hi else f"{res.along[1]} = {lo:.3f}–{hi:.3f} m"
    return f"{stop.limit} breaks at rest, {where}".replace(" = ", "\N{NO-BREAK SPACE}=\N{NO-BREAK SPACE}")


def _mark_binding(ax: Axes, x: np.ndarray, profile: TimeOptimal) -> None:
    """The samples of ``profile`` where a limit binds, on its ṡ: one marker and colour per limit name."""
    for name in LIMIT_NAMES:
        at = profile.binding == name
        if at.any():
            marker, colour = BINDING_MARKS[name]
            ax.plot(x[at], profile.s_dot[at], ls="none", marker=marker, ms=2.2, mfc=colour, mec=colour, label=name)


def _fastest_panel(ax: Axes, res: VariantResult) -> list[str]:
    """One variant's fastest traversal against its maximum-velocity curve; returns the binding limits drawn."""
    fast = res.fastest
    assert fast is not None
    x, colour, profile = res.along[0], variant_colour(res.variant.name), fast.profile
    ax.plot(x, profile.s_dot_max, _CEILING, color=colour, lw=1.1, alpha=0.55)
    title = f"{res.variant.name}: {_seconds(profile)}"
    if profile.no_traversal is None:
        _mark_binding(ax, x, profile)
        # over the marks, so that its colour shows where a limit binds all along
        ax.plot(x, profile.s_dot, _PROFILE, color=colour, lw=1.2, label=res.variant.name)
    else:
        ax.plot([], [], _PROFILE, color=colour, lw=1.2, label=res.variant.name)
        mask = (res.places >= profile.no_traversal.from_s) & (res.places <= profile.no_traversal.to_s)
        _shade(ax, x, mask, NO_TRAVERSAL, "no traversal (a limit breaks even at rest)")
        ax.text(
            0.5,
            0.96,
            _wrap(f"no traversal: {_stop_text(res, profile.no_traversal)}", 2.6, 8.0),
            transform=ax.transAxes,
            ha="center",
            va="top",
            fontsize=8.0,
            bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": NO_TRAVERSAL, "alpha": 0.9},
        )
    smoothed = fast.smoothed
    if smoothed is not None:
        if smoothed.no_traversal is None:
            ax.plot(x, smoothed.s_dot, _SMOOTHED, color=colour, lw=1.4)
            title += f"; smoothed {_seconds(smoothed)}"
        else:
            title += f"; smoothed: no traversal ({_stop_text(res, smoothed.no_traversal)})"
    _shade_singular(ax, res)
    ax.set_xlim(float(np.min(x)), float(np.max(x)))
    ax.set_ylim(bottom=0.0)
    _xaxis(ax, res)
    ax.set_ylabel("speed along the path ṡ [m/s]")
    _title(ax, title)
    return sorted({str(b) for b in profile.binding if b})


def _limit_value(values: set[tuple[float, ...]]) -> str:
    """A per-leg limit of every variant as a suptitle says it: ``20`` (all legs alike), ``(20, 20, 15)``, or
    several such joined by ``or`` where the variants differ."""
    said = [f"{v[0]:g}" if len(set(v)) == 1 else "(" + ", ".join(f"{e:g}" for e in v) + ")" for v in sorted(values)]
    return " or ".join(said)


def fastest_limits(study: StudyResult) -> str:
    """The limits the variants' fastest traversals keep, read from their constraints (rails' limits from the
    variants with rails) and the timing's ``speed_max``: ``torque_max 20 N·m, rail_force_max 150 N, …``."""
    shown = fastest_variants(study)
    parts = []
    for key, unit, rails in _LIMIT_UNITS:
        values = {
            tuple(float(e) for e in np.broadcast_to(np.asarray(v, dtype=float), (3,)))
            for r in shown
            if (v := getattr(r.variant.constraints, key)) is not None and (r.variant.manipulator.dokr or not rails)
        }
        if values:
            parts.append(f"{key}{_NBSP}{_limit_value(values)}{_NBSP}{unit}")
    timing = study.experiment.timing
    if timing is not None and timing.speed_max is not None:
        parts.append(f"speed_max{_NBSP}{timing.speed_max:g}{_NBSP}m/s")
    return ", ".join(parts)


@_styled
def fastest_figure(study: StudyResult) -> Figure | None:
    """Each variant's fastest traversal from rest to rest (``time_optimal``): ṡ along the path (solid)
    under its maximum-velocity curve (dashed), the samples where a limit binds marked by limit, the
    smoothed schedule's ṡ (dotted) beside a per-point one's, the stretch without a traversal shaded;
    one panel per variant. None where no variant has a fastest traversal."""
    shown = fastest_variants(study)
    if not shown:
        return None
    fig, axes = _grid(len(shown), 3.8, 3.0)
    bound: set[str] = set()
    for ax, res in zip(axes.flat, shown, strict=False):
        bound.update(_fastest_panel(ax, res))
    _suptitle(
        fig,
        "Fastest traversal from rest to rest: the speed ṡ along the path against the maximum-velocity curve "
        f"(efforts with inertia), under {fastest_limits(study)}",
    )
    lines = ["solid: fastest ṡ", "dashed: maximum-velocity curve (each point's own limits)"]
    handles, labels = _entries(axes)
    grey = "#444444"
    style: list[Handle] = [Line2D([], [], color=grey, ls=_PROFILE, lw=1.5), Line2D([], [], color=grey, ls=_CEILING)]
    if any(r.fastest is not None and r.fastest.smoothed is not None and r.fastest.smoothed.min_time for r in shown):
        style.append(Line2D([], [], color=grey, ls=_SMOOTHED, lw=1.4))
        lines.append("dotted: smoothed schedule's ṡ")
    binding = [n for n in LIMIT_NAMES if n in bound]
    names = set(study.names)
    # the variants, then the shaded stretches, then the limits in LIMIT_NAMES' order
    order = [i for i, lab in enumerate(labels) if lab in names]
    order += [i for i, lab in enumerate(labels) if lab not in names and lab not in binding]
    order += [labels.index(n) for n in binding]
    handles, labels = [handles[i] for i in order], [labels[i] for i in order]
    labels = [f"binds: {lab}" if lab in binding else lab for lab in labels]
    _legend_below(fig, style + handles, lines + labels)
    return fig
