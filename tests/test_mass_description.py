"""``manipulator.inertia``: one mass description for the analytic model and MuJoCo's.

- the defaults: :meth:`MassDescription.model` is :meth:`MassModel.from_material` bit for bit, for any material
  and platform;
- explicit per-part values reach the :class:`MassModel` exactly, and MuJoCo's compiled model carries the same
  masses, z-moments and centres (``body_mass``, ``body_inertia`` in the body frame, ``body_ipos``);
- a machine with explicit values: the analytic efforts with inertia of ``.model`` are MuJoCo's inverse dynamics
  of ``build_model(inertia=...)`` at random states (the z-moments are what both share; the out-of-plane
  moments chosen for MuJoCo do not matter);
- masses given alone: a link is a uniform bar of that mass (by hand), the platform the plate scaled;
- the experiment file: the description reaches ``Experiment.inertia`` and every MuJoCo model, and survives
  ``resolved_settings``; the bad-value refusals are in tests/test_experiment.py's corpus.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from random_machines import random_motion
from test_dynamics_mujoco import AGREEMENT, states
from test_inertia import MATERIALS, PLATFORMS

from prrr.config.experiment import parse_experiment, resolved_settings
from prrr.core.dynamics import dynamic_efforts
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription, MassModel, Material
from prrr.core.kinematics import inverse_kinematics
from prrr.errors import ConfigError
from prrr.sim.model import build_model
from prrr.sim.static_check import efforts_from_actuators, split_efforts

MANIP = Manipulator(redundant_legs=(1, 2, 3), proximal=[0.2, 0.22, 0.18], distal=[0.21, 0.19, 0.2])
EXPLICIT = {
    "link_mass": [[0.31, 0.27], [0.12, 0.4], [0.2, 0.22]],
    "link_inertia": [[2.1e-3, 1.7e-3], [9e-4, 3.3e-3], [1.2e-3, 1.4e-3]],
    "platform_mass": 0.83,
    "platform_inertia": 4.4e-3,
    "platform_com": [0.012, -0.007],
    "carriage_mass": [0.5, 0.25, 1.1],
}


@pytest.mark.parametrize("platform", list(PLATFORMS))
@pytest.mark.parametrize("material", list(MATERIALS))
def test_the_defaults_are_the_material_model_bit_for_bit(platform, material):
    manip = PLATFORMS[platform]
    m = Material(**MATERIALS[material])
    assert MassDescription(m).model(manip) == MassModel.from_material(manip, m)


def _body(model: mujoco.MjModel, name: str) -> int:
    return int(model.body(name).id)


def test_explicit_values_reach_the_model_and_mujoco_exactly():
    d = MassDescription(Material(armature=3e-4), **EXPLICIT)
    mass = d.model(MANIP)
    links, izz = np.array(EXPLICIT["link_mass"]), np.array(EXPLICIT["link_inertia"])
    assert np.array_equal(mass.proximal_mass, links[:, 0]) and np.array_equal(mass.distal_mass, links[:, 1])
    assert np.array_equal(mass.proximal_inertia, izz[:, 0]) and np.array_equal(mass.distal_inertia, izz[:, 1])
    assert mass.platform_mass == 0.83 and mass.platform_inertia == 4.4e-3
    assert np.array_equal(mass.platform_com, [0.012, -0.007])
    assert np.array_equal(mass.carriage_mass, [0.5, 0.25, 1.1])
    assert np.array_equal(mass.proximal_com[:, 0], 0.5 * MANIP.l1) and np.all(mass.proximal_com[:, 1] == 0.0)
    assert np.all(mass.hinge_armature == 3e-4) and np.all(mass.rail_armature == 3e-4)
    model = build_model(MANIP, inertia=d)
    for i in range(3):
        for j, part in enumerate(("proximal", "distal")):
            b = _body(model, f"{part}{i + 1}")
            assert model.body_mass[b] == links[i, j]
            assert model.body_inertia[b][2] == izz[i, j]  # principal moments, body frame: z is the hinge axis
            assert np.array_equal(model.body_iquat[b], [1.0, 0.0, 0.0, 0.0])
        assert model.body_mass[_body(model, f"slider{i + 1}")] == EXPLICIT["carriage_mass"][i]
        assert model.dof_armature[model.joint(f"theta{i + 1}").dofadr[0]] == 3e-4
    p = _body(model, "platform")
    assert model.body_mass[p] == 0.83 and model.body_inertia[p][2] == 4.4e-3
    assert np.array_equal(model.body_ipos[p], [0.012, -0.007, 0.0])


def test_explicit_values_are_mujocos_dynamics(rng):
    """The analytic efforts with inertia of the description's model against MuJoCo's inverse dynamics."""
    d = MassDescription(Material(armature=2e-4), **EXPLICIT)
    pose = np.array([[0.3, 0.15, 0.05], [0.33, 0.14, -0.1], [0.28, 0.16, 0.2]])
    rho = MANIP.full_rho(np.full((3, MANIP.dokr), 0.07))
    legs = inverse_kinematics(MANIP, pose, rho)
    assert legs.ok.all()
    motion = random_motion(rng, MANIP, 3)
    model = build_model(MANIP, rho[0], pose[0], d)
    qpos, qvel, qacc, _ = states(MANIP, legs, pose, rho, motion)
    e, _, _ = split_efforts(model, mujoco.MjData(model), qpos, qvel, qacc, motion.wrench)
    mj = efforts_from_actuators(MANIP, e)
    an = dynamic_efforts(MANIP, d.model(MANIP), pose, legs, *motion[:4], motion.wrench)
    scale = np.max(np.abs(mj.tau))
    assert np.max(np.abs(an.tau - mj.tau)) <= AGREEMENT * scale
    assert np.max(np.abs(an.force - mj.force)) <= AGREEMENT * scale
    # The description matters: the material's masses miss by far more.
    default = dynamic_efforts(MANIP, MassModel.from_material(MANIP), pose, legs, *motion[:4], motion.wrench)
    assert np.max(np.abs(default.tau - mj.tau)) > 1e3 * AGREEMENT * scale


def test_a_mass_alone_keeps_the_parts_shape():
    d = MassDescription(link_mass=[0.5, 0.3], platform_mass=1.2)
    mass, plain = d.model(MANIP), MassModel.from_material(MANIP)
    w = Material().link_width
    for i in range(3):  # a uniform bar of mass m: m(l² + w²)/12 about its middle
        assert math.isclose(mass.proximal_inertia[i], 0.5 * (MANIP.l1[i] ** 2 + w**2) / 12.0, rel_tol=1e-14)
        assert math.isclose(mass.distal_inertia[i], 0.3 * (MANIP.l2[i] ** 2 + w**2) / 12.0, rel_tol=1e-14)
    assert math.isclose(mass.platform_inertia, plain.platform_inertia * 1.2 / plain.platform_mass, rel_tol=1e-14)
    assert np.array_equal(mass.platform_com, plain.platform_com)
    assert np.array_equal(mass.carriage_mass, plain.carriage_mass)


def test_equality_and_refusals():
    assert MassDescription(**EXPLICIT) == MassDescription(**EXPLICIT)
    assert hash(MassDescription(**EXPLICIT)) == hash(MassDescription(**EXPLICIT))
    assert MassDescription(carriage_mass=0.3) != MassDescription(carriage_mass=[0.3, 0.3, 0.31])
    with pytest.raises(ConfigError, match=r"^links\.mass\[1\]\[0\]: expected a number > 0.0, got 0.0$"):
        MassDescription(link_mass=[[1, 1], [0, 1], [1, 1]])
    with pytest.raises(ConfigError, match=r"^platform\.inertia: expected a finite number"):
        MassDescription(platform_inertia=math.inf)
    with pytest.raises(TypeError, match="Material"):
        MassDescription(material={"density": 1.0})


FILE = {
    "name": "masses",
    "manipulator": {
        "inertia": {
            "density": 7850.0,
            "armature": 1e-4,
            "links": {"mass": [[0.31, 0.27], [0.12, 0.4], [0.2, 0.22]], "inertia": [2e-3, 1.5e-3]},
            "platform": {"mass": 0.83, "com": [0.01, 0.0]},
            "carriage_mass": [0.5, 0.25, 1.1],
        }
    },
}


def test_the_file_reaches_the_experiment_and_survives_resolution():
    exp = parse_experiment(FILE, source="exp.yaml")
    want = MassDescription(
        Material(density=7850.0, armature=1e-4),
        link_mass=[[0.31, 0.27], [0.12, 0.4], [0.2, 0.22]],
        link_inertia=[2e-3, 1.5e-3],
        platform_mass=0.83,
        platform_com=[0.01, 0.0],
        carriage_mass=[0.5, 0.25, 1.1],
    )
    assert exp.inertia == want
    settings = resolved_settings(exp)
    assert settings["manipulator"]["inertia"]["links"]["inertia"] == [2e-3, 1.5e-3]
    again = parse_experiment(settings, source="exp.yaml")
    assert again.inertia == exp.inertia
    plain = parse_experiment({"name": "x"})
    assert plain.inertia == MassDescription()
    assert parse_experiment(resolved_settings(plain)).inertia == MassDescription()
    assert "inertia" not in resolved_settings(plain)["mujoco"]["replay_settings"]
