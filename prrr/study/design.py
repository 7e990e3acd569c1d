"""One design of a sweep (:mod:`prrr.config.sweep`): every variant run, each summed up as a sweep row.

:func:`run_design` is the task every executor runs: it takes the design's fully resolved experiment
mapping (picklable, the same on any machine) and returns plain numbers (:class:`DesignOutcome`).
"""

from __future__ import annotations

import time
from typing import Any

from prrr.config.experiment import parse_experiment
from prrr.core.validate import one_line
from prrr.sim.checks import SimChecks
from prrr.study.results import VariantSummary
from prrr.study.sweep_results import DesignOutcome, DesignRow
from prrr.study.variant import run_variant

__all__ = ["run_design", "design_row", "sim_problem"]


def sim_problem(sim: SimChecks) -> str:
    """One line when a MuJoCo check of the variant failed or its replay went unstable, else ""."""
    problems = [f"MuJoCo {name} failed: {error}" for name, _, error in sim.ran() if error is not None]
    if sim.replay is not None and not sim.replay.replay.stable:
        problems += [p for p in sim.replay.problems() if p.startswith("MuJoCo replay went unstable")]
    return one_line("; ".join(problems))


def design_row(summary: VariantSummary, error: str = "") -> DesignRow:
    """The sweep's figures of one variant (see :class:`prrr.study.sweep_results.DesignRow`)."""
    return DesignRow(
        variant=summary.name,
        peak_torque_norm=summary.peak_torque_norm,
        mean_torque_norm=summary.mean_torque_norm,
        max_abs_torque=summary.max_abs_torque,
        max_rail_force=summary.max_abs_force,
        rail_travel=summary.rail_travel if summary.rail_travel is not None else 0.0,
        near_singular_points=summary.near_singular_points,
        infeasible_points=summary.infeasible_points,
        peak_dynamic_torque_norm=summary.peak_dynamic_torque_norm,
        rms_dynamic_torque_norm=summary.rms_dynamic_torque_norm,
        max_rail_speed=summary.max_rail_speed,
        max_dynamic_rail_force=summary.max_dynamic_rail_force,
        error=error,
    )


def run_design(settings: Any, source: str) -> DesignOutcome:
    """Run one design: every variant, its optimiser and the MuJoCo checks its file enables (no video).

    A variant that raises is recorded with its one-line error and the other variants go on; ``settings``
    is the design's experiment mapping (already checked by the sweep), ``source`` its file.
    """
    t0 = time.perf_counter()
    exp = parse_experiment(settings, source=source)
    rows = []
    for variant in exp.variants:
        try:
            res = run_variant(exp, variant, None, mujoco=True, log=_silent)
            rows.append(design_row(res.summary(), sim_problem(res.sim)))
        except Exception as exc:  # noqa: BLE001 - a design's failure is a result, the sweep goes on
            rows.append(DesignRow(variant.name, error=one_line(f"{type(exc).__name__}: {exc}")))
    return DesignOutcome(tuple(rows), time.perf_counter() - t0)


def _silent(message: str) -> None:
    """A design's ``log``: its notes are in its rows."""
