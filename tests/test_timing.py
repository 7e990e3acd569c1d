"""trajectory.timing: every profile against finite differences of its own u(t) and its closed forms; the
platform's twist and acceleration against finite differences of the poses sampled along dense times; the
rows' times of a file; every refusal."""

from __future__ import annotations

import math

import numpy as np
import pytest

from prrr.config.experiment import parse_experiment
from prrr.core.splines import evaluate, interpolant
from prrr.core.timing import Timing, corners, motion
from prrr.core.trajectory import Arc, Line, Trajectory
from prrr.errors import ConfigError

L = 0.1  # the platform's size R [m] of these tests
FIXED = {"direction": [-1.0, 0.0]}  # a load direction for paths that turn in place
LINE = Trajectory.line(step=0.001)
ARC = Trajectory((Arc((0.3, 0.2), 0.05, 0.2, 1.9, 0.0, 0.4),), step=0.002, form="arc")
TURN = Trajectory((Line((0.3, 0.2, 0.0), (0.3, 0.2, 0.8)),), step_phi=math.radians(0.5), form="waypoints")
WAYPOINTS = Trajectory(
    (
        Line((0.25, 0.15, 0.0), (0.3, 0.2, 0.1)),
        Line((0.3, 0.2, 0.1), (0.3, 0.2, 0.4)),
        Line((0.3, 0.2, 0.4), (0.35, 0.18, 0.4)),
    ),
    step=0.002,
    form="waypoints",
)
TIMINGS = [
    Timing(profile="constant", duration=1.3),
    Timing(profile="constant", speed=0.2),
    Timing(profile="minimum_jerk", duration=0.9),
    Timing(profile="minimum_jerk", speed=0.3),
    Timing(profile="trapezoidal", duration=1.1, accel=2.0),
    Timing(profile="trapezoidal", speed=0.25, accel=1.5),
]


def _pose_at(trajectory: Trajectory, u_query: np.ndarray) -> np.ndarray:
    """The pose at places u (written independently of prrr.core.timing: each segment's own parameter)."""
    out = np.empty((len(u_query), 3))
    u0 = 0.0
    for seg in trajectory.segments:
        c = math.hypot(seg.length, L * seg.turn)
        inside = (u_query >= u0 - 1e-15) & (u_query <= u0 + c + 1e-15)
        lam = np.clip((u_query[inside] - u0) / c, 0.0, 1.0)
        if isinstance(seg, Line):
            out[inside] = np.array(seg.start) + lam[:, None] * (np.array(seg.end) - np.array(seg.start))
        else:
            a = seg.start_angle + lam * (seg.end_angle - seg.start_angle)
            out[inside, 0] = seg.center[0] + seg.radius * np.cos(a)
            out[inside, 1] = seg.center[1] + seg.radius * np.sin(a)
            out[inside, 2] = seg.phi_start + lam * (seg.phi_end - seg.phi_start)
        u0 += c
    return out


def _u_of_t(timing: Timing, total: float, t: np.ndarray) -> np.ndarray:
    """Each profile's u(t) written as its closed form (the trapezoid by its phases' areas)."""
    plan = timing.plan(total)
    T = plan.duration
    if timing.profile == "constant":
        return total * t / T
    if timing.profile == "minimum_jerk":
        tau = t / T
        return total * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    a, v = timing.accel, plan.speed
    r = v / a
    return np.where(
        t < r, 0.5 * a * t**2, np.where(t > T - r, total - 0.5 * a * (T - t) ** 2, 0.5 * a * r**2 + v * (t - r))
    )


@pytest.mark.parametrize("timing", TIMINGS, ids=lambda t: f"{t.profile}-{t.duration}-{t.speed}")
def test_profile_rates_are_the_derivatives_of_its_own_u_of_t(timing):
    m = motion(LINE, timing, L)
    total = float(m.u[-1])
    np.testing.assert_allclose(_u_of_t(timing, total, m.t), m.u, rtol=0, atol=1e-12)  # t inverts u(t)
    h = 1e-6
    inside = (m.t > 2 * h) & (m.t < m.t[-1] - 2 * h)
    # away from the trapezoid's switches (where ü jumps), central differences of u(t)
    plan = timing.plan(total)
    if timing.profile == "trapezoidal":
        inside &= np.abs(m.t - plan.ramp) > 1e-4
        inside &= np.abs(m.t - (plan.duration - plan.ramp)) > 1e-4
    t = m.t[inside]
    up, down = _u_of_t(timing, total, t + h), _u_of_t(timing, total, t - h)
    np.testing.assert_allclose(m.u_dot[inside], (up - down) / (2 * h), rtol=1e-6, atol=1e-9)
    centre = _u_of_t(timing, total, t)
    np.testing.assert_allclose(m.u_ddot[inside], (up - 2 * centre + down) / h**2, rtol=1e-3, atol=1e-3)


@pytest.mark.parametrize("timing", TIMINGS, ids=lambda t: f"{t.profile}-{t.duration}-{t.speed}")
def test_profile_closed_forms(timing):
    m = motion(LINE, timing, L)
    total = LINE.length
    plan = timing.plan(total)
    if timing.duration is not None:
        assert m.t[-1] == plan.duration == timing.duration
    else:
        assert plan.speed == timing.speed
        assert np.max(m.u_dot) <= timing.speed * (1 + 1e-12)
    assert m.t[0] == 0.0 and np.all(np.diff(m.t) > 0)
    if timing.profile == "constant":
        assert plan.duration == pytest.approx(total / plan.speed, rel=1e-15)
        np.testing.assert_allclose(m.u_dot, total / plan.duration, rtol=1e-15)
        assert m.step is not None and m.step == plan.duration / (len(m.t) - 1)
        return
    assert m.u_dot[0] == m.u_dot[-1] == 0.0  # at rest at both ends
    assert m.step is None
    if timing.profile == "minimum_jerk":
        assert plan.duration == pytest.approx(1.875 * total / plan.speed, rel=1e-15)
        tau = m.t / plan.duration
        np.testing.assert_allclose(m.u_dot, total / plan.duration * 30 * tau**2 * (1 - tau) ** 2, atol=1e-12)
        return
    # the trapezoid: its area is the path (two triangles and the cruise), and the ramps meet the bound
    a, v, r = timing.accel, plan.speed, plan.ramp
    assert v * r + v * (plan.duration - 2 * r) == pytest.approx(total, rel=1e-12)
    assert r == pytest.approx(v / a, rel=1e-15)
    assert set(np.unique(m.u_ddot)) <= {a, 0.0, -a}
    assert np.max(m.u_dot) <= v * (1 + 1e-12)


@pytest.mark.parametrize("trajectory", [LINE, ARC, TURN, WAYPOINTS], ids=["line", "arc", "turn", "waypoints"])
@pytest.mark.parametrize("timing", [TIMINGS[2], TIMINGS[5], TIMINGS[0]], ids=["jerk", "trapezoid", "constant"])
def test_twist_and_accel_are_the_derivatives_of_the_sampled_poses(trajectory, timing):
    """Poses along dense times, by the profile's own u(t) and each segment's own parameter, differenced."""
    m = motion(trajectory, timing, L)
    total = float(m.u[-1])
    plan = timing.plan(total)
    h = 1e-5
    bounds = np.concatenate([[0.0], np.cumsum([math.hypot(s.length, L * s.turn) for s in trajectory.segments])])
    keep = (m.t > 2 * h) & (m.t < m.t[-1] - 2 * h)
    for b in bounds[1:-1]:  # a corner's derivatives are the leaving segment's: difference on one side only
        keep &= np.abs(m.u - b) > 1e-9
    if timing.profile == "trapezoidal":
        keep &= (np.abs(m.t - plan.ramp) > 1e-3) & (np.abs(m.t - plan.duration + plan.ramp) > 1e-3)
    t = m.t[keep]
    poses = [_pose_at(trajectory, _u_of_t(timing, total, t + k * h)) for k in (-1, 0, 1)]
    twist = (poses[2] - poses[0]) / (2 * h)
    accel = (poses[2] - 2 * poses[1] + poses[0]) / h**2
    np.testing.assert_allclose(poses[1], trajectory.samples.poses[keep], atol=1e-12)
    np.testing.assert_allclose(m.twist[keep], twist, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(m.accel[keep], accel, rtol=1e-3, atol=2e-3)
    if trajectory is TURN:
        assert np.all(m.twist[:, :2] == 0) and np.any(m.twist[:, 2] != 0)  # a turn in place is timed


def test_corners_and_the_leaving_segments_derivative():
    u = WAYPOINTS.places(L)
    found = corners(WAYPOINTS, L)
    starts = np.cumsum(WAYPOINTS.parts())[:-1]
    np.testing.assert_array_equal(found, u[starts])
    assert corners(LINE, L).size == 0 and corners(ARC, L).size == 0
    m = motion(WAYPOINTS, Timing(profile="constant", duration=1.0), L)
    k = starts[0]
    second = WAYPOINTS.segments[1]
    expected = (np.array(second.end) - np.array(second.start)) / math.hypot(second.length, L * second.turn)
    np.testing.assert_allclose(m.twist[k] / m.u_dot[k], expected, rtol=1e-14)
    # a chain of segments in one direction has no corner
    straight = Trajectory((Line((0.25, 0.2, 0), (0.3, 0.2, 0)), Line((0.3, 0.2, 0), (0.32, 0.2, 0))), form="waypoints")
    assert corners(straight, L).size == 0


def test_rows_times_interpolate_u_at_rest_and_pass_every_row_at_its_time():
    times = (0.0, 0.8, 1.1, 2.0)
    m = motion(WAYPOINTS, Timing(times=times), L)
    starts = np.concatenate([[0], np.cumsum(WAYPOINTS.parts())])
    np.testing.assert_array_equal(m.t[starts], times)
    assert m.u_dot[0] == pytest.approx(0, abs=1e-12) and m.u_dot[-1] == pytest.approx(0, abs=1e-12)
    assert np.all(np.diff(m.t) > 0) and np.all(m.u_dot >= -1e-12)
    # t inverts the C² cubic at rest through the rows; u̇, ü are the differences of that u(t)
    knots, coef = interpolant(np.array(times), m.u[starts][:, None], rest=True)
    np.testing.assert_allclose(evaluate(knots, 3, coef, m.t)[:, 0], m.u, rtol=0, atol=1e-13)
    h = 1e-6
    t = m.t[1:-1]
    up, mid, down = (evaluate(knots, 3, coef, t + k * h)[:, 0] for k in (1, 0, -1))
    np.testing.assert_allclose(m.u_dot[1:-1], (up - down) / (2 * h), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(m.u_ddot[1:-1], (up - 2 * mid + down) / h**2, rtol=1e-3, atol=1e-3)


def _exp(trajectory, **extra):
    doc = {"name": "x", "trajectory": trajectory, "load": {"direction": [-1.0, 0.0]}, **extra}
    return parse_experiment(doc, source="e.yaml")


def test_the_file_carries_timing_and_a_file_t_column(tmp_path):
    exp = _exp({"timing": {"duration": 2.3, "profile": "constant"}})
    assert exp.timing == Timing(profile="constant", duration=2.3)
    assert _exp({}).timing is None and _exp({}).motion() is None
    m = exp.motion()
    assert m is not None and m.step == 2.3 / 230 and m.t[-1] == 2.3
    csv = tmp_path / "p.csv"
    csv.write_text("x,y,phi_deg,t\n0.25,0.15,0,0\n0.3,0.2,5,1.0\n0.3,0.2,20,1.4\n0.35,0.18,20,2.5\n")
    exp = parse_experiment(
        {"name": "x", "trajectory": {"file": "p.csv"}, "load": FIXED}, source="e.yaml", base_dir=tmp_path
    )
    assert exp.timing == Timing(times=(0.0, 1.0, 1.4, 2.5))
    m = exp.motion()
    assert m is not None and m.t[0] == 0.0 and m.t[-1] == 2.5
    way = _exp({"waypoints": [[0.25, 0.15, 0], [0.3, 0.2, 5], [0.3, 0.2, 20]], "timing": {"times": [0, 1, 2]}})
    assert way.timing == Timing(times=(0.0, 1.0, 2.0))


@pytest.mark.parametrize(
    ("trajectory", "extra", "where", "reason"),
    [
        ({"timing": {"duration": 0}}, {}, "trajectory.timing.duration", "expected a number > 0.0"),
        ({"timing": {"speed": -1.0}}, {}, "trajectory.timing.speed", "expected a number > 0.0"),
        ({"timing": {"duration": 1, "profile": "minimum-jerk"}}, {}, "trajectory.timing.profile", "'minimum_jerk'?"),
        ({"timing": {"duration": 1, "speed": 0.1}}, {}, "trajectory.timing.speed", "duration or speed, not both"),
        ({"timing": {"profile": "constant"}}, {}, "trajectory.timing", "expected a duration [s] or a speed"),
        ({"timing": {"duration": 1, "profile": "trapezoidal"}}, {}, "trajectory.timing.accel", "needs accel"),
        (
            {"timing": {"duration": 1, "profile": "trapezoidal", "accel": 0.5}},
            {},
            "trajectory.timing.accel",
            "takes at least 1.35647 s, more than the duration 1 s: expected accel >= 0.92 m/s²",
        ),
        (
            {"timing": {"speed": 1, "profile": "trapezoidal", "accel": 2}},
            {},
            "trajectory.timing.accel",
            "reaches at most 0.678233 m/s over the path's 0.23 m, not the speed 1 m/s: expected accel >= 4.34783",
        ),
        ({"timing": {"duration": 1, "accel": 2}}, {}, "trajectory.timing.accel", "trapezoidal profile only"),
        ({"timing": {"duration": 1, "jerk": 2}}, {}, "trajectory.timing.jerk", "unknown key"),
        ({"timing": {"times": [0, 1, 2]}}, {}, "trajectory.timing.times", "go with the waypoints form"),
        (
            {"waypoints": [[0.25, 0.15, 0], [0.3, 0.2, 5], [0.3, 0.2, 20]], "timing": {"times": [0, 1]}},
            {},
            "trajectory.timing.times",
            "one time per waypoint (3), got 2",
        ),
        (
            {"waypoints": [[0.25, 0.15, 0], [0.3, 0.2, 5], [0.3, 0.2, 20]], "timing": {"times": [0, 1, 1]}},
            {},
            "trajectory.timing.times[2]",
            "times must increase",
        ),
        (
            {
                "waypoints": [[0.25, 0.15, 0], [0.3, 0.2, 5], [0.3, 0.2, 20]],
                "timing": {"times": [0, 1, 2], "duration": 2},
            },
            {},
            "trajectory.timing.duration",
            "give no duration",
        ),
        (
            {
                "waypoints": [[0.25, 0.15, 0], [0.3, 0.2, 0], [0.31, 0.2, 0], [0.4, 0.2, 0]],
                "timing": {"times": [0, 0.1, 5, 5.1]},
            },
            {},
            "trajectory.timing.times[2]",
            "run backwards",
        ),
        ({}, {"mujoco": {"dynamics": True}}, "mujoco.dynamics", "give trajectory.timing"),
        (
            {"step": 0.2, "timing": {"duration": 1}},
            {"mujoco": {"dynamics": True}},
            "mujoco.dynamics",
            "at least 4 trajectory points",
        ),
        (
            {},
            {"mujoco": {"dynamics_settings": {"traversal_time": 2.3}}},
            "mujoco.dynamics_settings.traversal_time",
            "replaced by trajectory.timing",
        ),
    ],
)
def test_refusals_name_the_key_path(trajectory, extra, where, reason):
    with pytest.raises(ConfigError) as info:
        _exp(trajectory, **extra)
    assert str(info.value).startswith(f"e.yaml: {where}: "), str(info.value)
    assert reason in str(info.value), str(info.value)


@pytest.mark.parametrize(
    ("rows", "reason"),
    [
        ("0,0\n0.3,0.2,5,1\n0.3,0.2,20,1\n0.35,0.18,20,2\n", "p.csv line 4: column t: expected a time after"),
        ("0,0\n0.3,0.2,5,2\n0.3,0.2,20,1\n0.35,0.18,20,3\n", "p.csv line 4: column t: expected a time after"),
        ("0,0\n0.35,0.18,20,2\n", "p.csv: column t: expected at least 3 timed rows"),
        ("0,0\n0.3,0.2,0,0.1\n0.31,0.2,0,5\n0.4,0.2,0,5.1\n", "p.csv line 4: column t: the times of rows 2 and 3"),
    ],
)
def test_a_files_t_column_is_refused_where_it_cannot_time_the_path(tmp_path, rows, reason):
    (tmp_path / "p.csv").write_text("x,y,phi_deg,t\n0.25,0.2," + rows)
    with pytest.raises(ConfigError) as info:
        parse_experiment(
            {"name": "x", "trajectory": {"file": "p.csv"}, "load": FIXED}, source="e.yaml", base_dir=tmp_path
        )
    assert reason in str(info.value), str(info.value)
    (tmp_path / "q.csv").write_text("x,y,phi_deg,t\n0.25,0.2,0,0\n0.3,0.2,5,1\n0.3,0.2,20,2\n")
    with pytest.raises(ConfigError, match=r"trajectory\.timing: the file's t column times the trajectory already"):
        parse_experiment(
            {"name": "x", "trajectory": {"file": "q.csv", "timing": {"duration": 1}}, "load": FIXED},
            source="e.yaml",
            base_dir=tmp_path,
        )


def test_timing_checks_itself():
    with pytest.raises(ConfigError, match=r"^profile: expected one of"):
        Timing(profile="linear", duration=1.0)
    with pytest.raises(ConfigError, match=r"^times: expected at least 3"):
        Timing(times=(0.0, 1.0))
    with pytest.raises(ConfigError, match=r"^profile: the times of the rows set the motion"):
        Timing(times=(0.0, 1.0, 2.0), profile="constant")
    with pytest.raises(ValueError, match="one time per segment end"):
        motion(LINE, Timing(times=(0.0, 1.0, 2.0)), L)
    with pytest.raises(ValueError, match="U > 0"):
        Timing(duration=1.0).plan(0.0)
