"""The path optimiser's lattice: the objective evaluated leg by leg on a lattice, the window minimum, the DP's
shortcuts and the trade-off sweep's shared schedules, each against an independent computation."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from conftest import PAPER_LINE, PAPER_WRENCH
from random_machines import random_machine

from prrr.core.constraints import Constraints
from prrr.core.geometry import Manipulator
from prrr.core.objective import LatticeObjectiveFn, fast_rail_objective
from prrr.optim.lattice import Lattice, lattice_costs, lattice_dp
from prrr.optim.path import PathSettings, path_minimize, path_sweep
from prrr.optim.window import WindowFilter

LIMITS = [
    None,
    Constraints(cond_max=30.0),
    Constraints(type1_min=0.2, elbow_min_deg=20.0),
    Constraints(torque_max=(3.0, 5.0, 4.0), rail_force_max=40.0),
]


@pytest.mark.parametrize("redundant", [(1,), (2, 3), (1, 2, 3)])
def test_lattice_evaluation_equals_candidates_bit_for_bit(redundant):
    """``f.lattice`` on random general machines, every objective and kind of limit, a zero wrench component
    and a degenerate rail axis: the very floats of ``f.signed`` at the product's candidates in C order."""
    rng = np.random.default_rng(sum(redundant))
    machine = random_machine(rng, redundant, states=4)
    assert machine is not None
    k = len(redundant)
    wrench = rng.normal(size=(4, 3)) * [30.0, 30.0, 3.0]
    wrench[:, 1] = 0.0  # a component that is zero everywhere is skipped by the fused pass
    idx = np.array([3, 0, 2])
    seen: set[bool] = set()
    for kind, limits in itertools.product(("revolute", "all", "peak"), LIMITS):
        f = fast_rail_objective(machine.manip, machine.pose, wrench, kind, 0.2, limits)
        assert isinstance(f, LatticeObjectiveFn)
        centre = machine.rho[0, np.array(redundant) - 1]
        axes = [
            np.linspace(c - 0.1, c + 0.1, n) if n > 1 else np.array([c])
            for c, n in zip(centre, (7, 1, 5)[:k], strict=False)
        ]
        values, sign = f.lattice(axes, idx)
        mesh = np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=-1)
        ref_values, ref_sign = f.signed(np.broadcast_to(mesh, (idx.size,) + mesh.shape).copy(), idx)
        shape = (idx.size,) + tuple(a.size for a in axes)
        assert values.shape == sign.shape == shape
        assert np.array_equal(values.reshape(idx.size, -1), ref_values), (kind, limits)
        assert np.array_equal(sign.reshape(idx.size, -1), ref_sign), (kind, limits)
        finite = np.isfinite(ref_values)
        seen.update(np.unique(finite).tolist())
    assert seen == {False, True}  # feasible and infeasible candidates


def test_lattice_costs_are_those_of_the_candidates():
    """:func:`lattice_costs` through ``f.lattice`` and through an objective that has only ``f.signed``."""
    manip = Manipulator(redundant_legs=(1, 2, 3))
    f = fast_rail_objective(manip, PAPER_LINE[::40], PAPER_WRENCH)

    class Plain:
        def __call__(self, rho, idx):
            return f(rho, idx)

        def signed(self, rho, idx):
            return f.signed(rho, idx)

    lat = Lattice(manip.rho_lower, manip.rho_upper, 6)
    P = PAPER_LINE[::40].shape[0]
    signs_a: list[np.ndarray] = []
    signs_b: list[np.ndarray] = []
    a = list(lattice_costs(f, lat, P, 2, None, signs_a))
    b = list(lattice_costs(Plain(), lat, P, 2, None, signs_b))
    assert not isinstance(Plain(), LatticeObjectiveFn)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert all(np.array_equal(x, y) for x, y in zip(signs_a, signs_b, strict=True))


def _box_minimum(a: np.ndarray, w: tuple[int, ...]) -> np.ndarray:
    """The minimum over the box of nodes within w of each node, node by node (the definition)."""
    out = np.empty_like(a)
    for node in itertools.product(*(range(n) for n in a.shape)):
        box = tuple(slice(max(0, i - wi), i + wi + 1) for i, wi in zip(node, w, strict=True))
        out[node] = a[box].min()
    return out


@pytest.mark.parametrize("dims", [(6,), (5, 7), (4, 6, 5), (3, 4, 2, 5), (1, 6, 4)])
def test_window_filter_is_the_box_minimum(dims, rng):
    """Every half-width from 0 to past the axis, floats with inf and the integer keys of the sign pass,
    loaded whole or through a mask."""
    for _ in range(12):
        w = tuple(int(rng.integers(0, n)) for n in dims)
        a = rng.normal(size=dims)
        a[rng.random(dims) < 0.2] = np.inf
        keys = rng.integers(0, 4, dims).astype(np.uint8)
        where = rng.random(dims) < 0.6
        for data, dtype, fill in ((a, float, np.inf), (keys, np.uint8, 3)):
            window = WindowFilter(dims, w, dtype, fill)
            for _ in range(2):  # the buffers are reused
                window.load(data)
                assert np.array_equal(window.run(), _box_minimum(data, w)), (w, dtype)
                window.load(data, where=where, fill=fill)
                masked = np.where(where, data, fill).astype(dtype)
                assert np.array_equal(window.run(), _box_minimum(masked, w)), (w, dtype)


@pytest.mark.parametrize("criterion", ["sum", "max"])
def test_dp_without_a_filter(criterion, rng):
    """w = 0 (constant schedules: the best node of the stages' sum or maximum) and windows spanning every
    axis (the per-stage minima), on a buffer passed in and reused."""
    dims, P = (4, 3, 5), 6
    costs = [rng.uniform(0.0, 10.0, dims) for _ in range(P)]
    costs[2][1, 2, 3] = np.inf
    buffer = np.empty((P,) + dims)
    combine = np.sum if criterion == "sum" else np.max
    stacked = np.stack(costs)
    nodes, best = lattice_dp(costs, dims, (0, 0, 0), criterion, P, buffer)
    totals = combine(stacked, axis=0)
    assert best == totals.min()
    assert np.all(nodes == np.unravel_index(np.argmin(totals), dims))
    nodes, best = lattice_dp(costs, dims, (3, 2, 4), criterion, P, buffer)
    per_stage = stacked.reshape(P, -1).min(axis=1)
    assert best == pytest.approx(float(combine(per_stage)), rel=1e-15)
    if criterion == "sum":  # under ``max`` every node at or below the running maximum ties
        assert np.array_equal(stacked[np.arange(P), *nodes.T], per_stage)
    with pytest.raises(ValueError, match="buffer"):
        lattice_dp(costs, dims, (0, 0, 0), criterion, P, np.empty((P, 4, 3)))


def test_sweep_bounds_of_one_lattice_width_match_single_runs():
    """Bounds that give the same half-widths share one lattice schedule; each still gets its own refinement."""
    manip = Manipulator(redundant_legs=(1, 2))
    poses = PAPER_LINE[::8]
    f = fast_rail_objective(manip, poses, PAPER_WRENCH)
    settings = PathSettings(0.0, resolution=11)
    spacing = 0.005  # (0.10 − 0.05) / 10
    steps = [0.0, 0.4 * spacing, spacing, 1.5 * spacing, float("inf")]
    lower, upper = manip.rho_lower[manip.redundant_index], manip.rho_upper[manip.redundant_index]
    sweep = path_sweep(f, lower, upper, len(poses), settings, max_rail_steps=steps)
    for d, r in zip(steps, sweep, strict=True):
        single = path_minimize(f, lower, upper, len(poses), dataclasses.replace(settings, max_rail_step=d))
        assert np.array_equal(r.rho, single.rho) and np.array_equal(r.value, single.value), d
        assert (r.evaluations, r.sign_lost_at) == (single.evaluations, single.sign_lost_at)
