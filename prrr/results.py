"""Reading a results folder back: ``summary.json`` and ``trajectory.csv`` as per-variant column arrays."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import NamedTuple

import numpy as np

from prrr.errors import PrrrError

__all__ = ["Results", "load_results"]


class Results(NamedTuple):
    """A results folder.

    Attributes:
        folder: where it was read from.
        summary: the parsed ``summary.json``.
        columns: per variant name, a dict of column name to array (float; NaN for empty cells, except
            the text columns ``variant`` and ``singularity``).
    """

    folder: Path
    summary: dict
    columns: dict[str, dict[str, np.ndarray]]

    def variant(self, name: str) -> dict[str, np.ndarray]:
        """Columns of one variant, with a helpful error for an unknown name."""
        if name not in self.columns:
            raise PrrrError(f"{self.folder}: no variant {name!r}; variants: {', '.join(self.columns)}")
        return self.columns[name]


TEXT = {"variant", "singularity"}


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
