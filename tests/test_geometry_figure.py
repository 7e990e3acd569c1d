"""The conventions figure (prrr.io.geometry_figure): every label is where the geometry puts its point or angle.

The points are recomputed here from the manipulator's definition (O_i, A_i = O_i + ρ_i (cos α_i, sin α_i),
C_i = P + R(φ) c_i, and B_i from the two link lengths and the elbow side of the working mode), not from
the inverse kinematics the figure draws with.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from matplotlib.patches import Arc
from matplotlib.text import Annotation

import prrr
from prrr.io.geometry_figure import geometry_figure, label, write_geometry_figure

ROOT = Path(__file__).resolve().parent.parent
GENERAL = prrr.Manipulator(
    base_points=[[0.0, 0.0], [0.56, 0.04], [0.22, 0.52]],
    platform_points=[[-0.07, -0.045], [0.085, -0.035], [-0.015, 0.075]],
    rail_angles=np.radians([75, 165, -60]),
    rail_limits=[(-0.05, 0.05), (-0.04, 0.06), (-0.06, 0.03)],
    redundant_legs=[1, 3],
    working_mode="+-+",
)


def _annotations(fig) -> dict[str, np.ndarray]:
    (ax,) = fig.axes
    return {a.get_text(): np.asarray(a.xy, dtype=float) for a in ax.texts if isinstance(a, Annotation) and a.get_text()}


def _arcs(fig) -> list[tuple[np.ndarray, float, float]]:
    (ax,) = fig.axes
    return [(np.asarray(p.center), p.theta1, p.theta2) for p in ax.patches if isinstance(p, Arc)]


def _arc_at(arcs, centre: np.ndarray) -> tuple[float, float]:
    found = [(t1, t2) for c, t1, t2 in arcs if np.allclose(c, centre, atol=1e-12)]
    assert found, f"no arc at {centre}"
    return found[0]


@pytest.mark.parametrize(
    ("manip", "pose", "rho"),
    [
        (prrr.Manipulator(redundant_legs=(1, 2, 3)), [0.23, 0.16, np.radians(25.0)], [0.06, 0.09, 0.06]),
        (GENERAL, [0.27, 0.2, np.radians(10.0)], [0.01, 0.0, -0.02]),
    ],
)
def test_every_point_and_angle_is_labelled_where_it_is(manip, pose, rho):
    pose, rho = np.array(pose), np.array(rho)
    fig = geometry_figure(manip, pose, rho)
    shown, arcs = _annotations(fig), _arcs(fig)
    phi = pose[2]
    rot = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    expected = {label("P"), label("phi")}
    for i in range(3):
        leg, l1, l2 = i + 1, manip.l1[i], manip.l2[i]
        redundant = leg in manip.redundant_legs
        origin = manip.base_points[i]
        alpha = manip.rail_angles[i]
        A = origin + rho[i] * np.array([np.cos(alpha), np.sin(alpha)])
        C = pose[:2] + rot @ manip.platform_points[i]
        B = shown[label("B", leg)]
        assert np.linalg.norm(B - A) == pytest.approx(l1, abs=1e-12)
        assert np.linalg.norm(C - B) == pytest.approx(l2, abs=1e-12)
        side = (C - A)[0] * (B - A)[1] - (C - A)[1] * (B - A)[0]  # > 0: the elbow on the left of A -> C, the mode's '+'
        assert (side > 0) == (manip.working_mode[i] == "+")
        np.testing.assert_allclose(shown[label("O", leg)], origin, atol=1e-15)
        np.testing.assert_allclose(shown[label("C", leg)], C, atol=1e-12)
        if redundant:
            np.testing.assert_allclose(shown[label("A", leg)], A, atol=1e-12)
            expected |= {label("A", leg), label("rho", leg)}
        theta = np.degrees(np.arctan2(*(B - A)[::-1]))
        assert _arc_at(arcs, A) == pytest.approx(tuple(sorted((0.0, theta))), abs=1e-9)
        distal = np.degrees(np.arctan2(*(C - B)[::-1]))
        beta = (distal - theta + 180.0) % 360.0 - 180.0
        assert _arc_at(arcs, B) == pytest.approx(tuple(sorted((theta, theta + beta))), abs=1e-9)
        expected |= {label(name, leg) for name in ("O", "B", "C", "theta", "beta")}
    assert _arc_at(arcs, pose[:2]) == pytest.approx(tuple(sorted((0.0, np.degrees(phi)))), abs=1e-9)
    assert set(shown) == expected
    for leg in {1, 2, 3} - set(manip.redundant_legs):
        assert label("A", leg) not in shown  # a leg without a rail: A_i is O_i, labelled once


def test_a_pose_out_of_reach_is_refused():
    with pytest.raises(ValueError, match="cannot reach"):
        geometry_figure(prrr.Manipulator(), np.array([0.9, 0.9, 0.0]), np.zeros(3))


def test_the_committed_figure_is_the_one_the_package_draws(tmp_path):
    """README.md shows docs/images/geometry.png (the site draws its own when built): it must be current."""
    fresh = matplotlib.image.imread(write_geometry_figure(tmp_path / "geometry.png"))
    committed = matplotlib.image.imread(ROOT / "docs" / "images" / "geometry.png")
    assert fresh.shape == committed.shape
    assert np.mean(np.abs(fresh - committed)) < 0.005  # text rendering may differ by a pixel's shade
