r"""A plain-NumPy port of `drilljax.simulation.dynamics.VectorField.__call__` on a flat state vector.

It exists to drive SciPy's `solve_ivp` with the same right-hand side as the JAX
model (see `benchmarks/bench_simulate.py`) and as an independent reading of the
physics (checked against JAX in `tests/test_numpy_model.py`). Nothing here calls
JAX: the parameters are copied once, with ``np.asarray``, from a built
`VectorField`, and every force law is written out again in NumPy, vectorised over
the impactors.

Flat state layout (that of ``jax.flatten_util.ravel_pytree(initial_state(vf, ...))``,
i.e. the `State` fields in declaration order, each C-ravelled), with
``n = 2 n_lat + n_tor`` and ``ni`` impactors:

====================  ==========  =====================================
slice                 size        meaning
====================  ==========  =====================================
q                     n           modal coordinates ``[q_v, q_w, q_t]``
qd                    n           their rates
imp_pos               2 ni        impactor centre (y, z), row-major (ni, 2)
imp_vel               2 ni        its velocity
imp_spin              ni          impactor absolute spin, rad/s
damper_speed          1           torsional damper absolute speed, rad/s
dissipated            1           energy dissipated so far, J
====================  ==========  =====================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drilljax.io.schema import BIT_MODELS, DAMPING_LAWS

# --- smoothing (drilljax.physics.smoothing) -------------------------------------------------------------


def smooth_sign(x, width):
    """``tanh(x / width)``."""
    return np.tanh(x / width)


def smooth_abs(x, width):
    """``sqrt(x^2 + width^2) - width``."""
    return np.sqrt(x * x + width * width) - width


def smooth_ramp(x, width):
    """``width * softplus(x / width)``, softplus evaluated stably as ``logaddexp(x, 0)`` (as JAX does)."""
    return width * np.logaddexp(x / width, 0.0)


# --- force laws (drilljax.physics.contact, drilljax.physics.bit) ------------------------------------------------


def _dot2(a, b):
    """Row-wise dot product of two (ni, 2) arrays."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]


def impact_forces(rel_pos, rel_vel, collar_speed, impactor_speed, clearance, k, alpha, friction,
                  r_impactor, r_housing, gap_width, speed_width, normal_width=1e-2,
                  damping_along="relative_velocity"):
    """Hertz + Hunt–Crossley (along the full relative velocity, or the normal only) + tanh friction,
    per impactor.

    `rel_pos`, `rel_vel`: (ni, 2) impactor relative to its collar station; speeds (ni,).
    Returns ``(force_on_collar (ni, 2), torque_on_collar (ni,), torque_on_impactor (ni,),
    penetration delta_s (ni,), dissipated power (ni,))``; the force on each impactor is
    ``-force_on_collar``.
    """
    if damping_along not in DAMPING_LAWS:
        raise ValueError(f"damping_along: must be one of {', '.join(map(repr, DAMPING_LAWS))}, got {damping_along!r}")
    d2 = _dot2(rel_pos, rel_pos)
    centred = d2 == 0.0
    d_safe = np.sqrt(np.where(centred, 1.0, d2))
    dist = np.where(centred, 0.0, d_safe)
    n = np.where(centred[:, None], 0.0, rel_pos / d_safe[:, None])  # unit vector collar -> impactor
    t = np.stack([-n[:, 1], n[:, 0]], axis=-1)

    delta = dist - clearance
    delta_s = smooth_ramp(delta, gap_width)
    elastic = k * delta_s**1.5  # Hertz, N
    damping = 1.5 * alpha * elastic  # Hunt–Crossley c, N s/m
    v_n = _dot2(rel_vel, n)
    normal = elastic * smooth_ramp(1.0 + 1.5 * alpha * v_n, normal_width)  # friction's normal load, clipped >= 0

    slip = collar_speed * r_housing - impactor_speed * r_impactor - _dot2(rel_vel, t)
    tangential = friction * normal * smooth_sign(slip, speed_width)  # along t on the impactor

    damped = v_n[:, None] * n if damping_along == "normal" else rel_vel  # the velocity that is damped
    force_on_collar = elastic[:, None] * n + damping[:, None] * damped - tangential[:, None] * t
    p_diss = damping * _dot2(damped, damped) + tangential * slip  # c |v|^2 + mu N sign_s(slip) slip
    return force_on_collar, -r_housing * tangential, r_impactor * tangential, delta_s, p_diss


def coulomb_torque(omega, static_torque, sliding_ratio, speed_width, decay_speed):
    t_sld = sliding_ratio * static_torque
    excess = (static_torque - t_sld) * np.exp(-smooth_abs(omega, speed_width) / decay_speed)
    return -smooth_sign(omega, speed_width) * (t_sld + excess)


def stribeck_torque(omega, static_torque, lam, speed_width):
    return -static_torque / (1.0 + lam * smooth_abs(omega, speed_width)) * smooth_sign(omega, speed_width)


def bit_torque(model, omega, static_torque, sliding_ratio, lam, speed_width, decay_speed):
    if model == "coulomb":
        return coulomb_torque(omega, static_torque, sliding_ratio, speed_width, decay_speed)
    if model == "stribeck":
        return stribeck_torque(omega, static_torque, lam, speed_width)
    if model == "none":
        return 0.0 * omega
    raise ValueError(f"unknown bit torque model {model!r}")


def damper_coupling_torque(relative_speed, damping, friction_torque, speed_width):
    """Torque of the damper on the collar base, ``c_M rel + T_A tanh(rel / w)``, rel = damper - bit speed."""
    return damping * relative_speed + friction_torque * smooth_sign(relative_speed, speed_width)


def top_drive(spin, spin_up, t):
    """``(speed, acceleration, angle)`` of the top drive: the smoothstep spin-up over `spin_up` s."""
    if spin_up <= 0 or t >= spin_up:
        return spin, 0.0, spin * (t - 0.5 * max(spin_up, 0.0))
    x = t / spin_up
    return spin * x**2 * (3.0 - 2.0 * x), 6.0 * spin / spin_up * x * (1.0 - x), spin * spin_up * x**3 * (1.0 - 0.5 * x)


# --- the vector field ---------------------------------------------------------------------------

_PER_IMPACTOR = ("clearance", "k_contact", "alpha", "friction", "r_impactor", "r_housing")
_SCALARS = ("spin", "damper_inertia", "damper_damping", "damper_friction_torque", "bit_static", "bit_ratio",
            "bit_lambda", "unbalance_me", "gap_width", "sliding_width", "angular_width", "coulomb_decay",
            "spin_up")
_MODAL = ("f0_per_spin", "stiffness_op", "rate_ops", "inertia_per_accel")


@dataclass
class NumpyVectorField:
    """``dy/dt`` of the flat state, in NumPy; build it with `from_vector_field`."""

    p: dict  # float parameters (scalars and modal matrices) as NumPy
    n_lat: int
    n_tor: int
    n_imp: int
    bit_model: str
    damper_enabled: bool
    damping_along: str = "relative_velocity"

    def __post_init__(self):
        n, ni = 2 * self.n_lat + self.n_tor, self.n_imp
        edges = np.cumsum([0, n, n, 2 * ni, 2 * ni, ni, 1, 1]).tolist()
        self._slices = [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]

    @classmethod
    def from_vector_field(cls, vf) -> NumpyVectorField:
        p = {k: float(np.asarray(getattr(vf, k))) for k in _SCALARS}
        p.update({k: np.array(getattr(vf, k), dtype=np.float64) for k in _PER_IMPACTOR})
        p.update({k: np.array(getattr(vf.model, k), dtype=np.float64) for k in _MODAL})
        p["station_op"] = np.array(vf.stations.matrix, dtype=np.float64)
        p["point_op"] = np.array(vf.points.matrix, dtype=np.float64)
        p["imp_mass"] = np.array(vf.imp_mass, dtype=np.float64)
        p["imp_inertia"] = np.array(vf.imp_inertia, dtype=np.float64)
        return cls(p, int(vf.n_lat), int(vf.n_tor), int(vf.n_imp), BIT_MODELS[int(vf.bit_law)], bool(vf.damper_enabled),
                   str(vf.damping_along))

    @property
    def size(self) -> int:
        return 2 * (2 * self.n_lat + self.n_tor) + 5 * self.n_imp + 2

    def unpack(self, y):
        """``(q, qd, imp_pos (ni, 2), imp_vel (ni, 2), imp_spin, damper_speed, dissipated)`` (views of `y`)."""
        q, qd, ip, iv, spin, dmp, dis = (y[s] for s in self._slices)
        return q, qd, ip.reshape(-1, 2), iv.reshape(-1, 2), spin, dmp[0], dis[0]

    def __call__(self, t, y):
        p, nl = self.p, self.n_lat
        q, qd, imp_pos, imp_vel, imp_spin, damper_speed, _ = self.unpack(np.asarray(y, dtype=np.float64))
        ni = self.n_imp
        spin, accel, top_angle = top_drive(p["spin"], p["spin_up"], t)

        # Motion at the collar stations (v, w, twist rows) and at the bit and unbalance point.
        st, std = p["station_op"] @ q, p["station_op"] @ qd
        pt, ptd = p["point_op"][:2] @ q, p["point_op"][:2] @ qd
        st_pos = np.stack([st[:ni], st[ni:2 * ni]], axis=-1)
        st_vel = np.stack([std[:ni], std[ni:2 * ni]], axis=-1)
        st_speed = spin + std[2 * ni:]

        # Impactor contact at each collar station.
        rel_pos = imp_pos - st_pos
        f_col, t_col, t_imp, _, p_contact = impact_forces(
            rel_pos, imp_vel - st_vel, st_speed, imp_spin, p["clearance"], p["k_contact"], p["alpha"],
            p["friction"], p["r_impactor"], p["r_housing"], p["gap_width"], p["sliding_width"],
            damping_along=self.damping_along)
        f_imp = -f_col

        # Bit, damper, unbalance (at the collar's own angle: rigid rotation plus twist).
        bit_speed = spin + ptd[0]
        tob = bit_torque(self.bit_model, bit_speed, p["bit_static"], p["bit_ratio"], p["bit_lambda"],
                         p["angular_width"], p["coulomb_decay"])
        rel_damper = damper_speed - bit_speed
        if self.damper_enabled:
            damper = damper_coupling_torque(rel_damper, p["damper_damping"], p["damper_friction_torque"],
                                            p["angular_width"])
        else:
            damper = 0.0
        angle = top_angle + pt[1]
        w = spin + ptd[1]
        unb_y, unb_z = p["unbalance_me"] * w**2 * np.cos(angle), p["unbalance_me"] * w**2 * np.sin(angle)

        # Generalized forces of the station loads and of the bit/damper torque and unbalance.
        station_loads = np.concatenate([f_col[:, 0], f_col[:, 1], t_col])
        point_loads = np.array([tob + damper, 0.0, unb_y, unb_z])

        n = qd.shape[0]
        rate = p["rate_ops"] @ qd  # [C qd; gyroscopic blocks qd]
        damping = rate[:n]
        acc = (p["stiffness_op"] @ q - damping + spin * rate[n:]
               + station_loads @ p["station_op"] + point_loads @ p["point_op"])
        acc[2 * nl:] += spin * p["f0_per_spin"]
        if accel:
            acc[2 * nl:] -= accel * p["inertia_per_accel"]

        # Dissipated power: mud, contact damping and friction, damper coupling.
        dissipation = qd @ damping + p_contact.sum() + damper * rel_damper

        acc_imp = f_imp / p["imp_mass"][:, None]
        spin_imp = t_imp / p["imp_inertia"]
        dmp = -damper / p["damper_inertia"] if self.damper_enabled else 0.0
        return np.concatenate([qd, acc, imp_vel.ravel(), acc_imp.ravel(), spin_imp, [dmp, dissipation]])
