"""The MP4 writer: H.264 through the ffmpeg binary that imageio-ffmpeg ships (no system encoder needed)."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import imageio_ffmpeg
import numpy as np

__all__ = ["mp4_writer"]

#: x264 settings: quick, visually lossless for flat drawings, one thread and no timestamps in the file, so
#: that the same frames give the same bytes on every machine.
_X264 = ["-preset", "veryfast", "-crf", "20", "-threads", "1", "-fflags", "+bitexact"]


@contextmanager
def mp4_writer(path: Path, width: int, height: int, fps: float) -> Iterator[Callable[[np.ndarray], None]]:
    """An H.264 MP4 (yuv420p) of ``width`` × ``height`` [px] at ``fps`` being written to ``path``.

    Yields ``write(frame)``, a frame being an RGB image of shape (height, width, 3) uint8 (both sizes even,
    as yuv420p needs). The frames go to a temporary file beside ``path`` (its folder is created), renamed to
    ``path`` when the block ends without an error; otherwise nothing is left.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.part.mp4")
    writer = imageio_ffmpeg.write_frames(
        str(tmp),
        (width, height),
        fps=fps,
        codec="libx264",
        pix_fmt_in="rgb24",
        pix_fmt_out="yuv420p",
        quality=None,
        macro_block_size=2,
        # quiet: its own lines would reach the terminal past prrr's one-line errors (an interrupted run
        # removes the folder of a video a worker is starting); a failure still raises, and is reported.
        ffmpeg_log_level="quiet",
        output_params=_X264,
    )
    try:
        writer.send(None)
        yield lambda frame: writer.send(np.ascontiguousarray(frame))
        writer.close()
        os.replace(tmp, path)
    finally:
        writer.close()
        if tmp.exists():
            tmp.unlink()
