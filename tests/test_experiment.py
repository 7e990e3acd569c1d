"""Experiment files: defaults are the paper's, and bad input is refused with file, key path and expectation."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from prrr.config.experiment import (
    Load,
    MujocoSpec,
    VideoSpec,
    load_experiment,
    parse_experiment,
    resolved_settings,
)
from prrr.config.parser import TOP_KEYS
from prrr.config.sweep import load_sweep
from prrr.core import paper
from prrr.core.inertia import MassDescription, Material
from prrr.core.trajectory import Trajectory
from prrr.errors import ConfigError
from prrr.sim.settings import TRACK_TOL, DynamicsSettings, ReplaySettings

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "experiments" / "paper.yaml"


def _assert_refused(doc, prefix: str, expect: str) -> None:
    """The document is refused with one line that starts with ``prefix`` and contains ``expect``."""
    with pytest.raises(ConfigError) as info:
        parse_experiment(doc, source="exp.yaml")
    message = str(info.value)
    assert message.startswith(prefix), message
    assert expect in message, message
    assert "\n" not in message


def test_defaults_are_the_papers_set_up():
    exp = parse_experiment({"name": "x"})
    m = exp.manipulator
    assert (m.base_side, m.platform_side) == (0.5, 0.2)
    assert m.proximal == (0.2, 0.2, 0.2) and m.distal == (0.2, 0.2, 0.2)
    assert m.rail_limits == ((0.05, 0.10),) * 3
    np.testing.assert_allclose(np.degrees(m.rail_angles), [0, 120, 240], atol=1e-12)
    poses = exp.poses()
    # The paper: 0.25 to 0.48 m in 1 mm increments.
    assert poses.shape == (231, 3)
    np.testing.assert_allclose(poses[:, 0], 0.25 + 0.001 * np.arange(231), atol=1e-12)
    assert np.all(poses[:, 1] == 0.144) and np.all(poses[:, 2] == 0.0)
    # 46.46 N opposite to the motion (+x), no moment.
    np.testing.assert_array_equal(exp.wrench(), [-46.46, 0.0, 0.0])
    assert [v.manipulator.redundant_legs for v in exp.variants] == [(), (1,), (1, 2), (1, 2, 3)]
    assert exp.optimizer.method == "ga" and exp.optimizer.objective == "revolute"


def test_paper_module_states_the_papers_set_up():
    """prrr.core.paper, the one source of the set-up, against the paper's Section 5 (written out here)."""
    assert (paper.BASE_SIDE, paper.PLATFORM_SIDE, paper.PROXIMAL, paper.DISTAL) == (0.5, 0.2, 0.2, 0.2)
    np.testing.assert_allclose(np.degrees(paper.RAIL_ANGLES), [0, 120, 240], atol=1e-12)
    assert paper.RAIL_LIMITS == (0.05, 0.10)
    assert (paper.LINE_START, paper.LINE_END, paper.LINE_STEP, paper.LINE_PHI) == (
        (0.25, 0.144),
        (0.48, 0.144),
        0.001,
        0,
    )
    # 46.46 N against the motion, which runs along +x; no moment, and no signed zero.
    assert paper.WRENCH == (-46.46, 0.0, 0.0) and math.copysign(1.0, paper.WRENCH[1]) == 1.0
    assert paper.HOME_POSE == (0.25, 0.144, 0.0)
    assert paper.VARIANTS == {"3-RRR": (), "1-DOKR": (1,), "2-DOKR": (1, 2), "3-DOKR": (1, 2, 3)}


def test_dataclasses_check_their_own_fields_and_the_loader_names_the_key_path():
    """One rule, one place: the dataclass refuses the value, naming its field; the file loader adds file and key."""
    for make, message in (
        (lambda: VideoSpec(width=3), "width: expected an integer >= 16, got 3"),
        (lambda: Trajectory(step=0.0), "step: expected a number > 0.0, got 0.0"),
        (
            lambda: Load(direction=(0.0, 0.0)),
            "direction: expected a non-zero vector [ux, uy] (the direction of the force), got [0.0, 0.0]",
        ),
    ):
        with pytest.raises(ConfigError) as info:
            make()
        assert str(info.value) == message
    _assert_refused({"name": "x", "video": {"width": 3}}, "exp.yaml: video.width: expected an integer >= 16, got 3", "")


def test_shipped_experiments_load():
    files = sorted((ROOT / "experiments").glob("*.yaml"))
    assert PAPER in files
    for path in files:
        if "sweep" in yaml.safe_load(path.read_text()):  # a sweep file: every design is an experiment
            sweep = load_sweep(path)
            assert sweep.runnable and all(d.experiment.variants for d in sweep.runnable)
            continue
        exp = load_experiment(path)
        assert exp.name and exp.variants


def test_paper_file_states_the_defaults():
    """Every value written in paper.yaml equals the built-in default (so the file documents them)."""
    data = yaml.safe_load(PAPER.read_text())
    bare = parse_experiment({"name": "paper"})
    full = parse_experiment(data)
    assert full.manipulator == bare.manipulator
    assert full.trajectory == bare.trajectory
    assert full.load == bare.load
    assert full.thresholds == bare.thresholds


def _leaves(value, path=""):
    """(key path, value) of every scalar of a YAML mapping (lists of numbers count as one value)."""
    if isinstance(value, dict):
        for key, sub in value.items():
            yield from _leaves(sub, f"{path}.{key}" if path else key)
    elif isinstance(value, list) and any(isinstance(v, dict) for v in value):
        for i, sub in enumerate(value):
            yield from _leaves(sub, f"{path}[{i}]")
    else:
        yield path, value


def test_every_default_is_what_paper_yaml_says():
    """The docs and paper.yaml say every key but name defaults to paper.yaml's value: a file with only
    ``name`` resolves, key by key, to what paper.yaml writes (video.enabled defaulted to false once).
    The one documented exception is ``variants``: the paper's four, paper.yaml's first four."""
    written = yaml.safe_load(PAPER.read_text())
    bare = resolved_settings(parse_experiment({"name": "paper"}))
    full = resolved_settings(load_experiment(PAPER))
    # Each value paper.yaml writes is the default (read from the file itself, not through the parser).
    for key in set(written) - {"name", "description", "variants"}:
        for path, value in _leaves(written[key], key):
            got = dict(_leaves(bare))[path]
            assert got == value and type(got) in (type(value), float), f"{path}: default {got!r}, paper.yaml {value!r}"
    # And every resolved setting, the ones paper.yaml leaves out included, is the same (``workspace``, the
    # grid of ``prrr workspace``, has no default: a study file has none; a file without limits has no
    # ``constraints`` section resolved: none is the default, tests/test_constraints.py).
    assert "workspace" not in bare and "workspace" not in full
    assert "constraints" not in full and "constraints" not in bare
    for key in set(TOP_KEYS) - {"name", "description", "variants", "workspace", "constraints"}:
        assert dict(_leaves(full[key], key)) == dict(_leaves(bare[key], key)), key
    assert bare["video"]["enabled"] is True
    assert bare["variants"] == full["variants"][:4] == written["variants"][:4]
    assert [v["optimizer"] for v in full["variants"][4:]] == [{"method": "path"}] * 3


ROUND_TRIP = [
    {"name": "bare"},
    {
        "name": "odd",
        "description": "every section changed",
        "manipulator": {
            "base_side": 0.55,
            "proximal": [0.2, 0.21, 0.19],
            "rail_angles_deg": [1.5, 120.25, 237.3],
            "rail_limits": [[0.0, 0.1], [0.02, 0.12], [0.05, 0.1]],
            "working_mode": "++-",
            "inertia": {
                "density": 1000.0,
                "links": {"mass": [0.1, 0.2], "inertia": [[1e-3, 2e-3], [1e-3, 2e-3], [1.5e-3, 2e-3]]},
                "platform": {"com": [0.0, 0.01]},
                "carriage_mass": [0.3, 0.3, 0.4],
            },
        },
        "trajectory": {
            "start": [0.27, 0.15],
            "end": [0.3, 0.16],
            "step": 0.002,
            "phi_deg": 3.7,
            "timing": {"profile": "trapezoidal", "duration": 1.5, "accel": 0.5},
        },
        "load": {"force": 10.0, "direction": [3.0, -4.0], "moment": 0.25},
        "variants": [
            {"name": "r", "redundant_legs": []},
            {"name": "p", "redundant_legs": [2, 3], "optimizer": {"method": "path", "path": {"resolution": 21}}},
            {"name": "e", "redundant_legs": [1], "optimizer": {"method": "exhaustive", "seed": 4}},
        ],
        "optimizer": {
            "objective": "all",
            "characteristic_length": 0.3,
            "ga": {"population": 12, "mutation_rate": 0.01},
            "path": {"rail_speed": 0.05, "traversal_time": 2.0},
        },
        "singularity": {"cond_max": 50.0},
        "mujoco": {
            "replay": False,
            "dynamics": True,
        },
        "video": {"enabled": False, "width": 320, "stride": 2},
    },
]


@pytest.mark.parametrize(
    "doc",
    [
        *ROUND_TRIP,
        *(d for p in sorted(PAPER.parent.glob("*.yaml")) if "sweep" not in (d := yaml.safe_load(p.read_text()))),
    ],
)
def test_resolved_settings_parse_back_to_the_same_experiment(doc):
    """resolved_settings is an experiment file: parsed (also after a YAML round trip) it is the same experiment."""
    exp = parse_experiment(doc, source="exp.yaml")
    settings = resolved_settings(exp)
    assert list(settings) == [k for k in TOP_KEYS if k in settings]
    assert set(TOP_KEYS) - set(settings) <= {"description", "workspace", "constraints"}
    for text in (None, yaml.safe_dump(settings)):
        again = parse_experiment(settings if text is None else yaml.safe_load(text), source="exp.yaml")
        assert dataclasses.replace(again, raw=None, notes=()) == dataclasses.replace(exp, raw=None, notes=())
        assert set(again.notes) <= set(exp.notes)  # a direction noted as normalised is written normalised
    # Every key is filled in: the sections hold every field of their settings, written or not.
    assert set(settings["video"]) == {"enabled", "width", "height", "fps", "stride", "camera"}
    assert set(settings["mujoco"]["replay_settings"]) >= {"timestep", "kp", "settle_tol"}
    assert set(settings["manipulator"]["inertia"]) >= {"density", "link_width", "platform_thickness", "armature"}
    assert set(settings["optimizer"]["ga"]) >= {"bits", "population", "generations", "mutation_rate"}


def test_load_direction_vector_and_moment():
    exp = parse_experiment({"name": "x", "load": {"force": 10.0, "direction": [0.0, -1.0], "moment": 0.5}})
    np.testing.assert_array_equal(exp.wrench(), [0.0, -10.0, 0.5])
    exp = parse_experiment({"name": "x", "trajectory": {"start": [0.25, 0.2], "end": [0.25, 0.1]}})
    np.testing.assert_allclose(exp.wrench(), [0.0, 46.46, 0.0], atol=1e-12)


def test_load_direction_any_nonzero_vector_is_normalised_with_a_note():
    exp = parse_experiment({"name": "x", "load": {"force": 10.0, "direction": [1, 1]}}, source="my.yaml")
    half = math.sqrt(0.5)
    np.testing.assert_allclose(exp.load.direction, [half, half], rtol=1e-15)
    np.testing.assert_allclose(exp.wrench(), [10 * half, 10 * half, 0.0], rtol=1e-15)
    assert exp.notes == (
        "my.yaml: load.direction: the direction [1, 1] has length 1.41421; normalised to [0.707107, 0.707107] "
        "(the force's magnitude is load.force)",
    )
    # A unit vector (to round-off) is kept as given, without a note; only the zero vector is refused.
    exp = parse_experiment({"name": "x", "load": {"direction": [0.6, -0.8]}})
    assert exp.load.direction == (0.6, -0.8) and exp.notes == ()
    for bad in ([0, 0], [0.0, -0.0]):
        _assert_refused({"name": "x", "load": {"direction": bad}}, "exp.yaml: load.direction", "non-zero vector")


def test_variant_optimizer_override_merges():
    exp = parse_experiment(
        {
            "name": "x",
            "optimizer": {"seed": 3, "path": {"max_rail_step": 0.002}},
            "variants": [
                {"name": "a", "redundant_legs": [2], "optimizer": {"method": "path", "path": {"resolution": 11}}}
            ],
        }
    )
    v = exp.variants[0]
    assert v.optimizer.method == "path" and v.optimizer.seed == 3
    assert v.optimizer.of("path").resolution == 11 and v.optimizer.of("path").max_rail_step == 0.002
    assert v.optimizer.settings is v.optimizer.of("path")


@pytest.mark.parametrize(
    ("doc", "path", "expect"),
    [
        ({"name": "x", "manipulatr": {}}, "manipulatr", "did you mean 'manipulator'"),
        ({"name": "x", "manipulator": {"base_sied": 0.5}}, "manipulator.base_sied", "did you mean 'base_side'"),
        ({"name": "x", "manipulator": {"base_side": "big"}}, "manipulator.base_side", "expected a number"),
        ({"name": "x", "manipulator": {"base_side": -1}}, "manipulator.base_side", "expected a number > 0"),
        ({"name": "x", "manipulator": {"proximal": [0.2, 0.2]}}, "manipulator.proximal", "list of 3"),
        ({"name": "x", "manipulator": {"rail_limits": [0.1, 0.05]}}, "manipulator.rail_limits", "rho_min <= rho_max"),
        (
            {"name": "x", "manipulator": {"rail_limits": [[0, 0.1], [0.1, 0.05], [0, 0.1]]}},
            "manipulator.rail_limits[1]",
            "rho_min <= rho_max",
        ),
        (
            {"name": "x", "manipulator": {"base_side": 0.5, "base_points": [[0, 0], [1, 0], [0, 1]]}},
            "manipulator.base_points",
            "give base_points or base_side, not both",
        ),
        ({"name": "x", "manipulator": {"working_mode": "++"}}, "manipulator.working_mode", "three characters"),
        ({"name": "x", "manipulator": {"inertia": {"density": -1}}}, "manipulator.inertia.density", "> 0"),
        ({"name": "x", "manipulator": {"inertia": {"dencity": 1}}}, "manipulator.inertia.dencity", "'density'"),
        (
            {"name": "x", "manipulator": {"inertia": {"links": {"mass": [0.1, -0.1]}}}},
            "manipulator.inertia.links.mass[1]",
            "> 0.0",
        ),
        (
            {"name": "x", "manipulator": {"inertia": {"links": {"inertia": [[1e-3, 1e-3], [1e-3, 1e-3], [1e-3, 0]]}}}},
            "manipulator.inertia.links.inertia[2][1]",
            "> 0.0",
        ),
        (
            {"name": "x", "manipulator": {"inertia": {"links": {"mass": [0.1]}}}},
            "manipulator.inertia.links.mass",
            "[proximal, distal]",
        ),
        ({"name": "x", "manipulator": {"inertia": {"links": {"masses": 1}}}}, "manipulator.inertia.links", "'mass'"),
        (
            {"name": "x", "manipulator": {"inertia": {"platform": {"mass": 0}}}},
            "manipulator.inertia.platform.mass",
            "> 0",
        ),
        (
            {"name": "x", "manipulator": {"inertia": {"platform": {"com": [0.0, math.nan]}}}},
            "manipulator.inertia.platform.com[1]",
            "finite number",
        ),
        (
            {"name": "x", "manipulator": {"inertia": {"carriage_mass": [0.2, 0.2, math.inf]}}},
            "manipulator.inertia.carriage_mass[2]",
            "finite number",
        ),
        (
            {"name": "x", "manipulator": {"inertia": {"carriage_mass": 0.3, "slider_mass": 0.2}}},
            "manipulator.inertia.carriage_mass",
            "not both",
        ),
        (
            {"name": "x", "mujoco": {"replay_settings": {"inertia": {"density": 8000}}}},
            "mujoco.replay_settings.inertia",
            "give manipulator.inertia",
        ),
        ({"name": "x", "trajectory": {"step": 0}}, "trajectory.step", "> 0"),
        ({"name": "x", "trajectory": {"step": 1.0}}, "trajectory", "longer than the path"),
        ({"name": "x", "load": {"direction": [0, 0]}}, "load.direction", "expected a non-zero vector"),
        ({"name": "x", "load": {"direction": "with_motion"}}, "load.direction", "against_motion"),
        ({"name": "x", "variants": [{"name": "a", "redundant_legs": [4]}]}, "variants[0].redundant_legs", "1, 2, 3"),
        ({"name": "x", "variants": [{"name": "a"}, {"name": "a"}]}, "variants[1].name", "used twice"),
        ({"name": "x", "optimizer": {"method": "gaa"}}, "optimizer.method", "did you mean 'ga'"),
        ({"name": "x", "optimizer": {"ga": {"population": "ten"}}}, "optimizer.ga.population", "integer"),
        ({"name": "x", "optimizer": {"ga": {"popsize": 10}}}, "optimizer.ga.popsize", "unknown key"),
        ({"name": "x", "optimizer": {"seed": -1}}, "optimizer.seed", ">= 0"),
        ({"name": "x", "singularity": {"cond_max": 0.5}}, "singularity", "cond_max"),
        ({"name": "x", "mujoco": {"replay": "yes"}}, "mujoco.replay", "true or false"),
        ({"name": "x", "video": {"width": 3}}, "video.width", ">= 16"),
        ({"name": "a/b"}, "name", "folder name"),
        ({"manipulator": {}}, "name", "missing required key"),
        ([1, 2], "", "mapping"),
    ],
)
def test_bad_input_names_file_key_and_expectation(doc, path, expect):
    _assert_refused(doc, f"exp.yaml: {path}", expect)


def test_yaml_syntax_error_gives_the_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nmanipulator:\n  base_side: [0.5\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: line \d+, column \d+: YAML syntax error"):
        load_experiment(bad)


def test_missing_file():
    with pytest.raises(ConfigError, match="no such experiment file"):
        load_experiment("/nonexistent/x.yaml")


def test_trajectory_not_whole_number_of_steps_keeps_both_ends_evenly_spaced():
    exp = parse_experiment({"name": "x", "trajectory": {"start": [0.25, 0.144], "end": [0.2525, 0.144], "step": 0.001}})
    x = exp.poses()[:, 0]
    assert len(x) == 4 and x[0] == 0.25 and x[-1] == 0.2525
    np.testing.assert_allclose(np.diff(x), 0.0025 / 3, rtol=1e-12)


# --------------------------------------------------------------------------------------------------
# Key paths, given values and expectations of the physical checks.


@pytest.mark.parametrize(
    ("doc", "path", "expect"),
    [
        (
            {"name": "x", "manipulator": {"platform_side": 0.2, "platform_points": [[0, 0], [1, 0], [0, 1]]}},
            "manipulator.platform_points",
            "give platform_points or platform_side, not both",
        ),
        (
            {"name": "x", "manipulator": {"base_points": [[0, 0], [0.5, 0]]}},
            "manipulator.base_points",
            "expected three points [[x, y], [x, y], [x, y]] [m], got 2 points",
        ),
        (
            {"name": "x", "manipulator": {"platform_points": [[0, 0], [0.1, 0], [0, 0.1], [0.1, 0.1]]}},
            "manipulator.platform_points",
            "expected three points [[x, y], [x, y], [x, y]] [m], got 4 points",
        ),
        (
            {"name": "x", "manipulator": {"base_points": [[0, 0], [0.5, float("nan")], [0, 0.5]]}},
            "manipulator.base_points[1][1]",
            "finite number",
        ),
        (
            {"name": "x", "manipulator": {"platform_points": [[0, 0], [0.1, float("inf")], [0, 0.1]]}},
            "manipulator.platform_points[1][1]",
            "finite number",
        ),
        (
            {"name": "x", "manipulator": {"platform_points": [[0, 0], [0.1], [0, 0.1]]}},
            "manipulator.platform_points[1]",
            "list of 2 numbers",
        ),
        (
            {"name": "x", "manipulator": {"platform_points": [[0, 0], [0, 0], [0, 0]]}},
            "manipulator.platform_points",
            "expected a platform with a size: the points all lie at the reference point P",
        ),
        (
            {"name": "x", "manipulator": {"rail_limits": [[0, 0.1], [0.1, "x"], [0, 0.1]]}},
            "manipulator.rail_limits[1][1]",
            "expected a number",
        ),
        ({"name": "x", "manipulator": {"distal": [0.2, 0, 0.2]}}, "manipulator.distal[1]", "> 0.0, got 0.0"),
        ({"name": "x", "manipulator": {"platform_side": 0}}, "manipulator.platform_side", "> 0.0, got 0.0"),
        ({"name": "x", "manipulator": {"base_side": 10**400}}, "manipulator.base_side", "finite number"),
        ({"name": "x", "manipulator": {"base_side": float("nan")}}, "manipulator.base_side", "finite number"),
        (
            {"name": "x", "manipulator": {"proximal": "0.2"}},
            "manipulator.proximal",
            "expected a number or a list of 3 numbers [m], got '0.2'",
        ),
        ({"name": "x", "trajectory": {"end": [0.25, 0.144]}}, "trajectory.end", "other than the start"),
        ({"name": "x", "trajectory": {"step": 1.0}}, "trajectory.step", "no longer than the path (0.23 m), got 1.0"),
        ({"name": "x", "trajectory": {"step": 1e-12}}, "trajectory.step", "at most 1000000 trajectory points"),
        ({"name": "x", "trajectory": {"start": [0.25]}}, "trajectory.start", "list of 2 numbers, got [0.25]"),
        ({"name": "x", "trajectory": {"stepp": 0.1}}, "trajectory.stepp", "did you mean 'step'"),
        ({"name": "x", "load": {"forse": 1}}, "load.forse", "did you mean 'force'"),
        ({"name": "x", "load": {"force": -1}}, "load.force", ">= 0.0, got -1.0"),
        ({"name": "x", "optimizer": {"ga": {"populaton": 9}}}, "optimizer.ga.populaton", "did you mean 'population'"),
        ({"name": "x", "optimizer": {"ga": {"elite": 50}}}, "optimizer.ga.elite", "< population (30), got 50"),
        ({"name": "x", "optimizer": {"ga": {"bits": 53}}}, "optimizer.ga.bits", "integer <= 52, got 53"),
        ({"name": "x", "optimizer": {"exhaustive": {"stencil": 4}}}, "optimizer.exhaustive.stencil", "odd integer"),
        ({"name": "x", "optimizer": {"path": {"criterion": "mean"}}}, "optimizer.path.criterion", "'sum', 'max'"),
        (
            {"name": "x", "variants": [{"name": "a", "optimizer": {"path": {"max_rail_step": -1}}}]},
            "variants[0].optimizer.path.max_rail_step",
            ">= 0.0, got -1.0",
        ),
        ({"name": "x", "optimizer": {"ga": []}}, "optimizer.ga", "mapping"),
        ({"name": "x", "variants": [{"name": "a/b"}]}, "variants[0].name", "folder name"),
        ({"name": "x", "variants": [{"redundant_legs": [1]}]}, "variants[0].name", "missing required key"),
        ({"name": "x", "variants": [{"name": "a", "redundant_legs": [1, 1]}]}, "variants[0].redundant_legs", "[1, 1]"),
        ({"name": "x", "variants": [{"name": "a", "redundant_legs": [True]}]}, "variants[0].redundant_legs", "True"),
        ({"name": "x", "variants": []}, "variants", "non-empty list"),
        ({"name": "x", "description": 3}, "description", "string, got 3"),
        ({"name": "two\nlines"}, "name", "folder name"),
        ({"name": " padded"}, "name", "folder name"),
        ({"name": "x" * 101}, "name", "at most 100 characters"),
        ({"name": "x", 7: 1}, "7", "unknown key 7"),
        ({"name": "x", "new\nkey": 1}, "'new\\nkey'", "unknown key 'new\\nkey'"),
        ({"name": "x", "mujoco": {"replay_settings": {"timestep": -1.0}}}, "mujoco.replay_settings.timestep", "> 0.0"),
    ],
)
def test_errors_name_key_given_and_expected(doc, path, expect):
    _assert_refused(doc, f"exp.yaml: {path}:", expect)


def test_yaml_errors_and_unreadable_files(tmp_path):
    bad = tmp_path / "tab.yaml"
    bad.write_text("name: x\ntrajectory:\n\tstep: 0.1\n")
    with pytest.raises(ConfigError, match=r"tab\.yaml: line 3, column 1: YAML syntax error: found character '\\t'"):
        load_experiment(bad)
    two = tmp_path / "two.yaml"
    two.write_text("name: x\n---\nname: y\n")
    with pytest.raises(ConfigError, match=r"two\.yaml: line 2, column 1: YAML syntax error"):
        load_experiment(two)
    huge = tmp_path / "huge.yaml"
    huge.write_text("name: x\noptimizer: {seed: " + "9" * 5000 + "}\n")
    with pytest.raises(ConfigError, match=r"huge\.yaml: YAML value cannot be read"):
        load_experiment(huge)
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"name: x\n\xff\xfe\n")
    with pytest.raises(ConfigError, match=r"bin\.yaml: not a UTF-8 text file \(byte 8\)"):
        load_experiment(binary)
    with pytest.raises(ConfigError, match="cannot read"):
        load_experiment(tmp_path)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    with pytest.raises(ConfigError, match=r"empty\.yaml: name: missing required key"):
        load_experiment(empty)


def test_step_equal_to_the_length_up_to_round_off_is_one_step():
    """A step written as the path length, computed another way, may exceed math.dist by an ulp."""
    start, end = [0.25, 0.144], [0.33, 0.2]
    step = float(np.nextafter(math.dist(start, end), 1.0))
    exp = parse_experiment({"name": "x", "trajectory": {"start": start, "end": end, "step": step}})
    assert exp.poses().shape == (2, 3)


def test_poses_keep_an_exact_start_and_clean_decimal_steps():
    x_exact = 0.40538377026083555  # 17 significant digits: not a multiple of 1e-12
    exp = parse_experiment({"name": "x", "trajectory": {"start": [x_exact, 0.144], "end": [x_exact + 0.002, 0.144]}})
    x = exp.poses()[:, 0]
    assert x[0] == x_exact
    assert x[1] == x_exact + 0.001  # no rounding of non-decimal coordinates
    # Decimal inputs give decimal points (no 0.25300000000000006), exactly the conftest's paper line.
    paper = parse_experiment({"name": "x"}).poses()
    np.testing.assert_array_equal(paper[:, 0], np.round(0.25 + 0.001 * np.arange(231), 12))
    assert repr(float(paper[3, 0])) == "0.253"
    # A diagonal line: both coordinates on their decimal grid.
    diag = parse_experiment(
        {"name": "x", "trajectory": {"start": [0.2, 0.1], "end": [0.23, 0.14], "step": 0.005}}
    ).poses()
    np.testing.assert_array_equal(
        diag[:, :2], np.column_stack([0.2 + 0.003 * np.arange(11), 0.1 + 0.004 * np.arange(11)]).round(12)
    )


def test_rail_speed_with_traversal_time_sets_the_step_bound():
    # 231 points in 2.3 s: 0.01 s per point; 0.1 m/s of rail is 1 mm per point.
    exp = parse_experiment({"name": "x", "optimizer": {"path": {"rail_speed": 0.1, "traversal_time": 2.3}}})
    assert exp.optimizer.of("path").max_rail_step == pytest.approx(0.001, rel=1e-12)
    with pytest.raises(ConfigError, match=r"optimizer\.path\.traversal_time: rail_speed and traversal_time go"):
        parse_experiment({"name": "x", "optimizer": {"path": {"rail_speed": 0.1}}}, source="e.yaml")
    with pytest.raises(ConfigError, match="not both"):
        parse_experiment(
            {"name": "x", "optimizer": {"path": {"rail_speed": 0.1, "traversal_time": 1.0, "max_rail_step": 0.1}}}
        )


def test_paper_file_states_the_optimizer_defaults():
    """The ga and exhaustive sections of paper.yaml repeat the built-in defaults (they document them)."""
    from prrr.optim.exhaustive import ExhaustiveSettings
    from prrr.optim.ga import GASettings

    full = load_experiment(PAPER)
    assert full.optimizer.of("ga") == GASettings()
    assert full.optimizer.of("exhaustive") == ExhaustiveSettings()


def test_general_manipulator_keys():
    """Explicit points, rails anywhere and negative limits reach the Manipulator as written."""
    exp = parse_experiment(
        {
            "name": "x",
            "manipulator": {
                "base_points": [[0.0, 0.0], [0.5, 0.0], [0.25, 0.4330127018922193]],
                "platform_points": [[-0.05, -0.03], [0.06, -0.03], [0.0, 0.07]],
                "rail_angles_deg": [90, 210, -30],
                "rail_limits": [[-0.05, 0.05], [-0.1, -0.02], [0.0, 0.1]],
            },
            "trajectory": {"start": [0.24, 0.15], "end": [0.26, 0.15], "step": 0.01},
        }
    )
    m = exp.manipulator
    assert m.base_side is None and m.platform_side is None
    np.testing.assert_array_equal(m.platform_points, [[-0.05, -0.03], [0.06, -0.03], [0.0, 0.07]])
    np.testing.assert_allclose(np.degrees(m.rail_angles), [90, 210, -30], atol=1e-12)
    assert m.rail_limits == ((-0.05, 0.05), (-0.1, -0.02), (0.0, 0.1))
    assert all(v.manipulator.platform_points.tobytes() == m.platform_points.tobytes() for v in exp.variants)


def test_mujoco_settings_are_typed_without_importing_mujoco():
    """The experiment file types its MuJoCo settings from prrr.sim.settings, and neither imports MuJoCo."""
    code = "import sys; import prrr.config.experiment, prrr.sim, prrr.sim.settings; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
    spec = parse_experiment({"name": "x"}).mujoco
    assert spec.replay_settings == ReplaySettings() == MujocoSpec().replay_settings
    assert spec.dynamics_settings == DynamicsSettings() == MujocoSpec().dynamics_settings
    assert spec.replay_settings.track_tol == TRACK_TOL == 1e-3  # the documented 1 mm
    custom = parse_experiment(
        {"name": "x", "manipulator": {"inertia": {"density": 8000.0}}, "mujoco": {"replay_settings": {"kp": 2e5}}}
    )
    assert custom.mujoco.replay_settings == ReplaySettings(kp=2e5)
    assert custom.inertia == MassDescription(Material(density=8000.0)) != MassDescription()
