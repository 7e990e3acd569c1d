"""MuJoCo's equations of motion at rest reproduce the analytic efforts on the paper line (to STATIC_TOL)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import PAPER_LINE, PAPER_WRENCH

from prrr.core.inertia import MassDescription, Material
from prrr.core.kinematics import inverse_kinematics
from prrr.core.singularity import indicators
from prrr.core.statics import efforts
from prrr.errors import ConfigError
from prrr.sim.model import PAPER_VARIANTS, build_model, paper_manipulator, qpos_from_ik
from prrr.sim.settings import STATIC_TOL
from prrr.sim.static_check import split_efforts, static_efforts


def _rails(manip, seed):
    rng = np.random.default_rng(seed)
    return manip.full_rho(rng.uniform(0.05, 0.10, (PAPER_LINE.shape[0], manip.dokr)))


def _check(manip, poses, rho, wrench):
    mj = static_efforts(manip, poses, rho, wrench)
    an = efforts(manip, inverse_kinematics(manip, poses, rho), wrench)
    assert not np.any(an.singular)
    err_tau = np.abs(mj.tau - an.tau) / np.maximum(1.0, np.abs(an.tau))
    err_f = np.abs(mj.force - an.force) / np.maximum(1.0, np.abs(an.force))
    return mj, an, float(np.max(err_tau)), float(np.max(err_f))


@pytest.mark.parametrize("stem", list(PAPER_VARIANTS))
def test_static_efforts_match_analytic_on_the_paper_line(stem):
    """Seeded random rails per point, and rails fixed at 0.05, 0.075 and 0.10 m (all near-singular somewhere)."""
    manip = paper_manipulator(PAPER_VARIANTS[stem])
    rails = [_rails(manip, seed=len(stem) + manip.dokr)]
    rails += [manip.full_rho(np.full((PAPER_LINE.shape[0], manip.dokr), r)) for r in (0.05, 0.075, 0.10)]
    worst_cond = 0.0
    for rho in rails:
        mj, an, err_tau, err_f = _check(manip, PAPER_LINE, rho, PAPER_WRENCH)
        assert err_tau <= STATIC_TOL, f"{stem}: max |tau_mj - tau| / max(1, |tau|) = {err_tau:.3g}"
        assert err_f <= STATIC_TOL, f"{stem}: max |f_mj - f| / max(1, |f|) = {err_f:.3g}"
        assert np.all(mj.force[:, ~manip.redundant_mask] == 0.0)
        worst_cond = max(worst_cond, float(np.max(indicators(manip, inverse_kinematics(manip, PAPER_LINE, rho)).cond)))
    # The check reaches into the near-singular region (not only easy points).
    assert worst_cond > 100.0


def test_3rrr_singular_region_at_fine_steps():
    """Points 0.1 mm apart around x = 0.405 m, where the 3-RRR torques blow up."""
    manip = paper_manipulator(())
    x = 0.4045 + 1e-4 * np.arange(11)
    poses = np.stack([x, np.full_like(x, 0.144), np.zeros_like(x)], axis=-1)
    mj, an, err_tau, _ = _check(manip, poses, np.zeros(3), PAPER_WRENCH)
    assert np.max(np.abs(an.tau)) > 1e3
    assert err_tau <= STATIC_TOL


def test_random_wrenches_and_poses():
    """Forces in any direction and pure moments: the sign convention and the moment arm about P."""
    rng = np.random.default_rng(7)
    for legs in PAPER_VARIANTS.values():
        manip = paper_manipulator(legs)
        poses = np.column_stack([rng.uniform(0.22, 0.30, 40), rng.uniform(0.12, 0.18, 40), rng.uniform(-0.2, 0.2, 40)])
        rho = manip.full_rho(rng.uniform(0.05, 0.10, (40, manip.dokr)))
        wrench = rng.normal(0.0, [30.0, 30.0, 3.0], (40, 3))
        _, _, err_tau, err_f = _check(manip, poses, rho, wrench)
        assert err_tau <= STATIC_TOL and err_f <= STATIC_TOL


def test_result_does_not_depend_on_inertia_and_qfrc_inverse_alone_is_not_it():
    manip = paper_manipulator((1, 2, 3))
    rho = _rails(manip, 3)[:20]
    a = static_efforts(manip, PAPER_LINE[:20], rho, PAPER_WRENCH)
    heavy = MassDescription(Material(density=8000.0, slider_mass=3.0, armature=0.5))
    b = static_efforts(manip, PAPER_LINE[:20], rho, PAPER_WRENCH, inertia=heavy)
    np.testing.assert_allclose(a.tau, b.tau, rtol=1e-10, atol=1e-10)
    # MuJoCo's qfrc_inverse at rest, with the load as xfrc_applied, says ~nothing about the actuators:
    # the soft loop constraints carry the load in the inverse model. The split is what recovers it.
    model = build_model(manip, rho[0], PAPER_LINE[0])
    data = mujoco.MjData(model)
    legs = inverse_kinematics(manip, PAPER_LINE[:1], rho[:1])
    data.qpos[:] = qpos_from_ik(manip, legs, PAPER_LINE[:1], rho[:1])[0]
    data.xfrc_applied[model.body("platform").id, :3] = PAPER_WRENCH
    mujoco.mj_inverse(model, data)
    naive = data.qfrc_inverse[[model.joint(f"theta{i}").dofadr[0] for i in (1, 2, 3)]]
    assert np.max(np.abs(naive)) < 1e-6 < np.max(np.abs(a.tau[0]))
    # The split solves its linear system exactly.
    zeros = np.zeros((1, model.nv))
    _, lam, resid = split_efforts(model, data, data.qpos[None].copy(), zeros, zeros, PAPER_WRENCH[None])
    assert resid[0] < 1e-12 and lam.shape == (1, 6)


def test_bad_inputs():
    manip = paper_manipulator((1,))
    # Arrays handed by code: a wrong one is a programming error (ValueError), not the user's (ConfigError).
    with pytest.raises(ValueError, match="shape") as info:
        static_efforts(manip, PAPER_LINE[:, :2], np.zeros(3), PAPER_WRENCH)
    assert not isinstance(info.value, ConfigError)
    rho = manip.full_rho(np.full((3, 1), 0.07))
    rho[1, 1] = 0.01  # a leg without an actuated rail may not move
    with pytest.raises(ValueError, match="constant") as info:
        static_efforts(manip, PAPER_LINE[:3], rho, PAPER_WRENCH)
    assert not isinstance(info.value, ConfigError)
    with pytest.raises(ValueError, match="wrench must be finite") as info:
        static_efforts(manip, PAPER_LINE[:3], np.zeros(3), [np.nan, 0.0, 0.0])
    assert not isinstance(info.value, ConfigError)
    # Unreachable points come back as NaN, not as numbers.
    poses = PAPER_LINE[:3].copy()
    poses[1] = [2.0, 2.0, 0.0]
    out = static_efforts(manip, poses, manip.full_rho(np.full((3, 1), 0.07)), PAPER_WRENCH)
    assert np.all(np.isnan(out.tau[1])) and np.all(np.isfinite(out.tau[[0, 2]]))
