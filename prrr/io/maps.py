"""What ``prrr workspace`` writes: ``workspace.csv``, ``summary.json``, ``workspace.md`` and the map figures.

Only writes: the maps come computed (:class:`prrr.study.workspace.WorkspaceMaps`).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import NullFormatter

from prrr.config.experiment import resolved_settings
from prrr.config.workspace import WorkspaceSpec
from prrr.core.constraints import CONSTRAINT_NAMES, Constraints
from prrr.core.geometry import Manipulator
from prrr.errors import PrrrError
from prrr.io.drawing import DPI, _PlainLog
from prrr.io.tables import fmt, versions, write_summary
from prrr.study.workspace import Areas, PoseMap, WorkspaceMaps, areas

__all__ = [
    "MAP_COLUMNS",
    "map_rows",
    "write_map_csv",
    "map_areas",
    "map_summary",
    "path_margins",
    "map_markdown",
    "write_map_figures",
    "write_maps",
    "load_map_summary",
]

MAP_COLUMNS = (
    "variant", "x", "y", "phi", "reachable",
    "rho1", "rho2", "rho3", "tau1", "tau2", "tau3", "f1", "f2", "f3",
    "objective", "cond_jx", "feasible",
)  # fmt: skip
"""``workspace.csv``'s columns: x, y [m], phi [rad], reachable and feasible 0/1, rho [m], tau [N·m],
f [N] (empty for a leg without a rail), objective [N²·m²], cond_jx (unit-free). Every cell after
``reachable`` is empty where the pose is unreachable; the numbers are empty (and ``feasible`` 0) where it
is reachable but the optimiser found no rails that reach it; ``feasible`` is 0 with the numbers of the
least-violating rails found where those break a constraint of the variant."""


def map_rows(m: PoseMap, redundant: np.ndarray) -> list[list[Any]]:
    """The rows of one variant (see :data:`MAP_COLUMNS`); ``redundant`` is its rail mask, shape (3,) bool."""
    rows = []
    for g in range(len(m.poses)):
        x, y, phi = m.poses[g]
        row: list[Any] = [m.name, float(x), float(y), float(phi), bool(m.reachable[g])]
        if not m.reachable[g]:
            rows.append(row + [None] * (len(MAP_COLUMNS) - len(row)))
            continue
        row += [float(v) for v in m.rho[g]] + [float(v) for v in m.tau[g]]
        row += [float(m.force[g, i]) if redundant[i] else None for i in range(3)]
        row += [float(m.objective[g]), float(m.cond[g]), bool(m.feasible[g])]
        rows.append(row)
    return rows


def write_map_csv(path: Path, maps: WorkspaceMaps) -> None:
    """``workspace.csv``: one row per variant and grid pose (orientation, then y, then x)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(MAP_COLUMNS)
    for v, m in zip(maps.experiment.variants, maps.maps, strict=True):
        for row in map_rows(m, v.manipulator.redundant_mask):
            writer.writerow([fmt(c) for c in row])
    path.write_text(buf.getvalue(), encoding="utf-8")


def _grid(maps: WorkspaceMaps) -> WorkspaceSpec:
    """The grid of the maps (their experiment's ``workspace:`` section, which every map has)."""
    if maps.experiment.workspace is None:
        raise ValueError(f"{maps.experiment.name}: workspace maps of an experiment without a workspace: section")
    return maps.experiment.workspace


def map_areas(maps: WorkspaceMaps) -> dict[str, list[Areas]]:
    """Per variant name, its :class:`~prrr.study.workspace.Areas` at each orientation; ``within_torque`` by the
    variant's ``constraints.torque_max`` where it has one."""
    exp, spec = maps.experiment, _grid(maps)
    return {
        m.name: areas(m, spec, exp.thresholds.cond_max, v.constraints.torque_max)
        for v, m in zip(exp.variants, maps.maps, strict=True)
    }


def _limits(constraints: Constraints) -> dict[str, Any]:
    """The constraints a variant keeps, by name (:data:`prrr.core.constraints.CONSTRAINT_NAMES`; only those set)."""
    return {
        k: list(v) if isinstance(v, tuple) else v
        for k in CONSTRAINT_NAMES
        if (v := getattr(constraints, k)) is not None
    }


def _reference(maps: WorkspaceMaps) -> str | None:
    """The name of the first variant without a rail (the 3-RRR the ratios refer to), or None."""
    return next((v.name for v in maps.experiment.variants if not v.manipulator.dokr), None)


def path_margins(maps: WorkspaceMaps) -> dict[str, dict[str, Any]] | None:
    """Where the study's path sits in each variant's map (None when the file has no ``trajectory:``).

    Each path point is compared with the map at the grid orientation nearest its own φ. Per variant
    name: ``points`` on the path, how many have a reachable / singularity-free nearest grid pose, and
    ``margin`` [m], the least distance from a path point to a grid pose of its orientation that is not
    singularity-free (inf when there is none); ``phi_deg``: the grid orientations used.
    """
    exp, spec = maps.experiment, _grid(maps)
    if not (isinstance(exp.raw, dict) and "trajectory" in exp.raw):
        return None
    path = exp.poses()
    which = np.argmin(np.abs(np.asarray(spec.phi)[None, :] - path[:, 2:3]), axis=1)
    x, y = spec.axis("x"), spec.axis("y")
    ix = np.clip(np.rint((path[:, 0] - x[0]) / spec.step).astype(int), 0, len(x) - 1)
    iy = np.clip(np.rint((path[:, 1] - y[0]) / spec.step).astype(int), 0, len(y) - 1)
    out = {}
    for m in maps.maps:
        poses = m.poses.reshape(spec.shape + (3,))
        reach = m.reachable.reshape(spec.shape)
        free = m.singularity_free(exp.thresholds.cond_max).reshape(spec.shape)
        margin = math.inf
        for i in np.unique(which):
            other = poses[i][~free[i]][:, :2]
            mine = path[which == i]
            if other.size:
                d = np.hypot(mine[:, None, 0] - other[None, :, 0], mine[:, None, 1] - other[None, :, 1])
                margin = min(margin, float(d.min()))
        out[m.name] = {
            "points": len(path),
            "phi_deg": [math.degrees(spec.phi[i]) for i in np.unique(which)],
            "reachable_nearest": int(reach[which, iy, ix].sum()),
            "singularity_free_nearest": int(free[which, iy, ix].sum()),
            "margin": margin,
        }
    return out


def _on_border(flags: np.ndarray) -> np.ndarray:
    """``flags`` (n_phi, ny, nx) on the grid's outer rows and columns only."""
    border = np.zeros(flags.shape[1:], dtype=bool)
    border[[0, -1], :] = True
    border[:, [0, -1]] = True
    return flags & border


def map_summary(maps: WorkspaceMaps) -> dict[str, Any]:
    """``summary.json`` of a map: settings, versions, grid, per variant its constraints, counts and areas [m²]."""
    exp, spec = maps.experiment, _grid(maps)
    n_phi, ny, nx = spec.shape
    all_areas = map_areas(maps)
    variants = {}
    for v, m in zip(exp.variants, maps.maps, strict=True):
        infeasible = m.found & ~m.feasible
        binding = {k: int(np.sum(m.binding[infeasible] == k)) for k in CONSTRAINT_NAMES}
        variants[m.name] = {
            "constraints": _limits(v.constraints),
            "poses": len(m.poses),
            "reachable_poses": int(m.reachable.sum()),
            "found_poses": int(m.found.sum()),
            "feasible_poses": int(m.feasible.sum()),
            "infeasible_poses": int(infeasible.sum()),
            "binding_constraints": {k: n for k, n in binding.items() if n},
            "singularity_free_poses": int(m.singularity_free(exp.thresholds.cond_max).sum()),
            "near_singular_poses": int(m.near_singular.sum()),
            "reachable_on_border": int(_on_border(m.reachable.reshape(spec.shape)).sum()),
            "evaluations": m.evaluations,
            "areas": [
                {"phi_deg": math.degrees(phi), **a._asdict()}
                for phi, a in zip(spec.phi, all_areas[m.name], strict=True)
            ],
        }
    return {
        "experiment": exp.name,
        "kind": "workspace",
        "settings": resolved_settings(exp),
        "workspace": {
            "x": list(spec.x),
            "y": list(spec.y),
            "step": spec.step,
            "phi_deg": [math.degrees(p) for p in spec.phi],
            "nx": nx,
            "ny": ny,
            "cell_area": spec.cell_area,
        },
        "reference_variant": _reference(maps),
        "path": path_margins(maps),
        "versions": versions(),
        "variants": variants,
    }


def _ratio(a: float | None, b: float | None) -> str:
    return "—" if a is None or not b else f"{a / b:.3f}"


def _torque_text(limit: float | tuple[float, ...] | None) -> str:
    """A variant's ``torque_max`` [N·m]: each value once (— without one)."""
    if limit is None:
        return "—"
    return ", ".join(f"{t:g}" for t in dict.fromkeys(limit if isinstance(limit, tuple) else (limit,)))


def map_markdown(maps: WorkspaceMaps) -> str:
    """``workspace.md``: the areas [m²] per variant and orientation (within its ``constraints.torque_max``
    too, when some variant has one), and their ratios to the 3-RRR."""
    exp, spec = maps.experiment, _grid(maps)
    all_areas = map_areas(maps)
    ref = _reference(maps)
    n_phi, ny, nx = spec.shape
    limits = {v.name: v.constraints.torque_max for v in exp.variants}
    torque = any(t is not None for t in limits.values())
    lines = [
        f"# Workspace maps of {exp.name}",
        "",
        f"Grid: x in [{spec.x[0]:g}, {spec.x[1]:g}] m, y in [{spec.y[0]:g}, {spec.y[1]:g}] m, step {spec.step:g} m "
        f"({nx} × {ny} poses, each standing for {spec.cell_area:.3g} m²). Singularity-free: feasible (every "
        f"constraint of the variant kept) with cond J_x ≤ {exp.thresholds.cond_max:g} at the optimal rails. "
        f"Ratios are to {ref or '(no 3-RRR variant)'}.",
        "",
    ]
    if torque:
        lines += [
            "Within torque_max: singularity-free with every |τ_i| ≤ the variant's constraints.torque_max [N·m] ("
            + "; ".join(f"{name}: {_torque_text(t)}" for name, t in limits.items())
            + ").",
            "",
        ]
    torque_head = " within torque_max [m²] |" if torque else ""
    for i, phi in enumerate(spec.phi):
        lines += [
            f"## φ = {math.degrees(phi):g}°",
            "",
            f"| variant | reachable [m²] | singularity-free [m²] |{torque_head} reachable / 3-RRR | "
            "singularity-free / 3-RRR |",
            "|---|---|---|" + ("---|" if torque else "") + "---|---|",
        ]
        base = all_areas[ref][i] if ref else None
        for m in maps.maps:
            a = all_areas[m.name][i]
            cell = "" if not torque else (" — |" if a.within_torque is None else f" {a.within_torque:.5f} |")
            lines.append(
                f"| {m.name} | {a.reachable:.5f} | {a.singularity_free:.5f} |{cell} "
                f"{_ratio(a.reachable, base and base.reachable)} | "
                f"{_ratio(a.singularity_free, base and base.singularity_free)} |"
            )
        lines.append("")
    return "\n".join(lines)


#: The colours of a region map: reachable only, and singularity-free.
REGION_COLOURS = ("#f4d9a8", "#9cc3e6")
BASE_COLOUR = "#555555"
PATH_COLOUR = "#d62728"


def _decorate(ax: Axes, maps: WorkspaceMaps, manip: Manipulator) -> None:
    tri = np.vstack([manip.base_points, manip.base_points[:1]])
    ax.plot(tri[:, 0], tri[:, 1], color=BASE_COLOUR, lw=0.8)
    if _has_path(maps):
        p = maps.experiment.poses()
        ax.plot(p[:, 0], p[:, 1], color=PATH_COLOUR, lw=1.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _has_path(maps: WorkspaceMaps) -> bool:
    exp = maps.experiment
    return isinstance(exp.raw, dict) and "trajectory" in exp.raw


def _legend(fig: Figure, maps: WorkspaceMaps, regions: bool = False) -> None:
    """The figure's legend below its panels: the regions' colours (``regions``), the base and the path."""
    handles: list[Artist] = []
    labels: list[str] = []
    if regions:
        cond = maps.experiment.thresholds.cond_max
        handles += [Patch(color=c) for c in REGION_COLOURS]
        labels += ["reachable, not singularity-free", f"singularity-free with the optimal rails (cond J_x ≤ {cond:g})"]
    handles.append(Line2D([], [], color=BASE_COLOUR, lw=0.8))
    labels.append("base triangle")
    if _has_path(maps):
        handles.append(Line2D([], [], color=PATH_COLOUR, lw=1.5))
        labels.append("study's path")
    fig.legend(handles, labels, loc="outside lower center", ncol=len(handles), frameon=False, fontsize=8)


def _new(width: float, height: float) -> Figure:
    """A figure of ``width`` × ``height`` inches at the saving resolution, laid out by constrained layout
    (which keeps each panel's labels clear of its neighbours and places the colour bars and legend)."""
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _regions_figure(maps: WorkspaceMaps, i: int, title: str) -> Figure:
    """Reachable and singularity-free regions of every variant at the i-th grid orientation."""
    exp, spec = maps.experiment, _grid(maps)
    x, y = spec.axis("x"), spec.axis("y")
    fig = _new(3.2 * len(maps.maps), 3.8)
    axes = fig.subplots(1, len(maps.maps), squeeze=False)[0]
    for ax, m, v in zip(axes, maps.maps, exp.variants, strict=True):
        free = m.singularity_free(exp.thresholds.cond_max)
        region = (m.reachable.astype(float) + free).reshape(spec.shape)[i]
        ax.contourf(x, y, region, levels=[0.5, 1.5, 2.5], colors=list(REGION_COLOURS))
        _decorate(ax, maps, v.manipulator)
        ax.set_title(v.name, fontsize=9)
    _legend(fig, maps, regions=True)
    fig.suptitle(f"{title}: reachable and singularity-free workspaces", fontsize=9)
    return fig


def _torque_figure(maps: WorkspaceMaps, i: int, title: str) -> Figure:
    """The revolute torque norm of every variant at the i-th grid orientation, on one log colour scale."""
    exp, spec = maps.experiment, _grid(maps)
    x, y = spec.axis("x"), spec.axis("y")
    norms = [np.linalg.norm(m.tau, axis=-1) for m in maps.maps]
    positive = np.concatenate([n[np.isfinite(n) & (n > 0)] for n in norms])
    norm = LogNorm(positive.min(), positive.max()) if positive.size and positive.max() > positive.min() else None
    fig = _new(3.2 * len(maps.maps) + 1.0, 3.8)
    axes = fig.subplots(1, len(maps.maps), squeeze=False)[0]
    mesh = None
    for ax, n, v in zip(axes, norms, exp.variants, strict=True):
        mesh = ax.pcolormesh(x, y, n.reshape(spec.shape)[i], norm=norm, cmap="viridis", shading="nearest")
        _decorate(ax, maps, v.manipulator)
        ax.set_title(v.name, fontsize=9)
    if mesh is not None and norm is not None:
        bar = fig.colorbar(mesh, ax=axes.tolist(), label="‖τ‖ [N·m] (log)", shrink=0.8)
        bar.ax.yaxis.set_major_formatter(_PlainLog())
        bar.ax.yaxis.set_minor_formatter(NullFormatter())
    _legend(fig, maps)
    fig.suptitle(f"{title}: revolute torque norm at the optimal rails", fontsize=9)
    return fig


def _rails_figure(maps: WorkspaceMaps, i: int, title: str) -> Figure | None:
    """The optimal rail positions of every variant with rails at the i-th grid orientation (None without one)."""
    exp, spec = maps.experiment, _grid(maps)
    x, y = spec.axis("x"), spec.axis("y")
    rails = [(m, v) for m, v in zip(maps.maps, exp.variants, strict=True) if v.manipulator.dokr]
    if not rails:
        return None
    fig = _new(9.6, 3.0 * len(rails) + 0.5)
    axes = fig.subplots(len(rails), 3, squeeze=False)
    for row, (m, v) in zip(axes, rails, strict=True):
        manip = v.manipulator
        for leg, ax in enumerate(row):
            if not manip.redundant_mask[leg]:
                ax.set_axis_off()
                continue
            lo, hi = manip.rail_limits[leg]
            rho = m.rho[:, leg].reshape(spec.shape)[i]
            mesh = ax.pcolormesh(x, y, rho, vmin=lo, vmax=hi, cmap="coolwarm", shading="nearest")
            _decorate(ax, maps, manip)
            ax.set_title(f"{v.name}: ρ{leg + 1} [m]", fontsize=9)
            fig.colorbar(mesh, ax=ax, shrink=0.8)
    _legend(fig, maps)
    fig.suptitle(f"{title}: optimal rail positions", fontsize=9)
    return fig


def write_map_figures(maps: WorkspaceMaps, folder: Path) -> list[Path]:
    """Per orientation: ``workspace_regions``, ``workspace_torque`` (shared log scale) and ``workspace_rails``."""
    spec = _grid(maps)
    paths = []
    for i, phi in enumerate(spec.phi):
        tag = "" if len(spec.phi) == 1 else f"_phi{math.degrees(phi):g}"
        title = f"φ = {math.degrees(phi):g}°"
        paths.append(_save(_regions_figure(maps, i, title), folder / f"workspace_regions{tag}.png"))
        paths.append(_save(_torque_figure(maps, i, title), folder / f"workspace_torque{tag}.png"))
        rails = _rails_figure(maps, i, title)
        if rails is not None:
            paths.append(_save(rails, folder / f"workspace_rails{tag}.png"))
    return paths


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    return path


def load_map_summary(folder: Path) -> dict[str, Any]:
    """The ``summary.json`` of a ``prrr workspace`` folder (PrrrError when it is missing or not one)."""
    path = Path(folder) / "summary.json"
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise PrrrError(f"{folder}: not a complete workspace results folder ({exc})") from None
    if not isinstance(summary, dict) or summary.get("kind") != "workspace":
        raise PrrrError(f"{path}: not the summary of a prrr workspace run")
    return summary


def write_maps(maps: WorkspaceMaps, folder: Path, figures: bool = True) -> None:
    """Everything ``prrr workspace`` writes into ``folder``."""
    write_map_csv(folder / "workspace.csv", maps)
    write_summary(folder / "summary.json", map_summary(maps))
    (folder / "workspace.md").write_text(map_markdown(maps), encoding="utf-8")
    if figures:
        write_map_figures(maps, folder)
