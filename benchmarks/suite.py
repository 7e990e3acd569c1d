"""The benchmark figures, each a ratio of timings taken in the same run.

1. ``statics``: candidate evaluations per second of the batch statics (IK + Jacobian + efforts) against
   the one-candidate-at-a-time reference of :mod:`benchmarks.scalar`.
2. ``ga``: the per-point GA study (1-, 2-, 3-DOKR) against DEAP's and pymoo's binary GAs and SciPy's
   differential evolution run point by point, at equal solution quality.
3. ``study``, ``static_check``, ``replay``, ``video``, ``path``: wall times of the rest of the pipeline;
   ``paper_stages`` (:mod:`benchmarks.bench_paper`): the real ``prrr run --no-video --no-mujoco`` and its stages.

Every figure: one untimed warm-up, then ``repeats`` interleaved timed runs; medians and spreads.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import bench_constraints, bench_dynamic_optim, bench_dynamics, bench_paper, bench_sweep, bench_workspace
from benchmarks.peers import PEERS, PeerMissing, PeerSettings, available, run_peer
from benchmarks.scalar import scalar_objective
from benchmarks.timing import interleaved, profile_top, ratio_stats, stats
from prrr.core import paper
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription
from prrr.core.trajectory import Trajectory

__all__ = ["Config", "QUICK", "FULL", "run_suite", "paper_poses", "PAPER_WRENCH", "QUALITY_TOL"]

#: The paper's load: 46.46 N applied to the platform along −x [N, N, N·m].
PAPER_WRENCH = np.array(paper.WRENCH)
#: Solution quality: objective within this fraction of the exhaustive optimum.
QUALITY_TOL = 1e-3
#: Targets of the issues: speed-up ratios (≥) and wall times [s] (≤).
TARGETS = {
    "statics_speedup": 100.0,
    "ga_speedup": 20.0,
    "study_seconds": 2.0,
    "path_seconds": 5.0,
    "videos_seconds": 60.0,
}
#: The paper's redundant variants: name -> redundant legs.
VARIANTS = {name: legs for name, legs in paper.VARIANTS.items() if legs}


def paper_poses(n: int = 231) -> np.ndarray:
    """The first n (at most 231) poses of the paper's line (x = 0.25 + 0.001·k m, y = 0.144 m, φ = 0), shape (n, 3)."""
    return Trajectory.line(paper.LINE_START, paper.LINE_END, paper.LINE_STEP, paper.LINE_PHI).poses()[:n]


@dataclass(frozen=True)
class Config:
    """Sizes of one benchmark run.

    Attributes:
        mode: ``full`` or ``quick`` (a label in the outputs).
        repeats: timed repeats of the cheap figures (after one warm-up).
        slow_repeats: timed repeats of the GA comparison, the video and the path optimiser.
        statics_candidates: candidates per trajectory point in one batch call (× 231 points).
        scalar_candidates: candidates the scalar reference evaluates per timed run.
        ga_points: trajectory points (indices into the paper line) of the prrr GA study and its
            exhaustive reference.
        peer_points: per peer, the points (a subset of ``ga_points``) it is timed on; its time is
            extrapolated linearly to ``ga_points`` (per-point runs are independent).
        escalations: how many times a peer that misses the quality share gets twice the generations
            (and, for SciPy's DE, a 10× tighter ``tol``).
        study_points: points of the whole paper study (231 = the paper).
        constrained_points: points of the constrained GA study (the first of the paper's line).
        paper_repeats: timed repeats of the whole paper run (each: all cores, then one worker).
        replay_points: trajectory points of the quasi-static replay stretch.
        video_stride: trajectory points per video frame.
        path_resolution: lattice nodes per rail axis of the path optimiser (41 = the 41³ target).
        peers: peers to run (those not installed are skipped with a note).
        profile: write a cProfile of the prrr side of every missed target.
        sweep_designs, sweep_points, dask_designs, paper_points: sizes of figures 5a-5c
            (:mod:`benchmarks.bench_sweep`).
        workspace_grid: poses per side of the workspace map (101 = the target's grid); workspace_sample:
            reachable poses of its quality check (:mod:`benchmarks.bench_workspace`).
    """

    mode: str = "full"
    repeats: int = 5
    slow_repeats: int = 3
    statics_candidates: int = 100
    scalar_candidates: int = 3000
    ga_points: tuple[int, ...] = tuple(range(231))
    peer_points: dict[str, tuple[int, ...]] = field(
        default_factory=lambda: {
            "deap": tuple(range(0, 231, 10)),
            "pymoo": tuple(range(0, 231, 10)),
            "scipy_de": tuple(range(231)),
        }
    )
    escalations: int = 3
    study_points: int = 231
    constrained_points: int = 231
    paper_repeats: int = 2
    replay_points: int = 5
    video_stride: int = 1
    path_resolution: int = 41
    peers: tuple[str, ...] = tuple(PEERS)
    profile: bool = True
    sweep_designs: int = 32
    sweep_points: int = 231
    dask_designs: int = 64
    paper_points: int = 231
    workspace_grid: int = 101
    workspace_sample: int = 200


FULL = Config()
QUICK = Config(
    mode="quick",
    repeats=2,
    slow_repeats=1,
    statics_candidates=10,
    scalar_candidates=200,
    ga_points=tuple(range(0, 231, 10)),
    peer_points={"deap": (0, 100), "pymoo": (0, 100), "scipy_de": (0, 100)},
    escalations=1,
    replay_points=2,
    video_stride=77,
    path_resolution=11,
    sweep_designs=4,
    sweep_points=11,
    dask_designs=4,
    paper_points=11,
    constrained_points=21,
    workspace_grid=21,
    workspace_sample=20,
    paper_repeats=1,
)

Log = Callable[[str], None]


def _missed(value: float, target: float, at_least: bool) -> bool:
    return value < target if at_least else value > target


def _target(figure: dict, key: str, value: float, at_least: bool, config: Config, fn: Callable[[], Any]) -> None:
    """Record a target, whether the median meets it, and a profile of ``fn`` if it does not."""
    target = TARGETS[key]
    met = not _missed(value, target, at_least)
    figure["target"] = {"value": target, "kind": ">=" if at_least else "<=", "met": bool(met)}
    if not met and config.profile:
        figure["profile"] = profile_top(fn)


# --------------------------------------------------------------------------------------------------
# 1. Batch statics against the scalar reference


def bench_statics(config: Config, log: Log) -> dict:
    """Candidates per second of the batch statics vs the scalar reference (3-DOKR, paper line)."""
    from prrr.core.objective import fast_objective_values, fast_rail_objective, objective_values

    manip = Manipulator(redundant_legs=(1, 2, 3))
    poses = paper_poses()
    rng = np.random.default_rng(7)
    P, M = poses.shape[0], config.statics_candidates
    rho_k = rng.uniform(manip.rho_lower, manip.rho_upper, size=(P, M, 3))
    full = manip.full_rho(rho_k)
    pose_b = np.broadcast_to(poses[:, None, :], full.shape)
    idx = np.arange(P)
    f_rail = fast_rail_objective(manip, poses, PAPER_WRENCH)
    flat_pose, flat_rho = pose_b.reshape(-1, 3), full.reshape(-1, 3)
    pick = rng.choice(flat_pose.shape[0], size=min(config.scalar_candidates, flat_pose.shape[0]), replace=False)
    s_pose, s_rho = flat_pose[pick], flat_rho[pick]

    def scalar() -> np.ndarray:
        return np.array([scalar_objective(manip, p, r, PAPER_WRENCH) for p, r in zip(s_pose, s_rho, strict=True)])

    fns = {
        "scalar": scalar,
        "objective.objective_values": lambda: objective_values(manip, pose_b, full, PAPER_WRENCH),
        "objective.fast_objective_values": lambda: fast_objective_values(manip, pose_b, full, PAPER_WRENCH),
        "objective.fast_rail_objective": lambda: f_rail(rho_k, idx),
    }
    # Agreement first: a speed-up of a different number would mean nothing.
    ref = scalar()
    agree = {}
    for name in list(fns)[1:]:
        batch = np.asarray(fns[name]()).reshape(-1)[pick]
        fin = np.isfinite(ref)
        same_inf = bool(np.array_equal(fin, np.isfinite(batch)))
        agree[name] = {
            "max_rel_difference": float(np.max(np.abs(batch[fin] - ref[fin]) / np.abs(ref[fin]))),
            "same_infeasible": same_inf,
        }
    log(f"statics: {P * M} batch candidates, {pick.size} scalar, {config.repeats} repeats")
    times = interleaved(fns, config.repeats)
    n = {"scalar": pick.size}
    rates = {
        name: stats([n.get(name, P * M) / t for t in ts]) | {"candidates_per_run": n.get(name, P * M)}
        for name, ts in times.items()
    }
    speedups = {name: ratio_stats(times["scalar"], times[name], scale=(P * M) / pick.size) for name in list(fns)[1:]}
    fig = {
        "title": "Batch statics (IK + Jacobian + efforts) vs a scalar implementation",
        "manipulator": "3-DOKR (paper geometry), random rails in [0.05, 0.10] m, 231 paper poses",
        "rates": rates,
        "speedup": speedups,
        "agreement_with_scalar": agree,
    }
    headline = speedups["objective.fast_objective_values"]["median"]
    _target(fig, "statics_speedup", headline, True, config, fns["objective.fast_objective_values"])
    fig["target"]["for"] = "objective.fast_objective_values; objective.objective_values is reported alongside"
    ov = speedups["objective.objective_values"]["median"]
    fig["target"]["objective_values_met"] = bool(ov >= TARGETS["statics_speedup"])
    if ov < TARGETS["statics_speedup"] and config.profile:
        fig["profile_objective_values"] = profile_top(fns["objective.objective_values"])
    return fig


# --------------------------------------------------------------------------------------------------
# 2./3. The per-point GA study against the peers


def _share(value: np.ndarray, ref: np.ndarray) -> float:
    """Share of points whose objective is within QUALITY_TOL of the reference (relative)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        ok = value <= ref * (1.0 + QUALITY_TOL) + 1e-300
    return float(np.mean(ok))


def bench_ga(config: Config, log: Log) -> dict:
    """The prrr GA study vs DEAP, pymoo and SciPy DE per point, at equal quality."""
    from prrr.core.objective import fast_rail_objective
    from prrr.optim.exhaustive import exhaustive_minimize
    from prrr.optim.ga import GASettings, ga_minimize

    ga = GASettings()
    pts = np.asarray(config.ga_points)
    poses = paper_poses()[pts]
    pos = {int(p): j for j, p in enumerate(pts)}
    problems = {}
    for name, legs in VARIANTS.items():
        manip = Manipulator(redundant_legs=legs)
        k = manip.redundant_index
        f = fast_rail_objective(manip, poses, PAPER_WRENCH)
        problems[name] = (manip, f, manip.rho_lower[k], manip.rho_upper[k])

    def prrr_study(which: np.ndarray | None = None) -> dict:
        out = {}
        for name, (_, f, lo, hi) in problems.items():
            if which is None:
                out[name] = ga_minimize(f, lo, hi, len(pts), ga, np.random.default_rng(0))
            else:  # the same GA on a sub-trajectory
                sub = _sub_objective(f, which)
                out[name] = ga_minimize(sub, lo, hi, len(which), ga, np.random.default_rng(0))
        return out

    log(f"ga: exhaustive reference on {len(pts)} points")
    t0 = time.perf_counter()
    ref = {name: exhaustive_minimize(f, lo, hi, len(pts)).value for name, (_, f, lo, hi) in problems.items()}
    t_ref = time.perf_counter() - t0
    res = prrr_study()
    prrr_share = {name: _share(res[name].value, ref[name]) for name in problems}
    fig: dict[str, Any] = {
        "title": "Per-point GA study (1-, 2-, 3-DOKR) vs peers, equal solution quality",
        "points": len(pts),
        "quality": f"objective within {QUALITY_TOL:.1%} of the exhaustive optimum (exhaustive_minimize)",
        "exhaustive_seconds": t_ref,
        "prrr": {
            "settings": dataclasses.asdict(ga),
            "share": prrr_share,
            "evaluations": {n: int(r.evaluations) for n, r in res.items()},
            "generations": {n: int(r.iterations) for n, r in res.items()},
        },
        "peers": {},
        "notes": [],
    }
    fns: dict[str, Callable[[], Any]] = {"prrr": lambda: prrr_study()}
    scale: dict[str, float] = {}
    for peer in config.peers:
        if not available(peer):
            fig["peers"][peer] = {"skipped": f"{peer} is not installed (pip install -e '.[bench]')"}
            fig["notes"].append(f"{peer} skipped: not installed")
            log(f"ga: {peer} skipped (not installed)")
            continue
        sub = np.array([pos[p] for p in config.peer_points[peer] if p in pos])
        info: dict[str, Any] = {"points": len(sub), "point_indices": [int(pts[j]) for j in sub], "variants": {}}
        chosen: dict[str, PeerSettings] = {}
        for name, (_, f, lo, hi) in problems.items():
            f_sub = _sub_objective(f, sub)
            target = _share(res[name].value[sub], ref[name][sub])
            target = max(target, prrr_share[name])
            settings = PeerSettings.like(ga)
            tries = []
            for level in range(config.escalations + 1):
                s = settings.escalated(2**level) if level else settings
                t = time.perf_counter()
                try:
                    r = run_peer(peer, f_sub, lo, hi, np.arange(len(sub)), s)
                except PeerMissing as exc:  # pragma: no cover - checked by available()
                    raise RuntimeError(str(exc)) from exc
                share = _share(r.value, ref[name][sub])
                tries.append(
                    {
                        "stall_generations": s.stall_generations,
                        "generations": s.generations,
                        "de_tol": s.de_tol,
                        "share": share,
                        "seconds": time.perf_counter() - t,
                        "mean_generations": float(np.mean(r.generations)),
                        "evaluations_per_point": r.evaluations / len(sub),
                    }
                )
                chosen[name] = s
                if share >= target:
                    break
            info["variants"][name] = {
                "target_share": target,
                "reached": bool(tries[-1]["share"] >= target),
                "tries": tries,
            }
            log(f"ga: {peer} {name}: share {tries[-1]['share']:.3f} (target {target:.3f}) after {len(tries)} try(s)")

        def run_all(_peer=peer, _sub=sub, _chosen=chosen) -> None:
            for name, (_, f, lo, hi) in problems.items():
                run_peer(_peer, _sub_objective(f, _sub), lo, hi, np.arange(len(_sub)), _chosen[name])

        fns[peer] = run_all
        scale[peer] = len(pts) / len(sub)
        fig["peers"][peer] = info
    peers_run = [p for p in fns if p != "prrr"]
    if peers_run:
        subset = np.array([pos[p] for p in config.peer_points[peers_run[0]] if p in pos])
        if len(subset) < len(pts):
            fns["prrr_on_peer_points"] = lambda: prrr_study(subset)
            warm = prrr_study(subset)  # its warm-up; and is the subset typical of the line?
            per_all = {n: r.evaluations / len(pts) for n, r in res.items()}
            per_sub = {n: r.evaluations / len(subset) for n, r in warm.items()}
            fig["prrr"]["evaluations_per_point_all_vs_peer_points"] = {n: [per_all[n], per_sub[n]] for n in res}
            fig["notes"].append(
                "is the peers' subset typical? prrr's GA spends "
                + ", ".join(f"{n}: {per_sub[n]:.0f}" for n in res)
                + " evaluations per point on it, and "
                + ", ".join(f"{n}: {per_all[n]:.0f}" for n in res)
                + " on all points"
            )
    log(f"ga: timing {list(fns)} x {config.slow_repeats}")
    times = interleaved(fns, config.slow_repeats, warmup=False)  # the quality runs above were the warm-up
    fig["seconds"] = {name: stats(ts) for name, ts in times.items()}
    fig["seconds_extrapolated"] = {p: stats([t * scale[p] for t in times[p]]) for p in peers_run}
    fig["speedup"] = {p: ratio_stats(times[p], times["prrr"], scale=scale[p]) for p in peers_run}
    if "prrr_on_peer_points" in times:
        fig["speedup_on_peer_points"] = {
            p: ratio_stats(times[p], times["prrr_on_peer_points"])
            for p in peers_run
            if config.peer_points[p] == config.peer_points[peers_run[0]]
        }
    prrr_evals = sum(r.evaluations for r in res.values())
    fig["evaluations_ratio"] = {}
    fig["speedup_per_evaluation"] = {}
    for p in peers_run:
        peer_evals = len(pts) * sum(
            v["tries"][-1]["evaluations_per_point"] for v in fig["peers"][p]["variants"].values()
        )
        fig["evaluations_ratio"][p] = peer_evals / prrr_evals
        fig["speedup_per_evaluation"][p] = ratio_stats(
            times[p], times["prrr"], scale=scale[p] * prrr_evals / peer_evals
        )
        if scale[p] != 1.0:
            fig["notes"].append(
                f"{p}: timed on {fig['peers'][p]['points']} of {len(pts)} points "
                f"({_describe(fig['peers'][p]['point_indices'])}), "
                f"extrapolated linearly (x{scale[p]:.3g}): its points are solved independently"
            )
        for name, v in fig["peers"][p]["variants"].items():
            if len(v["tries"]) > 1:
                last = v["tries"][-1]
                limits = (
                    f"tol {last['de_tol']:g}, maxiter {last['generations']} (default tol 0.01)"
                    if p == "scipy_de"
                    else f"stall {last['stall_generations']}, cap {last['generations']}"
                )
                fig["notes"].append(
                    f"{p} {name}: needed more than the GA's settings to reach the quality share: {limits}"
                    + ("" if v["reached"] else " - and still missed it")
                )
    if peers_run:
        worst = min(fig["speedup"][p]["median"] for p in peers_run)
        _target(fig, "ga_speedup", worst, True, config, lambda: prrr_study())
        fig["target"]["per_peer_met"] = {p: bool(fig["speedup"][p]["median"] >= 20.0) for p in peers_run}
    return fig


def _describe(indices: list[int]) -> str:
    """'every 10th point from 0' for an arithmetic sequence, else the list."""
    if len(indices) > 2 and len(set(np.diff(indices))) == 1:
        return f"every {indices[1] - indices[0]}th point from {indices[0]}"
    return f"points {indices}"


def _sub_objective(f, which: np.ndarray):
    """The objective restricted to the trajectory points ``which`` (renumbered 0 … len − 1)."""
    which = np.asarray(which)

    def g(rho, idx):
        return f(rho, which[np.asarray(idx)])

    return g


# --------------------------------------------------------------------------------------------------
# 4. The rest of the pipeline


def _paper_experiment(points: int):
    from prrr.app.cli import default_experiment
    from prrr.config.experiment import load_experiment

    exp = load_experiment(default_experiment())
    exp = dataclasses.replace(exp, variants=tuple(v for v in exp.variants if v.optimizer.method == "ga"))
    if points != exp.trajectory.count:
        t = exp.trajectory
        x0, y0, phi = t.segments[0].start
        end = (x0 + t.step * (points - 1), y0)
        exp = dataclasses.replace(exp, trajectory=Trajectory.line((x0, y0), end, t.step, phi))
    return exp


def bench_study(config: Config, log: Log) -> tuple[dict, Any]:
    """Whole paper study (four GA variants, MuJoCo off) wall time."""
    from prrr.study.study import run_study

    exp = _paper_experiment(config.study_points)
    log(f"study: {len(exp.variants)} variants x {config.study_points} points, {config.repeats} repeats")
    holder: dict[str, Any] = {}

    def run() -> None:
        holder["study"] = run_study(exp, mujoco=False)

    times = interleaved({"study": run}, config.repeats)
    fig = {
        "title": "Whole paper study (prrr.study.study.run_study, GA variants, MuJoCo off)",
        "variants": [v.name for v in exp.variants],
        "points": config.study_points,
        "seconds": stats(times["study"]),
        "ratio_to_target": stats([t / TARGETS["study_seconds"] for t in times["study"]]),
    }
    _target(fig, "study_seconds", fig["seconds"]["median"], False, config, run)
    return fig, holder["study"]


def bench_static_check(config: Config, study, log: Log) -> dict:
    """MuJoCo static check per point (prrr.sim.static_check.static_efforts) vs the analytic efforts."""
    from prrr.core.kinematics import inverse_kinematics
    from prrr.core.statics import efforts
    from prrr.sim.static_check import static_efforts

    res = study.variants[-1]
    manip, poses, rho, wrench = res.variant.manipulator, res.poses, res.rho, res.wrench
    out: dict[str, Any] = {}

    def mj() -> None:
        out["mj"] = static_efforts(manip, poses, rho, wrench)

    def analytic() -> None:
        out["an"] = efforts(manip, inverse_kinematics(manip, poses, rho), wrench)

    log(f"static_check: {res.variant.name}, {len(poses)} points")
    times = interleaved({"mujoco": mj, "analytic": analytic}, config.repeats)
    n = len(poses)
    return {
        "title": "MuJoCo static check per point (static_efforts: model build + mj_inverse + solve)",
        "variant": res.variant.name,
        "points": n,
        "us_per_point": {k: stats([1e6 * t / n for t in v]) for k, v in times.items()},
        "mujoco_over_analytic": ratio_stats(times["mujoco"], times["analytic"]),
        "max_abs_tau_difference": float(np.nanmax(np.abs(out["mj"].tau - out["an"].tau))),
    }


class _CountingMujoco:
    """A stand-in for the ``mujoco`` module that counts the steps of ``mj_step`` (for one untimed run)."""

    def __init__(self, module) -> None:
        self._m = module
        self.steps = 0

    def mj_step(self, model, data, nstep: int = 1) -> None:
        self.steps += nstep
        self._m.mj_step(model, data, nstep=nstep)

    def __getattr__(self, name: str):
        return getattr(self._m, name)


def bench_replay(config: Config, study, log: Log) -> dict:
    """Quasi-static replay (prrr.sim.replay.replay) in simulated steps per second."""
    import importlib

    import mujoco

    from prrr.sim.model import build_model
    from prrr.sim.settings import ReplaySettings

    rp = importlib.import_module("prrr.sim.replay")  # the module, whose mujoco is swapped for a counter below
    res = study.variants[-1]
    n = config.replay_points
    manip, poses, rho = res.variant.manipulator, res.poses[:n], res.rho[:n]
    s = ReplaySettings()
    counter = _CountingMujoco(mujoco)
    rp.mujoco = counter  # count the steps once, untimed
    try:
        rp.replay(manip, poses, rho, res.wrench, s)
    finally:
        rp.mujoco = mujoco
    steps = counter.steps
    model = build_model(
        manip, rho[0], poses[0], MassDescription(), s.timestep, kp=s.kp, kv=s.kv, kp_rail=s.kp_rail, kv_rail=s.kv_rail
    )
    data = mujoco.MjData(model)

    def bare() -> None:
        mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
        mujoco.mj_step(model, data, nstep=steps)

    log(f"replay: {res.variant.name}, {n} points, {steps} steps")
    times = interleaved(
        {"replay": lambda: rp.replay(manip, poses, rho, res.wrench, s), "bare_mj_step": bare}, config.repeats
    )
    sim_time = steps * s.timestep
    return {
        "title": "Quasi-static replay (prrr.sim.replay.replay) in simulated steps per second",
        "variant": res.variant.name,
        "points": n,
        "timestep": s.timestep,
        "steps": steps,
        "simulated_seconds": sim_time,
        "steps_per_second": {k: stats([steps / t for t in v]) for k, v in times.items()},
        "real_time_factor": stats([sim_time / t for t in times["replay"]]),
        "replay_over_bare": ratio_stats(times["bare_mj_step"], times["replay"]),
    }


def bench_video(config: Config, study, log: Log) -> dict:
    """Video frames per second (prrr.io.video.render_variant: EGL rendering, overlay, H.264 encoding)."""
    try:
        from prrr.io.video import render_variant
    except ImportError:
        return {"title": "Video", "skipped": "prrr.io.video is not available"}
    from prrr.config.experiment import VideoSpec
    from prrr.errors import RenderError

    res = study.variants[-1]
    video = VideoSpec(width=640, height=480, fps=30, stride=config.video_stride)
    frames = len(range(0, len(res.poses), config.video_stride))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mp4"

        def run() -> None:
            render_variant(res, path, video)

        try:  # warm-up on a two-frame clip, and the GL check
            render_variant(res, path, dataclasses.replace(video, stride=max(1, len(res.poses) - 1)))
        except RenderError as exc:
            return {"title": "Video", "skipped": f"no GL backend: {exc}"}
        log(f"video: {frames} frames at 640x480, {config.slow_repeats} repeats")
        times = interleaved({"video": run}, config.slow_repeats, warmup=False)
    fps = [frames / t for t in times["video"]]
    paper_frames = 7 * 231  # the paper experiment's seven variants, stride 1
    fig = {
        "title": "Video (prrr.io.video.render_variant) at 640x480: frames per second, whole pipeline",
        "variant": res.variant.name,
        "frames": frames,
        "backend": _gl_name(),
        "seconds": stats(times["video"]),
        "frames_per_second": stats(fps),
        "paper_videos_seconds_projected": stats([paper_frames / v for v in fps]),
        "note": "includes model build, GL context, overlay and H.264 encoding; the projection is "
        "7 videos x 231 frames at the measured rate",
    }
    _target(
        fig, "videos_seconds", fig["paper_videos_seconds_projected"]["median"], False, config, run_again(res, video)
    )
    return fig


def run_again(res, video):
    """A callable rendering the clip once more (for a profile)."""

    def run() -> None:
        from prrr.io.video import render_variant

        with tempfile.TemporaryDirectory() as tmp:
            render_variant(res, Path(tmp) / "p.mp4", video)

    return run


def _gl_name() -> str:
    import os

    return os.environ.get("MUJOCO_GL", "egl")


def bench_path(config: Config, log: Log) -> dict:
    """One path DP on the 41³ lattice for 3-DOKR over the paper line (the study's real sweep: figure 4f)."""
    from prrr.core.objective import fast_rail_objective
    from prrr.core.rails import rail_motion
    from prrr.optim.path import PathSettings, path_minimize

    manip = Manipulator(redundant_legs=(1, 2, 3))
    poses = paper_poses()
    f = fast_rail_objective(manip, poses, PAPER_WRENCH)
    spent = [0.0]

    def timed(rho, idx):
        return timed.signed(rho, idx)[0]

    def timed_signed(rho, idx):  # the study's objective has f.signed: the path optimiser keeps det J_x's sign
        t = time.perf_counter()
        out = f.signed(rho, idx)
        spent[0] += time.perf_counter() - t
        return out

    timed.signed = timed_signed
    settings = PathSettings(max_rail_step=0.001, resolution=config.path_resolution)
    holder: dict[str, Any] = {}

    def run() -> None:
        spent[0] = 0.0
        holder["r"] = path_minimize(timed, manip.rho_lower, manip.rho_upper, len(poses), settings)
        holder["objective"] = spent[0]

    # Warm-up on a small lattice (the full one costs seconds).
    path_minimize(f, manip.rho_lower, manip.rho_upper, len(poses), dataclasses.replace(settings, resolution=5))
    log(f"path: 3-DOKR, {config.path_resolution}^3 lattice, {len(poses)} points, {config.slow_repeats} repeats")
    shares = []
    times: list[float] = []
    for _ in range(config.slow_repeats):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
        shares.append(holder["objective"] / times[-1])
    motion = rail_motion(holder["r"].rho)
    fig = {
        "title": "Path optimiser (prrr.optim.path.path_minimize + fast_rail_objective), 3-DOKR",
        "lattice": f"{config.path_resolution}^3",
        "points": len(poses),
        "max_rail_step": settings.max_rail_step,
        "refine": settings.refine,
        "seconds": stats(times),
        "objective_share": stats(shares),
        "ratio_to_target": stats([t / TARGETS["path_seconds"] for t in times]),
        "sum_objective": float(np.sum(holder["r"].value)),
        "largest_rail_step": motion.largest_step,
    }
    if config.path_resolution == 41:
        _target(fig, "path_seconds", fig["seconds"]["median"], False, config, run)
    return fig


# --------------------------------------------------------------------------------------------------


def run_suite(config: Config, log: Log = print) -> dict:
    """Every figure; a figure that fails is recorded with its error and the rest goes on."""
    figures: dict[str, Any] = {}

    def guarded(name: str, fn: Callable[[], Any]) -> Any:
        t = time.perf_counter()
        try:
            out = fn()
        except Exception as exc:  # noqa: BLE001 - one broken figure must not hide the others
            figures[name] = {"title": name, "error": f"{type(exc).__name__}: {exc}"}
            log(f"{name}: FAILED: {type(exc).__name__}: {exc}")
            return None
        fig = out[0] if isinstance(out, tuple) else out
        fig["benchmark_seconds"] = time.perf_counter() - t
        figures[name] = fig
        return out

    guarded("statics", lambda: bench_statics(config, log))
    guarded("ga", lambda: bench_ga(config, log))
    out = guarded("study", lambda: bench_study(config, log))
    study = out[1] if out else None
    if study is not None:
        guarded("static_check", lambda: bench_static_check(config, study, log))
        guarded("replay", lambda: bench_replay(config, study, log))
        guarded("video", lambda: bench_video(config, study, log))
    guarded("path", lambda: bench_path(config, log))
    guarded("paper_stages", lambda: bench_paper.bench_paper_stages(config, log))
    guarded("sweep_workers", lambda: bench_sweep.bench_sweep_workers(config, log))
    guarded("dask_overhead", lambda: bench_sweep.bench_dask_overhead(config, log))
    guarded("paper_run", lambda: bench_sweep.bench_paper_run(config, log))
    guarded("constrained", lambda: bench_constraints.bench_constrained(config, log))
    guarded("workspace", lambda: bench_workspace.bench_workspace_map(config, log))
    guarded("dynamics", lambda: bench_dynamics.bench_dynamics(config, log))
    guarded("dynamic_optim", lambda: bench_dynamic_optim.bench_dynamic_optim(config, log))
    return figures
