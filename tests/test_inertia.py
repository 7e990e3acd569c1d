"""The mass model: checked fields with key paths, and the material constructor against the MuJoCo model's masses.

``MassModel.from_material`` must give, bit for bit, the masses, centres of mass and z-inertias that MuJoCo's
model is built from (the inertials of ``prrr.sim.model.build_spec``'s bodies, read back from the spec), for the
shorthand platform, a general triangle and a collinear one, and for any material.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription, MassModel, Material
from prrr.core.validate import Context, build
from prrr.errors import ConfigError
from prrr.sim.model import build_spec

PLATFORMS = {
    "shorthand": Manipulator(proximal=[0.2, 0.25, 0.18], distal=[0.21, 0.19, 0.2]),
    "triangle": Manipulator(platform_points=[[-0.1, -0.03], [0.12, -0.05], [0.01, 0.09]], proximal=0.23),
    "collinear": Manipulator(platform_points=[[-0.1, 0.0], [0.05, 0.0], [0.12, 0.0]]),
}
MATERIALS = {
    "default": {},
    "steel": {"density": 7850.0, "link_width": 0.015, "link_thickness": 0.008, "platform_thickness": 0.004},
    "heavy carriages": {"slider_mass": 1.3, "slider_size": 0.05, "armature": 2.5e-4},
}


def valid() -> dict:
    return {
        "proximal_mass": 0.1,
        "proximal_com": [0.1, 0.0],
        "proximal_inertia": 1e-3,
        "distal_mass": [0.1, 0.2, 0.3],
        "distal_com": [[0.1, 0.0], [0.1, 0.01], [0.09, -0.02]],
        "distal_inertia": 2e-3,
        "platform_mass": 0.5,
        "platform_com": [0.0, 0.01],
        "platform_inertia": 3e-3,
    }


@pytest.mark.parametrize("platform", list(PLATFORMS))
@pytest.mark.parametrize("material", list(MATERIALS))
def test_from_material_is_the_mujoco_models_inertia_bit_for_bit(platform, material):
    manip = PLATFORMS[platform].replace(redundant_legs=(1, 2, 3))
    mat = Material(**MATERIALS[material])
    spec = build_spec(manip, inertia=MassDescription(mat))
    mass = MassModel.from_material(manip, mat)
    for i in range(3):
        for part in ("proximal", "distal"):
            body = spec.body(f"{part}{i + 1}")
            assert getattr(mass, f"{part}_mass")[i] == body.mass
            assert getattr(mass, f"{part}_inertia")[i] == body.inertia[2]
            assert np.array_equal(getattr(mass, f"{part}_com")[i], body.ipos[:2]) and body.ipos[2] == 0.0
        assert mass.carriage_mass[i] == spec.body(f"slider{i + 1}").mass
        for joint in (f"theta{i + 1}", f"rho{i + 1}"):
            assert spec.joint(joint).armature == mat.armature == mass.hinge_armature[i] == mass.rail_armature[i]
    plate = spec.body("platform")
    izz = plate.fullinertia[2] if np.any(plate.fullinertia[3:]) else plate.inertia[2]
    assert mass.platform_mass == plate.mass and mass.platform_inertia == izz
    assert np.array_equal(mass.platform_com, plate.ipos[:2]) and plate.ipos[2] == 0.0


def test_plate_inertia_by_hand():
    """Independent of the code: a uniform triangle's polar moment about its centroid is m(a² + b² + c²)/36."""
    manip = PLATFORMS["triangle"]
    mass = MassModel.from_material(manip)
    c = manip.platform_points
    sides2 = sum(float(np.sum((c[i] - c[(i + 1) % 3]) ** 2)) for i in range(3))
    (ax, ay), (bx, by) = c[1] - c[0], c[2] - c[0]
    area = 0.5 * abs(ax * by - ay * bx)
    assert math.isclose(mass.platform_mass, 2700.0 * 0.01 * area, rel_tol=1e-14)
    assert math.isclose(mass.platform_inertia, mass.platform_mass * sides2 / 36.0, rel_tol=1e-13)
    np.testing.assert_allclose(mass.platform_com, c.mean(axis=0), rtol=0, atol=1e-16)
    bar = MassModel.from_material(Manipulator(proximal=0.3))  # a bar: m(l² + w²)/12 about its middle
    m = 2700.0 * 0.3 * 0.02 * 0.01
    assert math.isclose(bar.proximal_inertia[0], m * (0.3**2 + 0.02**2) / 12.0, rel_tol=1e-14)


def test_material_defaults_are_the_documented_ones():
    """Aluminium bars of 20 mm x 10 mm, a 10 mm plate, 0.2 kg carriages of 30 mm, no armature."""
    assert dataclasses.asdict(Material()) == {
        "density": 2700.0,
        "link_width": 0.02,
        "link_thickness": 0.01,
        "platform_thickness": 0.01,
        "slider_mass": 0.2,
        "slider_size": 0.03,
        "armature": 0.0,
    }


def test_broadcast_and_equality():
    mass = MassModel(**valid())
    assert mass.proximal_mass.shape == (3,) and np.all(mass.proximal_mass == 0.1)
    assert mass.proximal_com.shape == (3, 2) and np.array_equal(mass.proximal_com[2], [0.1, 0.0])
    assert np.array_equal(mass.distal_mass, [0.1, 0.2, 0.3])
    assert mass == MassModel(**valid()) and hash(mass) == hash(MassModel(**valid()))
    assert mass != MassModel(**(valid() | {"platform_mass": 0.6}))
    with pytest.raises(ValueError):
        mass.distal_mass[0] = 1.0  # read-only
    assert np.all(mass.carriage_mass == 0.2) and np.all(mass.hinge_armature == 0.0)


@pytest.mark.parametrize(
    ("key", "value", "path"),
    [
        ("proximal_mass", -0.1, "proximal_mass"),
        ("proximal_mass", 0.0, "proximal_mass"),
        ("distal_mass", [0.1, 0.0, 0.3], "distal_mass[1]"),
        ("distal_mass", [0.1, 0.2], "distal_mass"),
        ("distal_inertia", math.nan, "distal_inertia"),
        ("proximal_inertia", [1e-3, 1e-3, 0.0], "proximal_inertia[2]"),
        ("platform_mass", 0.0, "platform_mass"),
        ("platform_mass", math.inf, "platform_mass"),
        ("platform_inertia", -1.0, "platform_inertia"),
        ("platform_com", [0.0, math.nan], "platform_com[1]"),
        ("platform_com", [0.0], "platform_com"),
        ("distal_com", [[0.1, 0.0], [0.1, math.inf], [0.1, 0.0]], "distal_com[1][1]"),
        ("distal_com", "middle", "distal_com"),
        ("carriage_mass", [0.2, 0.2, -0.2], "carriage_mass[2]"),
        ("carriage_mass", 0.0, "carriage_mass"),
        ("hinge_armature", -1e-4, "hinge_armature"),
        ("rail_armature", [0.0, math.nan, 0.0], "rail_armature[1]"),
        ("platform_mass", "heavy", "platform_mass"),
    ],
)
def test_bad_values_name_their_key_path(key, value, path):
    with pytest.raises(ConfigError) as err:
        MassModel(**(valid() | {key: value}))
    assert err.value.key == path, str(err.value)
    # A loader puts its file and section in front.
    with pytest.raises(ConfigError) as err:
        build(Context("exp.yaml", "manipulator.inertia"), MassModel, **(valid() | {key: value}))
    assert str(err.value).startswith(f"exp.yaml: manipulator.inertia.{path}: "), str(err.value)


def test_zero_armature_is_allowed():
    mass = MassModel(**(valid() | {"hinge_armature": 0.0, "rail_armature": [0.0, 0.1, 0.0]}))
    assert np.array_equal(mass.rail_armature, [0.0, 0.1, 0.0])


@pytest.mark.parametrize(
    ("key", "value"),
    [("density", 0.0), ("link_width", -0.02), ("slider_mass", math.nan), ("armature", -1.0), ("slider_size", "big")],
)
def test_bad_material(key, value):
    with pytest.raises(ConfigError) as err:
        Material(**{key: value})
    assert err.value.key == key
