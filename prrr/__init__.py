"""prrr: analysis and physics-validated simulation of 3-RRR and 3-PRRR planar parallel manipulators.

Whole studies, as the ``prrr`` commands run them (:mod:`prrr.api`, imported when first used, so that
``import prrr`` stays light):

- ``prrr.load_experiment(path or mapping, base_dir=None)``: an experiment file, or a mapping of its keys,
  checked (a relative ``trajectory.file`` of a mapping is read from ``base_dir``, else the working directory);
- ``prrr.run_study(experiment, mujoco=True, workers=1, progress=False)``: every variant (``prrr run``),
  a :class:`prrr.api.Study`: ``.variant("2-DOKR")``, ``.to_frame()`` (pandas), ``.write(folder)`` (the files
  of ``prrr run``, byte for byte);
- ``prrr.map_workspace(experiment, out=None, ...)``: the maps of ``prrr workspace``;
- ``prrr.load_sweep(path or mapping)``, ``prrr.run_sweep(sweep, out, workers=1, dask=None, ...)``: the
  designs of ``prrr sweep``.

The analysis of one manipulator, batch first (poses of shape (..., 3): x [m], y [m], φ [rad]):
:class:`Manipulator`, :func:`inverse_kinematics`, :func:`forward_kinematics`, :func:`jacobians`,
:func:`indicators`, :func:`efforts`, :func:`objective_of`, :func:`objective_values`.

The pipeline reads top to bottom: :mod:`prrr.core.geometry` (the description) → :mod:`prrr.core.kinematics`
(IK/FK) → :mod:`prrr.core.jacobians` → :mod:`prrr.core.singularity` → :mod:`prrr.core.statics` (efforts) →
:mod:`prrr.core.objective` (Eq. 15) → :mod:`prrr.optim` (rail positions) → :mod:`prrr.sim` (MuJoCo) →
:mod:`prrr.study` (a variant, a study) → :mod:`prrr.io` (the outputs) → :mod:`prrr.app` (the commands).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from prrr._version import __version__
from prrr.core.geometry import DEFAULT_WORKING_MODE, WORKING_MODES, Manipulator
from prrr.core.jacobians import Jacobians, jacobians
from prrr.core.kinematics import LegSolution, forward_kinematics, inverse_kinematics, inverse_kinematics_one
from prrr.core.objective import objective_of, objective_values
from prrr.core.singularity import Indicators, Thresholds, indicators
from prrr.core.statics import Efforts, efforts
from prrr.errors import ConfigError, PrrrError, RenderError, SimulationError, SingularPose, UnreachablePose

if TYPE_CHECKING:
    from prrr.api import Study, load_experiment, load_sweep, map_workspace, run_study, run_sweep

#: The names of :mod:`prrr.api` that ``prrr`` gives, imported on first use (the API imports the outputs:
#: matplotlib, MuJoCo's renderer).
_API = ("Study", "load_experiment", "load_sweep", "map_workspace", "run_study", "run_sweep")

__all__ = [
    "Study",
    "load_experiment",
    "load_sweep",
    "map_workspace",
    "run_study",
    "run_sweep",
    "ConfigError",
    "DEFAULT_WORKING_MODE",
    "Efforts",
    "Indicators",
    "Jacobians",
    "LegSolution",
    "Manipulator",
    "PrrrError",
    "RenderError",
    "SimulationError",
    "SingularPose",
    "Thresholds",
    "UnreachablePose",
    "WORKING_MODES",
    "__version__",
    "efforts",
    "forward_kinematics",
    "indicators",
    "inverse_kinematics",
    "inverse_kinematics_one",
    "jacobians",
    "objective_of",
    "objective_values",
]


def __getattr__(name: str) -> Any:
    """The names of :mod:`prrr.api`, imported when first asked for."""
    if name in _API:
        from prrr import api

        return getattr(api, name)
    raise AttributeError(f"module 'prrr' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_API})
