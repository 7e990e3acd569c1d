"""The experiment file's parser: a parsed YAML document in, a checked :class:`~prrr.config.specs.Experiment` out.

An experiment file names a manipulator, a trajectory, a load, the variants to compare (which legs
are redundant) and how to optimise them, and what to simulate and render. Every key but ``name`` has
the paper's value as its default; ``experiments/paper.yaml`` lists them all with units. Unknown keys,
wrong types and out-of-range values are refused with the file, the key path and what was expected.
Each optimiser's settings section is read generically from its registry entry
(:data:`prrr.optim.OPTIMISERS`), so that a new method needs nothing here.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from prrr.config.feasible import check_feasible
from prrr.config.memory import check_memory
from prrr.config.poses import read_pose_file
from prrr.config.specs import Experiment, Load, MujocoSpec, OptimizerSpec, Variant, VideoSpec
from prrr.config.workspace import CHUNK_POSES, parse_workspace
from prrr.core import paper
from prrr.core.constraints import RATE_LIMIT_NAMES, Constraints
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription, Material
from prrr.core.singularity import Thresholds
from prrr.core.timing import Timing, corners, motion
from prrr.core.trajectory import Arc, Line, Trajectory
from prrr.core.validate import (
    Context,
    boolean,
    build,
    check_keys,
    from_mapping,
    number,
    number_list,
    plain,
    show,
    string,
)
from prrr.errors import ConfigError
from prrr.optim import OPTIMISERS, per_pose_methods
from prrr.sim.settings import DynamicsSettings, ReplaySettings

__all__ = ["parse_experiment", "TOP_KEYS", "DEFAULT_VARIANTS", "MAX_NAME"]

#: Longest experiment or variant name [characters]; names become folder and file names.
MAX_NAME = 100


TOP_KEYS = (
    "name",
    "description",
    "manipulator",
    "trajectory",
    "load",
    "variants",
    "optimizer",
    "constraints",
    "singularity",
    "mujoco",
    "video",
    "workspace",
)
MANIP_KEYS = (
    "base_side",
    "base_points",
    "platform_side",
    "platform_points",
    "proximal",
    "distal",
    "working_mode",
    "rail_angles_deg",
    "rail_limits",
    "inertia",
)
#: The keys of ``manipulator.inertia``: the material's, then the parts' own values.
MATERIAL_KEYS = tuple(f.name for f in dataclasses.fields(Material))
INERTIA_KEYS = (*MATERIAL_KEYS, "links", "platform", "carriage_mass")
INERTIA_PART_KEYS = {"links": ("mass", "inertia"), "platform": ("mass", "inertia", "com")}
#: The keys of a ``load:`` section and of an entry of ``variants:``.
LOAD_KEYS = ("force", "direction", "moment")
VARIANT_KEYS = ("name", "redundant_legs", "optimizer", "constraints")
#: The variants of a file without ``variants``: the paper's four manipulators.
DEFAULT_VARIANTS = [{"name": name, "redundant_legs": list(legs)} for name, legs in paper.VARIANTS.items()]


def _file_name(ctx: Context, value: Any) -> str:
    """A name that can become a folder or file name: printable, no slashes, not ``.``/``..``, not too long."""
    name = string(ctx, value)
    if (
        any(ch in name for ch in "/\\")
        or not name.isprintable()
        or name.strip() != name
        or name in (".", "..")
        or len(name) > MAX_NAME
    ):
        raise ctx.error(
            f"expected a name usable as a folder name (printable, no slashes, no leading or trailing spaces, "
            f"at most {MAX_NAME} characters), got {name[:MAX_NAME]!r}"
        )
    return name


def _manipulator(ctx: Context, data: Any) -> Manipulator:
    """The manipulator of the file (a 3-RRR: the variants choose their redundant legs)."""
    data = check_keys(ctx, data, MANIP_KEYS)
    for side_key, points_key in (("base_side", "base_points"), ("platform_side", "platform_points")):
        if side_key in data and points_key in data:
            raise ctx.at(points_key).error(f"give {points_key} or {side_key}, not both")
    kw = {key: data[key] for key in MANIP_KEYS if key in data and key not in ("rail_angles_deg", "inertia")}
    if "rail_angles_deg" in data:
        kw["rail_angles"] = [
            math.radians(a) for a in number_list(ctx.at("rail_angles_deg"), data["rail_angles_deg"], 3)
        ]
    return build(ctx, Manipulator, **kw)


#: Trajectory keys of each form, besides the sampling keys every form takes.
TRAJ_FORM_KEYS = {
    "line": ("start", "end", "phi_deg"),
    "waypoints": ("waypoints",),
    "arc": ("arc", "phi_deg"),
    "file": ("file",),
}
TRAJ_SAMPLING_KEYS = ("step", "step_deg", "timing")
ARC_KEYS = ("center", "radius", "start_deg", "end_deg")
#: The keys of ``trajectory.timing`` (``times`` for the waypoints form only, one per waypoint).
TIMING_KEYS = ("profile", "duration", "speed", "accel", "speed_max", "times")
#: Fewest trajectory points of the MuJoCo dynamics check (its second-order differences need four).
DYNAMICS_POINTS = 4


def _trajectory(
    ctx: Context, data: Any, source: str = "<memory>", base_dir: str | Path | None = None
) -> tuple[Trajectory, tuple[list[float], Callable[[int], Context]] | None]:
    """The trajectory, and a ``file``'s ``t`` column with where each row was written (None without one)."""
    keys = list(dict.fromkeys(k for form in TRAJ_FORM_KEYS.values() for k in form)) + list(TRAJ_SAMPLING_KEYS)
    data = check_keys(ctx, data, keys)
    named = [k for k in data if k in ("start", "end", "waypoints", "arc", "file")]
    forms = list(dict.fromkeys("line" if k in ("start", "end") else k for k in named))
    if len(forms) > 1:
        raise ctx.at(named[-1]).error(
            f"expected exactly one trajectory form (start/end, waypoints, arc or file), got {', '.join(named)}"
        )
    form = forms[0] if forms else "line"
    allowed = TRAJ_FORM_KEYS[form] + TRAJ_SAMPLING_KEYS
    for key in data:
        if key not in allowed:
            raise ctx.at(key).error(
                f"does not go with the {form} form of a trajectory (its keys: {', '.join(allowed)})"
            )
    sampling: dict[str, Any] = {}
    rows = None
    if "step" in data:
        sampling["step"] = data["step"]
    if "step_deg" in data:
        sampling["step_phi"] = math.radians(number(ctx.at("step_deg"), data["step_deg"], low=0.0, strict_low=True))
    if form == "line":
        kw = {key: data[key] for key in ("start", "end") if key in data}
        if "phi_deg" in data:
            kw["phi"] = math.radians(number(ctx.at("phi_deg"), data["phi_deg"]))
        return build(ctx, Trajectory.line, **kw, **sampling), None
    segments: tuple[Line | Arc, ...]
    where: Callable[[int], Context]  # where the segment after waypoint i was written
    if form == "arc":
        c = ctx.at("arc")
        arc = check_keys(c, data["arc"], ARC_KEYS, required=ARC_KEYS)
        phi = plain(data.get("phi_deg", math.degrees(paper.LINE_PHI)))
        p = ctx.at("phi_deg")
        if isinstance(phi, list | tuple):
            phi0, phi1 = number_list(p, phi, 2)
        else:
            phi0 = phi1 = number(p, phi, or_else="a list [start, end] of numbers [deg]")
        segment = build(
            c,
            Arc,
            center=arc["center"],
            radius=arc["radius"],
            start_angle=math.radians(number(c.at("start_deg"), arc["start_deg"])),
            end_angle=math.radians(number(c.at("end_deg"), arc["end_deg"])),
            phi_start=math.radians(phi0),
            phi_end=math.radians(phi1),
        )
        segments, where = (segment,), lambda i: c.at("end_deg")
    elif form == "waypoints":
        c = ctx.at("waypoints")
        points = _waypoints(c, data["waypoints"])
        segments, where = _polyline(points), lambda i: c.at(i + 1)
    else:
        c = ctx.at("file")
        points, lines, name, times = read_pose_file(c, data["file"], source, base_dir)
        segments = _polyline(points)

        def where(i: int) -> Context:
            return Context(c.file, f"{c.path}: {name} line {lines[i + 1]}")

        if times is not None:
            rows = (times, lambda i: Context(c.file, f"{c.path}: {name} line {lines[i]}: column t"))

    try:
        return Trajectory(segments, form=form, **sampling), rows
    except ConfigError as exc:
        match = re.fullmatch(r"segments\[(\d+)\]", exc.key or "")
        if match:  # a segment that neither moves nor turns: name the waypoint, CSV line or arc key
            i = int(match[1])
            reason = exc.reason
            if form != "arc":
                reason = (
                    f"expected a waypoint other than the previous one (a segment must move or turn the platform), "
                    f"got {_show_pose(points[i + 1])} twice in a row"
                )
            raise where(i).error(reason) from None
        raise ctx.within(exc) from None


def _show_pose(p: Sequence[float]) -> str:
    """A pose (x, y, φ [rad]) as the user wrote it: (x, y, phi_deg)."""
    return f"(x, y, phi_deg) = ({p[0]:.6g}, {p[1]:.6g}, {math.degrees(p[2]):.6g})"


def _waypoints(ctx: Context, value: Any) -> list[tuple[float, float, float]]:
    """At least two waypoints [x, y, phi_deg], returned as (x, y, φ [rad])."""
    value = plain(value)
    if not isinstance(value, list | tuple) or len(value) < 2:
        got = f"{len(value)}" if isinstance(value, list | tuple) else show(value)
        raise ctx.error(f"expected a list of at least 2 waypoints [x, y, phi_deg], got {got}")
    out = []
    for i, p in enumerate(value):
        x, y, phi = number_list(ctx.at(i), p, 3)
        out.append((x, y, math.radians(phi)))
    return out


def _polyline(points: list[tuple[float, float, float]]) -> tuple[Line, ...]:
    """The line segments through consecutive points."""
    return tuple(Line(points[i - 1], points[i]) for i in range(1, len(points)))


def _timing(
    ctx: Context,
    data: Any,
    trajectory: Trajectory,
    rows: tuple[list[float], Callable[[int], Context]] | None,
    length: float,
) -> Timing | None:
    """``trajectory.timing`` (or a file's ``t`` column), checked on the path: a trapezoid ``accel`` can meet,
    times whose interpolant runs forwards. None where the trajectory is not timed (everything quasi-static)."""
    given = data.get("timing") if isinstance(data, dict) else None
    c = ctx.at("timing")
    where: Callable[[int], Context]
    if rows is not None:
        if given is not None:
            raise c.error("the file's t column times the trajectory already: give timing or a t column, not both")
        times, where = tuple(rows[0]), rows[1]
        timing = Timing(times=times)  # read_pose_file checked the rows' order and count
    elif given is None:
        return None
    else:
        section = check_keys(c, given, TIMING_KEYS)
        if "times" in section and trajectory.form != "waypoints":
            raise c.at("times").error(
                "times go with the waypoints form (one per waypoint) or a file's t column, "
                f"not the {trajectory.form} form"
            )
        if "times" in section:
            section["times"] = plain(section["times"])
            if not isinstance(section["times"], list | tuple) or len(section["times"]) != len(trajectory.segments) + 1:
                got = len(section["times"]) if isinstance(section["times"], list | tuple) else show(section["times"])
                raise c.at("times").error(f"expected one time per waypoint ({len(trajectory.segments) + 1}), got {got}")
            section["times"] = tuple(section["times"])
        timing = build(c, Timing, **section)

        def where(i: int) -> Context:
            return c.at("times").at(i)

    if timing.optimal:
        return timing  # each variant's own motion, found with its rails: nothing to refuse on the path alone
    try:
        motion(trajectory, timing, length)  # refuses what the path makes impossible, before anything runs
    except ConfigError as exc:
        match = re.fullmatch(r"times\[(\d+)\]", exc.key or "")
        raise (where(int(match[1])).error(exc.reason) if match else c.within(exc)) from None
    return timing


def _own(raw_variants: Any, j: int, section: str, key: str) -> bool:
    """Variant ``j`` of the file gives ``section.key`` itself (else it comes from the file's section)."""
    item = raw_variants[j] if isinstance(raw_variants, list) and j < len(raw_variants) else None
    own = (item or {}).get(section) if isinstance(item, dict) else None
    return isinstance(own, dict) and key in own


def _check_timed(root: Context, raw_variants: Any, variants: tuple[Variant, ...], timing: Timing | None) -> None:
    """What exists only in time needs ``trajectory.timing``: a timed method (:attr:`prrr.optim.Optimiser.timed`)
    and the limits on the rails' rates (:data:`prrr.core.constraints.RATE_LIMIT_NAMES`)."""
    if timing is not None:
        return
    how = "give trajectory.timing (e.g. {duration: 0.25, profile: minimum_jerk}) or a file's t column"
    for j, v in enumerate(variants):
        if v.manipulator.dokr and v.optimizer.entry.timed:
            where = root.at("variants").at(j) if _own(raw_variants, j, "optimizer", "method") else root
            raise (
                where.at("optimizer")
                .at("method")
                .error(
                    f"variant {v.name!r}: the {v.optimizer.method} method chooses rails moving in time, which "
                    f"needs the trajectory's times: {how}"
                )
            )
        for key in RATE_LIMIT_NAMES:
            if getattr(v.constraints, key) is not None:
                where = root.at("variants").at(j) if _own(raw_variants, j, "constraints", key) else root
                raise (
                    where.at("constraints")
                    .at(key)
                    .error(f"variant {v.name!r}: a limit on the rails' rates needs the trajectory's times: {how}")
                )


def _check_fastest(root: Context, raw_variants: Any, variants: tuple[Variant, ...], timing: Timing | None) -> None:
    """A ``time_optimal`` timing needs the limits it is fastest under: every variant's ``torque_max`` and,
    with rails, ``rail_force_max`` (:class:`prrr.optim.time_optimal.TimeLimits`)."""
    if timing is None or not timing.optimal:
        return
    for j, v in enumerate(variants):
        needed = ("torque_max", "rail_force_max") if v.manipulator.dokr else ("torque_max",)
        for key in needed:
            if getattr(v.constraints, key) is None:
                where = root.at("variants").at(j) if isinstance(raw_variants, list) and j < len(raw_variants) else root
                raise (
                    where.at("constraints")
                    .at(key)
                    .error(
                        f"variant {v.name!r}: the time_optimal profile is fastest under the actuators' limits: "
                        f"give {key} (here, or in the file's constraints for every variant)"
                    )
                )


def _check_dynamics(root: Context, mujoco: MujocoSpec, timing: Timing | None, trajectory: Trajectory) -> None:
    """``mujoco.dynamics`` needs a timed trajectory of enough points for its differences."""
    if not mujoco.dynamics:
        return
    where = root.at("mujoco").at("dynamics")
    if timing is None:
        raise where.error(
            "the inverse dynamics needs the trajectory's times: give trajectory.timing (e.g. "
            "{duration: 2.3, profile: constant}) or a file's t column"
        )
    if trajectory.count < DYNAMICS_POINTS:
        raise where.error(
            f"the inverse dynamics needs at least {DYNAMICS_POINTS} trajectory points for its rates, got "
            f"{trajectory.count}: give a smaller trajectory.step"
        )


#: How far from 1 the length of a given load direction may be before its normalisation is noted.
_UNIT_TOL = 1e-9


def _load(ctx: Context, data: Any) -> tuple[Load, tuple[str, ...]]:
    """The load, and a note when its direction was not a unit vector (it is normalised)."""
    load = build(ctx, Load, **check_keys(ctx, data, LOAD_KEYS))
    given = data.get("direction") if isinstance(data, dict) else None
    if (
        isinstance(given, list | tuple)
        and not isinstance(load.direction, str)
        and abs(math.hypot(*given) - 1.0) > _UNIT_TOL
    ):
        ux, uy = load.direction
        note = (
            f"{ctx.file}: {ctx.at('direction').path}: the direction {list(given)} has length {math.hypot(*given):.6g}; "
            f"normalised to [{ux:.6g}, {uy:.6g}] (the force's magnitude is load.force)"
        )
        return load, (note,)
    return load, ()


def _check_direction_of_travel(ctx: Context, load: Load, trajectory: Trajectory) -> None:
    """``against_motion`` needs a direction of travel at every point: refuse a point that only turns."""
    if load.direction != paper.LOAD_DIRECTION or load.force == 0:
        return
    sm = trajectory.samples
    bad = np.flatnonzero(np.isnan(sm.tangents[:, 0]))
    if bad.size:
        k = int(bad[0])
        more = f" (and {bad.size - 1} more points)" if bad.size > 1 else ""
        raise ctx.at("direction").error(
            f"against_motion needs a direction of travel, but trajectory point {k + 1} of {len(sm.poses)}, "
            f"{_show_pose(sm.poses[k])}, has none: the platform only turns there{more}; "
            "give the direction as a fixed unit vector [ux, uy] instead"
        )


def _optimizer(ctx: Context, data: Any, base: OptimizerSpec | None = None, n_points: int = 2) -> OptimizerSpec:
    """The ``optimizer:`` section over ``base`` (a variant's over the file's): the scalars, then each
    method's settings section, read generically from its registry entry (its fields and extra ``keys``)."""
    data = check_keys(ctx, data, ("method", "objective", "characteristic_length", "seed", *OPTIMISERS))
    scalars = {key: data[key] for key in ("method", "objective", "characteristic_length", "seed") if key in data}
    spec = build(ctx, functools.partial(dataclasses.replace, base or OptimizerSpec()), **scalars)
    methods = dict(spec.methods)
    for name, entry in OPTIMISERS.items():
        if name in data:
            c = ctx.at(name)
            merged = {f: getattr(spec.of(name), f) for f in _field_names(entry.settings)}
            section = check_keys(c, data[name], [*merged, *entry.keys])
            if entry.parse is not None:
                section = entry.parse(c, section, n_points)
            merged.update(section)
            methods[name] = from_mapping(c, entry.settings, merged)
    return dataclasses.replace(spec, methods=methods)


def _field_names(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls) if f.init and not f.name.startswith("_")]


def _constraints(ctx: Context, data: Any, base: Constraints | None = None) -> Constraints:
    """The ``constraints:`` section: its keys over ``base``'s (a variant's over the file's)."""
    base = base or Constraints()
    merged = {f: getattr(base, f) for f in _field_names(Constraints)}
    merged.update(check_keys(ctx, data, list(merged)))
    return from_mapping(ctx, Constraints, merged)


def _variants(
    ctx: Context,
    data: Any,
    manipulator: Manipulator,
    optimizer: OptimizerSpec,
    n_points: int = 2,
    constraints: Constraints | None = None,
) -> tuple[Variant, ...]:
    if data is None:
        data = DEFAULT_VARIANTS
    if not isinstance(data, list) or not data:
        raise ctx.error(f"expected a non-empty list of variants, got {data!r}")
    out, names = [], set()
    for i, item in enumerate(data):
        c = ctx.at(i)
        item = check_keys(c, item, VARIANT_KEYS, required=("name",))
        name = _file_name(c.at("name"), item["name"])
        if name in names:
            raise c.at("name").error(f"variant name {name!r} is used twice")
        names.add(name)
        manip = build(c, manipulator.replace, redundant_legs=item.get("redundant_legs", []))
        opt = (
            _optimizer(c.at("optimizer"), item["optimizer"], optimizer, n_points) if "optimizer" in item else optimizer
        )
        limits = constraints or Constraints()
        if "constraints" in item:
            limits = _constraints(c.at("constraints"), item["constraints"], limits)
        out.append(Variant(name, manip, opt, limits))
    return tuple(out)


def _inertia(ctx: Context, data: Any) -> MassDescription:
    """``manipulator.inertia``: the material's keys, and the values a user knows of the links, the
    platform and the carriages (:class:`~prrr.core.inertia.MassDescription`)."""
    data = check_keys(ctx, data, INERTIA_KEYS)
    if "carriage_mass" in data and "slider_mass" in data:
        raise ctx.at("carriage_mass").error("give carriage_mass or slider_mass, not both")
    material = from_mapping(ctx, Material, {k: data[k] for k in MATERIAL_KEYS if k in data})
    parts = {name: check_keys(ctx.at(name), data.get(name), keys) for name, keys in INERTIA_PART_KEYS.items()}
    links, platform = parts["links"], parts["platform"]
    return build(
        ctx,
        MassDescription,
        material=material,
        link_mass=links.get("mass"),
        link_inertia=links.get("inertia"),
        platform_mass=platform.get("mass"),
        platform_inertia=platform.get("inertia"),
        platform_com=platform.get("com"),
        carriage_mass=data.get("carriage_mass"),
    )


def _mujoco(ctx: Context, data: Any) -> MujocoSpec:
    data = check_keys(ctx, data, ("static_check", "replay", "dynamics", "replay_settings", "dynamics_settings"))
    old = data.get("dynamics_settings")
    if isinstance(old, dict) and "traversal_time" in old:
        raise (
            ctx.at("dynamics_settings")
            .at("traversal_time")
            .error(
                "replaced by trajectory.timing: give trajectory: {timing: {duration: T, profile: constant}} "
                "for a traversal in T seconds at equal time steps"
            )
        )
    for name in ("replay_settings", "dynamics_settings"):
        if isinstance(data.get(name), dict) and "inertia" in data[name]:
            where = ctx.at(name).at("inertia")
            raise where.error("the masses are the machine's, one description for every check: give manipulator.inertia")
    d = MujocoSpec()
    return MujocoSpec(
        static_check=boolean(ctx.at("static_check"), data.get("static_check", d.static_check)),
        replay=boolean(ctx.at("replay"), data.get("replay", d.replay)),
        dynamics=boolean(ctx.at("dynamics"), data.get("dynamics", d.dynamics)),
        replay_settings=from_mapping(ctx.at("replay_settings"), ReplaySettings, data.get("replay_settings")),
        dynamics_settings=from_mapping(ctx.at("dynamics_settings"), DynamicsSettings, data.get("dynamics_settings")),
    )


def _video(ctx: Context, data: Any) -> VideoSpec:
    return from_mapping(ctx, VideoSpec, data)


def parse_experiment(data: Any, source: str = "<memory>", base_dir: str | Path | None = None) -> Experiment:
    """Check a parsed YAML document and build the :class:`Experiment`.

    Args:
        data: the document (a mapping of the file's keys).
        source: the file it was read from (named in every error; a relative ``trajectory.file`` is read
            from its folder), or a label such as ``<memory>``.
        base_dir: the folder a relative ``trajectory.file`` is read from, instead of the folder of
            ``source`` (or, when ``source`` is no file, the working directory).

    Raises:
        ConfigError: naming ``source``, the key path and what was expected.
    """
    root = Context(source)
    if isinstance(data, dict) and "sweep" in data:
        raise root.at("sweep").error("this file is a sweep of designs: run it with 'prrr sweep', not as one experiment")
    data = check_keys(root, data, TOP_KEYS, required=("name",))
    name = _file_name(root.at("name"), data["name"])
    if "description" in data:
        string(root.at("description"), data["description"])
    manipulator = _manipulator(root.at("manipulator"), data.get("manipulator"))
    inertia = _inertia(root.at("manipulator").at("inertia"), (data.get("manipulator") or {}).get("inertia"))
    trajectory, rows = _trajectory(root.at("trajectory"), data.get("trajectory"), source, base_dir)
    timing = _timing(root.at("trajectory"), data.get("trajectory"), trajectory, rows, manipulator.platform_radius)
    load, load_notes = _load(root.at("load"), data.get("load"))
    _check_direction_of_travel(root.at("load"), load, trajectory)
    optimizer = _optimizer(root.at("optimizer"), data.get("optimizer"), n_points=trajectory.count)
    constraints = _constraints(root.at("constraints"), data.get("constraints"))
    variants = _variants(
        root.at("variants"), data.get("variants"), manipulator, optimizer, trajectory.count, constraints
    )
    _check_timed(root, data.get("variants"), variants, timing)
    _check_fastest(root, data.get("variants"), variants, timing)
    check_memory(root, data.get("variants"), variants, trajectory.count)
    thresholds = from_mapping(root.at("singularity"), Thresholds, data.get("singularity"))
    mujoco = _mujoco(root.at("mujoco"), data.get("mujoco"))
    _check_dynamics(root, mujoco, timing, trajectory)
    video = _video(root.at("video"), data.get("video"))
    workspace = None
    if "workspace" in data:
        workspace = parse_workspace(root.at("workspace"), data["workspace"])
        _check_workspace_use(root, load, variants, data.get("variants"))
        check_memory(root, data.get("variants"), variants, min(CHUNK_POSES, math.prod(workspace.shape)))
    exp = Experiment(
        name=name,
        manipulator=manipulator,
        trajectory=trajectory,
        timing=timing,
        load=load,
        variants=variants,
        optimizer=optimizer,
        thresholds=thresholds,
        constraints=constraints,
        inertia=inertia,
        mujoco=mujoco,
        video=video,
        source=source,
        raw=copy.deepcopy(data),
        workspace=workspace,
    )
    notes = (*load_notes, *_arc_notes(root, data.get("trajectory")), *_corner_notes(root, exp))
    notes += check_feasible(exp)
    return dataclasses.replace(exp, notes=notes)


def _corner_notes(root: Context, exp: Experiment) -> tuple[str, ...]:
    """A note on a timed path that passes a corner at speed: its velocity jumps there, which no machine does."""
    moving = exp.motion()
    if moving is None:
        return ()
    at = corners(exp.trajectory, exp.manipulator.platform_radius)
    fast = [float(u) for u in at if np.interp(u, moving.u, moving.u_dot) > 0.0]
    if not fast:
        return ()
    where = root.at("trajectory").at("timing")
    places = ", ".join(f"{u:.4g}" for u in fast[:5]) + (", ..." if len(fast) > 5 else "")
    return (
        f"{where.file}: {where.path}: the path turns {len(fast)} corner{'s' * (len(fast) > 1)} at speed (at u = "
        f"{places} m): the platform's velocity jumps there, and the efforts at a corner's sample count the "
        "leaving segment's motion only (a real machine needs a rounded corner there: an arc between the lines)",
    )


def _arc_notes(root: Context, data: Any) -> tuple[str, ...]:
    """A note on an arc of more than one turn (3600 deg is ten turns: perhaps not what was meant)."""
    arc = data.get("arc") if isinstance(data, dict) else None
    if not isinstance(arc, dict):
        return ()
    span = abs(plain(arc["end_deg"]) - plain(arc["start_deg"]))
    if span <= 360:
        return ()
    where = root.at("trajectory").at("arc")
    return (
        f"{where.file}: {where.path}: the arc runs {span:.6g} deg from start_deg to end_deg, "
        f"{span / 360:.6g} turns about its centre",
    )


def _check_workspace_use(root: Context, load: Load, variants: tuple[Variant, ...], raw_variants: Any) -> None:
    """Refuse what a workspace map cannot mean: a load against a motion, a path-continuous optimiser."""
    if load.direction == paper.LOAD_DIRECTION:
        raise (
            root.at("load")
            .at("direction")
            .error(
                f"{paper.LOAD_DIRECTION!r} has no meaning over a workspace (a map has no motion to oppose); "
                "expected a fixed direction [ux, uy] (e.g. [-1, 0] for the paper's line)"
            )
        )
    for j, v in enumerate(variants):
        if v.manipulator.dokr and not v.optimizer.entry.per_pose:
            own = isinstance(raw_variants, list) and "method" in ((raw_variants[j] or {}).get("optimizer") or {})
            where = root.at("variants").at(j).at("optimizer") if own else root.at("optimizer")
            raise where.at("method").error(
                f"variant {v.name!r}: {v.optimizer.method!r} optimises along an ordered trajectory, which a "
                f"workspace map does not have; expected one of {per_pose_methods()} (each pose on its own)"
            )
