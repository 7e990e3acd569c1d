"""Sweeps on a Dask cluster: a LocalCluster of two worker processes on loopback gives the bytes of the local
pool and of one worker, also when a worker process is killed in the middle of the sweep.

Each test is bounded in time (faulthandler ends the run with a traceback after ``LIMIT`` seconds rather
than let CI hang), and the cluster and client are closed by their handles.
"""

from __future__ import annotations

import copy
import faulthandler
import os
import signal
import sys
from pathlib import Path

import pytest
from distributed import Client
from test_sweep import BASE, files, sweep_doc, write

from prrr.app.cli import EXIT_OK, main
from prrr.app.sweep import run_sweep
from prrr.config.sweep import parse_sweep
from prrr.study.executor import DaskExecutor, LocalPool, Serial, local_cluster

LIMIT = 240  # s, for a whole test on a loaded 2-core machine


@pytest.fixture
def bounded():
    faulthandler.dump_traceback_later(LIMIT, exit=True, file=sys.__stderr__)
    yield
    faulthandler.cancel_dump_traceback_later()


@pytest.fixture(scope="module")
def cluster():
    with (
        local_cluster(2) as local,
        Client(local, timeout="60s") as client,
    ):
        client.wait_for_workers(2, timeout=60)
        yield local, client


def test_dask_gives_the_bytes_of_the_local_pool_and_of_one_worker(tmp_path, cluster, bounded):
    _, client = cluster
    sweep = parse_sweep(sweep_doc(), "s.yaml")
    run_sweep(sweep, tmp_path / "one", executor=Serial(), progress=None, figures=False)
    with LocalPool(2, preload=["prrr.study.design"]) as pool:
        run_sweep(sweep, tmp_path / "pool", executor=pool, progress=None, figures=False)
    result = run_sweep(sweep, tmp_path / "dask", executor=DaskExecutor(client), progress=None, figures=False)
    assert result.workers == 2 and result.executor.startswith("dask tcp://127.0.0.1:")
    one = files(tmp_path / "one")
    assert one.keys() == {"sweep.csv", "sweep.md"}
    assert files(tmp_path / "pool") == one and files(tmp_path / "dask") == one


def test_a_worker_killed_mid_sweep_changes_nothing(tmp_path, cluster, bounded):
    local, client = cluster
    doc = copy.deepcopy(BASE)
    doc["trajectory"] = {"start": [0.25, 0.144], "end": [0.27, 0.144], "step": 0.001}  # 21 points
    doc["optimizer"]["ga"] = {"population": 20, "generations": 60}
    doc["sweep"] = {"parameters": {"manipulator.rail_limits": [[0.05, 0.1], [0.0, 0.2], [0.0, 0.15]]}}
    doc["sweep"]["parameters"]["variants[1].redundant_legs"] = [[1], [2], [3], [1, 2]]
    sweep = parse_sweep(doc, "s.yaml")
    run_sweep(sweep, tmp_path / "ref", executor=Serial(), progress=None, figures=False)
    killed: list[tuple[str, int, tuple]] = []

    def kill_one(label: str, done: int, total: int) -> None:
        if done != 1 or killed:
            return
        busy = {addr: tasks for addr, tasks in client.processing().items() if tasks}
        for nanny in local.workers.values():
            if nanny.worker_address in busy:
                pid = nanny.process.process.pid
                os.kill(pid, signal.SIGKILL)
                killed.append((nanny.worker_address, pid, busy[nanny.worker_address]))
                return

    result = run_sweep(sweep, tmp_path / "dask", executor=DaskExecutor(client), progress=kill_one, figures=False)
    assert killed, "no worker had a design in progress to kill"
    assert killed[0][2], "the killed worker held designs"
    assert result.count("lost") == 0 and result.count("done") == 12
    assert files(tmp_path / "dask") == files(tmp_path / "ref")
    # The nanny restarts it, for the next test; on a loaded machine that takes more than a minute.
    client.wait_for_workers(2, timeout=LIMIT // 2)


def test_cli_dask_local_starts_and_closes_its_own_cluster(tmp_path, bounded):

    path = write(tmp_path, sweep_doc({"load.force": [10.0, 20.0]}))
    out = tmp_path / "out"
    args = ["sweep", str(path), "--out", str(out), "--dask", "local", "--workers", "2", "--quiet", "--no-figures"]
    assert main(args) == EXIT_OK
    ref = tmp_path / "ref"
    assert main(["sweep", str(path), "--out", str(ref), "--workers", "1", "--quiet", "--no-figures"]) == EXIT_OK
    assert files(out) == files(ref)
    assert '"executor": "dask tcp://127.0.0.1:' in Path(out / "sweep.json").read_text(encoding="utf-8")


def test_cli_dask_unreachable_scheduler_is_a_user_error(tmp_path, capsys, bounded):

    path = write(tmp_path, sweep_doc({"load.force": [10.0]}))
    args = ["sweep", str(path), "--out", str(tmp_path / "o"), "--dask", "tcp://127.0.0.1:9", "--quiet"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("prrr: error: --dask tcp://127.0.0.1:9: cannot reach a Dask scheduler there")
