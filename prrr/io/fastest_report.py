"""The report's section on the fastest traversals (``timing.profile: time_optimal``): how fast, and where not.

Every number is read from the results folder: ``summary.json``'s ``min_time``, ``no_traversal``,
``binding_share``, ``smoothed_min_time`` and ``mujoco_dynamics``, and ``trajectory.csv``'s columns (the
efforts MuJoCo's inverse dynamics gives, ``tau*_dyn_mj``, ``f*_dyn_mj``, against the file's limits; the
static torques where a variant stops). :func:`fastest_section` is called by :func:`prrr.io.report.write_report`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from prrr.io.tables import Results

__all__ = ["fastest_section"]


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:.{digits}g}"


def _limits(res: Results) -> dict[str, Any]:
    return res.summary["settings"].get("constraints", {})


def _limit_text(value: Any) -> str:
    """A limit as the file means it: one number, or one per leg where they differ."""
    if isinstance(value, list):
        return _fmt(value[0]) if len(set(value)) == 1 else "(" + ", ".join(_fmt(v) for v in value) + ")"
    return _fmt(value)


def _mujoco_ratio(res: Results, v: dict[str, Any]) -> float | None:
    """The largest |effort| / limit of MuJoCo's inverse dynamics along the traversal (revolute and rails)."""
    cols, limits = res.variant(v["name"]), _limits(res)
    if "tau1_dyn_mj" not in cols:
        return None
    tau = np.column_stack([cols[f"tau{i}_dyn_mj"] for i in (1, 2, 3)])
    worst = float(np.nanmax(np.abs(tau) / np.asarray(limits["torque_max"], dtype=float)))
    for leg in v["redundant_legs"]:
        force = float(np.nanmax(np.abs(cols[f"f{leg}_dyn_mj"])))
        bound = limits["rail_force_max"]
        worst = max(worst, force / float(bound[leg - 1] if isinstance(bound, list) else bound))
    return worst


def _regular_tracking(res: Results, v: dict[str, Any]) -> float | None:
    """The forward replay's largest tracking error [m] over the rows not flagged near-singular (the CSV's)."""
    cols = res.variant(v["name"])
    if "track_fwd" not in cols:
        return None
    track = cols["track_fwd"][cols["singular"] == 0]
    return float(np.nanmax(track)) if np.any(np.isfinite(track)) else None


def _off_where_regular(res: Results, v: dict[str, Any]) -> bool:
    """The forward replay misses the line by more than its tolerance at a sample not flagged near-singular."""
    judge = v.get("mujoco_dynamics", {})
    regular = _regular_tracking(res, v)
    return "track_tol" in judge and regular is not None and regular > judge["track_tol"]


def _between(b: dict[str, Any]) -> str:
    """The largest share of a limit between the samples, and where (x on a line along x, else u)."""
    ratio = b["ratio"]
    text = "∞" if isinstance(ratio, str) or not math.isfinite(ratio) else f"{ratio:.3g}×"
    return text + (f" (x = {b['at_x']:.4g})" if "at_x" in b else f" (u = {b['at_u']:.4g})")


def _binding(v: dict[str, Any]) -> str:
    share = sorted(v.get("binding_share", {}).items(), key=lambda item: -item[1])
    return ", ".join(f"{name} {value:.0%}" for name, value in share[:3]) or "—"


def _row(res: Results, v: dict[str, Any]) -> str:
    judge = v.get("mujoco_dynamics", {})
    track = judge.get("max_tracking_error")
    smoothed = _fmt(v["smoothed_min_time"]) if "smoothed_min_time" in v else ""
    if "smoothed_min_time" in v and v["smoothed_min_time"] is None:
        smoothed = "none"
    if v["min_time"] is None:
        stop = v["no_traversal"]
        where = f"none: {stop['limit']} at rest, x = {stop['from_x']:.3f}..{stop['to_x']:.3f} m"
        return f"| {v['name']} | {v['method']} | {where} | — | {smoothed} | — | — | — | — | — |"
    ratio = _mujoco_ratio(res, v)
    between = v.get("between_samples")
    cells = [_fmt(v["min_time"]), _binding(v), smoothed, "—" if between is None else _between(between)]
    cells += [_fmt(judge.get("max_rel_error"), 2), "—" if ratio is None else f"{100 * ratio:.2f} %"]
    regular = _regular_tracking(res, v)
    cells.append("—" if track is None else f"{1e3 * track:.2f}")
    cells.append("—" if regular is None else f"{1e3 * regular:.2f}")
    return f"| {v['name']} | {v['method']} | " + " | ".join(cells) + " |"


def _stops(res: Results) -> list[str]:
    """Where each variant without a traversal stops, with the largest static torque there (the CSV's)."""
    lines = []
    limit = _limits(res).get("torque_max")
    for v in res.summary["variants"]:
        stop = v.get("no_traversal")
        if stop is None:
            continue
        cols = res.variant(v["name"])
        inside = (cols["x"] >= stop["from_x"]) & (cols["x"] <= stop["to_x"])
        tau = np.column_stack([cols[f"tau{i}"] for i in (1, 2, 3)])[inside]
        peak = float(np.nanmax(np.abs(tau))) if np.any(np.isfinite(tau)) else math.nan
        lines.append(
            f"- {v['name']} stops at x = {stop['from_x']:.3f}..{stop['to_x']:.3f} m: there even at rest one motor "
            f"needs more than {stop['limit']} = {_limit_text(limit)} (up to {_fmt(peak)} N·m at a sample; the det "
            f"J_x sign changes at x = {', '.join(f'{x:.4g}' for x in v['type2_crossings_at_x']) or '—'} m)."
        )
    return lines


def fastest_section(res: Results) -> list[str]:
    """The section of the time-optimal experiment ``res``; nothing when none of its variants was timed so."""
    variants = [v for v in res.summary["variants"] if "min_time" in v]
    if not variants:
        return []
    limits = _limits(res)
    named = ", ".join(f"`{k}` {_limit_text(limits[k])}" for k in ("torque_max", "rail_force_max", "rail_speed_max",
                                                          "rail_accel_max") if limits.get(k) is not None)  # fmt: skip
    timed = [v for v in variants if v["min_time"] is not None]
    best = min(timed, key=lambda v: v["min_time"]) if timed else None
    crossing = [v["name"] for v in timed if v["type2_crossings_at_x"]]
    lines = [
        "## How fast can it go: the time-optimal traversal",
        "",
        f"`{res.folder}`: every variant's rail schedule timed from rest to rest as fast as its actuators allow",
        f"(TOPP-RA on the samples, efforts with inertia), under {named}. A point that breaks a limit even at",
        "rest stops the variant: no time is given, only where and why. The MuJoCo columns judge the fastest",
        "motion: `mj_inverse` at its exact states against the analytic efforts (relative error), the largest",
        "effort MuJoCo finds as a share of its limit (at most 100 % + 0.5 % is the check), and the forward",
        "replay's largest tracking error, over all samples and over those not flagged near-singular (the",
        "check asks at most 1 mm there). *Between samples*: the same profile judged at 8 points inside every",
        "interval of the path resampled as finely (ṡ² linear and s̈ constant there, the rails the cubic",
        "through the samples): its largest effort or rail rate as a multiple of the limit, and where.",
        "",
        "| variant | method | least time [s] | binding (share of points) | smoothed [s] | between samples "
        "| MJ inverse error | MJ largest effort / limit | replay tracking [mm] | where regular [mm] |",
        "|---|---|---|---|---|---|---|---|---|---|",
        *(_row(res, v) for v in variants),
        "",
        *_stops(res),
    ]
    if best is not None:
        lines += [
            "",
            f"At the samples the fastest is {best['name']} ({best['method']}): "
            f"{_fmt(best['min_time'])} s for the line.",
        ]
    broken = [v for v in timed if v.get("between_samples", {}).get("ratio", 0.0) > 1.005]
    if crossing:
        lines += [
            "",
            f"{', '.join(crossing)}: det J_x changes sign between two samples of the schedule (a Type II crossing",
            "its optimiser did not avoid, or a rail jump). The limits hold at the samples, which is all a sampled",
            "parametrisation sees; the forward replay's tracking error is largest there.",
        ]
    if broken:
        worst = max(broken, key=lambda v: v["between_samples"]["ratio"])
        lines += [
            "",
            f"**Between the samples the limits do not hold**: {len(broken)} of {len(timed)} timed variants ask more "
            f"than a limit there, up to {_between(worst['between_samples'])} ({worst['name']}). These least times are",
            "those of the samples only; a machine that must keep its limits everywhere cannot follow these",
            "schedules at that speed where their rails bend sharply or their det J_x changes sign.",
        ]
    off = [v for v in timed if _off_where_regular(res, v)]
    if off:
        lines += [
            "",
            f"{', '.join(v['name'] for v in off)}: the forward replay leaves the line by more than its "
            f"{_fmt(1e3 * off[0]['mujoco_dynamics']['track_tol'])} mm at regular samples too, so the check fails "
            "there: a schedule whose rails jump between samples asks its rails for more than the feed-forward of",
            "the samples gives between them, and a replay disturbed at a Type II crossing carries its error on.",
        ]
    smoothed = [v for v in variants if "smoothed_min_time" in v]
    for v in smoothed:
        lines += [
            "",
            f"{v['name']} ({v['method']}, chosen point by point): timed as it is, its rails' jumps cost time"
            + (
                f"; smoothed into a spline it takes {_fmt(v['smoothed_min_time'])} s."
                if v["smoothed_min_time"] is not None
                else "; smoothed into a spline it has no traversal (the smoothed rails break a limit at rest)."
            ),
        ]
    return [*lines, "", "Figure: `fig12_fastest.png` in the results folder (ṡ against the maximum-velocity curve).", ""]
