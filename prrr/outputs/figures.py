"""Figures of a study (PNG, matplotlib's Agg backend): the paper's Figs. 2–6 and what it lacked."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from prrr.workspace import workspace_grid  # noqa: E402

__all__ = ["write_figures", "COLORS"]

COLORS = {"tau1": "#1f77b4", "tau2": "#d62728", "tau3": "#2ca02c"}
VARIANT_COLORS = ["#222222", "#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf"]
DPI = 150


def _style() -> None:
    plt.rcParams.update(
        {
            "figure.dpi": DPI,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "font.size": 9,
            "legend.fontsize": 8,
            "svg.hashsalt": "prrr",
        }
    )


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    return path


def _shade(ax, x: np.ndarray, mask: np.ndarray, color: str, label: str | None = None) -> None:
    """Shade the runs of consecutive points where ``mask`` holds (half a step either side)."""
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return
    dx = np.median(np.diff(x)) if len(x) > 1 else 0.001
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    for j, (a, b) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        ax.axvspan(x[a] - dx / 2, x[b - 1] + dx / 2, color=color, alpha=0.12, lw=0, label=label if j == 0 else None)


def _xlabel(res) -> str:
    """The abscissa of plots along the path: x on a line along x (the paper's), else the path length s."""
    return "platform x [m]" if res.along[1] == "x" else "path length s from the first point [m]"


def _shade_singular(ax, res) -> None:
    """Shade the near-singular points of a variant along the line."""
    _shade(ax, res.along[0], res.singular, "#d62728")


def _torques(ax, res, title: str, log: bool = False) -> None:
    x = res.along[0]
    for i in range(3):
        y = np.abs(res.efforts.tau[:, i]) if log else res.efforts.tau[:, i]
        ax.plot(x, y, color=COLORS[f"tau{i + 1}"], lw=1.4, label=f"τ{i + 1}" + (" (abs)" if log else ""))
    _shade_singular(ax, res)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel(_xlabel(res))
    ax.set_ylabel("|actuator torque| [N·m]" if log else "actuator torque [N·m]")
    ax.set_title(title)
    ax.legend(loc="upper left")


def fig_workspace(study, path: Path) -> Path:
    """Constant-orientation workspace with the Type II locus and the line (paper's Fig. 2), per variant."""
    shown = [r for r in study.variants if r.variant.optimizer.method != "path" or not r.variant.manipulator.dokr][:4]
    fig, axes = plt.subplots(1, len(shown), figsize=(3.3 * len(shown), 3.4), squeeze=False)
    for ax, res in zip(axes[0], shown, strict=True):
        manip = res.variant.manipulator
        mid = len(res.poses) // 2
        rho = np.median(res.rho, axis=0)
        phi0 = float(res.poses[0, 2])
        grid = workspace_grid(manip, phi0, rho, resolution=241)
        ax.contourf(grid.x, grid.y, grid.reachable.astype(float), levels=[0.5, 1.5], colors=["#e8f0fa"])
        det = np.nan_to_num(grid.det, nan=0.0)
        ax.contour(
            grid.x, grid.y, np.where(grid.reachable, det, np.nan), levels=[0.0], colors="#d62728", linewidths=1.2
        )
        tri = np.vstack([manip.base_points, manip.base_points[:1]])
        ax.plot(tri[:, 0], tri[:, 1], color="#555555", lw=0.8)
        ax.plot(res.poses[:, 0], res.poses[:, 1], color="#222222", lw=2.0)
        sing = res.indicators.kind == 2
        ax.plot(res.poses[sing, 0], res.poses[sing, 1], "o", ms=2.5, color="#d62728")
        A = manip.rail_points(rho)
        ax.plot(A[:, 0], A[:, 1], "s", ms=4, color="#1f77b4")
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        what = "ρ = 0" if not manip.dokr else "median optimal ρ"
        ax.set_title(f"{res.variant.name} ({what})", fontsize=9)
        del mid
    poses = study.variants[0].poses
    at = f" at φ = {np.degrees(poses[0, 2]):.3g}° (the first point's)" if np.ptp(poses[:, 2]) > 0 else ""
    fig.suptitle(
        f"Constant-orientation workspace{at} (blue), Type II singularity locus (red), trajectory (black)", fontsize=9
    )
    return _save(fig, path)


def fig_nonredundant(res, path: Path) -> Path:
    """3-RRR torques along the line (paper's Fig. 3), linear and log."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    _torques(axes[0], res, f"{res.variant.name}: actuator torques")
    _torques(axes[1], res, f"{res.variant.name}: |torques|, log scale", log=True)
    return _save(fig, path)


def fig_rails(study, path: Path) -> Path | None:
    """Optimal rail positions along the line per redundant variant (paper's Fig. 4)."""
    red = [r for r in study.variants if r.variant.manipulator.dokr]
    if not red:
        return None
    fig, axes = plt.subplots(len(red), 1, figsize=(7, 1.9 * len(red) + 0.6), sharex=True, squeeze=False)
    for ax, res in zip(axes[:, 0], red, strict=True):
        manip = res.variant.manipulator
        for i in manip.redundant_index:
            ax.plot(res.along[0], res.rho[:, i], ".-", ms=2.5, lw=0.6, label=f"ρ{i + 1}", color=COLORS[f"tau{i + 1}"])
        lo, hi = manip.rho_lower.min(), manip.rho_upper.max()
        ax.set_ylim(lo - 0.05 * (hi - lo + 1e-9), hi + 0.05 * (hi - lo + 1e-9))
        ax.set_ylabel("rail position [m]")
        ax.set_title(f"{res.variant.name} ({res.variant.optimizer.method})", fontsize=9)
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    axes[-1, 0].set_xlabel(_xlabel(res))
    return _save(fig, path)


def fig_optimised(study, names: list[str], path: Path) -> Path | None:
    """Optimised torques of redundant variants against the 3-RRR (paper's Figs. 5 and 6)."""
    by_name = {r.variant.name: r for r in study.variants}
    chosen = [by_name[n] for n in names if n in by_name]
    ref = next((r for r in study.variants if not r.variant.manipulator.dokr), None)
    if not chosen:
        return None
    fig, axes = plt.subplots(1, len(chosen), figsize=(4.6 * len(chosen), 3.4), squeeze=False)
    for ax, res in zip(axes[0], chosen, strict=True):
        x = res.along[0]
        if ref is not None:
            ax.plot(
                ref.along[0],
                np.linalg.norm(ref.efforts.tau, axis=1),
                color="#999999",
                lw=1.2,
                label=f"{ref.variant.name} ‖τ‖",
            )
        for i in range(3):
            ax.plot(x, np.abs(res.efforts.tau[:, i]), color=COLORS[f"tau{i + 1}"], lw=1.3, label=f"|τ{i + 1}|")
        _shade_singular(ax, res)
        ax.set_yscale("log")
        ax.set_xlabel(_xlabel(res))
        ax.set_ylabel("|actuator torque| [N·m]")
        ax.set_title(f"{res.variant.name}: optimised torques vs {ref.variant.name if ref else ''}", fontsize=9)
        ax.legend(loc="upper left", ncol=2)
    return _save(fig, path)


def fig_comparison(study, path: Path) -> Path:
    """Torque norm of every variant along the line, log axis, near-singular points marked."""
    fig, ax = plt.subplots(figsize=(7.5, 4))
    for j, res in enumerate(study.variants):
        x = res.along[0]
        tn = res.torque_norm
        color = VARIANT_COLORS[j % len(VARIANT_COLORS)]
        ax.plot(x, tn, lw=1.5, color=color, label=res.variant.name)
        sing = res.singular
        if sing.any():
            ax.plot(x[sing], tn[sing], "x", ms=3.5, color=color)
    ax.set_yscale("log")
    ax.set_xlabel(_xlabel(res))
    ax.set_ylabel("‖τ‖ over the revolute actuators [N·m]")
    ax.set_title("Torque norm along the path (× marks near-singular points)")
    ax.legend(loc="upper left", ncol=2)
    return _save(fig, path)


def fig_sim(res, path: Path) -> Path | None:
    """Analytic vs MuJoCo efforts along the line for one variant (static check, replay, dynamics)."""
    st, rp, dyn = res.sim.static, res.sim.replay, res.sim.dynamics
    if st is None and rp is None and dyn is None:
        return None
    x = res.along[0]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for i in range(3):
        c = COLORS[f"tau{i + 1}"]
        axes[0].plot(x, res.efforts.tau[:, i], color=c, lw=2.2, alpha=0.45, label=f"τ{i + 1} analytic")
        if st is not None:
            axes[0].plot(x, st.tau[:, i], "--", color=c, lw=1.0, label=f"τ{i + 1} MuJoCo static")
        if rp is not None:
            axes[0].plot(x, rp.replay.tau[:, i], ":", color="k", lw=0.9, label="MuJoCo replay" if i == 0 else None)
        if dyn is not None:
            axes[0].plot(x, dyn.tau[:, i], "-.", color=c, lw=0.9, label=f"τ{i + 1} with inertia")
    if rp is not None:
        _shade(axes[0], x, rp.off_line, "#ff7f0e", "replay left the line")
    axes[0].set_xlabel(_xlabel(res))
    axes[0].set_ylabel("actuator torque [N·m]")
    axes[0].set_title(f"{res.variant.name}: analytic vs MuJoCo", fontsize=9)
    axes[0].legend(loc="best", ncol=2, fontsize=6)
    if st is not None:
        axes[1].semilogy(x, np.maximum(st.error, 1e-17), color="#1f77b4", lw=1.2, label="static check / max(1,|e|)")
        axes[1].axhline(st.tolerance, color="#1f77b4", ls="--", lw=0.8)
    if rp is not None:
        rel = np.maximum(rp.rel_error, 1e-17)
        axes[1].semilogy(x, rel, color="#ff7f0e", lw=1.2, label="replay (relative, reached configuration)")
        axes[1].axhline(rp.tolerance, color="#ff7f0e", ls="--", lw=0.8)
    if dyn is not None:
        d = np.maximum(dyn.difference, 1e-17)
        axes[1].semilogy(x, d, color="#2ca02c", lw=1.2, label="|τ with inertia − τ static| [N·m]")
    _shade_singular(axes[1], res)
    axes[1].set_xlabel(_xlabel(res))
    axes[1].set_ylabel("difference")
    axes[1].set_title("MuJoCo vs analytic (dashed: tolerances)", fontsize=9)
    axes[1].legend(loc="best", fontsize=7)
    return _save(fig, path)


def fig_path(study, path: Path) -> Path | None:
    """Per-point GA vs path-continuous schedules: rails and torque norm along the line."""
    by_legs: dict[tuple, dict[str, object]] = {}
    for res in study.variants:
        legs = res.variant.manipulator.redundant_legs
        if legs:
            by_legs.setdefault(legs, {})[res.variant.optimizer.method] = res
    pairs = [(legs, d) for legs, d in by_legs.items() if "path" in d and len(d) > 1]
    if not pairs:
        return None
    fig, axes = plt.subplots(len(pairs), 2, figsize=(10, 2.6 * len(pairs) + 0.4), squeeze=False)
    for row, (_legs, d) in enumerate(pairs):
        for method, res in d.items():
            ls = "-" if method == "path" else ":"
            x = res.along[0]
            for i in res.variant.manipulator.redundant_index:
                axes[row, 0].plot(
                    x, res.rho[:, i], ls, color=COLORS[f"tau{i + 1}"], lw=1.2, label=f"ρ{i + 1} {res.variant.name}"
                )
            axes[row, 1].plot(x, res.torque_norm, ls, lw=1.3, label=res.variant.name)
        axes[row, 0].set_ylabel("rail position [m]")
        axes[row, 1].set_ylabel("‖τ‖ [N·m]")
        axes[row, 1].set_yscale("log")
        axes[row, 0].legend(fontsize=6, ncol=2)
        axes[row, 1].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel(_xlabel(res))
    fig.suptitle("Per-point optimum (dotted) vs path-continuous schedule (solid)", fontsize=9)
    return _save(fig, path)


def fig_tradeoff(study, path: Path) -> Path | None:
    """Peak and mean torque norm of the path-continuous schedule against the rail-step bound."""
    rows = [r for r in study.variants if r.tradeoff]
    if not rows:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for j, res in enumerate(rows):
        pts = [t for t in res.tradeoff if t["max_rail_step"] > 0 and np.isfinite(t["max_rail_step"])]
        steps = np.array([t["max_rail_step"] for t in pts]) * 1e3
        color = VARIANT_COLORS[(j + 1) % len(VARIANT_COLORS)]
        for ax, key in zip(axes, ("peak_torque_norm", "mean_torque_norm"), strict=True):
            ax.plot(steps, [t[key] for t in pts], "o-", color=color, lw=1.3, ms=4, label=res.variant.name)
            free = next((t[key] for t in res.tradeoff if not np.isfinite(t["max_rail_step"])), None)
            if free is not None:
                ax.axhline(free, color=color, ls=":", lw=1.0)
    for ax, what in zip(axes, ("peak", "mean"), strict=True):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("max rail step between points [mm]")
        ax.set_ylabel(f"{what} ‖τ‖ along the line [N·m]")
        ax.set_title(f"{what.capitalize()} torque vs rail-step bound (dotted: unbounded)", fontsize=9)
        ax.legend(fontsize=7)
    return _save(fig, path)


def write_figures(study, folder: Path) -> list[Path]:
    """Write every figure of a study into ``folder``; returns the paths written."""
    _style()
    folder = Path(folder)
    out: list[Path | None] = [fig_workspace(study, folder / "fig2_workspace.png")]
    ref = next((r for r in study.variants if not r.variant.manipulator.dokr), None)
    if ref is not None:
        out.append(fig_nonredundant(ref, folder / "fig3_nonredundant_torques.png"))
    out.append(fig_rails(study, folder / "fig4_rail_positions.png"))
    red_ga = [
        r.variant.name for r in study.variants if r.variant.manipulator.dokr and r.variant.optimizer.method != "path"
    ]
    out.append(fig_optimised(study, red_ga[:1], folder / "fig5_optimised_torques_1dokr.png"))
    out.append(fig_optimised(study, red_ga[1:3], folder / "fig6_optimised_torques_2_3dokr.png"))
    out.append(fig_comparison(study, folder / "fig7_torque_norm_comparison.png"))
    out.append(fig_path(study, folder / "fig8_path_vs_per_point.png"))
    out.append(fig_tradeoff(study, folder / "fig9_path_tradeoff.png"))
    for res in study.variants:
        slug = res.variant.name.replace(" ", "_").replace("/", "_")
        out.append(fig_sim(res, folder / f"mujoco_{slug}.png"))
    return [p for p in out if p is not None]
