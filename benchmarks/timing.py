"""Timing helpers: interleaved repeats after a warm-up, medians and spreads, machine facts, profiles."""

from __future__ import annotations

import cProfile
import datetime
import io
import os
import platform
import pstats
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["interleaved", "stats", "ratio_stats", "machine_info", "load_average", "profile_top"]


def interleaved(fns: dict[str, Callable[[], Any]], repeats: int, warmup: bool = True) -> dict[str, list[float]]:
    """Wall times [s] of each callable, run in turn ``repeats`` times (A, B, …, A, B, …).

    Interleaving makes a change of machine load hit every contender of a repeat alike, so that the
    per-repeat ratios are fair even on a shared machine. With ``warmup`` each callable first runs once
    untimed (imports, caches, allocator).
    """
    if warmup:
        for fn in fns.values():
            fn()
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t)
    return times


def stats(values: list[float]) -> dict[str, float]:
    """Median, min, max and relative spread (max − min)/median of a list of timings or rates."""
    a = np.asarray(values, dtype=float)
    med = float(np.median(a))
    return {
        "median": med,
        "min": float(a.min()),
        "max": float(a.max()),
        "spread": float((a.max() - a.min()) / med) if med else 0.0,
        "repeats": int(a.size),
    }


def ratio_stats(numerator: list[float], denominator: list[float], scale: float = 1.0) -> dict[str, float]:
    """Statistics of the per-repeat ratios scale·numerator[i]/denominator[i] (e.g. peer time / prrr time)."""
    return stats([scale * n / d for n, d in zip(numerator, denominator, strict=True)])


def load_average() -> list[float]:
    """The 1-, 5- and 15-minute load averages (empty where the OS does not report them)."""
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:  # pragma: no cover
        return []


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:  # pragma: no cover
        pass
    return platform.processor() or platform.machine()


def _version(module: str) -> str | None:
    try:
        mod = __import__(module)
    except Exception:  # noqa: BLE001 - a missing or broken peer is reported, never fatal
        return None
    return str(getattr(mod, "__version__", "unknown"))


def _git_commit(root: Path) -> str | None:
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def machine_info(root: Path) -> dict[str, Any]:
    """CPU model, cores, OS, versions of Python and the libraries, date, load average, git commit."""
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover
        usable = os.cpu_count()
    return {
        "date_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M:%S"),
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "os": platform.platform(),
        "python": platform.python_version(),
        "versions": {m: _version(m) for m in ("prrr", "numpy", "mujoco", "scipy", "deap", "pymoo")},
        "mujoco_gl": os.environ.get("MUJOCO_GL", "(unset)"),
        "load_average_start": load_average(),
        "git_commit": _git_commit(root),
    }


def profile_top(fn: Callable[[], Any], entries: int = 12) -> str:
    """cProfile of one call of ``fn``: the top ``entries`` functions by internal time, as text."""
    prof = cProfile.Profile()
    prof.enable()
    fn()
    prof.disable()
    buf = io.StringIO()
    st = pstats.Stats(prof, stream=buf)
    st.sort_stats("tottime").print_stats(entries)
    lines = [ln.rstrip() for ln in buf.getvalue().splitlines()]
    # Keep the header line with the totals and the table itself.
    start = next((i for i, ln in enumerate(lines) if "function calls" in ln), 0)
    return "\n".join(ln for ln in lines[start:] if ln.strip())
