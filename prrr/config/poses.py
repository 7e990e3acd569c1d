"""Pose files: the ``trajectory: {file: poses.csv}`` form of an experiment file.

A CSV file whose header row names the columns ``x``, ``y`` [m] and ``phi_deg`` [deg] (others are ignored),
one waypoint per row, blank lines skipped, at a path relative to the experiment file (for a document that is
not read from a file, relative to the folder its caller names, else to the working directory).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

from prrr.core.validate import Context, string

__all__ = ["POSE_COLUMNS", "read_pose_file"]

#: The columns a pose file must have (a header row names them; other columns are ignored).
POSE_COLUMNS = ("x", "y", "phi_deg")


def _base(source: str, base_dir: str | Path | None) -> Path:
    """The folder a relative pose file is read from (see :func:`read_pose_file`)."""
    if base_dir is not None:
        return Path(base_dir)
    return Path(source).parent if Path(source).is_file() else Path.cwd()


def read_pose_file(
    ctx: Context, value: Any, source: str, base_dir: str | Path | None = None
) -> tuple[list[tuple[float, float, float]], list[int], str]:
    """Poses from a CSV file whose header row names x, y, phi_deg.

    Args:
        value: the file's path; a relative one is taken from ``base_dir`` when given, else from the folder
            of the experiment file ``source``, else (``source`` is no file) from the working directory.

    Returns:
        (the poses as (x, y, φ [rad]), the CSV line of each, the file name as given).
    """
    name = string(ctx, value)
    path = _base(source, base_dir) / name
    try:
        # A byte-order mark (Excel's "CSV UTF-8") is dropped; decoding as plain UTF-8 keeps the byte offsets.
        text = path.read_text(encoding="utf-8").removeprefix("\ufeff")
    except FileNotFoundError:
        raise ctx.error(f"no such pose file {name} (looked for {path})") from None
    except UnicodeDecodeError as exc:
        raise ctx.error(f"{name} is not a UTF-8 text file (byte {exc.start})") from None
    except OSError as exc:
        raise ctx.error(f"cannot read the pose file {name}: {exc.strerror or exc}") from None
    reader = csv.reader(io.StringIO(text, newline=""))
    points: list[tuple[float, float, float]] = []
    lines: list[int] = []
    try:
        header = next(reader, None)
        if header is None:
            raise ctx.error(f"{name} is empty; expected a header row {', '.join(POSE_COLUMNS)} and at least 2 poses")
        header = [h.strip() for h in header]
        for col in POSE_COLUMNS:
            if col not in header:
                raise ctx.error(
                    f"{name} line 1: no column {col!r}; expected a header row naming {', '.join(POSE_COLUMNS)}, "
                    f"got {', '.join(map(repr, header))}"
                )
        index = [header.index(col) for col in POSE_COLUMNS]
        for row in reader:
            if not any(cell.strip() for cell in row):
                continue  # a blank line
            values = []
            for col, j in zip(POSE_COLUMNS, index, strict=True):
                cell = row[j].strip() if j < len(row) else ""
                try:
                    v = float(cell)
                except ValueError:
                    v = math.nan
                if not math.isfinite(v):
                    raise ctx.error(
                        f"{name} line {reader.line_num}: column {col}: expected a finite number, got {cell!r}"
                    )
                values.append(v)
            points.append((values[0], values[1], math.radians(values[2])))
            lines.append(reader.line_num)
    except csv.Error as exc:
        raise ctx.error(f"{name} line {reader.line_num}: not CSV: {exc}") from None
    if len(points) < 2:
        raise ctx.error(f"{name}: expected at least 2 poses below the header, got {len(points)}")
    return points, lines, name
