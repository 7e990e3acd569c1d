"""One registry of optimisers: one signature, one progress convention (a running count), used by the
experiment file's ``method`` and by the study alike."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

from prrr.config import specs
from prrr.config.experiment import METHODS, OptimizerSpec, parse_experiment, resolved_settings
from prrr.core.geometry import Manipulator
from prrr.core.objective import SignedObjectiveFn, fast_rail_objective, rail_objective
from prrr.core.validate import Context, number
from prrr.errors import ConfigError
from prrr.optim import OPTIMISERS, Optimiser, per_pose_methods, timed_methods
from prrr.optim.base import RAIL_STEP, MemoryEstimate, OptimResult
from prrr.optim.dynamic import DynamicSettings
from prrr.optim.exhaustive import ExhaustiveSettings
from prrr.optim.ga import GASettings
from prrr.optim.path import TRADEOFF_STEPS, PathSettings
from prrr.study.problem import rail_problem
from prrr.study.timed import timed_of
from prrr.study.variant import optimise_rails, run_variant

#: Small settings of each method (fast), different from the defaults where that is cheaper.
SMALL = {
    "ga": GASettings(bits=10, population=12, generations=40, stall_generations=5),
    "exhaustive": ExhaustiveSettings(resolution=21, refine_rounds=6),
    "path": PathSettings(max_rail_step=0.002, resolution=11),
    "dynamic": DynamicSettings(coefficients=6, iterations=10, screen=4, restarts=1, start_resolution=5),
}
#: What a method that needs the timing (``timed``) is given in the experiment file.
TIMING = {"duration": 0.5, "profile": "minimum_jerk"}
POSES = np.stack([np.linspace(0.30, 0.40, 15), np.full(15, 0.144), np.zeros(15)], axis=-1)
WRENCH = np.array([-46.46, 0.0, 0.0])


def test_the_experiment_file_and_the_registry_name_the_same_methods():
    assert METHODS == tuple(OPTIMISERS) == ("ga", "exhaustive", "path", "dynamic")
    spec = OptimizerSpec()
    for name, entry in OPTIMISERS.items():
        assert entry.name == name
        # The experiment file's settings section of each method is the entry's settings class.
        assert type(spec.of(name)) is entry.settings
        assert spec.of(name) == entry.default
        assert dataclasses.is_dataclass(entry.settings)
    # One signature for every minimiser.
    params = {tuple(inspect.signature(e.minimise).parameters) for e in OPTIMISERS.values()}
    assert params == {("f", "lower", "upper", "n_points", "settings", "rng", "progress")}


def _objective(method: str, manip: Manipulator):
    """The objective the study hands ``method`` at POSES: for a timed method with its timed problem."""
    if not OPTIMISERS[method].timed:
        return fast_rail_objective(manip, POSES, WRENCH)
    doc = {
        "name": "timed",
        "trajectory": {"waypoints": [[*p[:2], 0.0] for p in POSES[[0, -1]]], "step": float(POSES[1, 0] - POSES[0, 0])},
        "optimizer": {"method": method},
        "variants": [{"name": "v", "redundant_legs": list(manip.redundant_legs)}],
    }
    doc["trajectory"]["timing"] = TIMING
    exp = parse_experiment(doc)
    assert exp.poses().shape == POSES.shape
    return rail_problem(exp.variants[0], exp.poses(), WRENCH, timed_of(exp)).f


@pytest.mark.parametrize("method", list(OPTIMISERS))
def test_progress_is_a_running_count_ending_at_the_total(method):
    entry = OPTIMISERS[method]
    manip = Manipulator(redundant_legs=(1, 2))
    f = _objective(method, manip)
    k = manip.redundant_index
    calls = []
    res = entry.minimise(
        f, manip.rho_lower[k], manip.rho_upper[k], len(POSES), SMALL[method], np.random.default_rng(3),
        lambda done, total: calls.append((done, total)),
    )  # fmt: skip
    total = entry.total(SMALL[method], 2, len(POSES))
    assert total > 1 and calls[-1] == (total, total)
    assert all(t == total for _, t in calls)
    done = [d for d, _ in calls]
    assert done[0] >= 1 and all(b > a for a, b in zip(done, done[1:], strict=False)), done
    assert res.rho.shape == (len(POSES), 2)


def test_deterministic_methods_ignore_the_generator():
    manip = Manipulator(redundant_legs=(3,))
    f = fast_rail_objective(manip, POSES, WRENCH)
    lo, hi = manip.rho_lower[[2]], manip.rho_upper[[2]]
    for method in ("exhaustive", "path"):
        entry = OPTIMISERS[method]
        a = entry.minimise(f, lo, hi, len(POSES), SMALL[method], None, None)
        b = entry.minimise(f, lo, hi, len(POSES), SMALL[method], np.random.default_rng(9), None)
        assert a.rho.tobytes() == b.rho.tobytes() and a.value.tobytes() == b.value.tobytes()


def _experiment(method: str):
    settings = {f.name: getattr(SMALL[method], f.name) for f in dataclasses.fields(SMALL[method])}
    trajectory: dict = {"start": [0.30, 0.144], "end": [0.314, 0.144], "step": 0.001}
    if OPTIMISERS[method].timed:
        trajectory["timing"] = TIMING
    return parse_experiment(
        {
            "name": "registry",
            "trajectory": trajectory,
            "optimizer": {"method": method, "seed": 5, method: settings},
            "variants": [{"name": f"2-DOKR {method}", "redundant_legs": [1, 2]}],
        }
    )


@pytest.mark.parametrize("method", list(OPTIMISERS))
def test_the_study_reports_a_running_count_per_variant(method):
    """What ``prrr run`` and ``prrr render`` feed their bars: never stuck at 1 (increments were passed)."""
    exp = _experiment(method)
    calls = []
    run_variant(exp, exp.variants[0], lambda label, done, total: calls.append((label, done, total)))
    total = OPTIMISERS[method].total(SMALL[method], 2, len(exp.poses()))
    assert {c[0] for c in calls} == {f"2-DOKR {method}"}
    done = [c[1] for c in calls]
    assert all(c[2] == total for c in calls) and done[-1] == total
    assert all(b > a for a, b in zip(done, done[1:], strict=False)), done


@pytest.mark.parametrize("method", list(OPTIMISERS))
def test_the_study_runs_the_registry_entry(method):
    exp = _experiment(method)
    variant = exp.variants[0]
    manip = variant.manipulator
    k = manip.redundant_index
    poses, wrench = exp.poses(), exp.wrench()
    timed = timed_of(exp)
    res, sweep = optimise_rails(variant, poses, wrench, None, timed)
    f = rail_problem(variant, poses, wrench, timed).f
    entry = OPTIMISERS[method]
    direct = entry.minimise(
        f, manip.rho_lower[k], manip.rho_upper[k], len(poses), SMALL[method], np.random.default_rng(5), None
    )
    assert res.rho.tobytes() == direct.rho.tobytes() and res.value.tobytes() == direct.value.tobytes()
    if entry.tradeoff is None:
        assert sweep is None
    else:  # the trade-off sweep: every bound of TRADEOFF_STEPS and the experiment's own, in order
        steps = [s for s, _ in sweep]
        assert steps == sorted(set(TRADEOFF_STEPS) | {SMALL[method].max_rail_step})
        for step, r in sweep:
            one = entry.minimise(
                f, manip.rho_lower[k], manip.rho_upper[k], len(poses),
                dataclasses.replace(SMALL[method], max_rail_step=step), None, None,
            )  # fmt: skip
            assert r.rho.tobytes() == one.rho.tobytes()


def test_the_entries_say_what_each_method_is():
    assert per_pose_methods() == ("ga", "exhaustive")
    assert timed_methods() == ("dynamic",)
    assert [e.keeps_sign for e in OPTIMISERS.values()] == [False, False, True, False]
    spec = OptimizerSpec()
    assert spec.method == "ga" and spec.settings is spec.of("ga") and spec.rail_step == RAIL_STEP == 0.001
    path = spec.with_settings(path=PathSettings(0.004))
    assert path.of("path") == PathSettings(0.004) and path.of("ga") is spec.of("ga")
    assert dataclasses.replace(path, method="path").rail_step == 0.004
    # The study's objective carries the sign of det J_x (the path optimiser keeps it); the general one does not.
    manip = Manipulator(redundant_legs=(1,))
    assert isinstance(fast_rail_objective(manip, POSES, WRENCH), SignedObjectiveFn)
    assert not isinstance(rail_objective(manip, POSES, WRENCH), SignedObjectiveFn)
    with pytest.raises(TypeError, match="must be a GASettings"):
        OptimizerSpec(methods={"ga": PathSettings(0.001)})
    with pytest.raises(ConfigError, match="method: expected one of 'ga', 'exhaustive', 'path', 'dynamic'"):
        OptimizerSpec(method="hold")


@dataclasses.dataclass(frozen=True)
class HoldSettings:
    """Rails held at one place of their box: lower + at·(upper − lower)."""

    at: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "at", number(Context().at("at"), self.at, low=0.0, high=1.0))


def hold_minimise(f, lower, upper, n_points, settings, rng, progress=None):
    rho = np.tile(lower + settings.at * (upper - lower), (n_points, 1))
    value = np.asarray(f(rho[:, None, :], np.arange(n_points)))[:, 0]
    if progress is not None:
        progress(1, 1)
    return OptimResult(rho, value, n_points, 1)


def hold_percent(ctx, section, n_points):
    """``at_percent`` [%] instead of ``at``."""
    if "at_percent" in section:
        section = dict(section)
        section["at"] = number(ctx.at("at_percent"), section.pop("at_percent"), low=0.0, high=100.0) / 100.0
    return section


def test_a_new_method_is_one_registry_entry(monkeypatch):
    """An entry added to the registry is a method of the experiment file, its section read generically (its
    fields and extra keys, errors at their key path), its settings resolved, and what the study runs."""
    hold = Optimiser(
        "hold", HoldSettings, HoldSettings(), hold_minimise, lambda s, k, p: 1,
        lambda s, k, p, b: MemoryEstimate(8 * k * p, "at"), per_pose=True, keys=("at_percent",), parse=hold_percent,
    )  # fmt: skip
    monkeypatch.setitem(OPTIMISERS, "hold", hold)
    monkeypatch.setattr(specs, "METHODS", (*METHODS, "hold"))
    doc = {
        "name": "hold",
        "trajectory": {"start": [0.30, 0.144], "end": [0.31, 0.144], "step": 0.005},
        "optimizer": {"method": "hold", "hold": {"at_percent": 25}},
        "variants": [{"name": "1-DOKR", "redundant_legs": [1]}],
    }
    exp = parse_experiment(doc)
    spec = exp.variants[0].optimizer
    assert spec.entry is hold and spec.settings == HoldSettings(at=0.25) and spec.rail_step == RAIL_STEP
    assert resolved_settings(exp)["optimizer"]["hold"] == {"at": 0.25}
    res = run_variant(exp, exp.variants[0])
    manip = exp.variants[0].manipulator
    np.testing.assert_array_equal(res.rho[:, 0], 0.75 * manip.rho_lower[0] + 0.25 * manip.rho_upper[0])
    assert res.rho.shape == (3, 3) and np.all(res.rho[:, 1:] == 0.0)
    for section, key in (({"at": 2}, "optimizer.hold.at"), ({"at_percent": -1}, "optimizer.hold.at_percent")):
        with pytest.raises(ConfigError, match=rf"^h\.yaml: {key}: expected a number"):
            parse_experiment({**doc, "optimizer": {"method": "hold", "hold": section}}, source="h.yaml")
    with pytest.raises(ConfigError, match=r"optimizer\.hold\.atx: unknown key 'atx'; did you mean 'at'"):
        parse_experiment({**doc, "optimizer": {"hold": {"atx": 1}}})
