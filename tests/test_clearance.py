"""Link clearance (``constraints.link_clearance_min``): the distance, the constraint every optimiser keeps, the outputs.

The distances are checked against two computations written here: dense sampling of both segments, and a
closed form of another kind (the least of the four endpoint-to-segment distances, 0 where the segments
cross properly). The pairs that count are enumerated here from their definition, not from
:data:`prrr.core.clearance.PAIRS`; the optimisers' rails are re-checked from the CSV's own columns.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from conftest import PAPER_WRENCH
from hypothesis import given, settings
from hypothesis import strategies as st
from random_machines import random_machine

from prrr.app.run import run_experiment
from prrr.config.experiment import parse_experiment
from prrr.core import clearance
from prrr.core.clearance import PAIRS, Segment, link_clearance, segment_distance2
from prrr.core.constraints import INFEASIBLE_BASE, Constraints, clearance_excess, violation
from prrr.core.geometry import Manipulator
from prrr.core.kinematics import inverse_kinematics
from prrr.core.objective import fast_objective_values, fast_rail_objective, objective_values
from prrr.core.singularity import indicators
from prrr.core.statics import efforts
from prrr.io.maps import write_maps
from prrr.io.summary import summary_table
from prrr.optim.lattice import Lattice
from prrr.study.variant import run_variant
from prrr.study.workspace import workspace_maps

SETTINGS = settings(max_examples=30, deadline=None, derandomize=True)


# --------------------------------------------------------------------------------------------------
# Independent distances


def _point_segment(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points x to segments a–b (..., 2), by projection onto the segment."""
    w = b - a
    ww = np.sum(w * w, axis=-1)
    t = np.clip(np.sum((x - a) * w, axis=-1) / np.where(ww > 0.0, ww, 1.0), 0.0, 1.0)
    return np.linalg.norm(x - a - t[..., None] * w, axis=-1)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def endpoint_distance(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Distance between segments a–b and c–d (..., 2): 0 where they cross properly, else the least of the
    four endpoint-to-segment distances (a touching endpoint is one of them, at 0)."""
    ends = np.minimum.reduce(
        [_point_segment(a, c, d), _point_segment(b, c, d), _point_segment(c, a, b), _point_segment(d, a, b)]
    )
    crosses = (_cross(b - a, c - a) * _cross(b - a, d - a) < 0.0) & (_cross(d - c, a - c) * _cross(d - c, b - c) < 0.0)
    return np.where(crosses, 0.0, ends)


def sampled_distance(a, b, c, d, n: int = 401) -> tuple[float, float]:
    """The least distance between n points evenly along each of two segments, and how far above the true
    distance it may be: half the two sample spacings."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    p, q = a + s * (b - a), c + s * (d - c)
    gap = np.min(np.linalg.norm(p[:, None, :] - q[None, :, :], axis=-1))
    return float(gap), 0.5 * (np.linalg.norm(b - a) + np.linalg.norm(d - c)) / (n - 1)


def _segment(a: np.ndarray, b: np.ndarray) -> Segment:
    w = b - a
    ww = np.sum(w * w, axis=-1)
    return Segment(
        a[..., 0], a[..., 1], w[..., 0], w[..., 1], ww, np.where(ww > 0.0, 1.0 / np.where(ww > 0, ww, 1), 0.0)
    )


coordinate = st.floats(-1.0, 1.0, allow_nan=False, width=64)
point = st.tuples(coordinate, coordinate).map(np.array)


@st.composite
def segment_pairs(draw):
    """Two segments in general position, parallel or collinear, crossing, touching, or a point first."""
    a, b, c, d = (draw(point) for _ in range(4))
    kind = draw(st.sampled_from(["general", "parallel", "collinear", "touching", "point", "crossing"]))
    if kind == "parallel":
        b = a + draw(st.floats(-2.0, 2.0)) * (d - c)
    elif kind == "collinear":
        a, b = c + draw(st.floats(-2.0, 2.0)) * (d - c), c + draw(st.floats(-2.0, 2.0)) * (d - c)
    elif kind == "touching":
        a = c + draw(st.floats(0.0, 1.0)) * (d - c)
    elif kind == "point":
        b = a
    elif kind == "crossing":
        m = c + draw(st.floats(0.05, 0.95)) * (d - c)
        a, b = m - draw(st.floats(0.05, 1.0)) * (b - a), m + draw(st.floats(0.05, 1.0)) * (b - a)
    if np.linalg.norm(d - c) < 1e-3:  # the second segment has a positive length (a link)
        d = c + np.array([0.5, 0.25])
    return a, b, c, d


@SETTINGS
@given(segment_pairs())
def test_segment_distance_is_the_brute_force_one(ends):
    a, b, c, d = ends
    got = math.sqrt(float(segment_distance2(_segment(a, b), _segment(c, d))))
    np.testing.assert_allclose(got, endpoint_distance(a, b, c, d), atol=1e-12)
    sampled, slack = sampled_distance(a, b, c, d)
    assert got <= sampled + 1e-12 and sampled <= got + slack + 1e-12


def pairs_by_definition() -> list[tuple[str, str]]:
    """The pairs that can collide, from the definition: links of different legs; a proximal link and every
    platform edge; a distal link and the edge that does not end at its own joint."""
    links = [(kind, leg) for kind in ("proximal", "distal") for leg in range(3)]
    out = [(f"{k1} {l1 + 1}", f"{k2} {l2 + 1}") for (k1, l1), (k2, l2) in _combos(links) if l1 != l2]
    edges = {"edge C1C2": (0, 1), "edge C2C3": (1, 2), "edge C3C1": (2, 0)}
    for leg in range(3):
        out += [(e, f"proximal {leg + 1}") for e in edges]
        out += [(e, f"distal {leg + 1}") for e, ends in edges.items() if leg not in ends]
    return out


def _combos(items):
    return [(a, b) for i, a in enumerate(items) for b in items[i + 1 :]]


def ends_of(legs, name: str) -> tuple[np.ndarray, np.ndarray]:
    """The end points of a named segment (``proximal 2``, ``edge C3C1``) at a batch of configurations."""
    kind, which = name.split()
    if kind == "edge":
        return legs.C[..., int(which[1]) - 1, :], legs.C[..., int(which[3]) - 1, :]
    i = int(which) - 1
    return (legs.A[..., i, :], legs.B[..., i, :]) if kind == "proximal" else (legs.B[..., i, :], legs.C[..., i, :])


def test_the_pairs_are_those_of_the_definition():
    named = sorted((clearance.SEGMENTS[i], clearance.SEGMENTS[j]) for i, j in PAIRS)
    assert named == sorted(pairs_by_definition()) and len(PAIRS) == 24


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), legs=st.sampled_from([(), (1,), (2, 3), (1, 2, 3)]))
def test_clearance_of_random_machines_is_the_brute_force_one(seed, legs):
    machine = random_machine(np.random.default_rng(seed), legs, states=2)
    if machine is None:
        return
    got = link_clearance(machine.manip, machine.legs)
    closed = np.min(
        [endpoint_distance(*ends_of(machine.legs, p), *ends_of(machine.legs, q)) for p, q in pairs_by_definition()],
        axis=0,
    )
    np.testing.assert_allclose(got, closed, atol=1e-12)
    for s in range(1):
        sampled = [
            sampled_distance(*(e[s] for e in ends_of(machine.legs, p) + ends_of(machine.legs, q)), n=201)
            for p, q in pairs_by_definition()
        ]
        least, slack = min(sampled)
        assert got[s] <= least + 1e-12 and least <= got[s] + max(sl for _, sl in sampled) + 1e-12


def test_crossing_links_have_no_clearance_and_a_limit_of_zero_refuses_them():
    """Leg 2 of the paper's machine under the platform at x = 0.45 m (its proximal link across edge C3C1)."""
    manip = Manipulator()
    legs = inverse_kinematics(manip, np.array([[0.30, 0.144, 0.0], [0.45, 0.144, 0.0]]))
    d = link_clearance(manip, legs)
    assert d[0] > 0.1 and d[1] == 0.0
    a, b = ends_of(legs, "proximal 2")
    c, e = ends_of(legs, "edge C3C1")
    assert endpoint_distance(a[1], b[1], c[1], e[1]) == 0.0
    np.testing.assert_array_equal(clearance_excess(d, 0.0), [0.0, 1.0])
    np.testing.assert_allclose(clearance_excess(d, 0.2), [max(0.0, 1.0 - d[0] / 0.2), 1.0])


# --------------------------------------------------------------------------------------------------
# The fused kernel: the same number, on random candidates and on lattices


@pytest.mark.parametrize("legs", [(), (1,), (2, 3), (1, 2, 3)])
@pytest.mark.parametrize("limit", [0.0, 0.03])
def test_fused_violation_is_the_analytic_one(legs, limit):
    rng = np.random.default_rng(len(legs) + 11)
    manip = Manipulator(redundant_legs=legs)
    n = 3000
    pose = np.stack([rng.uniform(0.25, 0.48, n), rng.uniform(0.05, 0.25, n), rng.uniform(-0.3, 0.3, n)], axis=-1)
    rho = np.where(manip.redundant_mask, rng.uniform(0.05, 0.10, (n, 3)), 0.0)
    limits = Constraints(link_clearance_min=limit, torque_max=20.0)
    with np.errstate(all="ignore"):
        legs_ = inverse_kinematics(manip, pose, rho)
        viol = violation(manip, legs_, efforts(manip, legs_, PAPER_WRENCH), indicators(manip, legs_), limits)
        value = objective_values(manip, pose, rho, PAPER_WRENCH)
    reach = np.isfinite(value) & np.isfinite(viol.total)
    binding = reach & (viol.parts["link_clearance_min"] > 0.0)
    assert 0.02 < np.mean(binding) < 0.8  # the clearance binds at some candidates, not at all
    got = fast_objective_values(manip, pose, rho, PAPER_WRENCH, limits=limits)
    k = manip.redundant_index
    kernel = fast_rail_objective(manip, pose, PAPER_WRENCH, limits=limits)(rho[:, None, k], np.arange(n))[:, 0]
    for out in (got, kernel):
        np.testing.assert_array_equal(out >= INFEASIBLE_BASE, ~reach | (viol.total > 0.0))
        bad = reach & (viol.total > 0.0)
        np.testing.assert_allclose(out[bad] / INFEASIBLE_BASE - 1.0, viol.total[bad], rtol=1e-9)


@pytest.mark.parametrize(("legs", "resolution"), [((1,), 5001), ((1, 3), 81), ((1, 3), 33), ((1, 2, 3), 21)])
def test_fused_clearance_on_a_lattice_is_the_analytic_one_and_the_same_bits_as_without_it(
    legs, resolution, monkeypatch
):
    """The kernel evaluates a lattice once per distinct rail value; random candidates row by row. Both give
    the reference clearance (here a limit of 1 m: every distance exact), and the same bits as each other."""
    manip = Manipulator(redundant_legs=legs)
    x = np.linspace(0.25, 0.48, 4)
    poses = np.stack([x, np.full_like(x, 0.144), np.zeros_like(x)], axis=-1)
    k = manip.redundant_index
    lat = Lattice(manip.rho_lower[k], manip.rho_upper[k], resolution)
    rho = np.broadcast_to(lat.points, (len(poses), lat.size, len(k)))
    full = manip.full_rho(rho)
    ref = link_clearance(manip, inverse_kinematics(manip, poses[:, None, :], full))
    limits = Constraints(link_clearance_min=1.0)
    f = fast_rail_objective(manip, poses, PAPER_WRENCH, limits=limits)
    values = f(rho, np.arange(len(poses)))
    np.testing.assert_array_equal(values, f(np.ascontiguousarray(rho), np.arange(len(poses))))
    np.testing.assert_array_equal(values[:1], f(rho[:1], np.arange(1)))  # the cache of a row seen
    shuffled = np.random.default_rng(0).permutation(lat.size)
    rows = [f(rho[p : p + 1, shuffled], np.array([p]))[0] for p in range(len(poses))]
    np.testing.assert_array_equal(np.array(rows)[:, np.argsort(shuffled)], values)
    # Every row another rail order: no lattice, the rows' bounding boxes instead.
    mixed = np.stack([rho[p, np.roll(np.arange(lat.size), p)] for p in range(len(poses))])
    back = f(mixed, np.arange(len(poses)))
    np.testing.assert_array_equal(np.stack([np.roll(back[p], -p) for p in range(len(poses))]), values)
    monkeypatch.setattr(clearance, "BLOCK", 777)  # blocks of part of a row
    np.testing.assert_array_equal(f(mixed, np.arange(len(poses))), back)
    ok = np.isfinite(values)  # reachable and regular
    assert np.all(np.isfinite(ref[ok])) and ok.mean() > 0.5
    excess = values[ok] / INFEASIBLE_BASE - 1.0  # every candidate breaks a limit of 1 m
    np.testing.assert_allclose(excess, 1.0 - ref[ok], rtol=1e-12, atol=1e-15)


def test_without_the_limit_the_kernel_computes_no_clearance(monkeypatch):
    manip = Manipulator(redundant_legs=(1, 2, 3))
    poses = np.array([[0.3, 0.144, 0.0], [0.35, 0.144, 0.0]])
    rho = np.full((2, 5, 3), 0.07)

    def refuse(*args, **kwargs):
        raise AssertionError("the clearance was computed")

    monkeypatch.setattr(clearance, "segment_distance2", refuse)
    monkeypatch.setattr(clearance.PointClearance, "__init__", refuse)
    fast_rail_objective(manip, poses, PAPER_WRENCH, limits=Constraints(torque_max=5.0))(rho, np.arange(2))
    fast_objective_values(manip, poses[:, None], rho, PAPER_WRENCH, limits=Constraints(cond_max=50.0))


# --------------------------------------------------------------------------------------------------
# Every optimiser keeps it where the unconstrained optimum breaks it

LIMIT = 0.03
#: The 2-DOKR on x = 0.33 … 0.36 m: its torque-optimal rails bring leg 2 within 20 mm of the platform (at
#: 0.33 m) and into it (from 0.36 m); other rails keep it 30 mm away at a higher torque.
STRETCH = {"start": [0.33, 0.144], "end": [0.36, 0.144], "step": 0.006}


def _doc(method: str, limits: dict) -> dict:
    return {
        "name": "clear",
        "trajectory": STRETCH,
        "variants": [{"name": "2-DOKR", "redundant_legs": [1, 2]}],
        "optimizer": {"method": method, "path": {"max_rail_step": 0.05}},
        "constraints": limits,
        "mujoco": {"static_check": False, "replay": False},
        "video": {"enabled": False},
    }


def own_clearance(manip: Manipulator, rows: list[dict]) -> np.ndarray:
    """The clearance at each CSV row from its pose, rails and angles, with the distances written here."""
    get = lambda cols: np.array([[float(r[c]) for c in cols] for r in rows])  # noqa: E731
    pose, rho, theta = get(("x", "y", "phi")), get(("rho1", "rho2", "rho3")), get(("theta1", "theta2", "theta3"))
    A = manip.base_points + rho[..., None] * manip.rail_directions
    B = A + manip.l1[:, None] * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    c, s = np.cos(pose[:, 2:]), np.sin(pose[:, 2:])
    loc = manip.platform_points
    C = pose[:, None, :2] + np.stack([c * loc[:, 0] - s * loc[:, 1], s * loc[:, 0] + c * loc[:, 1]], axis=-1)
    legs = type("Legs", (), {"A": A, "B": B, "C": C})
    return np.min([endpoint_distance(*ends_of(legs, p), *ends_of(legs, q)) for p, q in pairs_by_definition()], axis=0)


def brute_force(manip: Manipulator, poses: np.ndarray, n: int = 121) -> np.ndarray:
    """Per point the least objective over an n × n lattice of the two rails among rails keeping the limit."""
    g = np.linspace(0.05, 0.10, n)
    rho = manip.full_rho(np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2))
    with np.errstate(all="ignore"):
        value = objective_values(manip, poses[:, None, :], rho, PAPER_WRENCH)
        legs = inverse_kinematics(manip, poses[:, None, :], rho)
    dist = np.min([endpoint_distance(*ends_of(legs, p), *ends_of(legs, q)) for p, q in pairs_by_definition()], axis=0)
    return np.min(np.where(dist >= LIMIT, value, np.inf), axis=1)


@pytest.fixture(scope="module")
def free():
    """The 2-DOKR's unconstrained optimum on the stretch (exhaustive), its clearance, and the brute-force
    constrained optimum."""
    exp = parse_experiment(_doc("exhaustive", {}))
    res = run_variant(exp, exp.variants[0], log=lambda m: None)
    manip = exp.variants[0].manipulator
    return res, own_clearance(manip, _rows(res)), brute_force(manip, exp.poses())


def _rows(res) -> list[dict]:
    from prrr.io.tables import fmt, trajectory_rows

    header, rows = trajectory_rows(res)
    return [{k: fmt(v) for k, v in zip(header, row, strict=True)} for row in rows]


@pytest.mark.parametrize("method", ["exhaustive", "path", "ga"])
def test_each_optimiser_keeps_the_clearance_the_free_optimum_breaks(free, method):
    res_free, free_clearance, best = free
    assert np.any(free_clearance < LIMIT) and np.any(free_clearance == 0.0)  # the free optimum breaks it
    exp = parse_experiment(_doc(method, {"link_clearance_min": LIMIT}))
    res = run_variant(exp, exp.variants[0], log=lambda m: None)
    manip = exp.variants[0].manipulator
    rows = _rows(res)
    mine = own_clearance(manip, rows)
    assert np.all(res.feasible) and [r["feasible"] for r in rows] == ["1"] * len(rows)
    assert np.all(mine >= LIMIT * (1 - 1e-9))
    np.testing.assert_allclose([float(r["min_link_clearance"]) for r in rows], mine, rtol=1e-9)
    active = free_clearance < LIMIT
    assert np.all(res.objective[active] > res_free.objective[active] * (1 + 1e-3))  # the limit costs torque
    tol = 0.05 if method == "ga" else 2e-3
    assert np.all(res.objective <= best * (1 + tol)), (res.objective, best)
    assert np.all(res.objective >= best * (1 - 1e-2))  # a lattice spacing of 0.25 mm from the continuum


def test_the_warm_started_map_keeps_it(tmp_path):
    """A map around the stretch: every feasible pose keeps the limit (own distances); some free pose breaks it."""
    doc = _doc("ga", {"link_clearance_min": LIMIT}) | {"load": {"direction": [-1, 0]}}
    doc["workspace"] = {"x": [0.33, 0.37], "y": [0.12, 0.16], "step": 0.02, "warm_start": True}
    maps = {}
    for limits in ({}, {"link_clearance_min": LIMIT}):
        exp = parse_experiment(doc | {"constraints": limits})
        result = workspace_maps(exp)
        (m,) = result.maps
        manip = exp.variants[0].manipulator
        legs = inverse_kinematics(manip, m.poses, np.nan_to_num(m.rho))
        maps[bool(limits)] = (m, np.where(m.found, link_clearance(manip, legs), np.nan))
    free_map, free_d = maps[False]
    m, d = maps[True]
    assert np.nanmin(free_d) < LIMIT and m.feasible.any()
    assert np.all(d[m.feasible] >= LIMIT * (1 - 1e-9))
    assert np.all(d[m.found & ~m.feasible] < LIMIT)
    write_maps(result, tmp_path, figures=False)
    summary = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    assert summary["variants"]["2-DOKR"]["constraints"] == {"link_clearance_min": LIMIT}


# --------------------------------------------------------------------------------------------------
# Every method with every redundancy set, and the outputs


COMBO_SETS = ((), (2,), (1, 3), (1, 2, 3))
SMALL = {
    "ga": {"population": 8, "generations": 6, "elite": 1},
    "exhaustive": {"resolution": 5, "refine_rounds": 2, "starts": 1},
    "path": {"resolution": 5, "max_rail_step": 0.02},
}


@pytest.mark.parametrize("limit", [0.0, LIMIT])
def test_every_method_and_set_keeps_and_reports_the_clearance(tmp_path, limit):
    """Every method with every set under a limit of 30 mm; under a limit of 0 (the links may not meet) each
    method with all three rails."""
    sets = COMBO_SETS[1:] if limit else COMBO_SETS[-1:]
    variants = [{"name": "3-RRR", "redundant_legs": []}] + [
        {"name": f"{m} {''.join(map(str, s))}", "redundant_legs": list(s), "optimizer": {"method": m}}
        for m in ("ga", "exhaustive", "path")
        for s in sets
    ]
    doc = _doc("ga", {"link_clearance_min": limit}) | {"variants": variants, "optimizer": SMALL}
    doc["trajectory"] = {"start": [0.33, 0.144], "end": [0.339, 0.144], "step": 0.003}
    study = run_experiment(
        parse_experiment(doc), tmp_path / "out", progress=None, mujoco=False, video=False, figures=False
    )
    with open(tmp_path / "out" / "trajectory.csv", encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    summary = json.loads((tmp_path / "out" / "summary.json").read_text(encoding="utf-8"))
    table = summary_table(study)
    head = table.splitlines()[1]
    end = head.index("clearance [mm]") + len("clearance [mm]")  # the column's right edge
    for res, entry in zip(study.variants, summary["variants"], strict=True):
        mine = [r for r in rows if r["variant"] == res.variant.name]
        own = own_clearance(res.variant.manipulator, mine)
        np.testing.assert_allclose([float(r["min_link_clearance"]) for r in mine], own, rtol=1e-9, atol=1e-15)
        assert entry["min_link_clearance"] == pytest.approx(own.min(), rel=1e-9, abs=1e-15)
        feasible = np.array([r["feasible"] == "1" for r in mine])
        assert np.all(own[feasible] >= limit * (1 - 1e-9) if limit else own[feasible] > 0.0)
        assert np.all(own[~feasible] < limit if limit else own[~feasible] == 0.0)
        assert feasible.any(), res.variant.name
        line = next(line for line in table.splitlines() if line.startswith(res.variant.name))
        assert line[:end].split()[-1] == f"{1e3 * own.min():.1f}"


def test_on_the_papers_line_leg_2_of_the_3rrr_runs_under_the_platform_from_x_0_420():
    """The README's claim, with the distances written here: clearance 0 from x = 0.420 m to the end, not before."""
    manip = Manipulator()
    x = np.round(0.25 + 0.001 * np.arange(231), 12)
    legs = inverse_kinematics(manip, np.stack([x, np.full_like(x, 0.144), np.zeros_like(x)], axis=-1))
    own = np.min([endpoint_distance(*ends_of(legs, p), *ends_of(legs, q)) for p, q in pairs_by_definition()], axis=0)
    np.testing.assert_allclose(link_clearance(manip, legs), own, atol=1e-12)
    assert np.all(own[x >= 0.42] == 0.0) and np.all(own[x < 0.42] > 1e-3)
    a, b = ends_of(legs, "proximal 2")
    c, d = ends_of(legs, "edge C3C1")
    assert np.all(endpoint_distance(a, b, c, d)[x >= 0.43] == 0.0)  # its proximal link across the platform
