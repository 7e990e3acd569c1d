"""The results layout on disk: ``trajectory.csv`` and ``summary.json``, written and read back in one place.

A row's place along the path: ``phi`` [rad] with ``phi_deg`` [deg] beside it (files give φ in degrees),
``s`` the path length of P and ``u`` the place that also advances where the platform turns (s itself on
a path that does not turn; :mod:`prrr.core.trajectory`), both [m] from the first point.

Floats are written with ``repr`` (the shortest string that reads back to the same float64), so the
same experiment gives byte-identical files. Nothing machine-time dependent (wall times) goes into
these files; the CLI prints timings instead.
"""

from __future__ import annotations

import csv
import io
import json
import math
import platform
from collections.abc import Iterable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from prrr.core.singularity import CLASS_NAMES, REGULAR, UNREACHABLE
from prrr.errors import PrrrError
from prrr.study.results import VariantResult
from prrr.study.timed import TimedAnalysis

__all__ = [
    "BASE_COLUMNS",
    "ANALYTIC_COLUMNS",
    "TIMED_COLUMNS",
    "trajectory_rows",
    "trajectory_csv",
    "write_csv",
    "write_summary",
    "versions",
    "fmt",
    "Results",
    "load_results",
]

BASE_COLUMNS = (
    "variant", "x", "y", "phi", "phi_deg", "s", "u",
    "rho1", "rho2", "rho3", "theta1", "theta2", "theta3",
    "tau1", "tau2", "tau3", "f1", "f2", "f3",
    "objective", "det_jx", "cond_jx",
    "min_link_clearance",
    "singular", "singularity",
)  # fmt: skip
#: The analytic columns: every one is a finite number or empty-by-design (f of a leg without a rail),
#: unless the row is flagged in ``singular``.
ANALYTIC_COLUMNS = BASE_COLUMNS[1:-2]
FLAG = BASE_COLUMNS.index("singular")
#: ``singularity`` labels beyond :data:`prrr.core.singularity.CLASS_NAMES` (see :class:`prrr.study.results.Crossings`):
#: a row on either side of a det J_x sign change between consecutive points (flagged), and a regular row
#: on either side of a sign change made by the rails jumping between assembly regions (not flagged).
TYPE_II_CROSSING = "type II crossing"
RAIL_JUMP = "rails jump between assembly regions"
SIM_COLUMNS = {
    "static": ("tau1_mj", "tau2_mj", "tau3_mj", "f1_mj", "f2_mj", "f3_mj"),
    "replay": (
        "x_sim", "y_sim", "phi_sim",
        "rho1_sim", "rho2_sim", "rho3_sim", "theta1_sim", "theta2_sim", "theta3_sim",
        "tau1_sim", "tau2_sim", "tau3_sim", "f1_sim", "f2_sim", "f3_sim",
        "tau1_ref", "tau2_ref", "tau3_ref",
    ),
    "dynamics": (
        "tau1_dyn_mj", "tau2_dyn_mj", "tau3_dyn_mj", "f1_dyn_mj", "f2_dyn_mj", "f3_dyn_mj",
        "x_fwd", "y_fwd", "phi_fwd", "track_fwd",
        "tau1_fwd", "tau2_fwd", "tau3_fwd", "f1_fwd", "f2_fwd", "f3_fwd", "feedback_share_fwd",
    ),
}  # fmt: skip
"""The MuJoCo checks' columns: ``*_mj`` the static check's; ``*_sim`` and ``*_ref`` the quasi-static
replay's; ``*_dyn_mj`` MuJoCo's inverse dynamics at the exact states of the timed motion, and ``*_fwd`` its
forward replay in time (the pose reached, the tracking error [m], the efforts applied, feed-forward plus
feedback, and the feedback's share of them)."""
#: With ``trajectory.timing``: each row's time [s], the platform's twist and acceleration (SI, rad/s), the
#: rails' rates, and the analytic efforts with inertia (:mod:`prrr.study.timed`); ``f*`` of a leg without
#: a rail left empty, as ``f*``.
TIMED_COLUMNS = (
    "t", "xd", "yd", "phid", "xdd", "ydd", "phidd",
    "rho1_d", "rho2_d", "rho3_d", "rho1_dd", "rho2_dd", "rho3_dd",
    "tau1_dyn", "tau2_dyn", "tau3_dyn", "f1_dyn", "f2_dyn", "f3_dyn",
)  # fmt: skip

#: With ``timing.profile: time_optimal``: the limit at its bound at each row of the fastest traversal
#: (:data:`prrr.optim.time_optimal.LIMIT_NAMES`), empty where none binds or there is no traversal.
BINDING_COLUMN = "binding"


def fmt(value: Any) -> str:
    """One CSV cell: floats by ``repr`` (round-trip exact), NaN/None as empty, bools as 0/1."""
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return "1" if value else "0"
    if isinstance(value, float | np.floating):
        v = float(value)
        if math.isnan(v):
            return ""
        return repr(v)
    return str(value)


def trajectory_rows(result: VariantResult) -> tuple[list[str], list[list[Any]]]:
    """Header and rows of one variant."""
    manip = result.variant.manipulator
    mask = manip.redundant_mask
    header = list(BASE_COLUMNS)
    sims = [name for name in SIM_COLUMNS if getattr(result.sim, name) is not None]  # failed checks: no columns
    feasible = result.feasible
    if feasible is not None:  # a variant with constraints
        header.append("feasible")
    moving = result.timed
    if moving is not None:
        header += TIMED_COLUMNS
    binding = None if result.fastest is None else result.fastest.profile.binding
    if binding is not None:
        header.append(BINDING_COLUMN)
    for name in sims:
        header += SIM_COLUMNS[name]
    rows = []
    e, ind = result.efforts, result.indicators
    path, places = result.path_length, result.places
    phi_deg = np.degrees(result.poses[:, 2])
    n = len(result.poses)
    crossing, jump = result.crossings.rows(n), result.crossings.rows(n, jumps=True)
    clearance = result.clearance
    for p in range(n):
        kind = int(ind.kind[p])
        label = CLASS_NAMES[kind]
        if kind != UNREACHABLE and crossing[p]:
            label = TYPE_II_CROSSING
        elif kind == REGULAR and jump[p]:
            label = RAIL_JUMP
        label = "exact type II" if e.singular[p] else label
        row: list[Any] = [result.variant.name, *result.poses[p], phi_deg[p], path[p], places[p]]
        row += [*result.rho[p], *result.legs.theta[p]]
        row += [*e.tau[p]]
        row += [e.force[p, i] if mask[i] else None for i in range(3)]
        row += [result.objective[p], ind.det[p], ind.cond[p]]
        row += [clearance[p]]
        row += [bool(kind != 0 or crossing[p] or e.singular[p]), label]
        if not row[FLAG] and not all(v is None or math.isfinite(v) for v in row[1:FLAG]):
            # Never an unflagged inf/NaN: a non-finite analytic value marks its row (a safety net;
            # the statics makes efforts NaN only at flagged poses).
            row[FLAG], row[FLAG + 1] = True, "non-finite"
        if feasible is not None:
            row.append(bool(feasible[p]))
        if moving is not None:
            row += _timed_cells(moving, mask, p)
        if binding is not None:
            row.append(binding[p])
        for name in sims:
            check = getattr(result.sim, name)
            if name == "replay":
                rr = check.replay
                row += [*rr.pose[p], *rr.rho[p], *check.theta[p], *rr.tau[p]]
                row += [rr.force[p, i] if mask[i] else None for i in range(3)]
                row += [*check.tau_ref[p]]
            elif name == "dynamics":
                fwd = check.timed.replay
                row += [*check.tau[p]]
                row += [check.force[p, i] if mask[i] else None for i in range(3)]
                row += [*fwd.pose[p], fwd.tracking_error[p], *fwd.tau[p]]
                row += [fwd.force[p, i] if mask[i] else None for i in range(3)]
                row += [fwd.feedback_share[p]]
            else:
                row += [*check.tau[p]]
                row += [check.force[p, i] if mask[i] else None for i in range(3)]
        rows.append(row)
    return header, rows


def _timed_cells(moving: TimedAnalysis, mask: np.ndarray, p: int) -> list[Any]:
    """Row ``p``'s cells of :data:`TIMED_COLUMNS`."""
    m, r, e = moving.motion, moving.rates, moving.efforts
    cells: list[Any] = [m.t[p], *m.twist[p], *m.accel[p], *r.rho_dot[p], *r.rho_ddot[p], *e.tau[p]]
    return cells + [e.force[p, i] if mask[i] else None for i in range(3)]


def write_csv(path: Path, results: Iterable[VariantResult]) -> None:
    """``trajectory.csv``: one row per variant and trajectory point; columns are the union over variants."""
    path.write_text(trajectory_csv(results), encoding="utf-8")


def trajectory_csv(results: Iterable[VariantResult]) -> str:
    """The text of ``trajectory.csv`` (see :func:`write_csv`)."""
    header: list[str] = []
    blocks = []
    for res in results:
        h, rows = trajectory_rows(res)
        blocks.append((h, rows))
        header += [c for c in h if c not in header]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for h, rows in blocks:
        index = {c: i for i, c in enumerate(h)}
        for row in rows:
            writer.writerow([fmt(row[index[c]]) if c in index else "" for c in header])
    return buf.getvalue()


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    return obj


def versions() -> dict[str, str]:
    """Versions of prrr, Python and the numerical libraries."""
    import matplotlib
    import mujoco

    from prrr._version import __version__

    return {
        "prrr": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
        "matplotlib": matplotlib.__version__,
    }


def write_summary(path: Path, summary: dict) -> None:
    """``summary.json``, keys in insertion order, 2-space indent, NaN as null and ±inf as strings."""
    path.write_text(json.dumps(_jsonable(summary), indent=2, allow_nan=False) + "\n", encoding="utf-8")


class Results(NamedTuple):
    """A results folder.

    Attributes:
        folder: where it was read from.
        summary: the parsed ``summary.json``.
        columns: per variant name, a dict of column name to array (float; NaN for empty cells, except
            the text columns ``variant``, ``singularity`` and ``binding``).
    """

    folder: Path
    summary: dict
    columns: dict[str, dict[str, np.ndarray]]

    def variant(self, name: str) -> dict[str, np.ndarray]:
        """Columns of one variant, with a helpful error for an unknown name."""
        if name not in self.columns:
            raise PrrrError(f"{self.folder}: no variant {name!r}; variants: {', '.join(self.columns)}")
        return self.columns[name]


TEXT = {"variant", "singularity", BINDING_COLUMN}


def load_results(folder: str | Path) -> Results:
    """Read a folder written by ``prrr run``."""
    folder = Path(folder)
    try:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        with open(folder / "trajectory.csv", encoding="utf-8", newline="") as fh:
            rows = list(csv.DictReader(fh))
    except FileNotFoundError as exc:
        raise PrrrError(f"{folder}: not a complete results folder ({exc.filename} missing)") from None
    grouped: dict[str, list[dict]] = {}
    for row in rows:
        grouped.setdefault(row["variant"], []).append(row)
    columns = {}
    for name, group in grouped.items():
        cols = {}
        for key in group[0]:
            values = [r[key] for r in group]
            cols[key] = np.array(values) if key in TEXT else np.array([float(v) if v else np.nan for v in values])
        columns[name] = cols
    return Results(folder, summary, columns)
