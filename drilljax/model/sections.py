"""Cross-section properties of a hollow circular tube (drill pipe, drill collar).

All inputs and outputs are SI: metres, kilograms, pascals.
"""

import jax.numpy as jnp


def area(outer_diameter, inner_diameter):
    """Cross-section area `A` (m^2) of a tube."""
    return jnp.pi / 4.0 * (outer_diameter**2 - inner_diameter**2)


def second_moment(outer_diameter, inner_diameter):
    """Diametral second moment of area `I` (m^4); the polar one is `2 I`."""
    return jnp.pi / 64.0 * (outer_diameter**4 - inner_diameter**4)


def shear_coefficient(outer_diameter, inner_diameter, poisson_ratio):
    r"""Timoshenko shear coefficient of a hollow circular tube (Cowper, 1966).

    $$\kappa = \frac{6(1+\nu)(1+m^2)^2}{(7+6\nu)(1+m^2)^2 + (20+12\nu)m^2},
    \qquad m = d_i / d_o.$$

    It reduces to `6(1+nu)/(7+6nu)` (0.886 for steel) for a solid shaft and to
    `2(1+nu)/(4+3nu)` (0.53) for a thin-walled tube.
    """
    m2 = (inner_diameter / outer_diameter) ** 2
    nu = poisson_ratio
    return 6.0 * (1.0 + nu) * (1.0 + m2) ** 2 / (
        (7.0 + 6.0 * nu) * (1.0 + m2) ** 2 + (20.0 + 12.0 * nu) * m2
    )


def shear_modulus(youngs_modulus, poisson_ratio):
    """Isotropic shear modulus `G = E / (2 (1 + nu))` (Pa)."""
    return youngs_modulus / (2.0 * (1.0 + poisson_ratio))
