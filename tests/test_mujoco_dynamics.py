"""Inverse dynamics along a timed line: converges to statics as 1/T², and balances power."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import PAPER_LINE, PAPER_WRENCH

from prrr.core.inertia import MassDescription, Material
from prrr.core.kinematics import inverse_kinematics
from prrr.core.statics import efforts
from prrr.errors import ConfigError
from prrr.sim.dynamics import _second_difference, equal_steps, inverse_dynamics, timed_states
from prrr.sim.model import build_model, joint_names, paper_manipulator
from prrr.sim.settings import DynamicsSettings

REGULAR = slice(0, 101)  # x in [0.25, 0.35] m, far from the singular region


def _rails(manip, n):
    """Smoothly moving rails (a ramp per leg), inside [0.05, 0.10] m."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    return manip.full_rho(0.06 + 0.03 * s * np.linspace(1.0, 0.5, manip.dokr))


@pytest.mark.parametrize("legs", [(), (1, 2, 3)])
def test_dynamic_efforts_converge_to_analytic_statics(legs):
    manip = paper_manipulator(legs)
    poses = PAPER_LINE[REGULAR]
    rho = _rails(manip, poses.shape[0])
    static = efforts(manip, inverse_kinematics(manip, poses, rho), PAPER_WRENCH)  # independent: analytic statics
    gaps = {}
    for T in (1.0, 10.0, 100.0):
        d = inverse_dynamics(manip, poses, rho, PAPER_WRENCH, *equal_steps(T, len(poses)))
        gaps[T] = np.concatenate([d.tau - static.tau, d.force - static.force], axis=1)
    # The inertial part is a visible effect at T = 1 s and scales exactly as 1/T².
    assert np.max(np.abs(gaps[1.0])) > 1e-3
    np.testing.assert_allclose(gaps[10.0] * 100.0, gaps[1.0], rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(gaps[100.0] * 1e4, gaps[1.0], rtol=1e-4, atol=1e-6)
    assert np.max(np.abs(gaps[100.0])) < 1e-4 * max(1.0, np.max(np.abs(static.tau)))


@pytest.mark.parametrize("legs", [(), (1, 2)])
def test_power_balance(legs):
    """Actuator power + load power = d/dt (½ q̇ᵀ M q̇), with M from MuJoCo and the derivative by differences.

    Independent of the constraint-force split: the loop forces do no work on a motion that keeps the
    loops closed, and gravity does none in the plane.
    """
    manip = paper_manipulator(legs)
    poses = PAPER_LINE[REGULAR]
    rho = _rails(manip, poses.shape[0])
    T = 0.5
    inertia = MassDescription(Material(armature=1e-4))
    t, h = equal_steps(T, len(poses))
    d = inverse_dynamics(manip, poses, rho, PAPER_WRENCH, t, h, DynamicsSettings(), inertia)
    st = timed_states(manip, poses, rho, t, h)
    names = joint_names(manip)
    model = build_model(manip, rho[0], poses[0], inertia)
    data = mujoco.MjData(model)
    M = np.zeros((model.nv, model.nv))
    kinetic = np.empty(poses.shape[0])
    for k in range(poses.shape[0]):
        data.qpos[:] = st.qpos[k]
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, M)
        kinetic[k] = 0.5 * st.qvel[k] @ M @ st.qvel[k]
    dkinetic = np.gradient(kinetic, st.t, edge_order=2)
    theta_dot = st.qvel[:, [names.index(f"theta{i}") for i in (1, 2, 3)]]
    power = np.sum(d.tau * theta_dot, axis=1)
    for leg in manip.redundant_legs:
        power += d.force[:, leg - 1] * st.qvel[:, names.index(f"rho{leg}")]
    power += st.qvel[:, -3:] @ PAPER_WRENCH
    inner = slice(3, -3)
    scale = np.max(np.abs(dkinetic[inner]))
    assert scale > 1e-3  # a real dynamic effect to balance
    assert np.max(np.abs(power[inner] - dkinetic[inner])) < 1e-3 * np.max(np.abs(st.qvel[:, -3:] @ PAPER_WRENCH))
    assert np.max(np.abs(power[inner] - dkinetic[inner])) < 2e-2 * scale


def test_settings_and_inputs_are_checked():
    with pytest.raises(TypeError):
        DynamicsSettings(traversal_time=2.3)  # type: ignore[call-arg]  # the times are the trajectory's
    with pytest.raises(TypeError, match="inertia"):  # the masses are the machine's, not the check's
        DynamicsSettings(inertia={"density": 1.0})  # type: ignore[call-arg]
    with pytest.raises(ConfigError, match="at least 4"):
        inverse_dynamics(paper_manipulator(()), PAPER_LINE[:3], np.zeros(3), PAPER_WRENCH, np.arange(3.0))
    for bad in (np.arange(4.0)[::-1], np.arange(5.0), np.zeros(4)):
        with pytest.raises(ValueError, match="increasing times"):
            timed_states(paper_manipulator(()), PAPER_LINE[:4], np.zeros(3), bad)


@pytest.mark.parametrize("legs", [(), (1, 2)])
def test_unequal_steps_give_the_equal_step_states_where_the_times_are_equal(legs):
    """The unequal-step differences on equally spaced times are the equal-step ones, to round-off."""
    manip = paper_manipulator(legs)
    poses = PAPER_LINE[REGULAR]
    rho = _rails(manip, poses.shape[0])
    t, h = equal_steps(0.7, len(poses))
    equal, unequal = timed_states(manip, poses, rho, t, h), timed_states(manip, poses, rho, t)
    np.testing.assert_allclose(unequal.qvel, equal.qvel, rtol=1e-9, atol=1e-9 * np.max(np.abs(equal.qvel)))
    np.testing.assert_allclose(unequal.qacc, equal.qacc, rtol=1e-7, atol=1e-7 * np.max(np.abs(equal.qacc)))


def test_unequal_steps_are_second_order():
    """On unequal times the differences of q(t) = sin(t) meet its rates to second order in the step."""
    errors = []
    for n in (40, 80):
        s = np.linspace(0.0, 1.0, n)
        t = s + 0.3 * s * s  # unequal steps
        q = np.sin(t)[:, None]
        acc = _second_difference(t, q)[:, 0]
        errors.append(np.max(np.abs(acc + np.sin(t))))
    assert errors[1] < errors[0] / 3.0  # interior second order, ends (cubic) at least second order
