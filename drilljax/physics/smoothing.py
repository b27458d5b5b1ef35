"""Smooth stand-ins for the non-smooth functions of contact and friction laws.

Each takes its smoothing ``width`` explicitly, in the units of ``x`` (m for gaps,
m/s or rad/s for speeds); the width must be > 0. All are C-infinity with finite
derivatives everywhere, so they are safe under ``grad`` at ``x = 0``, and each tends
to its non-smooth counterpart as ``width -> 0``.
"""

import jax
import jax.numpy as jnp


def smooth_sign(x, width):
    """``tanh(x / width)``: a smooth ``sign(x)``, within ``2 exp(-2|x|/width)`` of it."""
    return jnp.tanh(x / width)


def smooth_abs(x, width):
    """``sqrt(x^2 + width^2) - width``: a smooth ``|x|``, exactly 0 at 0 and within ``width`` of ``|x|``."""
    return jnp.sqrt(x * x + width * width) - width


def smooth_ramp(x, width):
    """``width * softplus(x / width)``: a smooth ``max(x, 0)``, positive, within ``width ln 2`` of it.

    ``jax.nn.softplus`` is evaluated stably (no overflow for ``x >> width``, an
    exponentially small tail for ``x << -width``).
    """
    return width * jax.nn.softplus(x / width)


def safe_norm(v):
    """``|v|`` over the last axis, with a finite gradient (0) at ``v = 0`` (double ``where``:
    e.g. a pinned point, an impactor at its cup's centre). Not a smoothing: exact everywhere."""
    v2 = jnp.sum(v**2, -1)
    return jnp.where(v2 > 0, jnp.sqrt(jnp.where(v2 > 0, v2, 1.0)), 0.0)
