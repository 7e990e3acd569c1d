"""The estimate of a workspace map's time (:func:`prrr.study.workspace.map_estimate`): a block of the grid
mapped first, its time per reachable pose scaled to the map's reachable poses and shared by the workers.

The logic is tested with a clock of the test's own (the numbers the estimate is made of), and whether the
sample stands for the map without a clock at all: a pose of the sample costs as many objective
evaluations as a pose of the map (what the time of both is made of), on the shipped workspace grid.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import prrr.study.workspace as ws
from prrr.app.workspace import estimate_line
from prrr.config.experiment import find_experiment, load_experiment
from prrr.core.reach import reachable_somewhere
from prrr.study.workspace import SAMPLE_SIDE, MapEstimate, map_estimate, map_poses, workspace_maps

EXP = load_experiment(find_experiment("workspace"))
VARIANTS = {v.name: v for v in EXP.variants}


def _reachable(variant, grid):
    flat = np.all(reachable_somewhere(variant.manipulator, grid.reshape(-1, 3)), axis=-1)
    return flat.reshape(grid.shape[:-1])


class Clock:
    """Seconds that advance by ``tick`` at each reading."""

    def __init__(self, tick: float) -> None:
        self.now, self.tick = 100.0, tick

    def __call__(self) -> float:
        self.now += self.tick
        return self.now


def test_the_estimate_is_the_sample_time_per_reachable_pose_times_the_maps_poses_over_the_workers():
    e = MapEstimate("2-DOKR", poses=1_000_000, sample_poses=800, sample_seconds=2.0, workers=4)
    assert e.seconds == pytest.approx(2.0 / 800 * 1_000_000 / 4)  # 625 s
    assert estimate_line(e) == (
        "prrr: 2-DOKR: about 10 min for 1,000,000 reachable poses on 4 workers (a sample of 800 of them took 2.0 s)"
    )
    assert "about 30 s for" in estimate_line(e._replace(workers=1, sample_seconds=0.024))  # 0.024 / 800 * 1e6
    assert "about 1.7 h for" in estimate_line(e._replace(workers=1, poses=2_500_000))  # 6250 s


def test_the_sample_is_a_block_around_the_middle_of_the_reachable_poses_timed_by_the_clock(monkeypatch):
    monkeypatch.setattr(ws, "ESTIMATE_POSES", 1000)
    v = VARIANTS["1-DOKR"]
    grid = dataclasses.replace(EXP.workspace, step=0.015).poses()  # 51 x 49
    reachable = _reachable(v, grid)
    e = map_estimate(v, grid, reachable, EXP.wrench(), EXP.thresholds, True, 3, clock=Clock(2.5))
    assert e is not None and e.name == "1-DOKR" and e.workers == 3 and e.sample_seconds == 2.5
    assert e.poses == reachable.sum() >= 1000
    # The block by hand: SAMPLE_SIDE rows and columns about the reachable poses' median row and column.
    rows, cols = np.nonzero(reachable[0])
    r0 = int(min(max(np.median(rows) - SAMPLE_SIDE // 2, 0), grid.shape[1] - SAMPLE_SIDE))
    c0 = int(min(max(np.median(cols) - SAMPLE_SIDE // 2, 0), grid.shape[2] - SAMPLE_SIDE))
    assert e.sample_poses == reachable[0, r0 : r0 + SAMPLE_SIDE, c0 : c0 + SAMPLE_SIDE].sum() > 0
    assert e.seconds == pytest.approx(2.5 / e.sample_poses * e.poses / 3)
    # None where there is nothing worth estimating: a variant without rails, a small map.
    assert (
        map_estimate(VARIANTS["3-RRR"], grid, _reachable(VARIANTS["3-RRR"], grid), EXP.wrench(), None, True, 1) is None
    )
    monkeypatch.setattr(ws, "ESTIMATE_POSES", int(reachable.sum()) + 1)
    assert map_estimate(v, grid, reachable, EXP.wrench(), EXP.thresholds, True, 1) is None


def test_a_pose_of_the_sample_costs_what_a_pose_of_the_map_costs():
    """Objective evaluations per reachable pose, the sample's and the whole warm-started map's, on the
    shipped grid (the sample a tenth of it): within 20 % (the time of each is its evaluations)."""
    v, grid = VARIANTS["1-DOKR"], EXP.workspace.poses()
    reachable = _reachable(v, grid)
    block = ws._sample(grid, reachable, SAMPLE_SIDE)
    sample = map_poses(v, block, EXP.wrench(), EXP.thresholds, warm_start=True)
    whole = map_poses(v, grid, EXP.wrench(), EXP.thresholds, warm_start=True)
    per_pose = sample.evaluations / sample.reachable.sum(), whole.evaluations / whole.reachable.sum()
    assert 0.8 < per_pose[0] / per_pose[1] < 1.2, per_pose


def test_workspace_maps_hands_each_large_maps_estimate_to_the_caller(monkeypatch):
    monkeypatch.setattr(ws, "ESTIMATE_POSES", 500)
    exp = dataclasses.replace(
        EXP,
        variants=(VARIANTS["3-RRR"], VARIANTS["1-DOKR"]),
        workspace=dataclasses.replace(EXP.workspace, step=0.015),  # 51 x 49
    )
    got: list[MapEstimate] = []
    events: list[tuple] = []

    def estimated(e: MapEstimate) -> None:
        got.append(e)
        events.append(("estimate", e.name))

    maps = workspace_maps(exp, progress=lambda label, done, total: events.append((label, done)), estimate=estimated)
    assert [e.name for e in got] == ["1-DOKR"]  # the 3-RRR optimises nothing
    assert got[0].poses == maps.maps[1].reachable.sum() and got[0].workers == 1
    # The estimate is said within its variant's stage, first thing: the stage before it has ended.
    first = events.index(("estimate", "1-DOKR"))
    assert events[first - 1] == ("1-DOKR", 0) and all(e[0] == "3-RRR" for e in events[: first - 1])
