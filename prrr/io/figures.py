"""Figures of a study (PNG, matplotlib's Agg backend): the paper's Figs. 2–6 and what it lacked.

Every figure is named and titled after the variants it shows (``fig5_optimised_torques_<variants>.png``:
``1dokr`` for the paper's 1-DOKR, ``2_3dokr`` for its 2- and 3-DOKR, the names joined by ``_``
otherwise), whatever variants an experiment has. A variant has the same colour in every figure, video
and experiment (:func:`prrr.io.style.variant_colour`), a leg's torque and rail its leg's colour
(:data:`prrr.io.style.LEG_COLOURS`), and red marks near-singular points. Each legend explains every
mark of its figure and lies outside the axes; log axes are labelled with plain numbers (1, 10, 100).
Along the path the abscissa is x on a line along x (the paper's), u where the path turns (with φ at its
ticks on a top axis: :meth:`prrr.core.trajectory.Trajectory.places`), else the path length s. A timed
study (``trajectory.timing``) also has the figures of :mod:`prrr.io.timed_figures` (fig10, fig11, and
fig12 under ``profile: time_optimal``); the shared drawing is :mod:`prrr.io.drawing`'s.

Each figure has a builder (``*_figure(...) -> Figure | None``, None when the study has nothing to show)
and a writer (``fig_*(..., path) -> Path | None``); :func:`draw_figures` gives the built figures with
their file names, :func:`write_figures` writes them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, NamedTuple

import matplotlib
import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.legend_handler import HandlerTuple
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from prrr.core.singularity import TYPE_II
from prrr.core.workspace import workspace_grid
from prrr.io.drawing import (
    COLORS,
    NEAR_SINGULAR,
    STYLE,
    Handle,
    _along,
    _entries,
    _legend_below,
    _legend_right,
    _log,
    _new,
    _save,
    _shade,
    _shade_singular,
    _styled,
    _suptitle,
    _title,
    _xaxis,
)
from prrr.io.names import figure_tag, slug
from prrr.io.style import LEG_COLOURS, SINGULAR, variant_colour
from prrr.io.timed_figures import (
    DYNAMIC_TORQUES,
    FASTEST,
    RAIL_SPEEDS,
    dynamic_torques_figure,
    fastest_figure,
    fastest_variants,
    rail_speeds_figure,
    timed_variants,
)
from prrr.study.results import StudyResult, TradeoffRow, VariantResult

__all__ = [
    "write_figures",
    "write_variant_figures",
    "write_figure",
    "figure_names",
    "draw_figures",
    "Drawn",
    "COLORS",
]


class Drawn(NamedTuple):
    """A built figure and the file name :func:`write_figures` gives it."""

    name: str
    figure: Figure


# --------------------------------------------------------------------------------------------------
# The figures
# --------------------------------------------------------------------------------------------------


def _workspace_variants(study: StudyResult) -> list[VariantResult]:
    """The variants whose workspace fig2 shows: all but the path-continuous repeats of a redundancy set."""
    shown = [r for r in study.variants if r.variant.optimizer.entry.per_pose or not r.variant.manipulator.dokr]
    return shown or list(study.variants)


@_styled
def workspace_figure(study: StudyResult) -> Figure | None:
    """Constant-orientation workspace with the Type II locus and the trajectory (paper's Fig. 2), per
    variant: the rails at ρ = 0 for the 3-RRR, at their median along the trajectory otherwise. The axes
    cover every reachable point of :func:`prrr.core.workspace.workspace_grid`, the base and the trajectory."""
    shown = _workspace_variants(study)
    if not shown:
        return None
    ncol = min(4, len(shown))
    nrow = -(-len(shown) // ncol)
    fig = _new(max(3.3 * ncol, 5.0), 3.3 * nrow + 0.9)
    axes = fig.subplots(nrow, ncol, squeeze=False, sharex=True, sharey=True)
    lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
    any_sing = any_rail = False
    for ax, res in zip(axes.flat, shown, strict=False):
        manip = res.variant.manipulator
        rho = np.median(res.rho, axis=0)
        grid = workspace_grid(manip, float(res.poses[0, 2]), rho, resolution=241)
        ax.contourf(grid.x, grid.y, grid.reachable.astype(float), levels=[0.5, 1.5], colors=["#dce8f7"])
        det = np.nan_to_num(grid.det, nan=0.0)
        if grid.reachable.any():
            ax.contour(
                grid.x, grid.y, np.where(grid.reachable, det, np.nan), levels=[0.0], colors=SINGULAR, linewidths=1.2
            )
            Y, X = np.meshgrid(grid.y, grid.x, indexing="ij")
            lo = np.minimum(lo, [X[grid.reachable].min(), Y[grid.reachable].min()])
            hi = np.maximum(hi, [X[grid.reachable].max(), Y[grid.reachable].max()])
        base = manip.base_points
        tri = np.vstack([base, base[:1]])
        ax.plot(tri[:, 0], tri[:, 1], color="#777777", lw=0.8)
        ends = [base]
        for i in manip.redundant_index:
            seg = base[i] + np.outer(manip.rail_limits[i], manip.rail_directions[i])
            ax.plot(seg[:, 0], seg[:, 1], color=LEG_COLOURS[i], lw=5, alpha=0.35, solid_capstyle="butt")
            ends.append(seg)
            any_rail = True
        ax.plot(res.poses[:, 0], res.poses[:, 1], color="#111111", lw=2.0)
        sing = res.indicators.kind == TYPE_II
        if sing.any():
            ax.plot(res.poses[sing, 0], res.poses[sing, 1], "o", ms=2.5, color=SINGULAR)
            any_sing = True
        A = manip.rail_points(rho)
        for i in range(3):
            ax.plot(A[i, 0], A[i, 1], "s", ms=5, color=LEG_COLOURS[i], mec="#222222", mew=0.6)
        pts = np.concatenate([*ends, A, res.poses[:, :2]])
        lo, hi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        what = "rails at ρ = 0" if not manip.dokr else "rails at their median ρ"
        _title(ax, f"{res.variant.name} ({what})")
    for ax in axes.flat[len(shown) :]:
        ax.set_visible(False)
    pad = 0.03 * float(np.max(hi - lo))
    axes[0, 0].set_xlim(lo[0] - pad, hi[0] + pad)
    axes[0, 0].set_ylim(lo[1] - pad, hi[1] + pad)
    poses = shown[0].poses
    first = " (the first point's)" if np.ptp(poses[:, 2]) > 0 else ""
    _suptitle(fig, f"Constant-orientation workspace at φ = {np.degrees(poses[0, 2]):.3g}°{first}")
    square = lambda c: Line2D([], [], ls="", marker="s", ms=5, color=c, mec="#222222", mew=0.6)  # noqa: E731
    named: list[Artist] = [
        Patch(color="#dce8f7", label="workspace (all three legs reach)"),
        Line2D([], [], color=SINGULAR, lw=1.2, label="Type II singularity locus"),
        Line2D([], [], color="#111111", lw=2.0, label="trajectory"),
        Line2D([], [], color="#777777", lw=0.8, label="base triangle O1 O2 O3"),
    ]
    handles: list[Handle] = [*named, tuple(square(c) for c in LEG_COLOURS)]
    labels = [str(h.get_label()) for h in named] + [r"rail points $A_i = O_i + \rho_i\,u_i$ (legs 1, 2, 3)"]
    if any_rail:
        handles.append(tuple(Line2D([], [], color=c, lw=5, alpha=0.35) for c in LEG_COLOURS))
        labels.append("rail travel (redundant legs)")
    if any_sing:
        handles.append(Line2D([], [], ls="", marker="o", ms=2.5, color=SINGULAR))
        labels.append("near-singular points (Type II)")
    _legend_below(fig, handles, labels, handler_map={tuple: HandlerTuple(ndivide=None)})
    return fig


def _torques(ax: Axes, res: VariantResult, log: bool = False) -> None:
    x = _along(res)
    for i in range(3):
        y = np.abs(res.efforts.tau[:, i]) if log else res.efforts.tau[:, i]
        ax.plot(x, y, color=COLORS[f"tau{i + 1}"], lw=1.4, label=f"τ{i + 1}")
    _shade_singular(ax, res)
    if log:
        _log(ax)
    _xaxis(ax, res)
    ax.set_ylabel("|actuator torque| [N·m]" if log else "actuator torque [N·m]")


@_styled
def nonredundant_figure(res: VariantResult) -> Figure:
    """A non-redundant variant's torques along the trajectory (paper's Fig. 3), linear and log."""
    fig = _new(9, 3.8)
    axes = fig.subplots(1, 2)
    _torques(axes[0], res)
    _torques(axes[1], res, log=True)
    _title(axes[0], f"{res.variant.name}: actuator torques")
    _title(axes[1], f"{res.variant.name}: |actuator torques|, log scale")
    _legend_below(fig, *_entries(axes))
    return fig


@_styled
def rails_figure(study: StudyResult) -> Figure | None:
    """Optimal rail positions along the trajectory per redundant variant (paper's Fig. 4)."""
    red = [r for r in study.variants if r.variant.manipulator.dokr]
    if not red:
        return None
    fig = _new(7.5, 1.9 * len(red) + 0.6)
    axes = fig.subplots(len(red), 1, sharex=True, squeeze=False)
    for ax, res in zip(axes[:, 0], red, strict=True):
        manip = res.variant.manipulator
        for i in manip.redundant_index:
            ax.plot(_along(res), res.rho[:, i], ".-", ms=2.5, lw=0.6, label=f"ρ{i + 1}", color=COLORS[f"tau{i + 1}"])
        _shade_singular(ax, res)
        lo, hi = manip.rho_lower.min(), manip.rho_upper.max()
        ax.set_ylim(lo - 0.05 * (hi - lo + 1e-9), hi + 0.05 * (hi - lo + 1e-9))
        ax.set_ylabel("rail position [m]")
        _title(ax, f"{res.variant.name} ({res.variant.optimizer.method})")
        _legend_right(ax, frameon=False)
    _xaxis(axes[0, 0], red[0], label=False)
    _xaxis(axes[-1, 0], red[-1], phi=False)
    return fig


def _reference(study: StudyResult) -> VariantResult | None:
    """The non-redundant variant that optimised torques are compared with (None when there is none)."""
    return next((r for r in study.variants if not r.variant.manipulator.dokr), None)


@_styled
def optimised_figure(study: StudyResult, names: list[str]) -> Figure | None:
    """Optimised torques of redundant variants against the non-redundant one (paper's Figs. 5 and 6)."""
    by_name = {r.variant.name: r for r in study.variants}
    chosen = [by_name[n] for n in names if n in by_name]
    if not chosen:
        return None
    ref = _reference(study)
    fig = _new(max(4.6 * len(chosen), 5.5), 3.9)
    axes = fig.subplots(1, len(chosen), squeeze=False)
    for ax, res in zip(axes[0], chosen, strict=True):
        if ref is not None:
            ax.plot(
                _along(ref), ref.torque_norm, color=variant_colour(ref.variant.name), alpha=0.5, lw=1.2,
                label=f"{ref.variant.name}: ‖τ‖",
            )  # fmt: skip
        for i in range(3):
            ax.plot(
                _along(res), np.abs(res.efforts.tau[:, i]), color=COLORS[f"tau{i + 1}"], lw=1.3, label=f"|τ{i + 1}|"
            )
        _shade_singular(ax, res)
        _log(ax)
        _xaxis(ax, res)
        ax.set_ylabel("|actuator torque| [N·m]")
        versus = f" vs {ref.variant.name}" if ref is not None else ""
        _title(ax, f"{res.variant.name}: optimised torques{versus}")
    _legend_below(fig, *_entries(axes))
    return fig


@_styled
def comparison_figure(study: StudyResult) -> Figure:
    """Torque norm of every variant along the trajectory, log axis, near-singular points marked."""
    fig = _new(8.5, 4)
    ax = fig.subplots()
    marked = False
    for res in study.variants:
        x, tn = _along(res), res.torque_norm
        color = variant_colour(res.variant.name)
        ax.plot(x, tn, lw=1.5, color=color, label=res.variant.name)
        sing = res.singular
        if sing.any():
            ax.plot(x[sing], tn[sing], "x", ms=3.5, color=color)
            marked = True
    _log(ax)
    _xaxis(ax, res)
    ax.set_ylabel("‖τ‖ over the revolute actuators [N·m]")
    _title(ax, "Torque norm along the trajectory")
    handles, labels = ax.get_legend_handles_labels()
    if marked:
        handles.append(Line2D([], [], ls="", marker="x", ms=3.5, color="#444444"))
        labels.append(f"{NEAR_SINGULAR} point")
    _legend_right(ax, handles, labels)
    return fig


@_styled
def sim_figure(res: VariantResult) -> Figure | None:
    """Analytic vs MuJoCo efforts along the trajectory for one variant (static check, replay, dynamics)."""
    st, rp, dyn = res.sim.static, res.sim.replay, res.sim.dynamics
    if st is None and rp is None and dyn is None:
        return None
    x = _along(res)
    fig = _new(9.5, 4.6)
    axes = fig.subplots(1, 2)
    for i in range(3):
        c = COLORS[f"tau{i + 1}"]
        axes[0].plot(x, res.efforts.tau[:, i], color=c, lw=2.2, alpha=0.45, label=f"τ{i + 1} analytic")
        if st is not None:
            axes[0].plot(x, st.tau[:, i], "--", color=c, lw=1.0, label=f"τ{i + 1} MuJoCo static")
        if rp is not None:
            axes[0].plot(x, rp.replay.tau[:, i], ":", color="k", lw=0.9, label="τ MuJoCo replay" if i == 0 else None)
        if dyn is not None:
            axes[0].plot(x, dyn.tau[:, i], "-.", color=c, lw=0.9, label=f"τ{i + 1} with inertia")
    if rp is not None:
        _shade(axes[0], x, rp.off_line, "#ff7f0e", "replay left the trajectory")
    _xaxis(axes[0], res)
    axes[0].set_ylabel("actuator torque [N·m]")
    _title(axes[0], f"{res.variant.name}: analytic vs MuJoCo")
    if st is not None:
        axes[1].plot(x, np.maximum(st.error, 1e-17), color="#1f77b4", lw=1.2, label="static check / max(1,|e|)")
        axes[1].axhline(st.tolerance, color="#1f77b4", ls="--", lw=0.8, label="static check tolerance")
    if rp is not None:
        rel = np.maximum(rp.rel_error, 1e-17)
        axes[1].plot(x, rel, color="#ff7f0e", lw=1.2, label="replay (relative, reached configuration)")
        axes[1].axhline(rp.tolerance, color="#ff7f0e", ls="--", lw=0.8, label="replay tolerance")
    if dyn is not None:
        d = np.maximum(dyn.difference, 1e-17)
        axes[1].plot(x, d, color="#2ca02c", lw=1.2, label="|τ with inertia − τ static| [N·m]")
    _log(axes[1])
    _shade_singular(axes[1], res)
    _xaxis(axes[1], res)
    axes[1].set_ylabel("difference")
    _title(axes[1], "MuJoCo vs analytic")
    _legend_below(fig, *_entries(axes))
    return fig


def _path_pairs(study: StudyResult) -> list[dict[str, VariantResult]]:
    """Per redundancy set with a path-continuous variant and another: {method: variant result}."""
    by_legs: dict[tuple[int, ...], dict[str, VariantResult]] = {}
    for res in study.variants:
        legs = res.variant.manipulator.redundant_legs
        if legs:
            by_legs.setdefault(legs, {})[res.variant.optimizer.method] = res
    schedules = [d for d in by_legs.values() if not all(r.variant.optimizer.entry.per_pose for r in d.values())]
    return [d for d in schedules if len(d) > 1]


@_styled
def path_figure(study: StudyResult) -> Figure | None:
    """Per-point vs path-continuous schedules: rails and torque norm along the trajectory."""
    pairs = _path_pairs(study)
    if not pairs:
        return None
    fig = _new(11, 2.7 * len(pairs) + 0.6)
    axes = fig.subplots(len(pairs), 2, squeeze=False)
    for row, d in enumerate(pairs):
        for res in d.values():
            ls, z = (":", 2.5) if res.variant.optimizer.entry.per_pose else ("-", 2.0)  # the dotted per-point on top
            x = _along(res)
            for i in res.variant.manipulator.redundant_index:
                axes[row, 0].plot(
                    x,
                    res.rho[:, i],
                    ls,
                    color=COLORS[f"tau{i + 1}"],
                    lw=1.2,
                    zorder=z,
                    label=f"ρ{i + 1} {res.variant.name}",
                )
            color = variant_colour(res.variant.name)
            axes[row, 1].plot(x, res.torque_norm, ls, color=color, lw=1.3, zorder=z, label=res.variant.name)
        axes[row, 0].set_ylabel("rail position [m]")
        axes[row, 1].set_ylabel("‖τ‖ [N·m]")
        _log(axes[row, 1])
        _legend_right(axes[row, 0], fontsize=7)
        _legend_right(axes[row, 1], fontsize=7)
    for top, bottom in zip(axes[0], axes[-1], strict=True):
        _xaxis(top, res, label=False)
        _xaxis(bottom, res, phi=False)
    _suptitle(fig, "Per-point optimum (dotted) vs path-continuous schedule (solid)")
    return fig


def _peak_torque(row: TradeoffRow) -> float:
    return row.peak_torque_norm


def _mean_torque(row: TradeoffRow) -> float:
    return row.mean_torque_norm


@_styled
def tradeoff_figure(study: StudyResult) -> Figure | None:
    """Peak and mean torque norm of the path-continuous schedule against the rail-step bound."""
    rows = [r for r in study.variants if r.tradeoff]
    if not rows:
        return None
    fig = _new(9.5, 4.0)
    axes = fig.subplots(1, 2)
    unbounded = False
    for res in rows:
        tradeoff = res.tradeoff or ()
        pts = [t for t in tradeoff if t.max_rail_step > 0 and np.isfinite(t.max_rail_step)]
        steps = np.array([t.max_rail_step for t in pts]) * 1e3
        color = variant_colour(res.variant.name)
        for ax, value in zip(axes, (_peak_torque, _mean_torque), strict=True):
            ax.plot(steps, [value(t) for t in pts], "o-", color=color, lw=1.3, ms=4, label=res.variant.name)
            free = next((value(t) for t in tradeoff if not np.isfinite(t.max_rail_step)), None)
            if free is not None:
                ax.axhline(free, color=color, ls=":", lw=1.0)
                unbounded = True
    for ax, what in zip(axes, ("peak", "mean"), strict=True):
        _log(ax, "x")
        _log(ax, "y")
        ax.set_xlabel("max rail step between points [mm]")
        ax.set_ylabel(f"{what} ‖τ‖ along the trajectory [N·m]")
        _title(ax, f"{what.capitalize()} torque vs rail-step bound")
    handles, labels = _entries(axes)
    if unbounded:
        handles.append(Line2D([], [], color="#444444", ls=":", lw=1.0))
        labels.append("dotted: the same variant without a rail-step bound")
    _legend_below(fig, handles, labels)
    return fig


# --------------------------------------------------------------------------------------------------
# Writers, and the plan of a study's figures
# --------------------------------------------------------------------------------------------------


def fig_workspace(study: StudyResult, path: Path) -> Path | None:
    return _save(workspace_figure(study), path)


def fig_nonredundant(res: VariantResult, path: Path) -> Path | None:
    return _save(nonredundant_figure(res), path)


def fig_rails(study: StudyResult, path: Path) -> Path | None:
    return _save(rails_figure(study), path)


def fig_optimised(study: StudyResult, names: list[str], path: Path) -> Path | None:
    return _save(optimised_figure(study, names), path)


def fig_comparison(study: StudyResult, path: Path) -> Path | None:
    return _save(comparison_figure(study), path)


def fig_sim(res: VariantResult, path: Path) -> Path | None:
    return _save(sim_figure(res), path)


def fig_path(study: StudyResult, path: Path) -> Path | None:
    return _save(path_figure(study), path)


def fig_tradeoff(study: StudyResult, path: Path) -> Path | None:
    return _save(tradeoff_figure(study), path)


def fig_dynamic_torques(study: StudyResult, path: Path) -> Path | None:
    return _save(dynamic_torques_figure(study), path)


def fig_rail_speeds(study: StudyResult, path: Path) -> Path | None:
    return _save(rail_speeds_figure(study), path)


def fig_fastest(study: StudyResult, path: Path) -> Path | None:
    return _save(fastest_figure(study), path)


#: One figure of a study: (file name, writer, builder, the builder's arguments).
_Entry = tuple[str, Callable[..., Path | None], Callable[..., Figure | None], tuple[Any, ...]]


def _plan(study: StudyResult) -> list[_Entry]:
    """(file name, writer, builder, arguments) of every figure a study may have, in writing order."""
    plan: list[_Entry] = [("fig2_workspace.png", fig_workspace, workspace_figure, (study,))]
    ref = _reference(study)
    if ref is not None:
        plan.append(("fig3_nonredundant_torques.png", fig_nonredundant, nonredundant_figure, (ref,)))
    plan.append(("fig4_rail_positions.png", fig_rails, rails_figure, (study,)))
    red = [r.variant.name for r in study.variants if r.variant.manipulator.dokr and r.variant.optimizer.entry.per_pose]
    for number, names in ((5, red[:1]), (6, red[1:])):
        if names:
            name = f"fig{number}_optimised_torques_{figure_tag(names)}.png"
            plan.append((name, fig_optimised, optimised_figure, (study, names)))
    plan.append(("fig7_torque_norm_comparison.png", fig_comparison, comparison_figure, (study,)))
    plan.append(("fig8_path_vs_per_point.png", fig_path, path_figure, (study,)))
    plan.append(("fig9_path_tradeoff.png", fig_tradeoff, tradeoff_figure, (study,)))
    if timed_variants(study):
        plan.append((DYNAMIC_TORQUES, fig_dynamic_torques, dynamic_torques_figure, (study,)))
        plan.append((RAIL_SPEEDS, fig_rail_speeds, rail_speeds_figure, (study,)))
    if fastest_variants(study):
        plan.append((FASTEST, fig_fastest, fastest_figure, (study,)))
    for res in study.variants:
        plan += _variant_plan(res)
    return plan


def _variant_plan(res: VariantResult) -> list[_Entry]:
    """The figures of one variant alone (its MuJoCo checks), the last entries of :func:`_plan`."""
    return [(f"mujoco_{slug(res.variant.name)}.png", fig_sim, sim_figure, (res,))]


def draw_figures(study: StudyResult) -> Iterator[Drawn]:
    """The figures :func:`write_figures` writes, built one at a time and laid out (drawn on Agg)."""
    for name, _, build, args in _plan(study):
        fig = build(*args)
        if fig is not None:
            with matplotlib.rc_context(STYLE):
                fig.canvas.draw()
            yield Drawn(name, fig)


def write_figures(study: StudyResult, folder: Path, variants: bool = True) -> list[Path]:
    """Write every figure of a study into ``folder``; returns the paths written.

    Args:
        variants: also each variant's own figures (False: those :func:`write_variant_figures` writes are
            left to it, e.g. by the worker that ran the variant).
    """
    out = [write_figure(study, folder, name) for name in figure_names(study, variants)]
    return [p for p in out if p is not None]


def figure_names(study: StudyResult, variants: bool = True) -> list[str]:
    """The file names :func:`write_figures` may write, in its order (a figure with nothing to show is
    not written); ``variants=False`` leaves out each variant's own figures."""
    own = set() if variants else {entry[0] for res in study.variants for entry in _variant_plan(res)}
    return [name for name, *_ in _plan(study) if name not in own]


def write_figure(study: StudyResult, folder: Path, name: str) -> Path | None:
    """Write the figure ``name`` of :func:`figure_names` into ``folder`` (one task of a parallel run)."""
    for entry_name, write, _, args in _plan(study):
        if entry_name == name:
            return write(*args, Path(folder) / name)
    raise KeyError(f"no figure {name!r} in this study")


def write_variant_figures(res: VariantResult, folder: Path) -> list[Path]:
    """Write the figures of one variant alone (a :class:`prrr.study.results.VariantResult`) into ``folder``:
    the same files, bytes and names as :func:`write_figures` writes for it."""
    out = [write(*args, Path(folder) / name) for name, write, _, args in _variant_plan(res)]
    return [p for p in out if p is not None]
