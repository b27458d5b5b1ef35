"""The case tree: every physical input of a drillstring model, as a pytree.

A `Case` is an `equinox.Module` whose float leaves are what a user may sweep or
differentiate (lengths, diameters, masses, clearance, friction, speeds); counts,
names and switches that fix array shapes are static. Cases come from TOML files
(`drilljax.load_case`); nothing downstream of that reads TOML. All values are SI:
metres, kilograms, seconds, newtons, pascals, radians (rpm only in `Operation`).
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float, Int

from drilljax.io.schema import BIT_MODELS

Scalar = Float[Array, ""]


class Section(eqx.Module):
    """A uniform tubular section of the string (drill pipe, drill collar, ...)."""

    length: Scalar  # m
    outer_diameter: Scalar  # m
    inner_diameter: Scalar  # m
    density: Scalar  # kg/m^3
    youngs_modulus: Scalar  # Pa
    poisson_ratio: Scalar  # -
    lateral_damping: Scalar  # N s/m^2, viscous mud damping per unit length
    torsional_damping: Scalar  # N m s/rad per m of length
    elements: int = eqx.field(static=True)
    name: str = eqx.field(static=True)


class Impactors(eqx.Module):
    """Free impact masses in cups of the string, one per station, each placed by depth.

    Every float field is one value per station, top to bottom. A station is a depth below
    the top of its section (`sections`, `offsets`); the mesh does not place it (a station
    between nodes acts through the element's shape functions, `drilljax.model.stations`).
    The impactor's geometry (`geometry`, the properties below) gives its polar inertia,
    lever arms and Hertz curvatures: a cylindrical ``slug`` (outer radius `radius`, bore
    `bore`, crowned contact band `crown_radius`, length ``mass / (density area)``) or the
    paper's sphere of radius `radius` and independent mass. The cup's radius is
    ``radius + clearance``. With ``enabled = False`` the impactors are not simulated but their
    weight is still carried by the string (the paper's comparisons keep it, so that the
    critical speed does not shift); no stations removes them altogether.
    """

    offsets: Float[Array, " n"]  # m, depth of each station below the top of its section
    masses: Float[Array, " n"]  # kg
    clearance: Float[Array, " n"]  # m, radial gap between impactor and cup
    friction: Float[Array, " n"]  # -, sliding friction coefficient impactor/cup
    alpha: Float[Array, " n"]  # s/m, Hunt-Crossley damping constant
    radius: Float[Array, " n"]  # m, R1: the slug's outer radius (the sphere's for `paper`)
    bore: Float[Array, " n"]  # m, the slug's bore radius (`slug`)
    crown_radius: Float[Array, " n"]  # m, the slug's contact crown in the axial plane (`slug`)
    density: Float[Array, " n"]  # kg/m^3 (`slug`)
    youngs_modulus: Float[Array, " n"]  # Pa, impactor material
    poisson_ratio: Float[Array, " n"]  # -, impactor material
    sections: tuple[str, ...] = eqx.field(static=True)  # the section of each station
    # The node each station sat on when the case was built (-1: between nodes), for reports by point.
    nodes: tuple[int, ...] = eqx.field(static=True)
    enabled: bool = eqx.field(static=True)
    geometry: str = eqx.field(static=True, default="slug")  # "slug" | "paper"
    damping_along: str = eqx.field(static=True, default="relative_velocity")  # "relative_velocity" | "normal"

    @property
    def count(self) -> int:
        return int(self.masses.shape[0])

    @property
    def housing_radius(self) -> Float[Array, " n"]:
        """R2 = R1 + clearance, m: the cup's radius, the lever arm of friction on the collar."""
        return self.radius + self.clearance

    @property
    def axial_curvature_radius(self) -> Float[Array, " n"]:
        """Radius (m) of the impactor's contact face in the axial plane: the crown (`slug`) or R1 (`paper`)."""
        return self.crown_radius if self.geometry == "slug" else self.radius

    @property
    def polar_inertia(self) -> Float[Array, " n"]:
        """J_I, kg m^2: ``m (R1^2 + bore^2) / 2`` of a slug, ``m R1^2 / 2`` as the paper takes it."""
        if self.geometry == "slug":
            return 0.5 * self.masses * (self.radius**2 + self.bore**2)
        return 0.5 * self.masses * self.radius**2

    @property
    def lengths(self) -> Float[Array, " n"]:
        """Axial length (m) of each cup: the slug's, ``m / (density pi (R1^2 - bore^2))``, or 2 R1 (`paper`)."""
        if self.geometry == "slug":
            return self.masses / (self.density * jnp.pi * (self.radius**2 - self.bore**2))
        return 2.0 * self.radius


class TorsionalDamper(eqx.Module):
    """An inertia inside the string, coupled to it by mud damping and the friction of its support.

    It sits at a depth of the string, between `node` and the next node at the fraction `xi`
    of that element (static: fixed when the case is built); its weight loads the string there
    and its coupling acts on the string's twist there (`drilljax.io.damper`; the paper's: the
    collar base, the bit B).
    """

    mass: Scalar  # kg (its weight loads the string and the friction support)
    inertia: Scalar  # kg m^2
    friction: Scalar  # -, mu_A between damper and its support
    damping: Scalar  # N m s/rad, c_M
    friction_radius: Scalar  # m, radius at which mu_A acts
    node: int = eqx.field(static=True)  # the node at or above the damper's base
    enabled: bool = eqx.field(static=True)
    xi: float = eqx.field(static=True, default=0.0)  # where in the element below `node` the base sits, 0..1
    # A ``cylinder`` damper's (density kg/m^3, outer radius m, bore m), from which a new length gives
    # its mass and inertia (`drilljax.design.space`); None for the paper's numbers.
    cylinder: tuple[float, float, float] | None = eqx.field(static=True, default=None)
    section: str = eqx.field(static=True, default="")  # the section holding the damper's base
    offset: float = eqx.field(static=True, default=0.0)  # m, the base's depth below the top of `section`

    @property
    def length(self) -> Scalar | None:
        """A cylinder's length (m), ``mass / (density pi (radius^2 - bore^2))``; None for `paper`."""
        if self.cylinder is None:
            return None
        rho, r, b = self.cylinder
        return self.mass / (rho * jnp.pi * (r**2 - b**2))


class Wall(eqx.Module):
    """Contact sites of the string with the borehole wall (`drilljax.physics.wall`), one per node,
    top to bottom: the nodes of the wall's sections and the stabilisers (`drilljax.io.wall`).
    Every float field is one value per site. No sites: no borehole (the paper's model)."""

    clearance: Float[Array, " nw"]  # m, radial: the hole's radius less the contact face's
    radius: Float[Array, " nw"]  # m, the contact face's: the string's outer radius, or a stabiliser's blades
    stiffness: Float[Array, " nw"]  # N/m per m of contact length
    length: Float[Array, " nw"]  # m, the length of string (or blade) in contact at the site
    damping: Float[Array, " nw"]  # s/m, Hunt-Crossley constant
    friction: Float[Array, " nw"]  # -, Coulomb coefficient
    nodes: tuple[int, ...] = eqx.field(static=True)  # the node of each site
    names: tuple[str, ...] = eqx.field(static=True)  # a stabiliser's point, "" for the wall

    @property
    def count(self) -> int:
        return len(self.nodes)


class Operation(eqx.Module):
    """Operating condition: rotating off bottom (rob) or drilling ahead (da)."""

    rpm: Scalar  # rev/min, top-drive speed
    wob: Scalar  # N, weight on bit (ignored off bottom)
    condition: str = eqx.field(static=True)
    # s, time for the top drive to reach `rpm` from rest (0: at `rpm` from t = 0). Static, like the
    # condition, so that a run without a spin-up compiles to a program without the spin-up's terms.
    spin_up: float = eqx.field(static=True, default=0.0)


class Bit(eqx.Module):
    """Torque-on-bit law (paper Eq. 22 and Fig. 4)."""

    static_torque: Scalar  # N m, T_stt (Coulomb) or T_S0 (Stribeck)
    torque_per_wob: Scalar  # m, added static torque per N of weight on bit
    sliding_ratio: Scalar  # -, T_sld / T_stt
    stribeck_lambda: Scalar  # s/rad
    # index of the law in `drilljax.physics.bit.BIT_MODELS` (coulomb, stribeck, none): data, not a
    # static switch, so that cases that differ only in their bit law share one compiled program
    law: Int[Array, ""]

    @property
    def model(self) -> str:
        """The law's name, ``"coulomb"`` | ``"stribeck"`` | ``"none"`` (outside a trace only)."""
        return BIT_MODELS[int(self.law)]


class CrossCoupling(eqx.Module):
    """Destabilising cross-coupled stiffness [[0, kxy], [-kxy, 0]] at every node
    of the named points or sections (a section name means all of its nodes)."""

    kxy: Scalar  # N/m, per node
    points: tuple[str, ...] = eqx.field(static=True)


class Unbalance(eqx.Module):
    """Mass eccentricity of the collar, loaded at one point (paper Eqs 11-12)."""

    eccentricity: Scalar  # m
    mass: Scalar  # kg, the rotating mass that is eccentric (default: the collar)
    point: str = eqx.field(static=True)


class Lumped(eqx.Module):
    """A rigid mass attached to a node (bit, stabiliser, sub)."""

    mass: Scalar  # kg
    polar_inertia: Scalar  # kg m^2
    diametral_inertia: Scalar  # kg m^2
    point: str = eqx.field(static=True)


class Spring(eqx.Module):
    """A linear lateral spring-damper to ground at a node, isotropic plus cross-coupled."""

    k: Scalar  # N/m, direct stiffness (both directions)
    kxy: Scalar  # N/m, cross-coupled stiffness [[0, kxy], [-kxy, 0]]
    c: Scalar  # N s/m, direct damping
    point: str = eqx.field(static=True)


class Simulation(eqx.Module):
    """Time-integration settings (all static: they fix shapes or the program)."""

    duration: float = eqx.field(static=True)  # s
    window: float = eqx.field(static=True)  # s
    save_rate: float = eqx.field(static=True)  # Hz
    rtol: float = eqx.field(static=True)
    atol: float = eqx.field(static=True)
    max_steps: int = eqx.field(static=True)
    solver: str = eqx.field(static=True)
    start: str = eqx.field(static=True)
    lateral_modes: int = eqx.field(static=True)
    torsional_modes: int = eqx.field(static=True)
    stick_threshold: float = eqx.field(static=True)
    overspeed_threshold: float = eqx.field(static=True)


class Smoothing(eqx.Module):
    """Widths of the smoothed non-smooth laws; results converge as they shrink."""

    gap: Scalar  # m
    sliding_speed: Scalar  # m/s
    angular_speed: Scalar  # rad/s
    coulomb_decay: Scalar  # rad/s
    wall_sliding_speed: Scalar  # m/s


class Case(eqx.Module):
    """A complete drillstring case. See `docs/case-reference.md` for every key."""

    sections: tuple[Section, ...]
    impactors: Impactors
    torsional_damper: TorsionalDamper
    operation: Operation
    bit: Bit
    cross_coupling: CrossCoupling
    unbalance: Unbalance
    lumped_masses: tuple[Lumped, ...]
    springs: tuple[Spring, ...]
    simulation: Simulation
    smoothing: Smoothing
    gravity: Scalar  # m/s^2
    wall: Wall
    # Named points: (name, node index). Resolved when the case is built, so a
    # sweep over lengths keeps each point on the node it started on.
    points: tuple[tuple[str, int], ...] = eqx.field(static=True)
    lateral_pins: tuple[str, ...] = eqx.field(static=True)
    bit_axial_fixed: bool = eqx.field(static=True)
    name: str = eqx.field(static=True)

    @property
    def collar(self) -> Section:
        """The bottom section, which carries the torsional damper."""
        return self.sections[-1]

    def section(self, name: str) -> Section:
        """The section called `name`."""
        return next(s for s in self.sections if s.name == name)

    @property
    def n_nodes(self) -> int:
        return sum(s.elements for s in self.sections) + 1

    def node(self, point: str) -> int:
        """Node index of a named point."""
        return dict(self.points)[point]

    def nodes(self, name: str) -> tuple[int, ...]:
        """Nodes of a named point, or all nodes (both ends included) of a named section."""
        if name in dict(self.points):
            return (self.node(name),)
        start = 0
        for s in self.sections:
            if s.name == name:
                return tuple(range(start, start + s.elements + 1))
            start += s.elements
        raise KeyError(name)

    @property
    def bit_static_torque(self) -> Scalar:
        """T_stt (or T_S0) in N m, including the share that grows with weight on bit."""
        wob = self.operation.wob if self.operation.condition == "da" else 0.0
        return self.bit.static_torque + self.bit.torque_per_wob * wob

    @property
    def spin(self) -> Scalar:
        """Top-drive speed in rad/s."""
        return self.operation.rpm * (2.0 * jnp.pi / 60.0)


def _path_getter(key: str):
    """A function ``case -> leaf`` for a dotted key such as ``sections.drill_collar.length``."""
    parts = key.split(".")

    def get(case):
        obj = case
        i = 0
        while i < len(parts):
            p = parts[i]
            if isinstance(obj, tuple) and p in {s.name for s in obj}:
                obj = next(s for s in obj if s.name == p)
            else:
                obj = getattr(obj, p)
            i += 1
        return obj

    return get


def get(case: Case, key: str):
    """The value at a dotted key, e.g. ``get(case, "impactors.clearance")``."""
    return _path_getter(key)(case)


def replace(case: Case, key: str, value) -> Case:
    """A copy of `case` with the float leaf at dotted `key` set to `value`.

    A scalar given for a leaf with one value per station (``impactors.clearance``, ...) sets every
    station's. Works with traced values, so it is the way to differentiate or `vmap` with
    respect to a case parameter:

    ```python
    f = lambda d: drilljax.natural_frequencies(drilljax.replace(case, "sections.drill_collar.outer_diameter", d))[0]
    jax.grad(f)(0.15)
    ```
    """
    old = get(case, key)
    *parent, name = key.split(".")
    owner = _path_getter(".".join(parent))(case) if parent else case
    if any(f.name == name and f.metadata.get("static") for f in dataclasses.fields(owner)):
        raise ValueError(f"{key}: fixed when the case is built (it shapes the program), so it cannot be "
                         "replaced in a built case; set it when loading: drilljax.load_case(name, ['KEY=VALUE'])")
    value = jnp.asarray(value, dtype=jnp.result_type(float))
    if jnp.ndim(value) == 0 and jnp.ndim(old) == 1:  # one value for every station, e.g. impactors.clearance
        value = jnp.broadcast_to(value, jnp.shape(old))
    if jnp.shape(old) != jnp.shape(value):
        raise ValueError(f"{key}: expected shape {jnp.shape(old)}, got {jnp.shape(value)}")
    return eqx.tree_at(_path_getter(key), case, value)
