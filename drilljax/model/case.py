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
from jaxtyping import Array, Float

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
    """Free impact masses inside the collar, one per interior collar node.

    With ``enabled = False`` the impactors are not simulated but their weight is
    still carried by the string (the paper's comparisons keep it, so that the
    critical speed does not shift); ``masses = []`` removes them altogether.
    """

    masses: Float[Array, " n"]  # kg, top to bottom; empty = no impactors
    clearance: Scalar  # m, radial gap between impactor and housing
    friction: Scalar  # -, sliding friction coefficient impactor/housing
    alpha: Scalar  # s/m, Hunt-Crossley damping constant
    radius: Scalar  # m, R1 of the impactor's spherical contact face; housing R2 = R1 + clearance
    youngs_modulus: Scalar  # Pa, impactor material
    poisson_ratio: Scalar  # -, impactor material
    enabled: bool = eqx.field(static=True)
    damping_along: str = eqx.field(static=True, default="relative_velocity")  # "relative_velocity" | "normal"


class TorsionalDamper(eqx.Module):
    """Inertia on the collar base, coupled by mud damping and support friction."""

    mass: Scalar  # kg (its weight loads the string and the friction support)
    inertia: Scalar  # kg m^2
    friction: Scalar  # -, mu_A between damper and collar base
    damping: Scalar  # N m s/rad, c_M
    friction_radius: Scalar  # m, mean radius at which mu_A acts
    enabled: bool = eqx.field(static=True)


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
    model: str = eqx.field(static=True)  # "coulomb" | "stribeck" | "none"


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
    # Named points: (name, node index). Resolved when the case is built, so a
    # sweep over lengths keeps each point on the node it started on.
    points: tuple[tuple[str, int], ...] = eqx.field(static=True)
    lateral_pins: tuple[str, ...] = eqx.field(static=True)
    bit_axial_fixed: bool = eqx.field(static=True)
    name: str = eqx.field(static=True)

    @property
    def collar(self) -> Section:
        """The bottom section, which carries impactors and torsional damper."""
        return self.sections[-1]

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

    Works with traced values, so it is the way to differentiate or `vmap` with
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
    if jnp.shape(old) != jnp.shape(value):
        raise ValueError(f"{key}: expected shape {jnp.shape(old)}, got {jnp.shape(value)}")
    return eqx.tree_at(_path_getter(key), case, value)
