"""How a command stops on a signal: SIGINT, SIGTERM and SIGHUP all become one exception, :class:`Stop`.

Python turns only SIGINT into an exception (KeyboardInterrupt). SIGTERM, which ``kill``, ``timeout``, job
schedulers and container runtimes send, and SIGHUP, which a closed terminal sends, end the process at
once by default: no ``finally`` runs, so worker processes are left computing and temporary folders left
behind. Inside :func:`stopping` each of the three raises :class:`Stop` in the main thread instead, a
KeyboardInterrupt, so that the one path of a Ctrl-C (the executor stopping its workers, the atomic
writes removing their temporary files, the command saying what was kept) serves them all; the exit
status is 128 + the signal's number (130, 143, 129), as a shell reports a process the signal ended.

Only the first signal raises: the clean-up it starts (bounded: :meth:`prrr.study.executor.LocalPool.close`
waits a second or two at most) runs to its end, whatever signals follow. A SIGHUP that the command was
started to ignore (``nohup``) stays ignored; a SIGINT is handled even where the command was started
ignoring it (a background job of a shell script), so that ``kill -INT`` stops it as it stops any
command.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ["Stop", "SIGNALS", "stopping", "exit_status", "signal_name"]

#: The signals that stop a command.
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Stop(KeyboardInterrupt):
    """A signal asked the command to stop (a KeyboardInterrupt: every ``except KeyboardInterrupt`` handles it).

    Attributes:
        signum: the signal's number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal_name(signum))
        self.signum = signum


def signal_name(signum: int) -> str:
    """``SIGTERM`` for 15, and so on."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def exit_status(exc: BaseException) -> int:
    """128 + the signal's number for a :class:`Stop`, 130 (SIGINT's) for any other KeyboardInterrupt."""
    return 128 + (exc.signum if isinstance(exc, Stop) else signal.SIGINT)


@contextmanager
def stopping() -> Iterator[None]:
    """Within the block, the first of :data:`SIGNALS` raises :class:`Stop` in the main thread; the later
    ones are ignored. The handlers the block found are restored after it.

    Outside the main thread (where Python allows no handler) the block changes nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []

    def handle(signum: int, frame: FrameType | None) -> None:
        if received:
            return  # the clean-up of the first one is under way: let it finish
        received.append(signum)
        raise Stop(signum)

    old = {s: signal.getsignal(s) for s in SIGNALS}
    for s in SIGNALS:
        if s == signal.SIGHUP and old[s] == signal.SIG_IGN:
            continue  # nohup: the user asked to outlive the terminal
        signal.signal(s, handle)
    try:
        yield
    finally:
        for s, previous in old.items():
            signal.signal(s, previous if previous is not None else signal.SIG_DFL)
