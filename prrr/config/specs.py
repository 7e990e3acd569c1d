"""The frozen dataclasses of an experiment: what a checked experiment file becomes.

Each checks its own fields in ``__post_init__`` (:mod:`prrr.core.validate`), raising a
:class:`~prrr.errors.ConfigError` that names the field, which the parser (:mod:`prrr.config.parser`)
prefixes with the file and key path. The optimiser's settings are the registry's
(:data:`prrr.optim.OPTIMISERS`): :class:`OptimizerSpec` holds those of every registered method.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prrr.config.workspace import WorkspaceSpec
from prrr.core import paper
from prrr.core.constraints import Constraints
from prrr.core.geometry import Manipulator
from prrr.core.inertia import MassDescription
from prrr.core.objective import OBJECTIVES
from prrr.core.singularity import Thresholds
from prrr.core.timing import Motion, Timing, motion
from prrr.core.trajectory import Trajectory
from prrr.core.validate import Context, boolean, choice, integer, number, number_list, plain, show
from prrr.optim import OPTIMISERS, Optimiser
from prrr.sim.settings import DynamicsSettings, ReplaySettings

__all__ = ["Load", "OptimizerSpec", "Variant", "MujocoSpec", "VideoSpec", "Experiment", "METHODS", "CAMERAS"]

#: The optimisation methods: the keys of :data:`prrr.optim.OPTIMISERS`.
METHODS = tuple(OPTIMISERS)
#: The cameras of a video (:attr:`VideoSpec.camera`).
CAMERAS = ("top",)
#: Relative key paths of the dataclasses' own fields (see :class:`prrr.core.validate.Context`).
_FIELD = Context()


@dataclass(frozen=True)
class Load:
    """The load applied to the platform: a force of fixed magnitude and a moment.

    Attributes:
        force: magnitude [N].
        direction: ``against_motion`` (against the local direction of travel) or a vector (ux, uy): any
            non-zero vector, stored normalised to unit length (a file's loader notes the change, see
            :func:`parse_experiment`).
        moment: moment about z [N·m], counter-clockwise positive.
    """

    force: float = paper.FORCE
    direction: str | tuple[float, float] = paper.LOAD_DIRECTION
    moment: float = paper.MOMENT

    def __post_init__(self) -> None:
        if isinstance(plain(self.force), list | tuple):  # a force vector: its direction has a key of its own
            raise _FIELD.at("force").error(
                f"expected a number, the force's magnitude [N] (its direction is load.direction: "
                f"{paper.LOAD_DIRECTION!r} or a vector [ux, uy]), got {show(plain(self.force))}"
            )
        force = number(_FIELD.at("force"), self.force, low=0.0)
        moment = number(_FIELD.at("moment"), self.moment)
        direction = plain(self.direction)
        where = _FIELD.at("direction")
        if isinstance(direction, str):
            direction = choice(where, direction, [paper.LOAD_DIRECTION], or_else="a vector [ux, uy]")
        elif not isinstance(direction, list | tuple):
            raise where.error(f"expected {paper.LOAD_DIRECTION!r} or a vector [ux, uy], got {show(direction)}")
        else:
            ux, uy = number_list(where, direction, 2)
            length = math.hypot(ux, uy)
            if not 0.0 < length < math.inf:
                raise where.error(f"expected a non-zero vector [ux, uy] (the direction of the force), got {[ux, uy]}")
            direction = (ux, uy) if length == 1.0 else (ux / length, uy / length)
        for name, value in (("force", force), ("direction", direction), ("moment", moment)):
            object.__setattr__(self, name, value)

    def wrench(self, trajectory: Trajectory) -> np.ndarray:
        """The applied wrench [F_x, F_y, M_z] [N, N, N·m] along ``trajectory``.

        ``against_motion`` is against the local direction of travel at each point
        (:attr:`Trajectory.samples`). Shape (3,) where the wrench is the same at every point (a fixed
        direction, or against the motion along a straight path), else (P, 3).
        """
        if self.direction == paper.LOAD_DIRECTION:
            u = -trajectory.samples.tangents if self.force else np.zeros((trajectory.count, 2))
        else:
            u = np.array(self.direction)[None, :]
        w = np.column_stack([self.force * u[:, 0], self.force * u[:, 1], np.full(len(u), self.moment)])
        return w[0] if np.all(w == w[0]) else w


def _default_settings() -> dict[str, object]:
    return {name: entry.default for name, entry in OPTIMISERS.items()}


@dataclass(frozen=True)
class OptimizerSpec:
    """How the redundant rail positions are chosen.

    Attributes:
        method: a method of :data:`prrr.optim.OPTIMISERS` (:data:`METHODS`): ``ga`` (the paper's binary
            GA, per point), ``exhaustive`` (lattice + local refinement, per point) or ``path``
            (path-continuous dynamic programming with a rail-step bound).
        objective: ``revolute`` (Σ τ_i²), ``all`` (adds L²·Σ f_i²) or ``peak`` (max_i |τ_i|).
        characteristic_length: L [m] for ``all``.
        seed: seed of the ``numpy.random.Generator`` for the GA.
        methods: the settings of every registered method (``optimizer.<name>:`` in the experiment file),
            by name, in the registry's order: the entry's settings dataclass, its default where not given.
            Read-only; :attr:`settings` is the chosen method's, :meth:`of` any method's.
    """

    method: str = "ga"
    objective: str = "revolute"
    characteristic_length: float = 0.2
    seed: int = 0
    methods: Mapping[str, object] = field(default_factory=_default_settings)

    def __post_init__(self) -> None:
        choice(_FIELD.at("method"), self.method, METHODS)
        choice(_FIELD.at("objective"), self.objective, OBJECTIVES)
        length = number(_FIELD.at("characteristic_length"), self.characteristic_length, low=0.0, strict_low=True)
        object.__setattr__(self, "characteristic_length", length)
        object.__setattr__(self, "seed", integer(_FIELD.at("seed"), self.seed, low=0))
        for name, settings in self.methods.items():
            if name not in OPTIMISERS:
                raise TypeError(f"no optimiser {name!r} to take settings, expected one of {METHODS}")
            if not isinstance(settings, OPTIMISERS[name].settings):
                raise TypeError(
                    f"the settings of {name!r} must be a {OPTIMISERS[name].settings.__name__}, "
                    f"got {type(settings).__name__}"
                )
        methods = {name: self.methods.get(name, entry.default) for name, entry in OPTIMISERS.items()}
        object.__setattr__(self, "methods", methods)

    @property
    def entry(self) -> Optimiser[Any]:
        """The chosen method's registry entry."""
        return OPTIMISERS[self.method]

    @property
    def settings(self) -> object:
        """The chosen method's settings (an instance of ``entry.settings``)."""
        return self.methods[self.method]

    def of(self, name: str) -> object:
        """The settings of method ``name`` (used or not)."""
        return self.methods[name]

    def with_settings(self, **settings: object) -> OptimizerSpec:
        """This spec with the settings of the methods named as keywords replaced (``with_settings(ga=...)``)."""
        return dataclasses.replace(self, methods={**self.methods, **settings})

    @property
    def rail_step(self) -> float:
        """The largest rail step between consecutive points [m] that a rail follows in the chosen method's
        schedules (:meth:`prrr.optim.Optimiser.followed_step`): a larger one is a jump."""
        return self.entry.followed_step(self.settings)


@dataclass(frozen=True)
class Variant:
    """One manipulator of the comparison: which legs are redundant, and how its rails are optimised."""

    name: str
    manipulator: Manipulator
    optimizer: OptimizerSpec
    constraints: Constraints = field(default_factory=Constraints)


@dataclass(frozen=True)
class MujocoSpec:
    """Which MuJoCo checks run (see :mod:`prrr.sim.checks`), and their settings (:mod:`prrr.sim.settings`)."""

    static_check: bool = True
    replay: bool = True
    dynamics: bool = False
    replay_settings: ReplaySettings = field(default_factory=ReplaySettings)
    dynamics_settings: DynamicsSettings = field(default_factory=DynamicsSettings)


@dataclass(frozen=True)
class VideoSpec:
    """Offline video of the replay, one MP4 per variant.

    Attributes:
        enabled: write videos during ``prrr run``.
        width, height: frame size [px].
        fps: frames per second of the MP4.
        stride: trajectory points per frame (1 = every point).
        camera: ``top`` (orthographic top view framing the base).
    """

    enabled: bool = True
    width: int = 640
    height: int = 480
    fps: int = 30
    stride: int = 1
    camera: str = "top"

    def __post_init__(self) -> None:
        boolean(_FIELD.at("enabled"), self.enabled)
        for name, low, high in (("width", 16, 4096), ("height", 16, 4096), ("fps", 1, 240), ("stride", 1, None)):
            object.__setattr__(self, name, integer(_FIELD.at(name), getattr(self, name), low=low, high=high))
        choice(_FIELD.at("camera"), self.camera, CAMERAS)


@dataclass(frozen=True)
class Experiment:
    """A whole experiment file, checked.

    ``notes`` are one-line remarks about a valid but unusual set-up (e.g. a zero load), found by
    :func:`check_feasible`; the CLI prints them on stderr as ``prrr: note: ...``. ``inertia`` is the
    machine's masses (``manipulator.inertia``), the same for every variant (they share the bodies) and
    for every MuJoCo model of the experiment.
    """

    name: str
    manipulator: Manipulator
    trajectory: Trajectory
    load: Load
    variants: tuple[Variant, ...]
    optimizer: OptimizerSpec
    thresholds: Thresholds
    mujoco: MujocoSpec
    video: VideoSpec
    constraints: Constraints = field(default_factory=Constraints)
    timing: Timing | None = None
    inertia: MassDescription = field(default_factory=MassDescription)
    source: str = "<memory>"
    raw: Any = None
    notes: tuple[str, ...] = ()
    workspace: WorkspaceSpec | None = None

    def poses(self) -> np.ndarray:
        """Trajectory poses, shape (P, 3)."""
        return self.trajectory.poses()

    def motion(self) -> Motion | None:
        """The platform's motion at the trajectory's samples (:func:`prrr.core.timing.motion`, L the platform's
        size R), or None where the trajectory is not timed or its motion is each variant's fastest
        (``time_optimal``: :mod:`prrr.study.fastest`)."""
        if self.timing is None or self.timing.optimal:
            return None
        return motion(self.trajectory, self.timing, self.manipulator.platform_radius)

    def wrench(self) -> np.ndarray:
        """Applied wrench, shape (3,) or, where it changes along the path, (P, 3) (:meth:`Load.wrench`)."""
        return self.load.wrench(self.trajectory)
