"""Benchmark of the dynamic rail optimiser (:mod:`prrr.optim.dynamic`): its time, what it saves, and its quality.

Run alone: ``.venv/bin/python -m benchmarks.bench_dynamic_optim [--points 231] [--repeats 3]`` (prints the
figure as JSON; exit status 1 when a target is missed); ``python -m benchmarks`` runs it too (figure 9).

The case (issue 22): the paper's machine (default aluminium masses) along the paper's line in 0.25 s, a
trapezoidal profile (:func:`trapezoidal`: a third of the time speeding up, a third at the top speed, a third
slowing down, at rest at both ends), under the paper's load; the objective ``revolute`` (the time mean of
Σ τ_i² with inertia). The starts are the quasi-static schedules of the same legs: the path DP's
(``max_rail_step`` 1 mm, the config's lattice) and the per-point GA's (default settings, seed 0), on the
quasi-static objective; their time is reported apart (the study has them anyway).

- ``seconds``: :func:`prrr.optim.dynamic.dynamic_minimize` with its default settings from those starts,
  wall and CPU time (``time.process_time``), repeats after a warm-up (SciPy's import); target ≤ 10 s for
  the 3-DOKR, judged on the CPU time: the optimiser runs on one thread (one BLAS thread too), so on a free
  core its wall time is its CPU time, while on a shared machine the wall time also counts other people's
  work (the load average is in the report's header).
- ``saves``: the dynamic schedule's objective against the quasi-static schedules evaluated with inertia:
  as they are (the C² cubic through every sample, at rest at both ends: :func:`prrr.core.splines.interpolant`,
  which the optimiser also returns where nothing better is found) and smoothed (the optimiser's starts); and
  against the 3-RRR, whose legs have no rail, with inertia.
- ``quality``: a case small enough for a brute force (:func:`quality`): one rail (leg 2, rail box
  [0, 0.3] m, where the best schedule moves), 31 samples, a cubic spline at rest with three free
  coefficients; the reference is a 21³ lattice of them refined four times around its best; target: the
  optimiser within 0.5 % of it, for ``revolute`` and ``peak``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from typing import Any

import numpy as np

from benchmarks.timing import stats
from prrr.config.experiment import find_experiment, load_experiment
from prrr.core import paper
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassModel
from prrr.core.objective import fast_rail_objective
from prrr.core.schedules import schedule_efforts, timed_path
from prrr.core.splines import spline_basis
from prrr.core.trajectory import Trajectory
from prrr.optim.dynamic import DynamicSettings, dynamic_minimize
from prrr.optim.dynamic_terms import DynamicProblem, time_weights
from prrr.optim.ga import GASettings, ga_minimize
from prrr.optim.path import PathSettings, path_minimize
from prrr.study.variant import run_variant

DURATION = 0.25  # [s]
SECONDS = 10.0  # target [s]
QUALITY = 0.005  # target: within this share of the brute force


def trapezoidal(poses: np.ndarray, duration: float, share: float = 1.0 / 3.0) -> tuple[np.ndarray, ...]:
    """Times, twists and accelerations of the samples of a straight segment (poses (P, 3), any spacing)
    travelled in ``duration`` [s] with a trapezoidal speed profile: constant acceleration for ``share`` of the
    time, constant speed, the same deceleration; at rest at both ends. Shapes (P,), (P, 3), (P, 3)."""
    span = poses[-1] - poses[0]
    length = float(np.hypot(span[0], span[1]))
    u = span / length  # d pose / ds
    ta = share * duration
    v = length / (duration - ta)
    a = v / ta
    s = np.clip(np.hypot(poses[:, 0] - poses[0, 0], poses[:, 1] - poses[0, 1]), 0.0, length)
    sa = 0.5 * a * ta**2
    t = np.where(
        s <= sa,
        np.sqrt(2.0 * s / a),
        np.where(s <= length - sa, ta + (s - sa) / v, duration - np.sqrt(np.maximum(2.0 * (length - s) / a, 0.0))),
    )
    t[0], t[-1] = 0.0, duration
    sd = np.where(t < ta, a * t, np.where(t <= duration - ta, v, a * (duration - t)))
    sdd = np.where(t < ta, a, np.where(t <= duration - ta, 0.0, -a))
    return t, sd[:, None] * u, sdd[:, None] * u


def line(points: int) -> np.ndarray:
    """``points`` poses of the paper's line, evenly spread over its 231 (all of them for 231), shape (P, 3)."""
    poses = Trajectory.line(paper.LINE_START, paper.LINE_END, paper.LINE_STEP, paper.LINE_PHI).poses()
    return poses[np.linspace(0, len(poses) - 1, points).round().astype(int)]


def problem(legs: tuple[int, ...], points: int, kind: str = "revolute", **manip: Any) -> DynamicProblem:
    """The case of the module docstring for the redundant ``legs`` (Manipulator keywords in ``manip``)."""
    machine = Manipulator(redundant_legs=legs, **manip)
    poses = line(points)
    t, twist, accel = trapezoidal(poses, DURATION)
    path = timed_path(machine, MassModel.from_material(machine), poses, twist, accel, np.array(paper.WRENCH))
    return DynamicProblem(machine, path, t, kind=kind)


def quasi_static_starts(prob: DynamicProblem, resolution: int) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """The path DP's and the GA's quasi-static schedules of ``prob`` (P, k) each, and their seconds."""
    manip, poses = prob.manip, prob.path.pose
    kind = "revolute" if prob.kind == "peak" else prob.kind
    f = fast_rail_objective(manip, poses, np.array(paper.WRENCH), kind, prob.length)
    lo, hi = prob.lower, prob.upper
    out, seconds = {}, {}
    t = time.perf_counter()
    step = max(0.001, float(np.max(hi - lo)) / (resolution - 1))
    out["path"] = path_minimize(f, lo, hi, len(poses), PathSettings(step, resolution), np.random.default_rng(0)).rho
    seconds["path"] = time.perf_counter() - t
    t = time.perf_counter()
    out["ga"] = ga_minimize(f, lo, hi, len(poses), GASettings(), np.random.default_rng(0)).rho
    seconds["ga"] = time.perf_counter() - t
    return out, seconds


def rrr_value(points: int) -> float:
    """The 3-RRR's objective with inertia along the same timed line (no rail to schedule)."""
    machine = Manipulator()
    poses = line(points)
    t, twist, accel = trapezoidal(poses, DURATION)
    path = timed_path(machine, MassModel.from_material(machine), poses, twist, accel, np.array(paper.WRENCH))
    none = np.zeros((points, 0))
    return float(np.sum(schedule_efforts(machine, path, none, none, none).tau ** 2, -1) @ time_weights(t))


def bench_variant(name: str, legs: tuple[int, ...], points: int, resolution: int, repeats: int) -> dict[str, Any]:
    """Time and savings of the dynamic optimiser on one variant (module docstring)."""
    prob = problem(legs, points)
    starts, start_seconds = quasi_static_starts(prob, resolution)
    settings = DynamicSettings()
    result = dynamic_minimize(prob, list(starts.values()), settings, np.random.default_rng(0))  # warm-up
    wall, cpu = [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        again = dynamic_minimize(prob, list(starts.values()), settings, np.random.default_rng(0))
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
        assert np.array_equal(again.rho, result.rho)  # deterministic
    value = result.score.value
    raw = {k: s.value for k, s in zip(starts, result.as_is_scores, strict=True)}
    smoothed = {k: s.value for k, s in zip(starts, result.start_scores, strict=True)}
    return {
        "variant": name,
        "points": points,
        "settings": {f: getattr(settings, f) for f in settings.__dataclass_fields__},
        "seconds": stats(wall),
        "cpu_seconds": stats(cpu),
        "start_seconds": start_seconds,
        "value": value,
        "quasi_static_as_is": raw,
        "quasi_static_smoothed": smoothed,
        "saves_vs_best_quasi_static": 1.0 - value / min(raw.values()),
        "evaluations": result.evaluations,
        "iterations": result.iterations,
        "start": result.start,
        "source": result.source,
        "max_rail_speed": float(np.max(np.abs(result.rho_dot))),
        "max_rail_accel": float(np.max(np.abs(result.rho_ddot))),
        "peak_torque": float(np.nanmax(np.abs(result.score.efforts.tau))),
    }


def _values(prob: DynamicProblem, basis: Any, z: np.ndarray) -> np.ndarray:
    """The objective of candidate free coefficients z (N, m) of one rail, (N,), in one batched call."""
    rho, rd, rdd = (np.einsum("pm,nm->np", mat, z)[..., None] for mat in (basis.value, basis.rate, basis.accel))
    e = schedule_efforts(prob.manip, prob.path, rho, rd, rdd)
    if prob.kind == "peak":
        return np.max(np.abs(e.tau), axis=(-2, -1))
    return np.sum(e.tau**2, -1) @ prob.weights


def brute_force(prob: DynamicProblem, coefficients: int, lattice: int = 21, zooms: int = 4) -> tuple[float, np.ndarray]:
    """The best free coefficients of one rail's spline (at rest) on a lattice of ``lattice`` values per
    coefficient over the box, refined ``zooms`` times on an 11-value lattice of ±1 step around the best
    (the step a fifth of the last): the objective and the coefficients (m,)."""
    basis = spline_basis(prob.times, coefficients, 3, prob.rest)
    lo, hi = float(prob.lower[0]), float(prob.upper[0])
    axes = [np.linspace(lo, hi, lattice)] * basis.size
    step = (hi - lo) / (lattice - 1)
    best = np.zeros(basis.size)
    for level in range(zooms + 1):
        z = np.array(list(itertools.product(*axes)))
        v = _values(prob, basis, z)
        i = int(np.argmin(v))
        best, value = z[i], float(v[i])
        if level < zooms:
            axes = [np.unique(np.clip(np.linspace(c - step, c + step, 11), lo, hi)) for c in best]
            step /= 5.0
    return value, best


def quality(kind: str, lattice: int = 21, zooms: int = 4, points: int = 31, coefficients: int = 7) -> dict[str, Any]:
    """The optimiser against :func:`brute_force` on the one-rail case of the module docstring."""
    prob = problem((2,), points, kind, rail_limits=(0.0, 0.3))
    t = time.perf_counter()
    ref, _ = brute_force(prob, coefficients, lattice, zooms)
    seconds = time.perf_counter() - t
    starts, _ = quasi_static_starts(prob, 31)
    settings = DynamicSettings(coefficients=coefficients)
    found = dynamic_minimize(prob, list(starts.values()), settings, np.random.default_rng(0)).score.value
    return {"kind": kind, "reference": ref, "found": found, "gap": found / ref - 1.0, "brute_force_seconds": seconds}


def study_variant(name: str = "3-DOKR dynamic", repeats: int = 1) -> dict[str, Any]:
    """The registry's ``dynamic`` method as a study runs it: the variant ``name`` of the shipped
    ``paper_fast.yaml`` (its quasi-static starts included), wall and CPU seconds of :func:`run_variant`."""
    exp = load_experiment(find_experiment("paper_fast"))
    variant = next(v for v in exp.variants if v.name == name)
    walls, cpus, res = [], [], None
    for _ in range(repeats + 1):  # the first run warms up (SciPy's import)
        t, c = time.perf_counter(), time.process_time()
        res = run_variant(exp, variant, log=lambda _: None)
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    assert res is not None
    s = res.summary()
    return {
        "variant": name,
        "seconds": stats(walls[1:]),
        "cpu_seconds": stats(cpus[1:]),
        "peak_dynamic_torque_norm": s.peak_dynamic_torque_norm,
        "rms_dynamic_torque_norm": s.rms_dynamic_torque_norm,
    }


def figure(
    points: int,
    resolution: int,
    repeats: int,
    lattice: int = 21,
    zooms: int = 4,
    variants: tuple[str, ...] | None = None,
) -> dict[str, Any]:
    """The redundant ``variants`` of the paper (None: all) on the timed line, the quality cases (the brute
    force's ``lattice`` and ``zooms``), and the targets."""
    names = [n for n, legs in paper.VARIANTS.items() if legs and (variants is None or n in variants)]
    runs = [bench_variant(n, paper.VARIANTS[n], points, resolution, repeats) for n in names]
    checks = [quality(kind, lattice, zooms) for kind in ("revolute", "peak")]
    wall = max(r["seconds"]["median"] for r in runs if r["variant"] == "3-DOKR")
    cpu = max(r["cpu_seconds"]["median"] for r in runs if r["variant"] == "3-DOKR")
    gap = max(abs(q["gap"]) for q in checks)
    study = study_variant(repeats=repeats)
    return {
        "title": f"Dynamic rail optimiser (SLSQP on exact gradients), the paper's line in {DURATION} s, trapezoidal",
        "duration": DURATION,
        "rrr_value": rrr_value(points),
        "runs": runs,
        "quality": checks,
        "study": study,
        "target": {
            "seconds": cpu,
            "wall_seconds": wall,
            "seconds_met": bool(cpu <= SECONDS),
            "gap": gap,
            "gap_met": bool(gap <= QUALITY),
            "study_seconds": study["cpu_seconds"]["median"],
            "study_seconds_met": bool(study["cpu_seconds"]["median"] <= SECONDS),
        },
    }


def bench_dynamic_optim(config: Any, log: Any) -> dict[str, Any]:
    """Figure 9 of ``python -m benchmarks``: the study's points, the path figure's lattice, the slow repeats;
    outside full mode the 3-DOKR alone and a coarse brute force (7 values per coefficient, refined twice)."""
    points, resolution = max(int(config.study_points), 11), max(int(config.path_resolution), 5)
    full = config.mode == "full"
    which = "the 1-, 2- and 3-DOKR" if full else "the 3-DOKR"
    log(f"dynamic optimiser: {which}, {points} points, path lattice {resolution}, {config.slow_repeats} repeats")
    if full:
        return figure(points, resolution, config.slow_repeats)
    return figure(points, resolution, config.slow_repeats, 7, 2, ("3-DOKR",))


def _section(fig: dict[str, Any]) -> list[str]:
    lines = [
        "Objective: time mean of Σ τ_i² with inertia [N²·m²]; quasi-static schedules evaluated with inertia as they"
        " are (C² cubic through their samples, at rest) and smoothed (the optimiser's starts). "
        f"The 3-RRR along the same motion: {fig['rrr_value']:.4g}.",
        "",
        "| variant | seconds (wall) | CPU s | dynamic | path, as is | GA, as is | path, smoothed | GA, smoothed "
        "| saves | best from | max rail speed [m/s] | max rail accel [m/s²] | peak torque [N·m] |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in fig["runs"]:
        raw, sm = r["quasi_static_as_is"], r["quasi_static_smoothed"]
        lines.append(
            f"| {r['variant']} | {r['seconds']['median']:.2f} | {r['cpu_seconds']['median']:.2f} | {r['value']:.4g} "
            f"| {raw['path']:.4g} | {raw['ga']:.4g} | {sm['path']:.4g} | {sm['ga']:.4g} "
            f"| {r['saves_vs_best_quasi_static']:.1%} | {r['source']} | {r['max_rail_speed']:.3g} "
            f"| {r['max_rail_accel']:.3g} "
            f"| {r['peak_torque']:.3g} |"
        )
    lines += ["", "| quality case | brute force | optimiser | gap |", "|---|---|---|---|"]
    for q in fig["quality"]:
        lines.append(f"| one rail, {q['kind']} | {q['reference']:.6g} | {q['found']:.6g} | {q['gap']:+.2e} |")
    t, st = fig["target"], fig["study"]
    lines += [
        "",
        f"As a study runs it (`experiments/paper_fast.yaml`, {st['variant']}, its quasi-static starts included: "
        f"the path DP on a coarse lattice and the GA): {st['cpu_seconds']['median']:.2f} s of CPU "
        f"({st['seconds']['median']:.2f} s wall); peak ‖τ‖ with inertia {st['peak_dynamic_torque_norm']:.4g} N·m, "
        f"RMS {st['rms_dynamic_torque_norm']:.4g} N·m.",
        "",
        f"Targets: the 3-DOKR in ≤ {SECONDS:g} s: {t['seconds']:.2f} s of CPU ({t['wall_seconds']:.2f} s wall) "
        f"**{'met' if t['seconds_met'] else 'MISSED'}**; "
        f"within {QUALITY:.1%} of the brute force: {t['gap']:.2e} **{'met' if t['gap_met'] else 'MISSED'}**.",
    ]
    return lines


SECTIONS = {"dynamic_optim": ("9. Dynamic rail optimiser", _section)}


def summary_rows(figures: dict[str, Any], add: Any) -> None:
    """The rows of this figure in the targets table (``add(figure, measured, target, ok)``)."""
    t = figures.get("dynamic_optim", {}).get("target")
    if t:
        measured = f"{t['seconds']:.2f} s CPU ({t['wall_seconds']:.2f} s wall)"
        add("dynamic optimiser, 3-DOKR, line in 0.25 s", measured, f"≤ {SECONDS:g} s", t["seconds_met"])
        add("dynamic optimiser vs brute force (one rail)", f"{t['gap']:.1e}", f"≤ {QUALITY:.1%}", t["gap_met"])
        if "study_seconds" in t:
            add("method: dynamic, 3-DOKR of paper_fast.yaml", f"{t['study_seconds']:.2f} s CPU", f"≤ {SECONDS:g} s",
                t["study_seconds_met"])  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=231, help="samples along the line (default 231)")
    ap.add_argument("--resolution", type=int, default=41, help="the path DP's lattice per rail (default 41)")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats (default 3)")
    args = ap.parse_args(argv)
    fig = figure(args.points, args.resolution, args.repeats)
    print(json.dumps(fig, indent=2))
    print("\n".join(_section(fig)), file=sys.stderr)
    return 0 if all(v for k, v in fig["target"].items() if k.endswith("_met")) else 1


if __name__ == "__main__":
    sys.exit(main())
