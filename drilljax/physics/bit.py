"""Torque on bit (Eq. 22, Fig. 4) and the torsional-damper coupling torque (Eqs 23–24).

Sign convention: a torque is positive in the direction of the drillstring's
rotation. Bit torques therefore oppose ``omega`` (negative for forward rotation).
Every ``sign`` and ``|.|`` is smoothed with an explicit ``speed_width`` (rad/s, > 0),
so all laws are C-infinity with finite gradients at zero speed.
"""

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from drilljax.io.schema import BIT_MODELS
from drilljax.physics.smoothing import smooth_abs, smooth_sign

__all__ = ["BIT_MODELS", "bit_torque", "coulomb_torque", "damper_coupling_torque", "stribeck_torque"]
_COULOMB, _STRIBECK = BIT_MODELS.index("coulomb"), BIT_MODELS.index("stribeck")


def coulomb_torque(omega: Float[ArrayLike, "..."], static_torque, sliding_ratio, *, speed_width,
                   decay_speed) -> Float[Array, "..."]:
    """Static/sliding Coulomb torque on bit (Fig. 4), N m.

    ``-smooth_sign(omega) * [T_sld + (T_stt - T_sld) exp(-smooth_abs(omega) / decay_speed)]``
    with ``T_sld = sliding_ratio * T_stt``.

    **Arguments:**

    - `omega`: bit rotation speed, rad/s.
    - `static_torque`: ``T_stt``, N m (> 0), the breakaway torque at rest.
    - `sliding_ratio`: ``T_sld / T_stt`` (the paper: 0.8).
    - `speed_width`: rad/s, ``tanh`` width of the sign at zero speed.
    - `decay_speed`: rad/s, speed over which the static excess ``T_stt - T_sld`` decays.

    The paper's law (``T_stt`` at rest, ``T_sld`` once rotating) is the limit
    ``speed_width << decay_speed -> 0``: the peak resisting torque is
    ``T_stt (1 - O((speed_width/decay_speed) ln(decay_speed/speed_width)))`` and is
    reached at a few ``speed_width``; beyond a few ``decay_speed`` the torque is ``T_sld``.
    """
    t_sld = sliding_ratio * static_torque
    excess = (static_torque - t_sld) * jnp.exp(-smooth_abs(omega, speed_width) / decay_speed)
    return -smooth_sign(omega, speed_width) * (t_sld + excess)


def stribeck_torque(omega: Float[ArrayLike, "..."], static_torque, lam, *, speed_width) -> Float[Array, "..."]:
    """Stribeck torque on bit (Eq. 22), ``-T_S0 / (1 + lam |omega|) sign(omega)``, smoothed, N m.

    `omega` rad/s, `static_torque` ``T_S0`` N m, `lam` s/rad, `speed_width` rad/s.
    """
    return -static_torque / (1.0 + lam * smooth_abs(omega, speed_width)) * smooth_sign(omega, speed_width)


def damper_coupling_torque(relative_speed: Float[ArrayLike, "..."], damping, friction_torque, *,
                           speed_width) -> Float[Array, "..."]:
    """Torque of the torsional damper ON THE COLLAR (Eq. 24), N m.

    ``c_M rel + T_A smooth_sign(rel)`` with ``rel = phi_A' - phi_B'`` (damper minus
    collar base speed, rad/s). Eq. 23 puts minus this on the damper,
    ``J_A phi_A'' = -(c_M rel + T_A sign(rel))``: the pair drags both bodies toward a
    common speed.

    **Arguments:**

    - `relative_speed`: ``phi_A' - phi_B'``, rad/s.
    - `damping`: mud damping ``c_M``, N m s/rad.
    - `friction_torque`: support friction torque ``T_A``, N m.
    - `speed_width`: rad/s, ``tanh`` width of the friction sign.
    """
    return damping * relative_speed + friction_torque * smooth_sign(relative_speed, speed_width)


def bit_torque(law, omega, static_torque, sliding_ratio, lam, *, speed_width, decay_speed) -> Float[Array, "..."]:
    """Torque on bit of the law with index `law` in `BIT_MODELS` (the case's `Bit.law`):
    ``"coulomb"``, ``"stribeck"`` (``T_S0 = static_torque``) or ``"none"`` (zero); see the
    individual laws for units. `law` is data, not a Python branch, so that one compiled program
    serves every law (both laws are evaluated and the chosen one selected: exactly its value and
    its gradient)."""
    coulomb = coulomb_torque(omega, static_torque, sliding_ratio, speed_width=speed_width, decay_speed=decay_speed)
    stribeck = stribeck_torque(omega, static_torque, lam, speed_width=speed_width)
    return jnp.where(law == _COULOMB, coulomb, jnp.where(law == _STRIBECK, stribeck, jnp.zeros_like(coulomb)))
