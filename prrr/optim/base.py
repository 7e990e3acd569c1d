"""What every rail optimiser takes and returns, and the helpers they share.

An optimiser sees the problem only through an :data:`ObjectiveFn`: it knows nothing of the
mechanism. ``f(rho, idx)`` evaluates the objective of candidate rail positions ``rho`` of shape
(P', N, k) [m] (N candidates at each of P' trajectory points, k redundant rails) at the trajectory
points ``idx`` (int array of shape (P',)) and returns shape (P', N); ``inf`` marks an infeasible
candidate (unreachable or singular). Optimisers may call it with any subset of points and any N, so
that they can chunk to bound memory. The objectives themselves are in :mod:`prrr.core.objective`.

An objective may also be a :class:`SignedObjectiveFn`, with ``f.signed(rho, idx) -> (values, sign)``: the
same values and, from the same pass, the sign of det J_x (dimensionless) of each candidate, shape (P', N)
each, 0 where it is undefined (:func:`prrr.core.objective.fast_rail_objective` gives one). The path
optimiser then keeps that sign along its schedule (a sign change between two points is a Type II
crossing); without it, it does not.

Progress is one convention for all: ``progress(done, total)`` with ``done`` a running count of
``total`` units of work (generations, refinement rounds, trajectory points); an optimiser's last call
is ``progress(total, total)``, also when it stops early (its work is then done).

Memory: every optimiser estimates its peak from its settings, k and P before it runs
(:class:`MemoryEstimate`); the experiment file refuses what exceeds :func:`memory_limit`.

Errors: a method's settings dataclass checks its own fields with :mod:`prrr.core.validate` (a
:class:`~prrr.errors.ConfigError` naming the field, which the experiment file's loader prefixes with the
file and the key path); a wrong shape or type handed to an optimiser is a programming error
(``ValueError``, ``TypeError``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from prrr.core.objective import LatticeObjectiveFn, ObjectiveFn, SignedObjectiveFn

__all__ = [
    "ObjectiveFn",
    "SignedObjectiveFn",
    "LatticeObjectiveFn",
    "OptimProgress",
    "OptimResult",
    "MemoryEstimate",
    "MEMORY_CAP",
    "RAIL_STEP",
    "memory_limit",
    "check_box",
    "check_count",
    "nbytes",
]


OptimProgress = Callable[[int, int], None]
"""``progress(done, total)``: ``done`` of ``total`` units finished so far (a running count)."""

#: Upper bound of :func:`memory_limit` [bytes]: 8 GiB.
MEMORY_CAP = 8 * 2**30

#: The largest rail step between two consecutive trajectory points that a rail is taken to follow [m],
#: where a method sets no bound of its own (a per-point optimum may jump further): beyond it, a sign
#: change of det J_x is the rails jumping between assembly regions (:class:`prrr.study.results.Crossings`).
#: Also the experiment file's default bound of the path method (``optimizer.path.max_rail_step``), so that
#: by default both tell a jump from a followed step alike.
RAIL_STEP = 0.001


class OptimResult(NamedTuple):
    """Optimised rail positions along the trajectory.

    Attributes:
        rho: best rail positions, shape (P, k) [m].
        value: objective there, shape (P,).
        evaluations: objective evaluations spent (candidates × points).
        iterations: generations (GA), refinement rounds (exhaustive) or DP stages (path).
        sign_lost_at: the path optimiser with a signed objective, where no schedule within its bounds
            keeps the sign of det J_x: the first trajectory point (0-based) that no sign-keeping
            schedule from point 0 reaches (the schedule returned then has the fewest sign changes);
            None otherwise.
    """

    rho: np.ndarray
    value: np.ndarray
    evaluations: int
    iterations: int
    sign_lost_at: int | None = None
    rates: tuple[np.ndarray, np.ndarray] | None = None


class MemoryEstimate(NamedTuple):
    """An optimiser's estimated peak memory, before it runs.

    Attributes:
        bytes: estimated peak of the arrays it allocates, the objective's temporaries included [bytes].
        key: the settings field that sizes the largest part (the one to lower), e.g. ``population``.
    """

    bytes: int
    key: str


def memory_limit() -> int:
    """The most memory an optimiser may be estimated to need [bytes]: min(8 GiB, ½ MemAvailable).

    MemAvailable is read from ``/proc/meminfo`` (Linux); where it cannot be read the limit is
    :data:`MEMORY_CAP`.
    """
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(min(MEMORY_CAP, 0.5 * int(line.split()[1]) * 1024))
    except (OSError, ValueError, IndexError):
        pass
    return MEMORY_CAP


def check_count(name: str, value: object, least: int) -> int:
    """``value`` as an int, where it is an integer (Python or NumPy, not a bool) ≥ ``least``.

    For the counts handed to an optimiser's functions (points, half-widths), not for settings (which
    check themselves with :mod:`prrr.core.validate`).

    Raises:
        TypeError: not an integer. ValueError: below ``least``.
    """
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer >= {least}, got {value!r}")
    if value < least:
        raise ValueError(f"{name} must be an integer >= {least}, got {value!r}")
    return int(value)


def check_box(lower: np.ndarray, upper: np.ndarray, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """The rail box as float arrays of shape (k,) [m], and a number of points that is an integer ≥ 1.

    Raises:
        ValueError: shapes that differ or are not (k,), non-finite bounds or lower > upper (the box comes
            from a checked :class:`~prrr.core.geometry.Manipulator`: a bad one is a programming error),
            or ``n_points`` < 1. TypeError: ``n_points`` not an integer.
    """
    lower = np.atleast_1d(np.asarray(lower, dtype=float))
    upper = np.atleast_1d(np.asarray(upper, dtype=float))
    if lower.ndim != 1 or lower.shape != upper.shape:
        raise ValueError(f"lower and upper must both have shape (k,), got {lower.shape} and {upper.shape}")
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(lower <= upper)):
        raise ValueError(
            f"rail bounds must be finite with lower <= upper [m], got {lower.tolist()} and {upper.tolist()}"
        )
    check_count("n_points", n_points, 1)
    return lower, upper


def nbytes(*shape: int, itemsize: int = 8) -> int:
    """Bytes of an array of ``shape`` (float64 unless ``itemsize`` says otherwise), exact for huge sizes."""
    return math.prod(int(n) for n in shape) * itemsize
