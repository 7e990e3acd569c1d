"""Benchmark of the analytic dynamics (:mod:`prrr.core.dynamics`, :mod:`prrr.core.schedules`) against MuJoCo's
inverse dynamics, per point and for many candidate rail schedules at once.

Run alone: ``.venv/bin/python -m benchmarks.bench_dynamics [--points 231] [--candidates 100] [--repeats 5]``
(prints the figure as JSON; exit status 1 when a target is missed); ``python -m benchmarks`` runs it too
(figure 8).

The case: the paper's machine (its four variants, default aluminium masses) along the paper's line in
0.25 s with a minimum-jerk profile (at rest at both ends), each redundant rail on a smooth schedule
ρ_j(t) = 75 mm + 20 mm·sin(2πt/T + j) inside its limits, under the paper's load; ``points`` samples
equally spaced in time, and ten times as many (a finer sampling of the same motion). All contenders
compute the actuator efforts with inertia at the same exact states (q, q̇, q̈ from the analytic rates),
and are timed interleaved in one run, after a warm-up:

- ``mujoco``: MuJoCo's inverse dynamics as prrr uses it, ``mj_inverse`` and the split of actuator efforts
  from loop-closure forces (:func:`prrr.sim.static_check.split_efforts`), point by point; the model is
  built once, outside the timing (which favours MuJoCo);
- ``mujoco_prrr``: the whole of :func:`prrr.sim.dynamics.inverse_dynamics` (model build, finite-difference
  states, the same split), for reference;
- ``analytic``: inverse kinematics and :func:`prrr.core.dynamics.dynamic_efforts`, the reference model;
- ``fused``: :func:`prrr.core.schedules.schedule_efforts`, the form for optimisers, on the one schedule,
  the path prepared once (:func:`prrr.core.schedules.timed_path`, what an optimiser pays once per path);
  ``fused_with_path``: the same with the path's preparation timed too;
- ``candidates``: ``schedule_efforts`` of ``candidates`` schedules at once (the path prepared once, as an
  optimiser does), and ``candidates_general``: the reference model with a leading candidates axis.

Ratios are MuJoCo's time per point over each contender's time per point (per candidate and point for the
candidates), repeat by repeat; a timed sample repeats a contender's call until it lasts 50 ms at least, and
a pause follows each MuJoCo contender (its batched LAPACK leaves OpenBLAS threads spinning on the cores,
which slowed whatever ran next by 4-8x on 2 cores). Targets (issue 22): the analytic model ≥ 100× MuJoCo's
inverse dynamics per point (``fused``: the cost of evaluating one schedule, on both samplings; the worst
variant), and the candidates at once ≥ 100× too. On one schedule of a few hundred points NumPy's per-call
overhead, not the arithmetic, sets the analytic model's time (``analytic`` and ``fused`` alike); the finer
sampling shows the per-point cost once it is amortised. Agreement: the largest
max|e − e_MuJoCo| / max|e_MuJoCo| over the points.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any

import mujoco
import numpy as np

from benchmarks.timing import interleaved, ratio_stats, stats
from prrr.core import paper
from prrr.core.dynamics import dynamic_efforts, joint_rates
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassModel
from prrr.core.kinematics import inverse_kinematics
from prrr.core.schedules import schedule_efforts, timed_path
from prrr.sim.dynamics import equal_steps, inverse_dynamics
from prrr.sim.model import build_model, joint_names, qpos_from_ik
from prrr.sim.static_check import efforts_from_actuators, split_efforts

DURATION = 0.25  # [s]
TARGET = 100.0
SETTLE = 0.25  # pause after a MuJoCo contender [s] (see bench_variant)
LEAST = 0.05  # shortest timed sample [s]


def motion(manip: Manipulator, points: int, duration: float = DURATION) -> dict[str, np.ndarray]:
    """The timed line and rail schedules: poses, twists, accelerations (P, 3); full rails and their rates (P, 3)."""
    tau = np.linspace(0.0, 1.0, points)[:, None]
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    sd = 30.0 * tau**2 * (1.0 - tau) ** 2 / duration
    sdd = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau**2) / duration**2
    start = np.array([*paper.LINE_START, paper.LINE_PHI])
    span = np.array([*paper.LINE_END, paper.LINE_PHI]) - start
    w = 2.0 * math.pi / duration
    phase = w * duration * tau + np.arange(3)
    mask = manip.redundant_mask
    return {
        "pose": start + s * span,
        "twist": sd * span,
        "accel": sdd * span,
        "rho": np.where(mask, 0.075 + 0.02 * np.sin(phase), 0.0),
        "rho_dot": np.where(mask, 0.02 * w * np.cos(phase), 0.0),
        "rho_ddot": np.where(mask, -0.02 * w * w * np.sin(phase), 0.0),
    }


def _states(manip: Manipulator, m: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MuJoCo's qpos, qvel, qacc at the exact states, in :func:`prrr.sim.model.joint_names` order."""
    legs = inverse_kinematics(manip, m["pose"], m["rho"])
    r = joint_rates(manip, legs, m["twist"], m["accel"], m["rho_dot"], m["rho_ddot"])
    value = {"rho": (r.rho_dot, r.rho_ddot), "theta": (r.theta_dot, r.theta_ddot), "beta": (r.beta_dot, r.beta_ddot)}
    axis = {"platform_x": 0, "platform_y": 1, "platform_phi": 2}
    vel, acc = [], []
    for name in joint_names(manip):
        if name in axis:
            vel.append(r.twist[:, axis[name]])
            acc.append(r.accel[:, axis[name]])
        else:
            rate, rate2 = value[name[:-1]]
            vel.append(rate[:, int(name[-1]) - 1])
            acc.append(rate2[:, int(name[-1]) - 1])
    return qpos_from_ik(manip, legs, m["pose"], m["rho"]), np.stack(vel, -1), np.stack(acc, -1)


def _agreement(tau: np.ndarray, force: np.ndarray, ref_tau: np.ndarray, ref_force: np.ndarray) -> float:
    ours, ref = np.concatenate([tau, force], -1), np.concatenate([ref_tau, ref_force], -1)
    finite = np.all(np.isfinite(ref), axis=-1)
    return float(np.max(np.max(np.abs(ours - ref)[finite], -1) / np.max(np.abs(ref[finite]), -1)))


def _loops(fn: Any, least: float = LEAST) -> int:
    """How many calls of ``fn`` make one timed sample last at least ``least`` seconds (as timeit's autorange):
    a call of a millisecond is otherwise at the mercy of the scheduler on a shared machine."""
    fn()
    t = time.perf_counter()
    fn()
    return max(1, math.ceil(least / max(time.perf_counter() - t, 1e-9)))


def _repeat(fn: Any, n: int) -> Any:
    def run() -> None:
        for _ in range(n):
            fn()

    return run


def bench_variant(name: str, legs: tuple[int, ...], points: int, candidates: int, repeats: int) -> dict:
    """Timings, ratios and agreement of one variant (see the module docstring)."""
    manip = Manipulator(redundant_legs=legs)
    mass = MassModel.from_material(manip)
    m = motion(manip, points)
    wrench = np.array(paper.WRENCH)
    red = manip.redundant_index
    model = build_model(manip, m["rho"][0], m["pose"][0])
    data = mujoco.MjData(model)
    qpos, qvel, qacc = _states(manip, m)
    wrenches = np.broadcast_to(wrench, (points, 3))
    rng = np.random.default_rng(0)
    rails = m["rho"][:, red] + rng.uniform(-0.005, 0.005, (candidates, points, manip.dokr))
    rails_dot = np.broadcast_to(m["rho_dot"][:, red], rails.shape)
    rails_ddot = np.broadcast_to(m["rho_ddot"][:, red], rails.shape)
    path = timed_path(manip, mass, m["pose"], m["twist"], m["accel"], wrench)
    out: dict[str, Any] = {}

    def analytic() -> None:
        legs_ = inverse_kinematics(manip, m["pose"], m["rho"])
        out["analytic"] = dynamic_efforts(
            manip, mass, m["pose"], legs_, m["twist"], m["accel"], m["rho_dot"], m["rho_ddot"], wrench
        )

    def fused() -> None:
        out["fused"] = schedule_efforts(manip, path, m["rho"][:, red], m["rho_dot"][:, red], m["rho_ddot"][:, red])

    def fused_with_path() -> None:
        p = timed_path(manip, mass, m["pose"], m["twist"], m["accel"], wrench)
        schedule_efforts(manip, p, m["rho"][:, red], m["rho_dot"][:, red], m["rho_ddot"][:, red])

    def mj() -> None:
        out["mujoco"] = efforts_from_actuators(manip, split_efforts(model, data, qpos, qvel, qacc, wrenches)[0])

    def mj_prrr() -> None:
        inverse_dynamics(manip, m["pose"], m["rho"], wrench, *equal_steps(DURATION, len(m["pose"])))

    def many() -> None:
        schedule_efforts(manip, path, rails, rails_dot, rails_ddot)

    full = (manip.full_rho(rails), manip.full_rho(rails_dot), manip.full_rho(rails_ddot))

    def many_general() -> None:
        legs_ = inverse_kinematics(manip, m["pose"], full[0])
        dynamic_efforts(manip, mass, m["pose"], legs_, m["twist"], m["accel"], full[1], full[2], wrench)

    # MuJoCo's split ends in batched LAPACK calls whose OpenBLAS threads keep spinning on the cores for a
    # while (about 0.1 s): whatever ran right after them was slowed down (4-8x measured for the fused form
    # on 2 cores). A pause after each MuJoCo contender (left out of the figures) lets them go to sleep.
    fns: dict[str, Any] = {"analytic": analytic, "fused": fused, "fused_with_path": fused_with_path}
    if manip.dokr:
        fns |= {"candidates": many, "candidates_general": many_general}
    fns |= {"mujoco": mj, "mujoco_prrr": mj_prrr}
    loops = {k: _loops(fn) for k, fn in fns.items()}
    timed: dict[str, Any] = {}
    for k, fn in fns.items():
        timed[k] = _repeat(fn, loops[k])
        if k.startswith("mujoco"):
            timed[f"_pause_{k}"] = lambda: time.sleep(SETTLE)
    times = {k: v for k, v in interleaved(timed, repeats).items() if not k.startswith("_")}
    per = {k: loops[k] * points * (candidates if k.startswith("candidates") else 1) for k in fns}
    ref = out["mujoco"]
    return {
        "variant": name,
        "points": points,
        "candidates": candidates if manip.dokr else 0,
        "us_per_point": {k: stats([1e6 * t / per[k] for t in v]) for k, v in times.items()},
        "mujoco_over": {k: ratio_stats(times["mujoco"], times[k], scale=per[k] / points) for k in fns if k != "mujoco"},
        "agreement_with_mujoco": {
            "analytic": _agreement(out["analytic"].tau, out["analytic"].force, ref.tau, ref.force),
            "fused": _agreement(out["fused"].tau, out["fused"].force, ref.tau, ref.force),
        },
        "finite_points": int(np.sum(np.all(np.isfinite(ref.tau), axis=-1))),
    }


def bench_dynamics(config, log) -> dict:
    """Figure 8 of ``python -m benchmarks``: sizes from the run's config (its points of the study and its
    candidates of the statics figure), ``config.repeats`` interleaved repeats."""
    points, candidates = max(int(config.study_points), 4), max(int(config.statics_candidates), 2)
    log(f"dynamics: 4 variants, {points} points, {candidates} candidates, {config.repeats} repeats")
    return figure(points, candidates, config.repeats)


def figure(points: int, candidates: int, repeats: int) -> dict:
    """The figure: every variant of the paper along the line sampled at ``points`` and at ten times as many
    (``candidates`` schedules at once, a tenth of them on the longer path); the targets on the worst variant."""
    sizes = {"line": (points, candidates), "fine": (10 * points, max(candidates // 10, 2))}
    runs = {
        key: [bench_variant(name, legs, p, c, repeats) for name, legs in paper.VARIANTS.items()]
        for key, (p, c) in sizes.items()
    }

    def worst(key: str, contender: str) -> float:
        return min(r["mujoco_over"][contender]["median"] for r in runs[key] if contender in r["mujoco_over"])

    target = {"value": TARGET, "kind": ">="}
    for name, key, contender in (
        ("per_point", "line", "fused"),
        ("per_point_fine", "fine", "fused"),
        ("candidates", "line", "candidates"),
    ):
        target[name] = worst(key, contender)
        target[f"{name}_met"] = bool(target[name] >= TARGET)
    return {
        "title": (
            f"Analytic dynamics vs MuJoCo's inverse dynamics (mj_inverse + split), the paper's line in {DURATION} s, "
            "minimum jerk, moving rails"
        ),
        "duration": DURATION,
        "runs": runs,
        "target": target,
    }


def _table(rows: list[dict]) -> list[str]:
    lines = [
        f"{rows[0]['points']} points, {rows[1]['candidates']} candidates; µs per point (per candidate and point "
        "for the candidates), median; MuJoCo's time over each, median of the repeats' ratios.",
        "",
        "| variant | MuJoCo | prrr.sim.dynamics | analytic | × | fused | × | fused with path | × | candidates | × "
        "| candidates, general | × | agreement (analytic, fused) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        us, x = r["us_per_point"], r["mujoco_over"]

        def cell(k: str, us=us, x=x) -> str:
            if k not in us:
                return "- | -"
            return f"{us[k]['median']:.3g} | {x[k]['median']:.0f} ×"

        lines.append(
            f"| {r['variant']} | {us['mujoco']['median']:.3g} | {us['mujoco_prrr']['median']:.3g} | {cell('analytic')} "
            f"| {cell('fused')} | {cell('fused_with_path')} | {cell('candidates')} | {cell('candidates_general')} | "
            f"{r['agreement_with_mujoco']['analytic']:.1e}, {r['agreement_with_mujoco']['fused']:.1e} |"
        )
    return lines


def _section(fig: dict) -> list[str]:
    lines = _table(fig["runs"]["line"]) + [""] + _table(fig["runs"]["fine"])
    t = fig["target"]

    def said(key: str) -> str:
        return f"{t[key]:.0f} × **{'met' if t[f'{key}_met'] else 'MISSED'}**"

    lines += [
        "",
        f"Targets (≥ {t['value']:g} × MuJoCo per point, worst variant): fused, one schedule of "
        f"{fig['runs']['line'][0]['points']} points {said('per_point')}, of {fig['runs']['fine'][0]['points']} "
        f"points {said('per_point_fine')}; candidates at once {said('candidates')}.",
    ]
    return lines


SECTIONS = {"dynamics": ("8. Analytic dynamics vs MuJoCo's inverse dynamics", _section)}


def summary_rows(figures: dict[str, Any], add) -> None:
    """The rows of this figure in the targets table (``add(figure, measured, target, ok)``)."""
    f = figures.get("dynamics", {})
    t = f.get("target")
    if t:
        line, fine = f["runs"]["line"][0]["points"], f["runs"]["fine"][0]["points"]
        for key, what in (
            ("per_point", f"one schedule of {line} points"),
            ("per_point_fine", f"one schedule of {fine} points"),
            ("candidates", f"{f['runs']['line'][1]['candidates']} schedules of {line} points at once"),
        ):
            add(f"analytic dynamics vs MuJoCo per point: {what} (worst variant)", f"{t[key]:.0f} ×", "≥ 100 ×",
                t[f"{key}_met"])  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=231, help="samples along the line (default 231)")
    ap.add_argument("--candidates", type=int, default=100, help="candidate schedules at once (default 100)")
    ap.add_argument("--repeats", type=int, default=5, help="interleaved timed repeats (default 5)")
    args = ap.parse_args(argv)
    fig = figure(args.points, args.candidates, args.repeats)
    print(json.dumps(fig, indent=2))
    print("\n".join(_section(fig)), file=sys.stderr)
    return 0 if all(v for k, v in fig["target"].items() if k.endswith("_met")) else 1


if __name__ == "__main__":
    sys.exit(main())
