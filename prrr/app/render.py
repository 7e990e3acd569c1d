"""``prrr render``: the MuJoCo replay of one variant, or of every variant, to MP4 files.

Where the videos go is checked before any work (:func:`video_targets`): an ``.mp4`` file for one
variant, or a folder for one ``<variant>.mp4`` each; an MP4 that exists is replaced only with ``--force``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from prrr.app.console import Interrupted, default_experiment, note
from prrr.app.progress import TqdmProgress
from prrr.config.experiment import Experiment, Variant, load_experiment
from prrr.errors import ConfigError
from prrr.io.names import slug
from prrr.io.video import gl_backend, render_variant
from prrr.progress import Progress
from prrr.study.variant import Log, run_variant

__all__ = ["video_targets", "render_videos", "render_command"]


def video_targets(exp: Experiment, variant: str | None, out: Path | None, force: bool) -> list[tuple[Variant, Path]]:
    """The variants to render and the MP4 file of each, as ``--variant``, ``--out`` and ``--force`` say.

    Raises:
        ConfigError: unknown variant (the message lists the valid names), an ``.mp4`` file for
            several variants, a file name with another suffix (e.g. ``.avi``), an MP4 that exists
            (without ``force``), or a target that is a folder or a link.
    """
    names = [v.name for v in exp.variants]
    if variant is not None and variant not in names:
        raise ConfigError(f"unknown variant {variant!r}; the variants of {exp.name} are: {', '.join(names)}")
    chosen = [v for v in exp.variants if variant is None or v.name == variant]
    out = Path("results") / exp.name if out is None else Path(out)
    if out.suffix and out.suffix.lower() != ".mp4" and not out.is_dir():
        raise ConfigError(
            f"--out {out}: a video is written as MP4, so expected a file name ending in .mp4, "
            "or a folder (a path without a suffix) for one <variant>.mp4 per variant"
        )
    if out.suffix.lower() == ".mp4" and not out.is_dir():
        if len(chosen) != 1:
            raise ConfigError(
                f"--out {out} is one MP4 file but {len(chosen)} variants would be rendered; "
                f"pick one with --variant ({', '.join(names)}) or give a folder"
            )
        targets = [out]
    else:
        targets = [out / f"{slug(v.name)}.mp4" for v in chosen]
    for target in targets:
        if target.is_symlink() or target.is_dir():
            raise ConfigError(f"{target} exists and is {'a link' if target.is_symlink() else 'a folder'}, not an MP4")
    existing = [str(t) for t in targets if t.exists()]
    if existing and not force:
        raise ConfigError(
            f"{', '.join(existing)} exist{'s' if len(existing) == 1 else ''}; pass --force to overwrite, "
            "or choose another --out"
        )
    return list(zip(chosen, targets, strict=True))


def render_videos(
    exp: Experiment,
    variant: str | None,
    out: Path | None,
    progress: Progress | None = None,
    force: bool = False,
    log: Log | None = None,
) -> list[Path]:
    """Run the chosen variant(s) and their MuJoCo replay, and render them.

    Args:
        exp: the experiment.
        variant: a variant name, or None for every variant.
        out: an ``.mp4`` file (one variant only), or a folder (a path without a suffix, or an existing
            folder) that gets ``<variant>.mp4`` for each; None is ``results/<exp.name>/``.
        progress: ``progress(label, done, total)`` of each variant's optimiser, replay and video, or None.
        force: overwrite MP4 files that exist (without it they are refused, before any work).
        log: where the variants' notes go (MuJoCo problems); default stderr.

    Returns:
        The MP4 files written.

    Raises:
        ConfigError: see :func:`video_targets`.
        RenderError: no GL backend could start.
    """
    paths: list[Path] = []
    _render(exp, variant, out, progress, force, log, paths)
    return paths


def _render(
    exp: Experiment,
    variant: str | None,
    out: Path | None,
    progress: Progress | None,
    force: bool,
    log: Log | None,
    written: list[Path],
) -> None:
    """:func:`render_videos`, each MP4 appended to ``written`` once it is whole (for an interrupted run to
    say which are)."""
    targets = video_targets(exp, variant, out, force)
    sim_exp = dataclasses.replace(
        exp, mujoco=dataclasses.replace(exp.mujoco, static_check=False, replay=True, dynamics=False)
    )
    gl_backend()
    for v, target in targets:
        res = run_variant(sim_exp, v, progress, mujoco=True, log=log)
        written.append(render_variant(res, target, exp.video, progress, exp.inertia))


def render_command(path: Path | None, variant: str | None, out: Path | None, quiet: bool, force: bool) -> None:
    """``prrr render``: prints each MP4 file written.

    Raises:
        Interrupted: a signal; the MP4 files finished before it are whole, the one being written is removed.
    """
    exp = load_experiment(path or default_experiment())
    for message in exp.notes:
        note(message)
    written: list[Path] = []
    try:
        with TqdmProgress() as bars:
            _render(exp, variant, out, None if quiet else bars, force, bars.write, written)
    except KeyboardInterrupt as exc:
        kept = f"{len(written)} video{'' if len(written) == 1 else 's'} written ({', '.join(map(str, written))})"
        raise Interrupted(exc, f"{kept if written else 'no video written'}, none half-written") from None
    for file in written:
        print(file)
