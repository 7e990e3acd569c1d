"""A study with ``trajectory.timing``: every variant's schedule moving, its efforts with inertia, its rails'
rates and their limits, and the ``dynamic`` method through the registry.

Independent checks: the power balance (the efforts' power plus the load's equals the rate of change of the
kinetic energy, differentiated in time by finite differences of :func:`prrr.core.dynamics.kinetic_energy`
along a densely sampled motion); the rails' rates against finite differences of a smooth schedule; the
summary's figures recomputed from the CSV; the rate limits' excess recomputed by hand.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest

from prrr.config.experiment import parse_experiment
from prrr.core.dynamics import body_motion, kinetic_energy
from prrr.errors import ConfigError
from prrr.io.tables import TIMED_COLUMNS, trajectory_csv
from prrr.optim.dynamic_terms import score
from prrr.study.executor import make_executor
from prrr.study.study import run_study
from prrr.study.timed import rail_rates, timed_of, timed_problem
from prrr.study.variant import run_variant

LINE = {"start": [0.30, 0.144], "end": [0.34, 0.144], "step": 0.0005}


def _doc(timing: dict | None, variants: list[dict], **extra) -> dict:
    trajectory = dict(LINE)
    if timing is not None:
        trajectory["timing"] = timing
    return {"name": "timed", "trajectory": trajectory, "variants": variants, **extra}


FAST = {"duration": 0.2, "profile": "minimum_jerk"}
PATH = {"method": "path", "path": {"resolution": 11, "max_rail_step": 0.002}}


def test_without_timing_nothing_moves():
    exp = parse_experiment(_doc(None, [{"name": "1-DOKR", "redundant_legs": [1]}]))
    assert timed_of(exp) is None
    res = run_variant(exp, exp.variants[0], log=lambda _: None)
    assert res.timed is None and res.summary().peak_dynamic_torque_norm is None
    assert not set(TIMED_COLUMNS) & set(trajectory_csv([res]).splitlines()[0].split(","))


@pytest.mark.parametrize("legs", [[], [2], [1, 3], [1, 2, 3]])
def test_the_efforts_with_inertia_balance_the_power(legs):
    """Σ τ θ̇ + Σ f ρ̇ + F·ẋ = dE/dt along the timed line, dE/dt by central differences of E in time (at
    constant speed, so that the samples are equally spaced in time too: 201 of them, 1 ms apart)."""
    doc = _doc({"duration": 0.2, "profile": "constant"}, [{"name": "v", "redundant_legs": legs, "optimizer": PATH}])
    doc["trajectory"]["step"] = 0.0002
    exp = parse_experiment(doc)
    res = run_variant(exp, exp.variants[0], log=lambda _: None)
    moving, manip = res.timed, res.variant.manipulator
    timed = timed_of(exp)
    r, e = moving.rates, moving.efforts
    energy = kinetic_energy(timed.mass, r, body_motion(manip, timed.mass, res.poses, res.legs, r))
    t = moving.motion.t
    power = np.sum(e.tau * r.theta_dot, axis=-1) + np.sum(np.where(manip.redundant_mask, e.force * r.rho_dot, 0.0), -1)
    power += r.twist @ np.asarray(res.wrench)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.diff(t), h, rtol=1e-9)
    gain = (energy[:-4] - 8.0 * energy[1:-3] + 8.0 * energy[3:-1] - energy[4:]) / (12.0 * h)  # fourth order
    error = np.max(np.abs(power[2:-2] - gain)) / np.max(np.abs(power))
    assert 0.0 < error < 1e-4, error


def test_at_rest_the_efforts_with_inertia_are_the_statics():
    """Minimum jerk starts and ends at rest, platform and rails: there the efforts are the statics (to the
    rails' round-off)."""
    exp = parse_experiment(_doc(FAST, [{"name": "v", "redundant_legs": [1, 2], "optimizer": PATH}]))
    res = run_variant(exp, exp.variants[0], log=lambda _: None)
    r = res.timed.rates
    assert np.all(r.twist[[0, -1]] == 0.0) and np.all(r.accel[[0, -1]] == 0.0)
    assert np.max(np.abs(r.rho_dot[[0, -1]])) < 1e-12 and np.max(np.abs(r.rho_ddot[[0, -1]])) < 1e-9
    np.testing.assert_allclose(res.timed.efforts.tau[[0, -1]], res.efforts.tau[[0, -1]], rtol=1e-9, atol=1e-9)
    assert not np.allclose(res.timed.efforts.tau[len(res.poses) // 2], res.efforts.tau[len(res.poses) // 2])


def test_the_rails_rates_are_the_cubics_through_the_samples():
    t = np.linspace(0.0, 1.0, 201)
    rho = 0.07 + 0.02 * np.sin(2.0 * np.pi * t)[:, None] ** 3  # at rest at both ends
    rd, rdd = rail_rates(t, rho, rest=True)
    exact_d = 0.02 * 3 * np.sin(2 * np.pi * t) ** 2 * np.cos(2 * np.pi * t) * 2 * np.pi
    assert np.max(np.abs(rd[:, 0] - exact_d)) < 1e-3 * np.max(np.abs(exact_d))
    assert rd[0, 0] == 0.0 == rd[-1, 0] or abs(rd[0, 0]) < 1e-12
    assert np.max(np.abs(rdd[5:-5, 0] - np.gradient(exact_d, t)[5:-5])) < 2e-2 * np.max(np.abs(np.gradient(exact_d, t)))


def test_the_summary_and_the_table_come_from_the_csv():
    variants = [
        {"name": "3-RRR", "redundant_legs": []},
        {"name": "2-DOKR", "redundant_legs": [1, 2], "optimizer": PATH},
    ]
    exp = parse_experiment(_doc(FAST, variants))
    study = run_study(exp, mujoco=False, log=lambda _: None)
    rows = list(csv.DictReader(io.StringIO(trajectory_csv(study.variants))))
    for res in study.variants:
        mine = [r for r in rows if r["variant"] == res.variant.name]
        t = np.array([float(r["t"]) for r in mine])
        tau = np.array([[float(r[f"tau{i}_dyn"]) for i in (1, 2, 3)] for r in mine])
        tn = np.linalg.norm(tau, axis=-1)
        s = res.summary()
        assert s.duration == pytest.approx(0.2, rel=1e-12)
        assert s.peak_dynamic_torque_norm == np.max(tn)
        rms = math.sqrt(sum(0.5 * (t[i + 1] - t[i]) * (tn[i] ** 2 + tn[i + 1] ** 2) for i in range(len(t) - 1)) / 0.2)
        assert s.rms_dynamic_torque_norm == pytest.approx(rms, rel=1e-12)
        if res.variant.manipulator.dokr:
            speed = max(abs(float(r[f"rho{i}_d"])) for r in mine for i in (1, 2))
            assert s.max_rail_speed == speed and all(r["rho3_d"] == "0.0" for r in mine)
            assert all(r["f3_dyn"] == "" for r in mine)
        else:
            assert s.max_rail_speed is None
    from prrr.io.summary import summary_table

    table = summary_table(study)
    assert "moving: the trajectory in 0.2 s" in table
    assert f"{study.variants[1].summary().peak_dynamic_torque_norm:.4g}" in table


def test_rate_limits_are_judged_on_the_moving_schedule():
    """A per-point GA's rails jump: in time they break a rail speed limit where they jump."""
    limit = 0.5
    v = [{"name": "2-DOKR", "redundant_legs": [1, 2], "constraints": {"rail_speed_max": limit}}]
    exp = parse_experiment(_doc({"duration": 0.4, "profile": "constant"}, v))
    res = run_variant(exp, exp.variants[0], log=lambda _: None)
    rd = res.timed.rates.rho_dot
    excess = np.sum(np.maximum(0.0, np.abs(rd[:, :2]) / limit - 1.0), axis=-1)
    np.testing.assert_array_equal(res.violations.parts["rail_speed_max"], excess)
    assert res.summary().infeasible_points == int(np.count_nonzero(excess > 0))
    assert res.summary().max_rail_speed == np.max(np.abs(rd[:, :2]))


def test_the_dynamic_method_beats_the_quasi_static_schedules_moving():
    """The registry's ``dynamic`` method against the path DP's and the GA's schedules judged with inertia."""
    legs = [1, 2]
    small = {"coefficients": 8, "iterations": 40, "screen": 8, "restarts": 1, "start_resolution": 9}
    variants = [
        {"name": "dynamic", "redundant_legs": legs, "optimizer": {"method": "dynamic", "dynamic": small}},
        {"name": "path", "redundant_legs": legs, "optimizer": PATH},
        {"name": "ga", "redundant_legs": legs},
    ]
    exp = parse_experiment(_doc({"duration": 0.15, "profile": "minimum_jerk"}, variants))
    study = run_study(exp, mujoco=False, log=lambda _: None)
    dyn = study.variant("dynamic")
    assert dyn.timed.own_rates and dyn.optim.rates is not None
    problem = timed_problem(dyn.variant, timed_of(exp), dyn.poses, dyn.wrench)
    mine = score(problem, dyn.rho[:, :2], *dyn.optim.rates)
    for other in ("path", "ga"):
        res = study.variant(other)
        theirs = score(problem, res.rho[:, :2], res.timed.rates.rho_dot[:, :2], res.timed.rates.rho_ddot[:, :2])
        assert mine.rank <= theirs.rank, other
    # The study's efforts with inertia are the optimiser's own score's.
    np.testing.assert_allclose(dyn.timed.efforts.tau, mine.efforts.tau, rtol=1e-12, atol=1e-12)
    # The same bytes on two workers.
    with make_executor(2) as pool:
        two = run_study(exp, mujoco=False, log=lambda _: None, executor=pool)
    assert trajectory_csv(two.variants) == trajectory_csv(study.variants)


@pytest.mark.parametrize(
    ("doc", "key"),
    [
        (_doc(None, [{"name": "d", "redundant_legs": [1], "optimizer": {"method": "dynamic"}}]), "trajectory.timing"),
        (_doc(None, [{"name": "d", "redundant_legs": [1]}], constraints={"rail_speed_max": 1.0}), "trajectory.timing"),
        (
            _doc(None, [{"name": "d", "redundant_legs": [1], "constraints": {"rail_accel_max": 9.0}}]),
            "trajectory.timing",
        ),
        (_doc(FAST, [{"name": "d", "redundant_legs": [1]}], constraints={"rail_speed_max": -1.0}), "rail_speed_max"),
    ],
)
def test_what_needs_time_is_refused_without_it(doc, key):
    with pytest.raises(ConfigError, match=rf"t\.yaml: .*{key}"):
        parse_experiment(doc, source="t.yaml")


def test_a_corner_passed_at_speed_is_noted():
    corner = {"waypoints": [[0.3, 0.144, 0], [0.32, 0.144, 0], [0.32, 0.16, 0]], "step": 0.002}
    doc = {"name": "c", "trajectory": corner, "load": {"direction": [-1, 0]}}
    assert not parse_experiment(doc).notes  # quasi-static: nothing jumps
    doc["trajectory"] = dict(corner, timing=FAST)
    (note,) = parse_experiment(doc, source="c.yaml").notes
    assert note.startswith("c.yaml: trajectory.timing: the path turns 1 corner at speed (at u = 0.02 m)")
    doc["trajectory"] = dict(corner, waypoints=corner["waypoints"][:2], timing=FAST)
    assert not parse_experiment(doc).notes  # one segment, no corner
