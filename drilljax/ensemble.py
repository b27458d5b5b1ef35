"""Random initial conditions for ensembles (response curves, stochastic gradients, sweeps).

Impacting motion is chaotic: a metric over a finite window depends on where the
impactors start. An ensemble runs each design from the same set of random
starts (common random numbers), so that differences between designs are not
swamped by differences between starts.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .case import Case
from .dynamics import State, VectorField, build_vector_field, initial_state

DEFAULT_SPREAD = 0.9  # start anywhere in the inner 90 % of the cup


def random_offsets(key, n_imp: int, clearance, spin, spread: float = DEFAULT_SPREAD):
    """``(offset, velocity)``, each ``(n_imp, 2)``: where `random_initial_state` puts each
    impactor relative to its collar station (m) and how fast it moves relative to it (m/s).

    The centre is drawn uniformly from the disc of radius ``spread * clearance``, the
    velocity uniformly in direction and with a speed of up to ``spread * clearance * spin``
    (square-root distributed, uniform over the disc of speeds).
    """
    k_r, k_a, k_v, k_b = jax.random.split(key, 4)
    radius = spread * clearance * jnp.sqrt(jax.random.uniform(k_r, (n_imp,)))
    angle = 2 * jnp.pi * jax.random.uniform(k_a, (n_imp,))
    offset = radius[:, None] * jnp.stack([jnp.cos(angle), jnp.sin(angle)], -1)
    speed = spread * clearance * spin * jnp.sqrt(jax.random.uniform(k_v, (n_imp,)))
    heading = 2 * jnp.pi * jax.random.uniform(k_b, (n_imp,))
    return offset, speed[:, None] * jnp.stack([jnp.cos(heading), jnp.sin(heading)], -1)


def random_initial_state(vf: VectorField, key, start: str = "rest", spread: float = DEFAULT_SPREAD) -> State:
    """The case's starting state with every impactor moved to a random point of its cup.

    Each impactor's centre is drawn uniformly from the disc of radius
    ``spread * clearance`` around its collar station (so it starts out of contact)
    and given a random lateral velocity relative to the collar of up to
    ``spread * clearance * spin`` (`random_offsets`). With no impactors this is `initial_state`.
    """
    y = initial_state(vf, start)
    ni = vf.n_imp
    if ni == 0:
        return y
    offset, dv = random_offsets(key, ni, vf.clearance, vf.spin, spread)
    st_pos, st_vel, _ = vf.station_motion(y.q, y.qd)
    return State(q=y.q, qd=y.qd, imp_pos=st_pos + offset, imp_vel=st_vel + dv,
                 imp_spin=y.imp_spin, damper_speed=y.damper_speed, dissipated=y.dissipated)


def case_start(case: Case, key=None, spread: float = DEFAULT_SPREAD) -> State | None:
    """The start of a run of `case`: ``None`` (the case's own start) without a PRNG `key`,
    else the random start `random_initial_state` draws from it."""
    if key is None:
        return None
    return random_initial_state(build_vector_field(case), key, case.simulation.start, spread)


def ensemble_keys(seed: int, n: int):
    """``n`` keys for the random starts of an ensemble; the same seed gives the same starts."""
    return jax.random.split(jax.random.PRNGKey(seed), n)


def start_key(seed: int, index: int):
    """The key of random start `index` (from 0) of seed `seed`: ``ensemble_keys(seed, n)[index]``
    for every ``n > index``, since JAX's (partitionable) threefry splits a key into keys that do
    not depend on how many are drawn. So one start of a sweep's ensemble, or of a
    `drilljax reproduce` run (seed 0), can be rerun on its own (`drilljax simulate --random-start`)."""
    if index < 0:
        raise ValueError(f"random start index must be >= 0, got {index}")
    return ensemble_keys(seed, index + 1)[index]
