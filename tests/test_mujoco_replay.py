"""Quasi-static replay in MuJoCo: efforts after settling agree with the analytic statics at the reached pose."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import PAPER_LINE, PAPER_WRENCH

from prrr.config.experiment import parse_experiment
from prrr.core.kinematics import inverse_kinematics
from prrr.core.singularity import Thresholds, indicators
from prrr.core.statics import efforts
from prrr.errors import ConfigError
from prrr.sim.checks import replay_check
from prrr.sim.model import PAPER_VARIANTS, joint_names, paper_manipulator
from prrr.sim.replay import reached_legs, replay
from prrr.sim.settings import MODE_TOL, REPLAY_TOL, ReplaySettings

STRETCH = slice(0, 10)


def _rails(manip, n, seed):
    """Rails that move between points (seeded), inside [0.05, 0.10] m."""
    rng = np.random.default_rng(seed)
    start = rng.uniform(0.06, 0.09, manip.dokr)
    steps = rng.uniform(-0.002, 0.002, (n, manip.dokr))
    return manip.full_rho(np.clip(start + np.cumsum(steps, axis=0), 0.05, 0.10))


@pytest.mark.parametrize("stem", list(PAPER_VARIANTS))
def test_replay_matches_statics_at_the_reached_pose(stem):
    manip = paper_manipulator(PAPER_VARIANTS[stem])
    poses = PAPER_LINE[STRETCH]
    rho = _rails(manip, poses.shape[0], seed=manip.dokr)
    frames = []
    res = replay(manip, poses, rho, PAPER_WRENCH, progress=lambda done, total: frames.append((done, total)))
    assert res.stable and res.warnings == []
    assert np.all(res.settled) and np.all(res.same_mode)
    assert frames[-1] == (10, 10)
    # The rails went where they were sent (servo compliance only), and the platform followed the line.
    np.testing.assert_allclose(res.rho, rho, atol=1e-5)
    assert np.max(res.tracking_error) < 1e-4
    assert np.max(res.violation) < 1e-4
    # Analytic efforts at the REACHED pose and rails, by inverse kinematics (independent of MuJoCo).
    legs = inverse_kinematics(manip, res.pose, res.rho)
    an = efforts(manip, legs, PAPER_WRENCH)
    regular = indicators(manip, legs).cond <= 100.0
    assert np.all(regular)
    err = np.abs(res.tau - an.tau) / np.abs(an.tau)
    assert np.max(err[regular]) <= REPLAY_TOL, f"{stem}: max relative torque error {np.max(err):.3g}"
    # The pipeline's replay error (prrr.sim.checks.replay_check, against the configuration reached as
    # recorded in qpos): every point compared, within 2 %, and equal to the same norm computed here from
    # the inverse-kinematic configuration at the reached pose and rails, up to the loop-closure
    # violation of the soft constraints (max violation / l2 ~ 2e-6).
    L = 0.2
    check = replay_check(manip, res, poses, PAPER_WRENCH, Thresholds(), L)
    assert np.all(check.compared) and check.points_compared == len(poses) and check.within_tolerance
    assert check.max_rel_error <= REPLAY_TOL and check.max_rel_error == np.max(check.rel_error)
    assert check.max_rel_error_at_x == poses[np.argmax(check.rel_error), 0]
    sim = np.concatenate([res.tau, L * res.force], axis=1)
    ref = np.concatenate([an.tau, L * an.force], axis=1)
    rel = np.max(np.abs(sim - ref), axis=1) / np.max(np.abs(ref), axis=1)
    np.testing.assert_allclose(check.rel_error, rel, rtol=0, atol=1e-5)
    np.testing.assert_allclose(check.tau_ref, an.tau, rtol=0, atol=1e-5 * np.max(np.abs(an.tau)))
    np.testing.assert_allclose(check.cond, indicators(manip, legs).cond, rtol=1e-4)
    assert check.off_line_points == 0 and check.mode_changes == 0 and check.unsettled_points == 0
    if manip.dokr:
        k = manip.redundant_index
        err_f = np.abs(res.force[:, k] - an.force[:, k]) / np.abs(an.force[:, k])
        assert np.max(err_f[regular]) <= REPLAY_TOL
    assert np.all(res.force[:, ~manip.redundant_mask] == 0.0)
    # The recorded configuration is the one the analysis assumes (working mode kept).
    reached, same = reached_legs(manip, res)
    assert np.all(same)
    np.testing.assert_allclose(reached.theta, legs.theta, atol=MODE_TOL)
    # A real video history: starts at the keyframe, ends at the last recorded state.
    assert res.frames_qpos.shape[1] == len(joint_names(manip)) and res.frames_qpos.shape[0] > 50
    assert np.max(np.abs(res.frames_qpos[-1] - res.qpos[-1])) < 1e-3


def test_instability_is_reported_not_hidden(tmp_path, monkeypatch):
    """A timestep far too long for the servos: the run says it went unstable and leaves NaN behind."""
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    manip = paper_manipulator((1,))
    poses = PAPER_LINE[:5]
    rho = manip.full_rho(np.full((5, 1), 0.075))
    settings = ReplaySettings(timestep=0.02, settle_time=0.2, initial_settle_time=0.2, move_time=0.02)
    res = replay(manip, poses, rho, PAPER_WRENCH, settings)
    assert not res.stable
    assert any("unstable" in w for w in res.warnings)
    assert np.any(np.isnan(res.tau))


def test_settings_are_checked():
    """Each refusal names the field (its key path); the experiment loader puts the file and section in front."""
    with pytest.raises(ConfigError, match=r"^timestep: expected a number > 0.0, got 0.0$") as info:
        ReplaySettings(timestep=0.0)
    assert info.value.key == "timestep"
    with pytest.raises(ConfigError, match=r"^max_settle_time: expected a number >= settle_time \(0.5 s\), got 0.1$"):
        ReplaySettings(settle_time=0.5, max_settle_time=0.1)
    with pytest.raises(ConfigError, match=r"^max_settle_time: expected a finite number"):
        ReplaySettings(max_settle_time=math.inf)  # the hold at a point that does not settle needs a bound
    with pytest.raises(ConfigError, match=r"^move_time: expected at least one timestep \(0.01 s\), got 0.005$"):
        ReplaySettings(timestep=0.01, move_time=0.005)
    with pytest.raises(ConfigError, match=r"^settle_time: expected at least one timestep \(0.01 s\), got 0.005$"):
        ReplaySettings(timestep=0.01, settle_time=0.005)
    with pytest.raises(ConfigError, match=r"^kv_rail: expected a number >= 0.0, got -1.0$"):
        ReplaySettings(kv_rail=-1.0)
    for name in ("kp", "settle_tol", "frame_interval", "track_tol"):
        with pytest.raises(ConfigError, match=rf"^{name}: expected a number > 0.0, got 0.0$"):
            ReplaySettings(**{name: 0.0})
        with pytest.raises(ConfigError, match=rf"^{name}: expected a number, got True$"):
            ReplaySettings(**{name: True})
    with pytest.raises(TypeError, match="inertia"):  # the masses are the machine's, not the replay's
        ReplaySettings(inertia=3)  # type: ignore[call-arg]
    assert ReplaySettings(kv=0, kv_rail=0.0).kv == 0.0  # undamped servos are allowed
    with pytest.raises(ConfigError, match="unreachable"):
        replay(paper_manipulator(()), np.array([[2.0, 2.0, 0.0]] * 2), np.zeros(3), PAPER_WRENCH)


@pytest.mark.parametrize(
    "section, expect",
    [
        ({"replay_settings": {"inertia": {"density": 1}}}, "replay_settings.inertia: the masses are the machine's"),
        (
            {"replay_settings": {"settle_time": 0.5, "max_settle_time": 0.1}},
            "replay_settings.max_settle_time: expected",
        ),
        ({"replay_settings": {"timestep": 0.1}}, "replay_settings.move_time: expected at least one timestep (0.1 s)"),
        (
            {"dynamics_settings": {"traversal_time": 2.3}},
            "dynamics_settings.traversal_time: replaced by trajectory.timing",
        ),
        ({"dynamics_settings": {"inertia": {}}}, "dynamics_settings.inertia: the masses are the machine's"),
    ],
)
def test_an_experiment_files_refusal_names_the_full_key_path(section, expect):
    with pytest.raises(ConfigError) as info:
        parse_experiment({"name": "x", "mujoco": section}, source="exp.yaml")
    assert str(info.value).startswith(f"exp.yaml: mujoco.{expect}"), str(info.value)


def test_a_platform_centred_at_p_replays_its_moves_in_rollouts_bit_for_bit(monkeypatch):
    """With the centre of mass at P the moves run in MuJoCo's rollout, a frame at a time: the same states,
    efforts and frames as one ``mj_step`` per step with the load's moment updated before each."""
    from prrr.sim import replay as replay_module

    manip = paper_manipulator(PAPER_VARIANTS["3dokr"])
    poses = PAPER_LINE[STRETCH]
    rho = _rails(manip, poses.shape[0], seed=3)
    fast = replay(manip, poses, rho, PAPER_WRENCH)
    built = replay_module._Simulation.__init__
    arms = []

    def stepwise(self, *args, **kwargs):
        built(self, *args, **kwargs)
        arms.append(self.arm_free)
        self.arm_free = False

    monkeypatch.setattr(replay_module._Simulation, "__init__", stepwise)
    slow = replay(manip, poses, rho, PAPER_WRENCH)
    assert arms == [True]
    for name in fast._fields:
        a, b = getattr(fast, name), getattr(slow, name)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True), name
        else:
            assert a == b, name
