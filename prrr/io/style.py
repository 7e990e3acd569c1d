"""Colours shared by the figures and the video: one per leg, one per variant (stable, by its name).

A variant keeps its colour from one experiment to the next: the paper's variants have fixed colours
(:data:`PAPER_COLOURS`, the 3-RRR always near-black) and any other name picks one of
:data:`OTHER_COLOURS` by a hash of the name (SHA-256, so the same in every process and on every
machine), whatever the other variants of the experiment and their order. Red (:data:`SINGULAR`) marks
near-singular points everywhere; no leg or variant has it. A text on a coloured cell is black or white,
whichever contrasts more with the cell (:func:`text_on`).
"""

from __future__ import annotations

import hashlib

import numpy as np

__all__ = [
    "LEG_COLOURS",
    "SINGULAR",
    "REFERENCE",
    "PAPER_COLOURS",
    "OTHER_COLOURS",
    "variant_colour",
    "rgb",
    "luminance",
    "text_on",
]

#: Colour of leg 1, 2, 3 (its actuator's torque τ_i, its rail ρ_i, its links in the video): blue, orange, green.
LEG_COLOURS = ("#1f6bcc", "#ed730d", "#269e33")

#: Near-singular points, the Type II locus, a singular platform.
SINGULAR = "#d90d1a"

#: The non-redundant reference, the paper's 3-RRR.
REFERENCE = "#222222"

#: The paper's variants (experiments/paper.yaml): fixed colours, none of them a leg's or red.
PAPER_COLOURS = {
    "3-RRR": REFERENCE,
    "1-DOKR": "#7570b3",
    "2-DOKR": "#1b9e77",
    "3-DOKR": "#a6761d",
    "1-DOKR path": "#e7298a",
    "2-DOKR path": "#98981a",
    "3-DOKR path": "#17a2b8",
}

#: Colours of other variant names, chosen by a hash of the name (neither near-black nor red).
OTHER_COLOURS = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#17becf",
    "#6a3d9a",
    "#b15928",
    "#33a02c",
)


def variant_colour(name: str) -> str:
    """The colour of a variant, ``#rrggbb``: :data:`PAPER_COLOURS` for the paper's names, else one of
    :data:`OTHER_COLOURS` by the SHA-256 of the name (stable across experiments, runs and machines)."""
    if name in PAPER_COLOURS:
        return PAPER_COLOURS[name]
    digest = hashlib.sha256(name.encode("utf-8")).digest()
    return OTHER_COLOURS[int.from_bytes(digest[:8], "big") % len(OTHER_COLOURS)]


def rgb(colour: str) -> tuple[float, float, float]:
    """``#rrggbb`` as (r, g, b) in [0, 1]."""
    c = colour.lstrip("#")
    return tuple(int(c[i : i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore[return-value]


def luminance(colour: str | tuple[float, ...]) -> float:
    """The relative luminance (WCAG 2) of ``#rrggbb`` or (r, g, b[, a]) in [0, 1]: 0 black, 1 white."""
    c = np.asarray(rgb(colour) if isinstance(colour, str) else colour[:3], dtype=float)
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return float(linear @ (0.2126, 0.7152, 0.0722))


def text_on(colour: str | tuple[float, ...]) -> str:
    """Black or white, whichever stands out more from ``colour`` (the higher WCAG contrast ratio
    (L_light + 0.05) / (L_dark + 0.05)); at worst the ratio is 4.58, above the 4.5 WCAG asks of small text."""
    lum = luminance(colour)
    return "#000000" if (lum + 0.05) / 0.05 >= 1.05 / (lum + 0.05) else "#ffffff"
