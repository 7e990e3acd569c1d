"""The time-optimal traversal of one variant's path under its actuators' limits (TOPP-RA, in NumPy).

The path is the variant's: the platform's pose x(s) and the rails ρ(s) as functions of the place s along
it (the place u of :mod:`prrr.core.timing`, [m]; a schedule's rails over u are the C² cubic through its
samples, :func:`rail_path`). Along it the efforts are affine in s̈ and ṡ²
(:func:`prrr.core.dynamics.path_efforts`): e(s) = a(s)·s̈ + b(s)·ṡ² + c(s), c the statics of the load.
The limits (:class:`TimeLimits`), per gridpoint s_j, in the path variables (u = s̈, x = ṡ²):

- ``torque_max``, ``rail_force_max`` (required): |a u + b x + c| ≤ e_max, leg by leg;
- ``rail_accel_max`` (optional): |ρ' u + ρ'' x| ≤ a_max (second order, of the redundant rails);
- ``rail_speed_max`` (optional): |ρ'| √x ≤ v_max, i.e. x ≤ v_max²/ρ'² (first order);
- ``speed_max`` (optional): u̇ = ṡ ≤ speed_max, i.e. x ≤ speed_max².

The method is TOPP-RA's reachability analysis (Pham & Pham, "A new approach to time-optimal path
parameterization based on reachability analysis", IEEE T-RO 2018): s̈ = u_i is constant on each interval
[s_i, s_{i+1}], so x_{i+1} = x_i + 2 Δ_i u_i, and (u_i, x_i) keeps the limits of both ends of its interval
(the limits at s_{i+1} with x_{i+1}: TOPP-RA's "interpolation" scheme, so that every gridpoint keeps its
limits with the acceleration of either interval it bounds). A backward pass gives the controllable sets
K_i = [x_lo, x_hi] (the ṡ² from which rest at the end can still be reached), each stage two linear
programmes in the two variables (u, x); a forward pass from rest takes at each stage the largest u that
keeps x_{i+1} in K_{i+1}. The result is TOPP-RA's profile, bang-bang along the limits; it is the fastest
of the discretised problem where a larger x_i never shrinks what x_{i+1} can reach, not everywhere: on the
paper's 2-DOKR path-DP schedule (ρ'' up to 6e3 /m) one LP over every (u, x) keeping the same rows is 2.2 %
faster (benchmarks/toppra_comparison.py). The limits hold at the gridpoints; between them, only as the
grid resolves the path.

Why not the ``toppra`` package (measured by benchmarks/toppra_comparison.py, docs/benchmarks.md): given the
same canonical rows (from :func:`~prrr.core.dynamics.path_efforts`), gridpoints and interpolation scheme,
toppra 0.6.10's TOPPRA (seidel) finds the same minimum time (2e-8 to 5e-8 relative on a regular path, 7.8e-4
on the paper's 2-DOKR, whose two near-stops are set by rounding) in about a ninth of the CPU time (0.020 s
against 0.18 s on 231 points; both far under the 0.5 s target). It cannot report what prrr must: where no
traversal exists it gives a return code and the gridpoint where its backward pass emptied, no stretch and
no limit; and it answers with a traversal where the static load breaks a limit (the 3-RRR by its
singularity, passed at speed, 5× the torque limit inside an interval) or where the end pose cannot be held
at rest (the 3-DOKR). That check, the binding limits and the maximum-velocity curve (37 % of the CPU
time here) would stay prrr's anyway; what remains of TOPP-RA is a two-variable LP per stage, ~100 lines of
NumPy here, exact (each LP solved by its vertices on normalised rows), without a compiled dependency.
toppra is the oracle of tests/test_time_optimal_toppra.py.

Where even ṡ → 0 breaks a limit (the static load alone asks more than ``torque_max`` or
``rail_force_max``; a singular pose, where c is undefined, counts as breaking ``torque_max``), there is
no traversal: :class:`NoTraversal` names the first such stretch of s and the limit. (Such a point might be
passed at speed, the inertia carrying part of the load; prrr does not count that as a traversal: a stop
there would break the limit, and near a Type II singularity the pass needs one exact acceleration at the
crossing, between gridpoints.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from prrr.core.constraints import Constraints
from prrr.core.dynamics import PathEfforts, path_efforts
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassModel
from prrr.core.kinematics import inverse_kinematics
from prrr.core.splines import evaluate, interpolant
from prrr.core.validate import Context, number

__all__ = ["LIMIT_NAMES", "TimeLimits", "NoTraversal", "TimeOptimal", "rail_path", "time_optimal"]

#: The limits a time-optimal traversal keeps, in the order :attr:`TimeOptimal.binding` names them.
LIMIT_NAMES = ("torque_max", "rail_force_max", "rail_accel_max", "rail_speed_max", "speed_max", "corner")
#: A limit binds at a gridpoint when its relative slack (1 − |value|/limit) is at most this.
BIND_TOL = 1e-6
#: The profile keeps each limit shrunk by this share, so that the rounding of the efforts recomputed from
#: it (1e-15 relative) never puts a binding point over its limit: far below what anything measures.
MARGIN = 1e-9
#: Box on the LP variables, so that every stage's polygon is bounded: |s̈| ≤ _U_BOX [m/s²], ṡ² ≤ _X_BOX [m²/s²].
_U_BOX = 1e12
_X_BOX = 1e12
#: A vertex keeps a row when it exceeds it by at most this, relative (rows normalised to unit length).
_LP_TOL = 1e-10
_FIELD = Context()


@dataclass(frozen=True)
class TimeLimits:
    """The limits of a time-optimal traversal (module docstring); per leg: one number (as three) or three.

    Attributes:
        torque_max: |τ_i| with inertia [N·m], > 0, required.
        rail_force_max: |f_i| with inertia of the redundant legs' rails [N], > 0, required where there are
            rails (:func:`time_optimal` refuses None for a manipulator with one).
        rail_speed_max: |ρ̇_i| [m/s], > 0, or None. rail_accel_max: |ρ̈_i| [m/s²], > 0, or None.
        speed_max: the platform's speed along the path, u̇ = ṡ [m/s], > 0, or None.
    """

    torque_max: float | tuple[float, ...] | None = None
    rail_force_max: float | tuple[float, ...] | None = None
    rail_speed_max: float | tuple[float, ...] | None = None
    rail_accel_max: float | tuple[float, ...] | None = None
    speed_max: float | None = None

    def __post_init__(self) -> None:
        if self.torque_max is None:
            raise _FIELD.at("torque_max").error("the time-optimal traversal needs it (one number, or one per leg)")
        # Constraints holds the one rule for a per-leg limit: one number as three, or three, each > 0.
        legs = Constraints(
            torque_max=self.torque_max,
            rail_force_max=self.rail_force_max,
            rail_speed_max=self.rail_speed_max,
            rail_accel_max=self.rail_accel_max,
        )
        for key in ("torque_max", "rail_force_max", "rail_speed_max", "rail_accel_max"):
            object.__setattr__(self, key, getattr(legs, key))
        if self.speed_max is not None:
            object.__setattr__(
                self, "speed_max", number(_FIELD.at("speed_max"), self.speed_max, low=0.0, strict_low=True)
            )


class NoTraversal(NamedTuple):
    """Where no traversal exists: the stretch [from_s, to_s] of s [m] (gridpoints) and the limit broken."""

    from_s: float
    to_s: float
    limit: str


class TimeOptimal(NamedTuple):
    """The fastest traversal from rest to rest (N gridpoints).

    Attributes:
        s: the gridpoints, shape (N,) [m]. s_dot: the profile ṡ there, shape (N,) [m/s] (0 at both ends).
        s_ddot: s̈ on each interval [s_i, s_{i+1}], shape (N − 1,) [m/s²] (constant there: ṡ² is linear in s).
        s_dot_max: the maximum-velocity curve, the largest ṡ each gridpoint's limits allow, shape (N,) [m/s];
            0 where a point cannot be held at rest (no traversal passes it).
        t: the time at each gridpoint, shape (N,) [s], from 0.
        min_time: t at the end [s], or None where there is no traversal.
        no_traversal: where and which limit makes it impossible, or None.
        binding: per gridpoint the name of the limit at its bound (:data:`LIMIT_NAMES`; the tightest one),
            '' where none, shape (N,) object.
    A traversal that does not exist has zeros in s_dot, s_ddot and t, and s_dot_max where it is defined.
    """

    s: np.ndarray
    s_dot: np.ndarray
    s_ddot: np.ndarray
    s_dot_max: np.ndarray
    t: np.ndarray
    min_time: float | None
    no_traversal: NoTraversal | None
    binding: np.ndarray


def rail_path(manip: Manipulator, s: np.ndarray, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A rail schedule as a path: ρ(s), ρ'(s), ρ''(s) at the samples of the C² cubic through them over s.

    Args:
        manip: the manipulator (its redundant legs move; the others' entries are kept, derivatives 0).
        s: the samples' places, shape (N,) [m], increasing. rho: full rail vectors, shape (N, 3) [m].

    Returns:
        (ρ, ρ', ρ''), shape (N, 3) each [m, m/m, m/m²]: the natural spline (ρ'' = 0 at both ends), since
        the rails' rates at the ends follow from ṡ, which the traversal brings to rest there.
    """
    s, rho = np.asarray(s, dtype=float), np.asarray(rho, dtype=float)
    if rho.shape != (s.size, 3):
        raise ValueError(f"rho must have shape ({s.size}, 3) [m], got {rho.shape}")
    d1, d2 = np.zeros_like(rho), np.zeros_like(rho)
    k = manip.redundant_index
    if k.size:
        knots, coef = interpolant(s, rho[:, k], rest=False)
        d1[:, k], d2[:, k] = evaluate(knots, 3, coef, s, 1), evaluate(knots, 3, coef, s, 2)
    return rho, d1, d2


class _Rows(NamedTuple):
    """The limits at every gridpoint as rows p·u + q·x ≤ r, shape (N, m) each, and x ≤ x_max (N,).

    name: the index into :data:`LIMIT_NAMES` of each row (m,); x_name: that of x_max's limit (N,), −1: none.
    """

    p: np.ndarray
    q: np.ndarray
    r: np.ndarray
    name: np.ndarray
    x_max: np.ndarray
    x_name: np.ndarray


def _per_leg(value: float | tuple[float, ...] | None) -> np.ndarray:
    return np.broadcast_to(np.asarray(value, dtype=float), (3,))


def _rows(
    manip: Manipulator, eff: PathEfforts, drho: np.ndarray, ddrho: np.ndarray, limits: TimeLimits, rest_at: np.ndarray
) -> _Rows:
    """Every limit of :class:`TimeLimits` as linear rows in (u, x) (module docstring); x = 0 at ``rest_at``."""
    k = manip.redundant_index
    groups = [(eff.a.tau, eff.b.tau, eff.c.tau, _per_leg(limits.torque_max), 0)]
    if k.size:
        f = _per_leg(limits.rail_force_max)[k]
        groups.append((eff.a.force[:, k], eff.b.force[:, k], eff.c.force[:, k], f, 1))
        if limits.rail_accel_max is not None:
            acc = _per_leg(limits.rail_accel_max)[k]
            groups.append((drho[:, k], ddrho[:, k], np.zeros_like(drho[:, k]), acc, 2))
    p, q, r, name = [], [], [], []
    for a, b, c, full, which in groups:
        lim = full * (1.0 - MARGIN)
        p += [a, -a]
        q += [b, -b]
        r += [lim - c, lim + c]
        name += [which] * (2 * a.shape[1])
    n = drho.shape[0]
    x_max, x_name = np.full(n, np.inf), np.full(n, -1)
    if k.size and limits.rail_speed_max is not None:
        with np.errstate(divide="ignore"):
            bound = np.min((_per_leg(limits.rail_speed_max)[k] * (1.0 - MARGIN) / np.abs(drho[:, k])) ** 2, axis=1)
        x_name = np.where(bound < x_max, 3, x_name)
        x_max = np.minimum(bound, x_max)
    if limits.speed_max is not None:
        bound = np.full(n, (limits.speed_max * (1.0 - MARGIN)) ** 2)
        x_name = np.where(bound < x_max, 4, x_name)
        x_max = np.minimum(bound, x_max)
    x_max[rest_at], x_name[rest_at] = 0.0, 5
    return _Rows(np.hstack(p), np.hstack(q), np.hstack(r), np.array(name), x_max, x_name)


def _undefined(rows: _Rows) -> np.ndarray:
    """Gridpoints whose efforts are undefined (a singular or unreachable pose: NaN rows), shape (N,) bool."""
    return np.any(~np.isfinite(rows.p) | ~np.isfinite(rows.q) | ~np.isfinite(rows.r), axis=1)


def _breaks_at_rest(rows: _Rows) -> np.ndarray:
    """Gridpoints where at rest (u = x = 0) a limit breaks or the efforts are undefined, shape (N,) bool."""
    return np.any(~(rows.r >= 0.0) | ~np.isfinite(rows.p) | ~np.isfinite(rows.q), axis=1)


def _no_traversal(s: np.ndarray, rows: _Rows) -> NoTraversal | None:
    """The first stretch of gridpoints where even at rest (u = x = 0) a limit breaks (or the efforts are
    undefined, counted as ``torque_max``), or None."""
    bad_rows = ~(rows.r >= 0.0) | ~np.isfinite(rows.p) | ~np.isfinite(rows.q)  # NaN: a singular pose
    bad = _breaks_at_rest(rows)
    if not bad.any():
        return None
    first = int(np.argmax(bad))
    last = first + (int(np.argmin(bad[first:])) - 1 if not bad[first:].all() else len(bad) - first - 1)
    which = int(np.min(np.where(bad_rows[first], rows.name, len(LIMIT_NAMES))))
    return NoTraversal(float(s[first]), float(s[last]), LIMIT_NAMES[which])


class _Stage(NamedTuple):
    """One interval's rows g·(u, x) ≤ h, normalised to unit length: g (m, 2), h (m,)."""

    g: np.ndarray
    h: np.ndarray


def _stage(rows: _Rows, i: int, step: float) -> _Stage:
    """The limits of interval i in (u_i, x_i): its start's, and its end's with x_{i+1} = x_i + 2Δ u_i."""
    j = i + 1
    pu = np.concatenate([rows.p[i], rows.p[j] + 2.0 * step * rows.q[j], [0.0, 2.0 * step, 0.0, 1.0, -1.0, 0.0]])
    qx = np.concatenate([rows.q[i], rows.q[j], [1.0, 1.0, -1.0, 0.0, 0.0, 1.0]])
    h = np.concatenate([rows.r[i], rows.r[j], [rows.x_max[i], rows.x_max[j], 0.0, _U_BOX, _U_BOX, _X_BOX]])
    keep = np.isfinite(h)
    return _normalised(np.column_stack([pu[keep], qx[keep]]), h[keep])


def _normalised(g: np.ndarray, h: np.ndarray) -> _Stage:
    norm = np.hypot(g[:, 0], g[:, 1])
    live = norm > 0.0
    return _Stage(g[live] / norm[live, None], h[live] / norm[live])


def _x_range(stage: _Stage, extra: np.ndarray | None = None) -> tuple[float, float] | None:
    """min and max of x over the polygon g·(u, x) ≤ h (and ``extra`` rows (e, 3): g_u, g_x, h), or None.

    A bounded two-variable LP: its optimum is a vertex, the meeting of two rows that keeps every row."""
    g, h = stage
    if extra is not None:
        more = _normalised(extra[:, :2], extra[:, 2])
        g, h = np.vstack([g, more.g]), np.concatenate([h, more.h])
    i, j = np.triu_indices(len(h), 1)
    det = g[i, 0] * g[j, 1] - g[i, 1] * g[j, 0]
    ok = np.abs(det) > 1e-12
    i, j, det = i[ok], j[ok], det[ok]
    u = (h[i] * g[j, 1] - h[j] * g[i, 1]) / det
    x = (g[i, 0] * h[j] - g[j, 0] * h[i]) / det
    inside = np.all(g[:, 0, None] * u + g[:, 1, None] * x <= h[:, None] + _LP_TOL * (1.0 + np.abs(h[:, None])), axis=0)
    if not inside.any():
        return None
    return float(np.min(x[inside])), float(np.max(x[inside]))


def _controllable(stages: list[_Stage], step: np.ndarray) -> tuple[list[tuple[float, float]], int | None]:
    """The backward pass: K_i = [x_lo, x_hi] for i = 0..N−1 (K_{N−1} = {0}: rest at the end), and the
    interval i whose K_i is empty (None: every K_i holds something; the path starts at rest if 0 ∈ K_0)."""
    n = len(step) + 1
    sets: list[tuple[float, float]] = [(0.0, 0.0)] * n
    for i in range(n - 2, -1, -1):
        lo, hi = sets[i + 1]
        d = 2.0 * step[i]
        extra = np.array([[d, 1.0, hi], [-d, -1.0, -lo]])
        found = _x_range(stages[i], extra)
        if found is None:
            return sets, i
        sets[i] = (max(found[0], 0.0), found[1])
    return sets, None


def _forward(stages: list[_Stage], step: np.ndarray, sets: list[tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    """The forward pass from rest: the largest u_i keeping x_{i+1} in K_{i+1}; (x (N,), u (N − 1,))."""
    n = len(sets)
    x, u = np.zeros(n), np.zeros(n - 1)
    for i in range(n - 1):
        g, h = stages[i]
        lo, hi = sets[i + 1]
        d = 2.0 * step[i]
        gu = np.concatenate([g[:, 0], [d, -d]])
        room = np.concatenate([h - g[:, 1] * x[i], [hi - x[i], x[i] - lo]])
        up = gu > 1e-12
        best = float(np.min(room[up] / gu[up]))
        x[i + 1] = min(max(x[i] + d * best, lo, 0.0), hi)
        u[i] = (x[i + 1] - x[i]) / d  # consistent with the kept x, whatever the rounding
    return x, u


def _stage_limit(rows: _Rows, i: int) -> str:
    """The limit of interval i's gridpoints with the least room at rest: what an empty controllable set
    there runs into, as :data:`LIMIT_NAMES` names it."""
    room = np.concatenate([rows.r[i], rows.r[i + 1]]) / (np.abs(np.concatenate([rows.r[i], rows.r[i + 1]])) + 1.0)
    return LIMIT_NAMES[int(np.concatenate([rows.name, rows.name])[int(np.argmin(room))])]


def _max_velocity(rows: _Rows) -> np.ndarray:
    """The maximum-velocity curve: the largest x each gridpoint's own limits allow with some u, (N,) [m²/s²]."""
    out = np.zeros(rows.p.shape[0])
    box = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, _U_BOX], [-1.0, 0.0, _U_BOX], [0.0, 1.0, _X_BOX]])
    for j in range(len(out)):
        g = np.column_stack([rows.p[j], rows.q[j]])
        own = np.vstack([np.column_stack([g, rows.r[j]]), box, [[0.0, 1.0, min(rows.x_max[j], _X_BOX)]]])
        found = _x_range(_normalised(own[:, :2], own[:, 2]))
        out[j] = 0.0 if found is None else found[1]
    return out


def _binding(rows: _Rows, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Per gridpoint the tightest limit within :data:`BIND_TOL` of its bound, with either interval's u."""
    n = len(x)
    slack = np.full((n, len(LIMIT_NAMES)), np.inf)
    names = rows.name
    scale = rows.r + rows.r[:, _mirror(names)]  # 2·limit for each row's pair
    for us in (np.append(u, u[-1]), np.insert(u, 0, u[0])):
        value = rows.p * us[:, None] + rows.q * x[:, None]
        rel = (rows.r - value) / (0.5 * scale)
        for k in np.unique(names):
            slack[:, k] = np.minimum(slack[:, k], np.min(rel[:, names == k], axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        first = np.where(rows.x_max > 0, 1.0 - x / rows.x_max, np.inf)
    for k in (3, 4, 5):
        slack[:, k] = np.where(rows.x_name == k, first, slack[:, k])
    tight = np.argmin(slack, axis=1)
    out = np.array(LIMIT_NAMES, dtype=object)[tight]
    out = np.where(slack[np.arange(n), tight] <= BIND_TOL, out, "")
    return np.where(rows.x_name == 5, "corner", out)  # a corner stops the platform, whatever else binds there


def _mirror(names: np.ndarray) -> np.ndarray:
    """For each row of :func:`_rows` the index of its pair (the same limit's other sign)."""
    idx = np.arange(len(names))
    out = np.empty_like(idx)
    start = 0
    while start < len(names):
        end = start
        while end < len(names) and names[end] == names[start]:
            end += 1
        half = (end - start) // 2
        block = idx[start:end]
        out[start:end] = np.concatenate([block[half:], block[:half]])
        start = end
    return out


def time_optimal(
    manip: Manipulator,
    mass: MassModel,
    poses: np.ndarray,
    dposes: np.ndarray,
    ddposes: np.ndarray,
    rho: np.ndarray,
    drho: np.ndarray,
    ddrho: np.ndarray,
    wrench: np.ndarray,
    limits: TimeLimits,
    s: np.ndarray,
    rest_at: np.ndarray | None = None,
) -> TimeOptimal:
    """The fastest traversal of the path from rest to rest under ``limits`` (module docstring).

    Args:
        manip, mass: the manipulator and its mass model.
        poses, dposes, ddposes: x(s), x'(s), x''(s) at the gridpoints, shape (N, 3) [m, m, rad per m^k].
        rho, drho, ddrho: full rail vectors ρ(s), ρ'(s), ρ''(s), shape (N, 3) [m, per m^k]
            (:func:`rail_path`); the entries of legs without a rail are ignored.
        wrench: the load on the platform about P, shape (3,) or (N, 3) [N, N, N·m].
        limits: :class:`TimeLimits`.
        s: the gridpoints, shape (N,) [m], strictly increasing, N ≥ 2.
        rest_at: indices of gridpoints the platform must pass at rest (ṡ = 0: a path's corners, where x'(s)
            jumps and no finite acceleration turns it at speed), binding as ``corner``; None: none.

    Returns:
        :class:`TimeOptimal`.
    """
    s = np.asarray(s, dtype=float)
    if s.ndim != 1 or s.size < 2 or not np.all(np.diff(s) > 0):
        raise ValueError(f"s must be strictly increasing, shape (N,) with N >= 2 [m], got shape {s.shape}")
    arrays = [np.asarray(a, dtype=float) for a in (poses, dposes, ddposes, rho, drho, ddrho)]
    for name, a in zip(("poses", "dposes", "ddposes", "rho", "drho", "ddrho"), arrays, strict=True):
        if a.shape != (s.size, 3):
            raise ValueError(f"{name} must have shape ({s.size}, 3), got {a.shape}")
    poses, dposes, ddposes, rho, drho, ddrho = arrays
    if manip.dokr and limits.rail_force_max is None:
        raise ValueError("a manipulator with rails needs TimeLimits.rail_force_max [N]")
    legs = inverse_kinematics(manip, poses, rho)
    eff = path_efforts(manip, mass, poses, legs, dposes, ddposes, drho, ddrho, wrench)
    rest = np.zeros(0, dtype=int) if rest_at is None else np.asarray(rest_at, dtype=int)
    rows = _rows(manip, eff, drho, ddrho, limits, rest)
    n = s.size
    zeros = np.zeros(n)
    none = np.full(n, "", dtype=object)
    at_rest = _no_traversal(s, rows)
    if at_rest is not None:
        # Every point must hold at rest, not only be passed at speed with the inertia carrying the load: a
        # stop there (a controller's lag, an emergency) would break the limit, and near a Type II singularity
        # passing needs one exact acceleration at the crossing between two gridpoints, which none of them sees.
        vmax = zeros if _undefined(rows).any() else np.sqrt(_max_velocity(rows))
        vmax = np.where(_breaks_at_rest(rows), 0.0, vmax)  # no speed there counts: the point cannot be held
        return TimeOptimal(s, zeros, np.zeros(n - 1), vmax, zeros, None, at_rest, none)
    step = np.diff(s)
    stages = [_stage(rows, i, step[i]) for i in range(n - 1)]
    sets, empty = _controllable(stages, step)
    if empty is not None or sets[0][0] > 0.0:  # not met once every point holds at rest: u = x = 0 keeps all
        i = 0 if empty is None else empty
        stop = NoTraversal(float(s[i]), float(s[i + 1]), _stage_limit(rows, i))
        return TimeOptimal(s, zeros, np.zeros(n - 1), np.sqrt(_max_velocity(rows)), zeros, None, stop, none)
    x, u = _forward(stages, step, sets)
    s_dot = np.sqrt(np.maximum(x, 0.0)) + 0.0  # + 0.0: no −0.0 where the profile stops
    with np.errstate(divide="ignore"):
        dt = 2.0 * step / (s_dot[:-1] + s_dot[1:])
    t = np.concatenate([[0.0], np.cumsum(dt)])
    binding = _binding(rows, x, u)
    if not math.isfinite(t[-1]):
        stuck = int(np.argmax(~np.isfinite(dt)))
        which = binding[stuck] or binding[stuck + 1] or LIMIT_NAMES[0]
        stop = NoTraversal(float(s[stuck]), float(s[stuck + 1]), str(which))
        return TimeOptimal(s, s_dot, u, np.sqrt(_max_velocity(rows)), t, None, stop, binding)
    return TimeOptimal(s, s_dot, u, np.sqrt(_max_velocity(rows)), t, float(t[-1]), None, binding)
