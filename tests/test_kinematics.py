"""Inverse and forward kinematics: geometry checked from scratch, IK∘FK round trip, batch = scalar."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import ALL_MODES, sample_configs

from prrr.core.geometry import Manipulator
from prrr.core.kinematics import (
    forward_kinematics,
    inverse_kinematics,
    inverse_kinematics_one,
    loop_closure,
    platform_points,
)
from prrr.errors import UnreachablePose

#: Directions of the platform vertices from P at φ = 0: C1 lower left, C2 lower right, C3 top.
VERTEX_ANGLES = np.array([-5.0 * math.pi / 6.0, -math.pi / 6.0, math.pi / 2.0])


def own_platform_points(s: float, pose: np.ndarray) -> np.ndarray:
    """C_i = P + (s/√3)(cos(φ + β_i), sin(φ + β_i)), shape (..., 3, 2)."""
    ang = pose[..., 2, None] + VERTEX_ANGLES
    return pose[..., None, :2] + (s / math.sqrt(3.0)) * np.stack([np.cos(ang), np.sin(ang)], axis=-1)


def wrap(a):
    return np.arctan2(np.sin(a), np.cos(a))


def test_platform_points_by_polar_construction(rng):
    m = Manipulator(platform_side=0.17)
    pose = np.column_stack([rng.uniform(-1, 1, 10), rng.uniform(-1, 1, 10), rng.uniform(-4, 4, 10)])
    C, r = platform_points(m, pose)
    np.testing.assert_allclose(C, own_platform_points(0.17, pose), atol=1e-15)
    np.testing.assert_allclose(r, C - pose[:, None, :2], atol=1e-15)


@pytest.mark.parametrize("mode", ALL_MODES)
@pytest.mark.parametrize("legs", [(), (1, 2, 3), (2,)])
def test_ik_geometry_from_scratch(mode, legs, rng):
    """B_i on the circle of l1 about A_i, C_i at l2 from B_i, C_i where the platform puts it, elbow side."""
    m = Manipulator(proximal=(0.2, 0.22, 0.18), distal=(0.21, 0.19, 0.2), redundant_legs=legs, working_mode=mode)
    cfg = sample_configs(m, rng, 25)
    sol = inverse_kinematics(m, cfg.pose, cfg.rho)
    base = np.array([[0.0, 0.0], [0.5, 0.0], [0.25, 0.25 * math.sqrt(3.0)]])
    alpha = np.array([0.0, 2 * math.pi / 3, 4 * math.pi / 3])
    A = base + cfg.rho[..., None] * np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)
    C = own_platform_points(0.2, cfg.pose)
    np.testing.assert_allclose(sol.A, A, atol=1e-15)
    np.testing.assert_allclose(sol.C, C, atol=1e-15)
    B = A + np.array([0.2, 0.22, 0.18])[:, None] * np.stack([np.cos(sol.theta), np.sin(sol.theta)], axis=-1)
    np.testing.assert_allclose(sol.B, B, atol=1e-15)
    l2 = np.array([0.21, 0.19, 0.2])
    np.testing.assert_allclose(np.linalg.norm(C - B, axis=-1), np.broadcast_to(l2, (25, 3)), rtol=1e-12)
    np.testing.assert_allclose(sol.n, (C - B) / l2[:, None], atol=1e-12)
    np.testing.assert_allclose(sol.distance, np.linalg.norm(C - A, axis=-1), rtol=1e-14)
    np.testing.assert_allclose(sol.r, C - cfg.pose[:, None, :2], atol=1e-15)
    assert np.all(sol.reachable) and np.all(sol.ok)
    assert np.all((sol.theta > -math.pi) & (sol.theta <= math.pi))
    # Working mode: '+' puts B_i on the left of A_i→C_i.
    d, e = C - A, B - A
    side = np.sign(d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0])
    np.testing.assert_array_equal(side, np.broadcast_to(m.elbow_signs, side.shape))
    np.testing.assert_allclose(loop_closure(m, cfg.pose, sol.theta, cfg.rho), 0.0, atol=1e-15)


def test_loop_closure_value(rng):
    """f_i = ½(|C_i − B_i|² − l2²) at arbitrary (non-assembled) joint values."""
    m = Manipulator(proximal=(0.2, 0.25, 0.3), distal=(0.3, 0.2, 0.1))
    pose = np.column_stack([rng.uniform(0, 0.5, 6), rng.uniform(0, 0.4, 6), rng.uniform(-1, 1, 6)])
    theta = rng.uniform(-math.pi, math.pi, (6, 3))
    rho = rng.uniform(0, 0.1, (6, 3))
    base = m.base_points
    u = m.rail_directions
    B = base + rho[..., None] * u + np.array([0.2, 0.25, 0.3])[:, None] * np.stack([np.cos(theta), np.sin(theta)], -1)
    C = own_platform_points(0.2, pose)
    want = 0.5 * (np.sum((C - B) ** 2, axis=-1) - np.array([0.3, 0.2, 0.1]) ** 2)
    np.testing.assert_allclose(loop_closure(m, pose, theta, rho), want, atol=1e-15)


# --------------------------------------------------------------------------------------------------
# IK round trip through FK


def _pose_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """max(|Δx|, |Δy|, |wrapped Δφ|) between pose arrays, shape (...)."""
    dp = np.abs(a[..., :2] - b[..., :2]).max(axis=-1)
    return np.maximum(dp, np.abs(wrap(a[..., 2] - b[..., 2])))


@pytest.mark.parametrize("mode", ALL_MODES)
def test_ik_pose_among_fk_assembly_modes(mode, rng):
    m = Manipulator(working_mode=mode)
    cfg = sample_configs(m, rng, 6)
    modes = forward_kinematics(m, cfg.theta)
    assert len(modes) == 6
    for k, sols in enumerate(modes):
        assert 1 <= sols.shape[0] <= 6 and sols.shape[1] == 3
        # Each FK solution closes all three loops.
        assert np.max(np.abs(loop_closure(m, sols, cfg.theta[k]))) < 1e-12
        assert np.min(_pose_distance(sols, cfg.pose[k])) < 1e-9
        # And is a distinct assembly mode (no duplicates).
        if len(sols) > 1:
            diff = _pose_distance(sols[:, None], sols[None, :]) + np.eye(len(sols))
            assert diff.min() > 1e-7


@pytest.mark.parametrize("legs", [(1,), (1, 2), (1, 2, 3)])
def test_ik_pose_among_fk_assembly_modes_fixed_rails(legs, rng):
    m = Manipulator(redundant_legs=legs, working_mode="+-+")
    cfg = sample_configs(m, rng, 6)
    modes = forward_kinematics(m, cfg.theta, cfg.rho)
    for k, sols in enumerate(modes):
        assert np.min(_pose_distance(sols, cfg.pose[k])) < 1e-9
        assert np.max(np.abs(loop_closure(m, sols, cfg.theta[k], cfg.rho[k]))) < 1e-12


def test_fk_batch_order_and_shape(rng):
    m = Manipulator()
    cfg = sample_configs(m, rng, 6)
    theta = cfg.theta.reshape(2, 3, 3)
    modes = forward_kinematics(m, theta)
    assert len(modes) == 6
    for k in range(6):
        assert np.min(_pose_distance(modes[k], cfg.pose[k])) < 1e-9


# --------------------------------------------------------------------------------------------------
# Batch results equal the scalar function element by element

FIELDS = ("theta", "A", "B", "C", "n", "r", "distance", "reachable")


def _assert_same(batch, scalar, idx):
    for name in FIELDS:
        b = getattr(batch, name)[idx]
        s = getattr(scalar, name)
        assert b.shape == s.shape, name
        np.testing.assert_allclose(b, s, rtol=0, atol=1e-14, err_msg=name)


@pytest.mark.parametrize("shape", [(4,), (2, 3), (1, 2, 2)])
@pytest.mark.parametrize("legs", [(), (2, 3)])
def test_batch_equals_scalar(shape, legs, rng):
    m = Manipulator(redundant_legs=legs, working_mode="-+-")
    n = int(np.prod(shape))
    cfg = sample_configs(m, rng, n)
    pose = cfg.pose.reshape(shape + (3,))
    rho = cfg.rho.reshape(shape + (3,))
    sol = inverse_kinematics(m, pose, rho)
    assert sol.theta.shape == shape + (3,) and sol.B.shape == shape + (3, 2) and sol.ok.shape == shape
    for idx in np.ndindex(*shape):
        _assert_same(sol, inverse_kinematics_one(m, pose[idx], rho[idx]), idx)


def test_batch_broadcasts_pose_against_rho(rng):
    m = Manipulator(redundant_legs=(1, 2, 3))
    cfg = sample_configs(m, rng, 2, spread=0.02)
    pose = cfg.pose[:, None, :]  # (2, 1, 3)
    rho = rng.uniform(0.05, 0.10, size=(1, 3, 3))  # (1, 3, 3)
    sol = inverse_kinematics(m, pose, rho)
    assert sol.theta.shape == (2, 3, 3)
    assert sol.A.shape == sol.B.shape == sol.C.shape == sol.n.shape == sol.r.shape == (2, 3, 3, 2)
    for i, j in np.ndindex(2, 3):
        _assert_same(sol, inverse_kinematics_one(m, pose[i, 0], rho[0, j]), (i, j))
    # One pose against many rail vectors, and no rho at all (the 3-RRR base).
    sol1 = inverse_kinematics(m, cfg.pose[0], rho[0])
    assert sol1.theta.shape == (3, 3)
    for j in range(3):
        _assert_same(sol1, inverse_kinematics_one(m, cfg.pose[0], rho[0, j]), j)
    rrr = Manipulator()
    sol0 = inverse_kinematics(rrr, cfg.pose)
    for i in range(2):
        _assert_same(sol0, inverse_kinematics_one(rrr, cfg.pose[i], np.zeros(3)), i)


# --------------------------------------------------------------------------------------------------
# Unreachable poses


def test_unreachable_names_leg_and_distance(paper_manip):
    # Far below the base: C3 = (0.25, −0.2 + s/√3) is out of reach of O3 = (0.25, 0.25√3); legs 1, 2 reach.
    pose = np.array([0.25, -0.2, 0.0])
    want = math.hypot(0.0, 0.25 * math.sqrt(3.0) - (-0.2 + 0.2 / math.sqrt(3.0)))
    assert want > 0.4
    with pytest.raises(UnreachablePose) as info:
        inverse_kinematics_one(paper_manip, pose)
    e = info.value
    assert e.leg == 3
    assert e.distance == pytest.approx(want, rel=1e-12)
    assert e.reach == pytest.approx((0.0, 0.4))
    msg = str(e)
    assert "leg 3" in msg and f"{want:.6g}" in msg and "0.4" in msg
    sol = inverse_kinematics(paper_manip, pose)
    np.testing.assert_array_equal(sol.reachable, [True, True, False])
    assert not sol.ok
    assert np.isnan(sol.theta[2]) and np.all(np.isnan(sol.B[2])) and np.all(np.isnan(sol.n[2]))
    assert np.all(np.isfinite(sol.theta[:2]))


def test_unreachable_too_close():
    # |l1 − l2| = 0.2 m: a platform joint closer than that to A_i cannot be reached.
    m = Manipulator(proximal=0.3, distal=0.1)
    c1 = m.platform_points[0]
    pose = np.array([0.05 - c1[0], 0.05 - c1[1], 0.0])  # C1 = (0.05, 0.05)
    with pytest.raises(UnreachablePose) as info:
        inverse_kinematics_one(m, pose)
    assert info.value.leg == 1
    assert info.value.distance == pytest.approx(math.hypot(0.05, 0.05), rel=1e-12)
    assert info.value.reach == pytest.approx((0.2, 0.4))
    assert "leg 1" in str(info.value) and f"{math.hypot(0.05, 0.05):.6g}" in str(info.value)


def test_scalar_rejects_batch():
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        inverse_kinematics_one(Manipulator(), np.zeros((2, 3)))


def test_rails_outside_the_limits_are_geometry_not_an_error():
    """rail_limits bind the optimisers (and the MuJoCo rail servos), not the analysis: a rail position
    outside them, on either side, is the same geometry A_i = O_i + rho_i u_i, solved and not refused."""
    from prrr.core.jacobians import jacobians
    from prrr.core.statics import efforts

    m = Manipulator(redundant_legs=[1, 2, 3])  # limits (0.05, 0.10) m on every rail
    pose = np.array([0.25, 0.144, 0.0])
    for rho in ([-0.02, 0.0, 0.03], [0.13, 0.11, 0.2]):
        assert np.any((np.array(rho) < m.rho_lower) | (np.array(rho) > m.rho_upper))
        sol = inverse_kinematics(m, pose, np.array(rho))
        assert sol.ok
        # A_i by hand: O1 = (0, 0) along 0°, O2 = (S, 0) along 120°, O3 = (S/2, S√3/2) along 240°.
        S = m.base_side
        own_A = [
            (rho[0], 0.0),
            (S - rho[1] / 2, rho[1] * math.sqrt(3) / 2),
            (S / 2 - rho[2] / 2, S * math.sqrt(3) / 2 - rho[2] * math.sqrt(3) / 2),
        ]
        np.testing.assert_allclose(sol.A, own_A, atol=1e-15)
        np.testing.assert_allclose(np.linalg.norm(sol.B - sol.A, axis=-1), m.l1, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(sol.C - sol.B, axis=-1), m.l2, atol=1e-12)
        assert np.all(np.isfinite(efforts(m, sol, [-46.46, 0.0, 0.0]).tau)) and np.all(np.isfinite(jacobians(m, sol).J))
    # Said where a user looks: the function's docstring and the docs' page on the analysis functions.
    page = (Path(__file__).resolve().parent.parent / "docs" / "tutorials" / "python.md").read_text(encoding="utf-8")
    assert "rail_limits` bind only the optimisers" in page
    assert "inside the manipulator's ``rail_limits`` or not" in inverse_kinematics.__doc__
