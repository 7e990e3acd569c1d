"""Pose files: the ``trajectory: {file: poses.csv}`` form of an experiment file.

A CSV file whose header row names the columns ``x``, ``y`` [m] and ``phi_deg`` [deg] and, optionally, ``t``
[s] (the time each row is passed, strictly increasing: :class:`prrr.core.timing.Timing` ``times``; others
are ignored), one waypoint per row, blank lines skipped, at a path relative to the experiment file (for a
document that is not read from a file, relative to the folder its caller names, else to the working
directory).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

from prrr.core.timing import MIN_ROWS
from prrr.core.validate import Context, string

__all__ = ["POSE_COLUMNS", "TIME_COLUMN", "read_pose_file"]

#: The columns a pose file must have (a header row names them; other columns are ignored).
POSE_COLUMNS = ("x", "y", "phi_deg")
#: The optional column of the rows' times [s].
TIME_COLUMN = "t"


def _base(source: str, base_dir: str | Path | None) -> Path:
    """The folder a relative pose file is read from (see :func:`read_pose_file`)."""
    if base_dir is not None:
        return Path(base_dir)
    return Path(source).parent if Path(source).is_file() else Path.cwd()


def read_pose_file(
    ctx: Context, value: Any, source: str, base_dir: str | Path | None = None
) -> tuple[list[tuple[float, float, float]], list[int], str, list[float] | None]:
    """Poses from a CSV file whose header row names x, y, phi_deg (and optionally t).

    Args:
        value: the file's path; a relative one is taken from ``base_dir`` when given, else from the folder
            of the experiment file ``source``, else (``source`` is no file) from the working directory.

    Returns:
        (the poses as (x, y, φ [rad]), the CSV line of each, the file name as given, the rows' times [s]
        where the file has a ``t`` column, else None). The times increase strictly, at least
        :data:`prrr.core.timing.MIN_ROWS` of them.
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
    times: list[float] = []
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
        columns = POSE_COLUMNS + ((TIME_COLUMN,) if TIME_COLUMN in header else ())
        index = [header.index(col) for col in columns]
        for row in reader:
            if not any(cell.strip() for cell in row):
                continue  # a blank line
            values = []
            for col, j in zip(columns, index, strict=True):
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
            if len(values) > 3 and times and not values[3] > times[-1]:
                raise ctx.error(
                    f"{name} line {reader.line_num}: column {TIME_COLUMN}: expected a time after the previous "
                    f"row's ({times[-1]:.6g} s): times must increase, got {values[3]:.6g} s"
                )
            points.append((values[0], values[1], math.radians(values[2])))
            times.extend(values[3:])
            lines.append(reader.line_num)
    except csv.Error as exc:
        raise ctx.error(f"{name} line {reader.line_num}: not CSV: {exc}") from None
    if len(points) < 2:
        raise ctx.error(f"{name}: expected at least 2 poses below the header, got {len(points)}")
    if TIME_COLUMN not in header:
        return points, lines, name, None
    if len(points) < MIN_ROWS:
        raise ctx.error(
            f"{name}: column {TIME_COLUMN}: expected at least {MIN_ROWS} timed rows (the rates need a C² "
            f"interpolant), got {len(points)}"
        )
    return points, lines, name, times
