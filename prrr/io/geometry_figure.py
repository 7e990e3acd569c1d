"""The conventions figure: one pose of a manipulator, every named point and angle drawn and labelled.

Drawn from a :class:`~prrr.core.geometry.Manipulator`, a pose and its rails through the analytic core (the
inverse kinematics gives A_i, B_i, C_i and θ_i), so that the figure of the documentation is the package's own
geometry. Per leg i (in its leg's colour, :data:`prrr.io.style.LEG_COLOURS`): the rail origin O_i; the rail
(thin: the span :attr:`~prrr.core.geometry.Manipulator.rail_extent`, thick: the limits of an actuated one)
with ρ_i from O_i to the base joint A_i; the proximal link A_i B_i and its actuated angle θ_i, at A_i from the
x axis; the distal link B_i C_i and the passive elbow angle β_i, at B_i from the proximal link's direction
(MuJoCo's ``beta_i`` hinge); the platform joint C_i. On the platform: the reference point P and its
orientation φ, from the x axis to the platform frame's x axis. Every angle is counter-clockwise positive.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Arc, Polygon
from matplotlib.typing import RcKeyType

from prrr.core.geometry import Manipulator
from prrr.core.kinematics import inverse_kinematics
from prrr.io.style import LEG_COLOURS

__all__ = ["POINTS", "ANGLES", "geometry_figure", "write_geometry_figure"]

#: The point labels per leg (each an annotation whose ``xy`` is the point), then the platform's.
POINTS = ("O", "A", "B", "C")
#: The angle labels per leg (each an annotation at its arc), then the platform's ``φ``.
ANGLES = ("theta", "beta")
_TEX = {"O": "O", "A": "A", "B": "B", "C": "C", "theta": r"\theta", "beta": r"\beta", "rho": r"\rho"}
_STYLE: dict[RcKeyType, Any] = {"font.size": 9, "figure.dpi": 150, "savefig.dpi": 150, "svg.hashsalt": "prrr"}
_GREY = "#777777"


def label(name: str, leg: int | None = None) -> str:
    """The text of a label: ``$A_2$`` for ``("A", 2)``, ``$P$``, ``$\\varphi$`` (mathtext)."""
    if name == "phi":
        return r"$\varphi$"
    if leg is None:
        return f"${_TEX.get(name, name)}$"
    return f"${_TEX[name]}_{leg}$"


def _signed(angle: np.ndarray | float) -> float:
    """An angle in (−π, π] [rad]."""
    return float(np.arctan2(np.sin(angle), np.cos(angle)))


def _angle(ax: Axes, at: np.ndarray, start: float, turn: float, radius: float, text: str, colour: str) -> None:
    """An arc at ``at`` from the direction ``start`` turning by ``turn`` [rad], labelled at its middle."""
    lo, hi = sorted((start, start + turn))
    ax.add_patch(Arc(tuple(at), 2 * radius, 2 * radius, theta1=np.degrees(lo), theta2=np.degrees(hi), color=colour))
    mid = start + 0.5 * turn
    where = at + (radius + 0.018) * np.array([np.cos(mid), np.sin(mid)])  # clear of the arc [m]
    ax.annotate(text, xy=tuple(where), ha="center", va="center", color=colour, fontsize=9)


def _point(ax: Axes, at: np.ndarray, text: str, away: np.ndarray, colour: str) -> None:
    """A joint at ``at``, labelled a little off it, on the side of ``away`` (a direction)."""
    ax.plot(*at, "o", color=colour, markersize=4, markerfacecolor="white", zorder=4)
    d = away / max(float(np.hypot(*away)), 1e-12)
    ax.annotate(
        text, xy=tuple(at), xytext=tuple(10 * d), textcoords="offset points", ha="center", va="center", fontsize=10
    )


def _leg(ax: Axes, manip: Manipulator, i: int, rho: float, theta: float, joints: np.ndarray) -> None:
    """Leg ``i`` (0-based) at rail ``rho`` [m] and actuated angle ``theta`` [rad], ``joints`` = (A_i, B_i, C_i):
    its rail, ρ_i, links, joints O_i, A_i, B_i and angles θ_i, β_i."""
    A, B, C = joints
    colour, leg, l1 = LEG_COLOURS[i], i + 1, float(manip.l1[i])
    origin, u = manip.base_points[i], manip.rail_directions[i]
    normal = np.array([-u[1], u[0]])
    outside = normal if np.dot(normal, manip.base_centroid - origin) < 0 else -normal  # away from the base
    span = manip.rail_extent[i]
    ax.plot(*np.stack([origin + span[0] * u, origin + span[1] * u]).T, color=_GREY, lw=0.8, zorder=1)
    _point(ax, origin, label("O", leg), origin - manip.base_centroid, _GREY)
    if manip.redundant_mask[i]:
        lo, hi = manip.rail_limits[i]
        ax.plot(*np.stack([origin + lo * u, origin + hi * u]).T, color=colour, lw=5, alpha=0.35, solid_capstyle="butt")
        where = origin + 0.5 * rho * u + 0.035 * outside
        ax.annotate(label("rho", leg), xy=tuple(where), ha="center", va="center", color=colour)
        _point(ax, A, label("A", leg), outside, colour)
    ax.plot(*np.stack([A, B]).T, color=colour, lw=2.5, zorder=2)
    ax.plot(*np.stack([B, C]).T, color=colour, lw=1.5, zorder=2)
    _point(ax, B, label("B", leg), B - 0.5 * (A + C), colour)
    ax.plot(*np.stack([A, A + [0.45 * l1, 0.0]]).T, color=colour, lw=0.7, ls="--")
    _angle(ax, A, 0.0, theta, 0.18 * l1, label("theta", leg), colour)
    distal = float(np.arctan2(C[1] - B[1], C[0] - B[0]))
    ax.plot(*np.stack([B, B + 0.4 * (B - A)]).T, color=colour, lw=0.7, ls="--")
    _angle(ax, B, theta, _signed(distal - theta), 0.14 * l1, label("beta", leg), colour)


def geometry_figure(manip: Manipulator, pose: np.ndarray, rho: np.ndarray) -> Figure:
    """The conventions figure of ``manip`` at one pose (see the module docstring).

    Args:
        manip: the manipulator (its working mode picks the elbows).
        pose: (x [m], y [m], φ [rad]) of P, shape (3,).
        rho: full rail vector, shape (3,) [m] (0 for a leg without a rail).

    Raises:
        ValueError: a leg cannot reach the pose at those rails.
    """
    pose, rho = np.asarray(pose, dtype=float), np.asarray(rho, dtype=float)
    legs = inverse_kinematics(manip, pose, rho)
    if not legs.ok:
        raise ValueError(f"{manip.name} cannot reach the pose {pose.tolist()} at rails {rho.tolist()}")
    with matplotlib.rc_context(_STYLE):
        fig = Figure(figsize=(6.4, 5.6), layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        ax.add_patch(Polygon(manip.base_points, closed=True, fill=False, ls=":", color=_GREY, lw=0.8))
        ax.add_patch(Polygon(legs.C, closed=True, color="#dddddd", ec="#444444", lw=1.0, zorder=3))
        for i in range(3):
            _leg(ax, manip, i, float(rho[i]), float(legs.theta[i]), np.stack([legs.A[i], legs.B[i], legs.C[i]]))
            _point(ax, legs.C[i], label("C", i + 1), legs.C[i] - pose[:2], LEG_COLOURS[i])
        _platform_frame(ax, manip, pose)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(True, alpha=0.3)
        ax.set_title(
            f"{manip.name}, working mode {manip.working_mode}: P = ({pose[0]:g}, {pose[1]:g}) m, "
            f"φ = {np.degrees(pose[2]):g}°",
            fontsize=9,
        )
    return fig


def _platform_frame(ax: Axes, manip: Manipulator, pose: np.ndarray) -> None:
    """P, the fixed x direction at P (dashed) and the platform's x axis, turned by φ."""
    P, phi, r = pose[:2], float(pose[2]), 0.9 * manip.platform_radius
    ax.plot(*P, "k+", markersize=8, zorder=5)
    ax.annotate(label("P"), xy=tuple(P), xytext=(-11, -10), textcoords="offset points", fontsize=10, zorder=5)
    ax.plot(*np.stack([P, P + [r, 0.0]]).T, color="#444444", lw=0.7, ls="--", zorder=5)
    tip = P + r * np.array([np.cos(phi), np.sin(phi)])
    ax.annotate("", xy=tuple(tip), xytext=tuple(P), arrowprops={"arrowstyle": "->", "color": "k", "lw": 1.0}, zorder=5)
    _angle(ax, P, 0.0, phi, 0.55 * r, label("phi"), "k")


def write_geometry_figure(
    path: Path, manip: Manipulator | None = None, pose: np.ndarray | None = None, rho: np.ndarray | None = None
) -> Path:
    """Write :func:`geometry_figure` to ``path`` (PNG); without arguments the paper's 3-DOKR at P = (0.23,
    0.16) m, φ = 25°, with rails (0.06, 0.09, 0.06) m, which shows every label clear of the others."""
    manip = manip if manip is not None else Manipulator(redundant_legs=(1, 2, 3))
    pose = pose if pose is not None else np.array([0.23, 0.16, np.radians(25.0)])
    rho = rho if rho is not None else np.array([0.06, 0.09, 0.06])
    fig = geometry_figure(manip, pose, rho)
    with matplotlib.rc_context(_STYLE):
        fig.savefig(path, metadata={"Software": None})
    return Path(path)
