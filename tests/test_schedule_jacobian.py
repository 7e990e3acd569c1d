"""The exact derivatives of the fused efforts with inertia (prrr.core.schedule_jacobian), checked a second way.

- the values: those of prrr.core.schedules.schedule_efforts bit for bit (flags, NaN and numbers);
- ∂τ/∂q and ∂f/∂q, q = (ρ_j, ρ̇_j, ρ̈_j) of every redundant rail, against five-point central differences
  of schedule_efforts on random general machines with random masses and motions (hypothesis);
- the leg geometry the constraints read (J_x rows, the links' sine, n·u) against the general model
  (prrr.core.kinematics, prrr.core.singularity), and its ρ-derivatives against finite differences.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ALL_REDUNDANCY, PAPER_WRENCH
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from random_machines import random_machine, random_mass, random_motion

from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassModel
from prrr.core.kinematics import inverse_kinematics
from prrr.core.schedule_jacobian import schedule_jacobian
from prrr.core.schedules import schedule_efforts, timed_path
from prrr.core.singularity import dimensionless_jx

SETTINGS = settings(max_examples=15, deadline=None, derandomize=True)
MOVING = [r for r in ALL_REDUNDANCY if r]
#: Steps of the finite differences in ρ [m], ρ̇ [m/s] and ρ̈ [m/s²].
STEPS = (1e-5, 1e-4, 1e-2)


def _central(fn, x, step):
    """Five-point central difference of ``fn`` at ``x`` along the unit perturbation ``step`` (an array)."""
    return (fn(x - 2 * step) - 8 * fn(x - step) + 8 * fn(x + step) - fn(x + 2 * step)) / 12.0


def _case(seed, redundant, n=2, points=5):
    rng = np.random.default_rng(seed)
    machine = random_machine(rng, redundant, states=points)
    if machine is None:
        return None
    manip, mass, motion = machine.manip, random_mass(rng), random_motion(rng, machine.manip, points)
    fixed = np.where(manip.redundant_mask, 0.0, machine.rho[0])
    path = timed_path(manip, mass, machine.pose, motion.twist, motion.accel, motion.wrench, fixed)
    k = manip.dokr
    rails = machine.rho[:, manip.redundant_index] + rng.normal(0.0, 0.002, (n, points, k))
    rd, rdd = rng.normal(0.0, 0.5, (n, points, k)), rng.normal(0.0, 10.0, (n, points, k))
    return manip, path, (rails, rd, rdd), fixed


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), redundant=st.sampled_from(MOVING))
def test_derivatives_are_finite_differences_of_the_efforts(seed, redundant):
    case = _case(seed, redundant)
    assume(case is not None)
    manip, path, q, _ = case
    jac = schedule_jacobian(manip, path, *q)
    ref = schedule_efforts(manip, path, *q)
    for name in ("tau", "force", "singular", "unreachable", "leg_singular"):
        assert np.array_equal(getattr(jac.efforts, name), getattr(ref, name), equal_nan=True), name
    assert np.all(np.isfinite(ref.tau))  # well-conditioned states: every derivative is checked
    for j in range(manip.dokr):
        for d, h in enumerate(STEPS):
            step = np.zeros((3,) + q[0].shape)
            step[d, ..., j] = h

            def efforts(x):
                e = schedule_efforts(manip, path, *x)
                return np.concatenate([e.tau, e.force], -1)

            fd = _central(efforts, np.stack(q), step) / h
            got = np.concatenate([jac.tau[..., j, d], jac.force[..., j, d]], -1)
            scale = np.max(np.abs(fd), axis=(-2, -1), keepdims=True) + 1e-9
            np.testing.assert_allclose(got / scale, fd / scale, rtol=0, atol=2e-6, err_msg=f"rail {j}, q {d}")


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), redundant=st.sampled_from(MOVING))
def test_leg_geometry_is_the_general_models_with_its_derivatives(seed, redundant):
    case = _case(seed, redundant, n=1)
    assume(case is not None)
    manip, path, q, fixed = case
    jac = schedule_jacobian(manip, path, *q)
    legs = inverse_kinematics(manip, path.pose, manip.full_rho(q[0][0]) + fixed)
    np.testing.assert_allclose(jac.rows[0], dimensionless_jx(manip, legs), rtol=0, atol=1e-12)
    sine = legs.n[..., 0] * np.sin(legs.theta) - legs.n[..., 1] * np.cos(legs.theta)
    np.testing.assert_allclose(jac.link_sine[0], sine, rtol=0, atol=1e-12)
    red = manip.redundant_index
    u = manip.rail_directions[red]
    np.testing.assert_allclose(jac.along_rail[0], np.sum(legs.n[:, red] * u, -1), rtol=0, atol=1e-12)
    h = STEPS[0]
    for j, i in enumerate(red):
        step = np.zeros((3,) + q[0].shape)
        step[0, ..., j] = h

        def geometry(x, i=i, j=j):
            g = schedule_jacobian(manip, path, *x)
            return np.concatenate([g.rows[..., i, :], g.link_sine[..., i : i + 1], g.along_rail[..., j : j + 1]], -1)

        fd = _central(geometry, np.stack(q), step) / h
        got = np.concatenate(
            [jac.rows_rho[..., j, :], jac.link_sine_rho[..., j : j + 1], jac.along_rail_rho[..., j : j + 1]], -1
        )
        np.testing.assert_allclose(got, fd, rtol=0, atol=1e-6 * (np.max(np.abs(fd)) + 1.0))


def test_undefined_points_are_nan_everywhere():
    manip = Manipulator(redundant_legs=(1, 2))
    mass = MassModel.from_material(manip)
    pose = np.array([[0.25, 0.144, 0.0], [9.0, 9.0, 0.0]])  # the second out of reach
    path = timed_path(manip, mass, pose, [0.3, 0.0, 0.0], np.zeros(3), PAPER_WRENCH)
    rails = np.full((2, 2), 0.07)
    jac = schedule_jacobian(manip, path, rails, np.zeros((2, 2)), np.zeros((2, 2)))
    assert list(jac.efforts.unreachable) == [False, True]
    for name in ("tau", "force", "rows", "rows_rho", "link_sine", "link_sine_rho", "along_rail", "along_rail_rho"):
        value = getattr(jac, name)
        assert np.all(np.isnan(value[1])) and np.all(np.isfinite(value[0])), name


def test_no_rail_or_bad_shapes_are_programming_errors():
    rrr = Manipulator()
    path = timed_path(
        rrr, MassModel.from_material(rrr), np.array([[0.25, 0.144, 0.0]]), np.zeros(3), np.zeros(3), PAPER_WRENCH
    )
    with pytest.raises(ValueError, match="no redundant rail"):
        schedule_jacobian(rrr, path, np.zeros((1, 0)), np.zeros((1, 0)), np.zeros((1, 0)))
    one = Manipulator(redundant_legs=(1,))
    path = timed_path(
        one, MassModel.from_material(one), np.array([[0.25, 0.144, 0.0]]), np.zeros(3), np.zeros(3), PAPER_WRENCH
    )
    with pytest.raises(ValueError, match="shape"):
        schedule_jacobian(one, path, np.zeros((1, 2)), np.zeros((1, 2)), np.zeros((1, 2)))
