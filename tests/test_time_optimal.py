"""The time-optimal traversal (prrr.optim.time_optimal), judged independently of its own constraint rows.

- Every limit holds: the efforts with inertia recomputed at every gridpoint from (s, ṡ, s̈) through
  prrr.core.dynamics.dynamic_efforts (not path_efforts), with the acceleration of either interval the point
  bounds; the rails' speeds and accelerations and the platform's speed from their own chain rule.
- It is the fastest: the same profile 3 % faster in time (ṡ·1.03, s̈·1.03²) breaks a limit, and no
  trapezoidal traversal (a constant speed with ramps; the constant speed itself is its limit of steep ramps,
  searched too) that keeps the limits is faster (brute force over their speeds and accelerations).
- A single free rail with only a speed limit: the time is |Δρ|/v_max to 1e-6.
- The paper's line with a torque limit the 3-RRR cannot hold near its singularity at x = 0.405 m: no
  traversal, naming torque_max and a stretch containing 0.405; the 2-DOKR on the path DP's schedule passes.
- MuJoCo's inverse dynamics at the profile's exact states keeps every limit within 0.5 %.
"""

from __future__ import annotations

import numpy as np
import pytest

from prrr.core import paper
from prrr.core.dynamics import dynamic_efforts
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription, MassModel, Material
from prrr.core.kinematics import inverse_kinematics
from prrr.core.objective import fast_rail_objective
from prrr.core.statics import efforts
from prrr.errors import ConfigError
from prrr.optim.path import PathSettings, path_minimize
from prrr.optim.time_optimal import TimeLimits, TimeOptimal, rail_path, time_optimal

WRENCH = np.array(paper.WRENCH)
DIRECTION = np.array([*paper.LINE_DIRECTION, 0.0])


class Case:
    """A path along the paper's line: s the place [m], poses, derivatives, rails and the mass model."""

    def __init__(self, legs: tuple[int, ...], s: np.ndarray, rho: np.ndarray) -> None:
        self.manip = Manipulator(redundant_legs=legs)
        self.mass = MassModel.from_material(self.manip)
        self.s = s
        n = s.size
        self.poses = np.array(paper.HOME_POSE) + s[:, None] * DIRECTION
        self.dposes, self.ddposes = np.tile(DIRECTION, (n, 1)), np.zeros((n, 3))
        self.rho, self.drho, self.ddrho = rail_path(self.manip, s, rho)
        self.legs = inverse_kinematics(self.manip, self.poses, self.rho)

    def solve(self, limits: TimeLimits) -> TimeOptimal:
        return time_optimal(
            self.manip, self.mass, self.poses, self.dposes, self.ddposes, self.rho, self.drho, self.ddrho,
            WRENCH, limits, self.s,
        )  # fmt: skip

    def static_peaks(self) -> tuple[float, float]:
        e = efforts(self.manip, self.legs, WRENCH)
        return float(np.max(np.abs(e.tau))), float(np.max(np.abs(e.force)))

    def worst(self, limits: TimeLimits, s_dot: np.ndarray, s_ddot: np.ndarray) -> float:
        """max over gridpoints and limits of |value| / limit, for ṡ (N,) and s̈ (N,) at the gridpoints,
        recomputed from the platform's and rails' chain rule and dynamic_efforts."""
        sd, sdd = s_dot[:, None], s_ddot[:, None]
        twist, accel = self.dposes * sd, self.dposes * sdd + self.ddposes * sd**2
        rd, rdd = self.drho * sd, self.drho * sdd + self.ddrho * sd**2
        e = dynamic_efforts(self.manip, self.mass, self.poses, self.legs, twist, accel, rd, rdd, WRENCH)
        k = self.manip.redundant_index
        ratios = [
            np.abs(e.tau) / np.asarray(limits.torque_max),
            np.abs(e.force[:, k]) / np.take(limits.rail_force_max, k),
        ]
        if limits.rail_speed_max is not None:
            ratios.append(np.abs(rd[:, k]) / np.take(limits.rail_speed_max, k))
        if limits.rail_accel_max is not None:
            ratios.append(np.abs(rdd[:, k]) / np.take(limits.rail_accel_max, k))
        if limits.speed_max is not None:
            ratios.append(s_dot[:, None] / limits.speed_max)
        return float(max(np.max(r) for r in ratios))

    def worst_of(self, limits: TimeLimits, s_dot: np.ndarray, s_ddot: np.ndarray) -> float:
        """:meth:`worst` with the s̈ (N − 1,) of each interval, at every gridpoint with both its intervals'."""
        right, left = np.append(s_ddot, s_ddot[-1]), np.insert(s_ddot, 0, s_ddot[0])
        return max(self.worst(limits, s_dot, right), self.worst(limits, s_dot, left))


def regular_case(n: int = 121) -> Case:
    """The 1-DOKR on the line's regular first 0.12 m, its rail swinging 0.075 ± 0.02 m."""
    s = np.linspace(0.0, 0.12, n)
    rho = np.zeros((n, 3))
    rho[:, 0] = 0.075 + 0.02 * np.sin(2 * np.pi * s / 0.12)
    return Case((1,), s, rho)


def limit_sets(case: Case) -> dict[str, TimeLimits]:
    tau, force = case.static_peaks()
    efforts_only = TimeLimits(torque_max=1.5 * tau, rail_force_max=1.5 * force)
    every = TimeLimits(
        torque_max=(1.5 * tau, 1.3 * tau, 1.6 * tau),
        rail_force_max=1.5 * force,
        rail_speed_max=0.3,
        rail_accel_max=20.0,
        speed_max=1.0,
    )
    return {
        "efforts": efforts_only,
        "every": every,
        "speed": TimeLimits(torque_max=1.5 * tau, rail_force_max=1.5 * force, speed_max=0.5),
    }


@pytest.fixture(scope="module")
def regular() -> Case:
    return regular_case()


@pytest.mark.parametrize("which", ["efforts", "every", "speed"])
def test_the_profile_keeps_every_limit_and_is_at_rest_at_both_ends(regular, which):
    limits = limit_sets(regular)[which]
    r = regular.solve(limits)
    assert r.no_traversal is None and r.min_time is not None and r.min_time > 0
    assert r.s_dot[0] == 0.0 and r.s_dot[-1] == 0.0
    assert regular.worst_of(limits, r.s_dot, r.s_ddot) <= 1.0 + 1e-6
    # The profile lies under its maximum-velocity curve, and its times are those of a constant s̈ per interval.
    assert np.all(r.s_dot <= r.s_dot_max * (1 + 1e-9))
    np.testing.assert_allclose(np.diff(r.s_dot**2), 2 * np.diff(r.s) * r.s_ddot, rtol=1e-9, atol=1e-12)
    ds, v = np.diff(r.s), 0.5 * (r.s_dot[1:] + r.s_dot[:-1])
    np.testing.assert_allclose(r.t, np.concatenate([[0.0], np.cumsum(ds / v)]), rtol=1e-12)
    assert r.min_time == r.t[-1]
    # Some limit binds almost everywhere: the fastest profile rides its limits.
    assert np.mean(r.binding != "") > 0.8
    if which == "every":
        assert {"rail_speed_max", "rail_accel_max"} <= set(r.binding)
    if which == "speed":
        assert "speed_max" in set(r.binding) and np.max(r.s_dot) == pytest.approx(0.5, rel=1e-9)


@pytest.mark.parametrize("which", ["efforts", "every", "speed"])
def test_three_percent_faster_breaks_a_limit(regular, which):
    limits = limit_sets(regular)[which]
    r = regular.solve(limits)
    assert regular.worst_of(limits, r.s_dot * 1.03, r.s_ddot * 1.03**2) > 1.0 + 1e-3


def trapezoid(s: np.ndarray, accel: float, speed: float) -> tuple[np.ndarray, np.ndarray, float]:
    """ṡ and s̈ at the gridpoints and the time of the trapezoid (ramps at ``accel``, cruise at ``speed``)."""
    total = s[-1]
    up, down = 2 * accel * s, 2 * accel * (total - s)
    x = np.minimum(np.minimum(up, down), speed**2)
    sdd = np.where(up < np.minimum(down, speed**2), accel, np.where(down < np.minimum(up, speed**2), -accel, 0.0))
    top = min(speed, np.sqrt(accel * total))
    time = 2 * top / accel + (total - top**2 / accel) / top
    return np.sqrt(x), sdd, time


@pytest.mark.parametrize("which", ["efforts", "every"])
def test_no_trapezoid_or_constant_speed_traversal_is_faster(regular, which):
    limits = limit_sets(regular)[which]
    r = regular.solve(limits)
    best = np.inf
    for accel in np.geomspace(0.05, 1e4, 60):  # the steepest ramps: a constant speed
        for speed in np.geomspace(0.01, 10.0, 80):
            sd, sdd, t = trapezoid(regular.s, accel, speed)
            if t < best and regular.worst(limits, sd, sdd) <= 1.0:
                best = t
    assert np.isfinite(best)
    # Measured: the best trapezoid takes 1.32× (efforts) and 1.44× (every limit) the time-optimal profile's time.
    assert r.min_time < best


def test_a_single_free_rail_with_only_a_speed_limit_takes_its_travel_over_the_speed():
    """The platform held at a pose, rail 1 from 0.05 to 0.10 m: s = ρ_1 − 0.05. Efforts' limits far away, the
    grid's end intervals tiny (1e-9 m), so that reaching and leaving the speed costs nothing measurable."""
    inner = np.linspace(0.0, 0.05, 101)
    s = np.concatenate([[0.0, 1e-9], inner[1:-1], [0.05 - 1e-9, 0.05]])
    case = Case((1,), s, np.zeros((s.size, 3)))
    case.poses = np.tile(np.array([0.3, 0.15, 0.0]), (s.size, 1))
    case.dposes = np.zeros((s.size, 3))
    case.rho[:, 0], case.drho[:, 0], case.ddrho[:, 0] = 0.05 + s, 1.0, 0.0
    case.legs = inverse_kinematics(case.manip, case.poses, case.rho)
    assert np.all(case.legs.ok)
    v = 0.2
    r = case.solve(TimeLimits(torque_max=1e12, rail_force_max=1e12, rail_speed_max=v))
    assert r.min_time == pytest.approx(0.05 / v, rel=1e-6)
    assert set(r.binding[1:-1]) == {"rail_speed_max"}


@pytest.fixture(scope="module")
def paper_line() -> dict[str, Case]:
    n = round((paper.LINE_END[0] - paper.LINE_START[0]) / paper.LINE_STEP) + 1
    s = np.linspace(0.0, paper.LINE_END[0] - paper.LINE_START[0], n)
    cases = {"3-RRR": Case((), s, np.zeros((n, 3)))}
    manip = Manipulator(redundant_legs=(1, 2))
    f = fast_rail_objective(manip, cases["3-RRR"].poses, WRENCH, "revolute", 0.2)
    lo, hi = np.full(2, paper.RAIL_LIMITS[0]), np.full(2, paper.RAIL_LIMITS[1])
    rho = np.zeros((n, 3))
    rho[:, :2] = path_minimize(f, lo, hi, n, PathSettings(0.001, 21), np.random.default_rng(0)).rho
    cases["2-DOKR"] = Case((1, 2), s, rho)
    return cases


TORQUE_MAX = 20.0  # [N·m]: the 3-RRR's static torque exceeds it near x = 0.405 m, the 2-DOKR's path never
PAPER_LIMITS = TimeLimits(torque_max=TORQUE_MAX, rail_force_max=100.0, rail_speed_max=0.5, rail_accel_max=10.0)


def test_the_3rrr_has_no_traversal_near_its_singularity_and_the_2dokr_passes(paper_line):
    rrr = paper_line["3-RRR"]
    r = rrr.solve(PAPER_LIMITS)
    assert r.min_time is None and r.no_traversal is not None
    x0 = paper.LINE_START[0]
    assert r.no_traversal.limit == "torque_max"
    assert x0 + r.no_traversal.from_s <= 0.405 <= x0 + r.no_traversal.to_s
    # The stretch is where the static torque alone breaks the limit (statics, not the engine's rows).
    static = np.max(np.abs(efforts(rrr.manip, rrr.legs, WRENCH).tau), axis=1)
    inside = (rrr.s >= r.no_traversal.from_s) & (rrr.s <= r.no_traversal.to_s)
    assert not np.any(static[inside] <= TORQUE_MAX)
    assert static[np.argmax(inside) - 1] <= TORQUE_MAX
    dokr = paper_line["2-DOKR"]
    assert dokr.static_peaks()[0] < TORQUE_MAX
    p = dokr.solve(PAPER_LIMITS)
    assert p.no_traversal is None and p.min_time is not None and 0 < p.min_time < 10.0
    assert dokr.worst_of(PAPER_LIMITS, p.s_dot, p.s_ddot) <= 1.0 + 1e-6
    assert dokr.worst_of(PAPER_LIMITS, p.s_dot * 1.03, p.s_ddot * 1.03**2) > 1.0 + 1e-3


def test_mujoco_inverse_dynamics_at_the_profile_keeps_every_limit(paper_line):
    from prrr.sim.model import build_model
    from prrr.sim.timed import exact_states, inverse_dynamics_at

    case = paper_line["2-DOKR"]
    r = case.solve(PAPER_LIMITS)
    for sdd in (np.append(r.s_ddot, r.s_ddot[-1]), np.insert(r.s_ddot, 0, r.s_ddot[0])):
        sd = r.s_dot[:, None]
        twist, accel = case.dposes * sd, case.dposes * sdd[:, None] + case.ddposes * sd**2
        rd, rdd = case.drho * sd, case.drho * sdd[:, None] + case.ddrho * sd**2
        model = build_model(case.manip, case.rho[0], case.poses[0], MassDescription(Material()))
        states = exact_states(case.manip, case.poses, twist, accel, case.rho, rd, rdd)
        mj = inverse_dynamics_at(model, case.manip, states, WRENCH)
        k = case.manip.redundant_index
        ratio = max(np.max(np.abs(mj.tau)) / TORQUE_MAX, np.max(np.abs(mj.force[:, k])) / 100.0)
        assert ratio <= 1.005
        assert ratio >= 0.99  # an effort's limit binds: MuJoCo sees it reached


def test_the_required_limits_and_bad_values_are_refused_by_key():
    with pytest.raises(ConfigError, match="torque_max"):
        TimeLimits(rail_force_max=1.0)
    assert TimeLimits(torque_max=1.0).rail_force_max is None  # a 3-RRR has no rail to limit
    for key, bad in (("torque_max", -1.0), ("rail_force_max", float("nan")), ("rail_speed_max", 0.0)):
        kw = {"torque_max": 1.0, "rail_force_max": 1.0, key: bad}
        with pytest.raises(ConfigError, match=key):
            TimeLimits(**kw)
    with pytest.raises(ConfigError, match="speed_max"):
        TimeLimits(torque_max=1.0, rail_force_max=1.0, speed_max=0.0)
    assert TimeLimits(torque_max=2.0, rail_force_max=(1.0, 2.0, 3.0)).torque_max == (2.0, 2.0, 2.0)
