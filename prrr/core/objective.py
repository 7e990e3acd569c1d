"""The rail objective of the paper (Eq. 15), general and fused, side by side.

Definition (Eq. 15, with the project's homogenisation choice, see docs/conventions.md), from the efforts
e = −JᵀF of :mod:`prrr.core.statics`:

- ``revolute``: τᵀτ = Σ_i τ_i², the three revolute torques [N²·m²];
- ``all``: τᵀτ + L²·fᵀf, adding the prismatic forces f_i of the redundant legs times the
  characteristic length L [m] (the paper calls its Jacobians "dimensionally homogenized" without
  saying how; this is the project's choice);
- ``peak`` (beyond the paper): max_i |τ_i| [N·m], the figure a motor is sized by.

Constraints (:mod:`prrr.core.constraints`): given limits, the fitness functions return the ranking
:func:`prrr.core.constraints.ranked` of (objective, total normalised violation), the violation computed in
the same pass from the same rows, so that every optimiser ranks feasibility first.

Unreachable legs (|A_i C_i| outside [|l1 − l2|, l1 + l2], or zero) and exactly singular poses
(|det| ≤ :data:`prrr.core.statics.SINGULAR_DET` of the unit-free J_x) score ``inf`` in the fitness
functions, so that no optimiser picks them.

Two implementations of the same number:

- General (:func:`objective_of`, :func:`objective_values`, :func:`rail_objective`): through the
  analytic core, :func:`prrr.core.kinematics.inverse_kinematics` (elbow by the law of cosines, θ_i by one
  ``arctan2``) and :func:`prrr.core.statics.efforts` (Cramer's rule on the Jacobian rows). It builds the
  whole :class:`~prrr.core.kinematics.LegSolution` and :class:`~prrr.core.statics.Efforts` stacks; the
  reference, and what the study reports.
- Fused (:func:`fast_objective_values`, :func:`fast_rail_objective`): the fitness of the optimisers,
  which call it millions of times; the same arithmetic with far fewer operations and temporaries:

  - Elbow by the law of cosines, no angles: with d = C_i − A_i, d = |d|,
    a = (l1² − l2² + d²)/(2d) and h = √(l1² − a²), the elbow is B_i = A_i + a·d̂ + σ_i·h·d̂⊥
    (d̂⊥ = d̂ turned by +90°, σ_i = ±1 the working-mode sign), so n_i = (C_i − B_i)/l2.
  - The sine that enters λ_i needs no θ_i either: n·[sin θ, −cos θ] = −(e × n)_z with
    e = (B − A)/l1, and (B − A) × (C − B) = (B − A) × d = −σ·h·d, so n·[sin θ, −cos θ] = σ·h·d/(l1·l2)
    and τ_i = l1·t_i·σ·h·d/(l1·l2) = t_i·σ·h·d/l2.
  - Platform balance Σ t_i a_i = F (rows a_i = [n_i, (r_i × n_i)/R]) by Cramer's rule, as in
    :func:`prrr.core.statics.efforts`, with the same exact-singularity threshold.
  - In :func:`fast_rail_objective`, legs without a rail do not depend on the candidate: their rows
    are computed once per trajectory point and broadcast, so a k-DOKR candidate costs only k legs.
    On a lattice of candidates (``f.lattice``, :class:`LatticeObjectiveFn`) each leg's terms are
    computed on its own rail's nodes and the products broadcast, the same operations on the same
    floats: the 51³ lattice of the path optimiser costs 3 × 51 leg solutions per point, not 3 × 51³.

tests/test_fastobjective.py checks the two against each other to 1e-10 relative on random inputs,
every working mode and every redundancy set.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from prrr.core.clearance import PAIRS, PointClearance, Xy, fused_segments, least_distance2
from prrr.core.constraints import Constraints, clearance_excess, ranked
from prrr.core.geometry import Manipulator
from prrr.core.kinematics import inverse_kinematics
from prrr.core.statics import SINGULAR_DET, Efforts, efforts

__all__ = [
    "ObjectiveFn",
    "SignedObjectiveFn",
    "LatticeObjectiveFn",
    "OBJECTIVES",
    "EVALUATION_BYTES",
    "check_objective",
    "objective_of",
    "objective_values",
    "rail_objective",
    "fast_objective_values",
    "fast_rail_objective",
]

ObjectiveFn = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""``f(rho, idx)``: the objective of candidate rails ``rho`` (P', N, k) [m] at trajectory points ``idx`` (P',),
shape (P', N); what every optimiser minimises (:mod:`prrr.optim.base`)."""

#: One leg's Jacobian row (n_x, n_y, (r × n)_z / R) in the fused pass, arrays broadcasting together.
_Row = tuple[np.ndarray, np.ndarray, np.ndarray]


@runtime_checkable
class SignedObjectiveFn(Protocol):
    """An :data:`ObjectiveFn` that also gives, from the same pass, the sign of det J_x of each candidate.

    ``f(rho, idx)`` as :data:`ObjectiveFn`; ``f.signed(rho, idx) -> (values, sign)``: the same values and
    the sign of det J_x (dimensionless, -1, 0 or +1), shape (P', N) each, 0 where the value is ``inf``
    (unreachable or singular). :func:`fast_rail_objective` gives one; the path optimiser keeps the sign
    along its schedule when its objective is one (``isinstance(f, SignedObjectiveFn)``).
    """

    def __call__(self, rho: np.ndarray, idx: np.ndarray) -> np.ndarray: ...

    def signed(self, rho: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


@runtime_checkable
class LatticeObjectiveFn(SignedObjectiveFn, Protocol):
    """A :class:`SignedObjectiveFn` that also evaluates a whole lattice of candidates, leg by leg.

    ``f.lattice(axes, idx) -> (values, sign)``: ``axes`` k arrays of shape (n_j,) [m], the nodes of each
    redundant rail; the values and signs of ``f.signed`` at every node of their product (rail j along axis
    j + 1, C order) at the trajectory points ``idx`` (P',), shape (P', n_1, …, n_k) each, equal bit for bit
    to ``f.signed`` at those candidates. A leg's terms depend on its own rail alone, so they cost n_j
    evaluations, not n_1 ⋯ n_k (the path optimiser's lattice, :func:`prrr.optim.lattice.lattice_costs`).
    """

    def lattice(self, axes: Sequence[np.ndarray], idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


_Evaluate = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
_LatticeEvaluate = Callable[[Sequence[np.ndarray], np.ndarray], tuple[np.ndarray, np.ndarray]]


class _Signed:
    """A :class:`LatticeObjectiveFn` from its ``signed`` and ``lattice`` functions; calling it gives the values."""

    def __init__(self, signed: _Evaluate, lattice: _LatticeEvaluate) -> None:
        self._signed, self._lattice = signed, lattice

    def __call__(self, rho: np.ndarray, idx: np.ndarray) -> np.ndarray:
        return self._signed(rho, idx)[0]

    def signed(self, rho: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._signed(rho, idx)

    def lattice(self, axes: Sequence[np.ndarray], idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._lattice(axes, idx)


#: The objectives: Eq. 15's two (see the module docstring), and ``peak``, max_i |τ_i| [N·m] (the figure
#: a motor is sized by).
OBJECTIVES = ("revolute", "all", "peak")

#: Bytes of temporaries that :func:`fast_rail_objective` allocates at its peak per candidate and
#: trajectory point evaluated in one call (36 float64 arrays of the candidates' shape; tracemalloc
#: measures 160–270 for 1–3 rails and a few thousand candidates, tests/test_memory.py); the
#: optimisers' memory estimates use it.
EVALUATION_BYTES = 288


def check_objective(kind: str) -> None:
    """Refuse an objective that is not one of :data:`OBJECTIVES` (ValueError: the experiment file's
    ``optimizer.objective`` is checked where it is read)."""
    if kind not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {kind!r}")


# --------------------------------------------------------------------------------------------------
# General: through the analytic core


def objective_of(manip: Manipulator, eff: Efforts, kind: str = "revolute", length: float = 0.2) -> np.ndarray:
    """The objective of given efforts, shape (...) [N²·m²]; NaN where they are undefined (singular, unreachable).

    Args:
        manip: the manipulator (unused by the formula; kept so that every objective takes it first).
        eff: from :func:`prrr.core.statics.efforts`, batch shape (...).
        kind: ``revolute`` (Σ τ_i²), ``all`` (Σ τ_i² + L²·Σ f_i² over the redundant legs) or ``peak``
            (max_i |τ_i|).
        length: characteristic length L [m] for ``all``.
    """
    check_objective(kind)
    if kind == "peak":
        return np.max(np.abs(eff.tau), axis=-1)
    value = np.sum(eff.tau**2, axis=-1)
    if kind == "all":
        value = value + length**2 * np.sum(eff.force**2, axis=-1)
    return value


def objective_values(
    manip: Manipulator,
    pose: np.ndarray,
    rho: np.ndarray,
    wrench: np.ndarray,
    kind: str = "revolute",
    length: float = 0.2,
) -> np.ndarray:
    """Objective at poses and full rail vectors, shape (...) (the broadcast batch shape).

    Unreachable or exactly singular configurations score ``inf``. Rail positions outside
    ``manip.rail_limits`` are evaluated like any other (the optimisers keep to the limits themselves).

    Args:
        manip: the manipulator.
        pose: shape (..., 3) [m, m, rad].
        rho: full rail vectors, shape (..., 3) [m].
        wrench: applied wrench [F_x, F_y, M_z], shape (..., 3) [N, N, N·m]; all three broadcasting.
        kind: as :func:`objective_of`.
        length: as :func:`objective_of`.
    """
    legs = inverse_kinematics(manip, pose, rho)
    value = objective_of(manip, efforts(manip, legs, wrench), kind, length)
    return np.where(legs.ok & np.isfinite(value), value, np.inf)


def rail_objective(
    manip: Manipulator, poses: np.ndarray, wrench: np.ndarray, kind: str = "revolute", length: float = 0.2
) -> ObjectiveFn:
    """The objective over a trajectory, as the :data:`prrr.optim.base.ObjectiveFn` of the optimisers.

    Args:
        manip: a :class:`prrr.core.geometry.Manipulator` with k ≥ 0 redundant legs.
        poses: trajectory poses, shape (P, 3) [m, m, rad].
        wrench: applied wrench per point, shape (P, 3) or (3,) [N, N, N·m].
        kind: ``revolute`` or ``all``.
        length: characteristic length for ``all`` [m].

    Returns:
        ``f(rho, idx)``: rho shape (P', N, k) [m], idx int shape (P',) -> shape (P', N); ``inf`` for
        infeasible candidates.
    """
    check_objective(kind)
    poses = np.asarray(poses, dtype=float)
    wrench = np.broadcast_to(np.asarray(wrench, dtype=float), poses.shape)

    def f(rho: np.ndarray, idx: np.ndarray) -> np.ndarray:
        idx = np.asarray(idx)
        full = manip.full_rho(rho)  # (P', N, 3)
        return objective_values(manip, poses[idx][:, None, :], full, wrench[idx][:, None, :], kind, length)

    return f


# --------------------------------------------------------------------------------------------------
# Fused: the optimisers' fitness


def _leg(
    dx: np.ndarray, dy: np.ndarray, l1: float, l2: float, sigma: float, rxs: np.ndarray, rys: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Distal direction, Jacobian-row entry and torque factor of one leg.

    Call under ``np.errstate(all="ignore")``: entries of unreachable legs may be NaN or inf; the
    caller masks them with ``ok``.

    Args:
        dx, dy: components of d = C − A [m], any broadcasting shapes.
        l1, l2: link lengths [m]; sigma: working-mode sign ±1.
        rxs, rys: r = C − P divided by the platform size R = max |C_i − P| (unit-free).

    Returns:
        (nx, ny, m, g, ok): n = (C − B)/l2, m = (r × n)/R, g = τ_i / t_i = σ·h·d/l2 [m], and the
        reachability of the leg (bool).
    """
    d2 = dx * dx + dy * dy
    d = np.sqrt(d2)
    ok = (d >= abs(l1 - l2)) & (d <= l1 + l2) & (d > 0.0)
    ad = (l1 * l1 - l2 * l2 + d2) / (2.0 * d2)  # a/d
    q = np.sqrt(np.maximum(l1 * l1 / d2 - ad * ad, 0.0)) * (sigma / l2)  # σ·h/(d·l2)
    p = (1.0 - ad) * (1.0 / l2)  # (d − a)/(d·l2)
    nx = p * dx + q * dy
    ny = p * dy - q * dx
    m = rxs * ny - rys * nx
    g = q * d2
    return nx, ny, m, g, ok


def _value(
    rows: Sequence[_Row],
    gs: Sequence[np.ndarray],
    fx: np.ndarray | None,
    fy: np.ndarray | None,
    fm: np.ndarray | None,
) -> tuple[np.ndarray, tuple[np.ndarray, ...], np.ndarray, np.ndarray, list[np.ndarray]]:
    """Σ τ_i² from Σ t_i a_i = F by Cramer's rule, and the leg forces.

    Args:
        rows: three (nx, ny, m) triples, arrays broadcasting together.
        gs: τ_i / t_i per leg.
        fx, fy, fm: scaled wrench [F_x, F_y, M_z/R] [N], broadcasting; ``None`` for a component that
            is zero everywhere (its terms are skipped).

    Returns:
        (value, t, regular, det, tau): Σ τ_i² [N²·m²], the leg forces (t1, t2, t3) [N], where
        |det| > SINGULAR_DET (elsewhere the numbers are meaningless), det J_x (dimensionless) and the
        torques (τ1, τ2, τ3) [N·m].
    """
    (x1, y1, m1), (x2, y2, m2), (x3, y3, m3) = rows
    # c_jk = a_j × a_k; t_i = F·c_jk / det with (i, j, k) cyclic.
    c23 = (y2 * m3 - m2 * y3, m2 * x3 - x2 * m3, x2 * y3 - y2 * x3)
    det = x1 * c23[0] + y1 * c23[1] + m1 * c23[2]
    regular = np.abs(det) > SINGULAR_DET
    inv = 1.0 / det
    parts = {
        0: (fx, lambda: (y3 * m1 - m3 * y1, y1 * m2 - m1 * y2)),
        1: (fy, lambda: (m3 * x1 - x3 * m1, m1 * x2 - x1 * m2)),
        2: (fm, lambda: (x3 * y1 - y3 * x1, x1 * y2 - y1 * x2)),
    }
    num: list[np.ndarray] | None = None
    for comp, (fc, other) in parts.items():
        if fc is None:
            continue
        c31, c12 = other()
        terms = [fc * c for c in (c23[comp], c31, c12)]
        num = terms if num is None else [a + b for a, b in zip(num, terms, strict=True)]
    if num is None:  # no load at all
        zero = np.zeros_like(det)
        return zero, (zero, zero, zero), regular, det, [zero, zero, zero]
    t = tuple(n * inv for n in num)
    tau = [t[i] * gs[i] for i in range(3)]
    value = tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2]
    return value, t, regular, det, tau


def _cond(rows: Sequence[_Row]) -> np.ndarray:
    """2-norm condition number of the 3×3 matrix with rows ``rows`` (arrays broadcasting), in closed form:
    the eigenvalues of the symmetric Gram matrix G = M Mᵀ by the trigonometric solution of its cubic."""
    a = rows
    g = [[a[i][0] * a[j][0] + a[i][1] * a[j][1] + a[i][2] * a[j][2] for j in range(3)] for i in range(3)]
    q = (g[0][0] + g[1][1] + g[2][2]) / 3.0
    p1 = g[0][1] ** 2 + g[0][2] ** 2 + g[1][2] ** 2
    p2 = (g[0][0] - q) ** 2 + (g[1][1] - q) ** 2 + (g[2][2] - q) ** 2 + 2.0 * p1
    p = np.sqrt(p2 / 6.0)
    b = [[(g[i][j] - (q if i == j else 0.0)) / p for j in range(3)] for i in range(3)]
    detb = (
        b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1])
        - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
        + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0])
    )
    angle = np.arccos(np.clip(0.5 * detb, -1.0, 1.0)) / 3.0
    top = q + 2.0 * p * np.cos(angle)
    low = q + 2.0 * p * np.cos(angle + 2.0 * np.pi / 3.0)
    cond = np.sqrt(top / low)
    return np.where(p > 0.0, np.where(low > 0.0, cond, np.inf), 1.0)


def _violation(
    limits: Constraints | None,
    rows: Sequence[_Row],
    gs: Sequence[np.ndarray],
    t: Sequence[np.ndarray],
    tau: Sequence[np.ndarray],
    u: np.ndarray,
    l1: np.ndarray,
    red: Sequence[int],
    clearance2: np.ndarray | None = None,
) -> np.ndarray | None:
    """Total normalised violation of ``limits`` (:func:`prrr.core.constraints.violation`, the same number)
    from the fused pass's rows, torque factors, leg forces and torques, and the squared link clearance
    (:mod:`prrr.core.clearance`, given where ``limits`` has ``link_clearance_min``) [m²]; None without limits."""
    if limits is None or not limits.any:
        return None
    total: np.ndarray | float = 0.0
    if limits.link_clearance_min is not None and clearance2 is not None:
        total = total + clearance_excess(np.sqrt(clearance2), limits.link_clearance_min)
    if limits.cond_max is not None:
        total = total + np.maximum(0.0, _cond(rows) / limits.cond_max - 1.0)
    sin_psi = [np.abs(gs[i]) / l1[i] for i in range(3)]
    if limits.type1_min is not None:
        for i in range(3):
            ind = sin_psi[i]
            if i in red:
                ind = np.maximum(ind, np.abs(rows[i][0] * u[i, 0] + rows[i][1] * u[i, 1]))
            total = total + np.maximum(0.0, 1.0 - ind / limits.type1_min)
    if limits.elbow_min_deg is not None:
        for i in range(3):
            total = total + np.maximum(0.0, 1.0 - sin_psi[i] / limits.sin_elbow_min)
    if isinstance(limits.torque_max, tuple):  # None or, once checked, one limit per leg
        for i in range(3):
            total = total + np.maximum(0.0, np.abs(tau[i]) / limits.torque_max[i] - 1.0)
    if isinstance(limits.rail_force_max, tuple):
        for i in red:
            fi = t[i] * (rows[i][0] * u[i, 0] + rows[i][1] * u[i, 1])
            total = total + np.maximum(0.0, np.abs(fi) / limits.rail_force_max[i] - 1.0)
    return np.asarray(total)


def _finish(
    kind: str,
    value: np.ndarray,
    t: Sequence[np.ndarray],
    tau: Sequence[np.ndarray],
    rows: Sequence[_Row],
    u: np.ndarray,
    red: Sequence[int],
    length2: float,
) -> np.ndarray:
    """The objective of ``kind`` from the fused pass (``value`` = Σ τ_i²)."""
    if kind == "peak":
        value = np.maximum(np.maximum(np.abs(tau[0]), np.abs(tau[1])), np.abs(tau[2]))
    elif kind == "all":
        for i in red:
            fi = t[i] * (rows[i][0] * u[i, 0] + rows[i][1] * u[i, 1])
            value = value + length2 * fi * fi
    return value


def fast_objective_values(
    manip: Manipulator,
    pose: np.ndarray,
    rho: np.ndarray,
    wrench: np.ndarray,
    kind: str = "revolute",
    length: float = 0.2,
    limits: Constraints | None = None,
) -> np.ndarray:
    """Drop-in for :func:`objective_values`, without trigonometry of the legs.

    Args:
        pose: shape (..., 3) [m, m, rad]; rho: full rail vectors, shape (..., 3) [m];
            wrench: applied wrench [F_x, F_y, M_z], shape (..., 3) [N, N, N·m]; all broadcasting.
        kind: ``revolute`` (Σ τ_i² [N²·m²]) or ``all`` (+ L²·Σ f_i² over the redundant legs).
        length: characteristic length L [m] for ``all``.
        limits: constraints; with some set, the result is :func:`prrr.core.constraints.ranked` of the
            objective and the violation (the objective itself where every limit holds).

    Returns:
        shape (...) (the broadcast batch shape); ``inf`` where a leg cannot reach or J_x is singular.
    """
    check_objective(kind)
    pose = np.asarray(pose, dtype=float)
    rho = np.asarray(rho, dtype=float)
    wrench = np.asarray(wrench, dtype=float)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    local = manip.platform_points
    base, u = manip.base_points, manip.rail_directions
    l1, l2, sig = manip.l1, manip.l2, manip.elbow_signs
    inv_r = 1.0 / manip.platform_radius
    with np.errstate(all="ignore"):
        rows: list[_Row] = []
        gs: list[np.ndarray] = []
        ok: np.ndarray | bool = True
        joints: list[Xy] = []
        links: dict[int, tuple[Xy, Xy]] = {}
        clearing = limits is not None and limits.link_clearance_min is not None
        for i in range(3):
            rx = c * local[i, 0] - s * local[i, 1]
            ry = s * local[i, 0] + c * local[i, 1]
            dx = pose[..., 0] + rx - base[i, 0] - rho[..., i] * u[i, 0]
            dy = pose[..., 1] + ry - base[i, 1] - rho[..., i] * u[i, 1]
            nx, ny, m, g, ok_i = _leg(dx, dy, l1[i], l2[i], sig[i], rx * inv_r, ry * inv_r)
            rows.append((nx, ny, m))
            gs.append(g)
            ok = ok & ok_i
            if clearing:
                joints.append((pose[..., 0] + rx, pose[..., 1] + ry))
                links[i] = ((dx, dy), (nx, ny))
        value, t, regular, _, tau = _value(rows, gs, wrench[..., 0], wrench[..., 1], wrench[..., 2] * inv_r)
        red = [int(i) for i in manip.redundant_index]
        value = _finish(kind, value, t, tau, rows, u, red, length**2)
        clearance2 = least_distance2(fused_segments(manip, joints, links), PAIRS) if clearing else None
        excess = _violation(limits, rows, gs, t, tau, u, l1, red, clearance2)
        good = ok & regular & np.isfinite(value)
    out = np.where(good, value, np.inf)
    return out if excess is None else ranked(out, np.where(good, excess, np.inf))


_Pair = tuple[np.ndarray, np.ndarray]


def _point_terms(
    manip: Manipulator, poses: np.ndarray, c: np.ndarray, s: np.ndarray, inv_r: float, red: Sequence[int]
) -> tuple[list[_Pair], list[_Pair], dict[int, tuple[np.ndarray, ...]], np.ndarray]:
    """Per point and leg: r/R and C − O, shape (P, 1); whole leg solutions of the legs without a rail; and
    where those are all defined, shape (P, 1)."""
    local, base = manip.platform_points, manip.base_points
    l1, l2, sig = manip.l1, manip.l2, manip.elbow_signs
    rs: list[_Pair] = []
    co: list[_Pair] = []
    fixed: dict[int, tuple[np.ndarray, ...]] = {}
    with np.errstate(all="ignore"):
        for i in range(3):
            rx = c * local[i, 0] - s * local[i, 1]
            ry = s * local[i, 0] + c * local[i, 1]
            cox = (poses[:, 0] + rx - base[i, 0])[:, None]
            coy = (poses[:, 1] + ry - base[i, 1])[:, None]
            rs.append(((rx * inv_r)[:, None], (ry * inv_r)[:, None]))
            co.append((cox, coy))
            if i not in red:  # ρ_i = 0: d = C − O
                fixed[i] = _leg(cox, coy, l1[i], l2[i], sig[i], *rs[i])
    fixed_ok = np.ones((poses.shape[0], 1), dtype=bool)
    for i in fixed:
        fixed_ok &= fixed[i][4]
    return rs, co, fixed, fixed_ok


def _point_clearance(
    manip: Manipulator,
    limits: Constraints | None,
    poses: np.ndarray,
    c: np.ndarray,
    s: np.ndarray,
    co: list[_Pair],
    fixed: dict[int, tuple[np.ndarray, ...]],
) -> PointClearance | None:
    """The clearance kernel's per-point part where ``limits`` set ``link_clearance_min``, else None."""
    if limits is None or limits.link_clearance_min is None:
        return None
    joints = [  # C per point and leg, shape (P, 1)
        ((poses[:, 0] + (c * x - s * y))[:, None], (poses[:, 1] + (s * x + c * y))[:, None])
        for x, y in manip.platform_points
    ]
    with np.errstate(all="ignore"):
        fixed_links = {i: (co[i], (fixed[i][0], fixed[i][1])) for i in fixed}
        return PointClearance(manip, joints, fixed_links, limits.link_clearance_min)


def fast_rail_objective(
    manip: Manipulator,
    poses: np.ndarray,
    wrench: np.ndarray,
    kind: str = "revolute",
    length: float = 0.2,
    limits: Constraints | None = None,
) -> LatticeObjectiveFn:
    """Same signature and semantics as :func:`rail_objective`, evaluated fast; with ``limits``, ranked
    feasibility first (:func:`prrr.core.constraints.ranked`, violation from the same pass). The function also
    has ``f.signed(rho, idx) -> (values, sign)``: the same values and, from the same pass, the sign of
    det J_x per candidate (0 where undefined), which the path optimiser keeps along its schedule.

    Everything that does not depend on the candidate rail positions (platform joints, the legs
    without a rail, the scaled wrench) is computed once here, per trajectory point.

    Args:
        manip: a :class:`prrr.core.geometry.Manipulator` with k ≥ 0 redundant legs.
        poses: trajectory poses, shape (P, 3) [m, m, rad].
        wrench: applied wrench per point, shape (P, 3) or (3,) [N, N, N·m].
        kind: ``revolute`` or ``all``.
        length: characteristic length for ``all`` [m].

    Returns:
        ``f(rho, idx)``: rho shape (P', N, k) [m], idx int shape (P',) -> shape (P', N); ``inf`` for
        infeasible candidates. ``f.signed(rho, idx)`` -> (the same values, sign of det J_x), both of
        shape (P', N); the sign is 0 where the value is ``inf`` (unreachable or singular).
        ``f.lattice(axes, idx)`` -> both at every node of the product of k rail axes (:class:`LatticeObjectiveFn`).
    """
    check_objective(kind)
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3:
        raise ValueError(f"poses must have shape (P, 3) [m, m, rad], got {poses.shape}")
    wrench = np.broadcast_to(np.asarray(wrench, dtype=float), poses.shape)
    inv_r = 1.0 / manip.platform_radius
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    u = manip.rail_directions
    l1, l2, sig = manip.l1, manip.l2, manip.elbow_signs
    k = manip.dokr
    red = [int(i) for i in manip.redundant_index]
    # Scaled wrench per point; a component that is zero everywhere is skipped.
    F: list[np.ndarray | None] = [
        None if not np.any(fc) else np.ascontiguousarray(fc)[:, None]
        for fc in (wrench[:, 0], wrench[:, 1], wrench[:, 2] * inv_r)
    ]
    rs, co, fixed, fixed_ok = _point_terms(manip, poses, c, s, inv_r, red)
    length2 = float(length) ** 2
    clearance = _point_clearance(manip, limits, poses, c, s, co, fixed)

    def evaluate(
        rails: Sequence[np.ndarray], idx: np.ndarray, shape: tuple[int, ...], rho: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Values and signs of det J_x, shape ``shape`` = (P', ...): ``rails[j]`` broadcasts to it (rail j [m]);
        ``rho`` (P', N, k), the same rails as candidates, where the clearance limit is set (its kernel's input)."""

        def at(a: np.ndarray) -> np.ndarray:  # a per-point array (P, 1) at ``idx``, broadcasting to ``shape``
            return a[idx].reshape(shape[:1] + (1,) * (len(shape) - 1))

        rows: list[_Row] = []
        gs: list[np.ndarray] = []
        ok = at(fixed_ok)
        links: dict[int, tuple[Xy, Xy]] = {}
        with np.errstate(all="ignore"):
            for i in range(3):
                if i in fixed:
                    nx, ny, m, g, _ = (at(a) for a in fixed[i])
                else:
                    rj = rails[red.index(i)]
                    dx = at(co[i][0]) - rj * u[i, 0]
                    dy = at(co[i][1]) - rj * u[i, 1]
                    nx, ny, m, g, ok_i = _leg(dx, dy, l1[i], l2[i], sig[i], at(rs[i][0]), at(rs[i][1]))
                    ok = ok & ok_i
                    if clearance is not None:  # else d is not kept: the kernel's memory without the limit
                        links[i] = ((dx, dy), (nx, ny))
                rows.append((nx, ny, m))
                gs.append(g)
            value, t, regular, det, tau = _value(rows, gs, *(None if fc is None else at(fc) for fc in F))
            value = _finish(kind, value, t, tau, rows, u, red, length2)
            clearance2 = None if clearance is None or rho is None else clearance(idx, rho, links)
            excess = _violation(limits, rows, gs, t, tau, u, l1, red, clearance2)
            good = ok & regular & np.isfinite(value)
        out = np.where(good, value, np.inf)
        if excess is not None:
            out = ranked(out, np.where(good, excess, np.inf))
        sign = np.where(good, np.sign(det), 0.0)
        if out.shape != shape:
            out, sign = np.broadcast_to(out, shape).copy(), np.broadcast_to(sign, shape).copy()
        return out, sign

    def signed(rho: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rho = np.asarray(rho, dtype=float)
        idx = np.asarray(idx)
        if rho.ndim != 3 or rho.shape[0] != idx.shape[0] or rho.shape[2] != k:
            raise ValueError(
                f"{manip.name}: candidates must have shape (P', N, {k}) with P' = len(idx) = {idx.shape[0]}, "
                f"got {rho.shape}"
            )
        return evaluate([rho[..., j] for j in range(k)], idx, rho.shape[:2], rho)

    def lattice(axes: Sequence[np.ndarray], idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        idx = np.asarray(idx)
        if len(axes) != k or idx.ndim != 1 or any(np.ndim(a) != 1 for a in axes):
            raise ValueError(f"{manip.name}: lattice needs {k} axes of shape (n_j,) and idx of shape (P',)")
        dims = tuple(len(a) for a in axes)
        if clearance is not None:  # the clearance's kernel takes candidates: the lattice's nodes as such
            mesh = np.stack(np.meshgrid(*(np.asarray(a, dtype=float) for a in axes), indexing="ij"), -1)
            rho = np.ascontiguousarray(np.broadcast_to(mesh.reshape(1, -1, k), (idx.shape[0], mesh[..., 0].size, k)))
            out, sign = signed(rho, idx)
            return out.reshape((idx.shape[0],) + dims), sign.reshape((idx.shape[0],) + dims)
        grid = [
            np.asarray(a, dtype=float).reshape((1,) * (1 + j) + (-1,) + (1,) * (k - 1 - j)) for j, a in enumerate(axes)
        ]
        return evaluate(grid, idx, (idx.shape[0],) + dims)

    return _Signed(signed, lattice)
