"""The one exception root of prrr and its specific subclasses."""

from __future__ import annotations

__all__ = [
    "PrrrError",
    "ConfigError",
    "UnreachableTrajectory",
    "UnreachablePose",
    "SingularPose",
    "SimulationError",
    "RenderError",
]


class PrrrError(Exception):
    """Root of every error prrr raises on purpose."""


class ConfigError(PrrrError, ValueError):
    """A description, setting or experiment file is invalid.

    The message names what was given and what was expected; for experiment files it also names the
    file and the key path (``manipulator.rail_limits[1]``).

    Attributes:
        key: for an error raised by a dataclass's check of its own field, that field's key path
            (``rail_limits[1]``), so that a loader can name its file and the full key path; else None.
        reason: the message without file and key path.
    """

    def __init__(self, message: str, *, key: str | None = None, reason: str | None = None):
        super().__init__(message)
        self.key = key
        self.reason = message if reason is None else reason


class UnreachableTrajectory(ConfigError):
    """An experiment's trajectory has points that a variant cannot reach for any rail position in its box.

    A :class:`ConfigError` like any other refused experiment; a sweep may skip such a design instead.
    """


class UnreachablePose(PrrrError, ValueError):
    """A platform pose cannot be reached by one of the legs.

    Attributes:
        leg: 1-based index of the leg that fails.
        distance: distance |A_i C_i| [m] that the leg would have to span.
        reach: the interval [|l1 - l2|, l1 + l2] [m] it can span.
    """

    def __init__(self, message: str, leg: int, distance: float, reach: tuple[float, float]):
        super().__init__(message)
        self.leg = leg
        self.distance = distance
        self.reach = reach


class SingularPose(PrrrError, ArithmeticError):
    """A pose lies exactly on a singularity, where the statics has no finite answer."""


class SimulationError(PrrrError, RuntimeError):
    """MuJoCo failed to compile a model, or a simulation went unstable."""


class RenderError(PrrrError, RuntimeError):
    """No OpenGL backend could be started for offscreen rendering."""
