"""Every setting of a checked experiment, defaults filled in, as the mapping of an experiment file.

``summary.json`` stores :func:`resolved_settings` as ``settings``, so that a results folder says exactly
what produced it, and ``parse_experiment(resolved_settings(exp))`` is ``exp`` again.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from prrr.config.parser import TOP_KEYS
from prrr.config.specs import Experiment, OptimizerSpec
from prrr.core.inertia import MassDescription
from prrr.core.timing import Timing
from prrr.core.trajectory import Arc, Line, Trajectory
from prrr.optim import OPTIMISERS

__all__ = ["resolved_settings"]


def _degrees(radians: float) -> float:
    """``radians`` in degrees, as the shortest decimal that reads back (through ``math.radians``) to it."""
    for digits in range(1, 18):
        deg = float(f"{math.degrees(radians):.{digits}g}")
        if math.radians(deg) == radians:
            return deg
    return math.degrees(radians)


def _one_or_three(values: tuple) -> Any:
    """Three equal per-leg values as one (as a file may write them), else the list of three."""
    items = [list(v) if isinstance(v, tuple) else v for v in values]
    return items[0] if all(v == items[0] for v in items) else items


def _fields(obj: Any) -> dict:
    """A settings dataclass as a mapping of its fields (nested dataclasses as mappings, tuples as lists)."""
    out = {}
    for f in dataclasses.fields(obj):
        if f.init and not f.name.startswith("_"):
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value):
                value = _fields(value)
            elif isinstance(value, tuple):
                value = list(value)
            out[f.name] = value
    return out


def _inertia_settings(d: MassDescription) -> dict:
    """``manipulator.inertia``: every key of the material, and the parts' values the file gave (per-leg
    values as one where the legs agree; ``carriage_mass`` instead of ``slider_mass``)."""

    def legs(values: Any) -> Any:
        return _one_or_three(tuple(values.tolist()))

    out: dict[str, Any] = _fields(d.material)
    links = {k: legs(v) for k, v in (("mass", d.link_mass), ("inertia", d.link_inertia)) if v is not None}
    plate = (("mass", d.platform_mass), ("inertia", d.platform_inertia), ("com", d.platform_com))
    platform = {k: v.tolist() if k == "com" else v for k, v in plate if v is not None}
    if links:
        out["links"] = links
    if platform:
        out["platform"] = platform
    if d.carriage_mass is not None:  # in place of the material's slider_mass, as a file gives it
        del out["slider_mass"]
        out["carriage_mass"] = legs(d.carriage_mass)
    return out


def _optimizer_settings(spec: OptimizerSpec) -> dict:
    return {
        "method": spec.method,
        "objective": spec.objective,
        "characteristic_length": spec.characteristic_length,
        "seed": spec.seed,
        **{name: _fields(spec.of(name)) for name in OPTIMISERS},
    }


def _differences(mapping: dict, base: dict) -> dict:
    """The entries of ``mapping`` that differ from ``base``'s, sub-mappings compared entry by entry."""
    out = {}
    for key, value in mapping.items():
        if isinstance(value, dict):
            sub = _differences(value, base[key])
            if sub:
                out[key] = sub
        elif value != base[key] or type(value) is not type(base[key]):
            out[key] = value
    return out


def _trajectory_settings(t: Trajectory) -> dict:
    """A trajectory as the mapping of its form (a ``file`` as the ``waypoints`` it held, so that the
    settings do not depend on a file that may change)."""
    out: dict[str, Any]
    first = t.segments[0]
    if t.form == "line":
        assert isinstance(first, Line)  # the forms' segments: line one Line, arc one Arc, the others Lines
        out = {"start": list(first.start[:2]), "end": list(first.end[:2]), "phi_deg": _degrees(first.start[2])}
    elif t.form == "arc":
        assert isinstance(first, Arc)
        phi = [_degrees(first.phi_start), _degrees(first.phi_end)]
        out = {
            "arc": {
                "center": list(first.center),
                "radius": first.radius,
                "start_deg": _degrees(first.start_angle),
                "end_deg": _degrees(first.end_angle),
            },
            "phi_deg": phi[0] if phi[0] == phi[1] else phi,
        }
    else:
        lines = [seg for seg in t.segments if isinstance(seg, Line)]
        assert len(lines) == len(t.segments)
        points = [lines[0].start] + [seg.end for seg in lines]
        out = {"waypoints": [[p[0], p[1], _degrees(p[2])] for p in points]}
    return {**out, "step": t.step, "step_deg": _degrees(t.step_phi)}


def _timing_settings(timing: Timing) -> dict:
    """A timing as the mapping of ``trajectory.timing`` (a file's t column as the waypoints' ``times``)."""
    if timing.times is not None:
        return {"times": list(timing.times)}
    out: dict[str, Any] = {"profile": timing.profile}
    for name in ("duration", "speed", "accel", "speed_max"):
        if getattr(timing, name) is not None:
            out[name] = getattr(timing, name)
    return out


def resolved_settings(exp: Experiment) -> dict:
    """Every setting of ``exp``, defaults filled in, as the mapping of an experiment file.

    The keys and units are the file's (``rail_angles_deg``, ``phi_deg`` in degrees; ``max_rail_step``
    where the file gave ``rail_speed`` and ``traversal_time``); a variant has ``optimizer`` only where
    it differs from the experiment's (those entries only). ``parse_experiment(resolved_settings(exp))`` is ``exp`` again
    (but for ``raw``); ``summary.json`` stores it as ``settings``, so that a results folder says exactly
    what produced it.
    """
    m, t, load = exp.manipulator, exp.trajectory, exp.load
    out: dict[str, Any] = {"name": exp.name}
    if isinstance(exp.raw, dict) and "description" in exp.raw:
        out["description"] = exp.raw["description"]
    out["manipulator"] = {
        **({"base_side": m.base_side} if m.base_side is not None else {"base_points": m.base_points.tolist()}),
        **(
            {"platform_side": m.platform_side}
            if m.platform_side is not None
            else {"platform_points": m.platform_points.tolist()}
        ),
        "proximal": _one_or_three(m.proximal),
        "distal": _one_or_three(m.distal),
        "working_mode": m.working_mode,
        "rail_angles_deg": [_degrees(a) for a in m.rail_angles],
        "rail_limits": _one_or_three(m.rail_limits),
        "inertia": _inertia_settings(exp.inertia),
    }
    out["trajectory"] = _trajectory_settings(t)
    if exp.timing is not None:
        out["trajectory"]["timing"] = _timing_settings(exp.timing)
    out["load"] = {
        "force": load.force,
        "direction": load.direction if isinstance(load.direction, str) else list(load.direction),
        "moment": load.moment,
    }
    out["optimizer"] = _optimizer_settings(exp.optimizer)
    out["variants"] = []
    for v in exp.variants:
        item: dict[str, Any] = {"name": v.name, "redundant_legs": list(v.manipulator.redundant_legs)}
        if v.optimizer != exp.optimizer:
            item["optimizer"] = _differences(_optimizer_settings(v.optimizer), out["optimizer"])
        if v.constraints != exp.constraints:
            item["constraints"] = _differences(_fields(v.constraints), _fields(exp.constraints))
        out["variants"].append(item)
    if exp.constraints.any:  # a file without limits has no constraints: section to resolve
        out["constraints"] = _fields(exp.constraints)
    out = {key: out[key] for key in TOP_KEYS if key in out}  # the file's order
    out["singularity"] = _fields(exp.thresholds)
    out["mujoco"] = _fields(exp.mujoco)
    out["video"] = _fields(exp.video)
    if exp.workspace is not None:
        ws = exp.workspace
        phi = [_degrees(p) for p in ws.phi]
        out["workspace"] = {
            "x": list(ws.x),
            "y": list(ws.y),
            "step": ws.step,
            "phi_deg": phi if len(phi) > 1 else phi[0],
            "warm_start": ws.warm_start,
        }
    return out
