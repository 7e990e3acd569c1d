"""MuJoCo as the judge of the moving machine (prrr.sim.timed, prrr.sim.checks.timed_check).

- The exact states are the derivatives of the inverse kinematics: central differences of IK along a
  dense smooth motion give the same qvel and qacc.
- MuJoCo's inverse dynamics at the exact states is the analytic model (prrr.core.dynamics.dynamic_efforts)
  within TIMED_TOL, on random general machines with random masses (every redundancy set) and on the
  paper's machine along its line; a mass model that leaves out the distal links' inertia is refused.
- The forward replay in time of the paper's line (its regular stretch, x ≤ 0.38 m, where the 3-RRR is far
  from its Type II singularity at 0.405 m) in 0.25 s with a minimum-jerk profile follows it within 1 mm
  with a small feedback share; with no feed-forward the share is ~1 and the platform leaves the line.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from conftest import ALL_REDUNDANCY
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from random_machines import random_machine, random_mass, random_motion
from test_dynamics_mujoco import mujoco_model

from prrr.core import paper
from prrr.core.dynamics import ActuatorEfforts, dynamic_efforts
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription, MassModel, Material
from prrr.core.kinematics import inverse_kinematics
from prrr.errors import ConfigError
from prrr.sim.checks import timed_check
from prrr.sim.model import build_model
from prrr.sim.settings import FEEDBACK_SHARE_TOL, TIMED_TOL, TRACK_TOL, TimedReplaySettings
from prrr.sim.timed import effort_vector, exact_states, inverse_dynamics_at, timed_replay

WRENCH = np.array(paper.WRENCH)


def relative_disagreement(manip: Manipulator, ours, theirs) -> np.ndarray:
    """Per state max |e − e_mj| / max |e| over torques and R × rail forces (written here)."""
    a = np.concatenate([ours.tau, manip.platform_radius * ours.force], axis=-1)
    b = np.concatenate([theirs.tau, manip.platform_radius * theirs.force], axis=-1)
    return np.max(np.abs(a - b), axis=-1) / np.max(np.abs(a), axis=-1)


def swing(t: np.ndarray, manip: Manipulator):
    """A smooth motion about a regular pose of the paper's machine: pose, twist, accel, ρ, ρ̇, ρ̈ at times t."""
    t = np.asarray(t)[..., None]
    p0, a, w = np.array([0.3, 0.15, 0.05]), np.array([0.02, 0.015, 0.1]), np.array([20.0, 25.0, 30.0])
    r0 = np.where(manip.redundant_mask, [0.07, 0.06, 0.08], 0.0)
    b, v = np.where(manip.redundant_mask, [0.01, 0.008, 0.012], 0.0), np.array([15.0, 18.0, 21.0])
    s, c = np.sin(w * t), np.cos(w * t)
    sr, cr = np.sin(v * t), np.cos(v * t)
    return p0 + a * s, a * w * c, -a * w * w * s, r0 + b * sr, b * v * cr, -b * v * v * sr


@pytest.mark.parametrize("legs", ALL_REDUNDANCY)
def test_exact_states_are_the_derivatives_of_the_inverse_kinematics(legs):
    manip = Manipulator(redundant_legs=legs)
    h = 1e-4
    t = np.arange(1001) * h
    states = exact_states(manip, *swing(t, manip)[:3], *swing(t, manip)[3:])
    q = states.qpos
    assert np.max(np.abs(np.diff(q, axis=0))) < 0.01  # unwrapped: continuous along the samples
    fd_vel = (q[2:] - q[:-2]) / (2 * h)
    fd_acc = (q[2:] - 2 * q[1:-1] + q[:-2]) / h**2
    for exact, fd in ((states.qvel[1:-1], fd_vel), (states.qacc[1:-1], fd_acc)):
        scale = np.max(np.abs(exact), axis=0)
        assert np.all(np.max(np.abs(exact - fd), axis=0) <= 1e-5 * scale + 1e-12)


@settings(max_examples=24, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), redundant=st.sampled_from(ALL_REDUNDANCY))
def test_inverse_dynamics_at_exact_states_is_the_analytic_model(seed, redundant):
    rng = np.random.default_rng(seed)
    machine = random_machine(rng, redundant, states=4)
    assume(machine is not None)
    manip, mass = machine.manip, random_mass(rng)
    motion = random_motion(rng, manip, 4)
    model = mujoco_model(manip, mass, machine.rho[0], machine.pose[0], rng)
    states = exact_states(manip, machine.pose, motion.twist, motion.accel, machine.rho, motion.rho_dot, motion.rho_ddot)
    mj = inverse_dynamics_at(model, manip, states, motion.wrench)
    an = dynamic_efforts(manip, mass, machine.pose, machine.legs, *motion[:4], motion.wrench)
    assert np.all(relative_disagreement(manip, an, mj) <= TIMED_TOL)


def line(manip: Manipulator, duration: float, n: int, x_end: float = 0.38, rails=(0.05, 0.075)):
    """The paper's line from its start to x_end in ``duration`` with the minimum-jerk profile
    u(t) = L(10τ³ − 15τ⁴ + 6τ⁵), the redundant rails moving from rails[0] to rails[1] in proportion to u:
    times, poses, twist, accel, ρ, ρ̇, ρ̈ at n equally spaced times."""
    t = np.linspace(0.0, duration, n)
    tau = t / duration
    length = x_end - paper.LINE_START[0]
    u = length * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    ud = length * (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
    udd = length * (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
    d = np.array([*paper.LINE_DIRECTION, 0.0])
    mask, k = manip.redundant_mask, (rails[1] - rails[0]) / length
    rho = np.where(mask, rails[0] + k * u[:, None], 0.0)
    rd, rdd = np.where(mask, k * ud[:, None], 0.0), np.where(mask, k * udd[:, None], 0.0)
    return t, np.array(paper.HOME_POSE) + u[:, None] * d, ud[:, None] * d, udd[:, None] * d, rho, rd, rdd


def paper_case(legs, n: int = 26, duration: float = 0.25, s: TimedReplaySettings = TimedReplaySettings()):
    """The paper's machine along :func:`line`: model, times, exact states, analytic efforts, mass model."""
    manip = Manipulator(redundant_legs=legs)
    t, poses, twist, accel, rho, rd, rdd = line(manip, duration, n)
    material = Material()
    mass = MassModel.from_material(manip, material)
    inertia = MassDescription(material)
    model = build_model(manip, rho[0], poses[0], inertia, kp=s.kp, kv=s.kv, kp_rail=s.kp_rail, kv_rail=s.kv_rail)
    states = exact_states(manip, poses, twist, accel, rho, rd, rdd)
    legs_sol = inverse_kinematics(manip, poses, rho)
    an = dynamic_efforts(manip, mass, poses, legs_sol, twist, accel, rd, rdd, WRENCH)
    return manip, model, t, states, an, (poses, legs_sol, twist, accel, rd, rdd)


@pytest.mark.parametrize("legs", ALL_REDUNDANCY)
def test_inverse_dynamics_along_the_paper_line_is_the_analytic_model(legs):
    manip, model, _, states, an, (poses, legs_sol, *_) = paper_case(legs)
    mj = inverse_dynamics_at(model, manip, states, WRENCH)
    assert np.all(relative_disagreement(manip, an, mj) <= TIMED_TOL)
    # The motion's inertia matters here: the static efforts disagree by far more than the tolerance.
    zero = np.zeros(3)
    static = dynamic_efforts(manip, MassModel.from_material(manip), poses, legs_sol, zero, zero, zero, zero, WRENCH)
    assert np.max(relative_disagreement(manip, static, mj)) > 1e3 * TIMED_TOL


@pytest.mark.parametrize("legs", [(), (1,)])
def test_the_forward_replay_follows_the_line_with_little_feedback(legs):
    manip, model, t, states, an, _ = paper_case(legs)
    check = timed_check(model, manip, t, states, an, WRENCH)
    assert check.problems() == []
    assert check.within_tolerance and check.points_compared == t.size
    rr = check.replay
    assert rr.stable and rr.warnings == []
    assert np.all(rr.tracking_error <= TRACK_TOL)
    assert check.max_tracking_error <= 1e-4  # measured 1e-5 m: ten times under the bound, a hundred under 1 mm
    assert check.rms_feedback_share <= 0.01  # measured 0.3 %
    # The applied efforts are the feed-forward plus the recorded feedback, and the share is theirs.
    np.testing.assert_allclose(rr.tau, an.tau + rr.feedback_tau, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rr.force, an.force + rr.feedback_force, rtol=0, atol=1e-9)
    share = np.linalg.norm(effort_vector(manip, rr.feedback_tau, rr.feedback_force), axis=1) / np.linalg.norm(
        effort_vector(manip, rr.tau, rr.force), axis=1
    )
    np.testing.assert_allclose(rr.feedback_share, share, rtol=1e-12)
    np.testing.assert_allclose(rr.pose, states.qpos[:, -3:], atol=1e-4)


@pytest.mark.parametrize("legs", [(), (1,)])
def test_without_feed_forward_the_feedback_does_everything_and_the_line_is_lost(legs):
    manip, model, t, states, an, _ = paper_case(legs)
    zero = ActuatorEfforts(np.zeros_like(an.tau), np.zeros_like(an.force))
    rr = timed_replay(model, manip, t, states, zero, WRENCH)
    assert rr.rms_feedback_share > 0.9
    assert np.nanmax(rr.tracking_error) > TRACK_TOL
    # Through the check: MuJoCo's inverse dynamics is the analytic model, but the replay is refused.
    check = timed_check(model, manip, t, states, zero, WRENCH)
    problems = check.problems()
    assert any("left the trajectory" in p for p in problems)
    assert any("feedback" in p for p in problems)
    assert check.rms_feedback_share > FEEDBACK_SHARE_TOL


def test_a_wrong_mass_model_is_refused_by_the_check():
    manip, model, t, states, _, (poses, legs_sol, twist, accel, rd, rdd) = paper_case(())
    mass = MassModel.from_material(manip)
    wrong = dataclasses.replace(mass, distal_inertia=np.full(3, 1e-12))
    an = dynamic_efforts(manip, wrong, poses, legs_sol, twist, accel, rd, rdd, WRENCH)
    check = timed_check(model, manip, t, states, an, WRENCH)
    assert not check.within_tolerance and check.max_rel_error > 1e3 * TIMED_TOL
    assert any(p.startswith("MuJoCo inverse dynamics disagrees") for p in check.problems())


def test_bad_settings_and_mismatched_models_are_refused():
    with pytest.raises(ConfigError, match="kp"):
        TimedReplaySettings(kp=-1.0)
    with pytest.raises(ConfigError, match="feedback_tol"):
        TimedReplaySettings(feedback_tol=0.0)
    manip, _, t, states, an, _ = paper_case((), n=4)
    stiff = build_model(manip, np.zeros(3), states.qpos[0, -3:])  # the quasi-static replay's gains
    with pytest.raises(ValueError, match="gains"):
        timed_replay(stiff, manip, t, states, an, WRENCH)
    s = TimedReplaySettings()
    model = build_model(manip, np.zeros(3), states.qpos[0, -3:], MassDescription(), 1e-4, kp=s.kp, kv=s.kv)
    with pytest.raises(ValueError, match="timestep"):
        timed_replay(model, manip, t, states, an, WRENCH)
    with pytest.raises(ValueError, match="times"):
        timed_replay(model, manip, t[::-1], states, an, WRENCH, dataclasses.replace(s, timestep=1e-4))


def test_samples_at_unequal_times_are_reached_at_their_times():
    """Times that are not multiples of the step: each interval is cut into equal steps, the run still tracks."""
    manip, model, t, states, an, _ = paper_case((1,), n=26)
    keep = np.r_[0, 1, 3, 4, 7, 9, 12, 13, 16, 18, 21, 22, 24, 25]  # unequal intervals of 10, 20 and 30 ms
    sub = type(states)(*(a[keep] for a in states))
    rr = timed_replay(model, manip, t[keep], sub, ActuatorEfforts(an.tau[keep], an.force[keep]), WRENCH)
    assert rr.stable and np.all(rr.tracking_error <= 1e-4)
    assert rr.rms_feedback_share <= 0.02
    np.testing.assert_array_equal(rr.t, t[keep])


def test_mujoco_is_not_changed_by_the_replay():
    manip, model, t, states, an, _ = paper_case((), n=6)
    before = (model.opt.timestep, model.opt.integrator, model.actuator_ctrllimited.copy())
    timed_replay(model, manip, t, states, an, WRENCH)
    assert (model.opt.timestep, model.opt.integrator) == before[:2]
    np.testing.assert_array_equal(model.actuator_ctrllimited, before[2])
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
