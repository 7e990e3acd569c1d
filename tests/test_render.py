"""Offline video: short clips rendered headless (EGL), decoded back and checked pixel by pixel.

Expected pixels come from geometry computed here (inverse kinematics and the camera's world -> pixel
map written out in this file), not from the renderer: a clip passes only if MuJoCo's orthographic
camera really shows each leg's links, in its colour, where the kinematics puts them.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from prrr.app.progress import TqdmProgress
from prrr.app.render import render_videos
from prrr.config.experiment import VideoSpec, parse_experiment
from prrr.core.kinematics import inverse_kinematics
from prrr.core.singularity import Thresholds
from prrr.errors import ConfigError, RenderError
from prrr.io import video as render
from prrr.io.video import gl, labels, overlay, view
from prrr.sim.checks import SimChecks, replay_check
from prrr.sim.replay import ReplayResult
from prrr.study.variant import run_variant

ROOT = Path(__file__).resolve().parent.parent

#: Ten points of the paper's line across the 3-RRR's Type II singularity (x = 0.400 ... 0.409 m).
EXPERIMENT = {
    "name": "clip",
    "trajectory": {"start": [0.40, 0.144], "end": [0.409, 0.144], "step": 0.001},
    "variants": [
        {"name": "3-RRR", "redundant_legs": []},
        {"name": "1-DOKR path", "redundant_legs": [1], "optimizer": {"method": "path"}},
    ],
    "mujoco": {"static_check": False, "replay": True, "dynamics": False},
    "video": {"width": 400, "height": 300, "fps": 10},
}
SMALL = VideoSpec(width=400, height=300, fps=10, stride=1)


def _gl_available() -> bool:
    try:
        gl.gl_context(16, 16)
    except RenderError:
        return False
    return True


needs_gl = pytest.mark.skipif(not _gl_available(), reason="no OpenGL backend (install libegl1 libegl-mesa0)")


@pytest.fixture(scope="module")
def exp():
    return parse_experiment(EXPERIMENT)


@pytest.fixture(scope="module")
def rrr(exp):
    """The 3-RRR along the ten points, without the replay (inverse-kinematic configurations)."""
    return run_variant(exp, exp.variants[0])


@pytest.fixture(scope="module")
def clip(rrr, tmp_path_factory):
    """The 3-RRR clip, rendered once, decoded: (path, meta, frames (F, H, W, 3) uint8)."""
    path = render.render_variant(rrr, tmp_path_factory.mktemp("clip") / "rrr.mp4", SMALL, progress=None)
    return (path, *decode(path))


def decode(path: Path):
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    frames = np.stack([np.frombuffer(b, dtype=np.uint8).reshape(h, w, 3) for b in gen])
    return meta, frames


def own_pixels(centre, scale, width, height, xy):
    """World (x, y) [m] -> (column, row) of an orthographic top view, written out independently."""
    xy = np.asarray(xy, dtype=float)
    return np.stack(
        [width / 2 + (xy[..., 0] - centre[0]) * scale, height / 2 - (xy[..., 1] - centre[1]) * scale], axis=-1
    )


def nearest_colour(rgb, palette):
    """Index of the palette colour nearest to each RGB sample, shape (...)."""
    d = np.linalg.norm(rgb[..., None, :].astype(float) - palette[None, :, :], axis=-1)
    return np.argmin(d, axis=-1)


@needs_gl
def test_clip_decodes_with_the_right_frames_size_and_codec(clip, rrr):
    path, meta, frames = clip
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p")
    assert tuple(meta["size"]) == (400, 300)
    assert meta["fps"] == pytest.approx(10.0)
    assert frames.shape == (10, 300, 400, 3)
    # Every frame differs from the next: the mechanism moves and the numbers change.
    diff = np.abs(np.diff(frames.astype(np.int16), axis=0)).reshape(len(frames) - 1, -1)
    assert np.all(diff.max(axis=1) > 100)
    assert np.all(np.count_nonzero(diff > 30, axis=1) > 50)


@needs_gl
def test_each_legs_links_are_in_frame_in_its_colour(clip, rrr):
    """Along both links of every leg, the decoded pixels are that leg's colour, in every frame."""
    _, _, frames = clip
    manip = rrr.variant.manipulator
    legs = inverse_kinematics(manip, rrr.poses, rrr.rho)  # (10, 3, 2) joints, computed again here
    fr = render.framing(manip, rrr.poses, 400, 300, arrow=0.12)
    # The framing's map is the one this file writes out; the pixels below check it against MuJoCo.
    np.testing.assert_allclose(fr.to_pixels(legs.B), own_pixels(fr.centre, fr.scale, 400, 300, legs.B))
    light = render.LEG_COLOURS + 0.55 * (1 - render.LEG_COLOURS)  # the distal links' lighter shade
    floor = np.array([[0.975, 0.975, 0.965]])
    grey = np.array([[0.22, 0.22, 0.25], [0.85, 0.05, 0.10]])  # platform, and platform when near-singular
    palette = 255 * np.concatenate([render.LEG_COLOURS, light, floor, grey])
    t = np.linspace(0.3, 0.7, 5)  # sample points along each link, away from the joints
    for link, (P0, P1) in enumerate(((legs.A, legs.B), (legs.B, legs.C))):
        pts = P0[:, :, None, :] + t[None, None, :, None] * (P1 - P0)[:, :, None, :]  # (F, 3, 5, 2)
        px = np.rint(own_pixels(fr.centre, fr.scale, 400, 300, pts)).astype(int)
        assert np.all((px[..., 0] >= 0) & (px[..., 0] < 400 - fr.panel) & (px[..., 1] >= 0) & (px[..., 1] < 300))
        f_idx = np.arange(len(frames))[:, None, None]
        samples = frames[f_idx, px[..., 1], px[..., 0]]  # (F, 3, 5, 3)
        got = nearest_colour(samples, palette)
        want = np.arange(3)[None, :, None] + 3 * link
        hit = got == want
        # Each link is covered by other parts (the platform, the path, another link) at a few samples at most.
        assert hit.mean(axis=2).min() >= 0.6, (link, got)
        assert hit.mean() > 0.9


@needs_gl
def test_near_singular_flag_and_platform_follow_the_indicators(clip, rrr):
    _, _, frames = clip
    kind = np.asarray(rrr.indicators.kind)
    near = kind != 0
    assert near.any() and (~near).any()  # the clip crosses the Type II singularity near x = 0.405 m
    manip = rrr.variant.manipulator
    fr = render.framing(manip, rrr.poses, 400, 300, arrow=0.12)
    # The platform's edge midpoints turn red where near-singular, dark grey elsewhere.
    C = inverse_kinematics(manip, rrr.poses, rrr.rho).C
    mid = 0.5 * (C + np.roll(C, -1, axis=1))
    px = np.rint(own_pixels(fr.centre, fr.scale, 400, 300, mid)).astype(int)
    rgb = frames[np.arange(len(frames))[:, None], px[..., 1], px[..., 0]].astype(float)
    red = (rgb[..., 0] > 150) & (rgb[..., 1] < 90)
    dark = np.all(rgb < 110, axis=-1)
    assert np.all(red.sum(axis=1)[near] >= 2) and np.all(dark.sum(axis=1)[~near] >= 2)
    # Somewhere in the panel a block of alert red shows exactly when near-singular.
    panel = frames[:, :, 400 - fr.panel :].astype(int)
    alert = (panel[..., 0] > 180) & (panel[..., 1] < 60) & (panel[..., 2] < 70)
    assert np.all(alert.sum(axis=(1, 2))[near] > 500)
    assert np.all(alert.sum(axis=(1, 2))[~near] < 100)


@needs_gl
def test_same_input_same_bytes_and_stride(rrr, tmp_path, clip):
    again = render.render_variant(rrr, tmp_path / "again.mp4", SMALL, progress=None)
    assert hashlib.sha256(again.read_bytes()).digest() == hashlib.sha256(clip[0].read_bytes()).digest()
    odd = VideoSpec(width=331, height=251, fps=5, stride=3)
    meta, frames = decode(render.render_variant(rrr, tmp_path / "odd.mp4", odd, progress=None))
    assert tuple(meta["size"]) == (330, 250)  # yuv420p needs even sizes
    assert len(frames) == 4  # points 0, 3, 6, 9
    assert not list(tmp_path.glob(".*part*"))


def test_frame_qpos_prefers_the_replay_and_falls_back_to_inverse_kinematics(rrr):
    from prrr.sim.model import build_model

    q_ik, pose, used = render.frame_qpos(rrr)
    assert not used.any()
    # The model placed at these coordinates puts the elbows where the inverse kinematics does.
    import mujoco

    model = build_model(rrr.variant.manipulator, rrr.rho[0], rrr.poses[0])
    data = mujoco.MjData(model)
    legs = inverse_kinematics(rrr.variant.manipulator, rrr.poses, rrr.rho)
    for k in (0, 5, 9):
        data.qpos[:] = q_ik[k]
        mujoco.mj_kinematics(model, data)
        B = np.array([data.xpos[model.body(f"distal{i}").id, :2] for i in (1, 2, 3)])
        np.testing.assert_allclose(B, legs.B[k], atol=1e-12)
    np.testing.assert_allclose(pose, rrr.poses, atol=1e-12)
    # A replay that reached points 0..6 and then went unstable: its qpos there, IK after.
    fake = q_ik + 1e-3
    fake[7:] = np.nan
    n = len(fake)
    rr = ReplayResult(
        fake[:, -3:], np.zeros((n, 3)), np.zeros((n, 3)), fake, fake[:1], [], False, rrr.rho,
        np.arange(n) < 7, np.arange(n) < 7, np.zeros(n), np.zeros(n),
    )  # fmt: skip
    check = replay_check(rrr.variant.manipulator, rr, rrr.poses, rrr.wrench, Thresholds(), 0.2)
    res = rrr._replace(sim=SimChecks(replay=check))
    q, pose, used = render.frame_qpos(res)
    np.testing.assert_array_equal(used, np.arange(10) < 7)
    np.testing.assert_array_equal(q[:7], fake[:7])
    np.testing.assert_array_equal(q[7:], q_ik[7:])


@needs_gl
def test_replay_clip_and_run_experiment_writes_one_video_per_variant(exp, tmp_path):
    from prrr.app.run import run_experiment

    notes = []
    run_experiment(exp, tmp_path / "out", progress=None, figures=False, video=True, log=notes.append)
    out = tmp_path / "out"
    assert (out / "trajectory.csv").is_file() and (out / "summary.json").is_file()
    # No note but the replay's problems across the singularity (the video was not skipped), and the path
    # optimiser's that no schedule keeps the sign of det J_x across it.
    allowed = (
        "prrr: 3-RRR: MuJoCo replay ",
        "prrr: 1-DOKR path: MuJoCo replay ",
        "prrr: note: 1-DOKR path: no rail schedule within the bounds",
    )
    assert notes and all(note.startswith(allowed) for note in notes), notes
    for name in ("3-RRR", "1-DOKR_path"):
        meta, frames = decode(out / f"{name}.mp4")
        assert frames.shape == (10, 300, 400, 3)
    assert not list(out.glob(".*"))


def _fail_context(*args, **kwargs):
    raise ImportError("Unable to load EGL library")


def test_missing_gl_gives_one_line_naming_the_packages(monkeypatch, rrr, tmp_path):
    monkeypatch.setattr(gl, "_CONTEXTS", {})
    monkeypatch.setattr(gl, "_context_class", lambda backend: _fail_context)
    with pytest.raises(RenderError) as err:
        render.render_variant(rrr, tmp_path / "x.mp4", SMALL, progress=None)
    msg = str(err.value)
    assert "\n" not in msg and "EGL" in msg
    for pkg in render.GL_PACKAGES:
        assert pkg in msg
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_run_experiment_goes_on_without_the_video(monkeypatch, tmp_path):
    from prrr.app.run import run_experiment

    monkeypatch.setattr(gl, "_CONTEXTS", {})
    monkeypatch.setattr(gl, "_context_class", lambda backend: _fail_context)
    exp = parse_experiment({**EXPERIMENT, "variants": EXPERIMENT["variants"][:1], "mujoco": {"static_check": False}})
    notes = []
    run_experiment(exp, tmp_path / "out", progress=None, mujoco=False, figures=False, video=True, log=notes.append)
    files = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert "trajectory.csv" in files and "summary.json" in files
    assert not any(f.endswith(".mp4") for f in files)
    assert len(notes) == 1 and "video skipped" in notes[0] and "libegl1" in notes[0]
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["experiment"] == "clip"


def test_real_egl_without_a_driver_fails_in_one_line(tmp_path):
    """A process whose EGL finds no vendor driver (as without libegl-mesa0) gets the one-line RenderError."""
    code = (
        "import sys\n"
        "from prrr.io.video import gl\n"
        "from prrr.errors import RenderError\n"
        "try:\n"
        "    gl.gl_context(64, 64)\n"
        "except RenderError as e:\n"
        "    print(e); sys.exit(3)\n"
    )
    env = {
        "PATH": "/usr/bin:/bin",
        "HOME": str(tmp_path),
        "MUJOCO_GL": "egl",
        "__EGL_VENDOR_LIBRARY_FILENAMES": str(tmp_path / "none.json"),
    }
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 3, proc.stderr
    line = proc.stdout.strip()
    assert "\n" not in line and "libegl1 libegl-mesa0 libgl1-mesa-dri" in line and "MUJOCO_GL=egl" in line


def test_backend_defaults_to_egl_and_respects_the_user(monkeypatch):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    assert render.gl_backend() == "egl"
    import os

    assert os.environ["MUJOCO_GL"] == "egl"
    monkeypatch.setenv("MUJOCO_GL", "OSMesa")
    assert render.gl_backend() == "osmesa"
    monkeypatch.setenv("MUJOCO_GL", "disable")
    monkeypatch.setattr(gl, "_CONTEXTS", {})
    with pytest.raises(RenderError, match="MUJOCO_GL=disable"):
        gl.gl_context(16, 16)


def test_render_cli_checks_the_variant_and_the_output(exp, tmp_path):
    with pytest.raises(ConfigError) as err:
        render_videos(exp, "4-DOKR", tmp_path, progress=None)
    assert "3-RRR" in str(err.value) and "1-DOKR path" in str(err.value)
    with pytest.raises(ConfigError, match="--variant"):
        render_videos(exp, None, tmp_path / "one.mp4", progress=None)


@needs_gl
def test_render_cli_one_variant_to_a_file(exp, tmp_path):
    from prrr.app.cli import main

    yaml_path = tmp_path / "clip.yaml"
    import yaml

    yaml_path.write_text(yaml.safe_dump(EXPERIMENT))
    out = tmp_path / "v" / "dokr.mp4"
    assert main(["render", str(yaml_path), "--variant", "1-DOKR path", "--out", str(out), "--quiet"]) == 0
    meta, frames = decode(out)
    assert frames.shape == (10, 300, 400, 3)
    assert main(["render", str(yaml_path), "--variant", "nope", "--quiet"]) == 2


@needs_gl
def test_render_progress_counts_up_and_writes_plain_lines_off_a_terminal(tmp_path, capsys):
    """``prrr render`` off a terminal: each stage started and finished once, its count reaching the total
    (the GA and exhaustive bars were stuck at 1), the video's stage written by the same progress class."""
    doc = {
        **EXPERIMENT,
        "variants": [
            {"name": "ga", "redundant_legs": [1], "optimizer": {"ga": {"generations": 40}}},
            {"name": "ex", "redundant_legs": [2], "optimizer": {"method": "exhaustive"}},
        ],
    }
    exp = parse_experiment(doc)
    bars = TqdmProgress()
    paths = render_videos(exp, None, tmp_path, progress=bars)
    bars.close()
    assert [p.name for p in paths] == ["ga.mp4", "ex.mp4"]
    err = capsys.readouterr().err
    assert "\r" not in err
    totals = {"ga": 40, "ex": exp.variants[1].optimizer.of("exhaustive").refine_rounds + 1, "video": 10}
    lines = err.splitlines()
    for name in ("ga", "ex"):
        for stage, total in ((name, totals[name]), (f"{name} video", 10)):
            assert lines.count(f"{stage}: started ({total} steps)") == 1, err
            assert sum(line.startswith(f"{stage}: finished ({total}/{total}) in ") for line in lines) == 1, err


# --------------------------------------------------------------------------------------------------
# The overlay: the load label clear of the mechanism, the MuJoCo column explained, the variant's colour
# --------------------------------------------------------------------------------------------------


def _segment_box_distance(p, q, box):
    """Distance [px] between the segment p-q and the rectangle box = (x0, y0, x1, y1) (0 when they meet),
    written out here: sampled finely along the segment, the distance of each sample to the rectangle."""
    x0, y0, x1, y1 = box
    t = np.linspace(0.0, 1.0, 2001)[:, None]
    pts = p + t * (q - p)
    dx = np.maximum(np.maximum(x0 - pts[:, 0], 0.0), pts[:, 0] - x1)
    dy = np.maximum(np.maximum(y0 - pts[:, 1], 0.0), pts[:, 1] - y1)
    return float(np.min(np.hypot(dx, dy)))


def _joints(manip, poses, rho):
    legs = inverse_kinematics(manip, poses, rho)
    return np.stack([legs.A, legs.B, legs.C], axis=1)  # (P, 3, 3, 2)


@pytest.fixture(scope="module")
def paper_line_variants():
    """The 3-RRR and a 2-DOKR along the paper's whole line (231 points), without MuJoCo."""
    doc = {
        "name": "line",
        "variants": [{"name": "3-RRR", "redundant_legs": []}, {"name": "2-DOKR", "redundant_legs": [1, 2]}],
        "optimizer": {"ga": {"generations": 30}},
    }
    exp = parse_experiment(doc)
    return [run_variant(exp, v) for v in exp.variants]


def test_load_label_is_clear_of_the_mechanism_at_every_frame(paper_line_variants):
    """At every point of the paper's line the load label's box keeps clear of every link, platform edge
    and rail (joints from inverse kinematics here) and lies inside the scene, left of the panel."""
    for res in paper_line_variants:
        manip = res.variant.manipulator
        fr = render.framing(manip, res.poses, 640, 480, arrow=0.12)
        q, pose, used = render.frame_qpos(res)
        ov = overlay.Overlay(res, fr, pose, used, 0.12)
        joints = _joints(manip, res.poses, res.rho)
        link = 0.008 * fr.scale  # half the width of the drawn links and joint discs [px]
        for k in range(len(res.poses)):
            box = ov.load_box(k, joints[k])
            assert box[0] >= 0 and box[1] >= 0 and box[2] <= 640 - fr.panel and box[3] <= 480, (res.variant.name, k)
            A, B, C = (own_pixels(fr.centre, fr.scale, 640, 480, j) for j in joints[k])
            segments = [(A[i], B[i]) for i in range(3)] + [(B[i], C[i]) for i in range(3)]
            segments += [(C[i], C[(i + 1) % 3]) for i in range(3)]
            for leg in manip.redundant_legs:
                lo, hi = manip.rail_limits[leg - 1]
                ends = manip.base_points[leg - 1] + np.outer([lo, hi], manip.rail_directions[leg - 1])
                segments.append(tuple(own_pixels(fr.centre, fr.scale, 640, 480, ends)))
            for p, s in segments:
                assert _segment_box_distance(p, s, box) > link, (res.variant.name, k, box)
            # ... and off the platform: no platform corner's triangle contains the box's centre.
            centre = np.array([0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])])
            e, r = [C[(i + 1) % 3] - C[i] for i in range(3)], [centre - C[i] for i in range(3)]
            cross = [e[i][0] * r[i][1] - e[i][1] * r[i][0] for i in range(3)]
            assert not (all(c > 0 for c in cross) or all(c < 0 for c in cross)), (res.variant.name, k)


def _off_line_replay(rrr, start=5, off=0.012):
    """A replay of the clip that follows the line to point ``start``, then runs ``off`` [m] below it."""
    from prrr.sim.model import qpos_from_ik

    manip = rrr.variant.manipulator
    reached = rrr.poses.copy()
    reached[start:, 1] -= off
    legs = inverse_kinematics(manip, reached, rrr.rho)
    q = qpos_from_ik(manip, legs, reached, rrr.rho)
    n = len(q)
    tau = np.full((n, 3), 7.0)
    track = np.hypot(*(reached[:, :2] - rrr.poses[:, :2]).T)
    rr = ReplayResult(
        reached, tau, np.zeros((n, 3)), q, q[:1], [], True, rrr.rho,
        np.ones(n, dtype=bool), np.ones(n, dtype=bool), np.zeros(n), track,
    )  # fmt: skip
    check = replay_check(manip, rr, rrr.poses, rrr.wrench, Thresholds(), 0.2)
    return rrr._replace(sim=SimChecks(replay=check)), reached


def test_panel_explains_the_mujoco_column_off_the_line(rrr):
    """Where the replay left the line, the panel stars the MuJoCo column and gives the statics of the pose
    MuJoCo reached (computed here by inverse kinematics and the statics at that pose)."""
    from prrr.core.statics import efforts

    res, reached = _off_line_replay(rrr)
    manip = res.variant.manipulator
    fr = render.framing(manip, res.poses, 640, 480, arrow=0.12)
    q, pose, used = render.frame_qpos(res)
    assert used.all()
    ov = overlay.Overlay(res, fr, pose, used, 0.12)
    there = efforts(manip, inverse_kinematics(manip, reached, res.rho), res.wrench).tau
    joints = _joints(manip, reached, res.rho)
    blank = np.full((480, 640, 3), 250, dtype=np.uint8)
    for k in range(len(res.poses)):
        note = ov.note(k)
        frame = ov.draw(blank, k, joints[k])
        y0 = int(ov.layout.y_note)
        band = frame[y0 : y0 + 4 * ov.layout.note_line, 640 - fr.panel :].astype(int)
        red = (band[..., 0] > 150) & (band[..., 1] < 90) & (band[..., 2] < 100)
        if k < 5:
            assert note == "" and not red.any(), (k, note)
            continue
        assert note.startswith("* MuJoCo at the pose reached, 12 mm off the line"), note
        for v in there[k]:
            assert f"{v:.2f}" in note, (k, v, note)
        assert red.sum() > 100, k  # the note is drawn, in red


def test_panel_and_path_have_the_variants_colour(rrr):
    """The swatch by the variant's name and the path so far are drawn in prrr.io.style's colour of
    the variant, the one the figures use."""
    from prrr.io.style import rgb, variant_colour

    for name in ("3-RRR", "my own variant"):
        res = rrr._replace(variant=rrr.variant.__class__(name, rrr.variant.manipulator, rrr.variant.optimizer))
        fr = render.framing(res.variant.manipulator, res.poses, 640, 480, arrow=0.12)
        q, pose, used = render.frame_qpos(res)
        ov = overlay.Overlay(res, fr, pose, used, 0.12)
        want = np.rint(255 * np.array(rgb(variant_colour(name))))
        frame = ov.draw(
            np.full((480, 640, 3), 250, dtype=np.uint8), 3, _joints(res.variant.manipulator, res.poses, res.rho)[3]
        )
        fs = view.font_size(480)
        sx, sy = int(ov.layout.x0 + 0.45 * fs), int(max(4, fs // 2) + 0.7 * fs)
        np.testing.assert_array_equal(frame[sy, sx], want)
        mid = np.rint(0.5 * (ov.shown.path_px[0] + ov.shown.path_px[1])).astype(int)  # the path's first step (regular)
        assert not ov.shown.near[:2].any()
        np.testing.assert_array_equal(frame[mid[1], mid[0]], want)


def test_sample_points_lie_on_their_segments_every_step_or_closer_ends_included():
    rng = np.random.default_rng(3)
    segments = rng.uniform(0.0, 300.0, (40, 2, 2))
    segments[7, 1] = segments[7, 0]  # a point (a segment of length 0)
    pts = labels.sample_segments(segments, step=2.0)
    start = 0
    for p, q in segments:
        length = float(np.hypot(*(q - p)))
        n = max(2, int(np.ceil(length / 2.0)) + 1)
        mine = pts[start : start + n]
        start += n
        assert np.allclose(mine[0], p, atol=1e-12) and np.allclose(mine[-1], q, atol=1e-12)
        gaps = np.hypot(*np.diff(mine, axis=0).T)
        assert np.all(gaps <= 2.0 + 1e-9) and np.allclose(gaps, length / (n - 1))
        cross = (mine[:, 0] - p[0]) * (q[1] - p[1]) - (mine[:, 1] - p[1]) * (q[0] - p[0])
        assert np.allclose(cross, 0.0, atol=1e-9 * max(1.0, length) ** 2)
    assert start == len(pts)
    assert labels.sample_segments(np.zeros((0, 2, 2))).shape == (0, 2)


def test_run_on_two_workers_goes_on_without_the_video_with_one_note(tmp_path):
    """Each worker renders its own variant's video; without GL the run still completes, noted once."""
    import os

    import yaml

    path = tmp_path / "clip.yaml"
    path.write_text(yaml.safe_dump({**EXPERIMENT, "mujoco": {"replay": False, "static_check": False}}))
    env = {**os.environ, "MUJOCO_GL": "disable", "MPLBACKEND": "Agg"}
    args = [sys.executable, "-m", "prrr.app.cli", "run", str(path), "--out", str(tmp_path / "out"), "--workers", "2"]
    proc = subprocess.run([*args, "--quiet"], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    files = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert "trajectory.csv" in files and not any(f.endswith(".mp4") for f in files)
    assert any(f.startswith("mujoco_") or f.startswith("fig") for f in files)
    notes = [line for line in proc.stderr.splitlines() if "video skipped" in line]
    assert len(notes) == 1 and "MUJOCO_GL=disable" in notes[0], proc.stderr


def test_timed_frames_are_the_nearest_samples_at_the_frames_times():
    from prrr.io.video.scene import MIN_TIMED_SECONDS, timed_frames

    rng = np.random.default_rng(4)
    for duration, fps in ((0.25, 30), (2.3, 30), (6.0, 10)):
        t = np.sort(np.concatenate([[0.0, duration], rng.uniform(0.0, duration, 57)]))
        idx, slow = timed_frames(t, fps)
        assert slow == max(1, int(np.ceil(MIN_TIMED_SECONDS / duration)))
        times = np.arange(len(idx)) / (fps * slow)
        assert times[-1] <= duration + 1e-12 < times[-1] + 1.0 / (fps * slow)
        brute = np.argmin(np.abs(t[None, :] - times[:, None]), axis=1)  # ties: the earlier sample
        np.testing.assert_array_equal(idx, brute)
        assert len(idx) / fps >= min(MIN_TIMED_SECONDS, duration * slow) - 1.0 / fps


@needs_gl
def test_a_timed_clip_shows_one_frame_per_frame_time(tmp_path):
    doc = {
        "name": "timed-clip",
        "trajectory": {"start": [0.30, 0.144], "end": [0.31, 0.144], "step": 0.001, "timing": {"duration": 0.5}},
        "variants": [{"name": "1-DOKR", "redundant_legs": [1], "optimizer": {"method": "path"}}],
    }
    exp = parse_experiment(doc)
    res = run_variant(exp, exp.variants[0], log=lambda _: None)
    meta, frames = decode(render.render_variant(res, tmp_path / "timed.mp4", SMALL, progress=None))
    assert len(frames) == 41  # 0.5 s shown in 4 s (slow motion ×8) at 10 frames per second, both ends


def test_a_fastest_traversal_plays_in_real_time_then_holds_its_last_frame():
    from prrr.io.video.scene import MIN_TIMED_SECONDS, timed_frames

    t = np.cumsum(np.r_[0.0, np.full(230, 0.34 / 230)])  # 0.34 s over 231 samples
    idx, slow = timed_frames(t, 30, real_time=True)
    assert slow == 1
    assert len(idx) == int(np.ceil(MIN_TIMED_SECONDS * 30))
    moving = int(np.floor(0.34 * 30)) + 1  # frames at 0, 1/30, ..., up to 0.34 s
    for j in range(moving):
        assert abs(t[idx[j]] - j / 30) <= 0.5 * 0.34 / 230 + 1e-12  # the sample nearest each frame's time
    assert np.all(idx[moving:] == 230)


def test_a_timed_panel_shows_the_efforts_with_inertia_and_mujocos_inverse_dynamics():
    """A moving machine's panel: the efforts with inertia (recomputed here by dynamic_efforts from the motion),
    MuJoCo's inverse dynamics at its states beside them, and the time of each sample."""
    from prrr.core.dynamics import dynamic_efforts

    doc = {
        "name": "timed-panel",
        "trajectory": {"start": [0.30, 0.144], "end": [0.31, 0.144], "step": 0.001, "timing": {"duration": 0.05}},
        "variants": [{"name": "1-DOKR", "redundant_legs": [1], "optimizer": {"method": "path"}}],
        "mujoco": {"static_check": False, "replay": False, "dynamics": True},
    }
    exp = parse_experiment(doc)
    res = run_variant(exp, exp.variants[0], mujoco=True, log=lambda _: None)
    manip, m, r = res.variant.manipulator, res.timed.motion, res.timed.rates
    mass = exp.inertia.model(manip)
    e = dynamic_efforts(manip, mass, res.poses, res.legs, m.twist, m.accel, r.rho_dot, r.rho_ddot, res.wrench)
    fr = render.framing(manip, res.poses, 640, 480, arrow=0.12)
    _, pose, used = render.frame_qpos(res)
    s = overlay.Overlay(res, fr, pose, used, 0.12).shown
    assert s.column == "inertia"
    np.testing.assert_allclose(s.tau, e.tau, rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(e.tau - res.efforts.tau)) > 1e-3  # the motion's inertia shows: not the statics
    np.testing.assert_allclose(s.mj_tau, e.tau, rtol=1e-6, atol=1e-9)  # MuJoCo agrees, independently
    np.testing.assert_array_equal(s.times, m.t)
    assert overlay.note(s, 3) == ""


def test_the_nearest_candidates_come_in_the_order_of_a_stable_sort():
    """:func:`labels._nearest` against ``np.argsort(kind="stable")``, with many ties and any k."""
    rng = np.random.default_rng(7)
    for n in (1, 5, 31, 32, 33, 500):
        for dist in (rng.integers(0, 6, n).astype(float), rng.random(n), np.zeros(n)):
            for k in (1, 2, 31, 32, 64):
                np.testing.assert_array_equal(labels._nearest(dist, k), np.argsort(dist, kind="stable")[:k])


def _label_box_sorting_all(size, obstacles, anchor, away, area, clearance):
    """:func:`labels.label_box` as first written: every candidate sorted, then batches taken in order."""
    w, h = size
    ax0, ay0, ax1, ay1 = area
    pts = labels.sample_segments(np.asarray(obstacles, dtype=float))
    step = max(2.0, 0.25 * h)
    xs = np.arange(ax0 + 0.5 * w, ax1 - 0.5 * w + 1e-9, step)
    ys = np.arange(ay0 + 0.5 * h, ay1 - 0.5 * h + 1e-9, step)
    X, Y = np.meshgrid(xs, ys)
    centres = np.stack([X.ravel(), Y.ravel()], axis=-1)
    want = np.asarray(anchor, dtype=float) + np.asarray(away, dtype=float) * (0.5 * np.hypot(w, h) + clearance)
    centres = centres[np.argsort(np.hypot(*(centres - want).T), kind="stable")]
    best, best_hits = centres[0], np.inf
    hw, hh = 0.5 * w + clearance, 0.5 * h + clearance
    for c in centres:
        hits = int(np.sum((np.abs(pts[:, 0] - c[0]) < hw) & (np.abs(pts[:, 1] - c[1]) < hh)))
        if hits < best_hits:
            best, best_hits = c, hits
        if best_hits == 0:
            break
    cx, cy = best
    return (float(cx - 0.5 * w), float(cy - 0.5 * h), float(cx + 0.5 * w), float(cy + 0.5 * h))


def test_a_label_box_is_the_one_a_full_sort_and_a_scan_of_every_candidate_give():
    """The batched search with its partial sort picks the box a plain scan in stable-sorted order picks,
    whether the preferred spot is clear, crowded (later batches) or nowhere clear (fewest hits)."""
    rng = np.random.default_rng(11)
    area = (2.0, 2.0, 200.0, 150.0)
    for n_segments in (0, 3, 30, 300):
        for _ in range(5):
            segments = rng.uniform(0.0, 200.0, (n_segments, 2, 2))
            anchor = rng.uniform(40.0, 160.0, 2)
            away = rng.normal(size=2)
            away /= np.hypot(*away)
            args = ((40.0, 12.0), segments, anchor, away, area, 4.0)
            assert labels.label_box(*args) == _label_box_sorting_all(*args)


@needs_gl
@pytest.mark.parametrize(("preset", "expect"), [(None, "0"), ("3", "3")])
def test_mesa_draws_on_the_calling_thread_unless_the_user_says_otherwise(preset, expect):
    """The first GL context sets ``LP_NUM_THREADS=0`` (a pool renders one video per core already), and leaves
    a value the user set alone; checked in a fresh process, as Mesa reads it once."""
    import os

    env = {k: v for k, v in os.environ.items() if k != "LP_NUM_THREADS"} | (
        {"LP_NUM_THREADS": preset} if preset else {}
    )
    code = "import os; from prrr.io.video import gl; gl.gl_context(16, 16); print(os.environ['LP_NUM_THREADS'])"
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == expect
