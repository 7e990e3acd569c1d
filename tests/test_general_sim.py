"""MuJoCo on a general machine (experiments/general_machine.yaml): rails not along the base sides with
negative limits, a platform that is not equilateral (centre of mass off P), an arc with a changing
orientation and the load against the local direction of travel.

- the static check reproduces the analytic efforts (themselves checked by virtual work and free-body
  balance in tests/test_general.py) to 1e-9 relative, for every variant;
- the compiled model has the plate's mass and inertia by Green's theorem over the triangle, and its
  joints where the description puts them;
- the replay settles on the analytic efforts of the configuration reached (with a moment about P, so
  the load's transfer to the centre of mass matters);
- the inverse dynamics balances power with MuJoCo's own mass matrix;
- ``prrr models`` writes the experiment's variants, which compile and hold the home pose.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mujoco
import numpy as np
import pytest

from prrr.app.cli import main
from prrr.config.experiment import load_experiment
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription, Material
from prrr.core.kinematics import inverse_kinematics
from prrr.core.statics import efforts
from prrr.io.video import framing
from prrr.sim.dynamics import equal_steps, inverse_dynamics, timed_states
from prrr.sim.model import build_model, joint_names
from prrr.sim.replay import replay
from prrr.sim.settings import DynamicsSettings, ReplaySettings
from prrr.sim.static_check import static_efforts

ROOT = Path(__file__).resolve().parent.parent
EXP = load_experiment(ROOT / "experiments" / "general_machine.yaml")


def rails(manip, n, seed):
    rng = np.random.default_rng(seed)
    return manip.full_rho(rng.uniform(manip.rho_lower, manip.rho_upper, (n, 3))[:, manip.redundant_index])


def test_the_example_is_general():
    m = EXP.manipulator
    assert m.base_side is None and m.platform_side is None
    side = np.roll(m.base_points, -1, axis=0) - m.base_points
    assert not np.allclose(np.abs(np.sum(side / np.linalg.norm(side, axis=1)[:, None] * m.rail_directions, 1)), 1)
    edges = np.linalg.norm(np.roll(m.platform_points, -1, axis=0) - m.platform_points, axis=1)
    assert np.ptp(edges) > 0.01 and np.linalg.norm(m.platform_points.mean(axis=0)) > 1e-3
    assert np.any(m.rho_lower < 0)
    p = EXP.poses()
    assert np.ptp(p[:, 2]) > 0.5 and EXP.trajectory.form == "arc"
    assert EXP.wrench().shape == (len(p), 3)


@pytest.mark.parametrize("index", range(4))
def test_static_check_matches_the_analytic_efforts_to_1e_9(index):
    v = EXP.variants[index]
    manip, poses = v.manipulator, EXP.poses()
    rng = np.random.default_rng(index)
    loads = [EXP.wrench(), rng.normal(size=(len(poses), 3)) * [40.0, 40.0, 4.0]]
    for k, wrench in enumerate(loads):
        rho = rails(manip, len(poses), seed=10 * index + k)
        mj = static_efforts(manip, poses, rho, wrench)
        an = efforts(manip, inverse_kinematics(manip, poses, rho), wrench)
        assert not np.any(an.singular)
        scale = max(np.max(np.abs(an.tau)), np.max(np.abs(an.force)))
        err = max(np.max(np.abs(mj.tau - an.tau)), np.max(np.abs(mj.force - an.force))) / scale
        assert err <= 1e-9, f"{v.name}: relative error {err:.3g}"


def green_moments(c: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Area, centroid and second moments [[∫x², ∫xy], [∫xy, ∫y²]] about the centroid of a polygon (Green)."""
    x, y = c[:, 0], c[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    area = 0.5 * cr.sum()
    cx = np.sum((x + xn) * cr) / (6 * area)
    cy = np.sum((y + yn) * cr) / (6 * area)
    ixx = np.sum((x**2 + x * xn + xn**2) * cr) / 12  # ∫x² dA about the origin
    iyy = np.sum((y**2 + y * yn + yn**2) * cr) / 12
    ixy = np.sum((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * cr) / 24
    sign = np.sign(area)
    area = abs(area)
    second = sign * np.array([[ixx, ixy], [ixy, iyy]]) - area * np.outer([cx, cy], [cx, cy])
    return area, np.array([cx, cy]), second


def test_platform_inertia_and_geometry_of_the_compiled_model():
    manip = EXP.variants[3].manipulator
    inertia = MassDescription()
    model = build_model(manip, None, EXP.poses()[0], inertia)
    body = model.body("platform").id
    area, centroid, second = green_moments(manip.platform_points)
    t, rho = inertia.material.platform_thickness, inertia.material.density
    mass = rho * t * area
    assert model.body_mass[body] == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(model.body_ipos[body][:2], centroid, atol=1e-15)
    # The tensor about the centre of mass, rebuilt from MuJoCo's principal axes.
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, model.body_iquat[body])
    full = R.reshape(3, 3) @ np.diag(model.body_inertia[body]) @ R.reshape(3, 3).T
    s = rho * t * second
    want = np.array(
        [
            [s[1, 1] + mass * t**2 / 12, -s[0, 1], 0],
            [-s[0, 1], s[0, 0] + mass * t**2 / 12, 0],
            [0, 0, s[0, 0] + s[1, 1]],
        ]
    )
    np.testing.assert_allclose(full, want, rtol=0, atol=1e-9 * np.max(np.abs(want)))
    # Platform joints and rails where the description puts them.
    for i in range(3):
        np.testing.assert_array_equal(model.site(f"platform_C{i + 1}").pos[:2], manip.platform_points[i])
        np.testing.assert_allclose(model.body(f"slider{i + 1}").pos[:2], manip.base_points[i], atol=0)
        np.testing.assert_allclose(model.jnt_axis[model.joint(f"rho{i + 1}").id][:2], manip.rail_directions[i])


def test_the_equilateral_plate_is_the_general_formula():
    material = Material()
    short = Manipulator()
    explicit = Manipulator(base_points=short.base_points, platform_points=short.platform_points + [1e-3, 0.0])
    m1, com1, full1 = material.plate_body(short)
    m2, com2, full2 = material.plate_body(explicit)
    assert m2 == pytest.approx(m1, rel=1e-12)
    np.testing.assert_allclose(full2, full1, rtol=1e-9, atol=1e-12 * full1[2])
    np.testing.assert_allclose(com2[:2], [1e-3, 0.0], atol=1e-15)


def test_replay_settles_on_the_analytic_efforts_with_a_moment_about_p():
    v = EXP.variants[2]
    manip = v.manipulator
    poses = EXP.poses()[::20]
    rho = rails(manip, len(poses), seed=3)
    wrench = EXP.wrench()[::20] + [0.0, 0.0, 1.5]  # a moment about P too
    rr = replay(manip, poses, rho, wrench, ReplaySettings())
    assert rr.stable and np.all(rr.settled)
    pose_r, rho_r = rr.pose, rr.rho
    an = efforts(manip, inverse_kinematics(manip, pose_r, rho_r), wrench)
    scale = np.max(np.abs(an.tau))
    assert np.max(np.abs(rr.tau - an.tau)) <= 1e-6 * scale
    assert np.max(np.abs(pose_r - poses)[:, :2]) < 1e-4


def test_inverse_dynamics_balances_power():
    manip = EXP.variants[1].manipulator
    poses = dataclasses.replace(EXP.trajectory, step=0.0005).poses()  # fine steps: d/dt by differences
    n = len(poses)
    rho = manip.full_rho(np.linspace(manip.rho_lower[0], manip.rho_upper[0], n)[:, None])
    wrench = np.array([-20.0, 10.0, 1.0])
    T = 0.5
    inertia = MassDescription(Material(armature=1e-4))
    t, h = equal_steps(T, n)
    d = inverse_dynamics(manip, poses, rho, wrench, t, h, DynamicsSettings(), inertia)
    st = timed_states(manip, poses, rho, t, h)
    names = joint_names(manip)
    model = build_model(manip, rho[0], poses[0], inertia)
    data = mujoco.MjData(model)
    M = np.zeros((model.nv, model.nv))
    kinetic = np.empty(n)
    for k in range(n):
        data.qpos[:] = st.qpos[k]
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, M)
        kinetic[k] = 0.5 * st.qvel[k] @ M @ st.qvel[k]
    dkinetic = np.gradient(kinetic, st.t, edge_order=2)
    power = np.sum(d.tau * st.qvel[:, [names.index(f"theta{i}") for i in (1, 2, 3)]], axis=1)
    power += d.force[:, 0] * st.qvel[:, names.index("rho1")]
    power += np.sum(st.qvel[:, -3:] * wrench, axis=1)
    inner = slice(3, -3)
    scale = np.max(np.abs(dkinetic[inner]))
    assert scale > 1e-3
    assert np.max(np.abs(power[inner] - dkinetic[inner])) < 2e-2 * scale


def test_models_command_writes_the_experiments_variants(tmp_path):
    out = tmp_path / "models"
    assert main(["models", str(ROOT / "experiments" / "general_machine.yaml"), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(f"{v.name}.xml" for v in EXP.variants)
    for v in EXP.variants:
        model = mujoco.MjModel.from_xml_path(str(out / f"{v.name}.xml"))
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, 0)
        mujoco.mj_forward(model, data)
        # The home keyframe is the first pose, and its loops are closed (to the MJCF's printed digits).
        np.testing.assert_allclose(data.qpos[-3:], EXP.poses()[0], atol=1e-6)
        for i in range(3):
            gap = data.site(f"distal{i + 1}_end").xpos - data.site(f"platform_C{i + 1}").xpos
            assert np.linalg.norm(gap) < 1e-5
    # The shipped models are these.
    for v in EXP.variants:
        shipped = ROOT / "models" / "general_machine" / f"{v.name}.xml"
        assert shipped.read_text() == (out / f"{v.name}.xml").read_text()


def test_video_framing_holds_the_general_machine():
    """Base points, both ends of every rail's limits, the path and every joint of every configuration."""
    width, height = 640, 480
    for v in EXP.variants:
        manip = v.manipulator
        poses = EXP.poses()
        frame = framing(manip, poses, width, height, arrow=0.12)
        rho = rails(manip, len(poses), seed=5)
        legs = inverse_kinematics(manip, poses, rho)
        pts = [manip.base_points, manip.rail_points(manip.rho_lower), manip.rail_points(manip.rho_upper)]
        pts += [poses[:, :2], legs.A.reshape(-1, 2), legs.B.reshape(-1, 2), legs.C.reshape(-1, 2)]
        px = frame.to_pixels(np.concatenate(pts))
        assert np.all(px[:, 0] >= 0) and np.all(px[:, 0] <= width - frame.panel), v.name
        assert np.all(px[:, 1] >= 0) and np.all(px[:, 1] <= height), v.name
