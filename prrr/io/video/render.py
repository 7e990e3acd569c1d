"""One variant's video: the scene rendered at each shown point, the overlay drawn on it, the frames encoded."""

from __future__ import annotations

from pathlib import Path

from prrr.config.experiment import VideoSpec
from prrr.core.inertia import MassDescription
from prrr.errors import ConfigError
from prrr.io.video.encode import mp4_writer
from prrr.io.video.overlay import Overlay
from prrr.io.video.scene import Scene, frame_indices, frame_qpos, render_model, timed_frames
from prrr.io.video.view import framing
from prrr.progress import Progress
from prrr.study.results import VariantResult

__all__ = ["render_variant", "ARROW"]

#: Length of the load arrow drawn from P [m].
ARROW = 0.12


def render_variant(
    res: VariantResult,
    path: Path,
    video: VideoSpec,
    progress: Progress | None = None,
    inertia: MassDescription = MassDescription(),
) -> Path:
    """Render one variant along its trajectory to an H.264 MP4.

    Args:
        res: the variant's result; ``res.sim.replay``, when there, supplies the configurations shown
            (see :func:`prrr.io.video.scene.frame_qpos`) and the MuJoCo efforts in the panel.
        path: the MP4 file to write (its folder is created); written to a temporary name, then renamed.
        video: size [px] (rounded down to even numbers, as yuv420p needs), fps, stride (one frame per
            ``stride`` trajectory points) and camera (``top``). A timed motion (``res.timed``) is shown in
            time instead: one frame per 1/fps of it, in real time or slowed down by the factor its title
            states (:func:`prrr.io.video.scene.timed_frames`), and ``stride`` does not apply; a fastest
            traversal (``res.fastest``) always in real time, its last frame held.
        progress: ``progress(label, done, total)`` of the frames written, the stage ``<variant> video``
            (from 0 when it starts); None reports nothing.
        inertia: the machine's masses, whose section sizes the links and carriages drawn.

    The view is :func:`prrr.io.video.view.framing` of the planned poses, so every variant of one
    geometry and trajectory is framed alike; the panel's efforts are the statics at the planned pose
    (and MuJoCo's replay efforts beside them), and it says when the replayed platform has left the line
    (by more than the replay's ``track_tol``).

    Returns:
        ``path``.

    Raises:
        ConfigError: a camera other than ``top``.
        RenderError: no GL backend could start (one line naming the packages to install), or no point of
            the trajectory is reachable.
    """
    if video.camera != "top":
        raise ConfigError(f"video camera {video.camera!r} is not supported; expected 'top'")
    path = Path(path)
    width, height = video.width - video.width % 2, video.height - video.height % 2
    name = res.variant.name
    if res.timed is None:
        indices = frame_indices(len(res.poses), video.stride)
        if res.fastest is not None:  # time_optimal, but the motors cannot pass: its path, not a motion
            name += ", no traversal: shown point by point"
    else:  # in time: one frame per 1/fps of the motion, slowed down where it is short (not the fastest)
        fastest = res.fastest is not None
        indices, slow = timed_frames(res.timed.motion.t, video.fps, real_time=fastest)
        name += ", real time" if slow == 1 else f", slow motion ×{slow}"
        name += f" ({res.timed.motion.t[-1]:.3g} s, then at rest)" if fastest else ""
    label = f"{res.variant.name} video"
    if progress is not None:
        progress(label, 0, len(indices))
    manip = res.variant.manipulator
    qpos, pose, from_replay = frame_qpos(res)
    frame = framing(manip, res.poses, width, height, arrow=ARROW)
    scene = Scene(render_model(manip, res.rho[0], res.poses[0], frame, inertia), frame)
    try:
        overlay = Overlay(res, frame, pose, from_replay, ARROW, name)
        with mp4_writer(path, width, height, video.fps) as write:
            for done, k in enumerate(indices, start=1):
                image = scene.render(qpos[k], alert=bool(overlay.shown.near[k]))
                write(overlay.draw(image, int(k), scene.joints()))
                if progress is not None:
                    progress(label, done, len(indices))
    finally:
        scene.close()
    return path
