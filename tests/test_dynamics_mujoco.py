"""The analytic dynamics judged by MuJoCo.

- Inverse dynamics: at random states (q, q̇, q̈ consistent with the loop closures, from the analytic rates;
  not along a trajectory) of random general machines with random masses, centres, z-inertias and
  armatures, MuJoCo's ``mj_inverse`` with the constraint-force split of :mod:`prrr.sim.static_check` gives
  the same actuator efforts to ≤ 1e-9 relative, and the same forces in the loop-closing pins. Each body's
  inertia tensor in MuJoCo is tilted out of the plane at random (products I_xz, I_yz, other x and y
  moments): only its z-moment, which the mass model carries, may matter.
- The kinetic energy is MuJoCo's (``mj_energyVel``).
- A forward simulation: MuJoCo integrates the machine driven by the analytic efforts alone (feed-forward,
  servo gains zero) from an exact initial state; it follows the intended motion to a fraction of a
  micrometre, and the actuators' work equals the gain of kinetic energy less the load's work. The same run
  with the distal links' z-inertia left out of the model drifts by orders of magnitude more.

States nearer a singularity than cond(J_x) ≤ 100 or |sin| between a leg's links ≥ 0.1 are not drawn
(tests/random_machines.py).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from conftest import ALL_REDUNDANCY
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from random_machines import Motion, random_machine, random_mass, random_motion

from prrr.core.dynamics import body_motion, dynamic_efforts, joint_rates, kinetic_energy
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription, MassModel, Material
from prrr.core.kinematics import inverse_kinematics
from prrr.sim.model import build_model, build_spec, qpos_from_ik
from prrr.sim.static_check import efforts_from_actuators, split_efforts

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True)
AGREEMENT = 1e-9  # max |e − e_mj| / max |e_mj| per state


def model_coordinates(manip: Manipulator, rho, theta, beta, platform) -> np.ndarray:
    """Stack per-leg values in MuJoCo's coordinate order: (ρ_i if redundant, θ_i, β_i) per leg, then x, y, φ."""
    cols = []
    for i in range(3):
        if i + 1 in manip.redundant_legs:
            cols.append(rho[..., i])
        cols += [theta[..., i], beta[..., i]]
    return np.stack(cols + [platform[..., 0], platform[..., 1], platform[..., 2]], axis=-1)


def tilted_inertia(rng: np.random.Generator, izz: float) -> list[float]:
    """A body's full inertia (ixx, iyy, izz, ixy, ixz, iyz) [kg·m²] whose zz entry (z = the hinge axis) is
    ``izz``, with random x and y moments and products (a physical body: the triangle inequality holds)."""
    a, b = izz * rng.uniform(0.7, 1.0, 2)
    p, q, r = izz * rng.uniform(-0.05, 0.05, 3)
    return [float(v) for v in (a, b, izz, p, q, r)]


def mujoco_model(manip: Manipulator, mass: MassModel, rho, pose, rng, **kw) -> mujoco.MjModel:
    """prrr.sim.model's model of ``manip`` with the bodies' inertials and the armatures of ``mass``."""
    spec = build_spec(manip, rho, pose, MassDescription(), **kw)

    def put(body: str, m: float, com, izz: float) -> None:
        b = spec.body(body)
        b.explicitinertial = True
        b.mass = float(m)
        b.ipos = [float(com[0]), float(com[1]), 0.0]
        b.inertia = [0.0, 0.0, 0.0]  # the full tensor below instead
        b.fullinertia = tilted_inertia(rng, float(izz))

    for i in range(3):
        leg = i + 1
        put(f"proximal{leg}", mass.proximal_mass[i], mass.proximal_com[i], mass.proximal_inertia[i])
        put(f"distal{leg}", mass.distal_mass[i], mass.distal_com[i], mass.distal_inertia[i])
        spec.joint(f"theta{leg}").armature = float(mass.hinge_armature[i])
        if leg in manip.redundant_legs:
            put(f"slider{leg}", mass.carriage_mass[i], (0.0, 0.0), 1e-3)  # it never turns
            spec.joint(f"rho{leg}").armature = float(mass.rail_armature[i])
    put("platform", mass.platform_mass, mass.platform_com, mass.platform_inertia)
    return spec.compile()


def states(manip, legs, pose, rho, motion):
    """MuJoCo's qpos, qvel, qacc of the analytic states, shape (n, nv) each."""
    rates = joint_rates(manip, legs, motion.twist, motion.accel, motion.rho_dot, motion.rho_ddot)
    qpos = qpos_from_ik(manip, legs, pose, rho)
    qvel = model_coordinates(manip, rates.rho_dot, rates.theta_dot, rates.beta_dot, rates.twist)
    qacc = model_coordinates(manip, rates.rho_ddot, rates.theta_ddot, rates.beta_ddot, rates.accel)
    return qpos, qvel, qacc, rates


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), redundant=st.sampled_from(ALL_REDUNDANCY))
def test_inverse_dynamics_is_mujocos(seed, redundant):
    rng = np.random.default_rng(seed)
    machine = random_machine(rng, redundant, states=4)
    assume(machine is not None)
    manip, mass = machine.manip, random_mass(rng)
    motion = random_motion(rng, manip, 4)
    model = mujoco_model(manip, mass, machine.rho[0], machine.pose[0], rng)
    data = mujoco.MjData(model)
    qpos, qvel, qacc, _ = states(manip, machine.legs, machine.pose, machine.rho, motion)
    e, lam, _ = split_efforts(model, data, qpos, qvel, qacc, motion.wrench)
    mj = efforts_from_actuators(manip, e)
    an = dynamic_efforts(manip, mass, machine.pose, machine.legs, *motion[:4], motion.wrench)
    ours = np.concatenate([an.tau, an.force], axis=-1)
    theirs = np.concatenate([mj.tau, mj.force], axis=-1)
    scale = np.max(np.abs(theirs), axis=-1)
    assert np.all(np.max(np.abs(ours - theirs), axis=-1) <= AGREEMENT * scale)
    # The loop-closing pins: MuJoCo's connect force λ acts on the distal end, −λ on the platform.
    pins = -lam.reshape(-1, 3, 2)
    pin_scale = np.max(np.abs(pins), axis=(-2, -1))
    assert np.all(np.max(np.abs(an.pin_force - pins), axis=(-2, -1)) <= AGREEMENT * pin_scale)


@pytest.mark.parametrize("legs", [(), (1, 3), (1, 2, 3)])
def test_kinetic_energy_is_mujocos(legs, rng):
    machine = random_machine(rng, legs, states=4)
    manip, mass, motion = machine.manip, random_mass(rng), random_motion(rng, machine.manip, 4)
    model = mujoco_model(manip, mass, machine.rho[0], machine.pose[0], rng)
    data = mujoco.MjData(model)
    qpos, qvel, _, rates = states(manip, machine.legs, machine.pose, machine.rho, motion)
    ours = kinetic_energy(mass, rates, body_motion(manip, mass, machine.pose, machine.legs, rates))
    theirs = []
    for k in range(qpos.shape[0]):
        data.qpos[:], data.qvel[:] = qpos[k], qvel[k]
        mujoco.mj_forward(model, data)
        mujoco.mj_energyVel(model, data)
        theirs.append(data.energy[1])
    np.testing.assert_allclose(ours, theirs, rtol=1e-12)


@pytest.mark.parametrize("legs", [(), (1, 2, 3)])
def test_the_material_model_is_mujocos_default(legs, rng):
    """Without touching the model: prrr.sim.model's inertials from the material and MassModel.from_material agree."""
    manip = Manipulator(redundant_legs=legs)
    pose = np.array([[0.3, 0.15, 0.05], [0.33, 0.14, -0.1], [0.28, 0.16, 0.2]])
    rho = manip.full_rho(np.full((3, manip.dokr), 0.07))
    legs_sol = inverse_kinematics(manip, pose, rho)
    motion = random_motion(rng, manip, 3)
    material = Material(armature=2e-4)
    model = build_model(manip, rho[0], pose[0], MassDescription(material))
    qpos, qvel, qacc, _ = states(manip, legs_sol, pose, rho, motion)
    e, _, _ = split_efforts(model, mujoco.MjData(model), qpos, qvel, qacc, motion.wrench)
    mj = efforts_from_actuators(manip, e)
    an = dynamic_efforts(manip, MassModel.from_material(manip, material), pose, legs_sol, *motion[:4], motion.wrench)
    for ours, theirs in ((an.tau, mj.tau), (an.force, mj.force)):
        assert np.max(np.abs(ours - theirs)) <= AGREEMENT * np.max(np.abs(mj.tau))


def swing(t: np.ndarray, manip: Manipulator):
    """A smooth motion about a regular pose of the paper's machine: pose, twist, accel, ρ, ρ̇, ρ̈ at times t."""
    t = np.asarray(t)[..., None]
    p0, a, w = np.array([0.3, 0.15, 0.05]), np.array([0.02, 0.015, 0.1]), np.array([20.0, 25.0, 30.0])
    r0 = np.where(manip.redundant_mask, [0.07, 0.06, 0.08], 0.0)
    b, v = np.where(manip.redundant_mask, [0.01, 0.008, 0.012], 0.0), np.array([15.0, 18.0, 21.0])
    s, c = np.sin(w * t), np.cos(w * t)
    sr, cr = np.sin(v * t), np.cos(v * t)
    return p0 + a * s, a * w * c, -a * w * w * s, r0 + b * sr, b * v * cr, -b * v * v * sr


def feed_forward_run(manip, mass, model_mass, rng, wrench, duration=0.1, dt=1e-4):
    """MuJoCo (RK4, servos off) driven by the analytic efforts of ``model_mass`` held over each step at
    its middle; the platform's largest distance from the intended motion [m or rad], the gain of kinetic
    energy [J] and the work of the actuators and of the load [J]."""
    pose, twist, accel, rho, rd, rdd = swing(0.0, manip)
    model = mujoco_model(manip, mass, rho, pose, rng, timestep=dt, kp=0.0, kv=0.0, kp_rail=0.0, kv_rail=0.0)
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    data = mujoco.MjData(model)
    legs = inverse_kinematics(manip, pose, rho)
    qpos, qvel, _, _ = states(manip, legs, pose, rho, Motion(twist, accel, rd, rdd, wrench))
    data.qpos[:], data.qvel[:] = qpos, qvel
    steps = int(round(duration / dt))
    p, tw, ac, r, v, a = swing((np.arange(steps) + 0.5) * dt, manip)
    eff = dynamic_efforts(manip, model_mass, p, inverse_kinematics(manip, p, r), tw, ac, v, a, wrench)
    act = [model.joint(f"theta{i}").dofadr[0] for i in (1, 2, 3)]
    act += [model.joint(f"rho{i}").dofadr[0] for i in manip.redundant_legs]
    feed = np.concatenate([eff.tau, eff.force[:, manip.redundant_index]], axis=1)
    plate = [model.joint(name).dofadr[0] for name in ("platform_x", "platform_y", "platform_phi")]
    target = swing(np.arange(1, steps + 1) * dt, manip)[0]
    mujoco.mj_forward(model, data)
    e0, work, load, miss = float(data.energy[1]), 0.0, 0.0, 0.0
    for k in range(steps):
        data.qfrc_applied[act] = feed[k]
        data.qfrc_applied[plate] = wrench  # a load about P is (F_x, F_y, M_z) on the platform's x, y, φ
        before = data.qpos.copy()
        mujoco.mj_step(model, data)
        work += float(feed[k] @ (data.qpos[act] - before[act]))  # exact: the efforts are constant over a step
        load += float(wrench @ (data.qpos[plate] - before[plate]))
        miss = max(miss, float(np.max(np.abs(data.qpos[plate] - target[k]))))
    mujoco.mj_forward(model, data)
    return miss, float(data.energy[1]) - e0, work, load


@pytest.mark.parametrize("legs", [(), (1, 2, 3)])
def test_forward_simulation_follows_the_feed_forward_and_balances_power(legs, rng):
    manip = Manipulator(redundant_legs=legs)
    mass = random_mass(rng)
    wrench = np.array([-46.46, 10.0, 0.5])
    miss, gain, work, load = feed_forward_run(manip, mass, mass, rng, wrench)
    assert miss <= 2e-6  # m and rad, over a swing of ±20 mm and ±0.1 rad in 0.1 s
    assert abs(work - (gain - load)) <= 1e-4 * (abs(work) + abs(load))
    # A model that leaves out the distal links' z-inertia: the same run misses by far more.
    wrong = dataclasses.replace(mass, distal_inertia=np.full(3, 1e-12))
    assert feed_forward_run(manip, mass, wrong, rng, wrench)[0] > 100 * miss
