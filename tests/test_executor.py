"""The executors' ordered ``map``: ``fn(*task)`` for every task, yielded in the tasks' order whatever order
they finish in, the same on every executor; a task the executor loses stops it."""

from __future__ import annotations

import multiprocessing
import os
import re
import time

import pytest

from prrr.study.executor import GRACE, LocalPool, RemoteTraceback, Serial

TASKS = [(n, 7) for n in (12, 3, 40, 9, 0, 25)]


def test_map_on_a_pool_is_the_serial_map_in_the_tasks_order():
    expected = [(n // 7, n % 7) for n, _ in TASKS]  # divmod, by hand
    assert list(Serial().map(divmod, TASKS)) == expected
    with LocalPool(2) as pool:
        assert list(pool.map(divmod, TASKS)) == expected
        pids = list(pool.map(os.getpid, [()] * 4))
    assert os.getpid() not in pids  # the tasks ran in the workers


class Reversed(Serial):
    """Runs every task, then reports them last first (an executor whose tasks finish in reverse order)."""

    def __init__(self, lose: int | None = None) -> None:
        self.lose, self.ran = lose, 0

    def completed(self, fn, tasks):
        done = []
        for i, task in enumerate(tasks):
            self.ran += 1
            done.append((i, None, "lost by the executor: a test") if i == self.lose else (i, fn(*task), None))
        yield from reversed(done)


def test_map_holds_the_results_that_finish_early_until_those_before_them():
    assert list(Reversed().map(divmod, TASKS)) == list(Serial().map(divmod, TASKS))
    with pytest.raises(RuntimeError, match=r"task 2 of 6: lost by the executor: a test"):
        list(Reversed(lose=2).map(divmod, TASKS))


def test_map_yields_each_result_as_soon_as_the_tasks_before_it_are_done():
    runs = Reversed()
    serial, calls = Serial(), []

    def counted(n: int, d: int) -> tuple[int, int]:
        calls.append(n)
        return divmod(n, d)

    results = serial.map(counted, TASKS)
    assert next(results) == (1, 5) and calls == [12]  # the first task's result, before the second ran
    assert list(results) == [divmod(n, d) for n, d in TASKS[1:]] and len(calls) == len(TASKS)
    finished_last_first = runs.map(divmod, TASKS)
    assert next(finished_last_first) == (1, 5) and runs.ran == len(TASKS)  # held until every task is done


# --- the local pool's processes: each its own, stopped by its handle -------------------------------------


def _ours(pool_children_before: set[int]) -> set[int]:
    """The multiprocessing children of this process alive now, but those alive before."""
    return {p.pid for p in multiprocessing.active_children()} - pool_children_before


def test_a_worker_that_dies_loses_its_own_task_only_and_another_takes_its_place():
    tasks = [("6 * 7",), ("__import__('os')._exit(3)",), ("2 + 2",), ("10 // 3",)]
    with LocalPool(2) as pool:
        got = {i: (result, error) for i, result, error in pool.completed(eval, tasks)}
        assert {i: r for i, (r, e) in got.items() if e is None} == {0: 42, 2: 4, 3: 3}
        assert got[1][0] is None and re.fullmatch(
            r"lost by the executor: worker process \d+ ended \(exit code 3\)", got[1][1]
        )
        assert list(pool.map(eval, [("1 + 1",)] * 3)) == [2, 2, 2]  # the pool goes on


def test_a_task_that_raises_raises_here_with_its_worker_traceback():
    with LocalPool(2) as pool, pytest.raises(ZeroDivisionError) as info:
        list(pool.map(eval, [("1",), ("1 / 0",)]))
    assert isinstance(info.value.__cause__, RemoteTraceback)
    assert "ZeroDivisionError" in str(info.value.__cause__) and "Traceback" in str(info.value.__cause__)


def test_tasks_no_one_reads_are_stopped_where_they_are_and_close_ends_every_worker():
    before = {p.pid for p in multiprocessing.active_children()}
    pool = LocalPool(2)
    try:
        run = pool.completed(eval, [("1",), ("__import__('time').sleep(600)",)])
        assert next(run) == (0, 1, None)
        assert len(_ours(before)) == 2  # one idle, one sleeping
        t0 = time.monotonic()
        run.close()  # the caller stops reading: the sleeping worker is ended, the idle one kept
        assert len(_ours(before)) == 1 and time.monotonic() - t0 < 5 * GRACE
    finally:
        pool.close()
    assert _ours(before) == set()


def test_the_interrupt_filter_drops_only_the_tracebacks_of_an_interrupted_run():
    """tornado's log of an interrupted Dask run: the sync() NameError and the as_completed tracker's closed
    connection are dropped (the command says it was interrupted, in one line); any other error is kept."""
    import logging

    from prrr.study.executor import _sync_cancel_bug

    class CommClosedError(OSError):  # distributed's, by name: the filter must not import distributed
        pass

    def record(exc: BaseException, msg: str) -> logging.LogRecord:
        return logging.LogRecord("tornado.application", logging.ERROR, __file__, 1, msg, None, (type(exc), exc, None))

    tracker = "Exception in callback <Task finished coro=<as_completed._track_future() done>>"
    assert not _sync_cancel_bug(record(CommClosedError("Stream is closed"), tracker))
    assert not _sync_cancel_bug(record(NameError("cannot access free variable 'future'"), "Exception in callback"))
    assert _sync_cancel_bug(record(CommClosedError("Stream is closed"), "Exception in callback gather"))
    assert _sync_cancel_bug(record(ValueError("a real failure"), tracker))


_SLOW_IMPORT = """
import os, subprocess, sys
# As the glfw package does when MuJoCo imports it: a Python subprocess asked something through a pipe.
child = subprocess.Popen(
    [sys.executable, "-c", "import sys, time; sys.stdin.read(); time.sleep(1.0); print('x' * 65536)"],
    stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
)
with open(os.environ["PRRR_TEST_CHILD"], "w") as f:
    f.write(str(child.pid))
child.communicate("which version?")
"""

_STOPPED_WHILE_IMPORTING = """
import os, sys, time
from prrr.study.executor import prestart, stop_fork_server
prestart(2, ["slow_import"])  # found in the working directory, the fork server's sys.path[0]
deadline = time.monotonic() + 30.0
while not os.path.exists(os.environ["PRRR_TEST_CHILD"]):
    if time.monotonic() > deadline:
        sys.exit("the fork server never imported slow_import")
    time.sleep(0.01)
time.sleep(0.2)  # the child waits for its answer to be read
stop_fork_server()
time.sleep(2.0)  # a child left behind would have written into its killed parent's pipe by now
"""


def test_a_fork_server_stopped_while_it_imports_takes_the_processes_it_started_with_it(tmp_path):
    """A command that fails while the fork server still imports (its preload waiting on a subprocess, as
    ``glfw`` makes it) ends with its one line: no orphan left to print a BrokenPipeError traceback."""
    import subprocess
    import sys

    (tmp_path / "slow_import.py").write_text(_SLOW_IMPORT)
    marker = tmp_path / "child.pid"
    env = {**os.environ, "PRRR_TEST_CHILD": str(marker)}
    done = subprocess.run(
        [sys.executable, "-c", _STOPPED_WHILE_IMPORTING],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and "BrokenPipe" not in done.stderr, done.stderr
    child = int(marker.read_text())
    assert not os.path.exists(f"/proc/{child}"), "the subprocess of the import outlived the fork server"
