"""Benchmark of the time-optimal parametrisation (:mod:`prrr.optim.time_optimal`) of one variant's path.

Run alone: ``.venv/bin/python -m benchmarks.bench_time_optimal [--points 231] [--repeats 5]`` (prints the
figure as JSON; exit status 1 when the target is missed).

The case (issue 23): the paper's machine (default aluminium masses) along the paper's line (231 points)
under the paper's load, each DOKR on its path DP's schedule (``max_rail_step`` 1 mm, 21 nodes per rail;
its time is not counted), the rails through the C² cubic over the place (:func:`~prrr.optim.time_optimal.rail_path`),
with ``torque_max`` 20 N·m, ``rail_force_max`` 100 N, ``rail_speed_max`` 0.5 m/s and ``rail_accel_max``
10 m/s². ``seconds``: :func:`~prrr.optim.time_optimal.time_optimal` (the path's efforts, the backward and
forward passes, the maximum-velocity curve and the binding limits), wall and CPU time
(``time.process_time``), repeats after a warm-up; target ≤ 0.5 s of CPU for the variant that has a
traversal and the most rows (the 2-DOKR: its rails' forces and accelerations bind). The 3-RRR has none
(its torque near x = 0.405 m), the 3-DOKR neither here (its path schedule asks more than 100 N of a rail
at the line's end): both are timed too, as what the engine does when it reports where it stops.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

import numpy as np

from benchmarks.timing import stats
from prrr.core import paper
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassModel
from prrr.core.objective import fast_rail_objective
from prrr.optim.path import PathSettings, path_minimize
from prrr.optim.time_optimal import TimeLimits, rail_path, time_optimal

SECONDS = 0.5  # target [s] of CPU
LIMITS = TimeLimits(torque_max=20.0, rail_force_max=100.0, rail_speed_max=0.5, rail_accel_max=10.0)
TARGET_VARIANT = "2-DOKR"


def bench_variant(name: str, points: int, repeats: int) -> dict[str, Any]:
    """Time of one variant's time-optimal parametrisation (module docstring)."""
    manip = Manipulator(redundant_legs=paper.VARIANTS[name])
    s = np.linspace(0.0, paper.LINE_END[0] - paper.LINE_START[0], points)
    d = np.array([*paper.LINE_DIRECTION, 0.0])
    poses = np.array(paper.HOME_POSE) + s[:, None] * d
    wrench = np.array(paper.WRENCH)
    rho = np.zeros((points, 3))
    k = manip.redundant_index
    if k.size:
        f = fast_rail_objective(manip, poses, wrench, "revolute", 0.2)
        lo, hi = np.full(k.size, paper.RAIL_LIMITS[0]), np.full(k.size, paper.RAIL_LIMITS[1])
        rho[:, k] = path_minimize(f, lo, hi, points, PathSettings(0.001, 21), np.random.default_rng(0)).rho
    path = rail_path(manip, s, rho)
    args = (manip, MassModel.from_material(manip), poses, np.tile(d, (points, 1)), np.zeros((points, 3)), *path)
    result = time_optimal(*args, wrench, LIMITS, s)  # warm-up
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        result = time_optimal(*args, wrench, LIMITS, s)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    stop = result.no_traversal
    return {
        "variant": name,
        "points": points,
        "seconds": stats(wall),
        "cpu_seconds": stats(cpu),
        "min_time": result.min_time,
        "no_traversal": None if stop is None else stop._asdict(),
        "binding": {b or "none": int(np.sum(result.binding == b)) for b in sorted(set(result.binding))},
    }


def figure(points: int, repeats: int) -> dict[str, Any]:
    runs = [bench_variant(name, points, repeats) for name in paper.VARIANTS]
    target = next(r for r in runs if r["variant"] == TARGET_VARIANT)
    seconds = target["cpu_seconds"]["median"]
    return {
        "runs": runs,
        "target": {"seconds": seconds, "wall_seconds": target["seconds"]["median"], "seconds_met": seconds <= SECONDS},
    }


def _section(fig: dict[str, Any]) -> list[str]:
    lines = [
        "| variant | CPU s | wall s | min time [s] | no traversal | binding |",
        "|---|---|---|---|---|---|",
    ]
    for r in fig["runs"]:
        stop = r["no_traversal"]
        where = "" if stop is None else f"{stop['limit']} on s ∈ [{stop['from_s']:.3f}, {stop['to_s']:.3f}] m"
        mt = "" if r["min_time"] is None else f"{r['min_time']:.4g}"
        lines.append(
            f"| {r['variant']} | {r['cpu_seconds']['median']:.3f} | {r['seconds']['median']:.3f} | {mt} | {where} "
            f"| {', '.join(f'{k}: {v}' for k, v in r['binding'].items())} |"
        )
    t = fig["target"]
    lines += [
        "",
        f"Target: the {TARGET_VARIANT} in ≤ {SECONDS:g} s: {t['seconds']:.3f} s of CPU "
        f"({t['wall_seconds']:.3f} s wall) "
        f"**{'met' if t['seconds_met'] else 'MISSED'}**.",
    ]
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=231, help="samples along the line (default 231)")
    ap.add_argument("--repeats", type=int, default=5, help="timed repeats (default 5)")
    args = ap.parse_args(argv)
    fig = figure(args.points, args.repeats)
    print(json.dumps(fig, indent=2))
    print("\n".join(_section(fig)), file=sys.stderr)
    return 0 if fig["target"]["seconds_met"] else 1


if __name__ == "__main__":
    sys.exit(main())
