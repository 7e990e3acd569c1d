"""Typed results of a design sweep: per design and variant, built once by :func:`prrr.app.sweep.run_sweep`.

A worker returns a :class:`DesignOutcome` (plain numbers, cheap to send between processes and machines,
and what the store keeps); :class:`SweepResult` gathers them in design order with the sweep they came from.
"""

from __future__ import annotations

from typing import NamedTuple

from prrr.config.sweep import Design, Sweep

__all__ = ["METRICS", "TIMED_METRICS", "DesignRow", "DesignOutcome", "DesignResult", "SweepResult"]

#: The figures of a variant moving (``trajectory.timing``): None, and no column of ``sweep.csv``, without.
TIMED_METRICS = (
    "peak_dynamic_torque_norm",
    "rms_dynamic_torque_norm",
    "max_rail_speed",
    "max_dynamic_rail_force",
)
#: The per-variant figures of a sweep, in the column order of ``sweep.csv``.
METRICS = (
    "peak_torque_norm",
    "mean_torque_norm",
    "max_abs_torque",
    "max_rail_force",
    "rail_travel",
    "near_singular_points",
    "infeasible_points",
    *TIMED_METRICS,
)


class DesignRow(NamedTuple):
    """One variant of one design.

    Attributes:
        variant: the variant's name.
        peak_torque_norm, mean_torque_norm: max and mean over the trajectory of ‖τ‖ [N·m].
        max_abs_torque: max over the points and legs of |τ_i| [N·m].
        max_rail_force: max |f_i| over the points and the actuated rails [N]; None without a rail.
        rail_travel: total rail motion Σ_points Σ_rails |Δρ| [m] (0 without a rail).
        near_singular_points: points flagged Type I or II.
        infeasible_points: points where no rails satisfy the constraints; None when none are set.
        peak_dynamic_torque_norm, rms_dynamic_torque_norm: max and RMS over time of ‖τ‖ with inertia [N·m];
            max_rail_speed [m/s], max_dynamic_rail_force [N]: over the actuated rails (None without one).
            All None without ``trajectory.timing`` (:class:`prrr.study.results.VariantSummary`).
        error: one line when the variant failed (an internal error, an unstable MuJoCo run), else "".
    """

    variant: str
    peak_torque_norm: float | None = None
    mean_torque_norm: float | None = None
    max_abs_torque: float | None = None
    max_rail_force: float | None = None
    rail_travel: float | None = None
    near_singular_points: int | None = None
    infeasible_points: int | None = None
    peak_dynamic_torque_norm: float | None = None
    rms_dynamic_torque_norm: float | None = None
    max_rail_speed: float | None = None
    max_dynamic_rail_force: float | None = None
    error: str = ""


class DesignOutcome(NamedTuple):
    """What running one design gives: a row per variant and the wall time on its worker [s]."""

    rows: tuple[DesignRow, ...]
    seconds: float


class DesignResult(NamedTuple):
    """One design of a sweep with its outcome.

    Attributes:
        design: the design (id, values, settings, key).
        outcome: its rows and wall time; None when skipped or lost.
        status: ``done`` (computed now), ``stored`` (taken from the store by ``--resume``), ``skipped``
            (out of reach, ``on_unreachable: skip``) or ``lost`` (its worker or pool failed; not stored,
            so ``--resume`` computes it).
        reason: why skipped or lost, else "".
    """

    design: Design
    outcome: DesignOutcome | None
    status: str
    reason: str = ""


class SweepResult(NamedTuple):
    """A whole sweep: every design in expansion order, and how it was run.

    Attributes:
        sweep: the sweep file, expanded.
        designs: one per design of ``sweep.designs``, same order.
        executor: a description of the executor (``local process pool``, ``dask tcp://...``).
        workers: worker processes (or Dask worker threads) used.
        seconds: wall time of the whole sweep [s].
    """

    sweep: Sweep
    designs: tuple[DesignResult, ...]
    executor: str
    workers: int
    seconds: float

    def count(self, status: str) -> int:
        """Designs with this status."""
        return sum(1 for d in self.designs if d.status == status)

    @property
    def failed(self) -> tuple[DesignResult, ...]:
        """Designs with at least one variant that failed."""
        return tuple(d for d in self.designs if d.outcome is not None and any(r.error for r in d.outcome.rows))
