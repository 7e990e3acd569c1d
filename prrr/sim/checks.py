"""MuJoCo checks of a study variant: the glue between :mod:`prrr.pipeline` and :mod:`prrr.sim`.

Each check stores a dict in ``VariantResult.sim`` (arrays of shape (P, 3) and a ``summary`` dict):

- ``static``: efforts recovered from MuJoCo's equations of motion at the analytic configuration;
  summary ``max_error`` = max |e_mj − e| / max(1, |e|) over every effort and point, and where.
- ``replay``: the quasi-static forward simulation; ``tau_ref`` are the analytic efforts of the
  configuration MuJoCo actually reached (its pose, rails and elbows, even where it left the working mode
  or the line), and ``max_rel_error`` = max over settled points with cond(J_x) ≤ cond_max of
  ‖e_sim − e_ref‖∞ / ‖e_ref‖∞ (the revolute torques and, for rails, the forces times L). Where the
  simulated platform left the line or the working mode is counted and reported separately: that is the
  mechanism failing to do what the analysis assumes, not a disagreement of the two computations.
- ``dynamics``: efforts including inertia along a timed traversal, and how far they are from the static ones.
"""

from __future__ import annotations

import sys

import numpy as np

from prrr.errors import SimulationError
from prrr.sim.dynamics import DynamicsSettings, inverse_dynamics
from prrr.sim.replay import ReplaySettings, reached_legs, replay
from prrr.sim.static_check import static_efforts
from prrr.singularity import indicators
from prrr.statics import efforts

__all__ = ["simulate_variant", "static_summary", "replay_summary"]


def static_summary(x: np.ndarray, tau, force, tau_mj, force_mj) -> dict:
    """Largest scaled disagreement between MuJoCo and analytic efforts, and where."""
    err = np.concatenate(
        [
            np.abs(tau_mj - tau) / np.maximum(1.0, np.abs(tau)),
            np.abs(force_mj - force) / np.maximum(1.0, np.abs(force)),
        ],
        axis=1,
    )
    finite = np.isfinite(err).all(axis=1)
    per_point = np.where(finite, err.max(axis=1, initial=0.0, where=np.isfinite(err)), np.nan)
    i = int(np.nanargmax(per_point)) if finite.any() else 0
    return {
        "max_error": float(per_point[i]) if finite.any() else None,
        "max_error_at_x": float(x[i]),
        "points_compared": int(finite.sum()),
        "tolerance": 1e-6,
        "within_tolerance": bool(finite.any() and np.nanmax(per_point) <= 1e-6),
    }


def replay_summary(
    x, sim_tau, sim_force, ref_tau, ref_force, cond, cond_max: float, length: float, rr, track_tol: float = 1e-3
) -> dict:
    """Relative disagreement of the replay with the analytic efforts at the reached pose."""
    sim = np.concatenate([sim_tau, length * sim_force], axis=1)
    ref = np.concatenate([ref_tau, length * ref_force], axis=1)
    scale = np.max(np.abs(ref), axis=1)
    rel = np.max(np.abs(sim - ref), axis=1) / np.maximum(scale, 1e-12)
    regular = np.isfinite(rel) & (cond <= cond_max) & rr.settled
    i = int(np.nanargmax(np.where(regular, rel, -1.0))) if regular.any() else 0
    out = {
        "stable": bool(rr.stable),
        "warnings": list(rr.warnings),
        "points_compared": int(regular.sum()),
        "max_rel_error": float(rel[i]) if regular.any() else None,
        "max_rel_error_at_x": float(x[i]) if regular.any() else None,
        "tolerance": 0.02,
        "within_tolerance": bool(regular.any() and rel[regular].max() <= 0.02),
        "near_singular_points_not_compared": int(np.count_nonzero(np.isfinite(rel) & ~(cond <= cond_max))),
        "near_singular_max_rel_error": (
            float(np.nanmax(rel[~(cond <= cond_max)])) if np.any(np.isfinite(rel) & ~(cond <= cond_max)) else None
        ),
        "unsettled_points": int(np.count_nonzero(~rr.settled)),
        "mode_changes": int(np.count_nonzero(~rr.same_mode)),
        "max_tracking_error": float(np.nanmax(rr.tracking_error)) if np.isfinite(rr.tracking_error).any() else None,
        "off_line_points": int(np.count_nonzero(rr.tracking_error > track_tol)),
        "first_off_line_x": (
            float(x[np.argmax(rr.tracking_error > track_tol)]) if np.any(rr.tracking_error > track_tol) else None
        ),
    }
    return out


def simulate_variant(exp, res, progress=None) -> dict:
    """Run the MuJoCo checks that ``exp.mujoco`` enables for one variant; returns them by name.

    A model that fails to compile, or a check that fails in MuJoCo, is reported for that variant (one line
    on stderr, and ``{"summary": {"error": ...}}``); the other variants and checks go on.
    """
    sim = {}
    for check in ("static", "replay", "dynamics"):
        if not getattr(exp.mujoco, {"static": "static_check"}.get(check, check)):
            continue
        try:
            sim[check] = _CHECKS[check](exp, res, progress)
        except SimulationError as exc:
            print(f"prrr: {res.variant.name}: MuJoCo {check} failed: {exc}", file=sys.stderr)
            sim[check] = {"summary": {"error": str(exc)}}
    return sim


def _static(exp, res, progress=None) -> dict:
    manip = res.variant.manipulator
    wrench = np.broadcast_to(res.wrench, res.poses.shape)
    mj = static_efforts(manip, res.poses, res.rho, wrench)
    out = {
        "tau": mj.tau,
        "force": mj.force,
        "summary": static_summary(res.poses[:, 0], res.efforts.tau, res.efforts.force, mj.tau, mj.force),
    }
    return out


def _replay(exp, res, progress=None) -> dict:
    spec = exp.mujoco
    manip = res.variant.manipulator
    x = res.poses[:, 0]
    wrench = np.broadcast_to(res.wrench, res.poses.shape)
    name = res.variant.name
    settings = spec.replay_settings or ReplaySettings()
    label = f"{name} replay"

    def tick(done: int, total: int) -> None:
        if progress is not None:
            progress(label, done, total)

    rr = replay(manip, res.poses, res.rho, wrench, settings, progress=tick)
    with np.errstate(all="ignore"):
        legs, _ = reached_legs(manip, rr)
        ref = efforts(manip, legs, res.wrench)
        cond = indicators(manip, legs, exp.thresholds).cond
    summary = replay_summary(
        x,
        rr.tau,
        rr.force,
        ref.tau,
        ref.force,
        cond,
        exp.thresholds.cond_max,
        res.variant.optimizer.characteristic_length,
        rr,
        settings.track_tol,
    )
    out = {
        "pose": rr.pose,
        "tau": rr.tau,
        "force": rr.force,
        "tau_ref": ref.tau,
        "force_ref": ref.force,
        "qpos": rr.qpos,
        "frames_qpos": rr.frames_qpos,
        "result": rr,
        "summary": summary,
    }
    if not rr.stable:
        print(
            f"prrr: {name}: MuJoCo replay went unstable: {'; '.join(rr.warnings) or 'non-finite state'}",
            file=sys.stderr,
        )
    return out


def _dynamics(exp, res, progress=None) -> dict:
    spec = exp.mujoco
    manip = res.variant.manipulator
    wrench = np.broadcast_to(res.wrench, res.poses.shape)
    settings = spec.dynamics_settings or DynamicsSettings()
    dyn = inverse_dynamics(manip, res.poses, res.rho, wrench, settings)
    tau, force = dyn[0], dyn[1]
    diff = np.abs(tau - res.efforts.tau)
    per_point = np.nanmax(diff, axis=1)
    scale = np.nanmax(np.abs(res.efforts.tau), axis=1)
    regular = ~res.singular & np.isfinite(per_point)
    i = int(np.nanargmax(per_point))
    out = {
        "tau": tau,
        "force": force,
        "summary": {
            "traversal_time": settings.traversal_time,
            "max_abs_difference_from_static": float(per_point[i]),
            "max_abs_difference_at_x": float(res.poses[i, 0]),
            "median_abs_difference_from_static": float(np.nanmedian(per_point)),
            "median_rel_difference_from_static": float(np.nanmedian(per_point[regular] / scale[regular]))
            if regular.any()
            else None,
        },
    }
    return out


_CHECKS = {"static": _static, "replay": _replay, "dynamics": _dynamics}
