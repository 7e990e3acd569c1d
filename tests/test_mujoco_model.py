"""The MJCF generator: committed models up to date, every model compiles and steps without warnings."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import PAPER_WRENCH

from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription, Material
from prrr.core.kinematics import inverse_kinematics
from prrr.errors import ConfigError, SimulationError
from prrr.sim.model import (
    PAPER_HOME_POSE,
    PAPER_VARIANTS,
    actuator_names,
    build_model,
    build_spec,
    default_rho,
    drawing_name,
    drawings,
    joint_names,
    leg_bodies,
    paper_manipulator,
    write_paper_models,
)

MODELS = Path(__file__).resolve().parents[1] / "models"


def _warnings(data: mujoco.MjData) -> dict[int, int]:
    return {i: w.number for i, w in enumerate(data.warning) if w.number}


def test_committed_models_are_up_to_date(tmp_path):
    written = write_paper_models(tmp_path)
    assert [p.name for p in written] == [f"{stem}.xml" for stem in PAPER_VARIANTS]
    for path in written:
        committed = MODELS / path.name
        assert committed.exists(), f"{committed} missing: run prrr.sim.model.write_paper_models('models')"
        assert committed.read_text() == path.read_text(), f"{committed} is stale: regenerate it"
    # Deterministic: a second generation is byte-identical.
    again = write_paper_models(tmp_path / "again")
    assert [p.read_bytes() for p in again] == [p.read_bytes() for p in written]


@pytest.mark.parametrize("stem", list(PAPER_VARIANTS))
def test_committed_model_compiles_and_steps_without_warnings(stem):
    model = mujoco.MjModel.from_xml_path(str(MODELS / f"{stem}.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.xfrc_applied[model.body("platform").id, :3] = PAPER_WRENCH
    mujoco.mj_step(model, data, nstep=2000)  # 0.25 s under the paper's load
    assert _warnings(data) == {}
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    eq = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert np.max(np.abs(data.efc_pos[: data.nefc][eq])) < 1e-4  # the loops stay closed
    # The platform holds near home (servos stiff): within 1 mm.
    assert np.max(np.abs(data.qpos[-3:-1] - PAPER_HOME_POSE[:2])) < 1e-3


@pytest.mark.parametrize("legs", list(PAPER_VARIANTS.values()))
def test_built_model_layout_keyframe_and_masses(legs):
    manip = paper_manipulator(legs)
    model = build_model(manip, inertia=MassDescription())
    assert [model.joint(j).name for j in range(model.njnt)] == joint_names(manip)
    assert [model.actuator(a).name for a in range(model.nu)] == actuator_names(manip)
    assert model.nq == model.nv == 9 + manip.dokr and model.neq == 3
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    # Home is assembled: loop residuals at round-off, platform vertices at the IK positions.
    assert np.max(np.abs(data.efc_pos[: data.nefc])) < 1e-12
    legs_ik = inverse_kinematics(manip, PAPER_HOME_POSE, default_rho(manip))
    for i in range(3):
        np.testing.assert_allclose(data.site(f"platform_C{i + 1}").xpos[:2], legs_ik.C[i], atol=1e-12)
        np.testing.assert_allclose(data.site(f"distal{i + 1}_end").xpos[:2], legs_ik.C[i], atol=1e-12)
        np.testing.assert_allclose(data.xpos[model.body(f"distal{i + 1}").id][:2], legs_ik.B[i], atol=1e-12)
    # Everything in the plane; gravity does no work at rest (bias forces vanish).
    assert np.all(data.xpos[:, 2] == 0.0)
    assert np.max(np.abs(data.qfrc_bias)) < 1e-12
    # Masses from the default description, computed again here by hand (aluminium bar, plate, carriage).
    bar = 2700.0 * 0.2 * 0.02 * 0.01
    plate = 2700.0 * math.sqrt(3.0) / 4.0 * 0.2**2 * 0.01
    expected = 6 * bar + plate + 0.2 * manip.dokr
    assert math.isclose(float(np.sum(model.body_mass)), expected, rel_tol=1e-12)
    # Contacts off and excluded.
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    # Steps without warnings from the keyframe.
    mujoco.mj_step(model, data, nstep=500)
    assert _warnings(data) == {}


def test_inertia_formulas_against_numerical_integration():
    material = Material()
    # Plate: integrate over a fine grid of the triangle (midpoint rule on sub-triangles' centroids).
    side, t = 0.2, material.platform_thickness
    m, _, diag = material.plate_body(Manipulator(platform_side=side))
    n = 400
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    keep = i + j < n
    a, b = (i[keep] + 1 / 3) / n, (j[keep] + 1 / 3) / n  # centroids of the "lower" small triangles
    a2, b2 = (i[keep & (i + j < n - 1)] + 2 / 3) / n, (j[keep & (i + j < n - 1)] + 2 / 3) / n
    a, b = np.concatenate([a, a2]), np.concatenate([b, b2])
    v0 = np.array([-side / 2, -side / (2 * np.sqrt(3))])
    v1 = np.array([side / 2, -side / (2 * np.sqrt(3))])
    v2 = np.array([0.0, side / np.sqrt(3)])
    pts = v0 + a[:, None] * (v1 - v0) + b[:, None] * (v2 - v0)
    dm = m / pts.shape[0]
    izz = dm * np.sum(pts**2)
    ixx = dm * np.sum(pts[:, 1] ** 2) + m * t**2 / 12
    assert math.isclose(m, 2700.0 * np.sqrt(3) / 4 * side**2 * t, rel_tol=1e-12)
    assert math.isclose(diag[2], izz, rel_tol=1e-4)
    assert math.isclose(diag[0], ixx, rel_tol=1e-4)
    # Bar: polar moment about its centre by the 1-D integral m/L ∫ s² ds plus the width term.
    mb, _, db = material.bar(0.2)
    s = (np.arange(10000) + 0.5) / 10000 * 0.2 - 0.1
    assert math.isclose(db[2], mb * np.mean(s**2) + mb * 0.02**2 / 12, rel_tol=1e-6)


def test_comments_document_the_solver_settings():
    xml = build_spec(paper_manipulator((1, 2))).to_xml()
    for word in ("solref", "solimp", "implicitfast", "gravity", "contact", "timestep", "Newton", "keyframe"):
        assert word in xml.split("-->")[0], f"the model comment should explain {word}"


def test_bad_arguments_raise():
    manip = paper_manipulator((1,))
    # Arguments handed by code are programming errors; a home pose out of reach is the user's choice.
    with pytest.raises(ValueError, match="rho") as info:
        build_spec(manip, rho=np.zeros(2))
    assert not isinstance(info.value, ConfigError)
    for bad in ({"home_pose": np.zeros(2)}, {"timestep": 0.0}, {"kv": -1.0}, {"kp_rail": math.nan}):
        with pytest.raises(ValueError, match=next(iter(bad))) as info:
            build_spec(manip, **bad)
        assert not isinstance(info.value, ConfigError)
    with pytest.raises(ConfigError, match="unreachable"):
        build_spec(manip, home_pose=np.array([2.0, 2.0, 0.0]))
    # A setting's refusal names its field's key path, for the experiment loader to prefix.
    with pytest.raises(ConfigError, match=r"^density: expected a number > 0.0, got -1.0$") as info:
        Material(density=-1.0)
    assert info.value.key == "density"
    with pytest.raises(ConfigError, match=r"^armature: expected a number >= 0.0, got -1.0$") as info:
        Material(armature=-1.0)
    assert info.value.key == "armature"
    # MuJoCo's own compile failure surfaces as SimulationError (a massless moving carriage).
    with pytest.raises(SimulationError, match="compile"):
        build_model(manip, inertia=MassDescription(Material(slider_mass=1e-30)))


@pytest.mark.parametrize("legs", [(), (2,), (1, 3), (1, 2, 3)])
def test_parts_are_addressed_by_mujocos_own_tables(legs):
    """drawings() lists MuJoCo's geoms in order with their part and leg; leg_bodies() finds the legs' bodies."""
    manip = paper_manipulator(legs)
    model = build_model(manip)
    found = drawings(manip)
    assert [d.name for d in found] == [model.geom(g).name for g in range(model.ngeom)]
    for d in found:
        body = model.body(int(model.geom_bodyid[model.geom(d.name).id])).name
        # Each drawing hangs on its own part's body (the rails on the world, the edges on the platform).
        expected = {"rail": "world", "platform": "platform"}.get(d.part, f"{d.part}{d.leg}")
        assert body == expected, d
        assert (d.leg is None) == (d.part == "platform")
    assert drawing_name("platform", 2) == "platform_edge2" and drawing_name("distal", 3) == "distal3_drawing"
    with pytest.raises(ValueError, match="part"):
        drawing_name("elbow", 1)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_kinematics(model, data)
    ik = inverse_kinematics(manip, PAPER_HOME_POSE, default_rho(manip))
    for i, ids in enumerate(leg_bodies(model)):
        assert (ids.slider >= 0) == (i + 1 in legs)
        if ids.slider >= 0:
            assert model.body_parentid[ids.proximal] == ids.slider and model.body(ids.slider).name == f"slider{i + 1}"
        assert model.body_parentid[ids.distal] == ids.proximal
        np.testing.assert_allclose(data.xpos[ids.proximal, :2], ik.A[i], atol=1e-12)
        np.testing.assert_allclose(data.xpos[ids.distal, :2], ik.B[i], atol=1e-12)
