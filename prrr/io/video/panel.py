"""The side panel's fonts, layout and static part (labels, column headers, the axes of the ‖τ‖ plot).

The layout (:class:`PanelLayout`) is computed in one place, :func:`panel_layout`, from the frame, the
fonts, the number of redundant legs and the longest note; :func:`draw_panel` draws what every frame of a
video shares, once; :class:`prrr.io.video.overlay.Overlay` writes each frame's numbers at the same places.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from typing import NamedTuple

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from prrr.io.video.colours import LEG_COLOURS, LEG_TEXT, rgb255
from prrr.io.video.view import Framing, font_size, panel_pad

__all__ = ["Font", "Fonts", "panel_fonts", "PanelLayout", "panel_layout", "draw_panel", "wrap", "number_text"]

Font = ImageFont.FreeTypeFont | ImageFont.ImageFont

GREY, DARK = (110, 110, 110), (25, 25, 25)


@cache
def font(size: int, bold: bool = False, mono: bool = True) -> Font:
    """DejaVu from matplotlib's data folder (deterministic glyphs), else Pillow's default font."""
    name = ("DejaVuSansMono" if mono else "DejaVuSans") + ("-Bold" if bold else "") + ".ttf"
    spec = importlib.util.find_spec("matplotlib")
    if spec is not None and spec.submodule_search_locations:
        path = Path(spec.submodule_search_locations[0]) / "mpl-data" / "fonts" / "ttf" / name
        if path.is_file():
            return ImageFont.truetype(str(path), size)
    return ImageFont.load_default(size)


class Fonts(NamedTuple):
    """The panel's fonts, for a font size ``size`` [px]."""

    size: int
    text: Font  # labels and numbers (monospaced)
    small: Font  # units, headers, notes, the plot's labels
    title: Font  # the variant's name
    flag: Font  # the singularity flag


def panel_fonts(height: int) -> Fonts:
    """The fonts of a frame ``height`` [px] high."""
    fs = font_size(height)
    return Fonts(
        size=fs,
        text=font(fs),
        small=font(max(7, fs - 2)),
        title=font(round(1.3 * fs), bold=True, mono=False),
        flag=font(fs, bold=True, mono=False),
    )


def wrap(text: str, font: Font, width: float) -> list[str]:
    """``text`` broken at spaces into lines no wider than ``width`` [px] in ``font`` (a longer word stays whole)."""
    lines: list[str] = []
    for word in text.split():
        if lines and font.getlength(f"{lines[-1]} {word}") <= width:
            lines[-1] = f"{lines[-1]} {word}"
        else:
            lines.append(word)
    return lines


def number_text(v: float, width: int = 8) -> str:
    """A panel number, right-aligned in ``width`` characters: – where absent (NaN), ∞ where infinite."""
    if np.isnan(v):  # not there (the replay did not get to this point)
        return "–".rjust(width)
    if not np.isfinite(v):
        return "∞".rjust(width)
    if abs(v) >= 1e4:
        return f"{v:{width}.2e}"
    return f"{v:{width}.2f}"


class PanelLayout(NamedTuple):
    """Where the side panel's parts go [px], rows from the top.

    x is in image coordinates (the panel starts at ``offset``), except in ``plot_box``, which is in the
    panel's own (its axes are drawn on the panel, once). ``x0`` is the text's left edge, ``col_statics``
    and ``col_mujoco`` the right edges of the two columns of efforts; ``y_*`` the top of each row:
    title, leg legend, place along the path, φ (None on a path that does not turn), pose source, the
    column headers (efforts, then rail forces),
    τ_i, f_i of the redundant legs, the note (``note_line`` apart), ρ (None without a rail), ‖τ‖,
    cond(J_x), det(J_x); ``flag_box`` the singularity flag, ``plot_box`` the ‖τ‖ plot.
    """

    offset: int
    pad: int
    x0: int
    col_statics: float
    col_mujoco: float
    y_title: int
    y_legs: int
    y_x: int
    y_phi: int | None
    y_source: int
    y_headers: tuple[int, ...]
    y_tau: tuple[int, ...]
    y_force: tuple[int, ...]
    y_note: int
    note_line: int
    y_rho: int | None
    y_norm: int
    y_cond: int
    y_det: int
    flag_box: tuple[int, int, int, int]
    plot_box: tuple[int, int, int, int]


def note_width(frame: Framing, fonts: Fonts) -> int:
    """Width a note's lines may take [px]: the panel's, less its margins."""
    return frame.panel - 2 * panel_pad(fonts.size)


def panel_layout(frame: Framing, fonts: Fonts, rails: int, note_lines: int, turns: bool = False) -> PanelLayout:
    """The panel's layout for ``rails`` redundant legs and notes of at most ``note_lines`` lines; ``turns``:
    a row for φ under the place along the path (where the platform turns)."""
    fs = fonts.size
    cw = fonts.text.getlength("0")
    line = round(1.3 * fs)
    pad = panel_pad(fs)
    offset = frame.width - frame.panel
    x0 = offset + pad
    y_title = pad
    y_legs = y_title + round(1.6 * fs)
    y_x = y_legs + line
    y_phi = y_x + line if turns else None
    y_source = (y_phi or y_x) + line
    headers = [y_source + line]
    y_tau = tuple(headers[0] + line * (1 + i) for i in range(3))
    y = y_tau[-1] + line
    y_force: tuple[int, ...] = ()
    if rails:
        headers.append(y)
        y_force = tuple(y + line * (1 + i) for i in range(rails))
        y += line * (1 + rails)
    note_line = round(1.15 * (fs - 2))
    y_note = y
    y += note_line * note_lines
    y_rho = None
    if rails:
        y_rho = y
        y += line
    y_norm, y_cond, y_det = y, y + line, y + 2 * line
    y = y_det + line + 2
    flag_box = (x0, y, frame.width - pad, y + round(1.5 * fs))
    y += round(1.5 * fs) + round(1.6 * fs)
    h = frame.height
    plot_box = (pad, min(y, h - 5 * fs), frame.panel - pad, h - pad - fs)
    return PanelLayout(
        offset, pad, x0, x0 + 13 * cw, x0 + 22 * cw, y_title, y_legs, y_x, y_phi, y_source, tuple(headers),
        y_tau, y_force, y_note, note_line, y_rho, y_norm, y_cond, y_det, flag_box, plot_box,
    )  # fmt: skip


def draw_panel(
    frame: Framing,
    lay: PanelLayout,
    fonts: Fonts,
    name: str,
    colour: tuple[int, int, int],
    redundant: Sequence[int],
    mujoco: bool,
    column: str = "statics",
) -> tuple[Image.Image, ImageDraw.ImageDraw]:
    """The panel's static part: the variant's ``name`` by its ``colour``, the legs' legend, the rows'
    labels and the column headers (``column``: the analysed efforts', ``statics`` or ``inertia``; ``mujoco``:
    with a MuJoCo column). Returns the panel image
    (frame.panel × frame.height) and a drawing on it."""
    fs, off = fonts.size, lay.offset
    panel = Image.new("RGB", (frame.panel, frame.height), (250, 250, 250))
    d = ImageDraw.Draw(panel)
    d.line([(0, 0), (0, frame.height)], fill=(200, 200, 200), width=1)
    left = lay.x0 - off

    def label(y: int, text: str, fill: tuple[int, int, int] = DARK, font: Font | None = None) -> None:
        d.text((left, y), text, font=font or fonts.text, fill=fill)

    def header(y: int, unit: str) -> None:
        label(y, unit, GREY, fonts.small)
        d.text((lay.col_statics - off, y), column, font=fonts.small, fill=GREY, anchor="ra")
        if mujoco:
            d.text((lay.col_mujoco - off, y), "MuJoCo", font=fonts.small, fill=GREY, anchor="ra")

    _title(d, lay, fonts, name, colour, frame.panel)
    for i in range(3):
        xl = left + i * round(4.2 * fs)
        d.rectangle([xl, lay.y_legs + 2, xl + fs - 2, lay.y_legs + fs], fill=rgb255(LEG_COLOURS[i]))
        d.text((xl + fs + 1, lay.y_legs), f"leg{i + 1}", font=fonts.small, fill=(60, 60, 60))
    header(lay.y_headers[0], "[N·m]")
    for i, y in enumerate(lay.y_tau):
        label(y, f"τ{i + 1}", LEG_TEXT[i])
    if redundant:
        header(lay.y_headers[1], "[N]")
        for leg, y in zip(redundant, lay.y_force, strict=True):
            label(y, f"f{leg}", LEG_TEXT[leg - 1])
    if lay.y_rho is not None:
        label(lay.y_rho, "ρ [mm]")
    label(lay.y_norm, "‖τ‖")
    label(lay.y_cond, "cond(Jx)")
    label(lay.y_det, "det(Jx)")
    return panel, d


def _title(
    d: ImageDraw.ImageDraw, lay: PanelLayout, fonts: Fonts, name: str, colour: tuple[int, int, int], width: int
) -> None:
    """The variant's colour swatch (the figures' colour) and its name, cut with … to fit the panel ``width``."""
    fs, y, left = fonts.size, lay.y_title, lay.x0 - lay.offset
    sw = round(0.9 * fs)
    d.rectangle([left, y + 0.25 * fs, left + sw, y + 0.25 * fs + sw], fill=colour)
    title = name
    room = width - 2 * lay.pad - sw - 0.4 * fs
    while len(title) > 1 and fonts.title.getlength(title) > room:
        title = title[:-2] + "…"
    d.text((left + sw + 0.4 * fs, y), title, font=fonts.title, fill=(20, 20, 20))


def draw_plot(
    d: ImageDraw.ImageDraw,
    lay: PanelLayout,
    small: Font,
    torque_norm: np.ndarray,
    near: np.ndarray,
    along: tuple[np.ndarray, str],
) -> np.ndarray:
    """‖τ‖ along the whole path on a log scale (where the blow-up shows), near-singular points shaded.

    Args:
        torque_norm: ‖τ‖ at each of the P points, shape (P,) [N·m]; near: near-singular, shape (P,) bool.
        along: where each point is along the path, shape (P,) [m], and its name (``x`` or ``s``).

    Returns:
        the plot's point of each trajectory point, image coordinates, shape (P, 2) [px].
    """
    x0, y0, x1, y1 = lay.plot_box
    tn = np.asarray(torque_norm, dtype=float)
    fin = np.isfinite(tn) & (tn > 0)
    lo = math.floor(math.log10(np.min(tn[fin]))) if fin.any() else 0
    hi = math.ceil(math.log10(np.max(tn[fin]))) if fin.any() else 1
    hi = max(hi, lo + 1)
    n = len(tn)
    px = x0 + (x1 - x0) * (np.arange(n) / max(1, n - 1))
    val = np.where(fin, np.log10(np.where(fin, tn, 1.0)), hi)  # a singular point plots at the top
    py = y1 - (y1 - y0) * (val - lo) / (hi - lo)
    d.text((x0, y0 - 2), "‖τ‖ [N·m] along the path", font=small, fill=(60, 60, 60), anchor="ld")
    d.rectangle([x0, y0, x1, y1], fill=(255, 255, 255), outline=(190, 190, 190))
    for i in np.nonzero(near)[0]:
        xi = int(round(px[i]))
        d.line([(xi, y0 + 1), (xi, y1 - 1)], fill=(250, 205, 205))
    for k in range(lo, hi + 1):
        yk = y1 - (y1 - y0) * (k - lo) / (hi - lo)
        if k not in (lo, hi):
            d.line([(x0 + 1, yk), (x1 - 1, yk)], fill=(232, 232, 232))
        d.text(
            (x1 - 2, yk + (2 if k == hi else -1)),
            f"{10.0**k:g}",
            font=small,
            fill=(130, 130, 130),
            anchor="ra" if k == hi else "rd",
        )
    d.line(list(zip(px.tolist(), py.tolist(), strict=True)), fill=(195, 195, 195), width=1)
    xs, name = along
    d.text((x0, y1 + 1), f"{name} = {xs[0]:.3f}", font=small, fill=(120, 120, 120))
    d.text((x1, y1 + 1), f"{xs[-1]:.3f} m", font=small, fill=(120, 120, 120), anchor="ra")
    return np.stack([px + lay.offset, py], axis=-1)
