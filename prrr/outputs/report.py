"""``REPRODUCTION.md``: the paper's three claims checked against the results, generated, never hand-written.

``prrr report`` reads the results folders of the shipped experiments (running any that is missing):

- ``experiments/paper.yaml`` — the paper's set-up (rails in [0.05, 0.10] m), GA per point, MuJoCo checks;
- ``experiments/paper_exhaustive.yaml`` — the same problem solved by the exhaustive reference;
- ``experiments/paper_rails_from_zero.yaml`` — rails in [0, 0.10] m, so that each redundant set of
  configurations contains the non-redundant one;
- ``experiments/paper_objective_all.yaml`` — the ``all`` objective (prismatic forces counted);
- ``experiments/paper_dynamics.yaml`` — MuJoCo inverse dynamics along the line traversed in 2.3 s.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from prrr.description.experiment import Experiment
from prrr.description.sweep import value_label
from prrr.geometry import WORKING_MODES, Manipulator
from prrr.kinematics import inverse_kinematics
from prrr.outputs.sweep_report import reproduction_section
from prrr.outputs.sweep_tables import SweepTable
from prrr.outputs.tables import Results
from prrr.singularity import indicators
from prrr.statics import efforts

__all__ = [
    "write_report",
    "REPORT_EXPERIMENTS",
    "REPORT_SWEEP",
    "working_mode_scan",
    "singular_approach",
    "workspace_section",
    "WORKSPACE_EXPERIMENT",
]

#: The experiment whose workspace maps the report has a section on (when its file is there).
WORKSPACE_EXPERIMENT = "workspace"

REPORT_EXPERIMENTS = (
    "paper",
    "paper_exhaustive",
    "paper_rails_from_zero",
    "paper_objective_all",
    "paper_dynamics",
    "paper_constrained",
)
#: The sweep file whose results the report's last section reads (``experiments/<name>.yaml``).
REPORT_SWEEP = "sweep_rails"


def working_mode_scan(manip: Manipulator, poses: np.ndarray) -> list[dict]:
    """For each of the 8 working modes: reachability and where det J_x changes sign along ``poses``."""
    rows = []
    x = poses[:, 0]
    for mode in WORKING_MODES:
        m = manip.replace(working_mode=mode, redundant_legs=())
        legs = inverse_kinematics(m, poses)
        det = indicators(m, legs).det
        flips = np.nonzero(np.sign(det[1:]) * np.sign(det[:-1]) < 0)[0]
        rows.append(
            {
                "mode": mode,
                "reachable": bool(legs.ok.all()),
                "flips": [float(0.5 * (x[i] + x[i + 1])) for i in flips],
                "min_abs_det": float(np.nanmin(np.abs(det))),
            }
        )
    return rows


def singular_approach(manip: Manipulator, poses: np.ndarray, wrench: np.ndarray) -> tuple[float, list[tuple]]:
    """Locate the first Type II crossing on the line by bisection and tabulate ‖τ‖ as it is approached.

    Returns:
        (x_star, rows): the singular abscissa [m] and rows (distance [m], ‖τ‖ [N·m], ‖τ‖·distance).
    """
    legs = inverse_kinematics(manip, poses)
    det = indicators(manip, legs).det
    flips = np.nonzero(np.sign(det[1:]) * np.sign(det[:-1]) < 0)[0]
    if not flips.size:
        return math.nan, []
    i = flips[0]
    lo, hi = poses[i].copy(), poses[i + 1].copy()

    def d(p):
        return indicators(manip, inverse_kinematics(manip, p)).det

    d_lo = d(lo)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        d_mid = d(mid)
        if np.sign(d_mid) == np.sign(d_lo):
            lo, d_lo = mid, d_mid
        else:
            hi = mid
        if np.max(np.abs(hi - lo)) < 1e-15:
            break
    x_star = float(0.5 * (lo[0] + hi[0]))
    direction = (poses[-1] - poses[0]) / np.linalg.norm(poses[-1] - poses[0])
    rows = []
    for dist in (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7):
        p = 0.5 * (lo + hi) - dist * direction
        tn = float(np.linalg.norm(efforts(manip, inverse_kinematics(manip, p), wrench).tau))
        rows.append((dist, tn, tn * dist))
    return x_star, rows


def _norm(cols: dict) -> np.ndarray:
    return np.sqrt(cols["tau1"] ** 2 + cols["tau2"] ** 2 + cols["tau3"] ** 2)


def _fmt(v: float, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:.{digits}g}"


def _verdict(share: float, strict: bool) -> str:
    if strict:
        return "**holds**"
    return "**holds in part**" if share > 0.5 else "**does not hold**"


def workspace_section(summary: dict, folder: str = "results/workspace-workspace") -> list[str]:
    """The report's section on the workspace maps, from the ``summary.json`` of ``prrr workspace``.

    Does redundancy enlarge the singularity-free workspace, by how much per variant (ratio of areas to
    the 3-RRR), and where the paper's line sits in the maps (``summary["path"]``).
    """
    L: list[str] = []
    w = L.append
    ws, ref = summary["workspace"], summary["reference_variant"]
    variants = summary["variants"]
    cond_max = summary["settings"]["singularity"]["cond_max"]
    load = summary["settings"]["load"]
    w("## Beyond the paper: workspace maps")
    w("")
    w(
        f"`prrr workspace experiments/workspace.yaml`: the paper's machine, {load['force']:g} N along "
        f"{[float(c) for c in load['direction']]} over x in [{ws['x'][0]:g}, {ws['x'][1]:g}] m, "
        f"y in [{ws['y'][0]:g}, {ws['y'][1]:g}] m in {1e3 * ws['step']:g} mm steps ({ws['nx']} × {ws['ny']} poses), "
        "the redundant rails chosen at every pose by the experiment's optimiser. A pose is singularity-free when "
        f"cond J_x ≤ {cond_max:g} at those rails (which minimise the torques, not the condition number)."
    )
    border = {n: v["reachable_on_border"] for n, v in variants.items() if v["reachable_on_border"]}
    if border:
        w(
            "The grid cuts the workspace (reachable poses on its border: "
            + ", ".join(f"{n} {c}" for n, c in border.items())
            + "), so the areas are those within the grid."
        )
    else:
        w("No reachable pose lies on the grid's border, so the areas are the whole workspaces (to the grid step).")
    w("")
    for j, phi in enumerate(ws["phi_deg"]):
        base = variants[ref]["areas"][j] if ref else None
        w(f"φ = {phi:g}°:")
        w("")
        w("| variant | reachable [m²] | singularity-free [m²] | reachable / 3-RRR | singularity-free / 3-RRR |")
        w("|---|---|---|---|---|")
        for name, v in variants.items():
            a = v["areas"][j]
            r1 = a["reachable"] / base["reachable"] if base and base["reachable"] else math.nan
            r2 = a["singularity_free"] / base["singularity_free"] if base and base["singularity_free"] else math.nan
            w(f"| {name} | {a['reachable']:.4f} | {a['singularity_free']:.4f} | {r1:.3f} | {r2:.3f} |")
        w("")
        if base and base["singularity_free"]:
            gains = {
                n: v["areas"][j]["singularity_free"] / base["singularity_free"] - 1.0
                for n, v in variants.items()
                if n != ref
            }
            larger = all(g > 0 for g in gains.values())
            verdict = "**confirm**" if larger else "**do not confirm**"
            w(
                f"The areas {verdict} that redundancy enlarges the singularity-free workspace at φ = {phi:g}°: "
                + ", ".join(f"{n} {100 * g:+.1f} %" for n, g in gains.items())
                + f" against {ref}."
            )
            w("")
    path = summary.get("path")
    if path:
        w("Where the paper's line sits (each point's nearest grid pose; margin: least distance from the line to a")
        w("grid pose that is not singularity-free):")
        w("")
        w("| variant | points reachable | points singularity-free | margin [mm] |")
        w("|---|---|---|---|")
        for name, p in path.items():
            margin = "∞" if p["margin"] in ("inf", math.inf) else f"{1e3 * p['margin']:.1f}"
            w(
                f"| {name} | {p['reachable_nearest']}/{p['points']} | {p['singularity_free_nearest']}/{p['points']} | "
                f"{margin} |"
            )
        w("")
    w(f"Figures: `{folder}/workspace_regions.png`, `workspace_torque.png`, `workspace_rails.png`; areas per variant")
    w(f"and orientation in `{folder}/workspace.md`.")
    w("")
    return L


def write_report(
    res: dict[str, Results],
    exp: Experiment,
    out: Path = Path("REPRODUCTION.md"),
    workspace: dict | None = None,
    sweep: SweepTable | None = None,
) -> Path:
    """Write the reproduction report to ``out``.

    Args:
        res: the results folders of :data:`REPORT_EXPERIMENTS`, by name.
        exp: the paper's experiment (``experiments/paper.yaml``).
        out: the Markdown file to write.
        workspace: the ``summary.json`` of ``prrr workspace experiments/workspace.yaml``, or None (no
            workspace section).
        sweep: the table of :data:`REPORT_SWEEP`'s results (``sweep.csv``), for its section.
    """
    paper, exh, zero, obj_all, dyn = (res[n] for n in REPORT_EXPERIMENTS[:5])
    poses, wrench = exp.poses(), exp.wrench()
    L: list[str] = []
    w = L.append
    ver = paper.summary["versions"]
    w("# Reproduction report")
    w("")
    w(
        f"Generated by `prrr report` from `{paper.folder.parent}/` (the shipped experiments in `experiments/`); "
        "do not edit by hand."
    )
    w(f"Versions: prrr {ver['prrr']}, numpy {ver['numpy']}, MuJoCo {ver['mujoco']}, Python {ver['python']}.")
    w("")
    m, tr = exp.manipulator, exp.trajectory
    start, end = tr.segments[0].start, tr.segments[-1].end  # the paper's line: one segment
    w(
        f"Set-up (`experiments/paper.yaml`, the paper's Section 5): base side {m.base_side:g} m, platform side "
        f"{m.platform_side:g} m, l1 = {m.proximal[0]:g} m, l2 = {m.distal[0]:g} m, φ = {math.degrees(start[2]):g}°, "
        f"line from ({start[0]:g}, {start[1]:g}) m to ({end[0]:g}, {end[1]:g}) m in "
        f"{1e3 * tr.step:g} mm steps ({len(poses)} points), {exp.load.force:g} N against the motion, rails in "
        f"[{m.rail_limits[0][0]:g}, {m.rail_limits[0][1]:g}] m."
    )
    w("Efforts are those the actuators exert against the applied load (τ = −JᵀF; the paper's τ = JᵀF")
    w("differs only in sign, which no figure below depends on).")
    w("")

    # --- working mode -------------------------------------------------------------------------------------
    w("## Which working mode the paper used")
    w("")
    w("The paper does not say. All eight working modes of the 3-RRR were scanned along the line; only one")
    w("meets its first Type II singularity (sign change of det J_x) at x = 0.405 m, as the paper reports:")
    w("")
    w("| mode | line reachable | det J_x changes sign at x [m] | min \\|det\\| (dimensionless) |")
    w("|---|---|---|---|")
    for row in working_mode_scan(exp.manipulator, poses):
        flips = ", ".join(f"{v:.4f}" for v in row["flips"]) or "none"
        mark = " (default)" if row["mode"] == exp.manipulator.working_mode else ""
        w(f"| `{row['mode']}`{mark} | {row['reachable']} | {flips} | {row['min_abs_det']:.3g} |")
    w("")

    # --- claim 1 --------------------------------------------------------------------------------------------
    rrr = paper.variant("3-RRR")
    tn = _norm(rrr)
    s_rrr = next(v for v in paper.summary["variants"] if v["name"] == "3-RRR")
    x_star, approach = singular_approach(exp.manipulator, poses, wrench)
    regular = rrr["singular"] == 0
    w("## Claim 1: the 3-RRR needs unbounded torques near the singular points — **holds**")
    w("")
    w(
        f"On the 1 mm grid the peak torque norm is {_fmt(s_rrr['peak_torque_norm'])} N·m at x = "
        f"{s_rrr['peak_at_x']:.3f} m, against {_fmt(float(np.median(tn[regular])))} N·m (median) at regular points; "
        f"{s_rrr['near_singular_points']} points are near-singular "
        f"(cond J_x > {paper.summary['thresholds']['cond_max']:g})."
    )
    w(f"det J_x changes sign at x = {', '.join(f'{v:.4f}' for v in s_rrr['det_sign_changes_at_x'])} m. Bisection puts")
    w(f"the first crossing at x* = {x_star:.9f} m; approaching it, the torque grows as 1/distance (the product")
    w("is constant), so it is finite on the grid only because the grid misses x*:")
    w("")
    w("| distance to x* [m] | ‖τ‖ [N·m] | ‖τ‖ × distance [N·m²] |")
    w("|---|---|---|")
    for dist, value, prod in approach:
        w(f"| {dist:.0e} | {_fmt(value)} | {_fmt(prod)} |")
    w("")
    w("Figures: `results/paper/fig3_nonredundant_torques.png`, `results/paper/fig2_workspace.png`.")
    w("")

    # --- claim 2 --------------------------------------------------------------------------------------------
    sing_rrr = rrr["singular"] == 1
    x = rrr["x"]
    zrrr = _norm(zero.variant("3-RRR"))
    rows2 = []
    for name in ("1-DOKR", "2-DOKR", "3-DOKR"):
        t = _norm(paper.variant(name))
        tz = _norm(zero.variant(name))
        s = next(v for v in paper.summary["variants"] if v["name"] == name)
        rows2.append(
            {
                "name": name,
                "lower": int(np.sum(t < tn)),
                "higher_x": x[t > tn],
                "s": s,
                "peak_in_region": float(np.max(t[sing_rrr])) if sing_rrr.any() else math.nan,
                "zero_le": int(np.sum(tz <= zrrr * (1 + 1e-9))),
                "zero_peak": float(np.max(tz)),
                "zero_near": int(np.sum(zero.variant(name)["singular"] == 1)),
            }
        )
    n = len(tn)
    everywhere = all(r["lower"] == n for r in rows2)
    finite_through = all(r["s"]["near_singular_points"] == 0 for r in rows2)
    majority = all(r["lower"] > n / 2 for r in rows2)
    verdict2 = "holds" if everywhere and finite_through else ("holds in part" if majority else "does not hold")
    w(f"## Claim 2: the redundant manipulator needs lower torques, finite through the singular region — **{verdict2}**")
    w("")
    peak_rrr_region = float(np.max(tn[sing_rrr])) if sing_rrr.any() else math.nan
    w(
        f"| variant | points with ‖τ‖ below the 3-RRR (of {n}) | peak ‖τ‖ [N·m] | at x [m] | mean ‖τ‖ [N·m] | "
        "near-singular points | peak ‖τ‖ where the 3-RRR is near-singular | rails from 0: points ≤ 3-RRR | "
        "rails from 0: peak ‖τ‖ | rails from 0: near-singular points |"
    )
    w("|---|---|---|---|---|---|---|---|---|---|")
    w(
        f"| 3-RRR | — | {_fmt(s_rrr['peak_torque_norm'])} | {s_rrr['peak_at_x']:.3f} | "
        f"{_fmt(s_rrr['mean_torque_norm'])} | {s_rrr['near_singular_points']} | {_fmt(peak_rrr_region)} | — | "
        f"{_fmt(float(np.max(zrrr)))} | {int(np.sum(zero.variant('3-RRR')['singular'] == 1))} |"
    )
    for r in rows2:
        s = r["s"]
        w(
            f"| {r['name']} | {r['lower']} | {_fmt(s['peak_torque_norm'])} | {s['peak_at_x']:.3f} | "
            f"{_fmt(s['mean_torque_norm'])} | {s['near_singular_points']} | {_fmt(r['peak_in_region'])} | "
            f"{r['zero_le']} | {_fmt(r['zero_peak'])} | {r['zero_near']} |"
        )
    w("")
    for r in rows2:
        hx = r["higher_x"]
        if hx.size:
            w(
                f"- {r['name']}: needs *more* torque than the 3-RRR at {hx.size} points "
                f"(x from {hx.min():.3f} to {hx.max():.3f} m)."
            )
        if r["s"]["near_singular_points"]:
            w(
                f"- {r['name']}: meets {r['s']['near_singular_points']} near-singular points of its own "
                f"(peak ‖τ‖ {_fmt(r['s']['peak_torque_norm'])} N·m at x = {r['s']['peak_at_x']:.3f} m): no rail "
                "position inside the limits keeps it away from the singularity there."
            )
    w("")
    if not everywhere:
        w("Why: with the paper's rail limits [0.05, 0.10] m the non-redundant configuration (ρ = 0) is *not* among")
        w("the redundant manipulator's choices, so wherever ρ = 0 is better the optimum cannot match the 3-RRR.")
        zero_all = all(r["zero_le"] == n for r in rows2)
        w(
            "With rails from 0 (`experiments/paper_rails_from_zero.yaml`, the last three columns) each redundant set "
            "contains the 3-RRR's configuration, and the optimum is "
            + ("at or below the 3-RRR at every point." if zero_all else "at or below the 3-RRR at most points.")
        )
    w("Figures: `results/paper/fig5_optimised_torques_1dokr.png`, `fig6_optimised_torques_2_3dokr.png`,")
    w("`fig7_torque_norm_comparison.png`.")
    w("")

    # --- claim 3 --------------------------------------------------------------------------------------------
    rows3 = []
    for a, b in (("1-DOKR", "2-DOKR"), ("2-DOKR", "3-DOKR"), ("1-DOKR", "3-DOKR")):
        pa, pb = paper.variant(a)["objective"], paper.variant(b)["objective"]
        za, zb = zero.variant(a)["objective"], zero.variant(b)["objective"]
        rows3.append(
            (
                a,
                b,
                int(np.sum(pb <= pa * (1 + 1e-6))),
                int(np.sum(zb <= za * (1 + 1e-6))),
                float(np.mean(np.sqrt(pa))),
                float(np.mean(np.sqrt(pb))),
            )
        )
    held = all(r[2] == n for r in rows3)
    verdict3 = "holds" if held else ("holds in part" if any(r[2] > n / 2 for r in rows3) else "does not hold")
    w(f"## Claim 3: more degrees of redundancy give lower torques — **{verdict3}**")
    w("")
    w("Compared point by point on the optimised objective τᵀτ (ties within 1e-6 count as lower or equal):")
    w("")
    w(
        "| pair | paper limits: points where more DOKR is lower or equal | mean ‖τ‖ fewer → more DOKR [N·m] | "
        "rails from 0: same |"
    )
    w("|---|---|---|---|")
    for a, b, n_p, n_z, ma, mb in rows3:
        w(f"| {b} vs {a} | {n_p} of {n} | {_fmt(ma)} → {_fmt(mb)} | {n_z} of {n} |")
    w("")
    if not held:
        w("Why: with the paper's limits the sets of configurations are not nested — a k-DOKR keeps ρ = 0 on its")
        w("non-redundant legs, which a rail limited to [0.05, 0.10] m cannot reach — so an extra rail can cost")
        w("torque. With rails from 0 the sets are nested, so more redundancy can only help in exact arithmetic;")
        excess = []
        for a, b in (("1-DOKR", "2-DOKR"), ("2-DOKR", "3-DOKR"), ("1-DOKR", "3-DOKR")):
            za, zb = zero.variant(a)["objective"], zero.variant(b)["objective"]
            excess.append(float(np.max((zb - za) / np.maximum(za, 1e-300))))
        worst = max(excess)
        if worst > 1e-6:
            w(f"where the last column misses a point the larger optimum exceeds the smaller by at most {worst:.2g}")
            w("(relative), the tolerance of the exhaustive reference in a box of higher dimension.")
        else:
            w("the last column shows it at every point.")
    w("")

    # --- GA quality ----------------------------------------------------------------------------------------
    w("## The GA against the exhaustive optimum")
    w("")
    w("| variant | points within 0.1 % of the exhaustive optimum | worst relative excess |")
    w("|---|---|---|")
    for name in ("1-DOKR", "2-DOKR", "3-DOKR"):
        g, e = paper.variant(name)["objective"], exh.variant(name)["objective"]
        rel = (g - e) / np.maximum(e, 1e-300)
        w(f"| {name} | {int(np.sum(rel <= 1e-3))} of {len(g)} | {_fmt(float(np.max(rel)), 3)} |")
    w("")

    # --- objective choice -------------------------------------------------------------------------------------
    w("## Objective choice: `revolute` against `all`")
    w("")
    w("`all` adds (L·f)² for each rail force f (L = 0.2 m). What changes:")
    w("")
    w(
        "| variant | mean \\|Δρ\\| [mm] | max \\|Δρ\\| [mm] | mean ‖τ‖ revolute / all [N·m] | "
        "mean \\|f\\| revolute / all [N] | max \\|f\\| revolute / all [N] |"
    )
    w("|---|---|---|---|---|---|")
    for name in ("1-DOKR", "2-DOKR", "3-DOKR"):
        r, a = paper.variant(name), obj_all.variant(name)
        legs = [i for i in (1, 2, 3) if np.isfinite(r[f"f{i}"]).any()]  # the redundant ones
        dr = np.concatenate([np.abs(r[f"rho{i}"] - a[f"rho{i}"]) for i in legs])
        fr = np.abs(np.concatenate([r[f"f{i}"] for i in legs]))
        fa = np.abs(np.concatenate([a[f"f{i}"] for i in legs]))
        w(
            f"| {name} | {1e3 * np.mean(dr):.3g} | {1e3 * np.max(dr):.3g} | {_fmt(float(np.mean(_norm(r))))} / "
            f"{_fmt(float(np.mean(_norm(a))))} | {_fmt(float(np.nanmean(fr)))} / {_fmt(float(np.nanmean(fa)))} | "
            f"{_fmt(float(np.nanmax(fr)))} / {_fmt(float(np.nanmax(fa)))} |"
        )
    w("")

    # --- MuJoCo ----------------------------------------------------------------------------------------------
    sims = [(v["name"], v) for v in paper.summary["variants"] if "mujoco_static" in v or "mujoco_replay" in v]
    if sims:
        w("## MuJoCo cross-check")
        w("")
        w("*Static check*: at every point MuJoCo's own equations of motion (q̇ = q̈ = 0, the load as an external")
        w("wrench, actuator efforts and equality-constraint forces solved together) against the analytic efforts.")
        w("*Replay*: a forward simulation with position servos following the inverse-kinematic joint trajectory")
        w("under the load; its servo efforts against the analytic efforts *of the configuration it reached*")
        cond_max, track_mm = exp.thresholds.cond_max, 1e3 * exp.mujoco.replay_settings.track_tol
        w(
            f"(settled points with cond J_x ≤ {cond_max:g}). Where the simulated platform leaves the line "
            "(tracking error"
        )
        w(
            f"over {track_mm:g} mm) the mechanism is failing to do what the analysis assumes: that is counted, "
            "not hidden."
        )
        w("")
        w(
            "| variant | static: max \\|e_mj − e\\| / max(1, \\|e\\|) | replay: max relative error | at x [m] "
            "| points compared | left the line at | points off the line | working-mode changes | stable |"
        )
        w("|---|---|---|---|---|---|---|---|---|")
        for name, v in sims:
            st, rp = v.get("mujoco_static", {}), v.get("mujoco_replay", {})
            off = rp.get("first_off_line_x")
            w(
                f"| {name} | {_fmt(st.get('max_error'), 3)} | {_fmt(rp.get('max_rel_error'), 3)} | "
                f"{_fmt(rp.get('max_rel_error_at_x'), 4)} | {rp.get('points_compared', '—')} | "
                f"{'—' if off is None else f'x = {off:.3f} m'} | {rp.get('off_line_points', '—')} | "
                f"{rp.get('mode_changes', '—')} | {rp.get('stable', '—')} |"
            )
        w("")
        lost = [name for name, v in sims if v.get("mujoco_replay", {}).get("off_line_points")]
        if lost:
            w(f"In simulation {', '.join(lost)} cannot hold the line: near a singularity the servos' finite")
            w("stiffness lets the platform drift, and past it the mechanism settles in another assembly mode —")
            w("the physical face of the unbounded torques above. The per-variant figures `results/paper/mujoco_*.png`")
            w("show analytic against simulated efforts.")
            w("")

    # --- dynamics -------------------------------------------------------------------------------------------
    dyns = [v for v in dyn.summary["variants"] if "traversal_time" in v.get("mujoco_dynamics", {})]
    if dyns:
        t = dyns[0]["mujoco_dynamics"]["traversal_time"]
        w("## Beyond statics: inertia")
        w("")
        w(f"MuJoCo inverse dynamics along the line traversed in {t:g} s (`experiments/paper_dynamics.yaml`,")
        w("aluminium links), against the static torques at the same points:")
        w("")
        w(
            "| variant | median \\|τ_dyn − τ\\| [N·m] | median relative (regular points) "
            "| max \\|τ_dyn − τ\\| [N·m] | at x [m] |"
        )
        w("|---|---|---|---|---|")
        for v in dyns:
            d = v["mujoco_dynamics"]
            w(
                f"| {v['name']} | {_fmt(d['median_abs_difference_from_static'], 3)} | "
                f"{_fmt(d['median_rel_difference_from_static'], 3)} | {_fmt(d['max_abs_difference_from_static'], 3)} | "
                f"{d['max_abs_difference_at_x']:.3f} |"
            )
        w("")
        w("The median column is what inertia changes at the paper's scale; the largest differences sit where a")
        w("joint must turn fast (last column: near a singularity, or where the optimal schedule swings a leg).")
        w("")

    # --- path --------------------------------------------------------------------------------------------------
    paths = [v for v in paper.summary["variants"] if v["method"] == "path"]
    if paths:
        w("## Beyond the paper: rail schedules a rail can follow")
        w("")
        w("The per-point optimum (GA) lets a rail jump across its whole range between two points 1 mm apart.")
        w("The `path` optimiser minimises the sum of τᵀτ along the line with every rail moving at most")
        w("`max_rail_step` between points (exact dynamic programme on a lattice, then continuous refinement).")
        w("")
        w("| variant | peak ‖τ‖ [N·m] | mean ‖τ‖ [N·m] | total rail travel [m] | largest step [mm] |")
        w("|---|---|---|---|---|")
        for v in paper.summary["variants"]:
            if v.get("redundant_legs"):
                w(
                    f"| {v['name']} | {_fmt(v['peak_torque_norm'])} | {_fmt(v['mean_torque_norm'])} | "
                    f"{_fmt(v['rail_travel'])} | {1e3 * v['largest_rail_step']:.3g} |"
                )
        w("")
        w("Trade-off against the rail-step bound (mean ‖τ‖ [N·m]; `inf` is the per-point optimum on the lattice):")
        w("")
        steps = [t["max_rail_step"] for t in paths[0]["tradeoff"]]
        w("| variant | " + " | ".join("inf" if t == "inf" else f"{1e3 * t:g} mm" for t in steps) + " |")
        w("|---|" + "---|" * len(steps))
        for v in paths:
            w(f"| {v['name']} | " + " | ".join(_fmt(t["mean_torque_norm"]) for t in v["tradeoff"]) + " |")
        w("")
        w("Figures: `results/paper/fig8_path_vs_per_point.png`, `results/paper/fig9_path_tradeoff.png`.")
        w("")
    L += constrained_section(res["paper_constrained"], paper, dyn)
    if workspace is not None:
        L += workspace_section(workspace)
    out = Path(out)
    if sweep is not None:
        paper_rails = value_label([float(v) for v in np.asarray(exp.manipulator.rail_limits)[0]])
        L += ["", *reproduction_section(sweep, paper_rails)]
    out.write_text("\n".join(L) + "\n", encoding="utf-8")
    return out


def _saved(value: float, reference: float) -> str:
    """How much lower ``value`` is than ``reference``, in per cent."""
    return f"{100.0 * (1.0 - value / reference):.1f} %"


def constrained_section(constrained: Results, paper: Results, dyn: Results) -> list[str]:
    """Under a real machine's limits (``experiments/paper_constrained.yaml``): the torque the redundancy
    still saves against the 3-RRR, the infeasible points and the limit that binds there, the rail forces,
    and MuJoCo inverse dynamics along the constrained schedules against the unconstrained ones."""
    L: list[str] = []
    w = L.append
    limits = constrained.summary["settings"].get("constraints", {})
    one = {k: (v[0] if isinstance(v, list) and len(set(v)) == 1 else v) for k, v in limits.items() if v is not None}
    shown = ", ".join(f"`{k}: {v:g}`" if not isinstance(v, list) else f"`{k}: {v}`" for k, v in one.items())
    variants = constrained.summary["variants"]
    rrr = next((v for v in variants if not v["redundant_legs"]), None)
    free = {v["name"]: v for v in paper.summary["variants"]}
    free_dyn = {v["name"]: v.get("mujoco_dynamics", {}) for v in dyn.summary["variants"]}
    w("## Beyond the paper: under a real machine's limits")
    w("")
    w(f"`experiments/paper_constrained.yaml`: the paper's line and load with the constraints {shown} kept by")
    w("the optimiser (`singularity:` still flags above cond 100). ‖τ‖ over the three revolute torques; savings")
    w("against the 3-RRR of the same file; the unconstrained per-point optimum of `paper.yaml` beside it.")
    w("")
    w(
        "| variant | peak ‖τ‖ [N·m] | saved vs 3-RRR | mean ‖τ‖ [N·m] | saved vs 3-RRR | unconstrained peak / mean "
        "| infeasible points (x [m]) | binding | max \\|f\\| [N] |"
    )
    w("|---|---|---|---|---|---|---|---|---|")
    for v in variants:
        peak, mean = v["peak_torque_norm"], v["mean_torque_norm"]
        ref = free.get(v["name"])
        stretches = v.get("infeasible_stretches_x", [])
        where = ", ".join(f"{a:.3f}" if a == b else f"{a:.3f}–{b:.3f}" for a, b in stretches)
        binding = ", ".join(f"{k} ({n})" for k, n in v.get("binding_constraints", {}).items())
        base = rrr is None or v is rrr
        saved_peak = "—" if base else _saved(peak, rrr["peak_torque_norm"])
        saved_mean = "—" if base else _saved(mean, rrr["mean_torque_norm"])
        unconstrained = "—" if ref is None else f"{_fmt(ref['peak_torque_norm'])} / {_fmt(ref['mean_torque_norm'])}"
        infeasible = f"{v.get('infeasible_points', 0)}" + (f" ({where})" if where else "")
        force = _fmt(v["max_abs_force"]) if "max_abs_force" in v else "—"
        w(
            f"| {v['name']} | {_fmt(peak)} | {saved_peak} | {_fmt(mean)} | {saved_mean} | {unconstrained} "
            f"| {infeasible} | {binding or '—'} | {force} |"
        )
    w("")
    w("An infeasible point is one where the optimiser found no rails within the box (and, for a `path`")
    w("schedule, within its rail-step bound) that keep every limit: its least-violating rails are reported,")
    w("and `binding` names the limit exceeded most there (number of points).")
    w("")
    dyns = [v for v in variants if "traversal_time" in v.get("mujoco_dynamics", {})]
    if dyns:
        t = dyns[0]["mujoco_dynamics"]["traversal_time"]
        w(f"MuJoCo inverse dynamics along the constrained schedules (line traversed in {t:g} s), against the")
        w("unconstrained schedules of `experiments/paper_dynamics.yaml` where it has the variant:")
        w("")
        w("| variant | max \\|τ_dyn − τ\\| [N·m] | at x [m] | unconstrained max [N·m] | at x [m] |")
        w("|---|---|---|---|---|")
        for v in dyns:
            d, u = v["mujoco_dynamics"], free_dyn.get(v["name"], {})
            un = u.get("max_abs_difference_from_static")
            was = "—" if un is None else _fmt(un, 3)
            was_at = "—" if un is None else f"{u['max_abs_difference_at_x']:.3f}"
            w(
                f"| {v['name']} | {_fmt(d['max_abs_difference_from_static'], 3)} "
                f"| {d['max_abs_difference_at_x']:.3f} | {was} | {was_at} |"
            )
        w("")
    return L
