"""``prrr run --workers N``: the variants (with their MuJoCo checks, their own figures and their videos)
in parallel on a local process pool give the files of one worker, byte for byte."""

from __future__ import annotations

import yaml

from prrr.app.cli import EXIT_OK, main
from prrr.config.experiment import parse_experiment
from prrr.study.executor import LocalPool, Serial
from prrr.study.study import run_study

EXP = {
    "name": "par",
    "trajectory": {"start": [0.25, 0.144], "end": [0.26, 0.144], "step": 0.005},
    "optimizer": {"ga": {"population": 10, "generations": 20}},
    "variants": [
        {"name": "3-RRR", "redundant_legs": []},
        {"name": "1-DOKR", "redundant_legs": [1]},
        {"name": "2-DOKR path", "redundant_legs": [1, 2], "optimizer": {"method": "path", "path": {"resolution": 11}}},
    ],
    "mujoco": {"static_check": True, "replay": True},
    "video": {"enabled": True, "width": 64, "height": 48, "stride": 2},
}


def test_run_workers_2_gives_the_bytes_of_one_worker(tmp_path, capsys):
    path = tmp_path / "par.yaml"
    path.write_text(yaml.safe_dump(EXP), encoding="utf-8")
    outs = {}
    for n in (1, 2):
        outs[n] = tmp_path / f"w{n}"
        assert main(["run", str(path), "--out", str(outs[n]), "--workers", str(n), "--quiet"]) == EXIT_OK
    err = capsys.readouterr().err
    one = {p.name: p.read_bytes() for p in sorted(outs[1].iterdir())}
    two = {p.name: p.read_bytes() for p in sorted(outs[2].iterdir())}
    assert {"trajectory.csv", "summary.json", "3-RRR.mp4", "1-DOKR.mp4", "2-DOKR_path.mp4"} <= one.keys(), err
    assert any(n.startswith("mujoco_") for n in one) and any(n.startswith("fig") for n in one), sorted(one)
    assert one.keys() == two.keys()
    # Every file, the figures each worker drew of its own variant and the videos included.
    assert [n for n in one if one[n] != two[n]] == []


def test_run_study_on_a_pool_equals_one_after_the_other():
    exp = parse_experiment({**EXP, "video": {"enabled": False}}, "par.yaml")
    serial = run_study(exp, executor=Serial())
    seen = []
    with LocalPool(2, preload=["prrr.study.study"]) as pool:
        par = run_study(exp, progress=lambda label, done, total: seen.append((label, done, total)), executor=pool)
    assert seen == [("variants", 0, 3), ("variants", 1, 3), ("variants", 2, 3), ("variants", 3, 3)]
    assert [r.variant for r in par.variants] == [r.variant for r in serial.variants]
    for a, b in zip(serial.variants, par.variants, strict=True):
        assert a.rho.tobytes() == b.rho.tobytes() and a.efforts.tau.tobytes() == b.efforts.tau.tobytes()
        assert [name for name, _, _ in a.sim.ran()] == [name for name, _, _ in b.sim.ran()] == ["static", "replay"]
        assert a.sim.replay.rel_error.tobytes() == b.sim.replay.rel_error.tobytes()
        assert a.sim.static.error.tobytes() == b.sim.static.error.tobytes()
