"""The dynamic rail optimiser (prrr.optim.dynamic, prrr.optim.dynamic_terms), checked a second way.

- what it minimises: the score's objective against prrr.core.objective.objective_of, and its violation
  against prrr.core.constraints.violation, both on the general model's efforts with inertia
  (prrr.core.dynamics) and indicators (prrr.core.singularity); the trapezoid weights on exact means;
- its gradients: the objective's, the limits' rows' and the peak epigraph's Jacobians in the solver's
  variables against central finite differences;
- what it returns: never worse than its (smoothed) starts nor than the quasi-static schedules as they are
  (their C² interpolant), evaluated with inertia; rate and effort limits kept between the samples too;
  the same bytes for the same seed; within 0.5 % of a brute force on a one-rail case.

The timed line is the benchmark's (benchmarks.bench_dynamic_optim: the paper's line, trapezoidal in
0.25 s); its rates are checked here by finite differences.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import BSpline, make_interp_spline

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.bench_dynamic_optim import brute_force, problem, quasi_static_starts, trapezoidal  # noqa: E402
from prrr.core import paper  # noqa: E402
from prrr.core.constraints import Constraints, violation  # noqa: E402
from prrr.core.dynamics import dynamic_efforts  # noqa: E402
from prrr.core.geometry import Manipulator  # noqa: E402
from prrr.core.inertia import MassModel  # noqa: E402
from prrr.core.kinematics import inverse_kinematics  # noqa: E402
from prrr.core.objective import objective_of  # noqa: E402
from prrr.core.singularity import indicators  # noqa: E402
from prrr.core.splines import spline_basis  # noqa: E402
from prrr.core.statics import Efforts  # noqa: E402
from prrr.errors import ConfigError  # noqa: E402
from prrr.optim.dynamic import DynamicSettings, _Program, dynamic_minimize, schedule_of  # noqa: E402
from prrr.optim.dynamic_terms import DynamicProblem, score, time_weights  # noqa: E402

POINTS = 21
SMALL = DynamicSettings(coefficients=8, screen=16, restarts=1)


def _random_schedule(prob, rng, coefficients=8):
    basis = spline_basis(prob.times, coefficients, 3, prob.rest)
    z = rng.uniform(prob.lower, prob.upper, (basis.size, prob.manip.dokr))
    return basis, z, schedule_of(basis, z)


def test_the_timed_line_has_its_rates():
    poses = np.linspace([0.25, 0.144, 0.0], [0.48, 0.144, 0.3], 4001)
    t, twist, accel = trapezoidal(poses, 0.25)
    assert t[0] == 0.0 and t[-1] == 0.25 and np.all(np.diff(t) > 0)
    inner = slice(40, -40)
    for x, v in ((poses, twist), (twist, accel)):
        fd = np.gradient(x, t, axis=0)
        jumps = np.any(np.abs(np.diff(accel, axis=0)) > 0, axis=1)  # the profile's corners
        near = np.convolve(jumps, np.ones(9), "same") > 0
        keep = ~np.append(near, False)[inner]
        np.testing.assert_allclose(fd[inner][keep], v[inner][keep], rtol=0, atol=1e-3 * np.max(np.abs(v)))
    assert np.all(twist[[0, -1]] == 0.0)


def test_time_weights_give_exact_means_of_linear_functions(rng):
    t = np.sort(np.concatenate([[0.0, 2.0], rng.uniform(0.0, 2.0, 30)]))
    w = time_weights(t)
    assert abs(w.sum() - 1.0) < 1e-15 and np.all(w > 0)
    assert abs(w @ (3.0 * t + 1.0) - 4.0) < 1e-13  # (1/2) ∫₀² (3t + 1) dt = 4


@pytest.mark.parametrize("kind", ["revolute", "all", "peak"])
def test_score_is_the_general_models_objective_and_violation(kind, rng):
    prob = problem((1, 2), POINTS, kind)
    limits = Constraints(
        cond_max=3.0, type1_min=0.5, elbow_min_deg=40.0, torque_max=2.0, rail_force_max=(9.0, 4.0, 1.0)
    )
    prob = DynamicProblem(prob.manip, prob.path, prob.times, kind, 0.3, limits, 0.4, (30.0, 20.0, 10.0))
    _, _, (rho, rd, rdd) = _random_schedule(prob, rng)
    got = score(prob, rho, rd, rdd)
    manip, path = prob.manip, prob.path
    legs = inverse_kinematics(manip, path.pose, manip.full_rho(rho))
    mass, load = MassModel.from_material(manip), np.array(paper.WRENCH)  # the benchmark's case
    dyn = dynamic_efforts(
        manip, mass, path.pose, legs, path.twist, path.accel, manip.full_rho(rd), manip.full_rho(rdd), load
    )
    eff = Efforts(dyn.tau, dyn.force, dyn.tension, dyn.singular, dyn.unreachable)
    point = objective_of(manip, eff, kind, 0.3)
    np.testing.assert_allclose(got.point_value, point, rtol=1e-10)
    want = np.max(point) if kind == "peak" else np.trapezoid(point, prob.times) / prob.times[-1]
    np.testing.assert_allclose(got.value, want, rtol=1e-10)
    excess = violation(manip, legs, eff, indicators(manip, legs), limits).total
    rates = np.maximum(0.0, np.abs(rd) / 0.4 - 1.0).sum(-1) + np.maximum(0.0, np.abs(rdd) / [30.0, 20.0] - 1.0).sum(-1)
    np.testing.assert_allclose(got.point_violation, excess + rates, rtol=1e-9)
    assert np.all(excess > 0) and got.violation > 0 and got.rank > 1e290  # ranked infeasible


def _central(fn, x, h=1e-6):
    """Central differences of ``fn`` (a vector) at ``x`` along every coordinate, shape (len(fn(x)), len(x))."""
    cols = []
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = h
        cols.append((np.atleast_1d(fn(x + e)) - np.atleast_1d(fn(x - e))) / (2.0 * h))
    return np.stack(cols, -1)


@pytest.mark.parametrize(
    ("kind", "limits"),
    [
        ("revolute", None),
        ("all", Constraints(cond_max=2.5, type1_min=0.6, elbow_min_deg=50.0, torque_max=8.0, rail_force_max=30.0)),
        ("peak", Constraints(torque_max=(9.0, 8.0, 7.0))),
    ],
)
def test_gradients_are_finite_differences(kind, limits, rng):
    prob = problem((1, 3), 9, kind)
    prob = DynamicProblem(prob.manip, prob.path, prob.times, kind, 0.3, limits, rest=kind != "all")  # free ends too
    basis, z, _ = _random_schedule(prob, rng, 8)
    assert basis.size == (8 if kind == "all" else 4)
    prog = _Program(prob, basis, z)
    x = prog.x_of(rng.uniform(prob.lower + 0.01, prob.upper - 0.01, z.shape), 0.8)
    if kind != "peak":
        fd = _central(prog.objective, x)[0]
        np.testing.assert_allclose(prog.gradient(x), fd, rtol=0, atol=1e-6 * np.max(np.abs(fd)))
    else:
        assert prog.objective(x) == 0.8 and np.array_equal(prog.gradient(x), np.eye(x.size)[-1])
    if limits is None:
        assert prog.rows(x).size == 0
        return
    jac, fd = prog.rows_jacobian(x), _central(prog.rows, x)
    assert jac.shape == fd.shape and jac.shape[0] > 0
    np.testing.assert_allclose(jac, fd, rtol=0, atol=1e-6 * np.max(np.abs(fd)))


def test_rate_limits_are_linear_rows_on_the_hulls(rng):
    prob = problem((1, 3), 9)
    prob = DynamicProblem(prob.manip, prob.path, prob.times, rail_speed_max=(0.3, 1.0, 0.2), rail_accel_max=9.0)
    basis, z, _ = _random_schedule(prob, rng, 8)
    prog = _Program(prob, basis, z)
    mat, off = prog.linear
    rates, accels = basis.rate_hull @ z, basis.accel_hull @ z  # the hulls' coefficients, per rail
    want = []
    for hull, bound in ((rates, np.array([0.3, 0.2])), (accels, np.array([9.0, 9.0]))):
        for j in range(2):
            want += [1.0 - hull[:, j] / bound[j], 1.0 + hull[:, j] / bound[j]]
    np.testing.assert_allclose(mat @ prog.x_of(z) + off, np.concatenate(want), rtol=0, atol=1e-12)


def _as_is(prob, rho, knots):
    """A quasi-static schedule as it is, with inertia: SciPy's C² cubic through every sample on ``knots``, at
    rest (ρ̇ = ρ̈ = 0 at both ends)."""
    rest = [(1, np.zeros(rho.shape[1])), (2, np.zeros(rho.shape[1]))]
    spline = make_interp_spline(prob.times, rho, k=3, t=knots, bc_type=(rest, rest))
    return score(prob, rho, spline(prob.times, 1), spline(prob.times, 2))


@pytest.fixture(scope="module")
def two_rails():
    """The 2-DOKR on the timed line (21 samples), its quasi-static starts and the unconstrained result."""
    prob = problem((1, 2), POINTS)
    starts, _ = quasi_static_starts(prob, 11)
    return prob, starts, dynamic_minimize(prob, list(starts.values()), SMALL, np.random.default_rng(0))


def test_never_worse_than_its_starts_nor_the_quasi_static_schedules(two_rails):
    prob, starts, res = two_rails
    assert len(res.start_scores) == len(res.as_is_scores) == 2 and res.source == "optimised"
    assert res.score.rank <= min(s.rank for s in res.start_scores + res.as_is_scores)
    assert res.score.violation == 0.0 and res.score.value == res.score.rank
    for (name, rho), given in zip(starts.items(), res.as_is_scores, strict=True):
        knots = np.concatenate(
            [[0.0] * 4, [prob.times[1] / 2], prob.times[1:-1], [(prob.times[-2] + 0.25) / 2], [0.25] * 4]
        )
        moving = _as_is(prob, rho, knots)
        np.testing.assert_allclose(given.value, moving.value, rtol=1e-9, err_msg=name)
        assert res.score.value < 0.9 * moving.value, name
    again = score(prob, res.rho, res.rho_dot, res.rho_ddot)  # its score is its schedule's
    assert again.value == res.score.value
    spline = BSpline(res.knots, res.coefficients, res.degree)  # its coefficients are its schedule
    np.testing.assert_allclose(spline(prob.times), res.rho, rtol=0, atol=1e-14)
    np.testing.assert_allclose(spline(prob.times, 2), res.rho_ddot, rtol=0, atol=1e-9 * np.max(np.abs(res.rho_ddot)))
    assert np.all(spline(prob.times[[0, -1]], 1) == 0.0)  # at rest at both ends
    box = spline(np.linspace(0.0, prob.times[-1], 2001))
    assert np.all(box >= prob.lower - 1e-15) and np.all(box <= prob.upper + 1e-15)


def test_a_quasi_static_schedule_better_than_any_in_the_spline_space_is_returned_as_it_is():
    """The 1-DOKR meets a Type II singularity on the line: the path DP's rail dodges it in a few samples,
    which a spline of 8 coefficients cannot follow; the schedule itself is then the best known."""
    prob = problem((1,), 81)
    starts, _ = quasi_static_starts(prob, 11)
    res = dynamic_minimize(prob, [starts["path"]], SMALL, np.random.default_rng(0))
    assert res.source == "as_is" and res.start == 0
    assert res.score.value == res.as_is_scores[0].value < res.start_scores[0].value
    np.testing.assert_array_equal(res.rho, starts["path"])
    spline = BSpline(res.knots, res.coefficients, res.degree)
    np.testing.assert_allclose(spline(prob.times), res.rho, rtol=0, atol=1e-12)


def test_rate_limits_are_kept_between_the_samples_too(two_rails):
    prob, starts, free = two_rails
    speed, accel = 0.6 * np.max(np.abs(free.rho_dot)), 0.6 * np.max(np.abs(free.rho_ddot))
    limited = DynamicProblem(prob.manip, prob.path, prob.times, rail_speed_max=speed, rail_accel_max=accel)
    res = dynamic_minimize(limited, list(starts.values()), SMALL, np.random.default_rng(0))
    spline = BSpline(res.knots, res.coefficients, res.degree)
    fine = np.linspace(0.0, prob.times[-1], 4001)
    assert np.max(np.abs(spline(fine, 1))) <= speed * (1 + 1e-9)
    assert np.max(np.abs(spline(fine, 2))) <= accel * (1 + 1e-9)
    assert res.score.violation == 0.0 and res.score.value > free.score.value


def test_a_torque_limit_is_kept_where_some_schedule_keeps_it(two_rails):
    prob, starts, free = two_rails
    peak = DynamicProblem(prob.manip, prob.path, prob.times, kind="peak")
    least = dynamic_minimize(peak, list(starts.values()), SMALL, np.random.default_rng(0)).score.value
    top = float(np.max(np.abs(free.score.efforts.tau)))
    assert least < 0.95 * top  # the peak's optimum is below the revolute optimum's peak torque
    bound = 0.5 * (least + top)
    limited = DynamicProblem(prob.manip, prob.path, prob.times, limits=Constraints(torque_max=bound))
    res = dynamic_minimize(limited, list(starts.values()), SMALL, np.random.default_rng(0))
    assert res.score.violation == 0.0 and np.max(np.abs(res.score.efforts.tau)) <= bound
    assert res.score.value >= free.score.value * (1 - 1e-9)


def test_the_same_seed_gives_the_same_bytes(two_rails):
    prob, starts, res = two_rails
    ticks = []
    again = dynamic_minimize(
        prob, list(starts.values()), SMALL, np.random.default_rng(0), lambda d, t: ticks.append((d, t))
    )
    assert ticks == [(1, 3), (2, 3), (3, 3)]
    for name in ("rho", "rho_dot", "rho_ddot", "coefficients"):
        assert getattr(again, name).tobytes() == getattr(res, name).tobytes(), name
    assert (again.start, again.evaluations, again.iterations) == (res.start, res.evaluations, res.iterations)


@pytest.mark.parametrize("kind", ["revolute", "peak"])
def test_within_half_a_percent_of_a_brute_force(kind):
    """One rail whose best schedule moves (leg 2, box [0, 0.3] m), three free coefficients on a lattice."""
    prob = problem((2,), 31, kind, rail_limits=(0.0, 0.3))
    ref, _ = brute_force(prob, 7)
    starts, _ = quasi_static_starts(prob, 31)
    found = dynamic_minimize(prob, list(starts.values()), DynamicSettings(coefficients=7), np.random.default_rng(0))
    assert abs(found.score.value / ref - 1.0) <= 0.005, (found.score.value, ref)


def test_bad_settings_are_refused_at_their_field():
    for kwargs, field in (
        ({"coefficients": 5}, "coefficients"),
        ({"degree": 4}, "degree"),
        ({"restarts": 3, "screen": 2}, "restarts"),
        ({"tolerance": 0.0}, "tolerance"),
        ({"iterations": 0}, "iterations"),
    ):
        with pytest.raises(ConfigError, match=field):
            DynamicSettings(**kwargs)


def test_bad_problems_are_programming_errors():
    prob = problem((1,), 5)
    with pytest.raises(ValueError, match="no redundant rail"):
        DynamicProblem(Manipulator(), prob.path, prob.times)
    with pytest.raises(ValueError, match="times"):
        DynamicProblem(prob.manip, prob.path, prob.times[::-1])
    with pytest.raises(ValueError, match="rail_speed_max"):
        DynamicProblem(prob.manip, prob.path, prob.times, rail_speed_max=-1.0)
    with pytest.raises(ValueError, match="start"):
        dynamic_minimize(prob, [], SMALL, np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"start schedules must have shape \(5, 1\)"):
        dynamic_minimize(prob, [np.zeros((5, 2))], SMALL, np.random.default_rng(0))
