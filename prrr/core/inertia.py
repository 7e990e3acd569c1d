"""The mass model of the moving parts: what the analytic dynamics (:mod:`prrr.core.dynamics`) needs.

Why only z: every joint of the machine keeps its bodies in the plane (slides along x, y and the rails,
hinges about z), so every body turns about z alone, ω = ω_z·z. The generalised force of a z hinge is
z·(dL/dt) = I_zz·ω̇ (the gyroscopic term z·(ω × Lω) vanishes, and the products I_xz, I_yz only tilt L out
of the plane): the out-of-plane moments of inertia and products are carried by the joints as constraint
moments and never reach an actuator. Gravity acts along −z, perpendicular to every joint's motion, so it
does no work. A body's planar dynamics is therefore its mass, its centre of mass in the plane and its
moment of inertia about the z axis through that centre, I_zz = ∫(x² + y²) dm.

Frames (those of :mod:`prrr.core.geometry` and :mod:`prrr.sim.model`):

- proximal link i: origin at the base joint A_i, x axis along A_i → B_i (angle θ_i);
- distal link i: origin at the elbow B_i, x axis along B_i → C_i (angle ψ_i, the direction of n_i);
- platform: origin at P, axes turned by φ (the frame of ``platform_points``);
- carriage i: translates with A_i along u_i and never turns (its moment of inertia does not matter).

Armature (the reflected rotor inertia, MuJoCo's ``armature``) is added on the actuated joints: on θ_i
[kg·m²] and on ρ_i [kg].

:class:`Material` describes the parts by a material density and sections (aluminium bars, plate and 0.2 kg
carriages by default), with the full 3-D inertias MuJoCo needs (:meth:`Material.bar`, :meth:`Material.carriage`,
:meth:`Material.plate_body`); :meth:`MassModel.from_material` gives its planar model directly.
:class:`MassDescription` (``manipulator.inertia``) is the material plus the values a user knows of each part,
the one source of the analytic :class:`MassModel` (:meth:`MassDescription.model`) and of MuJoCo's bodies
(:meth:`MassDescription.bodies`, read by :mod:`prrr.sim.model`); tests/test_inertia.py and
tests/test_mass_description.py check that both carry the same numbers, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from prrr.core.geometry import Manipulator
from prrr.core.validate import Context, number, number_list, plain, show

__all__ = ["Body", "Bodies", "Material", "MassModel", "MassDescription"]

_FIELD = Context()


class Body(NamedTuple):
    """One moving body's inertial, in its own frame (module docstring).

    Attributes:
        mass: [kg].
        com: centre of mass in the body frame's plane, shape (2,) [m] (z = 0).
        inertia: the full inertia about the centre of mass in the body's axes, (ixx, iyy, izz, ixy, ixz,
            iyz), shape (6,) [kg·m²]; only izz reaches an actuator, MuJoCo needs all of it.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


class Bodies(NamedTuple):
    """Every moving body of a machine (:meth:`MassDescription.bodies`), what MuJoCo's model is built from.

    Attributes:
        proximal, distal: the links of legs 1..3 (frames: origin A_i resp. B_i, x along the link).
        carriage: the rail carriages of legs 1..3 (only the redundant legs' move).
        platform: the platform (frame: origin P, turned by φ).
        armature: reflected rotor inertia of every actuated joint, [kg·m²] on hinges and [kg] on rails.
    """

    proximal: tuple[Body, Body, Body]
    distal: tuple[Body, Body, Body]
    carriage: tuple[Body, Body, Body]
    platform: Body
    armature: float


@dataclass(frozen=True)
class Material:
    """Masses from a material density and cross-sections (the defaults: aluminium, 0.2 kg carriages).

    Attributes:
        density: material density [kg/m³].
        link_width: in-plane width of the proximal and distal bars [m].
        link_thickness: out-of-plane thickness of the bars [m].
        platform_thickness: thickness of the platform plate [m].
        slider_mass: mass of each rail carriage [kg].
        slider_size: edge of the (cubic) carriage [m] (its inertia, which the plane does not need).
        armature: reflected rotor inertia of every actuated joint, [kg·m²] on the hinges and [kg] on
            the rails.
    """

    density: float = 2700.0
    link_width: float = 0.02
    link_thickness: float = 0.01
    platform_thickness: float = 0.01
    slider_mass: float = 0.2
    slider_size: float = 0.03
    armature: float = 0.0

    def __post_init__(self) -> None:
        for name in ("density", "link_width", "link_thickness", "platform_thickness", "slider_mass", "slider_size"):
            object.__setattr__(self, name, number(_FIELD.at(name), getattr(self, name), low=0.0, strict_low=True))
        object.__setattr__(self, "armature", number(_FIELD.at("armature"), self.armature, low=0.0))

    def bars(self, length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mass [kg] and z-inertia about the centre [kg·m²] of bars of the given lengths, shape (n,) each."""
        w, t = self.link_width, self.link_thickness
        m = self.density * length * w * t
        return m, m / 12.0 * (length**2 + w**2)

    def bar(self, length: float, mass: float | None = None) -> Body:
        """A uniform bar of the links' section and the given length [m] (its own mass [kg] where given,
        the material's otherwise): centre at (l/2, 0), principal axes along the bar, in-plane normal, z."""
        w, t = self.link_width, self.link_thickness
        m = self.density * length * w * t if mass is None else mass
        diag = m / 12.0 * np.array([w**2 + t**2, length**2 + t**2, length**2 + w**2])
        return Body(float(m), np.array([0.5 * length, 0.0]), np.concatenate([diag, np.zeros(3)]))

    def carriage(self, mass: float | None = None) -> Body:
        """A rail carriage, a uniform cube of edge ``slider_size`` and mass ``slider_mass`` (or ``mass``) [kg]."""
        m = self.slider_mass if mass is None else mass
        return Body(float(m), np.zeros(2), np.concatenate([np.full(3, m * self.slider_size**2 / 6.0), np.zeros(3)]))

    def plate(self, manip: Manipulator) -> tuple[float, np.ndarray, float]:
        """Mass [kg], centre of mass in the platform frame (2,) [m] and z-inertia about it [kg·m²] of the
        platform plate through C1, C2, C3 (:meth:`plate_body`)."""
        body = self.plate_body(manip)
        return body.mass, body.com, float(body.inertia[2])

    def plate_body(self, manip: Manipulator) -> Body:
        """The platform plate through C1, C2, C3 with its full inertia.

        The shorthand's equilateral plate of side a: polar moment m·a²/12 about its centre P, each in-plane
        moment half of it (perpendicular-axis theorem) plus the thickness term m·t²/12. Any other triangle
        of area A: second moments about its centroid G are A/12·Σ v_i v_iᵀ over v_i = C_i − G; a degenerate
        (collinear) platform is taken as three bars of the links' section along its edges.
        """
        t, rho = self.platform_thickness, self.density
        if manip.platform_side is not None:
            side = manip.platform_side
            m = rho * (math.sqrt(3.0) / 4.0) * side**2 * t
            inplane = m * side**2 / 24.0 + m * t**2 / 12.0
            return Body(m, np.zeros(2), np.array([inplane, inplane, m * side**2 / 12.0, 0.0, 0.0, 0.0]))
        c = manip.platform_points
        e1, e2 = c[1] - c[0], c[2] - c[0]
        area = 0.5 * abs(float(e1[0] * e2[1] - e1[1] * e2[0]))
        if area > 1e-9 * manip.platform_radius**2:
            g = c.mean(axis=0)
            v = c - g
            second = area / 12.0 * (v.T @ v)  # [[∫x², ∫xy], [∫xy, ∫y²]] [m⁴]
            m = rho * area * t
            s = rho * t * second
        else:
            edges = [(c[i], c[(i + 1) % 3]) for i in range(3)]
            section = self.link_width * self.link_thickness
            masses = [self.density * float(np.linalg.norm(b - a)) * section for a, b in edges]
            m = float(sum(masses))
            g = sum(mi * 0.5 * (a + b) for mi, (a, b) in zip(masses, edges, strict=True)) / m
            s = np.zeros((2, 2))
            for mi, (a, b) in zip(masses, edges, strict=True):
                d, mid = b - a, 0.5 * (a + b) - g
                s += mi * (np.outer(d, d) / 12.0 + np.outer(mid, mid))
        thick = m * t**2 / 12.0
        full = np.array([s[1, 1] + thick, s[0, 0] + thick, s[0, 0] + s[1, 1], -s[0, 1], 0.0, 0.0])
        return Body(float(m), np.array([g[0], g[1]]), full)


def _per_leg(ctx: Context, value: Any, *, positive: bool) -> np.ndarray:
    """A number or a list of three (one per leg), > 0 or ≥ 0, as a read-only array of shape (3,)."""
    value = plain(value)
    if isinstance(value, list | tuple):
        arr = np.array(number_list(ctx, value, 3, low=0.0, strict_low=positive))
    else:
        arr = np.full(3, number(ctx, value, low=0.0, strict_low=positive))
    arr.flags.writeable = False
    return arr


def _per_leg_points(ctx: Context, value: Any) -> np.ndarray:
    """One point (x, y) or three, per leg [m], as a read-only array of shape (3, 2)."""
    value = plain(value)
    three = isinstance(value, list | tuple) and len(value) == 3 and all(isinstance(p, list | tuple) for p in value)
    if three:
        arr = np.array([number_list(ctx.at(i), p, 2) for i, p in enumerate(value)])
    elif isinstance(value, list | tuple) and len(value) == 2:
        arr = np.tile(number_list(ctx, value, 2), (3, 1))
    else:
        raise ctx.error(f"expected a point [x, y] or three points, one per leg [m], got {show(value)}")
    arr.flags.writeable = False
    return arr


def _point(ctx: Context, value: Any) -> np.ndarray:
    arr = np.array(number_list(ctx, value, 2))
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class MassModel:
    """Masses, centres of mass and z-inertias of the moving parts (see the module docstring for the
    frames and for why only z matters).

    Per-leg fields take one value for every leg or a list of three. Every moving body needs a mass and
    a moment of inertia (> 0: MuJoCo refuses a moving body without them, and the same description feeds
    both); centres may be anywhere; armatures are ≥ 0. A :class:`~prrr.errors.ConfigError` names the
    field's key path (``distal_mass[2]: expected a number > 0.0, got -1.0``).

    Attributes:
        proximal_mass: proximal link masses, shape (3,) [kg].
        proximal_com: their centres of mass in the link frame (origin A_i, x towards B_i), shape (3, 2) [m].
        proximal_inertia: their moments of inertia about z through the centre, shape (3,) [kg·m²].
        distal_mass, distal_com, distal_inertia: the same for the distal links (origin B_i, x towards C_i).
        carriage_mass: rail carriage masses, shape (3,) [kg]; only the redundant legs' move.
        platform_mass: [kg]. platform_com: centre in the platform frame, shape (2,) [m].
        platform_inertia: about z through its centre [kg·m²].
        hinge_armature: armature of the actuated hinges θ_i, shape (3,) [kg·m²].
        rail_armature: armature of the actuated rails ρ_i, shape (3,) [kg].
    """

    proximal_mass: Any
    proximal_com: Any
    proximal_inertia: Any
    distal_mass: Any
    distal_com: Any
    distal_inertia: Any
    platform_mass: float
    platform_com: Any
    platform_inertia: float
    carriage_mass: Any = 0.2
    hinge_armature: Any = 0.0
    rail_armature: Any = 0.0

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        for name in ("proximal_mass", "proximal_inertia", "distal_mass", "distal_inertia", "carriage_mass"):
            put(name, _per_leg(_FIELD.at(name), getattr(self, name), positive=True))
        for name in ("hinge_armature", "rail_armature"):
            put(name, _per_leg(_FIELD.at(name), getattr(self, name), positive=False))
        for name in ("proximal_com", "distal_com"):
            put(name, _per_leg_points(_FIELD.at(name), getattr(self, name)))
        for name in ("platform_mass", "platform_inertia"):
            put(name, number(_FIELD.at(name), getattr(self, name), low=0.0, strict_low=True))
        put("platform_com", _point(_FIELD.at("platform_com"), self.platform_com))

    def _key(self) -> tuple:
        return tuple(
            v.tobytes() if isinstance(v, np.ndarray) else v
            for v in (
                self.proximal_mass,
                self.proximal_com,
                self.proximal_inertia,
                self.distal_mass,
                self.distal_com,
                self.distal_inertia,
                self.platform_mass,
                self.platform_com,
                self.platform_inertia,
                self.carriage_mass,
                self.hinge_armature,
                self.rail_armature,
            )
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MassModel):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    @classmethod
    def from_material(cls, manip: Manipulator, material: Material = Material()) -> MassModel:
        """The mass model of uniform bars, a uniform plate and the material's carriages: the numbers
        MuJoCo's model of ``manip`` is built from by default (:meth:`MassDescription.bodies`), bit for bit.

        Bars of length l have their centre at (l/2, 0) in the link frame; the plate's centre is P for
        the equilateral shorthand, the triangle's centroid otherwise (:meth:`Material.plate`).
        """
        m1, i1 = material.bars(manip.l1)
        m2, i2 = material.bars(manip.l2)
        zero = np.zeros(3)
        mp, cp, ip = material.plate(manip)
        return cls(
            proximal_mass=m1,
            proximal_com=np.stack([0.5 * manip.l1, zero], axis=-1),
            proximal_inertia=i1,
            distal_mass=m2,
            distal_com=np.stack([0.5 * manip.l2, zero], axis=-1),
            distal_inertia=i2,
            platform_mass=mp,
            platform_com=cp,
            platform_inertia=ip,
            carriage_mass=material.slider_mass,
            hinge_armature=material.armature,
            rail_armature=material.armature,
        )


def _per_link(ctx: Context, value: Any) -> np.ndarray | None:
    """``[proximal, distal]`` for every leg or one such pair per leg, each > 0, as a read-only (3, 2) array."""
    value = plain(value)
    if value is None:
        return None
    if isinstance(value, list | tuple) and len(value) == 3 and all(isinstance(p, list | tuple) for p in value):
        arr = np.array([number_list(ctx.at(i), p, 2, low=0.0, strict_low=True) for i, p in enumerate(value)])
    elif isinstance(value, list | tuple) and len(value) == 2:
        arr = np.tile(number_list(ctx, value, 2, low=0.0, strict_low=True), (3, 1))
    else:
        raise ctx.error(f"expected [proximal, distal] or three such pairs, one per leg, got {show(value)}")
    arr.flags.writeable = False
    return arr


def _explicit(izz: float) -> np.ndarray:
    """The full inertia (6,) [kg·m²] of a body whose z-moment alone is known: ixx = iyy = izz, no products.

    The out-of-plane moments do no work in the plane (module docstring); MuJoCo needs them positive and
    within the triangle inequality, which equal principal moments are, by a margin, whatever izz is.
    """
    return np.array([izz, izz, izz, 0.0, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class MassDescription:
    """The machine's masses, one source for the analytic model (:meth:`model`) and MuJoCo's (:meth:`bodies`).

    The :class:`Material` gives every part by default; a value a user knows replaces the material's for
    that part. A link's centre of mass stays at mid-length (a bar's, which the analytic model and MuJoCo
    share); given a mass alone, a link is a uniform bar of the links' section with that mass, and the
    platform is the material's plate scaled to that mass (its z-moment in proportion); given a z-moment,
    the out-of-plane moments are taken equal to it (:func:`_explicit`). A :class:`~prrr.errors.ConfigError`
    names the key of ``manipulator.inertia`` (``links.mass[2][0]: expected a number > 0.0, got -1.0``).

    Attributes:
        material: the material and section of the parts.
        link_mass: masses of the (proximal, distal) links, shape (3, 2) [kg]; given as one pair or one
            per leg (``links.mass``); None: the material's bars.
        link_inertia: their moments about z through the centre of mass, likewise (``links.inertia``) [kg·m²].
        platform_mass: [kg] (``platform.mass``); None: the material's plate.
        platform_inertia: about z through its centre of mass [kg·m²] (``platform.inertia``).
        platform_com: centre of mass in the platform frame, shape (2,) [m] (``platform.com``).
        carriage_mass: the rail carriages' masses, shape (3,) [kg], one for all or one per leg; None:
            the material's ``slider_mass``.
    """

    material: Material = Material()
    link_mass: Any = None
    link_inertia: Any = None
    platform_mass: Any = None
    platform_inertia: Any = None
    platform_com: Any = None
    carriage_mass: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.material, Material):
            raise TypeError(f"material must be a Material, got {type(self.material).__name__}")
        links, platform = _FIELD.at("links"), _FIELD.at("platform")

        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        put("link_mass", _per_link(links.at("mass"), self.link_mass))
        put("link_inertia", _per_link(links.at("inertia"), self.link_inertia))
        for name in ("mass", "inertia"):
            value = getattr(self, f"platform_{name}")
            if value is not None:
                put(f"platform_{name}", number(platform.at(name), value, low=0.0, strict_low=True))
        if self.platform_com is not None:
            put("platform_com", _point(platform.at("com"), self.platform_com))
        if self.carriage_mass is not None:
            put("carriage_mass", _per_leg(_FIELD.at("carriage_mass"), self.carriage_mass, positive=True))

    def _key(self) -> tuple:
        values = (self.link_mass, self.link_inertia, self.platform_mass, self.platform_inertia, self.platform_com)
        arrays = tuple(v.tobytes() if isinstance(v, np.ndarray) else v for v in (*values, self.carriage_mass))
        return (self.material, *arrays)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MassDescription):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def _link(self, length: float, leg: int, which: int) -> Body:
        mass = None if self.link_mass is None else float(self.link_mass[leg, which])
        body = self.material.bar(length, mass)
        if self.link_inertia is None:
            return body
        return body._replace(inertia=_explicit(float(self.link_inertia[leg, which])))

    def _platform(self, manip: Manipulator) -> Body:
        body = self.material.plate_body(manip)
        if self.platform_mass is not None:
            body = Body(self.platform_mass, body.com, body.inertia * (self.platform_mass / body.mass))
        if self.platform_inertia is not None:
            body = body._replace(inertia=_explicit(self.platform_inertia))
        if self.platform_com is not None:
            body = body._replace(com=np.array(self.platform_com))
        return body

    def bodies(self, manip: Manipulator) -> Bodies:
        """Every moving body of ``manip`` with its full inertia (for MuJoCo's model, :mod:`prrr.sim.model`)."""
        carriage = (None,) * 3 if self.carriage_mass is None else tuple(float(m) for m in self.carriage_mass)
        a, b, c = (self._link(float(manip.l1[i]), i, 0) for i in range(3))
        d, e, f = (self._link(float(manip.l2[i]), i, 1) for i in range(3))
        g, h, k = (self.material.carriage(m) for m in carriage)
        return Bodies((a, b, c), (d, e, f), (g, h, k), self._platform(manip), self.material.armature)

    def model(self, manip: Manipulator) -> MassModel:
        """The planar mass model of ``manip`` (:class:`MassModel`): the masses, centres and z-moments of
        :meth:`bodies`, the same numbers MuJoCo's model is built from."""
        bodies = self.bodies(manip)

        def column(parts: tuple[Body, ...], field: str) -> np.ndarray:
            return np.array([getattr(p, field) if field != "inertia" else p.inertia[2] for p in parts])

        return MassModel(
            proximal_mass=column(bodies.proximal, "mass"),
            proximal_com=column(bodies.proximal, "com"),
            proximal_inertia=column(bodies.proximal, "inertia"),
            distal_mass=column(bodies.distal, "mass"),
            distal_com=column(bodies.distal, "com"),
            distal_inertia=column(bodies.distal, "inertia"),
            platform_mass=bodies.platform.mass,
            platform_com=bodies.platform.com,
            platform_inertia=float(bodies.platform.inertia[2]),
            carriage_mass=column(bodies.carriage, "mass"),
            hinge_armature=bodies.armature,
            rail_armature=bodies.armature,
        )
