"""A sweep's layout on disk, written and read back in one place.

``<out>/``:

- ``sweep.csv``: one row per design and variant (a skipped or lost design: one row, no variant), see
  :data:`prrr.study.sweep_results.METRICS`; floats by ``repr`` so that the same file gives the same bytes
  whatever the executor, the number of workers or how often the sweep was resumed.
- ``sweep.json``: the settings, versions, executor and per-design wall times (machine dependent, never
  in the CSV).
- ``designs/<key>.json``: the store, one file per finished design under the SHA-256 of its settings
  (:attr:`prrr.config.sweep.Design.key`); what ``--resume`` reads.
- ``.prrr-sweep``: marks a folder prrr made for a sweep (only such a folder is reused or cleared).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, NamedTuple

from prrr.config.sweep import value_label
from prrr.errors import PrrrError
from prrr.io.tables import fmt, versions, write_summary
from prrr.study.sweep_results import METRICS, TIMED_METRICS, DesignOutcome, DesignRow, SweepResult

__all__ = [
    "SweepRow",
    "SweepTable",
    "sweep_table",
    "write_sweep_csv",
    "read_sweep_csv",
    "write_sweep_json",
    "DesignStore",
    "prepare_folder",
    "write_text_atomic",
    "write_json_atomic",
    "MARKER",
]

MARKER = ".prrr-sweep"
COUNTS = ("near_singular_points", "infeasible_points")


class SweepRow(NamedTuple):
    """One row of ``sweep.csv``.

    Attributes:
        design: the design's id (``d07``).
        values: the swept values as written (:func:`prrr.config.sweep.value_label`), one per key path.
        variant: the variant's name ("" for a skipped or lost design).
        metrics: one per :data:`METRICS` (None where empty).
        error: "" when fine; the reason for a failed variant (``...``), a skipped design (``skipped: ...``)
            or a lost one (``not computed: ...``).
    """

    design: str
    values: tuple[str, ...]
    variant: str
    metrics: tuple[float | int | None, ...]
    error: str

    def metric(self, name: str) -> float | int | None:
        """The value of one of :data:`METRICS`."""
        return self.metrics[METRICS.index(name)]

    def number(self, name: str) -> float:
        """The value of one of :data:`METRICS` as a float, NaN where it is empty."""
        value = self.metric(name)
        return math.nan if value is None else float(value)


class SweepTable(NamedTuple):
    """The content of ``sweep.csv``: the swept key paths and the rows in design order."""

    paths: tuple[str, ...]
    rows: tuple[SweepRow, ...]

    @property
    def columns(self) -> tuple[str, ...]:
        """The metric columns present: ``infeasible_points`` only when some variant has constraints, each of
        :data:`TIMED_METRICS` only when some variant has it (a timed design)."""
        optional = ("infeasible_points", *TIMED_METRICS)
        return tuple(m for m in METRICS if m not in optional or any(r.metric(m) is not None for r in self.rows))

    @property
    def header(self) -> tuple[str, ...]:
        return ("design", *self.paths, "variant", *self.columns, "error")

    @property
    def variants(self) -> tuple[str, ...]:
        """Variant names in order of first appearance."""
        return tuple(dict.fromkeys(r.variant for r in self.rows if r.variant))

    def computed(self, variant: str | None = None) -> tuple[SweepRow, ...]:
        """Rows without an error and with a finite peak torque (of one variant, or all)."""
        return tuple(
            r
            for r in self.rows
            if not r.error
            and r.variant
            and (variant is None or r.variant == variant)
            and math.isfinite(r.number("peak_torque_norm"))
        )

    def best(self, variant: str, metric: str = "peak_torque_norm") -> tuple[SweepRow, ...]:
        """The computed rows of ``variant`` from the lowest ``metric`` up (ties: design order)."""
        rows = [r for r in self.computed(variant) if r.metric(metric) is not None]
        return tuple(sorted(rows, key=lambda r: r.number(metric)))

    def pareto(self, x: str = "rail_travel", y: str = "peak_torque_norm") -> tuple[SweepRow, ...]:
        """The rows no other row beats in both ``x`` and ``y`` (lower is better), by increasing ``x``.

        Of rows with equal (x, y) the first in design order is kept.
        """
        rows = [r for r in self.computed() if math.isfinite(r.number(x))]
        front, best = [], math.inf
        for r in sorted(rows, key=lambda r: (r.number(x), r.number(y))):
            if r.number(y) < best:
                front.append(r)
                best = r.number(y)
        return tuple(front)


def sweep_table(result: SweepResult) -> SweepTable:
    """The table of a sweep's results, rows in design order and, within a design, in variant order."""
    rows = []
    for d in result.designs:
        values = tuple(value_label(v) for v in d.design.values)
        if d.outcome is None:
            prefix = "skipped" if d.status == "skipped" else "not computed"
            rows.append(SweepRow(d.design.id, values, "", (None,) * len(METRICS), f"{prefix}: {d.reason}"))
            continue
        for r in d.outcome.rows:
            rows.append(SweepRow(d.design.id, values, r.variant, tuple(getattr(r, m) for m in METRICS), r.error))
    return SweepTable(result.sweep.spec.paths, tuple(rows))


def write_sweep_csv(path: Path, table: SweepTable) -> None:
    """``sweep.csv`` (see the module docstring)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(table.header)
    index = [METRICS.index(c) for c in table.columns]
    for r in table.rows:
        writer.writerow([r.design, *r.values, r.variant, *(fmt(r.metrics[i]) for i in index), r.error])
    write_text_atomic(path, buf.getvalue())


def read_sweep_csv(path: str | Path) -> SweepTable:
    """Read ``sweep.csv`` back (the inverse of :func:`write_sweep_csv`)."""
    path = Path(path)
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            lines = list(csv.reader(fh))
    except FileNotFoundError:
        raise PrrrError(f"{path}: no sweep results there (run 'prrr sweep' first)") from None
    header = lines[0]
    v = header.index("variant")
    paths, columns = tuple(header[1:v]), header[v + 1 : -1]
    rows = []
    for line in lines[1:]:
        cells = dict(zip(columns, line[v + 1 : -1], strict=True))
        metrics = tuple(_cell(cells.get(m, ""), m in COUNTS) for m in METRICS)
        rows.append(SweepRow(line[0], tuple(line[1:v]), line[v], metrics, line[-1]))
    return SweepTable(paths, tuple(rows))


def _cell(text: str, count: bool) -> float | int | None:
    if text == "":
        return None
    return int(text) if count else float(text)


def write_sweep_json(path: Path, result: SweepResult) -> None:
    """``sweep.json``: settings, versions, executor and wall times, per design its status and seconds."""
    sweep = result.sweep
    designs = []
    for d in result.designs:
        entry: dict[str, Any] = {
            "id": d.design.id,
            "key": d.design.key,
            "values": dict(zip(sweep.spec.paths, d.design.values, strict=True)),
            "status": d.status,
            "seconds": d.outcome.seconds if d.outcome is not None else None,
        }
        if d.reason:
            entry["reason"] = d.reason
        errors = {r.variant: r.error for r in d.outcome.rows if r.error} if d.outcome is not None else {}
        if errors:
            entry["errors"] = errors
        designs.append(entry)
    data = {
        "sweep": sweep.name,
        "source": sweep.source,
        "mode": sweep.spec.mode,
        "on_unreachable": sweep.spec.on_unreachable,
        "parameters": {p: list(v) for p, v in sweep.spec.parameters},
        "settings": sweep.base,
        "versions": versions(),
        "executor": result.executor,
        "workers": result.workers,
        "seconds": result.seconds,
        "counts": {s: result.count(s) for s in ("done", "stored", "skipped", "lost")},
        "designs": designs,
    }
    write_json_atomic(path, data)


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename: never a half-written file."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json_atomic(path: Path, data: Any) -> None:
    """:func:`prrr.io.tables.write_summary`'s JSON layout, through a temporary file and a rename."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        write_summary(tmp, data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


class DesignStore:
    """Finished designs under ``<out>/designs/<key>.json``: their rows and wall time, exactly (floats by repr)."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def read(self, key: str) -> DesignOutcome | None:
        """The stored outcome, or None if absent or unreadable (a file cut short is recomputed)."""
        try:
            data = json.loads(self.path(key).read_text(encoding="utf-8"))
            if data.get("key") != key:
                return None
            rows = tuple(DesignRow(**row) for row in data["rows"])
            return DesignOutcome(rows, float(data["seconds"]))
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def write(self, key: str, outcome: DesignOutcome, settings: Any) -> None:
        data = {
            "key": key,
            "settings": settings,
            "seconds": outcome.seconds,
            "rows": [_stored(r) for r in outcome.rows],
        }
        write_json_atomic(self.path(key), data)


def _stored(row: DesignRow) -> dict[str, Any]:
    """A row as the store keeps it: the figures of a variant moving only where it has them (an untimed
    design's file is what it was before they existed, and is read back to the same row)."""
    return {k: v for k, v in row._asdict().items() if k not in TIMED_METRICS or v is not None}


def prepare_folder(out: Path, resume: bool) -> None:
    """Make ``out`` ready for a sweep.

    A new or empty folder is marked; a folder marked by an earlier sweep is kept for ``--resume`` and
    otherwise cleared of what a sweep writes (its store included, so that every design is recomputed).

    Raises:
        PrrrError: ``out`` is a file, or a folder with other content that a sweep did not make.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise PrrrError(f"{out} exists and is a file, not a sweep results folder; choose another --out")
    if out.is_dir() and any(out.iterdir()) and not (out / MARKER).is_file():
        raise PrrrError(
            f"{out} exists and is not a prrr sweep folder (no {MARKER} in it); choose another --out or remove it"
        )
    out.mkdir(parents=True, exist_ok=True)
    if not resume:
        for child in out.iterdir():
            if child.name == MARKER:
                continue
            if child.is_dir() and not child.is_symlink():
                shutil.rmtree(child)
            else:
                child.unlink()
    write_text_atomic(out / MARKER, json.dumps({"prrr": versions()["prrr"]}) + "\n")
