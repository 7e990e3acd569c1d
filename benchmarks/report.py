"""BENCHMARKS.md from the results dictionary (never edited by hand: ``python -m benchmarks`` writes it)."""

from __future__ import annotations

from typing import Any

from benchmarks import bench_constraints, bench_dynamic_optim, bench_dynamics, bench_paper, bench_sweep, bench_workspace

__all__ = ["markdown"]


def _s(st: dict | None, fmt: str = ".3g", unit: str = "") -> str:
    """'median (min–max, n)' of a stats dict."""
    if not st:
        return "-"
    u = f" {unit}" if unit else ""
    return f"{st['median']:{fmt}}{u} ({st['min']:{fmt}}–{st['max']:{fmt}}, n={st['repeats']})"


def _target(fig: dict) -> str:
    t = fig.get("target")
    if not t:
        return ""
    return f"target {t['kind']} {t['value']:g}: **{'met' if t['met'] else 'MISSED'}**"


def _profile(fig: dict, key: str = "profile", what: str = "") -> list[str]:
    if key not in fig:
        return []
    head = f"Target missed{what}; where the time goes (cProfile, top by internal time):"
    return ["", head, "", "```", fig[key], "```"]


def _statics(fig: dict) -> list[str]:
    out = [f"Set-up: {fig['manipulator']}. {_target(fig)} (for {fig['target']['for']}).", ""]
    out += ["| implementation | candidates/s | speed-up vs scalar | max rel. diff. vs scalar |", "|---|---|---|---|"]
    for name, r in fig["rates"].items():
        sp = fig["speedup"].get(name)
        ag = fig["agreement_with_scalar"].get(name)
        diff = f"{ag['max_rel_difference']:.1e}" if ag else "-"
        speed = _s(sp, ".3g") + " ×" if sp else "1"
        out.append(f"| `{name}` | {_s(r, '.3g')} | {speed} | {diff} |")
    out += _profile(fig, what=" by `fast_objective_values`")
    return out + _profile(fig, "profile_objective_values", " by `objective.objective_values`")


def _ga(fig: dict) -> list[str]:
    out = [
        f"{fig['points']} points per variant; quality = {fig['quality']}. "
        f"Every peer gets prrr's fastest objective and evaluates a whole population per call (the most "
        f"favourable set-up for the peer). {_target(fig)} (the slowest ratio counts).",
        "",
        "| optimiser | wall time, 1-, 2- and 3-DOKR together [s] | share within 0.1 % (1/2/3-DOKR) "
        "| speed-up of prrr | evaluations vs prrr | speed-up per evaluation |",
        "|---|---|---|---|---|---|",
    ]
    pr = fig["prrr"]
    share = "/".join(f"{v:.3f}" for v in pr["share"].values())
    out.append(f"| prrr `ga_minimize` (GASettings()) | {_s(fig['seconds']['prrr'])} | {share} | 1 | 1 | 1 |")
    for peer, info in fig["peers"].items():
        if "skipped" in info:
            out.append(f"| {peer} | skipped: {info['skipped']} | | | | |")
            continue
        sh = "/".join(f"{v['tries'][-1]['share']:.3f}" for v in info["variants"].values())
        ext = fig["seconds_extrapolated"][peer]
        measured = "" if info["points"] == fig["points"] else f" (measured on {info['points']} points: "
        measured += f"{_s(fig['seconds'][peer])})" if measured else ""
        ev = f"{fig['evaluations_ratio'][peer]:.2f} ×"
        per = f"{_s(fig['speedup_per_evaluation'][peer])} ×"
        out.append(f"| {peer} | {_s(ext)}{measured} | {sh} | **{_s(fig['speedup'][peer])} ×** | {ev} | {per} |")
    if "speedup_on_peer_points" in fig:
        out += [
            "",
            f"Without extrapolation (prrr's GA on the same points the peers ran on, "
            f"{_s(fig['seconds'].get('prrr_on_peer_points'))} s):",
        ]
        for peer, st in fig["speedup_on_peer_points"].items():
            out.append(f"- {peer}: {_s(st)} ×")
    out += ["", "Settings each peer ran with (after escalation to reach the share):", ""]
    for peer, info in fig["peers"].items():
        if "skipped" in info:
            continue
        parts = []
        for name, v in info["variants"].items():
            t = v["tries"][-1]
            if peer == "scipy_de":
                limits = f"tol {t['de_tol']:g}, maxiter {t['generations']}"
            else:
                limits = f"stall {t['stall_generations']}, cap {t['generations']}"
            parts.append(
                f"{name}: {limits} "
                f"({t['mean_generations']:.0f} generations, {t['evaluations_per_point']:.0f} evaluations per point)"
            )
        out.append(f"- {peer}: " + "; ".join(parts))
    ev = ", ".join(f"{n}: {e / fig['points']:.0f}" for n, e in pr["evaluations"].items())
    out.append(f"- prrr: evaluations per point {ev}; exhaustive reference took {fig['exhaustive_seconds']:.1f} s")
    if fig["notes"]:
        out += ["", "Notes:", ""] + [f"- {n}" for n in fig["notes"]]
    return out + _profile(fig)


def _study(fig: dict) -> list[str]:
    return [
        f"Variants {', '.join(fig['variants'])}, {fig['points']} points: {_s(fig['seconds'], '.3f', 's')}. "
        f"{_target(fig)}.",
        *_profile(fig),
    ]


def _static(fig: dict) -> list[str]:
    us = fig["us_per_point"]
    return [
        f"{fig['variant']}, {fig['points']} points: MuJoCo {_s(us['mujoco'], '.3g', 'µs')} per point, analytic "
        f"statics {_s(us['analytic'], '.3g', 'µs')} per point; MuJoCo / analytic = {_s(fig['mujoco_over_analytic'])}; "
        f"max |Δτ| = {fig['max_abs_tau_difference']:.1e} N·m."
    ]


def _replay(fig: dict) -> list[str]:
    sp = fig["steps_per_second"]
    return [
        f"{fig['variant']}, first {fig['points']} points, {fig['steps']} steps of {fig['timestep']:g} s "
        f"({fig['simulated_seconds']:.3g} s simulated): replay {_s(sp['replay'], '.4g')} steps/s "
        f"(real-time factor {_s(fig['real_time_factor'])}); bare `mj_step` of the same model "
        f"{_s(sp['bare_mj_step'], '.4g')} steps/s; replay / bare = {_s(fig['replay_over_bare'])}."
    ]


def _video(fig: dict) -> list[str]:
    if "skipped" in fig:
        return [f"Skipped: {fig['skipped']}."]
    return [
        f"{fig['variant']}, {fig['frames']} frames, MUJOCO_GL={fig['backend']}: {_s(fig['frames_per_second'])} "
        f"frames/s ({_s(fig['seconds'], '.3g', 's')} per clip; {fig['note']}). Projected paper videos: "
        f"{_s(fig['paper_videos_seconds_projected'], '.3g', 's')}. {_target(fig)}.",
        *_profile(fig),
    ]


def _path(fig: dict) -> list[str]:
    return [
        f"{fig['lattice']} lattice, {fig['points']} points, max_rail_step {fig['max_rail_step']} m, refine "
        f"{fig['refine']}: {_s(fig['seconds'], '.3f', 's')}, of which objective evaluation "
        f"{_s(fig['objective_share'], '.0%')}. {_target(fig)}.",
        *_profile(fig),
    ]


SECTIONS = {
    "statics": ("1. Batch statics vs scalar", _statics),
    "ga": ("2-3. Per-point GA study vs DEAP, pymoo, SciPy DE", _ga),
    "study": ("4a. Whole paper study", _study),
    "static_check": ("4b. MuJoCo static check", _static),
    "replay": ("4c. Quasi-static replay", _replay),
    "video": ("4d. Video", _video),
    "path": ("4e. Path optimiser", _path),
    **bench_paper.SECTIONS,
    **bench_sweep.SECTIONS,
    **bench_constraints.SECTIONS,
    **bench_workspace.SECTIONS,
    **bench_dynamics.SECTIONS,
    **bench_dynamic_optim.SECTIONS,
}


def markdown(results: dict[str, Any]) -> str:
    """The whole BENCHMARKS.md text."""
    m = results["machine"]
    v = m["versions"]
    lines = [
        "# Benchmarks",
        "",
        f"Generated by `{results['command']}` ({results['mode']} mode) on {m['date_utc']} UTC in "
        f"{results['wall_seconds']:.0f} s; do not edit by hand. Figures are medians with (min–max, number of "
        "repeats) after a warm-up; ratios are taken repeat by repeat between runs interleaved in the same process.",
        "",
        f"- CPU: {m['cpu']}, {m['cores']} cores ({m['usable_cores']} usable); {m['os']}",
        f"- Python {m['python']}, " + ", ".join(f"{k} {val}" for k, val in v.items() if k != "python" and val),
        f"- Missing peers: {', '.join(k for k, val in v.items() if val is None) or 'none'}",
        f"- Load average (1/5/15 min) at start {m['load_average_start']}, at end {m.get('load_average_end')} "
        "(the machine is shared: other work ran at the same time)",
        f"- git commit {m['git_commit']}, MUJOCO_GL={m['mujoco_gl']}",
        "",
        "## Targets",
        "",
        "| figure | measured (median) | target | |",
        "|---|---|---|---|",
    ]
    for row in results.get("summary", []):
        lines.append(f"| {row['figure']} | {row['measured']} | {row['target']} | {row['status']} |")
    for key, (title, fn) in SECTIONS.items():
        fig = results["figures"].get(key)
        if fig is None:
            continue
        lines += ["", f"## {title}", "", f"_{fig.get('title', key)}_", ""]
        if "error" in fig:
            lines.append(f"**Failed:** `{fig['error']}`")
            continue
        lines += fn(fig)
    return "\n".join(lines) + "\n"


def summary_rows(figures: dict[str, Any]) -> list[dict[str, str]]:
    """One row per target (and the untargeted figures), for the table at the top."""
    rows: list[dict[str, str]] = []

    def status(ok: bool | None) -> str:
        return "-" if ok is None else ("met" if ok else "**MISSED**")

    def add(figure: str, measured: str, target: str, ok: bool | None) -> None:
        rows.append({"figure": figure, "measured": measured, "target": target, "status": status(ok)})

    f = figures.get("statics", {})
    if "speedup" in f:
        for name, st in f["speedup"].items():
            add(f"statics: `{name}` vs scalar", f"{st['median']:.0f} ×", "≥ 100 ×", st["median"] >= 100)
    f = figures.get("ga", {})
    for peer, st in f.get("speedup", {}).items():
        add(f"GA study vs {peer}", f"{st['median']:.1f} ×", "≥ 20 ×", st["median"] >= 20)
    for peer, info in f.get("peers", {}).items():
        if "skipped" in info:
            add(f"GA study vs {peer}", "skipped (not installed)", "≥ 20 ×", None)
    f = figures.get("study", {})
    if "seconds" in f:
        add("whole paper study (GA, MuJoCo off)", f"{f['seconds']['median']:.2f} s", "≤ 2 s", f["target"]["met"])
    f = figures.get("static_check", {})
    if "us_per_point" in f:
        add("MuJoCo static check", f"{f['us_per_point']['mujoco']['median']:.0f} µs/point", "-", None)
    f = figures.get("replay", {})
    if "steps_per_second" in f:
        add("quasi-static replay", f"{f['steps_per_second']['replay']['median']:.3g} steps/s", "-", None)
    f = figures.get("video", {})
    if "frames_per_second" in f:
        add(
            "video 640×480 (7 paper videos, projected)",
            f"{f['frames_per_second']['median']:.1f} frames/s → {f['paper_videos_seconds_projected']['median']:.0f} s",
            "≤ 60 s",
            f["target"]["met"],
        )
    elif "skipped" in f:
        add("video", f"skipped: {f['skipped']}", "≤ 60 s", None)
    f = figures.get("path", {})
    if "seconds" in f:
        add(
            f"path optimiser, one DP on a {f['lattice']} lattice",
            f"{f['seconds']['median']:.2f} s",
            "≤ 5 s",
            f["target"]["met"] if "target" in f else None,
        )
    bench_paper.summary_rows(figures, add)
    bench_sweep.summary_rows(figures, add)
    bench_constraints.summary_rows(figures, add)
    bench_workspace.summary_rows(figures, add)
    bench_dynamics.summary_rows(figures, add)
    bench_dynamic_optim.summary_rows(figures, add)
    for name, fig in figures.items():
        if "error" in fig:
            add(name, f"failed: {fig['error']}", "-", False)
    return rows
