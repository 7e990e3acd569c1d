"""Inverse dynamics along a timed trajectory: the efforts including the inertia of links and platform.

The trajectory's points are passed at the times of its motion (``trajectory.timing``,
:func:`prrr.core.timing.motion`): where they are equally spaced by construction (a constant profile on one
segment, such as the paper's line) at the step h = T/(P − 1), T the traversal time. At every point the model coordinates
come from inverse kinematics (:func:`prrr.sim.model.qpos_from_ik`, angles unwrapped along the path);
velocities and accelerations of every coordinate are second-order finite differences in time
(central inside, one-sided at the two ends, which therefore see the start-up of the motion from the
neighbouring samples only; on unequal steps, the same stencils of the interpolating polynomials).
MuJoCo's ``mj_inverse`` gives M q̈ + c(q, q̇) − τ_passive, and the actuator
efforts are split from the loop-closure forces exactly as in :mod:`prrr.sim.static_check`.

Because q̇ scales as 1/T and q̈ as 1/T² for a given profile, the inertial part of the efforts scales exactly
as 1/T² and the efforts tend to the static ones as T grows (gravity does no work in the plane).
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

__all__ = ["DynamicEfforts", "TimedStates", "equal_steps", "timed_states", "inverse_dynamics"]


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


def equal_steps(duration: float, count: int) -> tuple[np.ndarray, float]:
    """The times t = h·k of ``count`` samples over ``duration`` T [s] (the last exactly T) and their step
    h = T/(count − 1) [s]: the motion of a constant profile on one segment."""
    h = duration / (count - 1)
    t = h * np.arange(count)
    t[-1] = duration
    return t, h


def _second_difference(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """q̈ at unequal times ``t`` (P,) of samples ``q`` (P, n): the second derivative of the parabola through
    three neighbours inside, of the cubic through the first and the last four at the ends."""
    out = np.empty_like(q)
    h0, h1 = np.diff(t)[:-1, None], np.diff(t)[1:, None]
    out[1:-1] = 2.0 * ((q[2:] - q[1:-1]) / h1 - (q[1:-1] - q[:-2]) / h0) / (h0 + h1)
    for end, idx in ((0, [0, 1, 2, 3]), (-1, [-1, -2, -3, -4])):
        x = t[idx] - t[idx[0]]
        vander = np.vander(x, 4, increasing=True).T  # rows: Σ w_j x_j^m = d²/dx² x^m at 0
        w = np.linalg.solve(vander, np.array([0.0, 0.0, 2.0, 0.0]))
        out[end] = w @ q[idx]
    return out


def timed_states(
    manip: Manipulator, poses: np.ndarray, rho: np.ndarray, t: np.ndarray, step: float | None = None
) -> TimedStates:
    """Coordinates, velocities and accelerations at the samples' times.

    Args:
        poses: shape (P, 3) [m, m, rad], P ≥ 4; rho: full rail vectors, shape (P, 3) or (3,) [m].
        t: the samples' times, shape (P,) [s], strictly increasing (:attr:`prrr.core.timing.Motion.t`).
        step: their common step h [s] where they are equally spaced by construction
            (:attr:`prrr.core.timing.Motion.step`, :func:`equal_steps`): the equal-step differences with h.

    Raises:
        ConfigError: fewer than four points, or an unreachable point.
        ValueError: times of another shape than (P,), or not increasing.
    """
    poses, rho, _ = check_inputs(manip, poses, rho, np.zeros(3))
    n = poses.shape[0]
    if n < 4:
        raise ConfigError(f"inverse dynamics needs at least 4 trajectory points for its differences, got {n}")
    t = np.asarray(t, dtype=float)
    if t.shape != (n,) or not np.all(np.diff(t) > 0):
        raise ValueError(f"expected increasing times of shape ({n},) [s], got shape {t.shape}")
    legs = inverse_kinematics(manip, poses, rho)
    if not np.all(legs.ok):
        raise ConfigError(f"inverse dynamics: trajectory points {np.nonzero(~legs.ok)[0].tolist()} are unreachable")
    q = qpos_from_ik(manip, legs, poses, rho)
    angles = [j for j, name in enumerate(joint_names(manip)) if name.startswith(("theta", "beta"))]
    q[:, angles] = np.unwrap(q[:, angles], axis=0)
    if step is None:
        return TimedStates(t, q, np.gradient(q, t, axis=0, edge_order=2), _second_difference(t, q))
    h = step
    qvel = np.gradient(q, h, axis=0, edge_order=2)
    qacc = np.empty_like(q)
    qacc[1:-1] = (q[2:] - 2.0 * q[1:-1] + q[:-2]) / h**2
    qacc[0] = (2.0 * q[0] - 5.0 * q[1] + 4.0 * q[2] - q[3]) / h**2
    qacc[-1] = (2.0 * q[-1] - 5.0 * q[-2] + 4.0 * q[-3] - q[-4]) / h**2
    return TimedStates(t, q, qvel, qacc)


def inverse_dynamics(
    manip: Manipulator,
    poses: np.ndarray,
    rho: np.ndarray,
    wrench: np.ndarray,
    t: np.ndarray,
    step: float | None = None,
    settings: DynamicsSettings = DynamicsSettings(),
    inertia: MassDescription = MassDescription(),
) -> DynamicEfforts:
    """Efforts along the timed trajectory from MuJoCo's inverse dynamics and the constraint-force split.

    Args:
        manip: the manipulator.
        poses: shape (P, 3) [m, m, rad], P ≥ 4.
        rho: full rail vectors, shape (P, 3) or (3,) [m].
        wrench: load applied to the platform, shape (P, 3) or (3,) [N, N, N·m].
        t, step: the samples' times (P,) [s] and their equal step or None (:func:`timed_states`).
        settings: :class:`DynamicsSettings`.
        inertia: the masses of the moving parts (the experiment's ``manipulator.inertia``).

    Returns:
        :class:`DynamicEfforts`; NaN where MuJoCo's system is singular to working precision.
    """
    poses, rho, wrench = check_inputs(manip, poses, rho, wrench)
    states = timed_states(manip, poses, rho, t, step)
    model = build_model(manip, rho[0], poses[0], inertia)
    data = mujoco.MjData(model)
    e, _, _ = split_efforts(model, data, states.qpos, states.qvel, states.qacc, wrench)
    eff = efforts_from_actuators(manip, e)
    return DynamicEfforts(eff.tau, eff.force)
