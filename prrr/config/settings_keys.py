"""The settings dataclasses' fields as the file schema (:mod:`prrr.config.schema`) states them.

For every settings dataclass a section of the experiment file becomes (an optimiser's, the constraints, the
singularity thresholds, the MuJoCo checks, the video), each field's type with the bounds and choices its
``__post_init__`` checks, its unit and a one-line meaning. Defaults are not here: they are the dataclasses' own
(or the registry entry's), read by the schema. A field not described here is read from its annotation and its
class's docstring; tests/test_schema.py keeps these bounds those the dataclasses check.
"""

from __future__ import annotations

from prrr.config import specs
from prrr.config.types import POSITIVE, Bool, Choice, Int, Key, Num, Ref, Union, Vec, desc
from prrr.core.constraints import Constraints
from prrr.core.inertia import Material
from prrr.core.singularity import Thresholds
from prrr.optim import dynamic, exhaustive, ga, path
from prrr.sim.settings import DynamicsSettings, ReplaySettings

__all__ = ["FIELDS", "RULES"]

_PER_LEG = Vec(("leg 1", "leg 2", "leg 3"), POSITIVE)

# The settings dataclasses' fields: types with their bounds and choices, units, meanings (the defaults are
# the dataclasses' own). A field not described here is read from its annotation and docstring.
FIELDS: dict[type, tuple[Key, ...]] = {
    ga.GASettings: (
        desc("bits", Int(1, 52), "bits per rail of the binary coding"),
        desc("population", Int(2), "individuals per trajectory point"),
        desc("generations", Int(0), "generation cap"),
        desc("crossover_rate", Num(0.0, 1.0), "probability that a parent pair is crossed"),
        desc("mutation_rate", Num(0.0, 1.0), "probability of flipping each bit; null: 1/(k·bits) for k rails"),
        desc("elite", Int(0), "best strings copied unchanged each generation (fewer than population)"),
        desc("tolerance", Num(0.0), "relative improvement at or below which a generation counts as stalled"),
        desc("stall_generations", Int(1), "stalled generations in a row after which a point stops"),
        desc("selection", Choice(ga.SELECTIONS), "how parents are selected"),
        desc("tournament_size", Int(1), "contestants per tournament (at most population)"),
        desc("crossover", Choice(ga.CROSSOVERS), "how two parents are crossed"),
        desc("gray", Bool(), "Gray-code the strings (one bit flip moves one step)"),
    ),
    exhaustive.ExhaustiveSettings: (
        desc(
            "resolution",
            Int(2),
            "lattice points per rail axis; null: "
            + ", ".join(f"{n} for {k} rail{'s' * (k > 1)}" for k, n in exhaustive.DEFAULT_RESOLUTION.items()),
        ),
        desc("refine_rounds", Int(0), "pattern-search rounds after the lattice"),
        desc("starts", Int(1), "lattice local minima refined independently"),
        desc("stencil", Int(3, odd=True), "stencil points per axis of a refinement round"),
        desc("chunk", Int(1), "most candidates in one objective call (bounds the memory)"),
        desc("expand", Num(1.0, 4.0), "factor on the stencil's half-width after a round that improves"),
    ),
    path.PathSettings: (
        desc("max_rail_step", Num(0.0, inf=True), "largest step of every rail between two points; .inf: free", "m"),
        desc("resolution", Int(2), "lattice nodes per rail axis"),
        desc("criterion", Choice(path.CRITERIA), "sum: least sum of the objective along the path; max: least maximum"),
        desc("refine", Bool(), "refine the lattice schedule in continuous rail positions, keeping the step bound"),
        desc("chunk", Int(1), "trajectory points per objective call (bounds the memory)"),
        desc(
            "rail_speed", Num(0.0, inf=True), "largest rail speed, with traversal_time instead of max_rail_step", "m/s"
        ),
        desc("traversal_time", POSITIVE, "time to travel the trajectory, its points equally spaced in time", "s"),
    ),
    Constraints: (
        desc("cond_max", Num(1.0, strict_low=True), "largest cond of the dimensionless J_x; null: no limit"),
        desc("type1_min", Num(0.0, 1.0, True, True), "least Type I indicator of every leg; null: no limit"),
        desc(
            "elbow_min_deg", Num(0.0, 90.0, True, True), "least angle between a leg's two links; null: no limit", "deg"
        ),
        desc(
            "torque_max",
            Union((POSITIVE, _PER_LEG)),
            "largest |τ_i|: one for all legs or one per leg; null: none",
            "N·m",
        ),
        desc("rail_force_max", Union((POSITIVE, _PER_LEG)), "largest rail force |f_i|, likewise; null: no limit", "N"),
        desc(
            "link_clearance_min",
            Num(0.0),
            "least distance between links of different legs and the platform's edges (one layer); null: no limit",
            "m",
        ),
        desc(
            "rail_speed_max",
            Union((POSITIVE, _PER_LEG)),
            "largest rail speed |ρ̇_i| of the timed schedule (needs trajectory.timing); null: no limit",
            "m/s",
        ),
        desc(
            "rail_accel_max",
            Union((POSITIVE, _PER_LEG)),
            "largest rail acceleration |ρ̈_i| (needs trajectory.timing); null: no limit",
            "m/s²",
        ),
    ),
    Thresholds: (
        desc(
            "cond_max",
            Num(1.0, strict_low=True),
            "a pose is flagged Type II where cond(dimensionless J_x) is above this",
        ),
        desc("type1_min", Num(0.0, 1.0, True, True), "a pose is flagged Type I where a leg's indicator is below this"),
    ),
    specs.MujocoSpec: (
        desc("static_check", Bool(), "check every point's efforts in MuJoCo's statics"),
        desc("replay", Bool(), "replay the rail schedule quasi-statically in MuJoCo"),
        desc("dynamics", Bool(), "efforts with inertia along the timed motion, checked against MuJoCo's"),
        desc("replay_settings", Ref("mujoco.replay_settings"), "the replay's integration, servos and tolerances"),
        desc("dynamics_settings", Ref("mujoco.dynamics_settings"), "the timed motion of the dynamics check"),
    ),
    ReplaySettings: (
        desc("timestep", POSITIVE, "integration step", "s"),
        desc("kp", POSITIVE, "revolute servo stiffness", "N·m/rad"),
        desc("kv", Num(0.0), "revolute servo damping", "N·m·s/rad"),
        desc("kp_rail", POSITIVE, "rail servo stiffness", "N/m"),
        desc("kv_rail", Num(0.0), "rail servo damping", "N·s/m"),
        desc("settle_time", POSITIVE, "shortest hold at each point before recording (at least one timestep)", "s"),
        desc("max_settle_time", Num(), "longest hold at a point (at least settle_time); longer is flagged", "s"),
        desc("initial_settle_time", POSITIVE, "hold at the first point, where the load is first applied", "s"),
        desc("move_time", POSITIVE, "time to move the targets to the next point (at least one timestep)", "s"),
        desc("settle_tol", POSITIVE, "largest joint speed at recording for a point to count as settled", "rad/s, m/s"),
        desc("frame_interval", POSITIVE, "simulated time between two frames kept for the video", "s"),
        desc("track_tol", POSITIVE, "largest tracking error |Δx, Δy| + R·|Δφ| of a point on the path", "m"),
    ),
    dynamic.DynamicSettings: (
        desc("coefficients", Int(6), "B-splines per rail: the schedule's freedom in time"),
        desc("degree", Int(3, 5), "3: cubic (continuous rail speed and acceleration) or 5: quintic; not 4"),
        desc("iterations", Int(1), "SLSQP iterations per start"),
        desc("tolerance", POSITIVE, "SLSQP's tolerance on the objective relative to its start's"),
        desc("screen", Int(0), "seeded random smooth schedules judged at once"),
        desc("restarts", Int(0), "of them, how many the solver also starts from (at most screen)"),
        desc("start_resolution", Int(2), "lattice nodes per rail of the path DP that gives a start"),
    ),
    DynamicsSettings: (),
    # manipulator.inertia: the material's fields, then the parts' own values (prrr.config.parser._inertia).
    Material: (
        desc("density", POSITIVE, "material density of the links and the platform", "kg/m³"),
        desc("link_width", POSITIVE, "in-plane width of the links", "m"),
        desc("link_thickness", POSITIVE, "out-of-plane thickness of the links", "m"),
        desc("platform_thickness", POSITIVE, "thickness of the platform plate", "m"),
        desc("slider_mass", POSITIVE, "mass of each rail carriage", "kg"),
        desc("slider_size", POSITIVE, "edge of the cubic carriage", "m"),
        desc("armature", Num(0.0), "reflected rotor inertia added to every actuated joint", "kg·m², kg"),
        desc(
            "links", Ref("manipulator.inertia.links"), "the links' own masses and moments, where known", nullable=True
        ),
        desc(
            "platform", Ref("manipulator.inertia.platform"), "the platform's own mass, moment and centre", nullable=True
        ),
        desc(
            "carriage_mass",
            Union((POSITIVE, _PER_LEG)),
            "mass of the rail carriages, one for all or one per leg (instead of slider_mass); null: slider_mass",
            "kg",
            nullable=True,
        ),
    ),
    specs.VideoSpec: (
        desc("enabled", Bool(), "write the videos during prrr run"),
        desc("width", Int(16, 4096), "frame width", "px"),
        desc("height", Int(16, 4096), "frame height", "px"),
        desc("fps", Int(1, 240), "frames per second of the MP4"),
        desc("stride", Int(1), "trajectory points per frame (1: every point)"),
        desc("camera", Choice(specs.CAMERAS), "top: an orthographic top view framing the base"),
    ),
}

# Rules between the keys of a settings section: (exclusive pairs, keys given together).
RULES: dict[type, tuple[tuple[tuple[str, str], ...], tuple[str, ...]]] = {
    path.PathSettings: ((("max_rail_step", "rail_speed"), ("max_rail_step", "traversal_time")), path.SPEED_KEYS),
    Material: ((("slider_mass", "carriage_mass"),), ()),
}
