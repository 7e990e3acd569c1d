"""The experiment, workspace and sweep files, stated once: every key's type, default, unit, allowed values and meaning.

From this one description come the JSON Schemas shipped with the package (:func:`json_schema`,
``prrr/schemas/<kind>.schema.json``, printed by ``prrr schema KIND``), which an editor reads through the
comment ``# yaml-language-server: $schema=...`` at the top of a file to complete and check its keys as one
types, and the experiment-file reference of the documentation (:func:`reference_markdown`).

Nothing here is written twice: the keys of each section are the parser's own lists
(:data:`~prrr.config.parser.TOP_KEYS`, ...) or the fields of the dataclass that the section becomes, and every
default is read from the dataclass, the registry entry or the constant that owns it. An optimiser's section
follows from its registry entry (:data:`prrr.optim.OPTIMISERS`): its settings' fields, their defaults, and its
extra keys; the fields described below get their bounds, units and meanings from here, any other field (a
new method's) its type from its annotation and its meaning from its class's docstring, so that a new method
appears in the schema and in the reference by itself.

The bounds and choices stated here are those the dataclasses check; ``tests/test_schema.py`` keeps the two
the same (the schema and the loader accept and refuse the same documents). What a schema cannot state is the
loader's alone, listed in :data:`LOADER_ONLY`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import types
import typing
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from prrr.config import parser, specs, sweep, workspace
from prrr.config.settings_keys import FIELDS, RULES
from prrr.config.types import (
    POSITIVE,
    UNSET,
    Bool,
    Choice,
    Free,
    Int,
    Key,
    Legs,
    ListOf,
    Name,
    Num,
    Ref,
    Section,
    Text,
    Type,
    Union,
    Vec,
    desc,
)
from prrr.core import paper
from prrr.core.constraints import Constraints
from prrr.core.geometry import WORKING_MODES, Manipulator
from prrr.core.inertia import Material
from prrr.core.objective import OBJECTIVES
from prrr.core.singularity import Thresholds
from prrr.core.timing import MIN_ROWS, PROFILES, Timing
from prrr.core.trajectory import DEFAULT_STEP_DEG, Trajectory
from prrr.optim import OPTIMISERS

__all__ = ["KINDS", "LOADER_ONLY", "Key", "Section", "sections", "json_schema", "schema_text", "reference_markdown"]

#: The kinds of file: an experiment (``prrr run``), one with a ``workspace:`` (``prrr workspace``), a sweep.
KINDS = ("experiment", "workspace", "sweep")

#: What only the loader refuses, by the reason a schema cannot: tests/test_schema.py names, for every refusal
#: of its corpus that the schema lets through, one of these.
LOADER_ONLY = {
    "physics": "reachability and the other physics of the machine and the path need the kinematics (a "
    "trapezoid's accel against the path's length, times that would run the path backwards)",
    "order": "an order between values (rho_min <= rho_max, min < max, a step no longer than the path, a "
    "segment that moves, a platform with a size) compares numbers, which JSON Schema does not",
    "cross-key": "a rule between keys that the schema does not state: elite and tournament_size against "
    "population, a variant's name used twice, the per-pose methods of a workspace map, a timing's duration "
    "or speed and the accel of its profile, the times of the waypoints form, mujoco.dynamics and the timing",
    "non-finite": "YAML has .nan and .inf and integers beyond a float; JSON, which a schema describes, does not",
    "whole-float": "an integer written with a decimal point (30.0): JSON does not tell it from 30",
    "size": "the number of trajectory points, grid poses or designs follows from several values (lengths and "
    "steps, the swept lists)",
    "sweep-design": "a sweep's design is the file with its overrides, checked by the loader when expanded "
    "(a list entry the file does not have, overlapping key paths, lists of unequal length for zip)",
    "files": "a pose file's existence and contents, and the memory an optimiser would need",
    "printable": "a name's characters are checked by Python's idea of printable, which a pattern only approximates",
}


_POINT = Vec(("x", "y"))


def _field_default(cls: type, name: str) -> Any:
    return next(f.default for f in dataclasses.fields(cls) if f.name == name)


def _doc_meanings(cls: type) -> dict[str, str]:
    """The ``Attributes:`` entries of a class's docstring, one line each, roles and markup removed."""
    doc = cls.__doc__ or ""
    if "Attributes:" not in doc:
        return {}
    out: dict[str, list[str]] = {}
    names: list[str] = []
    for line in doc.split("Attributes:", 1)[1].splitlines():
        match = re.match(r"^\s{8}([\w, ]+): (.*)$", line)
        if match:
            names = [n.strip() for n in match[1].split(",")]
            for n in names:
                out[n] = [match[2]]
        elif line.startswith(" " * 12) and names:
            for n in names:
                out[n].append(line.strip())
        elif line.strip() and not line.startswith(" " * 8):
            break
    clean = {n: re.sub(r":\w+:`~?([^`]+)`", r"\1", " ".join(parts)).replace("``", "`") for n, parts in out.items()}
    return {n: text.rstrip(".") for n, text in clean.items()}


def _from_annotation(hint: Any) -> tuple[Type, bool]:
    """A field's type from its annotation, and whether it takes ``null``."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        inner = [_from_annotation(a)[0] for a in args]
        return (inner[0] if len(inner) == 1 else Union(tuple(inner))), len(args) < len(typing.get_args(hint))
    simple: dict[Any, Type] = {float: Num(), int: Int(), bool: Bool(), str: Text()}
    return simple.get(hint, Free()), False


class _Sections:
    """The sections of the files, in the order of the reference, built from the parser and the registry."""

    def __init__(self) -> None:
        self.all: dict[str, Section] = {}
        self.add(self._top())

    def add(self, section: Section) -> None:
        self.all.setdefault(section.name, section)

    def dataclass(
        self, name: str, cls: type, default: Any, meaning: str, extra: Sequence[str] = (), nullable: bool = True
    ) -> Section:
        """The section of a settings dataclass: its fields (defaults from ``default``) and ``extra`` keys."""
        described = {k.name: k for k in FIELDS.get(cls, ())}
        docs = _doc_meanings(cls)
        hints = typing.get_type_hints(cls)
        keys = []
        for f in dataclasses.fields(cls):
            if not f.init or f.name.startswith("_"):
                continue
            guessed, nullable_field = _from_annotation(hints.get(f.name))
            key = described.get(f.name) or Key(f.name, guessed, docs.get(f.name, f.name.replace("_", " ")))
            value = getattr(default, f.name)
            if dataclasses.is_dataclass(value) and not isinstance(value, type):  # a section of its own
                ref = key.type if isinstance(key.type, Ref) else Ref(f"{name}.{f.name}")
                self.add(self.dataclass(ref.name, type(value), value, key.meaning))
                key, value = dataclasses.replace(key, type=ref), UNSET
            keys.append(dataclasses.replace(key, default=value, nullable=nullable_field))
        for name_ in extra:
            keys.append(described.get(name_) or Key(name_, Free(), "a key of the method's own (see its parse hook)"))
        unknown = set(described) - {k.name for k in keys}
        if unknown:
            raise TypeError(f"{cls.__name__} has no field {sorted(unknown)} that the schema describes")
        exclusive, together = RULES.get(cls, ((), ()))
        return Section(name, meaning, tuple(keys), exclusive=exclusive, together=together, nullable=nullable)

    def _top(self) -> Section:
        """The top level of an experiment file, registering the sections it refers to."""
        b = self
        b.add(self._manipulator())
        extra = parser.INERTIA_KEYS[len(parser.MATERIAL_KEYS) :]
        b.add(b.dataclass("manipulator.inertia", Material, Material(), _INERTIA, extra))
        b.add(_inertia_links())
        b.add(_inertia_platform())
        b.add(self._trajectory())
        arc = "A circular arc, counter-clockwise where end_deg > start_deg."
        b.add(Section("trajectory.arc", arc, _ARC, nullable=False))
        b.add(_timing())
        b.add(_load())
        b.add(_variant())
        b.add(self._optimizer())
        for name, entry in OPTIMISERS.items():
            meaning = f"The settings of the `{name}` method (optimizer.method: {name})."
            b.add(b.dataclass(f"optimizer.{name}", entry.settings, entry.default, meaning, entry.keys))
        b.add(b.dataclass("constraints", Constraints, Constraints(), _CONSTRAINTS))
        b.add(b.dataclass("singularity", Thresholds, Thresholds(), "Where a pose is flagged as near a singularity."))
        b.add(b.dataclass("mujoco", specs.MujocoSpec, specs.MujocoSpec(), "The MuJoCo checks, and their settings."))
        b.add(b.dataclass("video", specs.VideoSpec, specs.VideoSpec(), "The MP4 video of each variant's replay."))
        b.add(_workspace())
        described = {k.name: k for k in _TOP}
        return Section("experiment", _EXPERIMENT, tuple(described[n] for n in parser.TOP_KEYS), nullable=False)

    def _manipulator(self) -> Section:
        described = {k.name: k for k in _MANIPULATOR}
        keys = tuple(described[n] for n in parser.MANIP_KEYS)
        pairs = (("base_side", "base_points"), ("platform_side", "platform_points"))
        return Section("manipulator", _MANIP_MEANING, keys, exclusive=pairs)

    def _trajectory(self) -> Section:
        described = {(k.form, k.name): k for k in _TRAJECTORY}
        keys = [described[(form, n)] for form, names in parser.TRAJ_FORM_KEYS.items() for n in names]
        keys += [described[("", n)] for n in parser.TRAJ_SAMPLING_KEYS]
        return Section("trajectory", _TRAJ_MEANING, tuple(keys), forms=tuple(parser.TRAJ_FORM_KEYS))

    def _optimizer(self) -> Section:
        d = specs.OptimizerSpec()
        keys = (
            desc("method", Choice(tuple(OPTIMISERS)), "the optimiser of the redundant rails", default=d.method),
            desc("objective", Choice(OBJECTIVES), _OBJECTIVE, default=d.objective),
            desc("characteristic_length", POSITIVE, "L of the objective all", "m", default=d.characteristic_length),
            desc("seed", Int(0), "seed of the GA's random numbers", default=d.seed),
            *(desc(n, Ref(f"optimizer.{n}"), f"settings of the {n} method") for n in OPTIMISERS),
        )
        return Section("optimizer", _OPTIMIZER, keys)


_EXPERIMENT = (
    "An experiment file: a machine, a path, a load, the variants to compare, and how to optimise and check them. "
    "Every key but `name` has the paper's value as its default; units are SI, angles in degrees where a key says "
    "`_deg`."
)
_MANIP_MEANING = (
    "The machine: a 3-RRR whose variants choose which legs get an actuated rail. The base and the platform are "
    "each given by a side (equilateral) or by three points, not both."
)
_TRAJ_MEANING = (
    "The platform's path in one of four forms, by the keys it gives: `line` (start, end, phi_deg; the default), "
    "`waypoints`, `arc` (with phi_deg) or `file` (a CSV of poses); and how finely it is sampled."
)
_CONSTRAINTS = "Limits every optimiser keeps, none by default; a variant's own are merged over the file's."
_OBJECTIVE = "revolute: Σ τ_i²; all: adds L²·Σ f_i²; peak: max |τ_i|"
_OPTIMIZER = "How the redundant rails are chosen; a variant's own section is merged over the file's."

_TOP = (
    desc("name", Name(parser.MAX_NAME), "the experiment's name; its results go to results/<name>/", required=True),
    desc("description", Text(), "free text, kept in the results' settings"),
    desc("manipulator", Ref("manipulator"), "the machine"),
    desc("trajectory", Ref("trajectory"), "the platform's path"),
    desc("load", Ref("load"), "the load on the platform"),
    desc(
        "variants",
        ListOf(Ref("variant"), least=1),
        "the machines compared: which legs have an actuated rail, and their own settings",
        default=parser.DEFAULT_VARIANTS,
        shown="the paper's four: " + ", ".join(f"{n} {list(legs)}" for n, legs in paper.VARIANTS.items()),
        nullable=True,
    ),
    desc("optimizer", Ref("optimizer"), "how the redundant rails are chosen"),
    desc("constraints", Ref("constraints"), "limits every optimiser keeps"),
    desc("singularity", Ref("singularity"), "where a pose is flagged as near a singularity"),
    desc("mujoco", Ref("mujoco"), "the MuJoCo checks"),
    desc("video", Ref("video"), "the videos of the replays"),
    desc("workspace", Ref("workspace"), "the grid of poses that prrr workspace maps"),
)

_MANIPULATOR = (
    desc("base_side", POSITIVE, "side S of the equilateral base O1 O2 O3", "m", default=paper.BASE_SIDE, nullable=True),
    desc("base_points", Vec(("O1", "O2", "O3"), _POINT), "rail origins", "m", shown="from base_side", nullable=True),
    desc(
        "platform_side", POSITIVE, "side s of the equilateral platform", "m", default=paper.PLATFORM_SIDE, nullable=True
    ),
    desc(
        "platform_points",
        Vec(("C1", "C2", "C3"), _POINT),
        "the platform joints C_i about P, at φ = 0",
        "m",
        shown="from platform_side",
        nullable=True,
    ),
    desc("inertia", Ref("manipulator.inertia"), "the masses of the moving parts"),
    desc(
        "proximal",
        Union((POSITIVE, Vec(("l1", "l2", "l3"), POSITIVE))),
        "proximal link lengths",
        "m",
        default=paper.PROXIMAL,
    ),
    desc(
        "distal", Union((POSITIVE, Vec(("l1", "l2", "l3"), POSITIVE))), "distal link lengths", "m", default=paper.DISTAL
    ),
    desc(
        "working_mode",
        Choice(WORKING_MODES),
        "elbow of each leg on the left (+) or right (-) of A_i → C_i",
        default=_field_default(Manipulator, "working_mode"),
    ),
    desc("rail_angles_deg", Vec(("α1", "α2", "α3")), "rail directions", "deg", shown="along O1→O2, O2→O3, O3→O1"),
    desc(
        "rail_limits",
        Union((Vec(("rho_min", "rho_max")), Vec(("leg 1", "leg 2", "leg 3"), Vec(("rho_min", "rho_max"))))),
        "travel of each rail from its origin: one pair for all legs, or one per leg",
        "m",
        default=paper.RAIL_LIMITS,
    ),
)

_PHI = math.degrees(paper.LINE_PHI)
_TRAJECTORY = (
    desc("start", _POINT, "line: the first point", "m", default=paper.LINE_START, form="line"),
    desc("end", _POINT, "line: the last point", "m", default=paper.LINE_END, form="line"),
    desc("phi_deg", Num(), "line: the platform's orientation φ", "deg", default=_PHI, form="line"),
    desc(
        "waypoints",
        ListOf(Vec(("x", "y", "phi_deg")), least=2),
        "waypoints: poses joined by straight segments",
        "m, m, deg",
        required=False,
        form="waypoints",
    ),
    desc("arc", Ref("trajectory.arc"), "arc: a circular arc", form="arc"),
    desc("phi_deg", Union((Num(), Vec(("start", "end")))), "arc: φ, or φ at its ends", "deg", default=_PHI, form="arc"),
    desc("file", Text(), "file: a CSV of poses with columns x, y, phi_deg, relative to this file", form="file"),
    desc("step", POSITIVE, "largest distance between two points", "m", default=_field_default(Trajectory, "step")),
    desc("step_deg", POSITIVE, "largest turn between two points", "deg", default=DEFAULT_STEP_DEG),
    desc("timing", Ref("trajectory.timing"), "when each point is passed; without it everything is quasi-static"),
)


def _timing() -> Section:
    """``trajectory.timing``: how the place u along the path runs in time (:mod:`prrr.core.timing`)."""
    d = Timing(duration=1.0)
    keys = (
        desc(
            "profile",
            Choice(PROFILES),
            "how u runs: at constant speed, from rest to rest, or each variant's fastest (time_optimal)",
            default=d.profile,
        ),
        desc("duration", POSITIVE, "time T to run through the whole path (or give speed)", "s", nullable=True),
        desc("speed", POSITIVE, "the largest speed of u (constant, cruise, minimum-jerk peak)", "m/s", nullable=True),
        desc("accel", POSITIVE, "trapezoidal: the ramps' acceleration of u (required there)", "m/s²", nullable=True),
        desc(
            "speed_max",
            POSITIVE,
            "time_optimal: the largest speed of u the platform may reach (optional)",
            "m/s",
            nullable=True,
        ),
        desc(
            "times",
            ListOf(Num(), least=MIN_ROWS),
            "waypoints: the time of each waypoint, increasing, instead of profile, duration and speed",
            "s",
            nullable=True,
        ),
    )
    meaning = (
        "When each trajectory point is passed: u, the arc length along the path in (x, y, R·φ), runs from 0 to "
        "its end in `duration` (or at `speed`) by the `profile`; trapezoidal needs `accel`. A `file` trajectory "
        "may carry a `t` column instead. `time_optimal` finds each variant's fastest motion from rest to rest under "
        "its constraints (torque_max and, with rails, rail_force_max required) and `speed_max`: no duration."
    )
    pairs = (("duration", "speed"), *(("times", k) for k in ("profile", "duration", "speed", "accel", "speed_max")))
    return Section("trajectory.timing", meaning, keys, exclusive=pairs)


_ARC = (
    desc("center", _POINT, "the centre", "m", required=True),
    desc("radius", POSITIVE, "the radius", "m", required=True),
    desc("start_deg", Num(), "polar angle of the first point about the centre", "deg", required=True),
    desc("end_deg", Num(), "polar angle of the last point", "deg", required=True),
)


_INERTIA = (
    "The masses of the moving parts, one description for the analytic dynamics and every MuJoCo model: by "
    "default aluminium bars and plate of the material's section and 0.2 kg carriages; a part's own values, where "
    "known, replace the material's for that part."
)
_LINK_PAIR = Vec(("proximal", "distal"), POSITIVE)


def _inertia_links() -> Section:
    per_leg = Union((_LINK_PAIR, Vec(("leg 1", "leg 2", "leg 3"), _LINK_PAIR)))
    keys = {
        "mass": desc(
            "mass", per_leg, "masses [proximal, distal], one pair for all legs or one per leg", "kg", nullable=True
        ),
        "inertia": desc(
            "inertia", per_leg, "moments about z through each link's centre of mass, likewise", "kg·m²", nullable=True
        ),
    }
    meaning = (
        "The links' own values: a link keeps its centre of mass at mid-length; given a mass alone it is a uniform "
        "bar of the material's section with that mass."
    )
    return Section("manipulator.inertia.links", meaning, tuple(keys[n] for n in parser.INERTIA_PART_KEYS["links"]))


def _inertia_platform() -> Section:
    keys = {
        "mass": desc(
            "mass", POSITIVE, "the platform's mass (its moment in proportion where not given)", "kg", nullable=True
        ),
        "inertia": desc("inertia", POSITIVE, "its moment about z through its centre of mass", "kg·m²", nullable=True),
        "com": desc("com", _POINT, "its centre of mass in the platform frame (about P, at φ = 0)", "m", nullable=True),
    }
    meaning = "The platform's own values, where known; the others are the material's plate."
    names = parser.INERTIA_PART_KEYS["platform"]
    return Section("manipulator.inertia.platform", meaning, tuple(keys[n] for n in names))


def _load() -> Section:
    d = specs.Load()
    described = {
        "force": desc("force", Num(0.0), "magnitude of the force on the platform", "N", default=d.force),
        "direction": desc(
            "direction",
            Union((Choice((paper.LOAD_DIRECTION,)), Vec(("ux", "uy"), nonzero=True))),
            "against the direction of travel, or a fixed vector (normalised)",
            default=d.direction,
        ),
        "moment": desc("moment", Num(), "moment about z, counter-clockwise positive", "N·m", default=d.moment),
    }
    keys = tuple(described[n] for n in parser.LOAD_KEYS)
    return Section("load", "The load on the platform: a force and a moment.", keys)


def _variant() -> Section:
    described = {
        "name": desc("name", Name(parser.MAX_NAME), "the variant's name, used in file names", required=True),
        "redundant_legs": desc(
            "redundant_legs",
            Legs(),
            "the legs with an actuated rail ([]: the 3-RRR)",
            default=_field_default(Manipulator, "redundant_legs"),
        ),
        "optimizer": desc("optimizer", Ref("optimizer"), "its own optimiser settings, merged over the file's"),
        "constraints": desc("constraints", Ref("constraints"), "its own limits, merged over the file's"),
    }
    keys = tuple(described[n] for n in parser.VARIANT_KEYS)
    return Section("variant", "One machine of the comparison (an entry of `variants`).", keys, nullable=False)


def _workspace() -> Section:
    described = {
        "x": desc("x", Vec(("min", "max")), "the grid's extent along x", "m"),
        "y": desc("y", Vec(("min", "max")), "the grid's extent along y", "m"),
        "step": desc("step", POSITIVE, "grid spacing along x and y", "m"),
        "phi_deg": desc(
            "phi_deg",
            Union((Num(), ListOf(Num(), least=1, unique=True))),
            "the platform orientations, one map each",
            "deg",
            default=workspace.DEFAULT_PHI_DEG,
        ),
        "warm_start": desc(
            "warm_start",
            Bool(),
            "neighbouring poses seed each other (false: every pose on its own)",
            default=workspace.WorkspaceSpec.warm_start,
        ),
    }
    keys = tuple(
        dataclasses.replace(described[n], required=n in workspace.WORKSPACE_REQUIRED) for n in workspace.WORKSPACE_KEYS
    )
    meaning = "The grid of poses that `prrr workspace` maps (the load needs a fixed direction there)."
    return Section("workspace", meaning, keys, nullable=False)


@dataclass(frozen=True, eq=False)
class _Parameters:
    """The ``sweep.parameters`` mapping: key paths of the experiment file, each with a list of its values."""

    schema: dict[str, Any]

    def json(self) -> dict[str, Any]:
        return self.schema

    def kind(self) -> str:
        return "mapping"

    def allowed(self) -> str:
        return "key path → non-empty list of distinct values; a key path names keys by dots, [i] a list entry"


def _refs(t: Type) -> list[str]:
    """The sections a type refers to."""
    if isinstance(t, Ref):
        return [t.name]
    if isinstance(t, ListOf | Vec):
        return _refs(t.item)
    if isinstance(t, Union):
        return [name for option in t.options for name in _refs(option)]
    return []


def _paths(secs: dict[str, Section], section: Section, prefix: str, literal: bool) -> Iterator[tuple[str, bool, Any]]:
    """(regex of a key path, whether it is literal text, the JSON Schema of a value there) below ``section``."""
    skip = sweep.FIXED_KEYS if section.name == "experiment" else ()
    where = "#" if section.name == "experiment" else f"#/$defs/{section.name}"
    for name in dict.fromkeys(k.name for k in section.keys if k.name not in skip):
        rx = f"{prefix}\\.{re.escape(name)}" if prefix else re.escape(name)
        yield rx, literal, {"$ref": f"{where}/properties/{name}"}
        for key in (k for k in section.keys if k.name == name):
            if isinstance(key.type, Ref):
                yield from _paths(secs, secs[key.type.name], rx, literal)
            elif isinstance(key.type, ListOf) and isinstance(key.type.item, Ref):
                item = rx + r"\[\d+\]"
                yield item, False, key.type.item.json()
                yield from _paths(secs, secs[key.type.item.name], item, False)


def _values(item: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "minItems": 1, "uniqueItems": True, **({"items": item} if item else {})}


def _sweep(secs: dict[str, Section]) -> Section:
    """The ``sweep:`` section, whose key paths are every key of the experiment file but ``name``."""
    paths = list(_paths(secs, secs["experiment"], "", True))
    names = "|".join(rx for rx, _, _ in paths)
    parameters = {
        "type": "object",
        "minProperties": 1,
        "propertyNames": {"type": "string", "pattern": rf"^(?:{names})(?:\[\d+\])*$"},
        "properties": {rx.replace("\\", ""): _values(item) for rx, literal, item in paths if literal},
        "patternProperties": {f"^{rx}$": _values(item) for rx, literal, item in paths if not literal},
        "additionalProperties": _values({}),
    }
    described = {
        "parameters": desc(
            "parameters",
            _Parameters(parameters),
            "the swept keys of the file and their values: one design per value, or per combination",
            required=True,
        ),
        "mode": desc("mode", Choice(sweep.MODES), "grid: every combination; zip: the i-th values together"),
        "on_unreachable": desc(
            "on_unreachable",
            Choice(sweep.ON_UNREACHABLE),
            "error: refuse a design whose path is out of reach; skip: list it as skipped",
        ),
    }
    keys = []
    for f in dataclasses.fields(sweep.SweepSpec):
        default = UNSET if f.default is dataclasses.MISSING else f.default
        keys.append(dataclasses.replace(described[f.name], default=default))
    meaning = "A sweep file is an experiment file with this section: each design is the file with its overrides."
    return Section("sweep", meaning, tuple(keys), nullable=False)


def sections() -> dict[str, Section]:
    """Every section, the top level (``experiment``) first, then in the order a reader meets them; ``sweep`` last."""
    secs = _Sections().all
    secs["sweep"] = _sweep(secs)
    order: list[str] = []

    def visit(name: str) -> None:
        if name not in order:
            order.append(name)
            for key in secs[name].keys:
                for ref in _refs(key.type):
                    visit(ref)

    visit("experiment")
    visit("sweep")
    return {name: secs[name] for name in order}


class _NoJson:
    pass


def _json_default(value: Any) -> Any:
    """A default as JSON writes it (tuples as lists), or :class:`_NoJson` (UNSET, infinity, an object)."""
    if isinstance(value, tuple | list):
        items = [_json_default(v) for v in value]
        return _NoJson if any(v is _NoJson for v in items) else items
    if isinstance(value, dict):
        inner = {k: _json_default(v) for k, v in value.items()}
        return _NoJson if any(v is _NoJson for v in inner.values()) else inner
    if value is None or isinstance(value, bool | int | str) or (isinstance(value, float) and math.isfinite(value)):
        return value
    return _NoJson


def _described(key: Key) -> str:
    unit = f" [{key.unit}]" if key.unit else ""
    return f"{key.meaning}{unit}" + (f"; default: {key.shown}" if key.shown else "")


def _key_json(key: Key) -> dict[str, Any]:
    schema = key.type.json()
    if key.nullable:
        schema = {"anyOf": [schema, {"type": "null"}]}
    out = {"description": _described(key), **schema}
    default = _json_default(key.default)
    if default is not _NoJson:
        out["default"] = default
    return out


def _property_json(section: Section, name: str) -> dict[str, Any]:
    keys = [k for k in section.keys if k.name == name]
    if len(keys) == 1:
        return _key_json(keys[0])
    return {"description": "; ".join(_described(k) for k in keys), "anyOf": [_key_json(k) for k in keys]}


def _section_json(section: Section) -> dict[str, Any]:
    names = list(dict.fromkeys(k.name for k in section.keys))
    out: dict[str, Any] = {
        "type": ["object", "null"] if section.nullable else "object",
        "description": section.meaning,
        "properties": {n: _property_json(section, n) for n in names},
        "additionalProperties": False,
    }
    required = [k.name for k in section.keys if k.required]
    if required:
        out["required"] = required
    depends: dict[str, list[dict[str, Any]]] = {}
    for a, b in section.exclusive:
        depends.setdefault(a, []).append({"not": {"required": [b]}})
    if section.forms:
        shared = {n for n in names if sum(k.name == n for k in section.keys) > 1}

        def only(form: str) -> dict[str, Any]:
            keys = [k for k in section.keys if k.form in ("", form)]
            props = {k.name: _key_json(k) if k.name in shared else True for k in keys}
            return {"properties": props, "additionalProperties": False}

        default, *others = section.forms
        naming = [k.name for k in section.keys if k.form in others and k.name not in shared]
        for key in (k for k in section.keys if k.name in naming):
            depends.setdefault(key.name, []).append(only(key.form))
        out["if"] = {"type": "object", "not": {"anyOf": [{"required": [n]} for n in naming]}}
        out["then"] = only(default)
    if depends:
        out["dependentSchemas"] = {n: s[0] if len(s) == 1 else {"allOf": s} for n, s in depends.items()}
    if section.together:
        out["dependentRequired"] = {n: [m for m in section.together if m != n] for n in section.together}
    return out


#: A map has no motion to oppose: a file with a ``workspace:`` needs a fixed load direction.
_WORKSPACE_LOAD = {
    "if": {"required": ["workspace"]},
    "then": {
        "description": "a workspace map needs a fixed load direction [ux, uy]",
        "required": ["load"],
        "properties": {
            "load": {"type": "object", "required": ["direction"], "properties": {"direction": {"type": "array"}}}
        },
    },
}


def json_schema(kind: str) -> dict[str, Any]:
    """The JSON Schema (2020-12) of a file of ``kind`` (:data:`KINDS`): ``experiment`` (``prrr run``),
    ``workspace`` (an experiment with a ``workspace:`` section) or ``sweep`` (one with a ``sweep:`` section).

    Raises:
        ValueError: an unknown kind.
    """
    if kind not in KINDS:
        raise ValueError(f"expected a kind of file from {KINDS}, got {kind!r}")
    secs = sections()
    root = _section_json(secs["experiment"])
    if kind == "sweep":
        root["properties"]["sweep"] = {"$ref": "#/$defs/sweep"}
    if kind != "experiment":
        root["required"] = [*root.get("required", ()), kind]
    titles = {"experiment": "prrr experiment file", "workspace": "prrr workspace file", "sweep": "prrr sweep file"}
    out = {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": titles[kind], **root, **_WORKSPACE_LOAD}
    used = [n for n in secs if n != "experiment" and (n != "sweep" or kind == "sweep")]
    out["$defs"] = {n: _section_json(secs[n]) for n in used}
    return out


def schema_text(kind: str) -> str:
    """:func:`json_schema` as the text of ``prrr/schemas/<kind>.schema.json`` (what ``prrr schema KIND`` prints)."""
    return json.dumps(json_schema(kind), indent=2, ensure_ascii=False) + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _shown_default(key: Key) -> str:
    if key.required:
        return "required"
    if key.shown:
        return key.shown
    if key.default is UNSET:
        return ""
    value = _json_default(key.default)
    if value is _NoJson:
        return "`.inf`" if key.default == math.inf else ""
    return f"`{value}`" if isinstance(value, str) else f"`{json.dumps(value)}`"


def _where(secs: dict[str, Section]) -> dict[str, list[str]]:
    """The key paths at which each section is written (``variants[i].optimizer``, ...)."""
    out: dict[str, list[str]] = {name: [] for name in secs}

    def visit(name: str, prefix: str) -> None:
        for key in secs[name].keys:
            path = f"{prefix}.{key.name}" if prefix else key.name
            if isinstance(key.type, ListOf):
                path += "[i]"
            for ref in _refs(key.type):
                out[ref].append(path)
                visit(ref, path)

    visit("experiment", "")
    out["sweep"] = ["sweep"]
    return {name: sorted(paths, key=lambda p: "[i]" in p) for name, paths in out.items()}  # the file's own first


def reference_markdown() -> str:
    """The reference of the experiment, workspace and sweep files: one table per section, every key with its
    type, allowed values, default, unit and meaning (Markdown, for the documentation site)."""
    secs = sections()
    where = _where(secs)
    lines = [
        "# Experiment file reference",
        "",
        "An experiment file runs with `prrr run`; with a `workspace:` section it is also a workspace file "
        "(`prrr workspace`); with a `sweep:` section it is a sweep file (`prrr sweep`). `prrr schema "
        "experiment|workspace|sweep` prints the JSON Schema of each, which the package ships in `prrr/schemas/`; "
        "the shipped files start with `# yaml-language-server: $schema=../schemas/<kind>.schema.json`, so that an "
        "editor with a YAML language server completes and checks their keys. `null` for a section is an empty "
        "section.",
        "",
        "Beyond these tables, the loader refuses what a schema cannot state:",
        "",
        *(f"- {reason}." for reason in LOADER_ONLY.values()),
    ]
    for name, section in secs.items():
        title = "The top level" if name == "experiment" else f"`{where[name][0]}`"
        lines += ["", f"## {title}", "", section.meaning]
        if len(where[name]) > 1:
            lines += ["", "Also at " + ", ".join(f"`{p}`" for p in where[name][1:]) + "."]
        lines += ["", "| key | type | allowed values | default | unit | meaning |", "|---|---|---|---|---|---|"]
        for key in section.keys:
            cells = (f"`{key.name}`", key.type.kind(), key.type.allowed(), _shown_default(key), key.unit, key.meaning)
            lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"
