"""prrr's own TOPP-RA (:mod:`prrr.optim.time_optimal`) against the ``toppra`` package, on the same data.

Run: ``.venv/bin/python -m benchmarks.toppra_comparison [--repeats 5] [--refine 4]`` (needs
``pip install toppra``; without it prints a message and exits 0; prints JSON, a table on stderr). Not part
of ``python -m benchmarks``: it decides a dependency, once (issue 23 asks for ``toppra``).

The cases are :mod:`benchmarks.bench_time_optimal`'s: the paper's line (231 points) under the paper's load,
each variant on its path DP's schedule, the rails through the C² cubic over the place, that benchmark's
limits (``LIMITS``). toppra gets the same canonical constraint, built here from
:func:`prrr.core.dynamics.path_efforts` and the limits (not from prrr's own rows): a custom
``toppra.constraint.LinearConstraint`` with v = a·s̈ + b·ṡ² + c (the torques, the redundant rails' forces,
their accelerations ρ'·s̈ + ρ''·ṡ²), F = [I; −I], g = [limit; limit], the first-order limits (rail speed,
platform speed) as its ``xbound``; toppra's TOPPRA, the same gridpoints, the interpolation scheme (each
stage keeps both gridpoints' rows, as prrr does), the seidel solver wrapper (its fast, exact 2-D LP),
from rest to rest. Both times come from ṡ at the gridpoints with s̈ constant per interval.

Reported per variant and grid (231 points, and ``--refine`` times finer: the same spline sampled
between the points):

- ``prrr`` / ``toppra``: the minimum time [s] (None where none), prrr's NoTraversal, toppra's return code
  and, where it fails, the gridpoint where its backward pass found an empty controllable set;
  ``relative_difference`` (toppra − prrr)/prrr.
- ``check``: each traversal judged independently of both engines: the worst |effort|/limit at 8 places
  inside every interval (dynamic_efforts with the profile's ṡ² linear in s, s̈ constant), and, at both
  ends, the efforts at rest (the poses the machine must hold there).
- ``lp``: the discretised problem solved whole (one LP over every ṡ², s̈: HiGHS, maximising Σ ṡ²; its
  profile keeps the same rows): its time, an upper bound of the discretised optimum, below TOPP-RA's
  where its greedy forward pass is not optimal.
- ``cpu_seconds`` / ``seconds``: CPU (``time.process_time``) and wall time of each engine, the efforts
  (path_efforts) included in both, interleaved repeats after a warm-up, and their ratio per repeat.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import importlib.metadata
import json
import sys
import time
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np
from scipy import sparse
from scipy.optimize import linprog

from benchmarks.bench_time_optimal import LIMITS
from benchmarks.timing import ratio_stats, stats
from prrr.core import paper
from prrr.core.dynamics import dynamic_efforts, path_efforts
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassModel
from prrr.core.kinematics import inverse_kinematics
from prrr.core.objective import fast_rail_objective
from prrr.core.splines import evaluate, interpolant
from prrr.optim.path import PathSettings, path_minimize
from prrr.optim.time_optimal import TimeLimits, TimeOptimal, time_optimal

SUBSTEPS = 8  # places inside each interval where ``check`` recomputes the efforts


class Case(NamedTuple):
    """One variant's path on a grid s (N,) [m]: poses and rails with their derivatives in s, (N, 3) each."""

    manip: Manipulator
    mass: MassModel
    s: np.ndarray
    poses: np.ndarray
    dposes: np.ndarray
    ddposes: np.ndarray
    rho: np.ndarray
    drho: np.ndarray
    ddrho: np.ndarray
    wrench: np.ndarray
    spline: tuple[np.ndarray, np.ndarray] | None  # the redundant rails' C² cubic over s (knots, coefficients)

    def at(self, s: np.ndarray) -> Case:
        """The same path on other gridpoints s (M,) [m] within [s_0, s_N]."""
        d = np.array([*paper.LINE_DIRECTION, 0.0])
        rails = [np.zeros((s.size, 3)) for _ in range(3)]
        k = self.manip.redundant_index
        if self.spline is not None:
            knots, coef = self.spline
            for order, out in enumerate(rails):
                out[:, k] = evaluate(knots, 3, coef, s, order)
        poses = np.array(paper.HOME_POSE) + s[:, None] * d
        flat = np.zeros((s.size, 3))
        return self._replace(
            s=s, poses=poses, dposes=np.tile(d, (s.size, 1)), ddposes=flat, rho=rails[0], drho=rails[1], ddrho=rails[2]
        )


def case(name: str, points: int = 231) -> Case:
    """:mod:`benchmarks.bench_time_optimal`'s case: the variant on its path DP's schedule over ``points``."""
    manip = Manipulator(redundant_legs=paper.VARIANTS[name])
    s = np.linspace(0.0, paper.LINE_END[0] - paper.LINE_START[0], points)
    poses = np.array(paper.HOME_POSE) + s[:, None] * np.array([*paper.LINE_DIRECTION, 0.0])
    wrench = np.array(paper.WRENCH)
    k = manip.redundant_index
    spline = None
    if k.size:
        f = fast_rail_objective(manip, poses, wrench, "revolute", 0.2)
        lo, hi = np.full(k.size, paper.RAIL_LIMITS[0]), np.full(k.size, paper.RAIL_LIMITS[1])
        rho = path_minimize(f, lo, hi, points, PathSettings(0.001, 21), np.random.default_rng(0)).rho
        spline = interpolant(s, rho, rest=False)  # as prrr.optim.time_optimal.rail_path
    empty = np.zeros((0, 3))
    base = Case(manip, MassModel.from_material(manip), s, empty, empty, empty, empty, empty, empty, wrench, spline)
    return base.at(s)


def solve_prrr(c: Case, limits: TimeLimits) -> TimeOptimal:
    return time_optimal(
        c.manip, c.mass, c.poses, c.dposes, c.ddposes, c.rho, c.drho, c.ddrho, c.wrench, limits, c.s
    )  # fmt: skip


class Canonical(NamedTuple):
    """The limits as TOPP-RA's canonical data: |a·u + b·x + c| ≤ limit, (N, m) and (m,); x ≤ x_max (N,)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    limit: np.ndarray
    x_max: np.ndarray


def _legs(value: float | tuple[float, ...] | None) -> np.ndarray:
    return np.broadcast_to(np.asarray(value, dtype=float), (3,))


def canonical(c: Case, limits: TimeLimits) -> Canonical:
    """The torques, rail forces and rail accelerations as v = a u + b x + c, u = s̈, x = ṡ² (module docstring)."""
    legs = inverse_kinematics(c.manip, c.poses, c.rho)
    e = path_efforts(c.manip, c.mass, c.poses, legs, c.dposes, c.ddposes, c.drho, c.ddrho, c.wrench)
    k = c.manip.redundant_index
    a, b, cc, lim = [e.a.tau], [e.b.tau], [e.c.tau], [_legs(limits.torque_max)]
    x_max = np.full(c.s.size, np.inf)
    if k.size:
        a += [e.a.force[:, k]]
        b += [e.b.force[:, k]]
        cc += [e.c.force[:, k]]
        lim += [_legs(limits.rail_force_max)[k]]
        if limits.rail_accel_max is not None:
            a, b, cc = a + [c.drho[:, k]], b + [c.ddrho[:, k]], cc + [np.zeros((c.s.size, k.size))]
            lim += [_legs(limits.rail_accel_max)[k]]
        if limits.rail_speed_max is not None:
            with np.errstate(divide="ignore"):
                x_max = np.min((_legs(limits.rail_speed_max)[k] / np.abs(c.drho[:, k])) ** 2, axis=1)
    if limits.speed_max is not None:
        x_max = np.minimum(x_max, limits.speed_max**2)
    return Canonical(np.hstack(a), np.hstack(b), np.hstack(cc), np.concatenate(lim), x_max)


def _toppra() -> ModuleType | None:
    try:
        return importlib.import_module("toppra")
    except ImportError:
        return None


@functools.cache
def _toppra_types() -> tuple[type, type]:
    """toppra's path and constraint classes for prrr's data, made once toppra is imported."""
    tp = importlib.import_module("toppra")
    from toppra.constraint import DiscretizationType, LinearConstraint, canlinear_colloc_to_interpolate

    class Place(tp.interpolator.AbstractGeometricPath):  # type: ignore[misc, name-defined]
        """The place s itself: toppra wants a path for its interval; the constraint below ignores it."""

        def __init__(self, s: np.ndarray) -> None:
            self.s = s

        @property
        def path_interval(self) -> np.ndarray:
            return np.array([self.s[0], self.s[-1]])

        @property
        def dof(self) -> int:
            return 1

        def __call__(self, s: Any, order: int = 0) -> np.ndarray:
            return np.zeros((np.size(s), 1))  # never evaluated: the constraint has its data

    class PrrrConstraint(LinearConstraint):  # type: ignore[misc]
        """prrr's canonical data (:class:`Canonical`) as toppra's, F and g the same at every gridpoint."""

        def __init__(self, data: Canonical) -> None:
            super().__init__()
            self.data = data
            self.identical = True
            self.discretization_type = DiscretizationType.Interpolation
            self._format_string = f"    {data.a.shape[1]} rows |a u + b x + c| <= limit\n"

        def compute_constraint_params(self, path: Any, gridpoints: np.ndarray, *args: Any, **kwargs: Any) -> tuple:
            d = self.data
            eye = np.eye(d.a.shape[1])
            f, g = np.vstack([eye, -eye]), np.concatenate([d.limit, d.limit])
            xbound = np.column_stack([np.zeros(d.x_max.size), d.x_max])
            # canlinear_colloc_to_interpolate hands its bounds back as (xbound, ubound), while the solver
            # wrappers read (ubound, xbound): pass none through it and put xbound last here.
            a, b, c, f, g, _, _ = canlinear_colloc_to_interpolate(d.a, d.b, d.c, f, g, None, None, gridpoints, True)
            return a, b, c, f, g, None, xbound

    return Place, PrrrConstraint


class ToppraResult(NamedTuple):
    """toppra's answer: its return code, ṡ (N,) and s̈ (N − 1,) or None, the time [s] or None, and where its
    backward pass first found no controllable set (the gridpoint's s [m]) or None."""

    code: str
    s_dot: np.ndarray | None
    s_ddot: np.ndarray | None
    min_time: float | None
    uncontrollable_at: float | None


def solve_toppra(c: Case, limits: TimeLimits) -> ToppraResult:
    """toppra's TOPPRA on :func:`canonical` (module docstring), from rest to rest."""
    from toppra.algorithm import TOPPRA

    place, constraint = _toppra_types()
    algo = TOPPRA([constraint(canonical(c, limits))], place(c.s), gridpoints=c.s, solver_wrapper="seidel")
    sdd, sd, _, k = algo.compute_parameterization(0.0, 0.0, return_data=True)
    code = algo.problem_data.return_code.name
    if sd is None or np.isnan(sd).any():
        empty = np.flatnonzero(np.isnan(k).any(axis=1))
        where = float(c.s[empty[-1]]) if empty.size else None  # the backward pass stops at its first empty set
        return ToppraResult(code, None, None, None, where)
    with np.errstate(divide="ignore"):
        t = float(np.sum(2.0 * np.diff(c.s) / (sd[1:] + sd[:-1])))
    return ToppraResult(code, sd, sdd, t if np.isfinite(t) else None, None)


def check(c: Case, limits: TimeLimits, s_dot: np.ndarray, s_ddot: np.ndarray) -> dict[str, float]:
    """A profile judged by dynamic_efforts inside every interval and at rest at the end (module docstring)."""
    x = s_dot**2
    frac = (np.arange(SUBSTEPS) + 0.5) / SUBSTEPS
    i = np.repeat(np.arange(c.s.size - 1), SUBSTEPS)
    ds = np.diff(c.s)[i] * np.tile(frac, c.s.size - 1)
    inside = c.at(c.s[i] + ds)
    xs, us = x[i] + 2.0 * ds * s_ddot[i], s_ddot[i]
    worst = _worst(inside, limits, np.sqrt(np.maximum(xs, 0.0)), us)
    ends = c.at(c.s[[0, -1]])
    return {"inside_intervals": worst, "at_rest_at_the_ends": _worst(ends, limits, np.zeros(2), np.zeros(2))}


def _worst(c: Case, limits: TimeLimits, sd: np.ndarray, sdd: np.ndarray) -> float:
    """max over places and limits of |value|/limit for ṡ, s̈ (M,) on the path c (M places)."""
    legs = inverse_kinematics(c.manip, c.poses, c.rho)
    twist, accel = c.dposes * sd[:, None], c.dposes * sdd[:, None] + c.ddposes * sd[:, None] ** 2
    rd, rdd = c.drho * sd[:, None], c.drho * sdd[:, None] + c.ddrho * sd[:, None] ** 2
    e = dynamic_efforts(c.manip, c.mass, c.poses, legs, twist, accel, rd, rdd, c.wrench)
    k = c.manip.redundant_index
    ratios = [np.abs(e.tau) / _legs(limits.torque_max), np.abs(e.force[:, k]) / _legs(limits.rail_force_max)[k]]
    if limits.rail_speed_max is not None:
        ratios.append(np.abs(rd[:, k]) / _legs(limits.rail_speed_max)[k])
    if limits.rail_accel_max is not None:
        ratios.append(np.abs(rdd[:, k]) / _legs(limits.rail_accel_max)[k])
    if limits.speed_max is not None:
        ratios.append(sd[:, None] / limits.speed_max)
    return float(max(np.max(r, initial=0.0) for r in ratios))


def lp(c: Case, limits: TimeLimits) -> dict[str, Any]:
    """The discretised problem solved whole: max Σ x_j over x (N,), u (N − 1,) keeping every stage's rows."""
    d = canonical(c, limits)
    n, m = c.s.size, d.a.shape[1]
    step = np.diff(c.s)
    # Rows of stage i at gridpoint j ∈ {i, i + 1}: ±(a_j u_i + b_j x_j + c_j) ≤ limit.
    i = np.repeat(np.arange(n - 1), 2)
    j = i + np.tile([0, 1], n - 1)
    sign = np.array([1.0, -1.0])
    coef_u = (sign[None, None, :] * d.a[j][:, :, None]).ravel()
    coef_x = (sign[None, None, :] * d.b[j][:, :, None]).ravel()
    rhs = (d.limit[None, :, None] - sign[None, None, :] * d.c[j][:, :, None]).ravel()
    rows = np.arange(coef_u.size)
    col_u = np.repeat(n + i, 2 * m)
    col_x = np.repeat(j, 2 * m)
    a_ub = sparse.csr_matrix((np.concatenate([coef_u, coef_x]), (np.tile(rows, 2), np.concatenate([col_u, col_x]))))
    k = np.arange(n - 1)
    a_eq = sparse.csr_matrix(
        (
            np.concatenate([np.ones(n - 1), -np.ones(n - 1), -2.0 * step]),
            (np.tile(k, 3), np.concatenate([k + 1, k, n + k])),
        )
    )
    bounds = [(0.0, min(float(v), 1e8)) for v in d.x_max] + [(None, None)] * (n - 1)
    bounds[0] = bounds[n - 1] = (0.0, 0.0)  # rest at both ends
    cost = np.concatenate([-np.ones(n), np.zeros(n - 1)])
    res = linprog(cost, A_ub=a_ub, b_ub=rhs, A_eq=a_eq, b_eq=np.zeros(n - 1), bounds=bounds, method="highs")
    if res.status != 0:
        return {"status": res.message, "min_time": None}
    x = np.maximum(res.x[:n], 0.0)
    sd, sdd = np.sqrt(x), np.diff(x) / (2.0 * step)
    with np.errstate(divide="ignore"):
        t = float(np.sum(2.0 * step / (sd[1:] + sd[:-1])))
    gridpoints = max(_worst(c, limits, sd, np.append(sdd, sdd[-1])), _worst(c, limits, sd, np.insert(sdd, 0, sdd[0])))
    return {"status": "optimal", "min_time": t if np.isfinite(t) else None, "worst_at_gridpoints": gridpoints}


def _cpu_wall(fns: dict[str, Any], repeats: int) -> dict[str, dict[str, list[float]]]:
    """CPU and wall times [s] of each callable, interleaved (A, B, A, B, …) after one warm-up each."""
    for fn in fns.values():
        fn()
    out: dict[str, dict[str, list[float]]] = {name: {"cpu": [], "wall": []} for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            out[name]["cpu"].append(time.process_time() - c0)
            out[name]["wall"].append(time.perf_counter() - t0)
    return out


def compare(c: Case, limits: TimeLimits, repeats: int) -> dict[str, Any]:
    """Both engines on one case (module docstring)."""
    mine, theirs = solve_prrr(c, limits), solve_toppra(c, limits)
    times = _cpu_wall({"prrr": lambda: solve_prrr(c, limits), "toppra": lambda: solve_toppra(c, limits)}, repeats)
    stop = mine.no_traversal
    out: dict[str, Any] = {
        "points": int(c.s.size),
        "prrr": {"min_time": mine.min_time, "no_traversal": None if stop is None else stop._asdict()},
        "toppra": {k: getattr(theirs, k) for k in ("code", "min_time", "uncontrollable_at")},
        "relative_difference": None,
        "cpu_seconds": {k: stats(v["cpu"]) for k, v in times.items()},
        "seconds": {k: stats(v["wall"]) for k, v in times.items()},
        "cpu_ratio_prrr_over_toppra": ratio_stats(times["prrr"]["cpu"], times["toppra"]["cpu"]),
        "check": {},
        "lp": lp(c, limits),
    }
    if mine.min_time is not None and theirs.min_time is not None:
        out["relative_difference"] = (theirs.min_time - mine.min_time) / mine.min_time
    if mine.min_time is not None:
        out["check"]["prrr"] = check(c, limits, mine.s_dot, mine.s_ddot)
    if theirs.s_dot is not None and theirs.s_ddot is not None:
        out["check"]["toppra"] = check(c, limits, theirs.s_dot, theirs.s_ddot)
    return out


def figure(repeats: int, refine: int) -> dict[str, Any]:
    runs = []
    for name in paper.VARIANTS:
        base = case(name)
        grids = (
            [base]
            if refine <= 1
            else [base, base.at(np.linspace(base.s[0], base.s[-1], refine * (base.s.size - 1) + 1))]
        )
        runs += [{"variant": name, **compare(g, LIMITS, repeats)} for g in grids]
    return {"toppra_version": importlib.metadata.version("toppra"), "limits": LIMITS.__dict__, "runs": runs}


def _fmt(v: float | None, spec: str = ".6g") -> str:
    return "—" if v is None else format(v, spec)


def _section(fig: dict[str, Any]) -> list[str]:
    lines = [
        "| variant | N | prrr min time [s] | toppra min time [s] | rel. diff | LP (Σṡ²) [s] "
        "| prrr CPU s | toppra CPU s | CPU ratio | prrr says | toppra says |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in fig["runs"]:
        stop, tp = r["prrr"]["no_traversal"], r["toppra"]
        says = "" if stop is None else f"{stop['limit']} on s ∈ [{stop['from_s']:.3f}, {stop['to_s']:.3f}] m"
        their = tp["code"] + ("" if tp["uncontrollable_at"] is None else f" at s = {tp['uncontrollable_at']:.3f} m")
        lines.append(
            f"| {r['variant']} | {r['points']} | {_fmt(r['prrr']['min_time'])} | {_fmt(tp['min_time'])} "
            f"| {_fmt(r['relative_difference'], '.2e')} | {_fmt(r['lp']['min_time'])} "
            f"| {r['cpu_seconds']['prrr']['median']:.4f} | {r['cpu_seconds']['toppra']['median']:.4f} "
            f"| {r['cpu_ratio_prrr_over_toppra']['median']:.1f} | {says} | {their} |"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="timed repeats, interleaved (default 5)")
    ap.add_argument("--refine", type=int, default=4, help="also a grid this many times finer; 1: none (default 4)")
    args = ap.parse_args(argv)
    if _toppra() is None:
        print("toppra is not installed (pip install toppra): nothing to compare", file=sys.stderr)
        return 0
    fig = figure(args.repeats, args.refine)
    print(json.dumps(fig, indent=2))
    print("\n".join(_section(fig)), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
