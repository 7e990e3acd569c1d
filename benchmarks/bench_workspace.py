"""Benchmark of ``prrr workspace``: the 3-DOKR map over the paper's base with the GA, and its quality.

Run: ``.venv/bin/python -m benchmarks.bench_workspace [--grid 101] [--workers 2] [--sample 200] [--seed 0]``.

Speed: one 3-DOKR map (the experiment's GA, rails in [0.05, 0.10] m, the paper's load along −x) over
x, y ∈ [0, 0.5] m on a ``grid`` × ``grid`` lattice, chunked over ``workers`` processes
(:func:`prrr.workspace.map_poses`). Reported: wall time, the CPU seconds of this process and its
workers (so that "using both cores" is measured, not assumed: cores used = CPU s / wall s) and the
load average before and after (other work on the machine slows the numbers down).

Quality: at ``sample`` reachable poses drawn at random (seeded), the GA's objective against the
exhaustive reference's (:mod:`prrr.optim.exhaustive`) at the same poses: the share within 0.1 %
(the target is ≥ 99 %). Target of the speed figure: ≤ 10 s on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import time

import numpy as np

from prrr.description.experiment import parse_experiment
from prrr.description.workspace import WorkspaceSpec
from prrr.workspace import map_poses


def _cpu() -> float:
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def main(grid: int, workers: int, sample: int, seed: int) -> dict:
    spec = WorkspaceSpec((0.0, 0.5), (0.0, 0.5), 0.5 / (grid - 1), (0.0,))
    exp = parse_experiment(
        {
            "name": "bench",
            "load": {"direction": [-1, 0]},
            "variants": [{"name": "3-DOKR", "redundant_legs": [1, 2, 3]}],
            "optimizer": {"method": "ga"},
        }
    )
    variant, poses, wrench = exp.variants[0], spec.poses().reshape(-1, 3), exp.wrench()
    load_before = list(os.getloadavg())
    c0, t0 = _cpu(), time.perf_counter()
    ga = map_poses(variant, poses, wrench, exp.thresholds, workers=workers)
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    load_after = list(os.getloadavg())
    rng = np.random.default_rng(seed)
    reach = np.flatnonzero(ga.reachable)
    picked = np.sort(rng.choice(reach, size=min(sample, reach.size), replace=False))
    ref_exp = parse_experiment(
        {
            "name": "ref",
            "load": {"direction": [-1, 0]},
            "variants": [{"name": "3-DOKR", "redundant_legs": [1, 2, 3]}],
            "optimizer": {"method": "exhaustive"},
        }
    )
    ref = map_poses(ref_exp.variants[0], poses[picked], wrench, ref_exp.thresholds, workers=workers)
    a, b = ga.objective[picked], ref.objective
    both = np.isfinite(b)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = (a - b) / b
    within = both & np.isfinite(a) & (rel <= 1e-3)
    return {
        "grid": [grid, grid],
        "poses": len(poses),
        "reachable": int(ga.reachable.sum()),
        "feasible": int(ga.feasible.sum()),
        "workers": workers,
        "wall_seconds": round(wall, 2),
        "cpu_seconds": round(cpu, 2),
        "cores_used": round(cpu / wall, 2),
        "evaluations": ga.evaluations,
        "load_average_before": load_before,
        "load_average_after": load_after,
        "quality_sample": int(both.sum()),
        "quality_within_0.1pct": float(within.sum() / max(both.sum(), 1)),
        "quality_worst_rel": float(np.nanmax(np.where(both, rel, np.nan))) if both.any() else None,
        "ga_better_than_exhaustive": int((both & (rel < -1e-9)).sum()),
    }


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grid", type=int, default=101)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--sample", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    print(json.dumps(main(a.grid, a.workers, a.sample, a.seed), indent=2))
