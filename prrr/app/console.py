"""What every command says on the terminal, besides its progress: notes, the default files, a resumable stop."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

from prrr.app.signals import Stop, exit_status, signal_name
from prrr.config.experiment import find_experiment
from prrr.core.validate import one_line

__all__ = ["Interrupted", "default_experiment", "note"]


class Interrupted(Exception):
    """A command stopped by a signal (Ctrl-C, SIGTERM, SIGHUP: :mod:`prrr.app.signals`), saying what it kept.

    Args:
        stop: the KeyboardInterrupt (a :class:`prrr.app.signals.Stop`) that stopped it.
        kept: what is left and how to go on, e.g. ``no results were written`` ("": nothing to say).

    Attributes:
        status: the exit status, 128 + the signal's number (130 for Ctrl-C).
    """

    def __init__(self, stop: KeyboardInterrupt, kept: str = "") -> None:
        by = f" by {signal_name(stop.signum)}" if isinstance(stop, Stop) and stop.signum != signal.SIGINT else ""
        super().__init__(one_line(f"prrr: interrupted{by}{'; ' if kept else ''}{kept}"))
        self.status = exit_status(stop)


def default_experiment(name: str = "paper.yaml") -> Path:
    """``experiments/<name>`` of the working directory, else the copy shipped with prrr."""
    return find_experiment(Path(name).stem)


def note(message: str) -> None:
    """``prrr: note: <message>`` on stderr, on one line."""
    print(one_line(f"prrr: note: {message}"), file=sys.stderr)
