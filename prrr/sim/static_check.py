"""Actuator efforts from MuJoCo's own equations of motion, solved together with the loop-closure forces.

MuJoCo's equations of motion in joint space (nv coordinates) read

    M q̈ + c(q, q̇) = τ_passive + Sᵀ e + Q_ext + J_eqᵀ λ,

with S the actuator moment arms (``actuator_moment``, nu × nv), e the actuator forces, Q_ext the
generalised load (here the wrench on the platform, mapped by ``mj_applyFT``), J_eq the rows of the
constraint Jacobian ``efc_J`` that belong to the loop-closure equalities and λ their forces. MuJoCo
computes the left side with ``mj_inverse`` (``qfrc_inverse + qfrc_constraint`` = M q̈ + c − τ_passive).
In a closed loop ``qfrc_inverse`` alone is not the actuator effort: MuJoCo's soft constraints would take
part of the load, so the split between e and λ is solved here from

    [Sᵀ | J_eqᵀ] [e; λ] = M q̈ + c − τ_passive − Q_ext,

a square system (nu + rank J_eq = nv; the out-of-plane rows of the ``connect`` equalities vanish
identically for this planar model and are dropped). Statics is q̇ = q̈ = 0: joint damping and armature
drop out, and gravity (along −z) does no work in the plane.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription
from prrr.core.kinematics import inverse_kinematics
from prrr.errors import SimulationError
from prrr.sim.model import actuator_names, build_model, qpos_from_ik

__all__ = ["MjEfforts", "static_efforts", "split_efforts", "check_inputs"]

#: Rows of efc_J with a norm below this fraction of the largest row are identically zero (the
#: out-of-plane components of the planar ``connect`` constraints).
_ZERO_ROW = 1e-12


class MjEfforts(NamedTuple):
    """Actuator efforts recovered from MuJoCo.

    Attributes:
        tau: revolute torques, shape (P, 3) [N·m]; the torque the motor at A_i exerts on the proximal
            link, counter-clockwise positive (as :func:`prrr.core.statics.efforts`).
        force: rail forces along +u_i, shape (P, 3) [N]; zero for legs without an actuated rail.
    """

    tau: np.ndarray
    force: np.ndarray


def check_inputs(
    manip: Manipulator, poses: ArrayLike, rho: ArrayLike, wrench: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Check trajectory inputs and broadcast them to shape (P, 3) each, float64.

    Args:
        poses: shape (P, 3) [m, m, rad], P ≥ 1; rho: full rail vectors, shape (P, 3) or (3,) [m],
            constant in the legs without an actuated rail; wrench: shape (P, 3) or (3,) [N, N, N·m].

    Raises:
        ValueError: a wrong shape, a non-finite value or a moving fixed rail: a programming error, since
            these arrays come from code (a study's checked poses and its rail schedule).
    """
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3 or poses.shape[0] == 0:
        raise ValueError(f"poses must have shape (P, 3) [m, m, rad], got {poses.shape}")
    n = poses.shape[0]
    rho = np.asarray(rho, dtype=float)
    if rho.shape == (3,):
        rho = np.broadcast_to(rho, (n, 3))
    if rho.shape != (n, 3):
        raise ValueError(f"rho must be full rail vectors of shape ({n}, 3) or (3,) [m], got {rho.shape}")
    wrench = np.asarray(wrench, dtype=float)
    if wrench.shape == (3,):
        wrench = np.broadcast_to(wrench, (n, 3))
    if wrench.shape != (n, 3):
        raise ValueError(f"wrench must have shape ({n}, 3) or (3,) [N, N, N·m], got {wrench.shape}")
    for name, arr in (("poses", poses), ("rho", rho), ("wrench", wrench)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite")
    fixed = ~manip.redundant_mask
    if np.any(rho[:, fixed] != rho[0, fixed]):
        raise ValueError(
            f"rail positions of the legs without an actuated rail ({[i + 1 for i in np.nonzero(fixed)[0]]}) "
            "must stay constant along the trajectory (normally 0)"
        )
    return poses, np.array(rho), np.array(wrench)


def _moment(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Dense actuator moment arms, shape (nu, nv), as MuJoCo computed them (mj_transmission)."""
    out = np.zeros((model.nu, model.nv))
    mujoco.mju_sparse2dense(out, data.actuator_moment, data.moment_rownnz, data.moment_rowadr, data.moment_colind)
    return out


def split_efforts(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    qpos: np.ndarray,
    qvel: np.ndarray,
    qacc: np.ndarray,
    wrench: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Actuator forces e and loop forces λ at a batch of states, from MuJoCo's equations of motion.

    Args:
        model, data: a model from :func:`prrr.sim.model.build_model` and a scratch MjData.
        qpos, qvel, qacc: shape (P, nv) each.
        wrench: load applied to the platform at P, shape (P, 3) [N, N, N·m].

    Returns:
        (e, lam, residual): actuator forces in ctrl order, shape (P, nu) [N·m or N]; loop-closure
        forces, shape (P, r) (r non-zero rows of efc_J); and the relative residual of the linear solve,
        shape (P,). Rows where the system is singular to working precision are NaN.
    """
    n, nv, nu = qpos.shape[0], model.nv, model.nu
    body = model.body("platform").id
    A = np.zeros((n, nv, nv))
    b = np.zeros((n, nv))
    nrows = nv - nu
    for k in range(n):  # MuJoCo evaluates one configuration per call
        data.qpos[:] = qpos[k]
        data.qvel[:] = qvel[k]
        data.qacc[:] = qacc[k]
        data.qfrc_applied[:] = 0.0
        data.xfrc_applied[:] = 0.0
        mujoco.mj_inverse(model, data)
        eq = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        J = data.efc_J[: data.nefc * nv].reshape(data.nefc, nv)[eq]
        norms = np.linalg.norm(J, axis=1)
        J = J[norms > _ZERO_ROW * norms.max()]
        if J.shape[0] != nrows:
            raise SimulationError(
                f"expected {nrows} independent loop-closure rows in efc_J, MuJoCo gave {J.shape[0]} "
                f"(nefc={data.nefc}) at point {k}"
            )
        A[k, :, :nu] = _moment(model, data).T
        A[k, :, nu:] = J.T
        load = np.zeros(nv)
        point = data.xpos[body].copy()  # P: the platform frame origin
        force = np.array([wrench[k, 0], wrench[k, 1], 0.0])
        torque = np.array([0.0, 0.0, wrench[k, 2]])
        mujoco.mj_applyFT(model, data, force, torque, point, body, load)
        # qfrc_inverse + qfrc_constraint = M q̈ + c − τ_passive (MuJoCo's inverse dynamics before the
        # soft-constraint model takes its share).
        b[k] = data.qfrc_inverse + data.qfrc_constraint - load
    with np.errstate(all="ignore"):
        cond = np.linalg.cond(A)
    ok = np.isfinite(cond) & (cond < 1e15)
    safe = np.where(ok[:, None, None], A, np.eye(nv))
    x = np.linalg.solve(safe, b[..., None])[..., 0]
    resid = np.linalg.norm(np.einsum("kij,kj->ki", safe, x) - b, axis=1) / np.maximum(
        np.linalg.norm(b, axis=1), np.finfo(float).tiny
    )
    x = np.where(ok[:, None], x, np.nan)
    return x[:, :nu], x[:, nu:], np.where(ok, resid, np.nan)


def efforts_from_actuators(manip: Manipulator, e: np.ndarray) -> MjEfforts:
    """Scatter actuator forces in ctrl order, shape (P, nu), into (tau (P, 3), force (P, 3))."""
    names = actuator_names(manip)
    tau = e[:, :3]
    force = np.zeros((e.shape[0], 3))
    for j, name in enumerate(names[3:], start=3):
        force[:, int(name[-1]) - 1] = e[:, j]
    return MjEfforts(np.array(tau), force)


def static_efforts(
    manip: Manipulator,
    poses: np.ndarray,
    rho: np.ndarray,
    wrench: np.ndarray,
    *,
    inertia: MassDescription = MassDescription(),
) -> MjEfforts:
    """Efforts that hold the platform against the wrench, from MuJoCo's equations at q̇ = q̈ = 0.

    Args:
        manip: the manipulator.
        poses: platform poses, shape (P, 3) [m, m, rad].
        rho: full rail vectors, shape (P, 3) or (3,) [m]; entries of legs without a rail must be
            constant (normally 0).
        wrench: load applied to the platform [F_x, F_y, M_z], shape (P, 3) or (3,) [N, N, N·m].
        inertia: masses of the model (irrelevant to statics; kept to check exactly that).

    Returns:
        :class:`MjEfforts` (tau (P, 3) [N·m], force (P, 3) [N]), same sign convention as
        :func:`prrr.core.statics.efforts`. Unreachable points and points where MuJoCo's system is singular to
        working precision are NaN.

    Raises:
        ValueError: bad shapes or rails (:func:`check_inputs`). SimulationError: the model does not compile.
    """
    poses, rho, wrench = check_inputs(manip, poses, rho, wrench)
    legs = inverse_kinematics(manip, poses, rho)
    ok = legs.ok
    home = int(np.argmax(ok)) if np.any(ok) else 0
    model = build_model(manip, rho[home], poses[home] if np.any(ok) else None, inertia)
    data = mujoco.MjData(model)
    qpos = qpos_from_ik(manip, legs, poses, rho)
    qpos = np.where(ok[:, None], qpos, model.qpos0)
    zeros = np.zeros_like(qpos)
    e, _, _ = split_efforts(model, data, qpos, zeros, zeros, wrench)
    e = np.where(ok[:, None], e, np.nan)
    return efforts_from_actuators(manip, e)
