"""The mechanism as MuJoCo draws it from above: the configuration of each frame, the render model, the renderer.

The render model is the simulation model of :func:`prrr.sim.model.build_spec` restyled for a top view (each
part in its own z layer, each leg in its colour), with markers (rail travel, joints), a floor and the
orthographic camera of a :class:`~prrr.io.video.view.Framing` added; it adds only geoms and a camera, so
its qpos is the simulation model's. Its parts are found through MuJoCo's own tables (a geom's body, a body
or site by name), never by reading a name's characters. :class:`Scene` drives MuJoCo's renderer
(``MjvScene``, ``MjrContext``, ``mjr_render``, ``mjr_readPixels``) the way :class:`mujoco.Renderer` does, on
the context :func:`prrr.io.video.gl.gl_context` chose.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription
from prrr.errors import RenderError, SimulationError
from prrr.io.video.colours import ALERT, FLOOR, JOINT, LEG_COLOURS, LEG_LIGHT, PLATFORM, RAIL
from prrr.io.video.gl import gl_backend, gl_context, unavailable
from prrr.io.video.view import Framing
from prrr.sim.model import build_spec, qpos_from_ik
from prrr.study.results import VariantResult

__all__ = ["frame_indices", "timed_frames", "MIN_TIMED_SECONDS", "frame_qpos", "render_model", "Scene"]

# Multisampling of the offscreen buffer: off. On Mesa's software GL (llvmpipe, what a machine without a
# GPU renders with) 4 samples cost several times the rendering of a frame, most of the video time; H.264
# at this size softens the stair-steps of thin lines (the figures, PNG, are anti-aliased).
_OFFSAMPLES = 0

# z layer of each part, so that the orthographic top view stacks them without z-fighting [m].
_LAYERS = {"rail": 0.0, "slider": 0.004, "proximal": 0.010, "distal": 0.016, "platform": 0.022}
_PLATFORM_EDGES = ("platform_edge1", "platform_edge2", "platform_edge3")


# --------------------------------------------------------------------------------------------------
# Which configuration each frame shows
# --------------------------------------------------------------------------------------------------


def frame_indices(points: int, stride: int) -> np.ndarray:
    """Trajectory points shown, one per ``stride`` points from the first: shape (ceil(points/stride),)."""
    return np.arange(0, points, stride)


#: A timed video lasts at least this long [s]: a faster motion is shown slowed down by a whole factor.
MIN_TIMED_SECONDS = 4.0


def timed_frames(t: np.ndarray, fps: int, real_time: bool = False) -> tuple[np.ndarray, int]:
    """The samples a timed motion's video shows, one per frame at its own time.

    Args:
        t: the samples' times, shape (P,) [s], increasing; fps: the video's frames per second.
        real_time: never slow down (a fastest traversal is shown as fast as it is); the last frame is held
            so that the video still lasts :data:`MIN_TIMED_SECONDS`.

    Returns:
        (indices, slow): frame j shows the sample nearest t[0] + j/(fps·slow), through t[-1]; ``slow`` is the
        smallest whole slow-motion factor that makes the video last at least :data:`MIN_TIMED_SECONDS`
        (1: real time; always 1 with ``real_time``).
    """
    t = np.asarray(t, dtype=float)
    duration = float(t[-1] - t[0])
    slow = max(1, math.ceil(MIN_TIMED_SECONDS / duration - 1e-9)) if duration > 0 and not real_time else 1
    times = t[0] + np.arange(math.floor(duration * fps * slow + 1e-9) + 1) / (fps * slow)
    right = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
    nearest = np.where(times - t[right - 1] <= t[right] - times, right - 1, right)
    held = max(0, math.ceil(MIN_TIMED_SECONDS * fps - 1e-9) - len(nearest)) if real_time else 0
    return np.concatenate([nearest, np.full(held, len(t) - 1, dtype=nearest.dtype)]), slow


def frame_qpos(res: VariantResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Model coordinates to show at every trajectory point of a variant.

    Returns:
        (qpos, pose, from_replay): qpos of shape (P, nq) in :func:`prrr.sim.model.joint_names` order,
        the platform pose shown, shape (P, 3) [m, m, rad], and where the replay's settled qpos is used,
        shape (P,) bool. Elsewhere the configuration is the inverse-kinematic one at ``res.poses`` and
        ``res.rho``; a point neither reached nor reachable repeats the last shown configuration.

    Raises:
        RenderError: no point is reachable.
    """
    manip = res.variant.manipulator
    q = qpos_from_ik(manip, res.legs, res.poses, res.rho)
    replay = res.sim.replay
    rq = None if replay is None else replay.replay.qpos
    if rq is not None and np.shape(rq) == q.shape:
        rq = np.asarray(rq, dtype=float)
        used = np.all(np.isfinite(rq), axis=1)
        q = np.where(used[:, None], rq, q)
    else:
        used = np.zeros(len(q), dtype=bool)
    good = np.all(np.isfinite(q), axis=1)
    if not good.any():
        raise RenderError(f"{res.variant.name}: no trajectory point is reachable, nothing to render")
    # Forward-fill bad rows with the last good one (the first good one before it).
    last = np.maximum.accumulate(np.where(good, np.arange(len(q)), -1))
    last = np.where(last < 0, int(np.argmax(good)), last)
    q = q[last]
    return q, q[:, -3:].copy(), used


# --------------------------------------------------------------------------------------------------
# The render model
# --------------------------------------------------------------------------------------------------


def _lay(geom: mujoco.MjsGeom, part: str) -> None:
    """Put a drawing of ``part`` in its z layer (:data:`_LAYERS`)."""
    z = _LAYERS[part]
    if geom.fromto is not None and np.all(np.isfinite(geom.fromto)):
        ft = np.array(geom.fromto, dtype=float)
        ft[2] = ft[5] = z
        geom.fromto = ft.tolist()
    else:
        geom.pos = [geom.pos[0], geom.pos[1], z]


def _restyle(spec: mujoco.MjSpec, manip: Manipulator) -> None:
    """The drawings of :func:`prrr.sim.model.build_spec` in their layers and colours, each found through its
    body: the rails are the world body's (its only geoms before any marker), the links and sliders their
    leg's bodies', the edges the platform's. A leg's proximal link has its colour, the distal link a lighter
    shade, the slider a darker one."""
    for g in spec.worldbody.geoms:
        _lay(g, "rail")
        g.rgba = RAIL
        g.size = [0.003, 0, 0]
    for g in spec.body("platform").geoms:
        _lay(g, "platform")
        g.rgba = [*PLATFORM, 1.0]
        g.size = [0.007, 0, 0]
    for i in range(3):
        colours = {"proximal": LEG_COLOURS[i], "distal": LEG_LIGHT[i]}
        if i + 1 in manip.redundant_legs:
            colours["slider"] = 0.6 * LEG_COLOURS[i]
        for part, colour in colours.items():
            for g in spec.body(f"{part}{i + 1}").geoms:
                _lay(g, part)
                g.rgba = [*colour, 1.0]


def _disc(
    body: mujoco.MjsBody,
    name: str,
    radius: float,
    z: float,
    rgba: list[float],
    pos: Sequence[float] | np.ndarray = (0.0, 0.0),
) -> None:
    """A flat disc (a joint, a rail origin) drawn on ``body`` at ``pos`` [m], height ``z`` [m]."""
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[radius, 0.001, 0.0],
        pos=[pos[0], pos[1], z],
        rgba=list(rgba),
        contype=0,
        conaffinity=0,
        group=1,
    )


def _add_markers(spec: mujoco.MjSpec, manip: Manipulator) -> None:
    """The redundant rails' allowed travel (in the leg's lighter colour), the rail origins O_i and the
    joints A_i, B_i, C_i and P as discs."""
    world = spec.worldbody
    base, u = manip.base_points, manip.rail_directions
    for i in range(3):
        leg = i + 1
        if leg in manip.redundant_legs:
            lo, hi = manip.rail_limits[i]
            a, b = base[i] + lo * u[i], base[i] + hi * u[i]
            world.add_geom(
                name=f"rail{leg}_travel",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[a[0], a[1], 0.002, b[0], b[1], 0.002],
                size=[0.0075, 0, 0],
                rgba=[*LEG_LIGHT[i], 1.0],
                contype=0,
                conaffinity=0,
                group=1,
            )
        _disc(world, f"base{leg}_mark", 0.009, 0.001, [0.35, 0.35, 0.38, 1.0], base[i])
        _disc(spec.body(f"proximal{leg}"), f"joint_A{leg}", 0.0085, 0.030, JOINT)
        _disc(spec.body(f"distal{leg}"), f"joint_B{leg}", 0.0065, 0.030, JOINT)
    plat = spec.body("platform")
    for i in range(3):
        _disc(plat, f"joint_C{i + 1}", 0.0065, 0.030, JOINT, manip.platform_points[i])
    _disc(plat, "platform_centre", 0.004, 0.030, JOINT)


def _add_view(spec: mujoco.MjSpec, frame: Framing) -> None:
    """The floor, the orthographic camera over the scene area, the light and the offscreen buffer."""
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[4.0, 4.0, 0.001],
        pos=[frame.centre[0], frame.centre[1], -0.02],
        rgba=[*FLOOR, 1.0],
        contype=0,
        conaffinity=0,
        group=1,
    )
    spec.worldbody.add_camera(
        name="top",
        pos=[*frame.scene_centre, 0.5],  # the view of the scene area alone: the panel covers the rest
        quat=[1.0, 0.0, 0.0, 0.0],
        fovy=frame.fovy,
        proj=mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC,
    )
    vis = spec.visual
    vis.global_.offwidth = frame.scene_width  # the scene area alone (see Scene)
    vis.global_.offheight = frame.height
    vis.quality.offsamples = _OFFSAMPLES
    vis.headlight.ambient = [0.55, 0.55, 0.55]
    vis.headlight.diffuse = [0.50, 0.50, 0.50]
    vis.headlight.specular = [0.0, 0.0, 0.0]
    vis.map.znear = 0.01
    vis.map.zfar = 10.0
    spec.stat.extent = 1.0


def render_model(
    manip: Manipulator,
    rho0: np.ndarray,
    pose0: np.ndarray,
    frame: Framing,
    inertia: MassDescription = MassDescription(),
) -> mujoco.MjModel:
    """The render model of ``manip`` (see the module docstring), its ``home`` keyframe at rails ``rho0``,
    shape (3,) [m], and pose ``pose0``, shape (3,) [m, m, rad], its bodies those of ``inertia``.

    Raises:
        SimulationError: MuJoCo cannot compile it.
    """
    spec = build_spec(manip, rho0, pose0, inertia)
    _restyle(spec, manip)
    _add_markers(spec, manip)
    _add_view(spec, frame)
    try:
        return spec.compile()
    except ValueError as err:
        raise SimulationError(f"MuJoCo could not compile the render model of {manip.name}: {err}") from err


# --------------------------------------------------------------------------------------------------
# The renderer
# --------------------------------------------------------------------------------------------------


class Scene:
    """MuJoCo's renderer on a GL context: what :class:`mujoco.Renderer` does, on a context we choose.

    Only the scene area is rendered (multisampled rasterisation is most of a frame's cost on a software
    GL); the side panel is drawn over the rest of the frame.

    Raises:
        RenderError: no GL context can be made, or MuJoCo cannot render on it.
    """

    def __init__(self, model: mujoco.MjModel, frame: Framing) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.gl = gl_context(frame.width, frame.height)
        try:
            self.ctx: mujoco.MjrContext | None = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100.value)
        except Exception as exc:  # noqa: BLE001 - mujoco.FatalError when the context is unusable
            raise unavailable(gl_backend(), exc) from exc
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self.ctx)
        self.scene_width = frame.scene_width
        self.rect = mujoco.MjrRect(0, 0, self.scene_width, frame.height)
        self.scene = mujoco.MjvScene(model, maxgeom=200)
        for flag in ("mjRND_SHADOW", "mjRND_REFLECTION", "mjRND_SKYBOX", "mjRND_FOG", "mjRND_HAZE"):
            self.scene.flags[getattr(mujoco.mjtRndFlag, flag)] = 0
        self.option = mujoco.MjvOption()
        self.option.sitegroup[:] = 0
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.camera.fixedcamid = model.camera("top").id
        self.perturb = mujoco.MjvPerturb()
        self.pixels = np.empty((frame.height, self.scene_width, 3), dtype=np.uint8)
        self.rgb = np.full((frame.height, frame.width, 3), 255, dtype=np.uint8)
        self.edges = [model.geom(name).id for name in _PLATFORM_EDGES]
        self.edge_rgba = model.geom_rgba[self.edges].copy()
        self.proximal = [model.body(f"proximal{leg}").id for leg in (1, 2, 3)]
        self.distal = [model.body(f"distal{leg}").id for leg in (1, 2, 3)]
        self.corners = [model.site(f"platform_C{leg}").id for leg in (1, 2, 3)]

    def render(self, qpos: np.ndarray, alert: bool = False) -> np.ndarray:
        """The image at ``qpos``, shape (H, W, 3) uint8, top row first (a view into a reused buffer); the
        platform in the alert colour where ``alert`` (a near-singular point)."""
        m = self.model
        m.geom_rgba[self.edges] = [*ALERT, 1.0] if alert else self.edge_rgba
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(m, self.data)
        mujoco.mj_camlight(m, self.data)
        mujoco.mjv_updateScene(
            m, self.data, self.option, self.perturb, self.camera, mujoco.mjtCatBit.mjCAT_ALL.value, self.scene
        )
        mujoco.mjr_render(self.rect, self.scene, self.ctx)
        mujoco.mjr_readPixels(self.pixels, None, self.rect, self.ctx)
        self.rgb[:, : self.scene_width] = self.pixels[::-1]
        return self.rgb

    def joints(self) -> np.ndarray:
        """(A, B, C) of the configuration last rendered, shape (3, 3, 2) [m]: the proximal and distal
        bodies' origins and the platform's joint sites, from MuJoCo's kinematics."""
        d = self.data
        A = [d.xpos[i, :2] for i in self.proximal]
        B = [d.xpos[i, :2] for i in self.distal]
        C = [d.site_xpos[i, :2] for i in self.corners]
        return np.array([A, B, C], dtype=float)

    def close(self) -> None:
        """Free MuJoCo's rendering context (the GL context stays, for the next video)."""
        if self.ctx is not None:
            self.gl.make_current()
            self.ctx.free()
            self.ctx = None
