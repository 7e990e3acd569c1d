"""prrr: analysis and physics-validated simulation of 3-RRR and 3-PRRR planar parallel manipulators.

The pipeline reads top to bottom: :mod:`prrr.geometry` (the description) → :mod:`prrr.kinematics`
(IK/FK) → :mod:`prrr.jacobians` → :mod:`prrr.singularity` → :mod:`prrr.statics` (efforts) →
:mod:`prrr.objective` (Eq. 15) → :mod:`prrr.optim` (rail positions) → :mod:`prrr.sim` (MuJoCo) →
:mod:`prrr.pipeline` and the outputs.
"""

from prrr.errors import ConfigError, PrrrError, RenderError, SimulationError, SingularPose, UnreachablePose
from prrr.geometry import DEFAULT_WORKING_MODE, WORKING_MODES, Manipulator
from prrr.jacobians import Jacobians, jacobians
from prrr.kinematics import LegSolution, forward_kinematics, inverse_kinematics, inverse_kinematics_one
from prrr.objective import objective_of, objective_values
from prrr.singularity import Indicators, Thresholds, indicators
from prrr.statics import Efforts, efforts

__version__ = "0.1.0"

__all__ = [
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
