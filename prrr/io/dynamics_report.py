"""The report's section on the machine moving: timed experiments' efforts with inertia, and MuJoCo's verdict.

Every number is read from a results folder's ``summary.json`` (the timed fields of
:class:`prrr.study.results.VariantSummary` and its ``mujoco_dynamics`` entry), never computed here
beyond the savings in per cent. :func:`moving_section` is called by :func:`prrr.io.report.write_report`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from prrr.io.names import key_slug
from prrr.io.sweep_tables import SweepTable
from prrr.io.tables import Results
from prrr.io.timed_figures import DYNAMIC_TORQUES, RAIL_SPEEDS

__all__ = ["moving_section", "durations_lines", "DYNAMIC_METHOD", "DURATION_SWEEP", "DURATION_KEY"]

#: The method whose schedules are chosen on the efforts with inertia.
DYNAMIC_METHOD = "dynamic"
#: The sweep file of the peak against the traversal time (``experiments/<name>.yaml``), and its key path.
DURATION_SWEEP = "sweep_duration"
DURATION_KEY = "trajectory.timing.duration"


def _fmt(v: Any, digits: int = 3) -> str:
    """``digits`` significant digits; whole numbers from 1000 up (31700, not 3.17e+04); — for none."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:.0f}" if 1e3 <= abs(v) < 1e9 else f"{v:.{digits}g}"


def _saved(value: float, reference: float) -> str:
    """How much lower ``value`` is than ``reference``, in per cent; or how many times it is where it is higher."""
    if value > reference:
        return f"{value / reference:.3g}× as much"
    return f"{100.0 * (1.0 - value / reference):.1f} %"


def _timed(res: Results) -> list[dict[str, Any]]:
    """The variants of ``res`` with timed figures (none of an untimed experiment)."""
    return [v for v in res.summary["variants"] if "peak_dynamic_torque_norm" in v]


def _effort_table(variants: list[dict[str, Any]]) -> list[str]:
    """Per variant: peak ‖τ‖ static and with inertia, RMS with inertia, savings against the 3-RRR, rails."""
    rrr = next((v for v in variants if not v["redundant_legs"]), None)
    lines = [
        "| variant | method | peak ‖τ‖ static [N·m] | peak ‖τ‖ with inertia [N·m] | RMS ‖τ‖ with inertia [N·m] "
        "| saved vs 3-RRR (peak / RMS) | max rail speed [m/s] | max rail accel [m/s²] | max \\|f\\| with inertia [N] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for v in variants:
        peak, rms = v["peak_dynamic_torque_norm"], v["rms_dynamic_torque_norm"]
        saved = "—"
        if rrr is not None and v is not rrr:
            saved = f"{_saved(peak, rrr['peak_dynamic_torque_norm'])} / {_saved(rms, rrr['rms_dynamic_torque_norm'])}"
        lines.append(
            f"| {v['name']} | {v['method']} | {_fmt(v['peak_torque_norm'])} | {_fmt(peak)} | {_fmt(rms)} | {saved} "
            f"| {_fmt(v.get('max_rail_speed'))} | {_fmt(v.get('max_rail_accel'))} "
            f"| {_fmt(v.get('max_dynamic_rail_force'))} |"
        )
    return lines


def _against(value: float, reference: float) -> str:
    """``value`` against ``reference``: ``6.9 % lower``, or ``1.05× as high`` where it is higher."""
    if value > reference:
        return f"{value / reference:.3g}× as high"
    return f"{100.0 * (1.0 - value / reference):.1f} % lower"


def _dynamic_savings(variants: list[dict[str, Any]]) -> list[str]:
    """One line per dynamic schedule: its torque with inertia against the quasi-static schedules of the same legs."""
    lines = []
    for d in (v for v in variants if v["method"] == DYNAMIC_METHOD):
        others = [v for v in variants if v["redundant_legs"] == d["redundant_legs"] and v["method"] != DYNAMIC_METHOD]
        if not others:
            continue
        peak, rms = d["peak_dynamic_torque_norm"], d["rms_dynamic_torque_norm"]
        against = "; ".join(
            f"against {o['name']} ({o['method']}: {_fmt(o['peak_dynamic_torque_norm'])} / "
            f"{_fmt(o['rms_dynamic_torque_norm'])} N·m): peak {_against(peak, o['peak_dynamic_torque_norm'])}, "
            f"RMS {_against(rms, o['rms_dynamic_torque_norm'])}"
            for o in others
        )
        lines.append(f"- {d['name']} (peak {_fmt(peak)}, RMS {_fmt(rms)} N·m with inertia) {against}.")
    return lines


def _judge_table(variants: list[dict[str, Any]]) -> list[str]:
    """MuJoCo's inverse dynamics at the exact states and its forward replay, per variant that has them."""
    judged = [v for v in variants if "max_rel_error" in v.get("mujoco_dynamics", {})]
    if not judged:
        return ["*No MuJoCo judge in these results (run without --no-mujoco to include it).*"]
    lines = [
        "| variant | inverse dynamics: max relative error | tolerance | replay: max tracking error [mm] "
        "| off-track samples | feedback share (RMS) |",
        "|---|---|---|---|---|---|",
    ]
    for v in judged:
        d = v["mujoco_dynamics"]
        track = d.get("max_tracking_error")
        share = d.get("rms_feedback_share")
        lines.append(
            f"| {v['name']} | {_fmt(d['max_rel_error'], 2)} | {d['tolerance']:g} "
            f"| {_fmt(None if track is None else 1e3 * track)} | {d['off_track_points']} "
            f"| {'—' if share is None else f'{100 * share:.3g} %'} |"
        )
    return lines


def _experiment(res: Results) -> list[str]:
    """One timed experiment's part of the section; nothing when it is not timed."""
    variants = _timed(res)
    if not variants:
        return []
    timing = res.summary["settings"]["trajectory"]["timing"]
    profile = timing.get("profile", "constant")
    folder, source = f"results/{res.folder.name}", Path(res.summary["source"]).name
    lines = [
        f"### `experiments/{source}`: the line in {variants[0]['duration']:g} s ({profile} profile)",
        "",
        *_effort_table(variants),
        "",
    ]
    savings = _dynamic_savings(variants)
    if savings:
        lines += [
            "The dynamic schedule (rails smooth in time, chosen on the efforts with inertia) against the",
            "quasi-static schedules of the same legs, all moving (peak / RMS ‖τ‖ with inertia):",
            "",
        ]
        lines += [*savings, ""]
    lines += ["MuJoCo as the judge:", "", *_judge_table(variants), ""]
    lines += [f"Figures: `{folder}/{DYNAMIC_TORQUES}`, `{folder}/{RAIL_SPEEDS}`.", ""]
    return lines


def durations_lines(table: SweepTable) -> list[str]:
    """The peak ‖τ‖ with inertia of every variant at every traversal time of :data:`DURATION_SWEEP`'s table."""
    if table.paths != (DURATION_KEY,) or "peak_dynamic_torque_norm" not in table.columns:
        return []
    times = list(dict.fromkeys(r.values[0] for r in table.rows))
    peak = {(r.values[0], r.variant): r.number("peak_dynamic_torque_norm") for r in table.computed()}
    lines = [
        f"### The peak against the traversal time (`experiments/{DURATION_SWEEP}.yaml`)",
        "",
        "Peak ‖τ‖ with inertia [N·m] of each variant, the line traversed in the time at the head of the column:",
        "",
        "| variant | " + " | ".join(f"{t} s" for t in times) + " |",
        "|---|" + "---|" * len(times),
    ]
    for name in table.variants:
        lines.append(f"| {name} | " + " | ".join(_fmt(peak.get((t, name))) for t in times) + " |")
    slug = key_slug(DURATION_KEY)
    return [*lines, "", f"Figure: `results/{DURATION_SWEEP}/sweep_{slug}_moving.png`.", ""]


def moving_section(*timed: Results, durations: SweepTable | None = None) -> list[str]:
    """The section of the timed experiments ``timed`` (in the order given) and of the traversal-time sweep
    ``durations``; nothing when none is timed."""
    parts = [line for res in timed for line in _experiment(res)]
    parts += durations_lines(durations) if durations is not None else []
    if not parts:
        return []
    return [
        "## Beyond statics: the machine moving",
        "",
        "With `trajectory.timing` every sample has a time: the platform moves, the rails move with it, and the",
        "efforts include the inertia of carriages, links and platform (`manipulator.inertia`). ‖τ‖ over the",
        "three revolute torques; RMS over time (trapezoid rule); rail figures over the actuated rails. The",
        "inverse-dynamics error is MuJoCo's `mj_inverse` at the exact states of the motion against the analytic",
        "efforts; the forward replay drives MuJoCo in time with them as feed-forward plus the servos' feedback",
        "(tracking error; the feedback's RMS share of the efforts is small where the model is right).",
        "",
        *parts,
    ]
