"""Inverse dynamics along a timed trajectory: the efforts including the inertia of links and platform.

The trajectory's points are passed at equal time steps h = T/(P − 1) (T the traversal time), so the
paper's line (equal 1 mm steps) is traversed at constant speed. At every point the model coordinates
come from inverse kinematics (:func:`prrr.sim.model.qpos_from_ik`, angles unwrapped along the path);
velocities and accelerations of every coordinate are second-order finite differences in time
(central inside, one-sided at the two ends, which therefore see the start-up of the motion from the
neighbouring samples only). MuJoCo's ``mj_inverse`` gives M q̈ + c(q, q̇) − τ_passive, and the actuator
efforts are split from the loop-closure forces exactly as in :mod:`prrr.sim.static_check`.

Because q̇ scales as 1/T and q̈ as 1/T², the inertial part of the efforts scales exactly as 1/T² and the
efforts tend to the static ones as T grows (gravity does no work in the plane).
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription
from prrr.core.kinematics import inverse_kinematics
from prrr.errors import ConfigError
from prrr.sim.model import build_model, joint_names, qpos_from_ik
from prrr.sim.settings import DynamicsSettings
from prrr.sim.static_check import check_inputs, efforts_from_actuators, split_efforts

__all__ = ["DynamicEfforts", "TimedStates", "timed_states", "inverse_dynamics"]


class DynamicEfforts(NamedTuple):
    """Actuator efforts along the timed trajectory, inertia included.

    Attributes:
        tau: revolute torques, shape (P, 3) [N·m] (sign convention of :func:`prrr.core.statics.efforts`).
        force: rail forces, shape (P, 3) [N]; zero for legs without an actuated rail.
    """

    tau: np.ndarray
    force: np.ndarray


class TimedStates(NamedTuple):
    """Model states along the timed trajectory.

    Attributes:
        t: times, shape (P,) [s].
        qpos, qvel, qacc: shape (P, nv) each, in :func:`prrr.sim.model.joint_names` order.
    """

    t: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray


def timed_states(manip: Manipulator, poses: np.ndarray, rho: np.ndarray, traversal_time: float) -> TimedStates:
    """Coordinates, velocities and accelerations at equal time steps T/(P − 1).

    Args:
        poses: shape (P, 3) [m, m, rad], P ≥ 4; rho: full rail vectors, shape (P, 3) or (3,) [m].
        traversal_time: T [s].

    Raises:
        ConfigError: fewer than four points, or an unreachable point.
    """
    poses, rho, _ = check_inputs(manip, poses, rho, np.zeros(3))
    n = poses.shape[0]
    if n < 4:
        raise ConfigError(f"inverse dynamics needs at least 4 trajectory points for its differences, got {n}")
    legs = inverse_kinematics(manip, poses, rho)
    if not np.all(legs.ok):
        raise ConfigError(f"inverse dynamics: trajectory points {np.nonzero(~legs.ok)[0].tolist()} are unreachable")
    q = qpos_from_ik(manip, legs, poses, rho)
    angles = [j for j, name in enumerate(joint_names(manip)) if name.startswith(("theta", "beta"))]
    q[:, angles] = np.unwrap(q[:, angles], axis=0)
    h = traversal_time / (n - 1)
    qvel = np.gradient(q, h, axis=0, edge_order=2)
    qacc = np.empty_like(q)
    qacc[1:-1] = (q[2:] - 2.0 * q[1:-1] + q[:-2]) / h**2
    qacc[0] = (2.0 * q[0] - 5.0 * q[1] + 4.0 * q[2] - q[3]) / h**2
    qacc[-1] = (2.0 * q[-1] - 5.0 * q[-2] + 4.0 * q[-3] - q[-4]) / h**2
    return TimedStates(h * np.arange(n), q, qvel, qacc)


def inverse_dynamics(
    manip: Manipulator,
    poses: np.ndarray,
    rho: np.ndarray,
    wrench: np.ndarray,
    settings: DynamicsSettings = DynamicsSettings(),
    inertia: MassDescription = MassDescription(),
) -> DynamicEfforts:
    """Efforts along the timed trajectory from MuJoCo's inverse dynamics and the constraint-force split.

    Args:
        manip: the manipulator.
        poses: shape (P, 3) [m, m, rad], P ≥ 4, passed at equal time steps.
        rho: full rail vectors, shape (P, 3) or (3,) [m].
        wrench: load applied to the platform, shape (P, 3) or (3,) [N, N, N·m].
        settings: :class:`DynamicsSettings`.
        inertia: the masses of the moving parts (the experiment's ``manipulator.inertia``).

    Returns:
        :class:`DynamicEfforts`; NaN where MuJoCo's system is singular to working precision.
    """
    poses, rho, wrench = check_inputs(manip, poses, rho, wrench)
    states = timed_states(manip, poses, rho, settings.traversal_time)
    model = build_model(manip, rho[0], poses[0], inertia)
    data = mujoco.MjData(model)
    e, _, _ = split_efforts(model, data, states.qpos, states.qvel, states.qacc, wrench)
    eff = efforts_from_actuators(manip, e)
    return DynamicEfforts(eff.tau, eff.force)
