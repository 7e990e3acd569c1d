"""The OpenGL backend and context of the offscreen renderer.

MuJoCo's Python package picks its OpenGL backend from ``MUJOCO_GL`` once, when ``mujoco`` is first
imported (``mujoco.gl_context``), and :class:`mujoco.Renderer` always uses that one; by the time a video
is rendered the simulation modules have long imported ``mujoco``, so setting the variable then changes
nothing. This module therefore chooses the backend itself: ``MUJOCO_GL`` if the user set it, else ``egl``
(which it also writes into the environment), and creates that backend's ``GLContext`` directly
(``mujoco.egl`` / ``mujoco.osmesa`` / ``mujoco.glfw``); :mod:`prrr.io.video.scene` drives MuJoCo's
renderer on it. EGL runs on a GPU and, through Mesa's software rasteriser (llvmpipe), on a machine without
one. If no context can be made, :class:`prrr.errors.RenderError` says so in one line with the Debian
packages to install.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Protocol

from prrr.errors import RenderError

__all__ = ["GL_PACKAGES", "GLContext", "gl_backend", "gl_context", "unavailable"]

#: Debian packages that provide EGL with Mesa's software and hardware drivers.
GL_PACKAGES = ("libegl1", "libegl-mesa0", "libgl1-mesa-dri")

_OFF = ("disable", "disabled", "off", "false", "0")
_GLFW = ("glfw", "glx", "enable", "enabled", "on", "true", "1")


class GLContext(Protocol):
    """What the renderer needs of a backend's context (``mujoco.egl.GLContext`` and the others)."""

    def make_current(self) -> None: ...

    def free(self) -> None: ...


#: One context per backend and process, made on first use and reused by every video.
_CONTEXTS: dict[str, GLContext] = {}
#: Mesa's software rasteriser (llvmpipe) draws on the calling thread unless the user sets LP_NUM_THREADS: a
#: pool renders one video per core already, and on 2 cores llvmpipe's own threads only added their
#: synchronisation (a video's CPU time about 8 % lower without them, and its wall time too; the same bytes).
_LLVMPIPE_THREADS = ("LP_NUM_THREADS", "0")


def gl_backend() -> str:
    """The GL backend to use: ``MUJOCO_GL`` if set, else ``egl`` (written into the environment)."""
    backend = os.environ.get("MUJOCO_GL", "").strip().lower()
    if not backend:
        backend = "egl"
        os.environ["MUJOCO_GL"] = backend
    return backend


def _context_class(backend: str) -> Callable[[int, int], GLContext]:
    """The ``GLContext`` class of a backend (imports its module, which may fail)."""
    if backend in _OFF:
        raise RenderError(f"rendering is turned off by MUJOCO_GL={backend}")
    if backend == "egl":
        from mujoco.egl import GLContext as Egl

        return Egl
    if backend == "osmesa":
        from mujoco.osmesa import GLContext as OsMesa

        return OsMesa
    if backend in _GLFW:
        from mujoco.glfw import GLContext as Glfw

        return Glfw
    raise RenderError(f"unknown MUJOCO_GL={backend!r}; expected egl, osmesa or glfw")


def unavailable(backend: str, exc: BaseException) -> RenderError:
    """The one-line error for a backend that cannot render (``exc``: why), naming the packages to install."""
    text = " ".join(str(exc).split())
    detail = f"{type(exc).__name__}: {text.split('. ')[0].rstrip('.')[:200]}"
    return RenderError(
        f"no OpenGL backend could start for offscreen rendering (MUJOCO_GL={backend}; {detail}); "
        f"install EGL with `apt-get install {' '.join(GL_PACKAGES)}`"
    )


def gl_context(width: int, height: int) -> GLContext:
    """A current GL context of the chosen backend, created once per process and reused.

    Raises:
        RenderError: the backend is turned off, unknown, or cannot start.
    """
    backend = gl_backend()
    ctx = _CONTEXTS.get(backend)
    if ctx is None:
        os.environ.setdefault(*_LLVMPIPE_THREADS)  # read by Mesa when the display is made, below
        try:
            ctx = _context_class(backend)(width, height)
        except RenderError:
            raise
        except Exception as exc:  # noqa: BLE001 - any failure here means: no usable GL
            raise unavailable(backend, exc) from exc
        _CONTEXTS[backend] = ctx
    try:
        ctx.make_current()
    except Exception as exc:  # noqa: BLE001
        _CONTEXTS.pop(backend, None)
        raise unavailable(backend, exc) from exc
    return ctx
