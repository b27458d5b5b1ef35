"""Design parameters: what a damper designer varies, and maps to unconstrained space.

A `Design` holds physical values (SI): impactor masses, clearance and the
torsional damper's inertia, support friction and mud damping. A `DesignSpace`
fixes the bounds and which parameters are free, and maps between a `Design` and
an unconstrained parameter dict that an optimiser (optax) may move anywhere:

- impactor masses keep a fixed total ``M``: ``m = floor + (M - n floor) softmax(z)``;
- each bounded scalar: ``x = lo + (hi - lo) sigmoid(z)``.

``design -> case`` (`DesignSpace.apply`) is a pure jax function, so
``unconstrained -> design -> case -> simulator -> objective`` is differentiable end to end.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from drilljax.model.case import Case, get, replace

SCALARS = {  # design field -> case key
    "clearance": "impactors.clearance",
    "damper_inertia": "torsional_damper.inertia",
    "damper_friction": "torsional_damper.friction",
    "damper_damping": "torsional_damper.damping",
}
FIELDS = ("masses", *SCALARS)
UNITS = {"masses": "kg", "clearance": "m", "damper_inertia": "kg m^2", "damper_friction": "1",
         "damper_damping": "N m s/rad"}


class Design(eqx.Module):
    """Physical design values (SI)."""

    masses: Float[Array, " n"]  # kg, one per impactor, top to bottom
    clearance: Float[Array, ""]  # m
    damper_inertia: Float[Array, ""]  # kg m^2
    damper_friction: Float[Array, ""]  # -, mu_A
    damper_damping: Float[Array, ""]  # N m s/rad, c_M

    @classmethod
    def of(cls, case: Case) -> Design:
        """The design a case has now."""
        return cls(case.impactors.masses, *(get(case, k) for k in SCALARS.values()))


def _logit(p):
    return jnp.log(p) - jnp.log1p(-p)


class DesignSpace(eqx.Module):
    """Bounds, fixed total mass and the set of free parameters (all static).

    ``bounds`` maps each free scalar field to ``(lo, hi)``; ``free`` lists the
    fields the optimiser moves (``"masses"`` and/or keys of `SCALARS`); the others
    keep the base case's values.
    """

    free: tuple[str, ...] = eqx.field(static=True)
    total_mass: float = eqx.field(static=True, default=286.2)  # kg
    mass_floor: float = eqx.field(static=True, default=1.0)  # kg per impactor
    bounds: tuple[tuple[str, float, float], ...] = eqx.field(static=True, default=(
        ("clearance", 0.002, 0.030),
        ("damper_inertia", 0.05, 4.0),
        ("damper_friction", 0.001, 0.6),
        ("damper_damping", 0.1, 200.0),
    ))

    def __check_init__(self):
        unknown = [f for f in self.free if f not in FIELDS]
        if unknown:
            raise ValueError(f"free: unknown design field {unknown[0]!r}; choose from {', '.join(FIELDS)}")
        for name, lo, hi in self.bounds:
            if name not in SCALARS:
                raise ValueError(f"bounds: unknown design field {name!r}")
            if not lo < hi:
                raise ValueError(f"bounds.{name}: need lo < hi, got {lo} >= {hi}")
        if self.mass_floor < 0 or self.total_mass <= 0:
            raise ValueError("total_mass must be > 0 and mass_floor >= 0")

    def bound(self, name: str) -> tuple[float, float]:
        return next((lo, hi) for n, lo, hi in self.bounds if n == name)

    def to_unconstrained(self, design: Design) -> dict:
        """The free parameters of `design` as an unconstrained dict."""
        z = {}
        for f in self.free:
            x = getattr(design, f)
            if f == "masses":
                n = x.shape[0]
                if not n * self.mass_floor < self.total_mass:
                    raise ValueError(f"masses: {n} impactors x floor {self.mass_floor} kg"
                                     f" >= total {self.total_mass} kg")
                p = (x - self.mass_floor) / (self.total_mass - n * self.mass_floor)
                logp = jnp.log(jnp.clip(p, 1e-12))
                z[f] = logp - jnp.mean(logp)
            else:
                lo, hi = self.bound(f)
                z[f] = _logit(jnp.clip((x - lo) / (hi - lo), 1e-9, 1 - 1e-9))
        return z

    def to_design(self, z: dict, base: Design) -> Design:
        """The design with the free fields taken from unconstrained `z`, the rest from `base`."""
        d = base
        for f in self.free:
            if f == "masses":
                n = z[f].shape[0]
                x = self.mass_floor + (self.total_mass - n * self.mass_floor) * jax.nn.softmax(z[f])
            else:
                lo, hi = self.bound(f)
                x = lo + (hi - lo) * jax.nn.sigmoid(z[f])
            d = eqx.tree_at(lambda d, f=f: getattr(d, f), d, x)
        return d

    def apply_unconstrained(self, case: Case, z: dict) -> Case:
        """``case`` with the design given by unconstrained `z` (differentiable in `z`)."""
        return apply(case, self.to_design(z, Design.of(case)))


def apply(case: Case, design: Design) -> Case:
    """A copy of `case` with `design`'s values (differentiable in `design`)."""
    masses = jnp.asarray(design.masses, dtype=float)
    if masses.shape != case.impactors.masses.shape:
        raise ValueError(f"masses: expected {case.impactors.masses.shape[0]} impactors, got {masses.shape[0]}")
    case = eqx.tree_at(lambda c: c.impactors.masses, case, masses)
    for f, key in SCALARS.items():
        case = replace(case, key, getattr(design, f))
    return case


def design_overrides(design: Design) -> list[str]:
    """``--set`` assignments that write `design` into a case file."""
    masses = ", ".join(f"{float(m):.6g}" for m in design.masses)
    out = [f"impactors.masses=[{masses}]"]
    out += [f"{key}={float(getattr(design, f)):.9g}" for f, key in SCALARS.items()]
    return out
