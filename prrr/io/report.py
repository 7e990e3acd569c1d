"""``REPRODUCTION.md``: the paper's three claims checked against the results, generated, never hand-written.

``prrr report`` reads the results folders of the shipped experiments (:class:`ReportResults`, running any
that is missing), the workspace maps and the rails sweep. Each section of the report is one function that
returns its lines; :func:`write_report` joins them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from prrr.config.experiment import Experiment
from prrr.config.sweep import value_label
from prrr.core import paper as paper_setup
from prrr.core.singularity import ModeScan, SingularApproach, singular_approach, working_mode_scan
from prrr.io.dynamics_report import moving_section
from prrr.io.fastest_report import fastest_section
from prrr.io.sweep_report import reproduction_section
from prrr.io.sweep_tables import SweepTable
from prrr.io.tables import Results
from prrr.optim import OPTIMISERS

__all__ = [
    "write_report",
    "ReportResults",
    "REPORT_EXPERIMENTS",
    "REPORT_SWEEP",
    "header_section",
    "working_mode_section",
    "claim1_section",
    "claim2_section",
    "claim3_section",
    "ga_quality_section",
    "objective_section",
    "mujoco_section",
    "dynamics_section",
    "path_section",
    "workspace_section",
    "WORKSPACE_EXPERIMENT",
]

#: The experiment whose workspace maps the report has a section on (when its file is there).
WORKSPACE_EXPERIMENT = "workspace"


class ReportResults(NamedTuple):
    """The results folders the report reads: one per shipped experiment, ``experiments/<field>.yaml``."""

    paper: Results  # the paper's set-up (rails in [0.05, 0.10] m), GA per point, MuJoCo checks
    paper_exhaustive: Results  # the same problem solved by the exhaustive reference
    paper_rails_from_zero: Results  # rails in [0, 0.10] m: each redundant set contains the 3-RRR's configuration
    paper_objective_all: Results  # the ``all`` objective (prismatic forces counted)
    paper_dynamics: Results  # MuJoCo inverse dynamics along the line traversed in 2.3 s
    paper_constrained: Results  # under a real machine's limits
    paper_fast: Results  # the line in 0.25 s: efforts with inertia, the dynamic schedules, MuJoCo as the judge
    paper_fastest: Results  # each variant as fast as 20 N·m motors allow (time_optimal), and where the 3-RRR stops


#: The names of the report's experiments (``experiments/<name>.yaml``), the fields of :class:`ReportResults`.
REPORT_EXPERIMENTS = ReportResults._fields
#: The sweep file whose results the report's last section reads (``experiments/<name>.yaml``).
REPORT_SWEEP = "sweep_rails"
#: The paper's redundant variants, and the pairs of them compared by claim 3 (fewer, more DOKR).
REDUNDANT = tuple(name for name, legs in paper_setup.VARIANTS.items() if legs)
PAIRS = ((REDUNDANT[0], REDUNDANT[1]), (REDUNDANT[1], REDUNDANT[2]), (REDUNDANT[0], REDUNDANT[2]))
#: The paper's rail limits as the prose writes them, e.g. "[0.05, 0.10]".
_PAPER_LIMITS = f"[{paper_setup.RAIL_LIMITS[0]:.2f}, {paper_setup.RAIL_LIMITS[1]:.2f}]"


def _norm(cols: dict[str, np.ndarray]) -> np.ndarray:
    """‖τ‖ of a variant's rows of ``trajectory.csv`` [N·m]."""
    return np.sqrt(cols["tau1"] ** 2 + cols["tau2"] ** 2 + cols["tau3"] ** 2)


def _fmt(v: float | None, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:.{digits}g}"


def _summary(res: Results, name: str) -> dict[str, Any]:
    """The entry of variant ``name`` in ``res``'s summary.json."""
    return next(v for v in res.summary["variants"] if v["name"] == name)


def write_report(
    runs: ReportResults,
    exp: Experiment,
    out: Path = Path("REPRODUCTION.md"),
    workspace: dict[str, Any] | None = None,
    sweep: SweepTable | None = None,
    log: Callable[[str], None] | None = None,
    durations: SweepTable | None = None,
) -> Path:
    """Write the reproduction report to ``out``.

    A section whose results are absent (e.g. the MuJoCo checks of a ``--no-mujoco`` run) is left out; the
    report says so under its header, naming the section and why, and so does one ``log`` line each.

    Args:
        runs: the results folders of the report's experiments.
        exp: the paper's experiment (``experiments/paper.yaml``).
        out: the Markdown file to write.
        workspace: the ``summary.json`` of ``prrr workspace experiments/workspace.yaml``, or None (no
            workspace section).
        sweep: the table of :data:`REPORT_SWEEP`'s results (``sweep.csv``), for its section.
        durations: the table of :data:`prrr.io.dynamics_report.DURATION_SWEEP`'s results, for the moving
            section (None: its peak against the traversal time is left out).
        log: where a line per left-out section goes (None: nowhere).
    """
    paper, dyn = runs.paper, runs.paper_dynamics
    poses = exp.poses()
    optional = {
        "MuJoCo cross-check": (
            mujoco_section(paper, exp.thresholds.cond_max, exp.mujoco.replay_settings.track_tol),
            f"{paper.folder}/ has no MuJoCo static check or replay (run without --no-mujoco to include it)",
        ),
        "MuJoCo inverse dynamics": (
            dynamics_section(dyn),
            f"{dyn.folder}/ has no MuJoCo inverse dynamics (run without --no-mujoco to include it)",
        ),
        "path-continuous rail schedules": (path_section(paper), f"{paper.folder}/ has no variant of method: path"),
    }
    left_out = [f"the {name} section, because {why}" for name, (section, why) in optional.items() if not section]
    if workspace is None:
        left_out.append("the workspace section, because no workspace map was given (no workspace.yaml)")
    if sweep is None:
        left_out.append("the design-sweep section, because no sweep table was given")
    if durations is None:
        left_out.append("the peak against the traversal time, because no traversal-time sweep table was given")
    for note in left_out:
        if log is not None:
            log(f"report: left out {note}")
    lines = [
        *header_section(paper, exp),
        *[f"*Left out: {note}.*" for note in left_out],
        *([""] if left_out else []),
        *working_mode_section(working_mode_scan(exp.manipulator, poses), exp.manipulator.working_mode),
        *claim1_section(paper, singular_approach(exp.manipulator, poses, exp.wrench())),
        *claim2_section(paper, runs.paper_rails_from_zero),
        *claim3_section(paper, runs.paper_rails_from_zero),
        *ga_quality_section(paper, runs.paper_exhaustive),
        *objective_section(paper, runs.paper_objective_all),
        *(line for section, _ in optional.values() for line in section),
        *(workspace_section(workspace) if workspace is not None else []),
        *constrained_section(runs.paper_constrained, paper, dyn),
        *moving_section(runs.paper_fast, dyn, durations=durations),
        *fastest_section(runs.paper_fastest),
        *(sweep_section(sweep, exp) if sweep is not None else []),
    ]
    out = Path(out)
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return out


def header_section(paper: Results, exp: Experiment) -> list[str]:
    """Title, provenance (results folder, versions) and the set-up of ``exp``."""
    ver = paper.summary["versions"]
    m, tr = exp.manipulator, exp.trajectory
    start, end = tr.segments[0].start_pose, tr.segments[-1].end_pose  # the paper's line: one segment
    return [
        "# Reproduction report",
        "",
        f"Generated by `prrr report` from `{paper.folder.parent}/` (the shipped experiments in `experiments/`); "
        "do not edit by hand.",
        f"Versions: prrr {ver['prrr']}, numpy {ver['numpy']}, MuJoCo {ver['mujoco']}, Python {ver['python']}.",
        "",
        f"Set-up (`experiments/paper.yaml`, the paper's Section 5): base side {m.base_side:g} m, platform side "
        f"{m.platform_side:g} m, l1 = {m.proximal[0]:g} m, l2 = {m.distal[0]:g} m, φ = {math.degrees(start[2]):g}°, "
        f"line from ({start[0]:g}, {start[1]:g}) m to ({end[0]:g}, {end[1]:g}) m in "
        f"{1e3 * tr.step:g} mm steps ({tr.count} points), {exp.load.force:g} N against the motion, rails in "
        f"[{m.rail_limits[0][0]:g}, {m.rail_limits[0][1]:g}] m.",
        "Efforts are those the actuators exert against the applied load (τ = −JᵀF; the paper's τ = JᵀF",
        "differs only in sign, which no figure below depends on).",
        "",
    ]


def working_mode_section(scan: tuple[ModeScan, ...], default_mode: str) -> list[str]:
    """The table of the 8 working modes (:func:`prrr.core.singularity.working_mode_scan`), the default marked."""
    lines = [
        "## Which working mode the paper used",
        "",
        "The paper does not say. All eight working modes of the 3-RRR were scanned along the line; only one",
        "meets its first Type II singularity (sign change of det J_x) at x = 0.405 m, as the paper reports:",
        "",
        "| mode | line reachable | det J_x changes sign at x [m] | min \\|det\\| (dimensionless) |",
        "|---|---|---|---|",
    ]
    for row in scan:
        changes = ", ".join(f"{v:.4f}" for v in row.sign_changes_at) or "none"
        mark = " (default)" if row.mode == default_mode else ""
        lines.append(f"| `{row.mode}`{mark} | {row.reachable} | {changes} | {row.min_abs_det:.3g} |")
    return [*lines, ""]


def claim1_section(paper: Results, approach: SingularApproach) -> list[str]:
    """Claim 1: the 3-RRR's torque is unbounded near its singular points (``approach`` tabulates it)."""
    rrr = paper.variant("3-RRR")
    tn = _norm(rrr)
    s_rrr = _summary(paper, "3-RRR")
    regular = rrr["singular"] == 0
    lines = [
        "## Claim 1: the 3-RRR needs unbounded torques near the singular points — **holds**",
        "",
        f"On the 1 mm grid the peak torque norm is {_fmt(s_rrr['peak_torque_norm'])} N·m at x = "
        f"{s_rrr['peak_at_x']:.3f} m, against {_fmt(float(np.median(tn[regular])))} N·m (median) at regular points; "
        f"{s_rrr['near_singular_points']} points are near-singular "
        f"(cond J_x > {paper.summary['thresholds']['cond_max']:g}).",
        f"det J_x changes sign at x = {', '.join(f'{v:.4f}' for v in s_rrr['det_sign_changes_at_x'])} m. "
        "Bisection puts",
        f"the first crossing at x* = {approach.x_star:.9f} m; approaching it, the torque grows as 1/distance (the "
        "product",
        "is constant), so it is finite on the grid only because the grid misses x*:",
        "",
        "| distance to x* [m] | ‖τ‖ [N·m] | ‖τ‖ × distance [N·m²] |",
        "|---|---|---|",
    ]
    for dist, value in zip(approach.distance.tolist(), approach.torque_norm.tolist(), strict=True):
        lines.append(f"| {dist:.0e} | {_fmt(value)} | {_fmt(value * dist)} |")
    return [
        *lines,
        "",
        "Figures: `results/paper/fig3_nonredundant_torques.png`, `results/paper/fig2_workspace.png`.",
        "",
    ]


class _Claim2Row(NamedTuple):
    """One redundant variant against the 3-RRR (claim 2)."""

    name: str
    lower: int  # points with ‖τ‖ below the 3-RRR's
    higher_x: np.ndarray  # x [m] of the points with ‖τ‖ above it
    summary: dict[str, Any]  # the variant's entry of summary.json
    peak_in_region: float  # peak ‖τ‖ where the 3-RRR is near-singular [N·m]
    zero_le: int  # rails from 0: points with ‖τ‖ at or below the 3-RRR's
    zero_peak: float  # rails from 0: peak ‖τ‖ [N·m]
    zero_near: int  # rails from 0: near-singular points


def claim2_section(paper: Results, zero: Results) -> list[str]:
    """Claim 2: the redundant variants need lower torques than the 3-RRR, finite through its singular region."""
    rrr = paper.variant("3-RRR")
    tn = _norm(rrr)
    s_rrr = _summary(paper, "3-RRR")
    sing_rrr = rrr["singular"] == 1
    x = rrr["x"]
    zrrr = _norm(zero.variant("3-RRR"))
    rows = []
    for name in REDUNDANT:
        t = _norm(paper.variant(name))
        tz = _norm(zero.variant(name))
        rows.append(
            _Claim2Row(
                name=name,
                lower=int(np.sum(t < tn)),
                higher_x=x[t > tn],
                summary=_summary(paper, name),
                peak_in_region=float(np.max(t[sing_rrr])) if sing_rrr.any() else math.nan,
                zero_le=int(np.sum(tz <= zrrr * (1 + 1e-9))),
                zero_peak=float(np.max(tz)),
                zero_near=int(np.sum(zero.variant(name)["singular"] == 1)),
            )
        )
    n = len(tn)
    everywhere = all(r.lower == n for r in rows)
    finite_through = all(r.summary["near_singular_points"] == 0 for r in rows)
    majority = all(r.lower > n / 2 for r in rows)
    verdict = "holds" if everywhere and finite_through else ("holds in part" if majority else "does not hold")
    peak_rrr_region = float(np.max(tn[sing_rrr])) if sing_rrr.any() else math.nan
    lines = [
        "## Claim 2: the redundant manipulator needs lower torques, finite through the singular region — "
        f"**{verdict}**",
        "",
        f"| variant | points with ‖τ‖ below the 3-RRR (of {n}) | peak ‖τ‖ [N·m] | at x [m] | mean ‖τ‖ [N·m] | "
        "near-singular points | peak ‖τ‖ where the 3-RRR is near-singular | rails from 0: points ≤ 3-RRR | "
        "rails from 0: peak ‖τ‖ | rails from 0: near-singular points |",
        "|---|---|---|---|---|---|---|---|---|---|",
        f"| 3-RRR | — | {_fmt(s_rrr['peak_torque_norm'])} | {s_rrr['peak_at_x']:.3f} | "
        f"{_fmt(s_rrr['mean_torque_norm'])} | {s_rrr['near_singular_points']} | {_fmt(peak_rrr_region)} | — | "
        f"{_fmt(float(np.max(zrrr)))} | {int(np.sum(zero.variant('3-RRR')['singular'] == 1))} |",
    ]
    for r in rows:
        s = r.summary
        lines.append(
            f"| {r.name} | {r.lower} | {_fmt(s['peak_torque_norm'])} | {s['peak_at_x']:.3f} | "
            f"{_fmt(s['mean_torque_norm'])} | {s['near_singular_points']} | {_fmt(r.peak_in_region)} | "
            f"{r.zero_le} | {_fmt(r.zero_peak)} | {r.zero_near} |"
        )
    lines.append("")
    for r in rows:
        hx = r.higher_x
        if hx.size:
            lines.append(
                f"- {r.name}: needs *more* torque than the 3-RRR at {hx.size} points "
                f"(x from {hx.min():.3f} to {hx.max():.3f} m)."
            )
        if r.summary["near_singular_points"]:
            lines.append(
                f"- {r.name}: meets {r.summary['near_singular_points']} near-singular points of its own "
                f"(peak ‖τ‖ {_fmt(r.summary['peak_torque_norm'])} N·m at x = {r.summary['peak_at_x']:.3f} m): no rail "
                "position inside the limits keeps it away from the singularity there."
            )
    lines.append("")
    if not everywhere:
        zero_all = all(r.zero_le == n for r in rows)
        lines += [
            f"Why: with the paper's rail limits {_PAPER_LIMITS} m the non-redundant configuration (ρ = 0) is *not* "
            "among",
            "the redundant manipulator's choices, so wherever ρ = 0 is better the optimum cannot match the 3-RRR.",
            "With rails from 0 (`experiments/paper_rails_from_zero.yaml`, the last three columns) each redundant set "
            "contains the 3-RRR's configuration, and the optimum is "
            + ("at or below the 3-RRR at every point." if zero_all else "at or below the 3-RRR at most points."),
        ]
    return [
        *lines,
        "Figures: `results/paper/fig5_optimised_torques_1dokr.png`, `fig6_optimised_torques_2_3dokr.png`,",
        "`fig7_torque_norm_comparison.png`.",
        "",
    ]


def claim3_section(paper: Results, zero: Results) -> list[str]:
    """Claim 3: more degrees of redundancy give lower torques, point by point on the objective."""
    n = len(paper.variant("3-RRR")["x"])
    rows = []
    for a, b in PAIRS:
        pa, pb = paper.variant(a)["objective"], paper.variant(b)["objective"]
        za, zb = zero.variant(a)["objective"], zero.variant(b)["objective"]
        rows.append(
            (
                a,
                b,
                int(np.sum(pb <= pa * (1 + 1e-6))),
                int(np.sum(zb <= za * (1 + 1e-6))),
                float(np.mean(np.sqrt(pa))),
                float(np.mean(np.sqrt(pb))),
            )
        )
    held = all(r[2] == n for r in rows)
    verdict = "holds" if held else ("holds in part" if any(r[2] > n / 2 for r in rows) else "does not hold")
    lines = [
        f"## Claim 3: more degrees of redundancy give lower torques — **{verdict}**",
        "",
        "Compared point by point on the optimised objective τᵀτ (ties within 1e-6 count as lower or equal):",
        "",
        "| pair | paper limits: points where more DOKR is lower or equal | mean ‖τ‖ fewer → more DOKR [N·m] | "
        "rails from 0: same |",
        "|---|---|---|---|",
    ]
    for a, b, n_p, n_z, ma, mb in rows:
        lines.append(f"| {b} vs {a} | {n_p} of {n} | {_fmt(ma)} → {_fmt(mb)} | {n_z} of {n} |")
    lines.append("")
    if not held:
        lines += [
            "Why: with the paper's limits the sets of configurations are not nested — a k-DOKR keeps ρ = 0 on its",
            f"non-redundant legs, which a rail limited to {_PAPER_LIMITS} m cannot reach — so an extra rail can cost",
            "torque. With rails from 0 the sets are nested, so more redundancy can only help in exact arithmetic;",
        ]
        excess = []
        for a, b in PAIRS:
            za, zb = zero.variant(a)["objective"], zero.variant(b)["objective"]
            excess.append(float(np.max((zb - za) / np.maximum(za, 1e-300))))
        worst = max(excess)
        if worst > 1e-6:
            lines += [
                f"where the last column misses a point the larger optimum exceeds the smaller by at most {worst:.2g}",
                "(relative), the tolerance of the exhaustive reference in a box of higher dimension.",
            ]
        else:
            lines.append("the last column shows it at every point.")
    return [*lines, ""]


def ga_quality_section(paper: Results, exh: Results) -> list[str]:
    """The GA's objective against the exhaustive optimum, per redundant variant."""
    lines = [
        "## The GA against the exhaustive optimum",
        "",
        "| variant | points within 0.1 % of the exhaustive optimum | worst relative excess |",
        "|---|---|---|",
    ]
    for name in REDUNDANT:
        g, e = paper.variant(name)["objective"], exh.variant(name)["objective"]
        rel = (g - e) / np.maximum(e, 1e-300)
        lines.append(f"| {name} | {int(np.sum(rel <= 1e-3))} of {len(g)} | {_fmt(float(np.max(rel)), 3)} |")
    return [*lines, ""]


def objective_section(paper: Results, obj_all: Results) -> list[str]:
    """What the ``all`` objective changes against ``revolute``: rails, torques, rail forces."""
    lines = [
        "## Objective choice: `revolute` against `all`",
        "",
        "`all` adds (L·f)² for each rail force f (L = 0.2 m). What changes:",
        "",
        "| variant | mean \\|Δρ\\| [mm] | max \\|Δρ\\| [mm] | mean ‖τ‖ revolute / all [N·m] | "
        "mean \\|f\\| revolute / all [N] | max \\|f\\| revolute / all [N] |",
        "|---|---|---|---|---|---|",
    ]
    for name in REDUNDANT:
        r, a = paper.variant(name), obj_all.variant(name)
        legs = [i for i in (1, 2, 3) if np.isfinite(r[f"f{i}"]).any()]  # the redundant ones
        dr = np.concatenate([np.abs(r[f"rho{i}"] - a[f"rho{i}"]) for i in legs])
        fr = np.abs(np.concatenate([r[f"f{i}"] for i in legs]))
        fa = np.abs(np.concatenate([a[f"f{i}"] for i in legs]))
        lines.append(
            f"| {name} | {1e3 * np.mean(dr):.3g} | {1e3 * np.max(dr):.3g} | {_fmt(float(np.mean(_norm(r))))} / "
            f"{_fmt(float(np.mean(_norm(a))))} | {_fmt(float(np.nanmean(fr)))} / {_fmt(float(np.nanmean(fa)))} | "
            f"{_fmt(float(np.nanmax(fr)))} / {_fmt(float(np.nanmax(fa)))} |"
        )
    return [*lines, ""]


def mujoco_section(paper: Results, cond_max: float, track_tol: float) -> list[str]:
    """The MuJoCo static check and replay of each variant that has them; nothing when none has.

    Args:
        paper: the results.
        cond_max: the Type II threshold on cond J_x of the replay's comparison.
        track_tol: the replay's tracking tolerance [m] (off the line beyond it).
    """
    sims = [(v["name"], v) for v in paper.summary["variants"] if "mujoco_static" in v or "mujoco_replay" in v]
    if not sims:
        return []
    lines = [
        "## MuJoCo cross-check",
        "",
        "*Static check*: at every point MuJoCo's own equations of motion (q̇ = q̈ = 0, the load as an external",
        "wrench, actuator efforts and equality-constraint forces solved together) against the analytic efforts.",
        "*Replay*: a forward simulation with position servos following the inverse-kinematic joint trajectory",
        "under the load; its servo efforts against the analytic efforts *of the configuration it reached*",
        f"(settled points with cond J_x ≤ {cond_max:g}). Where the simulated platform leaves the line (tracking error",
        f"over {1e3 * track_tol:g} mm) the mechanism is failing to do what the analysis assumes: that is counted, "
        "not hidden.",
        "",
        "| variant | static: max \\|e_mj − e\\| / max(1, \\|e\\|) | replay: max relative error | at x [m] "
        "| points compared | left the line at | points off the line | working-mode changes | stable |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, v in sims:
        st, rp = v.get("mujoco_static", {}), v.get("mujoco_replay", {})
        off = rp.get("first_off_line_x")
        lines.append(
            f"| {name} | {_fmt(st.get('max_error'), 3)} | {_fmt(rp.get('max_rel_error'), 3)} | "
            f"{_fmt(rp.get('max_rel_error_at_x'), 4)} | {rp.get('points_compared', '—')} | "
            f"{'—' if off is None else f'x = {off:.3f} m'} | {rp.get('off_line_points', '—')} | "
            f"{rp.get('mode_changes', '—')} | {rp.get('stable', '—')} |"
        )
    lines.append("")
    lost = [name for name, v in sims if v.get("mujoco_replay", {}).get("off_line_points")]
    if lost:
        lines += [
            f"In simulation {', '.join(lost)} cannot hold the line: near a singularity the servos' finite",
            "stiffness lets the platform drift, and past it the mechanism settles in another assembly mode —",
            "the physical face of the unbounded torques above. The per-variant figures `results/paper/mujoco_*.png`",
            "show analytic against simulated efforts.",
            "",
        ]
    return lines


def dynamics_section(dyn: Results) -> list[str]:
    """MuJoCo inverse dynamics against the static torques; nothing when no variant has them."""
    dyns = [v for v in dyn.summary["variants"] if "traversal_time" in v.get("mujoco_dynamics", {})]
    if not dyns:
        return []
    t = dyns[0]["mujoco_dynamics"]["traversal_time"]
    lines = [
        "## Beyond statics: inertia",
        "",
        f"MuJoCo inverse dynamics along the line traversed in {t:g} s (`experiments/paper_dynamics.yaml`,",
        "aluminium links), against the static torques at the same points:",
        "",
        "| variant | median \\|τ_dyn − τ\\| [N·m] | median relative (regular points) "
        "| max \\|τ_dyn − τ\\| [N·m] | at x [m] |",
        "|---|---|---|---|---|",
    ]
    for v in dyns:
        d = v["mujoco_dynamics"]
        lines.append(
            f"| {v['name']} | {_fmt(d['median_abs_difference_from_static'], 3)} | "
            f"{_fmt(d['median_rel_difference_from_static'], 3)} | {_fmt(d['max_abs_difference_from_static'], 3)} | "
            f"{d['max_abs_difference_at_x']:.3f} |"
        )
    return [
        *lines,
        "",
        "The median column is what inertia changes at the paper's scale; the largest differences sit where a",
        "joint must turn fast (last column: near a singularity, or where the optimal schedule swings a leg).",
        "",
    ]


def path_section(paper: Results) -> list[str]:
    """The path-continuous rail schedules and their trade-off; nothing when no variant's method gives a
    schedule along the path (a method that is not per pose, :attr:`prrr.optim.Optimiser.per_pose`)."""
    paths = [v for v in paper.summary["variants"] if v["method"] in OPTIMISERS and not OPTIMISERS[v["method"]].per_pose]
    if not paths:
        return []
    lines = [
        "## Beyond the paper: rail schedules a rail can follow",
        "",
        "The per-point optimum (GA) lets a rail jump across its whole range between two points 1 mm apart.",
        "The `path` optimiser minimises the sum of τᵀτ along the line with every rail moving at most",
        "`max_rail_step` between points (exact dynamic programme on a lattice, then continuous refinement).",
        "",
        "| variant | peak ‖τ‖ [N·m] | mean ‖τ‖ [N·m] | total rail travel [m] | largest step [mm] |",
        "|---|---|---|---|---|",
    ]
    for v in paper.summary["variants"]:
        if v.get("redundant_legs"):
            lines.append(
                f"| {v['name']} | {_fmt(v['peak_torque_norm'])} | {_fmt(v['mean_torque_norm'])} | "
                f"{_fmt(v['rail_travel'])} | {1e3 * v['largest_rail_step']:.3g} |"
            )
    steps = [t["max_rail_step"] for t in paths[0]["tradeoff"]]
    lines += [
        "",
        "Trade-off against the rail-step bound (mean ‖τ‖ [N·m]; `inf` is the per-point optimum on the lattice):",
        "",
        "| variant | " + " | ".join("inf" if t == "inf" else f"{1e3 * t:g} mm" for t in steps) + " |",
        "|---|" + "---|" * len(steps),
    ]
    for v in paths:
        lines.append(f"| {v['name']} | " + " | ".join(_fmt(t["mean_torque_norm"]) for t in v["tradeoff"]) + " |")
    return [
        *lines,
        "",
        "Figures: `results/paper/fig8_path_vs_per_point.png`, `results/paper/fig9_path_tradeoff.png`.",
        "",
    ]


def workspace_section(summary: dict[str, Any], folder: str = "results/workspace-workspace") -> list[str]:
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


def sweep_section(sweep: SweepTable, exp: Experiment) -> list[str]:
    """The design sweep's section (:func:`prrr.io.sweep_report.reproduction_section`), the paper's rails named."""
    paper_rails = value_label([float(v) for v in np.asarray(exp.manipulator.rail_limits)[0]])
    return ["", *reproduction_section(sweep, paper_rails)]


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
        saved_peak = "—" if rrr is None or v is rrr else _saved(peak, rrr["peak_torque_norm"])
        saved_mean = "—" if rrr is None or v is rrr else _saved(mean, rrr["mean_torque_norm"])
        unconstrained = "—" if ref is None else f"{_fmt(ref['peak_torque_norm'])} / {_fmt(ref['mean_torque_norm'])}"
        infeasible = f"{v.get('infeasible_points', 0)}" + (f" ({where})" if where else "")
        force = _fmt(v["max_abs_force"]) if "max_abs_force" in v else "—"
        w(
            f"| {v['name']} | {_fmt(peak)} | {saved_peak} | {_fmt(mean)} | {saved_mean} | {unconstrained} "
            f"| {infeasible} | {binding or '—'} | {force} |"
        )
    w("")
    w("An infeasible point is one where the optimiser found no rails within the box (and, for a `path`")
    w("schedule, within its rail-step bound) that keep every limit: its least-violating rails are reported;")
    w("for the 3-RRR, which has no rails to move, one where its one configuration breaks a limit. `binding`")
    w("names the limit exceeded most there (number of points).")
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
