"""Where independent tasks run: in this process, on a local process pool, or on a Dask cluster.

One small interface, :class:`Executor`: ``completed(fn, tasks)`` runs ``fn(*task)`` for every task and
yields ``(index, result, error)`` in the order the tasks finish. ``error`` is a one-line description when
the *executor* lost the task (a worker process killed, a cluster gone) and ``result`` is then None; an
exception raised by ``fn`` itself is re-raised (tasks are expected to catch their own failures and return
them as results). ``map(fn, tasks)`` is the same run with the results in the tasks' order (as
:func:`itertools.starmap`), each yielded once it and every task before it are done, for a caller that
combines results in a fixed order (a workspace map's chunks); a lost task raises there.

:class:`LocalPool` hands each idle worker process of its own the next task, in the tasks' order;
:class:`DaskExecutor` submits them all to a ``dask.distributed.Client``, which reruns, balances and queues
as it does. The results never depend on the executor or the number of workers, only on the tasks.

Every process an executor starts is stopped by its handle, within seconds, however the work ends: used as
a context manager, an executor is closed after its block, or stopped (:meth:`Executor.stop`, the work
abandoned) when an exception, a signal's among them (:mod:`prrr.app.signals`), ends it.
"""

from __future__ import annotations

import ctypes
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from multiprocessing import forkserver, resource_tracker
from multiprocessing.connection import Connection, wait
from types import TracebackType
from typing import Any, NoReturn, Protocol, Self, TypeVar

from prrr.core.validate import one_line
from prrr.errors import PrrrError
from prrr.progress import Progress

__all__ = [
    "Executor",
    "Serial",
    "LocalPool",
    "DaskExecutor",
    "make_executor",
    "local_cluster",
    "default_workers",
    "prestart",
    "Completed",
    "gather",
]

Completed = tuple[int, Any, str | None]
"""(task index, result or None, executor error or None)."""

T = TypeVar("T")


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class Executor(Protocol):
    """Runs independent tasks; see the module docstring. ``close()`` ends its processes once the work is
    done, ``stop()`` at once, the work abandoned."""

    description: str
    workers: int

    def completed(self, fn: Callable[..., Any], tasks: Sequence[tuple]) -> Iterator[Completed]: ...

    def map(self, fn: Callable[..., T], tasks: Sequence[tuple]) -> Iterator[T]: ...

    def close(self) -> None: ...

    def stop(self) -> None: ...

    def __enter__(self) -> Executor: ...

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None: ...


class _Context:
    """What every executor shares: :meth:`map` on top of its ``completed``, and closing as a context."""

    def completed(self, fn: Callable[..., Any], tasks: Sequence[tuple]) -> Iterator[Completed]:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def stop(self) -> None:
        """Close at once, the work abandoned (an error, an interrupt): by default as :meth:`close`."""
        self.close()

    def map(self, fn: Callable[..., T], tasks: Sequence[tuple]) -> Iterator[T]:
        """``fn(*task)`` for every task, yielded in the tasks' order: each result as soon as its task and
        every task before it are done (the later ones held until then).

        Raises:
            RuntimeError: the executor lost a task (a worker killed, a pool broken, a cluster gone): the
                run is incomplete, which is neither the user's mistake nor the task's.
        """
        held: dict[int, T] = {}
        ready = 0  # the next task to yield
        for i, result, error in self.completed(fn, tasks):
            if error is not None:
                raise RuntimeError(f"task {i} of {len(tasks)}: {error}")
            held[i] = result
            while ready in held:
                yield held.pop(ready)
                ready += 1

    def __enter__(self) -> Self:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        if kind is None:
            self.close()
        else:
            self.stop()


class Serial(_Context):
    """Every task in this process, one after the other, in order (``--workers 1``)."""

    description = "this process"
    workers = 1

    def completed(self, fn: Callable[..., Any], tasks: Sequence[tuple]) -> Iterator[Completed]:
        for i, task in enumerate(tasks):
            yield i, fn(*task), None

    def close(self) -> None:
        pass


def _lost(exc: BaseException | str) -> str:
    text = exc if isinstance(exc, str) else f"{type(exc).__name__}: {exc}"
    return one_line(f"lost by the executor: {text}")


#: Seconds :meth:`LocalPool.close` gives its workers to end on SIGTERM before it kills them.
GRACE = 1.0


@contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT held back in this thread for the block (delivered after it): a process started meanwhile
    inherits the mask, so a Ctrl-C to the process group never reaches it (it is the parent's to handle:
    it stops the workers), not even while it imports, before it could ignore the signal itself."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _start_helpers(preload: Sequence[str]) -> None:
    """Start multiprocessing's resource tracker, then the fork server (importing ``preload``) with SIGINT
    held back, unless they run already. The tracker first: starting it unblocks SIGINT in the caller."""
    resource_tracker.ensure_running()
    forkserver.set_forkserver_preload(list(preload))
    with _sigint_blocked():
        forkserver.ensure_running()


def prestart(workers: int | None, preload: Sequence[str]) -> None:
    """Start the fork server of a local pool of ``workers`` (None: all cores) now, importing ``preload`` (the
    modules :func:`make_executor` will be given), unless that pool would be :class:`Serial`: the server
    imports them (seconds) while the caller does its own imports, instead of after them. A caller that then
    fails ends it with :func:`stop_fork_server`."""
    if (workers or default_workers()) > 1:
        _start_helpers(preload)


def stop_fork_server() -> None:
    """End the fork server this process started, if any, at once (killed, not asked: it may still be
    importing its preload modules, for seconds), and the processes it started. Called when a command is
    interrupted or fails; otherwise the server ends by itself with this process.

    Its own children go first: an import may be waiting on one (the ``glfw`` package, which MuJoCo imports,
    asks a Python subprocess for the library's version), and one left behind would write into the pipe of
    its killed parent and print a ``BrokenPipeError`` traceback on the terminal. The server is stopped
    (SIGSTOP) while they are found, so that it starts no other.
    """
    server = getattr(forkserver, "_forkserver", None)
    pid = getattr(server, "_forkserver_pid", None)
    if server is None or pid is None:
        return
    with suppress(OSError):
        os.kill(pid, signal.SIGSTOP)
        for child in _descendants(pid):
            with suppress(OSError):
                os.kill(child, signal.SIGKILL)
        os.kill(pid, signal.SIGKILL)
    with suppress(OSError):
        server._stop()  # closes the "alive" pipe, reaps the process (no public way before Python 3.14)


def _descendants(pid: int) -> list[int]:
    """The processes below ``pid`` (Linux: from each process's parent in ``/proc/<pid>/stat``; elsewhere none)."""
    children: dict[int, list[int]] = {}
    with suppress(OSError):
        for entry in os.scandir("/proc"):
            if not entry.name.isdigit():
                continue
            try:
                with open(os.path.join(entry.path, "stat"), encoding="ascii", errors="replace") as stat:
                    parent = int(stat.read().rsplit(")", 1)[1].split()[1])  # the name in (...) may hold spaces
            except (OSError, ValueError, IndexError):
                continue  # ended meanwhile
            children.setdefault(parent, []).append(int(entry.name))
    found, todo = [], [pid]
    while todo:
        below = children.get(todo.pop(), [])
        found += below
        todo += below
    return found


def _die_with_parent() -> None:
    """Linux: SIGKILL this process when its parent (the fork server, which ends with prrr) ends, so that
    no worker outlives a prrr killed by SIGKILL, which no handler sees."""
    if not sys.platform.startswith("linux"):  # pragma: no cover
        return
    with suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL, 0, 0, 0)  # 1: PR_SET_PDEATHSIG


class _Failure:
    """An exception raised by a task, as a worker sends it back: the exception, and its traceback as text
    (shown under ``--debug``)."""

    def __init__(self, exc: BaseException) -> None:
        self.exc, self.trace = exc, "".join(traceback.format_exception(exc))

    def raise_it(self) -> NoReturn:
        raise self.exc from RemoteTraceback(self.trace)


class RemoteTraceback(Exception):
    """Where a task raised, in its worker (the cause of the exception re-raised here)."""

    def __str__(self) -> str:
        return f"\n{self.args[0]}"


def _serve(conn: Connection) -> None:
    """A worker's life: run each ``(fn, args)`` that comes over ``conn``, send back ``(True, result)`` or
    ``(False, _Failure)``; end when the pipe closes. SIGINT is ignored (the parent stops the pool), SIGTERM
    ends it at once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent()
    while True:
        try:
            fn, args = conn.recv()
        except (EOFError, OSError):
            return
        try:
            reply: tuple[bool, Any] = (True, fn(*args))
        except Exception as exc:  # noqa: BLE001 - the task's own error: the parent re-raises it
            reply = (False, _Failure(exc))
        try:
            conn.send(reply)
        except (EOFError, OSError):
            return
        except Exception as exc:  # noqa: BLE001 - a result or an error that does not pickle
            conn.send((False, _Failure(RuntimeError(one_line(f"{fn.__name__}: cannot send back: {exc}")))))


class _Worker:
    """One process of a :class:`LocalPool`, and the pool's end of the pipe to it."""

    def __init__(self, ctx: Any) -> None:
        here, there = ctx.Pipe()
        self.process = ctx.Process(target=_serve, args=(there,), daemon=True)
        self.conn = here
        self.process.start()
        there.close()

    def stop(self) -> None:
        """SIGTERM, without waiting (see :func:`_stop_all`)."""
        self.conn.close()
        if self.process.is_alive():
            self.process.terminate()


def _stop_all(workers: Sequence[_Worker]) -> None:
    """End every worker: SIGTERM at once, SIGKILL to any still there after :data:`GRACE` seconds."""
    for worker in workers:
        worker.stop()
    deadline = time.monotonic() + GRACE
    for worker in workers:
        worker.process.join(max(0.0, deadline - time.monotonic()))
        if worker.process.is_alive():
            worker.process.kill()
            worker.process.join(GRACE)


class LocalPool(_Context):
    """``workers`` processes of this pool's own, forked by a fork server, each fed one task at a time over
    its own pipe.

    The fork server imports ``preload`` once and forks each worker from it: workers start fast, and never
    inherit the parent's threads or open files. Each process is started with SIGINT blocked (a Ctrl-C to
    the terminal's process group is the parent's to handle) and is this pool's by its handle:
    :meth:`close`, and a run of :meth:`completed` that ends early (an error, an interrupt, a caller that
    stops reading), end its workers by SIGTERM, then SIGKILL after :data:`GRACE` seconds; nothing waits on a
    worker that may never answer. On Linux a worker also dies with the fork server, which dies with
    this process, however it ends. A worker that dies loses its own task (reported lost; ``--resume``
    runs it again) and another takes its place for the tasks left.
    """

    def __init__(self, workers: int, preload: Sequence[str] = ()) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = workers
        self.description = f"local process pool ({workers} workers)"
        self._preload = list(preload)
        self._ctx = multiprocessing.get_context("forkserver")
        self._idle: list[_Worker] = []

    def _worker(self) -> _Worker:
        """An idle worker, started if none is."""
        if self._idle:
            return self._idle.pop()
        _start_helpers(self._preload)
        return _Worker(self._ctx)

    def completed(self, fn: Callable[..., Any], tasks: Sequence[tuple]) -> Iterator[Completed]:
        todo = list(enumerate(tasks))[::-1]  # popped from the end: in the tasks' order
        busy: dict[Any, tuple[_Worker, int]] = {}  # by the worker's pipe
        try:
            while todo or busy:
                while todo and len(busy) < self.workers:
                    worker = self._worker()
                    i, task = todo.pop()
                    busy[worker.conn] = (worker, i)
                    try:
                        worker.conn.send((fn, task))
                    except (EOFError, OSError) as exc:  # the worker died before it got the task
                        del busy[worker.conn]
                        _stop_all([worker])
                        yield i, None, _lost(exc)
                sentinels = {w.process.sentinel: conn for conn, (w, _) in busy.items()}
                for ready in wait([*busy, *sentinels]):
                    conn = sentinels.get(ready, ready)
                    if conn not in busy:
                        continue  # its reply and its end, both ready: handled once
                    yield self._reply(*busy.pop(conn))
        finally:
            _stop_all([w for w, _ in busy.values()])  # tasks no one will read: stop them where they are

    def _reply(self, worker: _Worker, i: int) -> Completed:
        """Task ``i``'s result from ``worker`` (idle again), or the loss of its task when it died."""
        try:
            ok, value = worker.conn.recv()
        except (EOFError, OSError):
            worker.process.join(GRACE)
            _stop_all([worker])
            return i, None, _lost(f"worker process {worker.process.pid} ended (exit code {worker.process.exitcode})")
        self._idle.append(worker)
        if not ok:
            value.raise_it()
        return i, value, None

    def close(self) -> None:
        """End every worker (see the class docstring)."""
        idle, self._idle = self._idle, []
        _stop_all(idle)


class DaskExecutor(_Context):
    """Tasks on a Dask cluster through a ``dask.distributed.Client``.

    Args:
        client: a connected client; closed by :meth:`close` only when ``own`` is true.
        own: this executor made the client (and ``cluster``) and closes them.
        cluster: a ``LocalCluster`` to close with the client.

    Dask reruns the tasks of a worker that dies (up to the scheduler's ``allowed-failures``); a task it
    gives up on is reported lost.
    """

    def __init__(self, client: Any, own: bool = False, cluster: Any = None) -> None:
        self.client, self._own, self._cluster = client, own, cluster
        self.workers = max(1, sum(client.nthreads().values()))
        self.description = f"dask {client.scheduler.address} ({self.workers} worker threads)"

    @classmethod
    def connect(cls, address: str, workers: int | None = None) -> DaskExecutor:
        """``local``: a new ``LocalCluster`` of ``workers`` single-threaded processes on loopback; otherwise
        the scheduler at ``address`` (``tcp://host:8786``)."""
        try:
            from distributed import Client
        except ImportError:
            raise PrrrError("--dask needs the cluster extra: pip install 'prrr[cluster]' (dask[distributed])") from None
        logging.getLogger("tornado.application").addFilter(_sync_cancel_bug)
        if address == "local":
            resource_tracker.ensure_running()  # now: starting it later would unblock SIGINT
            with _sigint_blocked():  # the cluster's processes are started by its thread, which inherits this
                cluster = local_cluster(workers or default_workers())
                return cls(Client(cluster), own=True, cluster=cluster)
        try:
            client = Client(address, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise PrrrError(f"--dask {address}: cannot reach a Dask scheduler there: {exc}") from None
        return cls(client, own=True)

    def completed(self, fn: Callable[..., Any], tasks: Sequence[tuple]) -> Iterator[Completed]:
        from distributed import as_completed

        futures = [self.client.submit(fn, *task, pure=False) for task in tasks]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            # The results come with the futures, fetched by the client's thread: this thread only waits
            # for them (no call into the client that an interrupt could cut in the middle).
            for future, result in as_completed(futures, with_results=True, raise_errors=False):
                i = index[future.key]
                if future.status == "error":
                    _, exc, trace = result
                    if type(exc).__name__ != "KilledWorker":
                        raise exc.with_traceback(trace)
                    yield i, None, _lost(exc)
                else:
                    yield i, result, None
        finally:
            self.client.cancel(futures)

    def close(self) -> None:
        if self._own:
            self.client.close()
            if self._cluster is not None:
                self._cluster.close()

    def stop(self) -> None:
        """Close, the work abandoned. A cluster of this executor's own is not asked to finish its tasks (its
        workers would take seconds to answer, logging as they go): its nannies are told not to restart
        their workers, each worker process is killed by its pid, and the cluster closed, quietly."""
        if self._own and self._cluster is not None:
            for name in ("distributed", "tornado", "asyncio"):  # their shutdown chatter, and nothing else now
                logging.getLogger(name).setLevel(logging.CRITICAL + 1)
            for nanny in list(self._cluster.workers.values()):
                process = getattr(getattr(nanny, "process", None), "process", None)
                pid = getattr(process, "pid", None)
                with suppress(AttributeError):
                    nanny.close_gracefully()  # its worker gone, a nanny closes instead of restarting it
                if pid is not None:
                    with suppress(OSError):
                        os.kill(pid, signal.SIGKILL)
        self.close()


def _sync_cancel_bug(record: logging.LogRecord) -> bool:
    """A logging filter: False for the tracebacks tornado logs of an interrupted run, which the command
    handles and says in one line: distributed's ``sync()`` interrupted before it has its future (on a
    KeyboardInterrupt it schedules a callback that reads that variable, unset: NameError), and the
    background tracker of ``as_completed`` whose connection a Ctrl-C to the process group closed (the
    futures it tracked are this process's, which sees the same loss through their results)."""
    exc = record.exc_info[1] if record.exc_info else None
    if isinstance(exc, NameError) and "'future'" in str(exc):
        return False
    return not (type(exc).__name__ == "CommClosedError" and "_track_future" in record.getMessage())


def local_cluster(workers: int) -> Any:
    """A ``distributed.LocalCluster`` of ``workers`` single-threaded processes, all on loopback: the
    scheduler, the workers and the scheduler's HTTP server (on a free port, no dashboard: the default
    port 8787 may be taken, and nothing here should listen beyond this machine)."""
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
    )


def make_executor(workers: int | None = None, dask: str | None = None, preload: Sequence[str] = ()) -> Executor:
    """The executor the command line asks for.

    Args:
        workers: local processes (None: all cores); with ``dask="local"`` the LocalCluster's workers.
        dask: None for the local pool, ``local`` for a LocalCluster, else a scheduler address.
        preload: modules the local pool's fork server imports once (the task's module).
    """
    if dask is not None:
        return DaskExecutor.connect(dask, workers)
    n = workers or default_workers()
    return Serial() if n == 1 else LocalPool(n, preload)


_R = TypeVar("_R")


def gather(
    executor: Executor, fn: Callable[..., _R], tasks: Sequence[tuple], label: str, progress: Progress | None = None
) -> list[_R]:
    """``fn(*task)`` for every task on ``executor``, the results in task order.

    Args:
        label: the progress stage, and what a lost task's error names.
        progress: ``progress(label, done, total)`` from 0 before any task, then as tasks finish; or None.

    Raises:
        RuntimeError: the executor lost a task (a worker killed, a pool broken).
    """
    out: dict[int, _R] = {}
    if progress is not None:
        progress(label, 0, len(tasks))  # the stage starts now, not when its first task is back
    for done, (i, result, error) in enumerate(executor.completed(fn, tasks), 1):
        if error is not None:
            raise RuntimeError(f"{label}: {error}")
        out[i] = result
        if progress is not None:
            progress(label, done, len(tasks))
    return [out[i] for i in range(len(tasks))]
