"""``prrr models``: the MJCF files of the paper's manipulators, or of an experiment's variants."""

from __future__ import annotations

from pathlib import Path

from prrr.config.experiment import load_experiment
from prrr.io.names import slug
from prrr.sim.model import write_models, write_paper_models

__all__ = ["models", "models_command"]


def models(experiment: Path | None, out: Path | None) -> list[Path]:
    """Write the models and return their files.

    Args:
        experiment: an experiment file: its variants' models, with the home keyframe at its first pose
            (into ``models/<experiment name>/`` by default); None: the paper's four (into ``models/``).
        out: the folder for the ``.xml`` files, or None for the default.
    """
    if experiment is None:
        return write_paper_models(out or Path("models"))
    exp = load_experiment(experiment)
    return write_models(
        {slug(v.name): v.manipulator for v in exp.variants},
        out or Path("models") / exp.name,
        exp.poses()[0],
        exp.inertia,
    )


def models_command(experiment: Path | None, out: Path | None) -> None:
    """``prrr models``: prints each file written."""
    for path in models(experiment, out):
        print(path)
