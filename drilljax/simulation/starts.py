"""Initial states of a simulation: at rest, in steady rotation, riding the walls, and random.

`initial_state` gives the case's own start (`simulation.start`); `riding_start` the synchronous
whirl with every impactor on its wall (also the start of the fixed-point solve of
`drilljax.analysis.steady`); `random_initial_state` moves every impactor to a random point of
its cup. Impacting motion is chaotic: a metric over a finite window depends on where the
impactors start, so an ensemble runs each design from the same set of random starts (common
random numbers), and differences between designs are not swamped by differences between starts.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from drilljax.io.schema import STARTS
from drilljax.model.case import Case
from drilljax.physics.bit import bit_torque
from drilljax.simulation.dynamics import State, VectorField, build_vector_field


def initial_state(vf: VectorField, start: str = "rest") -> State:
    """The state at t = 0, each impactor at the centre of its cup and moving with it.

    - ``"rest"``: the whole string, bit, impactors and damper at rest while the top
      drive already turns at the spin speed (twist rate ``-spin`` at every node,
      zero twist): the bit starts stuck, as when rotation starts on bottom. "At rest"
      holds as far as the kept torsional modes can express a rigid rotation against a
      fixed top: with a few modes (8 in `da`) the bit and the stations start within about
      0.1 rad/s of rest, a transient of a few milliseconds. With a spin-up
      (`top_drive`) the top drive starts at rest too (twist rate zero).
    - ``"rotating"``: steady rotation at the spin speed, wound up by the mud drag
      and the sliding bit torque at that speed, and whirling on the linear
      steady-state orbit of the unbalance (`synchronous_response`), so that a run
      without impactors starts on its limit orbit instead of exciting the
      string's slow, overdamped pendulum modes; each impactor at the centre of
      its cup, moving laterally with it and spinning with the collar.
    - ``"straight"``: the same steady rotation with the string straight and still
      laterally, so that the unbalance whirl builds up from zero (the usual zero initial
      conditions of a lateral simulation); each impactor at rest at the centre of its
      cup, spinning with the collar.
    - ``"riding"``: that rotation whirling synchronously with every impactor riding
      its wall on the outer side of its station (`riding_start`, also the start of the
      fixed-point solve); without impactors, ``"rotating"``.
    """
    m, nl = vf.model, vf.n_lat
    ni = vf.n_imp
    if start in ("rotating", "straight"):
        tob = bit_torque(vf.bit_law, vf.spin, vf.bit_static, vf.bit_ratio, vf.bit_lambda,
                         speed_width=vf.angular_width, decay_speed=vf.coulomb_decay)
        qt = (vf.spin * m.f0_per_spin + m.tor_rows[vf.bit_row] * tob) / m.lam_tor
        qdt = jnp.zeros_like(qt)
        body = vf.spin
        if start == "rotating":
            qv, qw, dv, dw = synchronous_response(vf, qt)
        else:
            qv = qw = dv = dw = jnp.zeros(nl)
    elif start == "rest":
        qt = jnp.zeros_like(m.lam_tor)
        qdt = -vf.top_drive(0.0)[1] * m.rigid_tor  # absolute speed zero at every free node
        body = jnp.zeros(())
        qv = qw = dv = dw = jnp.zeros(nl)
    elif start == "riding":
        return riding_start(vf)
    else:
        raise ValueError(f"start: must be one of {', '.join(map(repr, STARTS))}, got {start!r}")
    q, qd = jnp.concatenate([qv, qw, qt]), jnp.concatenate([dv, dw, qdt])
    # Each impactor at the centre of its cup and moving with it: the cups are displaced and
    # moving on the unbalance orbit of the "rotating" start.
    st_pos, st_vel, _ = vf.station_motion(q, qd)
    return State(
        q=q, qd=qd, imp_pos=st_pos, imp_vel=st_vel,
        imp_spin=jnp.full((ni,), body), damper_speed=body * jnp.ones(()), dissipated=jnp.zeros(()),
    )


def synchronous_response(vf: VectorField, qt, phasors=None, added_mass=None):
    """Linear steady response of the string (no impactors) to its rotating unbalance at t = 0,
    plus synchronously rotating lateral loads `phasors` (ni,) complex, ``F_y + i F_z`` at
    t = 0 at each impactor station, with point masses `added_mass` (ni,) kg at the stations
    turning rigidly with it (their centripetal load): modal ``(q_v, q_w, dq_v, dq_w)`` at t = 0.

    Solves the complex synchronous problem ``(Lambda - W^2 + i W C) Q_v + i W^2 g Q_w + k_c Q_w = F``,
    ``-i W^2 g Q_v - k_c Q_v + (Lambda - W^2 + i W C) Q_w = -i F`` for spin ``W``, with the
    unbalance phasor at the collar's initial rotation angle. With neither `phasors` nor
    `added_mass` it is the unbalance orbit of the ``rotating`` start.
    """
    m, W, nl = vf.model, vf.spin, vf.n_lat
    D = jnp.diag(m.lam_lat) - W**2 * jnp.eye(nl) + 1j * W * m.c_lat
    S = m.station_lat[: vf.n_imp]
    if added_mass is not None:
        D = D - W**2 * (S.T * added_mass) @ S
    G = 1j * W**2 * m.gyro + m.kc
    A = jnp.block([[D, G], [-G, D]])
    angle0 = (m.tor_rows @ qt)[vf.unbalance_row]
    f = vf.unbalance_me * W**2 * jnp.exp(1j * angle0) * m.lat_rows[vf.unbalance_row]
    if phasors is not None:
        f = f + S.T @ phasors
    Q = jnp.linalg.solve(A, jnp.concatenate([f, -1j * f]))
    return jnp.real(Q[:nl]), jnp.real(Q[nl:]), jnp.real(1j * W * Q[:nl]), jnp.real(1j * W * Q[nl:])


def riding_start(vf: VectorField, iterations: int = 6) -> State:
    """A wall-riding whirl: the start of ``simulation.start = 'riding'`` and of the fixed point's
    Newton solve (`drilljax.analysis.steady`).

    Each impactor rides its cup's wall on the outer side of its station ``p`` and
    turns rigidly with the collar, pressing on it with its centripetal force
    ``m spin^2 (p + clearance u)`` (``u = p / |p|``). The string's linear response
    to those loads and the unbalance is solved exactly for the part proportional
    to ``p`` (an added mass) and by a few passes for the direction ``u``; each
    impactor's penetration is then set from the Hertz law for its force.
    """
    y = initial_state(vf, "rotating")
    ni = vf.n_imp
    if ni == 0:
        return y
    m, nl = vf.model, vf.n_lat
    qt = y.q[2 * nl:]
    S = m.station_lat[:ni]

    def stations(q):
        p = jnp.stack([S @ q[:nl], S @ q[nl:2 * nl]], -1)
        return p, p / jnp.sqrt(jnp.sum(p**2, -1, keepdims=True) + 1e-30)

    def respond(q):
        _, u = stations(q)
        load = (vf.imp_mass * vf.spin**2 * vf.clearance)[:, None] * u
        return synchronous_response(vf, qt, load[:, 0] + 1j * load[:, 1], vf.imp_mass)

    def step(q, _):
        qv, qw, _, _ = respond(q)
        return jnp.concatenate([qv, qw, qt]), None

    q, _ = jax.lax.scan(step, y.q, None, length=iterations)
    qv, qw, dv, dw = respond(q)
    q = jnp.concatenate([qv, qw, qt])
    p, u = stations(q)
    normal = vf.imp_mass * vf.spin**2 * jnp.sqrt(jnp.sum((p + vf.clearance[:, None] * u) ** 2, -1))
    pos = p + (vf.clearance + (normal / vf.k_contact) ** (2 / 3))[:, None] * u
    vel = vf.spin * jnp.stack([-pos[:, 1], pos[:, 0]], -1)
    return State(q=q, qd=jnp.concatenate([dv, dw, y.qd[2 * nl:]]), imp_pos=pos, imp_vel=vel,
                 imp_spin=y.imp_spin, damper_speed=y.damper_speed, dissipated=y.dissipated)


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


@eqx.filter_jit
def case_initial_state(case: Case) -> State:
    """The state at t = 0 of a run of `case` from its own start (`simulation.start`,
    `initial_state`), e.g. to perturb it before a run. One compiled program (model build
    included) per case layout, like `drilljax.simulation.simulate.simulate`."""
    return initial_state(build_vector_field(case), case.simulation.start)


def case_start(case: Case, key=None, spread: float = DEFAULT_SPREAD) -> State | None:
    """The start of a run of `case`: ``None`` (the case's own start) without a PRNG `key`,
    else the random start `random_initial_state` draws from it (compiled as one program)."""
    if key is None:
        return None
    return _case_random_start(case, key, spread)


@eqx.filter_jit
def _case_random_start(case: Case, key, spread: float) -> State:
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
