"""The one schema of the files (prrr.config.schema): its JSON Schemas are shipped and checked against the loader.

The shipped JSON Schemas are what the code generates; every shipped file starts with the editor's comment
pointing at its schema and validates against it; and on the bad-file corpus of the loader's own tests
(tests/test_experiment.py, test_workspace_maps.py, test_sweep.py) and on documents generated from every key
of the schema (its default, null, other types, values past its bounds, a bad choice, an unknown key), the
JSON Schema and the loader accept and refuse the same documents, except the refusals listed in
``LOADER_ONLY_CASES``, each with the reason (:data:`prrr.config.schema.LOADER_ONLY`) a schema cannot state it.
That list is exact: a listed case the schema refuses fails too, so the test cannot pass by accident.
"""

from __future__ import annotations

import copy
import json
import tempfile
from pathlib import Path
from typing import Any

import jsonschema
import test_experiment
import test_fuzz
import test_sweep
import test_timing
import test_workspace_maps
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from prrr.app.cli import main
from prrr.config.experiment import EXPERIMENTS_DIR, load_experiment, parse_experiment, resolved_settings
from prrr.config.parser import TRAJ_FORM_KEYS
from prrr.config.schema import KINDS, LOADER_ONLY, UNSET, json_schema, reference_markdown, schema_text, sections
from prrr.config.sweep import load_sweep, parse_sweep
from prrr.config.types import Bool, Choice, Int, ListOf, Name, Num, Ref, Text, Union, Vec
from prrr.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
SCHEMAS = ROOT / "prrr" / "schemas"
VALIDATORS = {kind: jsonschema.Draft202012Validator(json_schema(kind)) for kind in KINDS}

#: A pose file as a spreadsheet saves it: with a byte-order mark, CRLF line ends.
POSES = Path(tempfile.mkdtemp(prefix="prrr-schema-")) / "poses.csv"
POSES.write_bytes("\ufeffx,y,phi_deg\r\n0.3,0.144,0\r\n0.31,0.144,5\r\n".encode())
#: Minimal documents into which a generated value is put, by section (a trajectory by its form).
BASE = {"name": "x", "trajectory": {"start": [0.3, 0.144], "end": [0.31, 0.144], "step": 0.005}}
WORKSPACE = {"x": [0, 0.5], "y": [0, 0.5], "step": 0.1}
FORMS = {
    "line": BASE["trajectory"],
    "waypoints": {"waypoints": [[0.3, 0.144, 0], [0.31, 0.144, 0]], "step": 0.005},
    "arc": {"arc": {"center": [0.3, 0.144], "radius": 0.01, "start_deg": 0, "end_deg": 45}, "step": 0.005},
    "file": {"file": str(POSES)},
}


def kind_of(doc: Any) -> str:
    if isinstance(doc, dict) and "sweep" in doc:
        return "sweep"
    return "workspace" if isinstance(doc, dict) and "workspace" in doc else "experiment"


def loader_accepts(doc: Any, kind: str) -> bool:
    try:
        (parse_sweep if kind == "sweep" else parse_experiment)(copy.deepcopy(doc), "exp.yaml")
    except ConfigError as exc:
        assert "\n" not in str(exc)
        return False
    return True


def test_the_shipped_schemas_are_what_the_code_generates():
    for kind in KINDS:
        jsonschema.Draft202012Validator.check_schema(json_schema(kind))
        shipped = (SCHEMAS / f"{kind}.schema.json").read_text(encoding="utf-8")
        assert shipped == schema_text(kind), (
            f"prrr/schemas/{kind}.schema.json is stale: regenerate it with "
            f"'python -m prrr schema {kind} > prrr/schemas/{kind}.schema.json'"
        )


def test_prrr_schema_prints_it(capsys):
    assert main(["schema", "sweep"]) == 0
    assert capsys.readouterr().out == schema_text("sweep")
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out) == json_schema("experiment")
    assert main(["schema", "sweeps"]) == 2
    assert "invalid choice: 'sweeps'" in capsys.readouterr().err


def test_every_shipped_file_points_at_its_schema_and_validates():
    files = sorted(EXPERIMENTS_DIR.glob("*.yaml"))
    assert len(files) >= 9 and (ROOT / "experiments").resolve() == EXPERIMENTS_DIR
    for path in files:
        text = path.read_text(encoding="utf-8")
        doc = yaml.safe_load(text)
        kind = kind_of(doc)
        first = text.splitlines()[0]
        assert first == f"# yaml-language-server: $schema=../schemas/{kind}.schema.json", path.name
        target = first.split("$schema=")[1]
        # The same relative path works from the package and from the source tree's experiments/ link.
        assert (path.parent / target).resolve() == SCHEMAS / f"{kind}.schema.json"
        assert (ROOT / "experiments" / target).is_file()
        errors = [e.message for e in VALIDATORS[kind].iter_errors(doc)]
        assert not errors, (path.name, errors)
        (load_sweep if kind == "sweep" else load_experiment)(path)


def test_every_settings_the_results_record_validate():
    """The resolved settings of every shipped experiment (every key written out, defaults included)."""
    for path in sorted(EXPERIMENTS_DIR.glob("*.yaml")):
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
        if kind_of(doc) == "sweep":
            continue
        settings = resolved_settings(load_experiment(path))
        errors = [e.message for e in VALIDATORS[kind_of(settings)].iter_errors(settings)]
        assert not errors, (path.name, errors)


# --------------------------------------------------------------------------------------------------
# The schema and the loader agree


def _cases(test) -> list[tuple]:
    """The argument tuples of a test's ``parametrize`` mark: the bad-file corpus of the loader's tests."""
    (mark,) = [m for m in test.pytestmark if m.name == "parametrize"]
    return list(mark.args[1])


def corpus() -> list[tuple[str, Any]]:
    """(case id, document) of every bad document of the loader's tests."""
    out = []
    for test in (
        test_experiment.test_bad_input_names_file_key_and_expectation,
        test_experiment.test_errors_name_key_given_and_expected,
    ):
        out += [(f"{path}: {expect}", doc) for doc, path, expect in _cases(test)]
    base = {**test_workspace_maps.BASE, "workspace": {"x": [0, 0.5], "y": [0, 0.5], "step": 0.1}}
    for change, where in _cases(test_workspace_maps.test_bad_workspace_files_are_refused_at_their_key_path):
        out.append((where.removeprefix("ws.yaml: "), {**base, **change}))
    for trajectory, extra, where, what in _cases(test_timing.test_refusals_name_the_key_path):
        out.append((f"{where}: {what}", {"name": "x", "trajectory": trajectory, "load": test_timing.FIXED, **extra}))
    for section, where, what in _cases(test_sweep.test_a_bad_sweep_is_refused_with_exit_2_naming_the_key_path):
        out.append((f"sweep {where}: {what}", {**copy.deepcopy(test_sweep.BASE), "sweep": section}))
    return out + EXTRA


#: Refusals of the reasons the corpus above does not show.
EXTRA = [
    ("unreachable", {**BASE, "manipulator": {"proximal": 0.05, "distal": 0.05}}),
    ("a whole float", {**BASE, "optimizer": {"ga": {"population": 30.0}}}),
    ("a zero-width space", {"name": "a\u200bb"}),
    ("no pose file", {**BASE, "trajectory": {"file": str(POSES.with_name("none.csv"))}}),
    ("too much memory", {**BASE, "optimizer": {"method": "exhaustive", "exhaustive": {"resolution": 10**6}}}),
]

PLACES = {  # section -> (where in a document its keys are, the document)
    "experiment": ((), BASE),
    "manipulator": (("manipulator",), BASE),
    "trajectory.arc": (("trajectory", "arc"), {**BASE, "trajectory": FORMS["arc"]}),
    "load": (("load",), BASE),
    "variant": (("variants", 0), {**BASE, "variants": [{"name": "a", "redundant_legs": [1]}]}),
    "workspace": (("workspace",), {**BASE, "load": {"direction": [-1, 0]}, "workspace": WORKSPACE}),
    "sweep": (("sweep",), {**BASE, "sweep": {"parameters": {"load.force": [1.0, 2.0]}}}),
}


def probes(t: Any) -> list[tuple[str, Any]]:
    """Values to try for a key of type ``t``: of other types, at and past its bounds, a bad choice."""
    out: list[tuple[str, Any]] = [("null", None), ("a mapping", {"a": 1})]
    if not isinstance(t, Text | Name | Union):
        out.append(("a string", "x"))
    if isinstance(t, Num | Int):
        out.append(("a list", [1]))
        step = 1 if isinstance(t, Int) else 1e-6
        for bound, strict, sign in (
            (t.low, getattr(t, "strict_low", False), -1),
            (t.high, getattr(t, "strict_high", False), 1),
        ):
            if bound is not None:
                out += (
                    [("its bound", bound), ("past its bound", bound + sign * step)]
                    if not strict
                    else [("its bound", bound)]
                )
    if isinstance(t, Int):
        out.append(("a fraction", 1.5))
        if t.odd:
            out.append(("even", t.low + 1))
    if isinstance(t, Bool):
        out.append(("a number", 1))
    if isinstance(t, Text | Name):
        out += [("a number", 3), ("empty", ""), ("blank", " ")]
    if isinstance(t, Name):
        out += [
            ("a slash", "a/b"),
            ("a leading space", " a"),
            ("a dot", "."),
            ("a tab", "a\tb"),
            ("long", "x" * (t.longest + 1)),
        ]
    if isinstance(t, Choice):
        out += [("a bad choice", "no-such-choice"), ("a number", 3)]
    if isinstance(t, Vec):
        out += [("too long", [0.0] * (len(t.labels) + 1)), ("strings", ["x"] * len(t.labels))]
    if isinstance(t, ListOf):
        out += [("empty", [])] if t.least else []
        out += [("a bad item", ["x"])]
    if isinstance(t, Ref):
        out += [("a list", [1]), ("an unknown key", {"no_such_key": 1})]
    return out


def generated() -> list[tuple[str, Any]]:
    """(case id, document): every key of the schema set to its default, and to each of its :func:`probes`."""
    out = [(f"trajectory as {form}", {**BASE, "trajectory": doc}) for form, doc in FORMS.items()]
    # Every key of one form in a trajectory of another, and a list of orientations along a line.
    given = {"start": [0.3, 0.144], "end": [0.31, 0.144], "phi_deg": 0, "file": str(POSES)}
    given.update(waypoints=FORMS["waypoints"]["waypoints"], arc=FORMS["arc"]["arc"])
    for form, doc in FORMS.items():
        for other in (k for k in given if k not in TRAJ_FORM_KEYS[form]):
            out.append((f"trajectory as {form} = with {other}", {**BASE, "trajectory": {**doc, other: given[other]}}))
    out.append(("trajectory as line = phi_deg a list", {**BASE, "trajectory": {**FORMS["line"], "phi_deg": [0, 10]}}))
    for name, section in sections().items():
        if name == "trajectory":
            places = {form: (("trajectory",), {**BASE, "trajectory": FORMS[form]}) for form in section.forms}
            places[""] = places["line"]
        elif name in PLACES:
            places = {"": PLACES[name]}
        elif name.startswith(("optimizer", "constraints", "singularity", "mujoco", "video", "manipulator.")):
            places = {"": (tuple(name.split(".")), BASE)}
        for key in section.keys:
            at, base = places[key.form or ""]
            values = [("its default", json.loads(json.dumps(key.default)))] if key.default is not UNSET else []
            if name == "sweep" and key.name == "parameters":
                values = SWEEP_PROBES
            else:
                values += probes(key.type)
            path = ".".join(str(p) for p in (*at, key.name))
            for label, value in values:
                doc = copy.deepcopy(base)
                node = doc
                for step in at:
                    node = node.setdefault(step, {}) if isinstance(step, str) else node[step]
                node[key.name] = value
                out.append((f"{path} = {label}", doc))
            if key.required:
                doc = copy.deepcopy(base)
                node = doc
                for step in at:
                    node = node[step]
                node.pop(key.name, None)
                out.append((f"{path} missing", doc))
    return out


SWEEP_PROBES = [
    ("empty", {}),
    ("name", {"name": ["a", "b"]}),
    ("not a list", {"load.force": 3.0}),
    ("a value twice", {"load.force": [1.0, 1.0]}),
    ("a misspelt key", {"load.forse": [1.0]}),
    ("a bad value", {"load.force": [1.0, -2.0]}),
    ("a bad value in a variant", {"variants[0].redundant_legs": [[1], [4]]}),
    ("a bad path", {"load..force": [1.0]}),
    ("a section", {"optimizer.ga": [{"bits": 8}, {"bits": "x"}]}),
    ("good", {"optimizer.ga.bits": [8, 16], "trajectory.step": [0.005, 0.0025]}),
]


#: The refusals of the corpus and of the generated documents that the schema lets through, each with the
#: reason (a key of LOADER_ONLY) it cannot refuse them.
LOADER_ONLY_CASES = {
    "manipulator.rail_limits: rho_min <= rho_max": "order",
    "manipulator.rail_limits[1]: rho_min <= rho_max": "order",
    "trajectory: longer than the path": "order",
    "variants[1].name: used twice": "cross-key",
    "manipulator.base_points[1][1]: finite number": "non-finite",
    "manipulator.platform_points[1][1]: finite number": "non-finite",
    "manipulator.platform_points: expected a platform with a size: the points all lie at the reference point P": (
        "order"
    ),
    "manipulator.base_side: finite number": "non-finite",
    "manipulator.inertia.platform.com[1]: finite number": "non-finite",
    "manipulator.inertia.carriage_mass[2]: finite number": "non-finite",
    "manipulator.base_side: finite number (2)": "non-finite",
    "trajectory.end: other than the start": "order",
    "trajectory.step: no longer than the path (0.23 m), got 1.0": "order",
    "trajectory.step: at most 1000000 trajectory points": "size",
    "optimizer.ga.elite: < population (30), got 50": "cross-key",
    "workspace.x: expected [min, max]": "order",
    "workspace.step: expected a step no longer": "order",
    "workspace.step: the grid has": "size",
    "optimizer.method: variant '1-DOKR': 'path' optimises along an ordered trajectory": "cross-key",
    "variants[0].optimizer.method: variant 'a'": "cross-key",
    "sweep sweep design d1: [0.1, 0.05]": "order",
    "sweep variants[5].redundant_legs: no entry [5]": "sweep-design",
    "sweep manipulator.distal: overlaps": "sweep-design",
    "sweep sweep.parameters: zip": "sweep-design",
    "unreachable": "physics",
    "a whole float": "whole-float",
    "a zero-width space": "printable",
    "no pose file": "files",
    "too much memory": "files",
    "optimizer.ga.population = its bound": "cross-key",  # 2, and elite is 2
    "optimizer.dynamic.screen = its bound": "cross-key",  # 0, and restarts is 2 (at most screen)
    "trajectory.timing: expected a duration [s] or a speed": "cross-key",
    "trajectory.timing.accel: needs accel": "cross-key",
    "trajectory.timing.accel: takes at least 1.35647 s, more than the duration 1 s: expected accel >= 0.92 m/s²": (
        "physics"
    ),
    "trajectory.timing.accel: reaches at most 0.678233 m/s over the path's 0.23 m, not the speed 1 m/s: expected "
    "accel >= 4.34783": "physics",
    "trajectory.timing.accel: trapezoidal profile only": "cross-key",
    "trajectory.timing.times: go with the waypoints form": "cross-key",
    "trajectory.timing.times[2]: times must increase": "order",
    "trajectory.timing.times[2]: run backwards": "physics",
    "mujoco.dynamics: give trajectory.timing": "cross-key",
    "mujoco.dynamics: at least 4 trajectory points": "size",
}


def _unique(cases: list[tuple[str, Any]]) -> list[tuple[str, Any]]:
    """The cases with a repeated id numbered (``... (2)``)."""
    seen: dict[str, int] = {}
    out = []
    for case, doc in cases:
        seen[case] = seen.get(case, 0) + 1
        out.append((case if seen[case] == 1 else f"{case} ({seen[case]})", doc))
    return out


def test_the_schema_and_the_loader_refuse_the_same_bad_files():
    through = set()
    for case, doc in _unique(corpus()):
        kind = kind_of(doc)
        assert not loader_accepts(doc, kind), case  # the corpus is of refusals
        if VALIDATORS[kind].is_valid(doc):
            through.add(case)
    listed = {case for case in LOADER_ONLY_CASES if " = " not in case}
    assert through == listed, (sorted(through - listed), sorted(listed - through))
    assert set(LOADER_ONLY_CASES.values()) == set(LOADER_ONLY)  # each reason shown, and no other


def test_the_schema_and_the_loader_agree_on_every_key():
    cases = _unique(generated())
    assert len(cases) > 600
    through, refused = set(), set()
    for case, doc in cases:
        kind = kind_of(doc)
        schema, loader = VALIDATORS[kind].is_valid(doc), loader_accepts(doc, kind)
        assert schema or not loader, f"the schema refuses a valid document: {case}"
        (through if schema and not loader else refused).add(case)
    listed = {case for case in LOADER_ONLY_CASES if " = " in case}
    assert through == listed, (sorted(through - listed), sorted(listed - through))


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(data=st.data())
def test_the_schema_never_refuses_what_the_loader_accepts(data):
    """Mutants of paper.yaml (tests/test_fuzz.py's): wherever the loader accepts one, so does the schema."""
    tree = test_fuzz.PAPER
    for _ in range(data.draw(st.integers(1, 3))):
        tree = test_fuzz.mutate(tree, data)
    kind = kind_of(tree)
    if loader_accepts(tree, kind):
        assert VALIDATORS[kind].is_valid(tree), [e.message for e in VALIDATORS[kind].iter_errors(tree)]


def test_a_new_method_appears_in_the_schema_and_the_reference(monkeypatch):
    """A registry entry is a section of the schema, its fields' defaults and meanings from its dataclass."""
    from test_registry import HoldSettings, hold_minimise, hold_percent

    from prrr.optim import OPTIMISERS, Optimiser
    from prrr.optim.base import MemoryEstimate

    hold = Optimiser(
        "hold", HoldSettings, HoldSettings(at=0.25), hold_minimise, lambda s, k, p: 1,
        lambda s, k, p, b: MemoryEstimate(0, "at"), per_pose=True, keys=("at_percent",), parse=hold_percent,
    )  # fmt: skip
    monkeypatch.setitem(OPTIMISERS, "hold", hold)
    schema = json_schema("experiment")
    section = schema["$defs"]["optimizer.hold"]
    assert section["properties"]["at"]["default"] == 0.25 and section["properties"]["at"]["type"] == "number"
    assert "at_percent" in section["properties"] and section["additionalProperties"] is False
    assert "hold" in schema["$defs"]["optimizer"]["properties"]["method"]["enum"]
    validator = jsonschema.Draft202012Validator(schema)
    assert validator.is_valid({"name": "x", "optimizer": {"method": "hold", "hold": {"at": 0.5}}})
    assert not validator.is_valid({"name": "x", "optimizer": {"hold": {"atx": 0.5}}})
    assert "## `optimizer.hold`" in reference_markdown()


def test_the_reference_has_every_key_with_its_type_default_and_meaning():
    text = reference_markdown()
    secs = sections()
    for name, section in secs.items():
        rows = [line for line in text.split("\n## ")[1:] if line.startswith(("The top level", f"`{name}`"))]
        assert rows, name
        for key in section.keys:
            assert key.meaning, (name, key.name)
            assert f"| `{key.name}` | {key.type.kind()} |" in text, (name, key.name)
    # Defaults as the dataclasses and the paper state them.
    assert "| `population` | integer | ≥ 2 | `30` |" in text
    assert "| `resolution` | integer | ≥ 2 | `51` |" in text  # the path method's registry default, not the field's 41
    assert "| `force` | number | ≥ 0 | `46.46` | N |" in text
    assert "| `max_rail_step` | number | ≥ 0, or .inf | `0.001` | m |" in text
