"""Shared helpers of the linear-model tests: clean closed-form cases, exact beam
theory, and unit conversions."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from drilljax.io.casefile import resolve
from drilljax.model.build import build

RPM = 2.0 * math.pi / 60.0  # rad/s per rpm
STEEL = dict(density=8000.0, youngs_modulus=2.1e11, poisson_ratio=0.3)


def tube(od: float, id_: float) -> tuple[float, float]:
    """Area and diametral second moment of a tube."""
    return math.pi / 4 * (od**2 - id_**2), math.pi / 64 * (od**4 - id_**4)


def cowper(od: float, id_: float, nu: float) -> float:
    """Cowper (1966) shear coefficient of a hollow circle, written out independently."""
    m = id_ / od
    return 6 * (1 + nu) * (1 + m**2) ** 2 / ((7 + 6 * nu) * (1 + m**2) ** 2 + (20 + 12 * nu) * m**2)


def beam_case(length: float, od: float, id_: float, elements: int = 40, *, wob: float = 0.0,
              gravity: float = 0.0, tip_mass: float = 0.0, tip_polar_inertia: float = 0.0,
              name: str = "beam", **section):
    """A one-section uniform steel shaft, simply supported laterally at O and B, without
    impactors or damper weight; condition ``da`` so that `wob` is a uniform compression
    (with ``gravity = 0``). Torsion is fixed at O and free at B; axial fixed at both ends.

    A lumped mass at B (`tip_mass`, `tip_polar_inertia`; zero by default, so every such
    case has the same static structure and shares one compilation) adds a tip inertia in
    torsion, and, with gravity, a nearly uniform tension: B is pinned laterally, so its
    mass adds no lateral inertia.
    """
    sec = dict(length=length, outer_diameter=od, inner_diameter=id_, elements=elements, **STEEL)
    sec.update(section)
    raw = dict(
        name=name,
        gravity=gravity,
        operation=dict(condition="da", wob=wob, rpm=0.0),
        sections=dict(shaft=sec),
        impactors=dict(masses=[]),
        torsional_damper=dict(geometry="paper", mass=0.0, enabled=False),
        cross_coupling=dict(points=[]),
        supports=dict(lateral_pins=["B"]),
        lumped_masses=[dict(point="B", mass=tip_mass, polar_inertia=tip_polar_inertia)],
    )
    return build(resolve(raw))


def euler_bernoulli_pp(n, L, E, I, rho, A, tension=0.0):
    """Simply supported Euler–Bernoulli beam under uniform tension (compression < 0), rad/s
    (negative: buckled, ``-sqrt(|w^2|)``)."""
    k = n * math.pi / L
    w2 = (E * I * k**4 + tension * k**2) / (rho * A)
    return math.copysign(math.sqrt(abs(w2)), w2)


def timoshenko_pp(n, L, E, G, kappa, rho, A, I):
    """Lowest root of the exact frequency equation of a simply supported Timoshenko beam
    (mode ``v = sin(k x)``, ``psi = cos(k x)``, ``k = n pi / L``), rad/s:

    ``rho A rho I w^4 - (rho A kappa G A + k^2 (rho I kappa G A + rho A E I)) w^2 + kappa G A E I k^4 = 0``.
    """
    k = n * math.pi / L
    kGA = kappa * G * A
    a = rho * A * rho * I
    b = rho * A * kGA + k**2 * (rho * I * kGA + rho * A * E * I)
    c = kGA * E * I * k**4
    return math.sqrt((b - math.sqrt(b * b - 4 * a * c)) / (2 * a))


def torsion_tip_roots(ratio: float, count: int) -> np.ndarray:
    """First `count` roots beta of ``beta tan(beta) = ratio`` (fixed-free shaft with a tip inertia)."""
    f = lambda b: b * math.sin(b) - ratio * math.cos(b)  # noqa: E731  (same roots, no poles)
    return np.array([brentq(f, (j - 1) * math.pi + 1e-12, (j - 0.5) * math.pi) for j in range(1, count + 1)])


def pct(a, b) -> float:
    """Relative difference |a - b| / |b| in percent."""
    return 100.0 * abs(a - b) / abs(b)
