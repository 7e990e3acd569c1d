"""The command line's progress on stderr: a tqdm bar on a terminal, a few plain lines anywhere else.

One implementation of :data:`prrr.progress.Progress`; only the commands (:mod:`prrr.app`) decide whether a bar is
drawn (``--quiet``: none).
"""

from __future__ import annotations

import os
import sys
import time
from types import TracebackType
from typing import IO, Self

from tqdm import tqdm

__all__ = ["TqdmProgress", "UNSIZED"]

#: The (columns, rows) a bar assumes on a terminal that reports no size.
UNSIZED = (80, 24)


def _is_terminal(stream: IO[str]) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, OSError, ValueError):  # no isatty, or a closed stream
        return False


def _sized(stream: IO[str]) -> bool:
    """The terminal reports a size. A pseudo-terminal nobody sized (``script -qc``, a container's exec)
    reports 0 × 0, from which tqdm makes a width and a height of -1 and draws nothing at all."""
    try:
        columns, lines = os.get_terminal_size(stream.fileno())
    except (AttributeError, OSError, ValueError):  # not a real file (a test's stream): tqdm sets no size
        return True
    return columns > 0 and lines > 0


class TqdmProgress:
    """A ``progress(label, done, total)`` callback: one stage per label, one stage at a time.

    ``done`` is a running count of ``total`` (0 or less: unknown). A new label finishes the stage
    before it; :meth:`close` finishes the last one (a stage that stopped early, e.g. a GA whose
    points all converged, has finished).

    On a terminal the stage is a tqdm bar (:data:`UNSIZED` wide where the terminal reports no size).
    On anything else (a pipe, a log file, CI, ``nohup``) a bar would write hundreds of carriage-return
    frames, so a stage writes two plain lines instead: ``<label>: started (<total> steps)`` and
    ``<label>: finished (<done>/<total>) in <t> s``.

    As a context manager it closes the last stage at the end of the block, as interrupted (``<label>:
    interrupted (<done>/<total>) after <t> s``, a bar left where it stopped) when a KeyboardInterrupt
    ends it (a signal, :mod:`prrr.app.signals`), as stopped when another exception does.

    Args:
        enabled: False draws and writes nothing.
        stream: where to write; None is ``sys.stderr`` as it is when a stage starts.
    """

    def __init__(self, enabled: bool = True, stream: IO[str] | None = None) -> None:
        self.enabled = enabled
        self._stream = stream
        self._label: str | None = None
        self._bar: tqdm | None = None
        self._out: IO[str] | None = None
        self._start = 0.0
        self._done = 0
        self._total = 0

    def __call__(self, label: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        if label != self._label:
            self.close()
            self._begin(label, total)
        self._done, self._total = done, total
        if self._bar is not None:
            self._bar.update(done - self._bar.n)

    def _begin(self, label: str, total: int) -> None:
        out = self._stream if self._stream is not None else sys.stderr
        self._label, self._out, self._start = label, out, time.perf_counter()
        if _is_terminal(out):
            sized = _sized(out)
            self._bar = tqdm(
                total=total if total > 0 else None,
                desc=f"{label:>18}",
                unit="it",
                file=out,
                leave=True,
                dynamic_ncols=sized,
                ncols=None if sized else UNSIZED[0],
                nrows=None if sized else UNSIZED[1],
            )
        else:
            count = f" ({total} step{'' if total == 1 else 's'})" if total > 0 else ""
            print(f"{label}: started{count}", file=out, flush=True)

    def write(self, message: str) -> None:
        """Print one line on the stream (stderr by default) without breaking an open bar.

        On a terminal the bar is cleared, the line written and the bar drawn again below it; off a
        terminal the line is written between the stage's plain lines. Written also when disabled
        (the messages are notes, not progress).
        """
        out = self._out or (self._stream if self._stream is not None else sys.stderr)
        if self._bar is not None:
            tqdm.write(message, file=out)
        else:
            print(message, file=out, flush=True)

    def close(self, ended: str = "finished") -> None:
        """End the current stage, if any: ``finished`` (an early stop, a GA whose points all converged,
        is a finish: the bar is completed), or ``interrupted`` or ``stopped`` where it is (the bar as far
        as it got)."""
        if self._label is None:
            return
        if self._bar is not None:
            if ended == "finished" and self._bar.total:
                self._bar.update(self._bar.total - self._bar.n)
            elif ended != "finished":
                self._bar.set_postfix_str(ended, refresh=True)
            self._bar.close()
        elif self._out is not None:
            seconds = time.perf_counter() - self._start
            count = f" ({self._done}/{self._total})" if self._total > 0 else ""
            when = "in" if ended == "finished" else "after"
            print(f"{self._label}: {ended}{count} {when} {seconds:.2f} s", file=self._out, flush=True)
        self._label, self._bar, self._out = None, None, None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        if kind is None:
            self.close()
        else:
            self.close("interrupted" if issubclass(kind, KeyboardInterrupt) else "stopped")
