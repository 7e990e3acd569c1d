"""Checks of a drawn figure, read through matplotlib's own geometry and colours (never the drawing code).

Each check takes a figure after an Agg draw and a ``where`` (what to name in a failure) and raises
AssertionError naming the text, the axes or the mark at fault. The expectations are written here from
what a reader needs (every text in the canvas and clear of the other panels, labels that do not collide,
a legend for every kind of mark, a colour bar for every colour scale and none for a constant, numbers
that stand out from the cell under them, a log axis where values span decades), not from the figure code.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.collections import Collection, PathCollection, PolyCollection
from matplotlib.colors import to_hex, to_rgb
from matplotlib.contour import ContourSet
from matplotlib.figure import Figure
from matplotlib.image import AxesImage
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.text import Text
from matplotlib.transforms import Bbox

#: Least font size of any text [pt].
MIN_FONT_PT = 6.0
#: Least contrast ratio (WCAG 2: (L_light + 0.05) / (L_dark + 0.05)) of a number on a coloured cell: the
#: level WCAG asks of small text.
MIN_CONTRAST = 4.5
#: Positive values whose largest is this many times their smallest span two decades: a linear axis
#: squashes all but the largest into its bottom hundredth.
DECADES = 100.0
_PX = 0.5  # boxes are shrunk by this much [px] before an overlap test: touching is not overlapping


# --------------------------------------------------------------------------------------------------
# What is drawn


def legends(fig: Figure) -> list[Legend]:
    return list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]


def shown_axes(fig: Figure) -> list[Axes]:
    """The axes drawn with their frame and labels (an axes turned off draws none)."""
    return [ax for ax in fig.axes if ax.get_visible() and ax.axison]


def _drawn(t: Text) -> bool:
    return t.get_visible() and bool(t.get_text().strip())


def tick_labels(ax: Axes) -> Iterator[Text]:
    """The tick labels of ``ax`` that a draw shows (ticks inside the view, visible, with text)."""
    for axis in (ax.xaxis, ax.yaxis):
        if not axis.get_visible():
            continue
        lo, hi = sorted(axis.get_view_interval())
        tol = 1e-9 * max(abs(lo), abs(hi), 1e-300)
        for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
            if not (tick.get_visible() and lo - tol <= tick.get_loc() <= hi + tol):
                continue
            yield from (t for t in (tick.label1, tick.label2) if _drawn(t))


def axes_labels(ax: Axes, ticks: bool = True) -> list[Text]:
    """Tick labels (with ``ticks``), axis labels and titles of ``ax`` that a draw shows."""
    own = [ax.title, ax._left_title, ax._right_title]
    own += [a.label for a in (ax.xaxis, ax.yaxis) if a.get_visible()]
    return [*(tick_labels(ax) if ticks else ()), *(t for t in own if _drawn(t))]


def drawn_texts(fig: Figure, ticks: bool = True) -> list[Text]:
    """Every text a draw shows: the figure's, the legends', each shown axes' labels (tick labels with
    ``ticks``) and its own texts."""
    texts = [t for t in fig.texts if _drawn(t)]
    if fig._suptitle is not None and _drawn(fig._suptitle):
        texts.append(fig._suptitle)
    texts += [t for leg in legends(fig) if leg.get_visible() for t in leg.get_texts() if _drawn(t)]
    for ax in shown_axes(fig):
        texts += axes_labels(ax, ticks) + [t for t in ax.texts if _drawn(t)]
    return texts


def _box(t: Text, r) -> Bbox:
    """The box of a text's own characters (an annotation's leader line left out)."""
    b = Text.get_window_extent(t, r)
    return Bbox.from_extents(b.x0 + _PX, b.y0 + _PX, b.x1 - _PX, b.y1 - _PX)


def _name(ax: Axes) -> str:
    return ax.get_title() or ax.get_label() or repr(ax)


# --------------------------------------------------------------------------------------------------
# Texts


def check_text_inside(fig: Figure, where: str) -> None:
    """Every text drawn lies inside the canvas (the bounding box of all drawn artists, and each text)."""
    r = fig.canvas.get_renderer()
    W, H = fig.bbox.width, fig.bbox.height
    tight = fig.get_tightbbox(r)  # inches
    tol = 1.0 / fig.dpi
    assert tight.x0 >= -tol and tight.y0 >= -tol, (where, tight)
    assert tight.x1 <= fig.get_figwidth() + tol and tight.y1 <= fig.get_figheight() + tol, (where, tight)
    # The tight box holds every artist in the layout (tick labels too); a text kept out of it is checked alone.
    for t in drawn_texts(fig, ticks=False):
        b = t.get_window_extent(r)
        assert b.x0 >= -1 and b.y0 >= -1 and b.x1 <= W + 1 and b.y1 <= H + 1, (where, t.get_text(), b)


def check_font_sizes(fig: Figure, where: str) -> None:
    """No text is smaller than :data:`MIN_FONT_PT`."""
    for t in drawn_texts(fig):
        assert t.get_fontsize() >= MIN_FONT_PT, (where, t.get_text(), t.get_fontsize())


def check_labels_clear(fig: Figure, where: str) -> None:
    """No tick label, axis label or title of an axes overlaps another axes' frame or its labels."""
    r = fig.canvas.get_renderer()
    shown = shown_axes(fig)
    frames = {ax: ax.get_window_extent(r) for ax in shown}
    boxes = {ax: [(t, _box(t, r)) for t in axes_labels(ax)] for ax in shown}
    for a, b in itertools.permutations(shown, 2):
        for t, box in boxes[a]:
            assert not box.overlaps(frames[b]), (where, f"{t.get_text()!r} of {_name(a)!r} over {_name(b)!r}")
            for u, other in boxes[b]:
                assert not box.overlaps(other), (where, f"{t.get_text()!r} of {_name(a)!r} over {u.get_text()!r}")


def check_annotations_apart(fig: Figure, where: str) -> None:
    """The texts placed in an axes (annotations, numbers on cells) lie inside its frame, no two intersecting."""
    r = fig.canvas.get_renderer()
    for ax in shown_axes(fig):
        frame = ax.get_window_extent(r)
        placed = [(t, _box(t, r)) for t in ax.texts if _drawn(t)]
        for t, box in placed:
            inside = (
                frame.x0 - 1 <= box.x0 and box.x1 <= frame.x1 + 1 and frame.y0 - 1 <= box.y0 and box.y1 <= frame.y1 + 1
            )
            assert inside, (where, f"{t.get_text()!r} leaves {_name(ax)!r}")
        for (t, a), (u, b) in itertools.combinations(placed, 2):
            assert not a.overlaps(b), (where, f"{t.get_text()!r} and {u.get_text()!r} intersect in {_name(ax)!r}")


# --------------------------------------------------------------------------------------------------
# Legends and colour scales


def line_points(line: Line2D, n: int = 20) -> np.ndarray:
    """Display coordinates along a drawn line, its vertices and ``n`` points on each segment."""
    xy = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if len(xy) < 2:
        return xy
    t = np.linspace(0.0, 1.0, n)[None, :, None]
    return (xy[:-1, None, :] + t * (xy[1:] - xy[:-1])[:, None, :]).reshape(-1, 2)


def check_legends_clear(fig: Figure, where: str) -> None:
    """No legend overlaps an axes' data area, nor any plotted point of any line."""
    r = fig.canvas.get_renderer()
    for leg in legends(fig):
        box = leg.get_window_extent(r)
        for ax in fig.axes:
            if not ax.get_visible():
                continue
            area = ax.get_window_extent(r)
            assert not box.overlaps(area), (where, "legend over the axes", [t.get_text() for t in leg.get_texts()])
            for line in ax.lines:
                pts = line_points(line)
                inside_ax = (
                    (pts[:, 0] >= area.x0) & (pts[:, 0] <= area.x1) & (pts[:, 1] >= area.y0) & (pts[:, 1] <= area.y1)
                )
                pts = pts[inside_ax]
                hit = (pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1)
                assert not hit.any(), (where, line.get_label())


def check_log_labels(fig: Figure, where: str) -> None:
    """Log axes: each label is a plain number equal to its tick (1, 10, 100, not 10^k or 5×10^0)."""
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() != "log":
                continue
            lo, hi = sorted(axis.get_view_interval())
            labelled = 0
            for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
                loc = tick.get_loc()
                for label in (tick.label1, tick.label2):  # a colour bar's labels are its label2
                    text = label.get_text()
                    if not (lo <= loc <= hi) or not text or not label.get_visible():
                        continue
                    assert not any(c in text for c in "$^×\\"), (where, text)
                    assert float(text) == pytest.approx(loc, rel=1e-6), (where, text, loc)
                    labelled += 1
            assert labelled >= 2, (where, "a log axis with fewer than two labels")


def handle_styles(fig: Figure) -> tuple[set, set]:
    """(line style, marker) of every legend handle, and the face colours of legend patches."""
    styles, faces = set(), set()
    for leg in legends(fig):
        stack = list(leg.legend_handles)
        while stack:
            h = stack.pop()
            if isinstance(h, tuple):
                stack.extend(h)
            elif hasattr(h, "get_linestyle") and hasattr(h, "get_marker"):
                styles.add((h.get_linestyle(), h.get_marker()))
            elif hasattr(h, "get_facecolor"):
                faces.add(to_hex(h.get_facecolor(), keep_alpha=False))
    return styles, faces


def check_marks_explained(fig: Figure, where: str) -> None:
    """Every kind of line (style, marker) and every shaded band (its colour) has a legend entry."""
    styles, faces = handle_styles(fig)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for line in ax.lines:
            assert (line.get_linestyle(), line.get_marker()) in styles, (where, line.get_label(), line.get_marker())
        for patch in ax.patches:
            assert to_hex(patch.get_facecolor(), keep_alpha=False) in faces, (where, "an unexplained band")


def _hex(c) -> str:
    return to_hex(c, keep_alpha=False)


def _line_kind(line: Line2D) -> tuple:
    return ("line", line.get_linestyle(), line.get_marker(), _hex(line.get_color()))


def _colour_mapped(c: Collection) -> bool:
    """A collection coloured through a colour map (a mesh, a coloured scatter): a colour bar explains it."""
    return not isinstance(c, ContourSet) and c.get_array() is not None


def _faces(c: Collection) -> set[tuple]:
    return {("face", _hex(f)) for f in np.atleast_2d(c.get_facecolor()) if len(f) and f[3] > 0}


def mark_kinds(ax: Axes) -> set[tuple]:
    """What a reader must tell apart in ``ax``: each kind of line (style, marker, colour), each colour of
    a shaded band or filled region, each kind of scatter point; colour-mapped meshes and images excluded
    (their colour bar explains them, see :func:`check_colour_scales`), and so are filled contours with one."""
    kinds = {_line_kind(line) for line in ax.lines if len(line_points(line, 1)) and line.get_visible()}
    kinds |= {("face", _hex(p.get_facecolor())) for p in ax.patches if p.get_visible() and p.get_fill()}
    for c in ax.collections:
        if not c.get_visible() or _colour_mapped(c) or (isinstance(c, ContourSet) and c.colorbar is not None):
            continue
        if isinstance(c, PathCollection):
            kinds |= {("points", _hex(f)) for f in np.atleast_2d(c.get_facecolor()) if len(f)}
        elif isinstance(c, ContourSet | PolyCollection):
            kinds |= _faces(c)
    return kinds


def legend_kinds(fig: Figure) -> set[tuple]:
    """The kinds of mark the figure's legends show (every artist drawn in a legend's handle boxes)."""
    kinds: set[tuple] = set()
    for leg in legends(fig):
        for a in leg.findobj(Line2D):
            kinds.add(_line_kind(a))
        for p in leg.findobj(Patch):
            if p is not leg.legendPatch and p.get_fill():
                kinds.add(("face", _hex(p.get_facecolor())))
        for c in leg.findobj(PathCollection):
            kinds |= {("points", _hex(f)) for f in np.atleast_2d(c.get_facecolor()) if len(f)}
    return kinds


def check_legend_explains(fig: Figure, where: str) -> None:
    """Where a figure shows more than one kind of mark, a legend shows each of them: the same mark, or a
    line of its style and marker in another colour (a neutral "dotted: ...") and an entry of its colour."""
    marks = set().union(*(mark_kinds(ax) for ax in shown_axes(fig)))
    if len(marks) <= 1:
        return
    shown = legend_kinds(fig)
    styles = {k[1:3] for k in shown if k[0] == "line"}
    colours = {k[-1] for k in shown}
    missing = [k for k in marks if k not in shown and not (k[0] == "line" and k[1:3] in styles and k[-1] in colours)]
    assert not missing, (where, "marks without a legend entry", sorted(missing))


def mappables(ax: Axes) -> list[ScalarMappable]:
    return [
        m for m in [*ax.images, *ax.collections] if m.get_visible() and (isinstance(m, AxesImage) or _colour_mapped(m))
    ]


def _finite(m: ScalarMappable) -> np.ndarray:
    data = np.ma.masked_invalid(np.ma.asarray(m.get_array(), dtype=float))
    return np.asarray(data.compressed())


def check_colour_scales(fig: Figure, where: str) -> None:
    """A colour bar for every colour scale, none for a constant (whose axes says "constant" instead)."""
    bars = [m.colorbar for ax in fig.axes for m in mappables(ax) if m.colorbar is not None]
    scales = {(b.mappable.get_cmap().name, float(b.norm.vmin), float(b.norm.vmax)) for b in bars}
    for b in bars:
        assert float(b.norm.vmin) < float(b.norm.vmax), (where, "a colour bar over a constant", b.norm.vmin)
    for ax in shown_axes(fig):
        for m in mappables(ax):
            values = _finite(m)
            if values.size and values.min() == values.max():
                said = " ".join(t.get_text() for t in [ax.title, *ax.texts])
                assert m.colorbar is None and "constant" in said, (where, _name(ax), "a constant without saying so")
            elif values.size:
                assert (m.get_cmap().name, float(m.norm.vmin), float(m.norm.vmax)) in scales, (where, _name(ax))


def luminance(rgb) -> float:
    """WCAG 2's relative luminance of an sRGB colour."""
    c = np.asarray(rgb[:3], dtype=float)
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return float(lin @ [0.2126, 0.7152, 0.0722])


def contrast(a, b) -> float:
    la, lb = sorted((luminance(a), luminance(b)))
    return (lb + 0.05) / (la + 0.05)


def _cell_colour(im: AxesImage, x: float, y: float) -> np.ndarray | None:
    """The RGBA an image draws at data position (x, y); None outside it or where it is transparent."""
    rgba = im.to_rgba(im.get_array())
    ny, nx = rgba.shape[:2]
    left, right, bottom, top = im.get_extent()
    j = int(np.floor((x - left) / (right - left) * nx))
    i = (
        int(np.floor((y - top) / (bottom - top) * ny))
        if im.origin == "upper"
        else int(np.floor((y - bottom) / (top - bottom) * ny))
    )
    if not (0 <= i < ny and 0 <= j < nx) or rgba[i, j, 3] == 0:
        return None
    return np.asarray(rgba[i, j], dtype=float) / (255.0 if rgba.dtype == np.uint8 else 1.0)


def check_cell_contrast(fig: Figure, where: str) -> None:
    """A text on an image's cell stands out from the cell's colour (contrast ≥ :data:`MIN_CONTRAST`)."""
    bad = []
    for ax in shown_axes(fig):
        for t in (t for t in ax.texts if _drawn(t) and t.get_transform() == ax.transData):
            x, y = t.get_position()
            for im in ax.images:
                cell = _cell_colour(im, x, y)
                if cell is not None and (ratio := contrast(to_rgb(t.get_color()), cell)) < MIN_CONTRAST:
                    bad.append((round(ratio, 2), t.get_text(), _hex(t.get_color()), "on", _hex(cell)))
    assert not bad, (where, f"{len(bad)} numbers hard to read, the worst", sorted(bad)[:3])


def _data(ax: Axes) -> tuple[np.ndarray, np.ndarray]:
    """The x and y data values of the lines and scatter points of ``ax``."""
    xy = [np.asarray(line.get_xydata(), dtype=float).reshape(-1, 2) for line in ax.lines]
    xy += [
        np.asarray(c.get_offsets(), dtype=float).reshape(-1, 2) for c in ax.collections if isinstance(c, PathCollection)
    ]
    both = np.concatenate(xy) if xy else np.empty((0, 2))
    return both[:, 0], both[:, 1]


def check_log_where_decades(fig: Figure, where: str) -> None:
    """An axis whose data are all positive and span :data:`DECADES` or more is a log axis."""
    for ax in shown_axes(fig):
        for values, axis in zip(_data(ax), (ax.xaxis, ax.yaxis), strict=True):
            v = values[np.isfinite(values)]
            if len(np.unique(v)) >= 2 and v.min() > 0 and v.max() / v.min() >= DECADES:
                assert axis.get_scale() == "log", (where, _name(ax), axis.axis_name, v.min(), v.max())


#: Every property a figure of the project keeps (tests/test_figure_properties.py checks each figure kind
#: once); :data:`ACROSS` those cheap enough to check on every figure of many experiments (the labels'
#: clearance, which measures every tick label, is left to the one check of each kind).
ALL = (
    check_text_inside,
    check_font_sizes,
    check_labels_clear,
    check_annotations_apart,
    check_legends_clear,
    check_marks_explained,
    check_legend_explains,
    check_colour_scales,
    check_cell_contrast,
    check_log_where_decades,
    check_log_labels,
)
ACROSS = tuple(c for c in ALL if c is not check_labels_clear)
