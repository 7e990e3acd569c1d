"""The MuJoCo checks of one study variant: its analysis handed to :mod:`prrr.sim.checks`, as its file enables them.

A model that fails to compile, or a check that fails in MuJoCo, is recorded for that check
(``<check>_error``) and the other checks go on. Nothing is printed: :meth:`SimChecks.problems` says what
went wrong, and the study notes it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np

from prrr.config.experiment import Experiment
from prrr.core.dynamics import ActuatorEfforts, dynamic_efforts
from prrr.errors import SimulationError
from prrr.progress import Progress, stage
from prrr.sim.checks import (
    DynamicsCheck,
    ReplayCheck,
    SimChecks,
    StaticCheck,
    dynamics_check,
    replay_check,
    static_check,
)
from prrr.sim.replay import replay
from prrr.sim.timed import exact_states
from prrr.study.results import VariantAnalysis

__all__ = ["simulate_variant"]


def simulate_variant(exp: Experiment, analysis: VariantAnalysis, progress: Progress | None = None) -> SimChecks:
    """Run the MuJoCo checks that ``exp.mujoco`` enables for one variant's ``analysis``, in
    :data:`prrr.sim.checks.CHECKS` order.

    Args:
        exp: the experiment (its ``mujoco`` section and thresholds).
        analysis: the variant's analysis along the trajectory, what the checks compare with.
        progress: ``progress(label, done, total)`` (the replay's stage is ``<variant> replay``), or None.
    """
    spec = exp.mujoco
    static, static_error = _attempt(spec.static_check, _static, exp, analysis, progress)
    rp, replay_error = _attempt(spec.replay, _replay, exp, analysis, progress)
    # Under time_optimal a variant without a traversal has no motion to judge: its summary says where it stops.
    moves = analysis.timed is not None
    dynamics, dynamics_error = _attempt(spec.dynamics and moves, _dynamics, exp, analysis, progress)
    return SimChecks(
        static=static,
        replay=rp,
        dynamics=dynamics,
        static_error=static_error,
        replay_error=replay_error,
        dynamics_error=dynamics_error,
    )


_T = TypeVar("_T")


def _attempt(
    enabled: bool,
    check: Callable[[Experiment, VariantAnalysis, Progress | None], _T],
    exp: Experiment,
    analysis: VariantAnalysis,
    progress: Progress | None,
) -> tuple[_T | None, str | None]:
    """(result, None) of one enabled check, (None, its message) when it failed in MuJoCo, (None, None) when off."""
    if not enabled:
        return None, None
    try:
        return check(exp, analysis, progress), None
    except SimulationError as exc:
        return None, str(exc)


def _static(exp: Experiment, a: VariantAnalysis, progress: Progress | None = None) -> StaticCheck:
    return static_check(a.variant.manipulator, a.poses, a.rho, a.wrench, a.efforts, exp.inertia)


def _replay(exp: Experiment, a: VariantAnalysis, progress: Progress | None = None) -> ReplayCheck:
    manip = a.variant.manipulator
    settings = exp.mujoco.replay_settings
    wrench = np.broadcast_to(a.wrench, a.poses.shape)
    rr = replay(
        manip,
        a.poses,
        a.rho,
        wrench,
        settings,
        progress=stage(progress, f"{a.variant.name} replay"),
        inertia=exp.inertia,
    )
    length = a.variant.optimizer.characteristic_length
    return replay_check(manip, rr, a.poses, a.wrench, exp.thresholds, length, settings.track_tol)


def _dynamics(exp: Experiment, a: VariantAnalysis, progress: Progress | None = None) -> DynamicsCheck:
    moving = a.timed
    if moving is None:
        raise ValueError("the MuJoCo dynamics check needs a timed trajectory (the parser refuses one without)")
    manip, m, r = a.variant.manipulator, moving.motion, moving.rates
    states = exact_states(manip, a.poses, m.twist, m.accel, a.rho, r.rho_dot, r.rho_ddot)
    analytic = ActuatorEfforts(moving.efforts.tau, moving.efforts.force)
    arriving = None
    fast = a.fastest
    if fast is not None and fast.accel_in is not None and fast.rho_ddot_in is not None:
        mass = exp.inertia.model(manip)
        e = dynamic_efforts(manip, mass, a.poses, a.legs, m.twist, fast.accel_in, r.rho_dot, fast.rho_ddot_in, a.wrench)
        arriving = ActuatorEfforts(e.tau, e.force)
    return dynamics_check(
        manip, exp.inertia, a.poses, a.rho, a.wrench, m.t, states, analytic, a.efforts, a.singular, arriving=arriving
    )
