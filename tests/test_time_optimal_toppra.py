"""prrr's TOPP-RA (prrr.optim.time_optimal) against the ``toppra`` package, its independent oracle.

toppra's TOPPRA (seidel solver wrapper, interpolation scheme, the same gridpoints) gets the canonical
constraint built by benchmarks.toppra_comparison straight from path_efforts and the limits, not from prrr's
own rows, LPs or passes. Skipped where toppra is not installed (it is in the ``dev`` extra).

- A regular path (the 1-DOKR's swinging rail over the line's first 0.12 m; test_time_optimal's limit sets):
  the two minimum times agree to 1e-6 relative and the profiles ṡ to 1e-5. Why 1e-6: both solve the same
  discretised problem exactly (prrr by vertices, toppra by Seidel's LP); what differs is toppra's rounding:
  its forward pass lowers every ṡ²_{i+1} by 1e-8 [m²/s²] and its LPs keep rows to 1e-8 absolute, with ṡ² of
  1e-3..1 m²/s² here; measured 1.8e-8 and 4.7e-8.
- The paper's 2-DOKR on its path DP's schedule (benchmarks.bench_time_optimal): 2e-3. Its rails' curvature
  (|ρ''| up to 6e3 /m on 1 mm steps) brings the profile almost to rest at two gridpoints (s = 0.065 and
  0.103 m), where ṡ² is the difference of two nearly equal numbers: 1e-17 in prrr, 4e-7 m²/s² in toppra;
  the time of the four intervals around them moves by 1.8e-3 s, 7.8e-4 of 2.31 s (measured).
- Where prrr reports no traversal: toppra fails too (uncontrollable, at a gridpoint inside prrr's stretch)
  for the 1-DOKR, and for the 2-DOKR on the grid 4× finer. Where toppra answers with a traversal, it is
  not one: the 3-RRR's breaks the torque limit 2× and more inside an interval by the singularity (toppra
  keeps the limits only at the gridpoints, which it passes at speed), and the 3-DOKR's ends at a pose that
  its rails cannot hold at rest (toppra never asks the ends to hold): both judged by dynamic_efforts.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("toppra")

from benchmarks.bench_time_optimal import LIMITS  # noqa: E402
from benchmarks.toppra_comparison import Case, case, check, solve_prrr, solve_toppra  # noqa: E402
from prrr.core import paper  # noqa: E402
from prrr.core.geometry import Manipulator  # noqa: E402
from prrr.core.inertia import MassModel  # noqa: E402
from prrr.core.kinematics import inverse_kinematics  # noqa: E402
from prrr.core.splines import interpolant  # noqa: E402
from prrr.core.statics import efforts  # noqa: E402
from prrr.optim.time_optimal import TimeLimits  # noqa: E402


def regular() -> Case:
    """The 1-DOKR on the line's regular first 0.12 m, its rail swinging 0.075 ± 0.02 m (121 points)."""
    manip = Manipulator(redundant_legs=(1,))
    s = np.linspace(0.0, 0.12, 121)
    rail = 0.075 + 0.02 * np.sin(2 * np.pi * s / 0.12)
    empty = np.zeros((0, 3))
    spline = interpolant(s, rail[:, None], rest=False)
    base = Case(manip, MassModel.from_material(manip), s, *[empty] * 6, np.array(paper.WRENCH), spline)
    return base.at(s)


def regular_limits(c: Case) -> dict[str, TimeLimits]:
    """test_time_optimal's limit sets, from the static peaks along the path."""
    e = efforts(c.manip, inverse_kinematics(c.manip, c.poses, c.rho), c.wrench)
    tau, force = float(np.max(np.abs(e.tau))), float(np.max(np.abs(e.force)))
    return {
        "efforts": TimeLimits(torque_max=1.5 * tau, rail_force_max=1.5 * force),
        "every": TimeLimits(
            torque_max=(1.5 * tau, 1.3 * tau, 1.6 * tau),
            rail_force_max=1.5 * force,
            rail_speed_max=0.3,
            rail_accel_max=20.0,
            speed_max=1.0,
        ),
        "speed": TimeLimits(torque_max=1.5 * tau, rail_force_max=1.5 * force, speed_max=0.5),
    }


@pytest.fixture(scope="module")
def line() -> dict[str, Case]:
    return {name: case(name) for name in paper.VARIANTS}


@pytest.mark.parametrize("which", ["efforts", "every", "speed"])
def test_on_a_regular_path_the_two_agree_to_rounding(which):
    c = regular()
    limits = regular_limits(c)[which]
    mine, theirs = solve_prrr(c, limits), solve_toppra(c, limits)
    assert mine.min_time is not None and theirs.min_time is not None and theirs.code == "Ok"
    assert theirs.min_time == pytest.approx(mine.min_time, rel=1e-6)
    assert theirs.s_dot is not None
    np.testing.assert_allclose(theirs.s_dot[1:-1], mine.s_dot[1:-1], rtol=1e-5)


def test_on_the_paper_line_the_2dokr_times_agree(line):
    mine, theirs = solve_prrr(line["2-DOKR"], LIMITS), solve_toppra(line["2-DOKR"], LIMITS)
    assert mine.min_time is not None and theirs.min_time is not None
    assert theirs.min_time == pytest.approx(mine.min_time, rel=2e-3)


def _toppra_fails_inside_prrr_stretch(c: Case) -> None:
    mine, theirs = solve_prrr(c, LIMITS), solve_toppra(c, LIMITS)
    assert mine.min_time is None and mine.no_traversal is not None
    assert theirs.code == "FailUncontrollable" and theirs.min_time is None
    assert theirs.uncontrollable_at is not None
    assert mine.no_traversal.from_s <= theirs.uncontrollable_at <= mine.no_traversal.to_s


def test_where_prrr_has_no_traversal_toppra_fails_in_the_same_stretch(line):
    _toppra_fails_inside_prrr_stretch(line["1-DOKR"])
    dokr = line["2-DOKR"]
    _toppra_fails_inside_prrr_stretch(dokr.at(np.linspace(dokr.s[0], dokr.s[-1], 4 * (dokr.s.size - 1) + 1)))


def test_toppra_traversals_where_prrr_has_none_break_a_limit(line):
    rrr, dokr = line["3-RRR"], line["3-DOKR"]
    for c, limit in ((rrr, "torque_max"), (dokr, "rail_force_max")):
        stop = solve_prrr(c, LIMITS).no_traversal
        assert stop is not None and stop.limit == limit
        theirs = solve_toppra(c, LIMITS)
        assert theirs.code == "Ok" and theirs.s_dot is not None and theirs.s_ddot is not None
        judged = check(c, LIMITS, theirs.s_dot, theirs.s_ddot)
        if c is rrr:  # through the singularity at x = 0.405 m, between two gridpoints
            assert judged["inside_intervals"] > 2.0
        else:  # the end at s = 0.23 m, prrr's stretch: the static rail force alone breaks the limit
            assert stop.from_s == stop.to_s == c.s[-1]
            assert judged["at_rest_at_the_ends"] > 1.0
