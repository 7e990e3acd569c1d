"""The study's summary: the content of ``summary.json`` and the one-screen table the CLI prints."""

from __future__ import annotations

import math
from typing import Any

from prrr.config.experiment import resolved_settings
from prrr.io.tables import versions
from prrr.optim.time_optimal import NoTraversal
from prrr.sim.checks import DynamicsCheck, ReplayCheck, SimChecks, StaticCheck
from prrr.study.results import StudyResult, VariantSummary

__all__ = ["summary_dict", "summary_table", "sim_summaries", "variant_dict"]


def _static(c: StaticCheck) -> dict:
    return {
        "max_error": c.max_error,
        "max_error_at_x": c.max_error_at_x,
        "points_compared": c.points_compared,
        "tolerance": c.tolerance,
        "within_tolerance": c.within_tolerance,
    }


def _replay(c: ReplayCheck) -> dict:
    return {
        "stable": bool(c.replay.stable),
        "warnings": list(c.replay.warnings),
        "points_compared": c.points_compared,
        "max_rel_error": c.max_rel_error,
        "max_rel_error_at_x": c.max_rel_error_at_x,
        "tolerance": c.tolerance,
        "within_tolerance": c.within_tolerance,
        "near_singular_points_not_compared": c.near_singular_points_not_compared,
        "near_singular_max_rel_error": c.near_singular_max_rel_error,
        "unsettled_points": c.unsettled_points,
        "mode_changes": c.mode_changes,
        "max_tracking_error": c.max_tracking_error,
        "off_line_points": c.off_line_points,
        "first_off_line_x": c.first_off_line_x,
    }


def _dynamics(c: DynamicsCheck) -> dict:
    j = c.timed
    return {
        "traversal_time": c.traversal_time,
        "max_abs_difference_from_static": c.max_abs_difference_from_static,
        "max_abs_difference_at_x": c.max_abs_difference_at_x,
        "median_abs_difference_from_static": c.median_abs_difference_from_static,
        "median_rel_difference_from_static": c.median_rel_difference_from_static,
        "max_rel_error": j.max_rel_error,
        "max_rel_error_at_x": j.max_rel_error_at_x,
        "points_compared": j.points_compared,
        "tolerance": j.tolerance,
        "within_tolerance": j.within_tolerance,
        "replay_stable": bool(j.replay.stable),
        "replay_warnings": list(j.replay.warnings),
        "max_tracking_error": j.max_tracking_error,
        "off_track_points": j.off_track_points,
        "track_tol": j.track_tol,
        "rms_feedback_share": j.rms_feedback_share,
        "feedback_tol": j.feedback_tol,
    }


def _check(result: StaticCheck | ReplayCheck | DynamicsCheck) -> dict:
    if isinstance(result, StaticCheck):
        return _static(result)
    return _replay(result) if isinstance(result, ReplayCheck) else _dynamics(result)


def sim_summaries(sim: SimChecks) -> dict[str, dict]:
    """``summary.json``'s ``mujoco_<check>`` entries of one variant: the check's figures, or ``{"error": ...}``."""
    return {
        f"mujoco_{name}": {"error": error} if result is None else _check(result) for name, result, error in sim.ran()
    }


def variant_dict(summary: VariantSummary) -> dict[str, Any]:
    """``summary.json``'s figures of one variant, keys in their order; a field that is None where it does not
    apply (see :class:`prrr.study.results.VariantSummary`) is left out."""
    s = summary
    out: dict[str, Any] = {
        "name": s.name,
        "redundant_legs": list(s.redundant_legs),
        "method": s.method,
        "points": s.points,
        "peak_torque_norm": s.peak_torque_norm,
        "peak_at_x": s.peak_at_x,
        "peak_at_s": s.peak_at_s,
        "peak_at_u": s.peak_at_u,
        "peak_pose": list(s.peak_pose),
        "mean_torque_norm": s.mean_torque_norm,
        "max_abs_torque": s.max_abs_torque,
        "peak_objective": s.peak_objective,
        "mean_objective": s.mean_objective,
        "near_singular_points": s.near_singular_points,
        "type2_points": s.type2_points,
        "exactly_singular_points": s.exactly_singular_points,
        "det_sign_changes_at_x": list(s.det_sign_changes_at_x),
        "det_sign_changes_at_s": list(s.det_sign_changes_at_s),
        "type2_crossings_at_x": list(s.type2_crossings_at_x),
        "rail_jumps_at_x": list(s.rail_jumps_at_x),
        "type2_crossings_at_s": list(s.type2_crossings_at_s),
        "rail_jumps_at_s": list(s.rail_jumps_at_s),
        "det_sign_changes_at_u": list(s.det_sign_changes_at_u),
        "type2_crossings_at_u": list(s.type2_crossings_at_u),
        "rail_jumps_at_u": list(s.rail_jumps_at_u),
        "det_sign_changes_at_phi_deg": list(s.det_sign_changes_at_phi_deg),
        "type2_crossings_at_phi_deg": list(s.type2_crossings_at_phi_deg),
        "rail_jumps_at_phi_deg": list(s.rail_jumps_at_phi_deg),
        "min_abs_det": s.min_abs_det,
        "max_cond": s.max_cond,
        "min_link_clearance": s.min_link_clearance,
    }
    if s.infeasible_points is not None:
        out["infeasible_points"] = s.infeasible_points
        out[f"infeasible_stretches_{s.along}"] = [list(r) for r in s.infeasible_stretches or ()]
        if s.infeasible_stretches_phi_deg is not None:
            out["infeasible_stretches_phi_deg"] = [list(r) for r in s.infeasible_stretches_phi_deg]
        out["binding_constraints"] = dict(s.binding_constraints or ())
    if s.rail_travel is not None:
        out["rail_travel"] = s.rail_travel
        out["largest_rail_step"] = s.largest_rail_step
        out["max_abs_force"] = s.max_abs_force
    if s.evaluations is not None:
        out["evaluations"] = s.evaluations
        out["iterations"] = s.iterations
    if s.sign_reported:
        out["sign_lost_at_x"] = s.sign_lost_at_x
        out["sign_lost_at_s"] = s.sign_lost_at_s
        out["sign_lost_at_u"] = s.sign_lost_at_u
        out["sign_lost_at_phi_deg"] = s.sign_lost_at_phi_deg
    for key in _TIMED_KEYS:
        value = getattr(s, key)
        if value is not None:
            out[key] = value
    if s.fastest:
        out.update(_fastest(s))
    return out


def _stop(stop: NoTraversal | None, at_x: tuple[float, float] | None = None) -> dict[str, Any] | None:
    if stop is None:
        return None
    out: dict[str, Any] = {"from_s": stop.from_s, "to_s": stop.to_s}
    if at_x is not None:
        out["from_x"], out["to_x"] = at_x
    return {**out, "limit": stop.limit}


def _fastest(s: VariantSummary) -> dict[str, Any]:
    """``summary.json``'s figures of the fastest traversal: ``min_time`` (null without one), then
    ``no_traversal`` {from_s, to_s (the place u [m]), from_x, to_x (on a line along x), limit} where there is
    none, the share of the samples at which each limit binds, and for a per-point schedule the same smoothed."""
    out: dict[str, Any] = {"min_time": s.min_time}
    if s.no_traversal is not None:
        out["no_traversal"] = _stop(s.no_traversal, s.no_traversal_x if s.along == "x" else None)
    out["binding_share"] = dict(s.binding_share or ())
    if s.between_samples_ratio is not None:
        out["between_samples"] = {"ratio": s.between_samples_ratio, "at_u": s.between_samples_at_u}
        if s.along == "x":
            out["between_samples"]["at_x"] = s.between_samples_at_x
    if s.method != "none" and (s.smoothed_min_time is not None or s.smoothed_no_traversal is not None):
        out["smoothed_min_time"] = s.smoothed_min_time
        if s.smoothed_no_traversal is not None:
            out["smoothed_no_traversal"] = _stop(s.smoothed_no_traversal)
    return out


#: ``summary.json``'s figures of a timed variant (:class:`prrr.study.results.VariantSummary`), where they apply.
_TIMED_KEYS = (
    "duration",
    "peak_dynamic_torque_norm",
    "rms_dynamic_torque_norm",
    "max_rail_speed",
    "max_rail_accel",
    "max_dynamic_rail_force",
)


def summary_dict(study: StudyResult) -> dict:
    """The content of ``summary.json``: settings, versions, seed and per-variant figures (no wall times)."""
    exp = study.experiment
    variants = []
    for res in study.variants:
        s = variant_dict(res.summary())
        s.update(sim_summaries(res.sim))
        if res.tradeoff is not None:
            s["tradeoff"] = [row._asdict() for row in res.tradeoff]
        variants.append(s)
    return {
        "experiment": exp.name,
        "source": exp.source,
        "settings": resolved_settings(exp),
        "seed": exp.optimizer.seed,
        "notes": list(getattr(exp, "notes", ())),
        "objective": exp.optimizer.objective,
        "wrench": exp.wrench(),
        "points": len(exp.poses()),
        "thresholds": {"cond_max": exp.thresholds.cond_max, "type1_min": exp.thresholds.type1_min},
        "versions": versions(),
        "variants": variants,
    }


def _binding_text(summary: VariantSummary) -> str:
    """The limits that bind at a variant's infeasible points, the most often binding first, with their counts."""
    binding = sorted(summary.binding_constraints or (), key=lambda item: (-item[1], item[0]))
    return ", ".join(f"{name} ({n})" for name, n in binding) or "-"


def _millimetres(metres: float) -> str:
    """A length [m] in millimetres with one decimal, '-' where it is undefined."""
    return f"{1e3 * metres:.1f}" if math.isfinite(metres) else "-"


def summary_table(study: StudyResult) -> str:
    """One screen of text: per variant the peak and mean torque norm, where the peak is, singular points,
    and under constraints the infeasible points and the limits that bind there.

    Where the path is a line along x (the paper's), places are given by x; on a path that turns by u
    with φ (:meth:`prrr.core.trajectory.Trajectory.places`); on any other by the path length s from the
    first point (and summary.json also gives the pose of the peak).
    """
    exp = study.experiment
    by_x, turns = exp.trajectory.by_x, exp.trajectory.turns
    at = "x" if by_x else "u" if turns else "s"
    limited = any(res.violations is not None for res in study.variants)
    head = f"{'variant':<16}{'method':<11}{'peak ‖τ‖ [N·m]':>16}{f'at {at} [m]':>10}"
    head += f"{'φ [°]':>8}" if turns else ""
    head += f"{'mean ‖τ‖':>11}{'near-sing.':>11}" + (f"{'infeasible':>11}" if limited else "")
    head += f"{'max|f| [N]':>12}{'MJ static':>11}{'replay (at x)' if by_x else 'replay':>18}{'off line':>9}"
    head += f"{'clearance [mm]':>16}"
    head += "  binding" if limited else ""
    lines = [
        f"{exp.name}: {len(exp.poses())} points, load {exp.load.force:g} N, objective {exp.optimizer.objective}",
        head,
        "-" * len(head),
    ]
    left_out = []
    for res in study.variants:
        s = res.summary()
        f = f"{s.max_abs_force:.3g}" if s.max_abs_force is not None else "-"
        st, rp = res.sim.static, res.sim.replay
        if st is not None and st.max_error is not None:
            mj = f"{st.max_error:.1e}"
        else:
            mj = "FAILED" if res.sim.static_error is not None else "-"
        if rp is not None and rp.max_rel_error is not None:
            replay = f"{rp.max_rel_error:.1e}" + (f" ({rp.max_rel_error_at_x:.3f})" if by_x else "")
            off = str(rp.off_line_points)
        else:
            replay, off = ("FAILED" if res.sim.replay_error is not None else "-"), "-"
        if rp is not None and not rp.replay.stable:
            replay = "UNSTABLE"
        if rp is not None and rp.points_left_out:
            replay += "*"
            left_out.append(
                f"  {s.name}: {rp.points_left_out} of {s.points} ({rp.unsettled_points} not settled, "
                f"{rp.near_singular_points_not_compared} with cond(J_x) > {rp.cond_max:g})"
            )
        place = {"x": s.peak_at_x, "u": s.peak_at_u, "s": s.peak_at_s}[at]
        line = f"{s.name:<16}{s.method:<11}{s.peak_torque_norm:>16.4g}{place:>10.3f}"
        line += f"{math.degrees(s.peak_pose[2]):>8.1f}" if turns else ""
        line += f"{s.mean_torque_norm:>11.4g}{s.near_singular_points:>11d}"
        line += f"{'-' if s.infeasible_points is None else s.infeasible_points:>11}" if limited else ""
        line += f"{f:>12}{mj:>11}{replay:>18}{off:>9}{_millimetres(s.min_link_clearance):>16}"
        lines.append(line + (f"  {_binding_text(s)}" if limited else ""))
    track_mm = 1e3 * exp.mujoco.replay_settings.track_tol
    lines.append("MJ static: max |e_mj - e| / max(1, |e|) over the points.  replay: max relative error against the")
    lines.append(
        "analytic efforts of the configuration reached.  "
        f"off line: points the simulated platform missed by > {track_mm:g} mm."
    )
    lines.append(
        "clearance: the least distance between links of different legs and between the links and the platform's"
    )
    lines.append("edges along the path (all in one layer; constraints.link_clearance_min keeps it).")
    if turns:
        radius = 1e3 * exp.manipulator.platform_radius
        lines.append(f"at u: the place along the path, its length in (x, y, R·φ), R = {radius:.4g} mm the platform's")
        lines.append("size (u advances where the platform turns, s does not).  φ: the platform's angle at the peak.")
    if limited:
        lines.append(
            "infeasible: points where no rails keep every constraint (without rails: where the one configuration"
        )
        lines.append("breaks one).  binding: the limit exceeded most at those points (how many), most often first.")
    if left_out:
        lines.append("*: points left out of the replay comparison (a point can have both reasons):")
        lines += left_out
    return "\n".join(lines + _fastest_table(study) + _timed_table(study))


def _figure(value: float | None, spec: str) -> str:
    return "-" if value is None or not math.isfinite(value) else format(value, spec)


def _timed_table(study: StudyResult) -> list[str]:
    """The table of the variants moving along the timed trajectory (efforts with inertia); [] without timing."""
    rows = [(res, res.summary()) for res in study.variants if res.timed is not None]
    if not rows:
        return []
    duration = rows[0][1].duration
    optimal = rows[0][1].fastest
    head = f"{'variant':<16}" + (f"{'time [s]':>10}" if optimal else "")
    head += f"{'peak ‖τ‖ dyn':>14}{'RMS ‖τ‖ dyn':>13}{'max |ρ̇| [m/s]':>15}{'max |ρ̈| [m/s²]':>16}"
    head += f"{'max |f| dyn [N]':>17}{'MJ dyn':>9}{'track [mm]':>12}{'feedback':>10}"
    when = "in each variant's least time" if optimal else f"in {_figure(duration, '.4g')} s"
    lines = ["", f"moving: the trajectory {when}, efforts with inertia [N·m, N]", head]
    lines.append("-" * len(head))
    for res, s in rows:
        line = f"{s.name:<16}" + (f"{_figure(s.duration, '.4g'):>10}" if optimal else "")
        line += f"{_figure(s.peak_dynamic_torque_norm, '.4g'):>14}"
        line += f"{_figure(s.rms_dynamic_torque_norm, '.4g'):>13}"
        line += f"{_figure(s.max_rail_speed, '.3g'):>15}{_figure(s.max_rail_accel, '.3g'):>16}"
        line += f"{_figure(s.max_dynamic_rail_force, '.3g'):>17}"
        judged = res.sim.dynamics.timed if res.sim.dynamics is not None else None
        mj = "-" if judged is None else _figure(judged.max_rel_error, ".1e")
        track = "-" if judged is None or judged.max_tracking_error is None else _millimetres(judged.max_tracking_error)
        share = "-" if judged is None else _figure(judged.rms_feedback_share, ".2%")
        lines.append(line + f"{mj:>9}{track:>12}{share:>10}")
    lines.append(
        "RMS: over time (trapezoid rule).  ρ̇, ρ̈: the actuated rails' rates (the C² cubic through a quasi-static"
    )
    lines.append(
        "schedule's samples; a dynamic schedule's own).  MJ dyn: MuJoCo's inverse dynamics at the exact states,"
    )
    lines.append("max relative difference from the analytic efforts.  track, feedback: MuJoCo's forward replay in time")
    lines.append("driven by them: its largest tracking error, and the servos' RMS share of the efforts applied.")
    return lines


def _fastest_table(study: StudyResult) -> list[str]:
    """The table of each variant's fastest traversal (``time_optimal``); [] with any other timing."""
    rows = [res.summary() for res in study.variants if res.fastest is not None]
    if not rows:
        return []
    by_x = study.experiment.trajectory.by_x
    at = "x" if by_x else "u"
    head = f"{'variant':<16}{'method':<11}{'least time [s]':>15}  {'binding (share of points)':<44}{'smoothed [s]':>13}"
    head += f"{'between':>9}"
    lines = ["", "fastest: each variant's schedule from rest to rest as fast as its limits allow", head]
    lines.append("-" * len(head))
    for s in rows:
        smoothed = "" if s.smoothed_min_time is None and s.smoothed_no_traversal is None else "none"
        if s.smoothed_min_time is not None:
            smoothed = f"{s.smoothed_min_time:.4g}"
        if s.min_time is None and s.no_traversal is not None:
            span = s.no_traversal_x if by_x and s.no_traversal_x is not None else s.no_traversal[:2]
            what = f"none: {s.no_traversal.limit} at rest, {at} = {span[0]:.4g}..{span[1]:.4g} m"
            lines.append(f"{s.name:<16}{s.method:<11}{'-':>15}  {what:<44}{smoothed:>13}{'-':>9}")
            continue
        share = sorted(s.binding_share or (), key=lambda item: -item[1])
        text = ", ".join(f"{name} {value:.0%}" for name, value in share[:3]) or "-"
        between = "-" if s.between_samples_ratio is None else f"{s.between_samples_ratio:.3g}×"
        line = f"{s.name:<16}{s.method:<11}{_figure(s.min_time, '.4g'):>15}  {text:<44}{smoothed:>13}"
        lines.append(line + f"{between:>9}")
    lines.append("least time: TOPP-RA on the samples, under torque_max, rail_force_max (with inertia), the rails'")
    lines.append("speed and acceleration limits and timing.speed_max.  none: even at rest a limit breaks there.")
    lines.append("smoothed: a per-point schedule's time once smoothed into a spline (its jumps cost time as it is).")
    lines.append("between: the largest effort or rail rate over its limit between the samples (the limits are kept")
    lines.append("at the samples; inf: a singular pose passed between two of them).")
    return lines
