"""MuJoCo models of the 3-RRR and 3-PRRR, built with ``mujoco.MjSpec`` (no XML strings).

Structure (every body moves in the xy plane; all hinge axes are +z):

- ``slider{i}`` (redundant legs only): a body at O_i with a slide joint ``rho{i}`` along the rail
  direction u_i, so that its coordinate is ρ_i [m] and A_i = O_i + ρ_i·u_i.
- ``proximal{i}``: at A_i (on the slider, or fixed at O_i + ρ_i·u_i for a leg without a rail), hinge
  ``theta{i}`` whose coordinate is the actuated angle θ_i [rad] measured from the x axis (the link lies
  along the body's +x axis at θ_i = 0).
- ``distal{i}``: at B_i = (l1_i, 0, 0) in the proximal frame, passive hinge ``beta{i}`` whose coordinate
  is the relative angle between distal and proximal link [rad]; site ``distal{i}_end`` at (l2_i, 0, 0).
- ``platform``: its own body with planar joints ``platform_x``, ``platform_y`` (slides) and
  ``platform_phi`` (hinge z), so its coordinates are the pose (x [m], y [m], φ [rad]) exactly. Its
  centre of mass is the description's (:meth:`prrr.core.inertia.MassDescription.bodies`): by default the plate's,
  P for the equilateral shorthand, the triangle's centroid otherwise; loads are applied about P (:func:`platform_load`).
  Sites ``platform_C{i}`` at the vertices C_i.
- One ``connect`` equality per leg between ``distal{i}_end`` (site1, the distal link end) and
  ``platform_C{i}`` (site2, the platform vertex) closes the loop. Sites are used rather than bodies so
  that the anchors do not depend on the reference configuration qpos0.
- Actuators: position servos ``motor{i}`` on ``theta{i}`` (torque [N·m]) and ``rail{i}`` on ``rho{i}``
  (force [N]), in that order (motors 1..3, then rails of the redundant legs in leg order).
- Geoms only draw (no contacts, no mass): ``rail{i}_drawing`` in the world body, ``slider{i}_drawing``,
  ``proximal{i}_drawing``, ``distal{i}_drawing`` on their bodies and ``platform_edge{k}`` (C_k to C_k+1).
  :func:`drawings` lists them with their part and leg, :func:`leg_bodies` gives each leg's body ids, so
  that a caller addresses parts through MuJoCo's name tables rather than by parsing names.

The planar constraint is built into the joints (nothing can leave the plane), so gravity along −z does no
work and never reaches the actuators; it is kept at the default −9.81 m/s² along z so that the models
behave like a table-top mechanism. qpos order: per leg (rho_i if redundant, theta_i, beta_i), then
(platform_x, platform_y, platform_phi); see :func:`joint_names`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import mujoco
import numpy as np

from prrr.core import paper
from prrr.core.geometry import Manipulator
from prrr.core.inertia import Bodies, Body, MassDescription
from prrr.core.kinematics import LegSolution, inverse_kinematics
from prrr.errors import ConfigError, SimulationError
from prrr.sim.settings import DEFAULT_TIMESTEP, RAIL_KP, RAIL_KV, SERVO_KP, SERVO_KV

__all__ = [
    "PAPER_HOME_POSE",
    "PAPER_VARIANTS",
    "build_spec",
    "build_model",
    "write_paper_models",
    "write_models",
    "joint_names",
    "actuator_names",
    "default_rho",
    "qpos_from_ik",
    "paper_manipulator",
    "platform_load",
    "PARTS",
    "Drawing",
    "drawing_name",
    "drawings",
    "LegBodies",
    "leg_bodies",
]

#: First pose of the paper's line, (x [m], y [m], φ [rad]): the models' ``home`` keyframe.
PAPER_HOME_POSE = np.array(paper.HOME_POSE)

#: The paper's four manipulators: file stem (``3rrr``, ``1dokr``, ...) -> redundant legs.
PAPER_VARIANTS: dict[str, tuple[int, ...]] = {
    name.lower().replace("-", ""): legs for name, legs in paper.VARIANTS.items()
}

_Z = np.array([0.0, 0.0, 1.0])


def paper_manipulator(redundant_legs: Iterable[int] = ()) -> Manipulator:
    """The paper's manipulator (:mod:`prrr.core.paper`) with the given redundant legs."""
    return Manipulator(redundant_legs=tuple(redundant_legs))


def default_rho(manip: Manipulator) -> np.ndarray:
    """Full rail vector with every redundant rail at the middle of its limits, zeros elsewhere, shape (3,) [m]."""
    mid = 0.5 * (manip.rho_lower + manip.rho_upper)
    return np.where(manip.redundant_mask, mid, 0.0)


def joint_names(manip: Manipulator) -> list[str]:
    """Joint names in qpos (= qvel) order; every joint has one coordinate."""
    names: list[str] = []
    for i in range(1, 4):
        if i in manip.redundant_legs:
            names.append(f"rho{i}")
        names += [f"theta{i}", f"beta{i}"]
    return names + ["platform_x", "platform_y", "platform_phi"]


def actuator_names(manip: Manipulator) -> list[str]:
    """Actuator names in ctrl order: ``motor1..3`` then ``rail{i}`` for the redundant legs."""
    return [f"motor{i}" for i in range(1, 4)] + [f"rail{i}" for i in manip.redundant_legs]


#: The parts a model draws, one geom each (per leg, or per platform edge).
PARTS = ("rail", "slider", "proximal", "distal", "platform")


class Drawing(NamedTuple):
    """One geom of a :func:`build_spec` model (every geom only draws).

    Attributes:
        name: the geom's name, for ``spec.geom(name)`` or ``model.geom(name).id``.
        part: what it draws, one of :data:`PARTS`.
        leg: the leg it belongs to, 1..3; ``None`` for an edge of the platform.
    """

    name: str
    part: str
    leg: int | None


def drawing_name(part: str, number: int) -> str:
    """Name of the geom drawing ``part`` (:data:`PARTS`) of leg ``number``, or platform edge ``number`` (C_k→C_k+1)."""
    if part not in PARTS:
        raise ValueError(f"part must be one of {PARTS}, got {part!r}")
    return f"platform_edge{number}" if part == "platform" else f"{part}{number}_drawing"


def drawings(manip: Manipulator) -> list[Drawing]:
    """Every geom of the compiled model of ``manip``, in its geom order (the world's rails, then body by body)."""
    out = [Drawing(drawing_name("rail", leg), "rail", leg) for leg in (1, 2, 3)]
    for leg in (1, 2, 3):
        parts = ("slider", "proximal", "distal") if leg in manip.redundant_legs else ("proximal", "distal")
        out += [Drawing(drawing_name(part, leg), part, leg) for part in parts]
    return out + [Drawing(drawing_name("platform", k), "platform", None) for k in (1, 2, 3)]


class LegBodies(NamedTuple):
    """MuJoCo body ids of one leg in a compiled :func:`build_spec` model (for ``data.xpos[id]`` and the like).

    Attributes:
        slider: the rail carriage, or -1 for a leg without an actuated rail.
        proximal: the proximal link (its frame origin is A_i).
        distal: the distal link (its frame origin is B_i).
    """

    slider: int
    proximal: int
    distal: int


def leg_bodies(model: mujoco.MjModel) -> tuple[LegBodies, LegBodies, LegBodies]:
    """Body ids of legs 1, 2, 3, looked up by name in MuJoCo's own tables (``mj_name2id``)."""

    def body(name: str) -> int:
        return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name))

    a, b, c = (LegBodies(body(f"slider{leg}"), body(f"proximal{leg}"), body(f"distal{leg}")) for leg in (1, 2, 3))
    return a, b, c


def qpos_from_ik(manip: Manipulator, legs: LegSolution, pose: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """Model coordinates of an inverse-kinematic configuration, in :func:`joint_names` order.

    Args:
        legs: inverse-kinematic solution with batch shape (...).
        pose: platform poses, shape (..., 3) [m, m, rad].
        rho: full rail vectors, shape (..., 3) [m].

    Returns:
        qpos, shape (..., nq) with nq = 9 + dokr.
    """
    pose = np.asarray(pose, dtype=float)
    rho = np.asarray(rho, dtype=float)
    batch = legs.theta.shape[:-1]
    pose = np.broadcast_to(pose, batch + (3,))
    rho = np.broadcast_to(rho, batch + (3,))
    distal_dir = np.arctan2(legs.n[..., 1], legs.n[..., 0])
    beta = distal_dir - legs.theta
    beta = np.arctan2(np.sin(beta), np.cos(beta))
    cols = []
    for i in range(3):
        if i + 1 in manip.redundant_legs:
            cols.append(rho[..., i])
        cols += [legs.theta[..., i], beta[..., i]]
    cols += [pose[..., 0], pose[..., 1], pose[..., 2]]
    return np.stack(cols, axis=-1)


def platform_load(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    wrench: np.ndarray,
    body: int | None = None,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """``xfrc_applied`` of the platform for a wrench [F_x, F_y, M_z] applied about P, at the current state.

    MuJoCo applies ``xfrc_applied`` at the body's centre of mass G; the same load about G has the moment
    M_z + ((P − G) × F)_z. Call after the kinematics of ``data`` are current (e.g. after a step).
    ``body``: the platform's body id when the caller has it; ``out``: an array of shape (6,) to write
    into (the platform's row of ``data.xfrc_applied``), as a replay does at every step.

    Returns:
        shape (6,): force (3,) [N] then torque (3,) [N·m], world frame.
    """
    body = model.body("platform").id if body is None else body
    p, g = data.xpos[body], data.xipos[body]
    fx, fy, mz = float(wrench[0]), float(wrench[1]), float(wrench[2])
    moment = mz + float(p[0] - g[0]) * fy - float(p[1] - g[1]) * fx  # arm P − G, world frame [m]
    if out is None:
        return np.array([fx, fy, 0.0, 0.0, 0.0, moment])
    out[0], out[1], out[2], out[3], out[4], out[5] = fx, fy, 0.0, 0.0, 0.0, moment
    return out


def _shape(manip: Manipulator) -> str:
    """The base and platform as the description gave them: a side, or the points [m] (and the rails)."""

    def pts(a: np.ndarray) -> str:
        return "[" + ", ".join(f"({x:.6g}, {y:.6g})" for x, y in a) + "]"

    if manip.base_side is not None and manip.platform_side is not None:
        return f"base side {manip.base_side} m, platform side {manip.platform_side} m"
    base = (
        f"base side {manip.base_side} m" if manip.base_side is not None else f"base points {pts(manip.base_points)} m"
    )
    plat = (
        f"platform side {manip.platform_side} m"
        if manip.platform_side is not None
        else f"platform points {pts(manip.platform_points)} m about P"
    )
    angles = ", ".join(f"{math.degrees(a):.6g}" for a in manip.rail_angles)
    return f"{base}, {plat}, rail angles [{angles}] deg"


def _comment(manip: Manipulator, timestep: float, solref: Sequence[float], solimp: Sequence[float]) -> str:
    return f"""
  {manip.name} planar parallel manipulator, generated by prrr.sim.model.build_spec (do not edit by hand).
  Working mode {manip.working_mode}; {_shape(manip)},
  l1 = {list(manip.proximal)} m, l2 = {list(manip.distal)} m, redundant legs {list(manip.redundant_legs)}.
  Units: m, rad, kg, s; N and N m for actuator efforts.

  Solver settings (non-obvious ones):
  - timestep = {timestep} s: well below the shortest servo period (about 2 ms for a proximal link
    alone on a kp = 1e5 N m/rad servo), so the explicit part of the position servos integrates stably.
  - actuators: position servos (kp, kv) on the actuated joints, stiff so that the platform tracks the
    line to within micrometres at regular poses; equilibrium efforts do not depend on the gains.
  - integrator = implicitfast: the servo damping (kv) and any joint damping are integrated implicitly,
    which keeps stiff, well-damped servos stable at this step.
  - solver = Newton, tolerance = 1e-12, iterations = 100: the loop-closure constraint forces are
    solved to machine precision at every step, so settled efforts are not polluted by solver error.
  - jacobian = dense: the model is tiny (nv <= 12); the dense constraint Jacobian is what the static
    check reads (efc_J, nefc x nv).
  - contact disabled (and every geom has contype = conaffinity = 0): the links are drawn in one plane
    and overlap in projection; a real mechanism stacks them in layers, so the loop has no contacts.
  - gravity (0 0 -9.81) acts along -z; every joint moves in the xy plane (slides along x/y/rails,
    hinges about z), so gravity does no work and never reaches the actuators.
  - connect equalities (loop closure at the platform vertices, site1 = distal link end, site2 =
    platform vertex): solref = {list(solref)} (time constant 4 timesteps, critical damping: the stiffest
    setting MuJoCo integrates safely; smaller values are clamped to 2 timesteps anyway) and
    solimp = {list(solimp)} (impedance 0.99 to 0.999: nearly hard constraints, so
    the loop closes to micrometres under the 46.46 N load; width 1 mm).
  - no joint limits: rail limits are the optimiser's business; the rail servos' ctrlrange holds them.
  - inertials are explicit (compiler inertiafromgeom = false): geoms are drawings only.
  - keyframe 'home': the inverse-kinematic configuration at the first pose of the line, rails at rho.
"""


#: Colour of each part's drawing, RGBA.
_RGBA = {
    "rail": [0.5, 0.5, 0.5, 1.0],
    "slider": [0.2, 0.2, 0.8, 1.0],
    "proximal": [0.85, 0.35, 0.1, 1.0],
    "distal": [0.1, 0.6, 0.3, 1.0],
    "platform": [0.3, 0.3, 0.3, 1.0],
}

#: Impedance of the loop-closure equalities (why these values: :func:`_comment`).
_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)


class _Gains(NamedTuple):
    """Position-servo gains of a model: revolute kp [N·m/rad], kv [N·m·s/rad]; rail kp [N/m], kv [N·s/m]."""

    kp: float
    kv: float
    kp_rail: float
    kv_rail: float


def build_spec(
    manip: Manipulator,
    rho: np.ndarray | None = None,
    home_pose: np.ndarray | None = None,
    inertia: MassDescription = MassDescription(),
    timestep: float = DEFAULT_TIMESTEP,
    *,
    kp: float = SERVO_KP,
    kv: float = SERVO_KV,
    kp_rail: float = RAIL_KP,
    kv_rail: float = RAIL_KV,
) -> mujoco.MjSpec:
    """The MuJoCo specification of a manipulator (see the module docstring for its structure).

    Args:
        manip: the manipulator.
        rho: full rail vector of the ``home`` keyframe, shape (3,) [m]; ``None`` puts the redundant
            rails at the middle of their limits. Legs without an actuated rail are fixed at
            O_i + ρ_i·u_i (normally ρ_i = 0).
        home_pose: pose of the ``home`` keyframe, shape (3,) [m, m, rad]; ``None`` is the paper's first
            pose (:data:`PAPER_HOME_POSE`).
        inertia: the masses of the moving parts (the experiment's ``manipulator.inertia``); the links'
            width and the carriages' size also set the drawings.
        timestep: integration step [s].
        kp, kv: gains of the revolute position servos [N·m/rad], [N·m·s/rad].
        kp_rail, kv_rail: gains of the rail position servos [N/m], [N·s/m].

    Raises:
        ValueError: arguments of the wrong shape, non-finite, or a timestep or gain out of range.
        ConfigError: the home pose is unreachable with these rails (a pose the user chose).
    """
    gains = _Gains(kp, kv, kp_rail, kv_rail)
    rho, home_pose = _checked_arguments(manip, rho, home_pose, timestep, gains)
    legs = _home_legs(manip, home_pose, rho)
    # Time constant 4 timesteps, critical damping: the stiffest setting MuJoCo integrates safely.
    solref = (4.0 * timestep, 1.0)
    spec = _new_spec(manip, timestep, solref)
    bodies = inertia.bodies(manip)
    for i in range(3):
        _add_leg(spec.worldbody, manip, i, float(rho[i]), inertia, bodies)
    _add_platform(spec.worldbody, manip, inertia, bodies.platform)
    _add_loops(spec, solref)
    _add_actuators(spec, manip, gains)
    _add_home(spec, manip, legs, home_pose, rho)
    return spec


def _checked_arguments(
    manip: Manipulator, rho: np.ndarray | None, home_pose: np.ndarray | None, timestep: float, gains: _Gains
) -> tuple[np.ndarray, np.ndarray]:
    """(rho (3,) [m], home_pose (3,) [m, m, rad]) with their defaults filled in, every argument checked.

    Every value here comes from code (a user's settings are checked by their dataclasses), so a bad
    one is a programming error.
    """
    rho = default_rho(manip) if rho is None else np.asarray(rho, dtype=float)
    home_pose = PAPER_HOME_POSE if home_pose is None else np.asarray(home_pose, dtype=float)
    if rho.shape != (3,) or not np.all(np.isfinite(rho)):
        raise ValueError(f"rho must be a full rail vector of shape (3,) [m], got {rho!r}")
    if home_pose.shape != (3,) or not np.all(np.isfinite(home_pose)):
        raise ValueError(f"home_pose must have shape (3,) [m, m, rad], got {home_pose!r}")
    if not (math.isfinite(timestep) and timestep > 0):
        raise ValueError(f"timestep must be positive [s], got {timestep!r}")
    for name, value in gains._asdict().items():
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a finite gain >= 0, got {value!r}")
    return rho, home_pose


def _home_legs(manip: Manipulator, home_pose: np.ndarray, rho: np.ndarray) -> LegSolution:
    """The inverse kinematics of the ``home`` keyframe; an unreachable home pose is the user's choice."""
    legs = inverse_kinematics(manip, home_pose, rho)
    if not legs.ok:
        bad = [i + 1 for i in range(3) if not legs.reachable[i]]
        raise ConfigError(f"home pose {home_pose.tolist()} with rails {rho.tolist()} is unreachable by legs {bad}")
    return legs


def _new_spec(manip: Manipulator, timestep: float, solref: tuple[float, float]) -> mujoco.MjSpec:
    """An empty specification with the compiler and solver options (each explained in :func:`_comment`)."""
    spec = mujoco.MjSpec()
    spec.modelname = manip.name.replace(" ", "_")
    spec.comment = _comment(manip, timestep, solref, _SOLIMP)
    spec.compiler.degree = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    opt = spec.option
    opt.timestep = timestep
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.tolerance = 1e-12
    opt.iterations = 100
    opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    opt.disableflags = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    opt.gravity = [0.0, 0.0, -9.81]
    return spec


def _drawing(body: mujoco.MjsBody, part: str, number: int, **kw: Any) -> mujoco.MjsGeom:
    """The geom that draws ``part`` of leg (or platform edge) ``number``, named by :func:`drawing_name`.

    It only draws: it never collides (the links overlap in projection) and has no mass.
    """
    name = drawing_name(part, number)
    return body.add_geom(name=name, contype=0, conaffinity=0, group=1, rgba=_RGBA[part], **kw)


def _set_inertial(body: mujoco.MjsBody, part: Body) -> None:
    """The explicit inertial of a body: its principal moments where the products vanish, else the full
    tensor (MuJoCo finds the principal axes)."""
    body.explicitinertial = True
    body.mass = float(part.mass)
    if np.any(part.inertia[3:]):
        body.fullinertia = [float(v) for v in part.inertia]
    else:
        body.inertia = [float(v) for v in part.inertia[:3]]
    body.ipos = [float(part.com[0]), float(part.com[1]), 0.0]


def _add_leg(
    world: mujoco.MjsBody, manip: Manipulator, i: int, rho_i: float, inertia: MassDescription, bodies: Bodies
) -> None:
    """Leg i (0-based): its rail drawing, its carriage if the rail is actuated, the proximal and distal links."""
    leg = i + 1
    o = np.array([manip.base_points[i, 0], manip.base_points[i, 1], 0.0])
    u = np.array([manip.rail_directions[i, 0], manip.rail_directions[i, 1], 0.0])
    r0, r1 = manip.rail_extent[i]
    _drawing(
        world,
        "rail",
        leg,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=list(o + r0 * u) + list(o + r1 * u),
        size=[0.004, 0, 0],
    )
    if leg in manip.redundant_legs:
        parent = _add_slider(world, leg, o, u, inertia, bodies)
        prox_pos = [0.0, 0.0, 0.0]
    else:  # the base joint is fixed where the rail would hold it
        parent = world
        prox_pos = list(o + rho_i * u)
    link_r = 0.5 * inertia.material.link_width
    l1, l2 = manip.l1[i], manip.l2[i]
    prox = parent.add_body(name=f"proximal{leg}", pos=prox_pos)
    _set_inertial(prox, bodies.proximal[i])
    prox.add_joint(name=f"theta{leg}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(_Z), armature=bodies.armature)
    _drawing(
        prox,
        "proximal",
        leg,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0.0, 0.0, 0.0, l1, 0.0, 0.0],
        size=[link_r, 0, 0],
    )
    dist = prox.add_body(name=f"distal{leg}", pos=[l1, 0.0, 0.0])
    _set_inertial(dist, bodies.distal[i])
    dist.add_joint(name=f"beta{leg}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(_Z))
    _drawing(
        dist,
        "distal",
        leg,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0.0, 0.0, 0.0, l2, 0.0, 0.0],
        size=[0.8 * link_r, 0, 0],
    )
    dist.add_site(name=f"distal{leg}_end", pos=[l2, 0.0, 0.0])


def _add_slider(
    world: mujoco.MjsBody, leg: int, o: np.ndarray, u: np.ndarray, inertia: MassDescription, bodies: Bodies
) -> mujoco.MjsBody:
    """The carriage of an actuated rail at O_i, sliding along u_i (both (3,) [m]), with its drawing."""
    slider = world.add_body(name=f"slider{leg}", pos=list(o))
    _set_inertial(slider, bodies.carriage[leg - 1])
    slider.add_joint(name=f"rho{leg}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(u), armature=bodies.armature)
    half = 0.5 * inertia.material.slider_size
    _drawing(slider, "slider", leg, type=mujoco.mjtGeom.mjGEOM_BOX, size=[half, half, 0.3 * half])
    return slider


def _add_platform(world: mujoco.MjsBody, manip: Manipulator, inertia: MassDescription, part: Body) -> None:
    """The platform body with its planar joints (x, y, φ), its edges drawn and its vertex sites C_i."""
    plat = world.add_body(name="platform", pos=[0.0, 0.0, 0.0])
    _set_inertial(plat, part)
    plat.add_joint(name="platform_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0])
    plat.add_joint(name="platform_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 1.0, 0.0])
    plat.add_joint(name="platform_phi", type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(_Z))
    corners = manip.platform_points
    link_r = 0.5 * inertia.material.link_width
    for i in range(3):
        a, b = corners[i], corners[(i + 1) % 3]
        _drawing(
            plat,
            "platform",
            i + 1,
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[a[0], a[1], 0.0, b[0], b[1], 0.0],
            size=[link_r, 0, 0],
        )
        plat.add_site(name=f"platform_C{i + 1}", pos=[corners[i, 0], corners[i, 1], 0.0])


def _add_loops(spec: mujoco.MjSpec, solref: tuple[float, float]) -> None:
    """One ``connect`` equality per leg between its distal link's end and its platform vertex."""
    for leg in range(1, 4):
        spec.add_equality(
            name=f"loop{leg}",
            type=mujoco.mjtEq.mjEQ_CONNECT,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            name1=f"distal{leg}_end",
            name2=f"platform_C{leg}",
            solref=list(solref),
            solimp=list(_SOLIMP),
        )


def _add_actuators(spec: mujoco.MjSpec, manip: Manipulator, gains: _Gains) -> None:
    """Position servos on θ_1..3, then on the actuated rails in leg order (the ctrl order of :func:`actuator_names`)."""
    for leg in range(1, 4):
        act = spec.add_actuator(name=f"motor{leg}", target=f"theta{leg}", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=gains.kp, kv=gains.kv)
    for leg in manip.redundant_legs:
        act = spec.add_actuator(name=f"rail{leg}", target=f"rho{leg}", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=gains.kp_rail, kv=gains.kv_rail)
        # The servo's target range keeps the carriage within the rail limits (there are no joint limits).
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = list(manip.rail_limits[leg - 1])


def _add_home(
    spec: mujoco.MjSpec, manip: Manipulator, legs: LegSolution, home_pose: np.ndarray, rho: np.ndarray
) -> None:
    """The ``home`` keyframe: the inverse-kinematic configuration, with the servos' targets there."""
    qpos = qpos_from_ik(manip, legs, home_pose, rho)
    ctrl = np.concatenate([legs.theta, rho[manip.redundant_index]])
    spec.add_key(name="home", qpos=[float(v) for v in qpos], ctrl=[float(v) for v in ctrl])


def build_model(
    manip: Manipulator,
    rho: np.ndarray | None = None,
    home_pose: np.ndarray | None = None,
    inertia: MassDescription = MassDescription(),
    timestep: float = DEFAULT_TIMESTEP,
    **gains: float,
) -> mujoco.MjModel:
    """Compile :func:`build_spec` (same arguments).

    Raises:
        SimulationError: MuJoCo refused to compile the model (the message is MuJoCo's).
    """
    spec = build_spec(manip, rho, home_pose, inertia, timestep, **gains)
    try:
        model = spec.compile()
    except ValueError as err:  # MuJoCo raises ValueError with its compiler message
        raise SimulationError(f"MuJoCo could not compile the {manip.name} model: {err}") from err
    if model.nq != model.nv or model.nq != 9 + manip.dokr:
        raise SimulationError(f"unexpected model size nq={model.nq}, nv={model.nv} for {manip.name}")
    return model


def write_models(
    manipulators: dict[str, Manipulator],
    directory: str | os.PathLike[str],
    home_pose: np.ndarray | None = None,
    inertia: MassDescription = MassDescription(),
) -> list[Path]:
    """Write the MJCF of each manipulator as ``<directory>/<stem>.xml`` (deterministic text).

    Base joints of legs without a rail sit at the rail origins; the redundant rails at the middle of
    their limits (:func:`default_rho`). The ``home`` keyframe is ``home_pose`` (None: the paper's);
    ``inertia`` the masses (the experiment's ``manipulator.inertia``).

    Returns:
        The paths written, in the order given.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for stem, manip in manipulators.items():
        spec = build_spec(manip, home_pose=home_pose, inertia=inertia)
        try:
            spec.compile()
        except ValueError as err:
            raise SimulationError(f"MuJoCo could not compile the {manip.name} model: {err}") from err
        path = directory / f"{stem}.xml"
        path.write_text(spec.to_xml())
        paths.append(path)
    return paths


def write_paper_models(directory: str | os.PathLike[str]) -> list[Path]:
    """Write the MJCF of the paper's four manipulators into ``directory`` (:func:`write_models`), each
    with the line's first pose (:data:`PAPER_HOME_POSE`) as ``home``.

    Returns:
        The paths written, in the order 3rrr, 1dokr, 2dokr, 3dokr.
    """
    return write_models({stem: paper_manipulator(legs) for stem, legs in PAPER_VARIANTS.items()}, directory)
