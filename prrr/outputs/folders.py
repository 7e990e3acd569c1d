"""Results folders on disk: written completely or not at all, and never over unrelated data."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from prrr.errors import PrrrError

__all__ = ["atomic_folder", "is_prrr_results"]


def is_prrr_results(folder: Path) -> bool:
    """Whether ``folder`` holds a complete earlier ``prrr run``: a ``summary.json`` that prrr wrote.

    Written last but for figures and videos, and only inside the temporary folder, ``summary.json``
    with prrr's version in it marks a folder that :func:`atomic_folder` renamed into place.
    """
    try:
        summary = json.loads((Path(folder) / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(summary, dict) and isinstance(summary.get("versions"), dict) and "prrr" in summary["versions"]


def _remove(path: Path) -> None:
    """Remove a folder tree, a file or a link, whichever ``path`` is; quietly if it is gone."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


@contextlib.contextmanager
def atomic_folder(target: Path, force: bool = False) -> Iterator[Path]:
    """Write a results folder completely or not at all.

    Yields a temporary folder beside ``target`` (``.<name>.XXXX.partial``); on success it replaces
    ``target`` by a rename, on any exception (KeyboardInterrupt included) it is removed and
    ``target`` is left as it was. An existing ``target`` is replaced only with ``force`` or when it
    holds a complete earlier prrr run (:func:`is_prrr_results`); this is checked before the body
    runs, so a refused run does no work.

    Raises:
        PrrrError: ``target`` exists, is not a complete prrr run and ``force`` is off.
    """
    target = Path(target)
    if (target.exists() or target.is_symlink()) and not force and not is_prrr_results(target):
        what = "a folder" if target.is_dir() else "a file"
        raise PrrrError(
            f"{target} exists and is {what}, not a complete prrr results folder; "
            "choose another --out or pass --force to replace it"
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".partial", dir=target.parent))
    try:
        yield tmp
        old = None
        if target.exists() or target.is_symlink():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent))
            old.rmdir()
            os.replace(target, old)
        try:
            os.replace(tmp, target)
        except BaseException:
            if old is not None:
                os.replace(old, target)
            raise
        if old is not None:
            _remove(old)
    except BaseException:
        _remove(tmp)
        raise
