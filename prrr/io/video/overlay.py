"""Everything drawn over the rendered mechanism (Pillow): the paths, the load, the scale bar, the panel's numbers.

- the platform's path so far in the variant's colour (:func:`prrr.io.style.variant_colour`, the figures'
  colour; red where the pose is near-singular) and the planned line, faint;
- an arrow for the load applied to the platform (``res.wrench``), its label placed clear of the mechanism
  (links, platform, rails, the line) in every frame (:func:`prrr.io.video.labels.label_box`);
- the side panel (:mod:`prrr.io.video.panel`): the place along the path (x, s, or u and φ where the
  path turns; with a timed motion its time), the three revolute efforts [N·m] (statics, and MuJoCo's where
  the replay ran; with a timed motion those with inertia, and MuJoCo's inverse dynamics at its states), rail
  forces [N] and positions for redundant legs, ‖τ‖, cond(J_x) and det(J_x), a ``NEAR-SINGULAR`` flag,
  and the current point on the plot of ‖τ‖ along the path. Where the replay's mechanism is not the
  analysed one (it left the line, or changed working mode) the MuJoCo column is starred and a note says
  so, with the statics of the configuration MuJoCo reached (what its efforts compare with).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from PIL import Image, ImageDraw

from prrr.core.singularity import TYPE_I, TYPE_II, UNREACHABLE
from prrr.io import style
from prrr.io.video.colours import ALERT_TEXT, LEG_TEXT, LOAD, rgb255
from prrr.io.video.labels import label_box, mechanism_segments
from prrr.io.video.panel import (
    DARK,
    GREY,
    draw_panel,
    draw_plot,
    note_width,
    number_text,
    panel_fonts,
    panel_layout,
    wrap,
)
from prrr.io.video.view import Framing
from prrr.study.results import VariantResult

__all__ = ["Shown", "shown", "Overlay"]


class Shown(NamedTuple):
    """What the overlay shows at each of a variant's P trajectory points (taken from its result once).

    Attributes:
        near: near-singular or exactly singular (drawn red), shape (P,) bool.
        from_replay: the configuration shown is the replay's, shape (P,) bool.
        mj_tau, mj_force: the replay's revolute torques [N·m] and rail forces [N], shape (P, 3); None
            without a replay.
        tracking: the replay's distance from the planned pose, shape (P,) [m] (NaN without a replay).
        off_line, other_mode: the replay left the line, or is in another working mode, shape (P,) bool.
        tau_ref: the statics of the configuration the replay reached, shape (P, 3) [N·m]; None without one.
        tau, force: the analysed efforts shown, shape (P, 3) each [N·m, N]: the statics, or with a timed motion
            the efforts with inertia (and then mj_tau, mj_force are MuJoCo's inverse dynamics at its states).
        column: the analysed efforts' header, ``statics`` or ``inertia``.
        times: the samples' times of a timed motion, shape (P,) [s]; None when quasi-static.
        torque_norm: ‖τ‖ of the efforts shown, shape (P,) [N·m].
        path_px, plan_px: the platform's point shown and the planned one, image coordinates, shape (P, 2) [px].
        load_px: the load arrow, from its tail to P, shape (P, 2) [px] (NaN where there is no force).
        load_text: the load's label at each point.
    """

    near: np.ndarray
    from_replay: np.ndarray
    mj_tau: np.ndarray | None
    mj_force: np.ndarray | None
    tracking: np.ndarray
    off_line: np.ndarray
    other_mode: np.ndarray
    tau_ref: np.ndarray | None
    tau: np.ndarray
    force: np.ndarray
    column: str
    times: np.ndarray | None
    torque_norm: np.ndarray
    path_px: np.ndarray
    plan_px: np.ndarray
    load_px: np.ndarray
    load_text: tuple[str, ...]


def shown(res: VariantResult, frame: Framing, pose: np.ndarray, from_replay: np.ndarray, arrow: float) -> Shown:
    """The :class:`Shown` of ``res`` in ``frame``, the platform at ``pose`` (shape (P, 3) [m, m, rad]; from the
    replay where ``from_replay``), the load as an arrow ``arrow`` [m] long."""
    replay = res.sim.replay
    n = len(res.poses)
    # The load of every point (it turns with the path under against_motion), as an arrow from P along the
    # applied force, in pixels (image rows grow downwards).
    w = np.broadcast_to(np.asarray(res.wrench, dtype=float), (n, 3))
    fnorm = np.hypot(w[:, 0], w[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        load_px = arrow * frame.scale * np.column_stack([w[:, 0], -w[:, 1]]) / fnorm[:, None]
    moving = res.timed
    judged = res.sim.dynamics if moving is not None else None  # MuJoCo's inverse dynamics of the motion
    mj_tau = None if replay is None else replay.replay.tau
    mj_force = None if replay is None else replay.replay.force
    if judged is not None:
        mj_tau, mj_force = judged.tau, judged.force
    shown_efforts = res.efforts if moving is None else moving.efforts
    return Shown(
        near=np.asarray(res.indicators.kind != 0) | np.asarray(res.efforts.singular),
        from_replay=from_replay,
        mj_tau=mj_tau,
        mj_force=mj_force,
        tracking=np.full(n, np.nan) if replay is None else replay.replay.tracking_error,
        off_line=np.zeros(n, dtype=bool) if replay is None else replay.off_line,
        other_mode=np.zeros(n, dtype=bool) if replay is None else ~replay.replay.same_mode,
        tau_ref=None if replay is None or judged is not None else replay.tau_ref,
        tau=shown_efforts.tau,
        force=shown_efforts.force,
        column="statics" if moving is None else "inertia",
        times=None if moving is None else moving.motion.t,
        torque_norm=res.torque_norm if moving is None else moving.torque_norm,
        path_px=frame.to_pixels(pose[:, :2]),
        plan_px=frame.to_pixels(res.poses[:, :2]),
        load_px=load_px,
        load_text=tuple(
            f"F = {f:.4g} N" + (f", M = {m:.3g} N·m" if m else "") for f, m in zip(fnorm, w[:, 2], strict=True)
        ),
    )


def note(s: Shown, k: int) -> str:
    """What the panel says about the MuJoCo column at point ``k`` ("" when it needs no word): where the
    replay's mechanism is not the analysed one, MuJoCo's efforts belong to the configuration it reached,
    so the note gives the statics of that configuration, which they compare with."""
    if s.mj_tau is None or s.times is not None:  # a timed motion's MuJoCo column: inverse dynamics, every sample
        return ""
    if not s.from_replay[k]:
        return "MuJoCo: the replay did not get here"
    if s.tau_ref is None:
        return ""
    there = ", ".join(number_text(v).strip() for v in s.tau_ref[k])
    if s.off_line[k]:
        where = f"at the pose reached, {1000 * s.tracking[k]:.0f} mm off the line"
    elif s.other_mode[k]:
        where = "in another working mode"
    else:
        return ""
    return f"* MuJoCo {where}: compare with the statics there, τ = {there}"


def flag(res: VariantResult, k: int) -> tuple[str, tuple[int, int, int]]:
    """The panel's flag at point ``k``: its text and colour."""
    kind = int(res.indicators.kind[k])
    if bool(res.efforts.singular[k]):
        return "SINGULAR", ALERT_TEXT
    if kind == TYPE_II:
        return "NEAR-SINGULAR (II)", ALERT_TEXT
    if kind == TYPE_I:
        return "NEAR-SINGULAR (I)", ALERT_TEXT
    if kind == UNREACHABLE:
        return "UNREACHABLE", (90, 90, 90)
    return "regular", (60, 150, 80)


class Overlay:
    """Everything drawn over the rendered mechanism of one variant; the panel's static part once.

    Args:
        res: the variant's result; frame: the view.
        pose, from_replay: the platform pose shown at each point, shape (P, 3) [m, m, rad], and where it is
            the replay's, shape (P,) bool (:func:`prrr.io.video.scene.frame_qpos`).
        arrow: length of the load arrow [m].
        title: the panel's title; None: the variant's name.
    """

    def __init__(
        self,
        res: VariantResult,
        frame: Framing,
        pose: np.ndarray,
        from_replay: np.ndarray,
        arrow: float,
        title: str | None = None,
    ) -> None:
        self.res, self.frame = res, frame
        self.manip = res.variant.manipulator
        self.redundant = tuple(self.manip.redundant_legs)
        self.colour = rgb255(style.rgb(style.variant_colour(res.variant.name)))
        self.shown = shown(res, frame, pose, from_replay, arrow)
        self.fonts = panel_fonts(frame.height)
        width = note_width(frame, self.fonts)
        self.notes = [wrap(self.note(k), self.fonts.small, width) for k in range(len(res.poses))]
        longest = max((len(lines) for lines in self.notes), default=0)
        self.layout = panel_layout(frame, self.fonts, len(self.redundant), longest, turns=res.turns)
        mujoco = self.shown.mj_tau is not None
        name, s = title or res.variant.name, self.shown
        self.panel, d = draw_panel(
            frame, self.layout, self.fonts, name, self.colour, self.redundant, mujoco, column=s.column
        )
        self.plot_pts = draw_plot(d, self.layout, self.fonts.small, s.torque_norm, s.near, res.along)

    def note(self, k: int) -> str:
        """The panel's note at point ``k`` (:func:`note`)."""
        return note(self.shown, k)

    def load_box(self, k: int, joints: np.ndarray) -> tuple[float, float, float, float] | None:
        """The load label's box at point ``k`` [px] (None without a load): clear of the mechanism at
        ``joints`` (shape (3, 3, 2) [m], see :func:`prrr.io.video.labels.mechanism_segments`), the line,
        the load arrow, the scale bar, and inside the scene."""
        s, f = self.shown, self.frame
        load = s.load_px[k]
        if not np.all(np.isfinite(load)):
            return None
        tip = s.path_px[k]
        tail = tip - load
        x0, y0, x1, y1 = self.fonts.small.getbbox(s.load_text[k], stroke_width=2)
        obstacles = np.concatenate(
            [
                f.to_pixels(mechanism_segments(self.manip, joints)),
                np.stack([s.plan_px[:-1], s.plan_px[1:]], axis=1),  # the planned path
                np.array([[tail, tip]]),
                self._scale_bar()[None],
            ]
        )
        away = -load / float(np.hypot(*load))
        area = (2.0, 2.0, f.width - f.panel - 2.0, f.height - 2.0)
        return label_box((x1 - x0, y1 - y0), obstacles, tail, away, area, clearance=0.012 * f.scale + 2)

    def _scale_bar(self) -> np.ndarray:
        """The 10 cm scale bar and its label, bottom left, as a pixel segment (2, 2)."""
        f, fs = self.frame, self.fonts.size
        yb = f.height - fs
        return np.array([[fs, yb - 0.5 * fs], [fs + 0.1 * f.scale, yb - 0.5 * fs]])

    def draw(self, image: np.ndarray, k: int, joints: np.ndarray) -> np.ndarray:
        """The frame of trajectory point ``k``: ``image`` (H, W, 3) uint8 with the overlay, a new array.

        ``joints``: (A, B, C) of the configuration shown, shape (3, 3, 2) [m], kept clear by the load label.
        """
        img = Image.fromarray(image)
        d = ImageDraw.Draw(img)
        self._paths(d, k)
        self._load(d, k, joints)
        f, fs, small = self.frame, self.fonts.size, self.fonts.small
        bar = 0.1 * f.scale  # the scale bar, bottom left of the scene: 10 cm
        yb = f.height - fs
        d.line([(fs, yb), (fs + bar, yb)], fill=(90, 90, 90), width=2)
        d.text((fs + 0.5 * bar, yb - 3), "10 cm", font=small, fill=(90, 90, 90), anchor="md")
        img.paste(self.panel, (f.width - f.panel, 0))
        self._readout(d, k)
        self._efforts(d, k)
        self._note(d, k)
        self._rails(d, k)
        self._indicators(d, k)
        return np.asarray(img)

    def _paths(self, d: ImageDraw.ImageDraw, k: int) -> None:
        """The planned path (faint) and the path so far (red where near-singular)."""
        s = self.shown
        d.line([tuple(p) for p in s.plan_px.tolist()], fill=(200, 200, 212), width=1)
        pts = [tuple(p) for p in s.path_px[: k + 1].tolist()]
        if k > 0:
            d.line(pts, fill=self.colour, width=2)
            near = s.near[: k + 1]
            for i in np.nonzero(near[1:] | near[:-1])[0]:
                d.line([pts[i], pts[i + 1]], fill=ALERT_TEXT, width=3)

    def _load(self, d: ImageDraw.ImageDraw, k: int, joints: np.ndarray) -> None:
        """The load arrow, its tip at P (the load pushes on P), and its label (nothing without a load)."""
        s, fs = self.shown, self.fonts.size
        load = s.load_px[k]
        box = self.load_box(k, joints)
        if box is None:
            return
        tip = s.path_px[k]
        tail = tip - load
        u = load / float(np.hypot(*load))
        nrm = np.array([-u[1], u[0]])
        head = 0.4 * fs + 4
        neck = tip - head * u
        d.line([tuple(tail), tuple(neck)], fill=LOAD, width=max(2, fs // 4))
        d.polygon([tuple(tip), tuple(neck + 0.45 * head * nrm), tuple(neck - 0.45 * head * nrm)], fill=LOAD)
        bx0, by0, bx1, by1 = box
        d.text(
            (0.5 * (bx0 + bx1), 0.5 * (by0 + by1)),
            s.load_text[k],
            font=self.fonts.small,
            fill=LOAD,
            anchor="mm",
            stroke_width=2,
            stroke_fill=(255, 255, 255),
        )

    def _value(self, d: ImageDraw.ImageDraw, y: int, v: float, right: float, fill: tuple[int, int, int] = DARK) -> None:
        d.text((right, y), number_text(v).strip(), font=self.fonts.text, fill=fill, anchor="ra")

    def _readout(self, d: ImageDraw.ImageDraw, k: int) -> None:
        """Where the point is along the path, and where the configuration shown comes from."""
        s, lay = self.shown, self.layout
        where, name = self.res.along
        text = f"{name} = {where[k]:.3f} m   {k + 1}/{len(self.res.poses)}"
        if s.times is not None:
            text = f"{name} = {where[k]:.3f} m   t = {s.times[k]:.3f} s"
        d.text((lay.x0, lay.y_x), text, font=self.fonts.text, fill=DARK)
        if lay.y_phi is not None:
            d.text((lay.x0, lay.y_phi), f"φ = {np.degrees(self.res.poses[k, 2]):.1f}°", font=self.fonts.text, fill=DARK)
        src, fill = ("pose: MuJoCo replay" if s.from_replay[k] else "pose: inverse kinematics"), GREY
        if s.from_replay[k] and s.off_line[k]:
            src, fill = f"replay {1000 * s.tracking[k]:.0f} mm off the line", ALERT_TEXT
        elif s.from_replay[k] and s.other_mode[k]:
            src, fill = "replay in another mode", ALERT_TEXT
        d.text((lay.x0, lay.y_source), src, font=self.fonts.small, fill=fill)

    def _efforts(self, d: ImageDraw.ImageDraw, k: int) -> None:
        """The revolute torques and rail forces, the analysed ones (statics, or with inertia) and MuJoCo's."""
        s, lay = self.shown, self.layout
        for i, y in enumerate(lay.y_tau):
            self._value(d, y, s.tau[k, i], lay.col_statics, LEG_TEXT[i])
            if s.mj_tau is not None:
                self._value(d, y, s.mj_tau[k, i], lay.col_mujoco, LEG_TEXT[i])
        for leg, y in zip(self.redundant, lay.y_force, strict=True):
            self._value(d, y, s.force[k, leg - 1], lay.col_statics, LEG_TEXT[leg - 1])
            if s.mj_force is not None:
                self._value(d, y, s.mj_force[k, leg - 1], lay.col_mujoco, LEG_TEXT[leg - 1])

    def _note(self, d: ImageDraw.ImageDraw, k: int) -> None:
        """The note on the MuJoCo column; a star on its headers where it is not the analysed mechanism's."""
        lay, small, lines = self.layout, self.fonts.small, self.notes[k]
        starred = bool(lines) and lines[0].startswith("*")
        if starred:
            for y in lay.y_headers:
                d.text((lay.col_mujoco + 1, y), "*", font=small, fill=ALERT_TEXT)
        for j, text in enumerate(lines):
            d.text((lay.x0, lay.y_note + j * lay.note_line), text, font=small, fill=ALERT_TEXT if starred else GREY)

    def _rails(self, d: ImageDraw.ImageDraw, k: int) -> None:
        """The redundant rails' positions [mm]."""
        lay = self.layout
        if lay.y_rho is not None:
            rho = " ".join(f"{1000 * self.res.rho[k, leg - 1]:.1f}" for leg in self.redundant)
            d.text((lay.col_mujoco, lay.y_rho), rho, font=self.fonts.text, fill=DARK, anchor="ra")

    def _indicators(self, d: ImageDraw.ImageDraw, k: int) -> None:
        """‖τ‖, cond(J_x), det(J_x), the flag, and the point on the plot (in the flag's colour unless regular)."""
        res, lay, fonts = self.res, self.layout, self.fonts
        self._value(d, lay.y_norm, float(self.shown.torque_norm[k]), lay.col_mujoco)
        self._value(d, lay.y_cond, float(res.indicators.cond[k]), lay.col_mujoco)
        det = f"{float(res.indicators.det[k]):.3e}"
        d.text((lay.col_mujoco, lay.y_det), det, font=fonts.text, fill=DARK, anchor="ra")
        text, fill = flag(res, k)
        x0, y0, x1, y1 = lay.flag_box
        d.rectangle([x0, y0, x1, y1], fill=fill)
        d.text((0.5 * (x0 + x1), 0.5 * (y0 + y1)), text, font=fonts.flag, fill=(255, 255, 255), anchor="mm")
        pts = self.plot_pts
        if k > 0:
            d.line([tuple(p) for p in pts[: k + 1].tolist()], fill=(40, 40, 40), width=1)
        r = max(2, fonts.size // 4)
        cx, cy = pts[k]
        d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=fill if text != "regular" else (40, 40, 40))
