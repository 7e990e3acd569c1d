"""Exact derivatives of the fused efforts with inertia with respect to the rail schedule, point by point.

The efforts at a point of a timed path depend on the schedule only through the k redundant rails'
position, rate and acceleration there, q_j = (ρ_j, ρ̇_j, ρ̈_j). :func:`schedule_jacobian` gives, with the
efforts of :func:`prrr.core.schedules.schedule_efforts` (the same arithmetic, the same numbers), their
derivatives ∂τ_i/∂q_j and ∂f_i/∂q_j, and those of the leg geometry that the constraints read (the rows of
J_x, the links' sine, the distal link along the rail). An optimiser over spline coefficients chains them
with the spline's linear maps (:mod:`prrr.core.splines`).

Derivation: forward mode, the chain rule through every line of :func:`prrr.core.schedules._leg` with three
seeds at once (a tangent axis of length 3 in front: d/dρ_j, d/dρ̇_j, d/dρ̈_j), written out as product and
quotient rules (``x_`` is the tangent of ``x``): for d = C − A(ρ) with A = O + ρ u, d' = −u, |d|' = d̂·d',
a' = |d|'(1 − a/|d|) (a = (l1² − l2² + |d|²)/(2|d|)), h' = −a a'/h, then the directions e, n, the rates θ̇, ψ̇
(ρ̇ enters through Ċ − Ȧ), the accelerations (ρ̈ through C̈ − Ä), the links' forces, k_i and h_i. A rail
moves only its own leg, so the platform balance Σ t_i a_i = F − G (M t = b, columns a_i) changes for leg j
as M dt = −(dk_j, dk_j^m/R) − t_j da_j: dt by the same cofactors as t (Cramer's rule), and τ_i = t_i (τ/t)_i,
f_i = t_i (f/t)_i + h_i by the product rule.

tests/test_schedule_jacobian.py checks every derivative against central finite differences of
:func:`~prrr.core.schedules.schedule_efforts` and the values against it bit for bit.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from prrr.core.geometry import Manipulator
from prrr.core.schedules import ScheduleEfforts, TimedPath, _Const, _Leg, _Point, _shaped
from prrr.core.statics import SINGULAR_DET

__all__ = ["ScheduleJacobian", "schedule_jacobian"]


class ScheduleJacobian(NamedTuple):
    """The efforts of candidate schedules and their exact derivatives, batch shape (..., P).

    With q_j = (ρ_j, ρ̇_j, ρ̈_j) the state of redundant rail j (order of ``redundant_legs``), k = dokr:

    Attributes:
        efforts: :class:`~prrr.core.schedules.ScheduleEfforts`, those of ``schedule_efforts``.
        tau: ∂τ_i/∂q_j, shape (..., P, 3, k, 3) [N·m per m, per m/s, per m/s²] (efforts, rails, q).
        force: ∂f_i/∂q_j, shape (..., P, 3, k, 3) [N per m, per m/s, per m/s²].
        rows: the unit-free J_x rows a_i = [n_i, (r_i × n_i)/R], shape (..., P, 3, 3) (legs, components).
        rows_rho: ∂a_i/∂ρ_i of the redundant legs, shape (..., P, k, 3) [1/m] (no other rail moves a row).
        link_sine: sin(ψ_i − θ_i) = h_i d_i/(l1_i l2_i) of every leg (signed), shape (..., P, 3).
        link_sine_rho: its derivative ∂/∂ρ_i for the redundant legs, shape (..., P, k) [1/m].
        along_rail: n_i·u_i of the redundant legs, shape (..., P, k); along_rail_rho: ∂/∂ρ_i [1/m].

    Everything is NaN where the efforts are (unreachable, singular, leg-singular).
    """

    efforts: ScheduleEfforts
    tau: np.ndarray
    force: np.ndarray
    rows: np.ndarray
    rows_rho: np.ndarray
    link_sine: np.ndarray
    link_sine_rho: np.ndarray
    along_rail: np.ndarray
    along_rail_rho: np.ndarray


class _Tangent(NamedTuple):
    """Tangents of a group of legs' :class:`~prrr.core.schedules._Leg` fields, shape (3, g, ..., P) each
    (seeds d/dρ, d/dρ̇, d/dρ̈ of the leg's own rail first)."""

    nx: np.ndarray
    ny: np.ndarray
    m: np.ndarray
    kx: np.ndarray
    ky: np.ndarray
    km: np.ndarray
    rail: np.ndarray
    tauf: np.ndarray
    fu: np.ndarray


def _geometry_jet(c: _Const, p: _Point, rho: np.ndarray, seed: np.ndarray) -> tuple[tuple[np.ndarray, ...], ...]:
    """Elbow directions e, n and the rates' factors, and their tangents (:func:`prrr.core.schedules._leg`)."""
    dx, dy = p.cox - rho * c.ux, p.coy - rho * c.uy
    dx_, dy_ = -c.ux * seed, -c.uy * seed
    d2 = dx * dx + dy * dy
    d = np.sqrt(d2)
    d_ = (dx * dx_ + dy * dy_) / d
    ok = (d >= c.lo) & (d <= c.hi) & (d > 0.0)
    ux, uy = dx / d, dy / d
    ux_, uy_ = (dx_ - ux * d_) / d, (dy_ - uy * d_) / d
    a = (c.l1 * c.l1 - c.l2 * c.l2 + d2) / (2.0 * d)
    a_ = d_ * (1.0 - a / d)
    h = c.sigma * np.sqrt(np.maximum(c.l1 * c.l1 - a * a, 0.0))
    h_ = -a * a_ / h
    ex, ey = (a * ux - h * uy) / c.l1, (a * uy + h * ux) / c.l1
    ex_ = (a_ * ux + a * ux_ - h_ * uy - h * uy_) / c.l1
    ey_ = (a_ * uy + a * uy_ + h_ * ux + h * ux_) / c.l1
    b, b_ = d - a, d_ - a_
    nx, ny = (b * ux + h * uy) / c.l2, (b * uy - h * ux) / c.l2
    nx_ = (b_ * ux + b * ux_ + h_ * uy + h * uy_) / c.l2
    ny_ = (b_ * uy + b * uy_ - h_ * ux - h * ux_) / c.l2
    hd = h * d
    hd_ = h_ * d + h * d_
    singular = ~(np.abs(hd) / (c.l1 * c.l2) > SINGULAR_DET)
    q = np.where(singular, np.nan, -1.0 / hd)
    q_ = q * q * hd_
    return (ex, ey, nx, ny, hd, q, ok, singular), (ex_, ey_, nx_, ny_, hd_, q_)


def _leg_jet(
    c: _Const, p: _Point, rho: np.ndarray, rd: np.ndarray, rdd: np.ndarray, inv_r: float
) -> tuple[_Leg, _Tangent]:
    """:func:`prrr.core.schedules._leg` (the same operations in the same order: the same numbers) with the
    tangents of its fields; arrays (g, ..., P) as there. Call under ``np.errstate(all="ignore")``."""
    seeds = np.eye(3).reshape((3, 3) + (1,) * rho.ndim)
    s_rho, s_rd, s_rdd = seeds[:, 0], seeds[:, 1], seeds[:, 2]
    (ex, ey, nx, ny, hd, q, ok, singular), (ex_, ey_, nx_, ny_, hd_, q_) = _geometry_jet(c, p, rho, s_rho)
    inv1, inv2 = c.l2 * q, c.l1 * q
    inv1_, inv2_ = c.l2 * q_, c.l1 * q_
    # Rates.
    dvx, dvy = p.cdx - rd * c.ux, p.cdy - rd * c.uy
    dvx_, dvy_ = -c.ux * s_rd, -c.uy * s_rd
    nd, ed = nx * dvx + ny * dvy, ex * dvx + ey * dvy
    td, pd = nd * inv1, -ed * inv2
    td_ = (nx_ * dvx + nx * dvx_ + ny_ * dvy + ny * dvy_) * inv1 + nd * inv1_
    pd_ = -(ex_ * dvx + ex * dvx_ + ey_ * dvy + ey * dvy_) * inv2 - ed * inv2_
    sq1, td2, pd2 = c.l1 * td * td, td * td, pd * pd
    td2_, pd2_ = 2.0 * td * td_, 2.0 * pd * pd_
    sq1_ = c.l1 * td2_
    aax, aay = rdd * c.ux, rdd * c.uy
    aax_, aay_ = c.ux * s_rdd, c.uy * s_rdd
    wx = (p.cddx - aax) + sq1 * ex + (c.l2 * pd2) * nx
    wy = (p.cddy - aay) + sq1 * ey + (c.l2 * pd2) * ny
    wx_ = -aax_ + sq1_ * ex + sq1 * ex_ + c.l2 * (pd2_ * nx + pd2 * nx_)
    wy_ = -aay_ + sq1_ * ey + sq1 * ey_ + c.l2 * (pd2_ * ny + pd2 * ny_)
    nw, ew = nx * wx + ny * wy, ex * wx + ey * wy
    tdd, pdd = nw * inv1, -ew * inv2
    tdd_ = (nx_ * wx + nx * wx_ + ny_ * wy + ny * wy_) * inv1 + nw * inv1_
    pdd_ = -(ex_ * wx + ex * wx_ + ey_ * wy + ey * wy_) * inv2 - ew * inv2_
    # Accelerations of the centres of mass.
    d1x, d1y = c.g1x * ex - c.g1y * ey, c.g1x * ey + c.g1y * ex
    d1x_, d1y_ = c.g1x * ex_ - c.g1y * ey_, c.g1x * ey_ + c.g1y * ex_
    f1x = c.m1 * (aax - tdd * d1y - td2 * d1x)
    f1y = c.m1 * (aay + tdd * d1x - td2 * d1y)
    f1x_ = c.m1 * (aax_ - tdd_ * d1y - tdd * d1y_ - td2_ * d1x - td2 * d1x_)
    f1y_ = c.m1 * (aay_ + tdd_ * d1x + tdd * d1x_ - td2_ * d1y - td2 * d1y_)
    l1tdd, l1tdd_ = c.l1 * tdd, c.l1 * tdd_
    d2x, d2y = c.g2x * nx - c.g2y * ny, c.g2x * ny + c.g2y * nx
    d2x_, d2y_ = c.g2x * nx_ - c.g2y * ny_, c.g2x * ny_ + c.g2y * nx_
    f2x = c.m2 * ((aax - l1tdd * ey - sq1 * ex) - pdd * d2y - pd2 * d2x)
    f2y = c.m2 * ((aay + l1tdd * ex - sq1 * ey) + pdd * d2x - pd2 * d2y)
    ax_ = aax_ - (l1tdd_ * ey + l1tdd * ey_) - (sq1_ * ex + sq1 * ex_)  # of the elbow B, x and y
    ay_ = aay_ + (l1tdd_ * ex + l1tdd * ex_) - (sq1_ * ey + sq1 * ey_)
    f2x_ = c.m2 * (ax_ - (pdd_ * d2y + pdd * d2y_) - (pd2_ * d2x + pd2 * d2x_))
    f2y_ = c.m2 * (ay_ + (pdd_ * d2x + pdd * d2x_) - (pd2_ * d2y + pd2 * d2y_))
    # What the leg asks of the platform and of its rail.
    hinge = (d1x * f1y - d1y * f1x) + c.j1 * tdd + c.l1 * (ex * f2y - ey * f2x)
    distal = (d2x * f2y - d2y * f2x) + c.i2 * pdd
    hinge_ = (
        (d1x_ * f1y + d1x * f1y_ - d1y_ * f1x - d1y * f1x_)
        + c.j1 * tdd_
        + c.l1 * (ex_ * f2y + ex * f2y_ - ey_ * f2x - ey * f2x_)
    )
    distal_ = (d2x_ * f2y + d2x * f2y_ - d2y_ * f2x - d2y * f2x_) + c.i2 * pdd_
    hi, di = hinge * inv1, distal * inv2
    hi_, di_ = hinge_ * inv1 + hinge * inv1_, distal_ * inv2 + distal * inv2_
    kx, ky = hi * nx - di * ex, hi * ny - di * ey
    kx_ = hi_ * nx + hi * nx_ - di_ * ex - di * ex_
    ky_ = hi_ * ny + hi * ny_ - di_ * ey - di * ey_
    rail = c.mc * rdd + c.ux * (f1x + f2x - kx) + c.uy * (f1y + f2y - ky)
    rail_ = c.mc * s_rdd + c.ux * (f1x_ + f2x_ - kx_) + c.uy * (f1y_ + f2y_ - ky_)
    m = (p.rx * ny - p.ry * nx) * inv_r
    m_ = (p.rx * ny_ - p.ry * nx_) * inv_r
    km, km_ = p.rx * ky - p.ry * kx, p.rx * ky_ - p.ry * kx_
    leg = _Leg(nx, ny, m, kx, ky, km, rail, hd / c.l2, -(nx * c.ux + ny * c.uy), ok, singular & ok)
    return leg, _Tangent(nx_, ny_, m_, kx_, ky_, km_, rail_, hd_ / c.l2, -(nx_ * c.ux + ny_ * c.uy))


_Vec = tuple[np.ndarray, np.ndarray, np.ndarray]


def _cofactors(rows: list[_Leg], path: TimedPath) -> tuple[list[np.ndarray], np.ndarray, list[_Vec]]:
    """:func:`prrr.core.schedules._balance` (the same numbers), with the cofactor vectors c_i: row i of M⁻¹
    is c_i / det."""
    (x1, y1, m1), (x2, y2, m2), (x3, y3, m3) = ((leg.nx, leg.ny, leg.m) for leg in rows)
    fx = path.wrench[:, 0] - (rows[0].kx + rows[1].kx + rows[2].kx)
    fy = path.wrench[:, 1] - (rows[0].ky + rows[1].ky + rows[2].ky)
    fm = (path.wrench[:, 2] - (rows[0].km + rows[1].km + rows[2].km)) / path.radius
    c23 = (y2 * m3 - m2 * y3, m2 * x3 - x2 * m3, x2 * y3 - y2 * x3)
    c31 = (y3 * m1 - m3 * y1, m3 * x1 - x3 * m1, x3 * y1 - y3 * x1)
    c12 = (y1 * m2 - m1 * y2, m1 * x2 - x1 * m2, x1 * y2 - y1 * x2)
    det = x1 * c23[0] + y1 * c23[1] + m1 * c23[2]
    inv = 1.0 / det
    cof: list[_Vec] = [c23, c31, c12]
    t = [(fx * cc[0] + fy * cc[1] + fm * cc[2]) * inv for cc in cof]
    return t, det, cof


def schedule_jacobian(
    manip: Manipulator, path: TimedPath, rho: np.ndarray, rho_dot: np.ndarray, rho_ddot: np.ndarray
) -> ScheduleJacobian:
    """The efforts of candidate schedules along ``path`` and their exact derivatives, all at once.

    Args:
        manip: the manipulator ``path`` was made for (:func:`prrr.core.schedules.timed_path`), k = dokr ≥ 1.
        rho, rho_dot, rho_ddot: the redundant rails' positions, rates and accelerations, shape (..., P, k)
            each [m, m/s, m/s²], as :func:`~prrr.core.schedules.schedule_efforts`.

    Returns:
        :class:`ScheduleJacobian` of batch shape (..., P).
    """
    rho, rd, rdd = (np.asarray(v, dtype=float) for v in (rho, rho_dot, rho_ddot))
    k, n = len(path.moving), path.pose.shape[0]
    if k == 0:
        raise ValueError(f"{manip.name}: no redundant rail, so no schedule to differentiate")
    if rho.shape[-2:] != (n, k) or rd.shape != rho.shape or rdd.shape != rho.shape:
        raise ValueError(f"rails, rates and accelerations must have shape (..., {n}, {k}), got {rho.shape}")
    r0, r1, r2 = (np.ascontiguousarray(np.moveaxis(v, -1, 0)) for v in (rho, rd, rdd))  # (k, ..., P)
    with np.errstate(all="ignore"):
        moving, tan = _leg_jet(*_shaped(path.const, path.points, r0.ndim), r0, r1, r2, 1.0 / path.radius)
        group = {i: (path.fixed_legs, j) for j, i in enumerate(path.fixed)}
        group |= {i: (moving, j) for j, i in enumerate(path.moving)}
        rows = [_Leg(*(field[j] for field in legs)) for legs, j in (group[i] for i in range(3))]
        t, det, cof = _cofactors(rows, path)
        unreachable = ~(rows[0].ok & rows[1].ok & rows[2].ok)
        singular = ~(np.abs(det) > SINGULAR_DET) & ~unreachable
        leg_singular = (rows[0].singular | rows[1].singular | rows[2].singular) & ~unreachable
        shape = np.broadcast_shapes(rho.shape[:-1], det.shape)
        tau, force = np.zeros(shape + (3,)), np.zeros(shape + (3,))
        d_tau, d_force = np.zeros((3, k, 3) + shape), np.zeros((3, k, 3) + shape)
        for i, leg in enumerate(rows):
            tau[..., i] = t[i] * leg.tauf
            if i in path.moving:
                force[..., i] = t[i] * leg.fu + leg.rail
        inv = 1.0 / det
        for j, i in enumerate(path.moving):  # rail j moves leg i alone
            rx = -tan.kx[:, j] - t[i] * tan.nx[:, j]
            ry = -tan.ky[:, j] - t[i] * tan.ny[:, j]
            rm = -tan.km[:, j] / path.radius - t[i] * tan.m[:, j]
            for e, leg in enumerate(rows):  # dt_e = (r · c_e)/det
                dt = (rx * cof[e][0] + ry * cof[e][1] + rm * cof[e][2]) * inv
                d_tau[e, j] = dt * leg.tauf
                if e in path.moving:
                    d_force[e, j] = dt * leg.fu
            d_tau[i, j] += t[i] * tan.tauf[:, j]
            d_force[i, j] += t[i] * tan.fu[:, j] + tan.rail[:, j]
    flags = (singular, unreachable, leg_singular)
    return _assemble(manip, path, moving, tan, rows, (tau, force, d_tau, d_force), flags)


def _assemble(
    manip: Manipulator,
    path: TimedPath,
    moving: _Leg,
    tan: _Tangent,
    rows: list[_Leg],
    values: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    flags: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> ScheduleJacobian:
    """Batch axes first, NaN where the efforts are undefined."""
    tau, force, d_tau, d_force = values
    singular, unreachable, leg_singular = flags
    shape = tau.shape[:-1]
    bad = np.broadcast_to(unreachable | singular | leg_singular, shape)
    last = lambda v: np.moveaxis(np.broadcast_to(v, (v.shape[0],) + shape), 0, -1)  # noqa: E731 - (g, ...) -> (..., g)
    some = bool(np.any(bad))

    def nan(v: np.ndarray, axes: int) -> np.ndarray:
        return np.where(bad.reshape(shape + (1,) * axes), np.nan, v) if some else v

    l1 = manip.l1
    sine = np.stack([np.broadcast_to(leg.tauf / l1[i], shape) for i, leg in enumerate(rows)], axis=-1)
    red = list(path.moving)
    a = np.stack([np.stack([np.broadcast_to(v, shape) for v in (leg.nx, leg.ny, leg.m)], -1) for leg in rows], -2)
    a_rho = np.stack([last(tan.nx[0]), last(tan.ny[0]), last(tan.m[0])], axis=-1)
    return ScheduleJacobian(
        ScheduleEfforts(
            nan(tau, 1), nan(force, 1), np.broadcast_to(singular, shape), np.broadcast_to(unreachable, shape),
            np.broadcast_to(leg_singular, shape),
        ),
        nan(np.moveaxis(d_tau, (0, 1, 2), (-3, -2, -1)), 3),
        nan(np.moveaxis(d_force, (0, 1, 2), (-3, -2, -1)), 3),
        nan(a, 2),
        nan(a_rho, 2),
        nan(sine, 1),
        nan(last(tan.tauf[0]) / l1[red], 1),
        nan(-last(moving.fu), 1),
        nan(-last(tan.fu[0]), 1),
    )  # fmt: skip
