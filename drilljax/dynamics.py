r"""The coupled lateral–torsional vector field with impactors and a torsional damper.

State (`State`): modal coordinates of the string and their rates, the planar
motion of every impactor (absolute lateral position and velocity, absolute spin),
the absolute speed of the torsional damper, and the energy dissipated so far.
Lateral motion is in the fixed (inertial) frame; the twist is measured from the
rigid rotation of the top drive ($\Omega t$, or its spin-up `top_drive`), so angles
stay small and precise.

Forces (paper Eqs 2–24): Hunt–Crossley impacts with sliding friction between each
impactor and its collar station (`drilljax.contact`), the collar's mass
unbalance at its own rotation angle (Eqs 11–12), torque on bit (Coulomb or
Stribeck, `drilljax.bit`), the torsional damper on the collar base (Eq. 23),
cross-coupled stiffness, mud damping and the gyroscopic coupling at the spin
speed (`drilljax.reduced`).
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .assembly import collar_stations
from .bit import bit_torque, damper_coupling_torque
from .case import Case
from .contact import contact_stiffness, impact_forces
from .reduced import ReducedModel, reduce
from .schema import STARTS
from .smoothing import safe_norm

CONTACT_REACH = 3.0  # smoothing widths: `VectorField.contact_state`


class State(eqx.Module):
    q: Float[Array, " n"]  # modal coordinates [q_v, q_w, q_t]
    qd: Float[Array, " n"]
    imp_pos: Float[Array, "ni 2"]  # m, absolute (y, z) of each impactor centre
    imp_vel: Float[Array, "ni 2"]  # m/s
    imp_spin: Float[Array, " ni"]  # rad/s, absolute
    damper_speed: Float[Array, ""]  # rad/s, absolute
    # J dissipated by mud damping of the motion relative to the rigid rotation, by contact damping
    # and friction, and in the damper coupling. Not counted: the mud drag of the rigid rotation
    # itself (an input, `f0_per_spin`) and the work of the bit torque.
    dissipated: Float[Array, ""]


class Forces(eqx.Module):
    """Everything the vector field computes at one state (also used for outputs)."""

    lateral: Array  # (rows, 2) lateral displacement at the reduced model's nodes
    lateral_velocity: Array  # (rows, 2)
    twist_rate: Array  # (rows,) twist rate relative to the rigid rotation
    station_pos: Array  # (ns, 2) collar lateral position at each station
    station_vel: Array
    station_speed: Array  # (ns,) absolute collar rotation speed
    rel_pos: Array  # (ns, 2) impactor relative to collar
    contact: dict
    bit_speed: Array
    bit_torque: Array
    damper_torque: Array  # torque of the damper on the collar base
    unbalance: Array  # (2,)
    top_speed: Array  # top-drive speed, rad/s
    top_accel: Array  # top-drive angular acceleration, rad/s^2


class VectorField(eqx.Module):
    """``d(State)/dt`` for one case; a pure function of its fields."""

    model: ReducedModel
    spin: Float[Array, ""]  # rad/s, the top-drive speed (once spun up)
    imp_mass: Float[Array, " ni"]
    imp_inertia: Float[Array, " ni"]
    clearance: Float[Array, ""]
    k_contact: Float[Array, ""]
    alpha: Float[Array, ""]
    friction: Float[Array, ""]
    r_impactor: Float[Array, ""]
    r_housing: Float[Array, ""]
    damper_inertia: Float[Array, ""]
    damper_damping: Float[Array, ""]
    damper_friction_torque: Float[Array, ""]
    bit_static: Float[Array, ""]
    bit_ratio: Float[Array, ""]
    bit_lambda: Float[Array, ""]
    unbalance_me: Float[Array, ""]  # kg m
    gap_width: Float[Array, ""]
    sliding_width: Float[Array, ""]
    angular_width: Float[Array, ""]
    coulomb_decay: Float[Array, ""]
    # Rows of `model.node_op` that the force laws need, gathered once: lateral v, lateral w and
    # twist at every collar station (3 ni, n); twist at the bit, twist at the unbalance point,
    # v and w at the unbalance point (4, n). Motion there is `op @ q`, and a load vector `f` there
    # acts on the modal coordinates as `f @ op`.
    station_op: Float[Array, "3ni n"]
    point_op: Float[Array, "4 n"]
    n_lat: int = eqx.field(static=True)
    n_tor: int = eqx.field(static=True)
    station_rows: np.ndarray = eqx.field(static=True, converter=lambda a: tuple(np.asarray(a).tolist()))
    bit_row: int = eqx.field(static=True)
    unbalance_row: int = eqx.field(static=True)
    bit_model: str = eqx.field(static=True)
    damper_enabled: bool = eqx.field(static=True)
    damping_along: str = eqx.field(static=True, default="relative_velocity")  # contact damping direction
    spin_up: float = eqx.field(static=True, default=0.0)  # s, `top_drive`

    @property
    def rows(self) -> np.ndarray:
        """Row of each impactor's collar station in the reduced model's node list."""
        return np.asarray(self.station_rows, dtype=int)

    @property
    def n_imp(self) -> int:
        return int(self.imp_mass.shape[0])

    def top_drive(self, t):
        """``(angle, speed, acceleration)`` of the top drive at time `t` (rad, rad/s, rad/s^2).

        With ``spin_up = T > 0`` the speed follows ``spin (3x^2 - 2x^3)``, ``x = t / T``, from rest
        to `spin` with no jump in acceleration at either end, and then stays at `spin`; the angle
        is its integral, ``spin T (x^3 - x^4 / 2)``, then ``spin (t - T / 2)``. With ``T = 0`` it
        turns at `spin` from t = 0."""
        if self.spin_up <= 0:  # static
            return self.spin * t, self.spin, jnp.zeros(())
        T = self.spin_up
        x = jnp.clip(t / T, 0.0, 1.0)
        ramp = t < T
        speed = jnp.where(ramp, self.spin * x**2 * (3.0 - 2.0 * x), self.spin)
        accel = jnp.where(ramp, 6.0 * self.spin / T * x * (1.0 - x), 0.0)
        angle = jnp.where(ramp, self.spin * T * x**3 * (1.0 - 0.5 * x), self.spin * (t - 0.5 * T))
        return angle, speed, accel

    def string_motion(self, y: State):
        """Lateral displacement/velocity (rows, 2) and twist/twist rate (rows,) at the model's nodes."""
        r = self.model.lat_rows.shape[0]
        s, sd = self.model.node_op @ y.q, self.model.node_op @ y.qd  # (3 rows,) each: [v; w; twist]
        pos = jnp.stack([s[:r], s[r:2 * r]], axis=-1)
        vel = jnp.stack([sd[:r], sd[r:2 * r]], axis=-1)
        return pos, vel, s[2 * r:], sd[2 * r:]

    def station_motion(self, q, qd, top_speed=None):
        """Lateral position and velocity (ni, 2) and absolute rotation speed (ni,) of the collar
        at each impactor station, the top drive turning at `top_speed` (default `spin`)."""
        ni = self.n_imp
        st, std = self.station_op @ q, self.station_op @ qd  # (3 ni,) each: [v; w; twist]
        pos = jnp.stack([st[:ni], st[ni:2 * ni]], axis=-1)
        vel = jnp.stack([std[:ni], std[ni:2 * ni]], axis=-1)
        return pos, vel, (self.spin if top_speed is None else top_speed) + std[2 * ni:]

    def forces(self, t, y: State) -> Forces:
        pos, vel, _, twist_rate = self.string_motion(y)  # every node (outputs); unused by `__call__`
        top_angle, top_speed, top_accel = self.top_drive(t)
        st_pos, st_vel, st_speed = self.station_motion(y.q, y.qd, top_speed)
        pt, ptd = self.point_op[:2] @ y.q, self.point_op[:2] @ y.qd  # twist at the bit and the unbalance point
        rel_pos = y.imp_pos - st_pos
        c = impact_forces(
            rel_pos, y.imp_vel - st_vel, st_speed, y.imp_spin, self.clearance, self.k_contact,
            self.alpha, self.friction, self.r_impactor, self.r_housing,
            gap_width=self.gap_width, speed_width=self.sliding_width, damping_along=self.damping_along,
        )
        bit_speed = top_speed + ptd[0]
        tob = bit_torque(self.bit_model, bit_speed, self.bit_static, self.bit_ratio, self.bit_lambda,
                         speed_width=self.angular_width, decay_speed=self.coulomb_decay)
        if self.damper_enabled:
            damper = damper_coupling_torque(y.damper_speed - bit_speed, self.damper_damping,
                                            self.damper_friction_torque, speed_width=self.angular_width)
        else:
            damper = jnp.zeros(())
        angle = top_angle + pt[1]
        w = top_speed + ptd[1]
        unb = self.unbalance_me * w**2 * jnp.stack([jnp.cos(angle), jnp.sin(angle)])
        return Forces(pos, vel, twist_rate, st_pos, st_vel, st_speed, rel_pos, c, bit_speed, tob, damper, unb,
                      top_speed, top_accel)

    def __call__(self, t, y: State, args=None) -> State:
        return self.rates(y, self.forces(t, y))

    def rates(self, y: State, f: Forces) -> State:
        """The state derivative at `y`, given its forces `f` (`forces` at the same time)."""
        m, n = self.model, self.model.stiffness_op.shape[0]
        fc = f.contact["force_on_collar"]
        station_loads = jnp.concatenate([fc[:, 0], fc[:, 1], f.contact["torque_on_collar"]])
        point_loads = jnp.stack([f.bit_torque + f.damper_torque, jnp.zeros(()), f.unbalance[0], f.unbalance[1]])
        rate = m.rate_ops @ y.qd  # [C qd; g-blocks qd]
        damping = rate[:n]
        acc = (m.stiffness_op @ y.q - damping + f.top_speed * rate[n:]
               + station_loads @ self.station_op + point_loads @ self.point_op)
        # mud drag of the rigid rotation, and the inertia of the string that the top drive accelerates
        tor = f.top_speed * m.f0_per_spin
        acc = acc.at[2 * self.n_lat:].add(tor - f.top_accel * m.inertia_per_accel if self.spin_up > 0 else tor)
        p_mud, p_contact, p_damper = self.dissipated_powers(y, f, damping)
        dissipation = p_mud + p_contact + p_damper
        acc_imp = f.contact["force_on_impactor"] / self.imp_mass[:, None]
        spin_imp = f.contact["torque_on_impactor"] / self.imp_inertia
        dmp = -f.damper_torque / self.damper_inertia if self.damper_enabled else jnp.zeros(())
        return State(
            q=y.qd, qd=acc, imp_pos=y.imp_vel, imp_vel=acc_imp,
            imp_spin=spin_imp, damper_speed=dmp, dissipated=dissipation,
        )

    def dissipated_powers(self, y: State, f: Forces, damping=None):
        """``(mud, contact, damper)``, W: the power dissipated by mud damping of the motion
        relative to the rigid rotation, by contact damping and friction (the contact forces'
        work on collar and impactor, elastic part excluded) and in the damper coupling.
        `damping` (``C qd``, the first block of ``rate_ops @ qd``) may be passed to reuse it."""
        if damping is None:
            damping = (self.model.rate_ops @ y.qd)[: self.model.stiffness_op.shape[0]]
        return (y.qd @ damping, jnp.sum(f.contact["dissipated_power"]),
                f.damper_torque * (y.damper_speed - f.bit_speed))

    def contact_state(self, f: Forces):
        """1.0 for each impactor in contact, else 0.0: within `CONTACT_REACH` smoothing widths
        of its wall (``delta > -3 gap_width``), where the smoothed law still carries
        ``k (0.049 gap_width)^1.5`` (0.6 N for the default steel contact). ``delta > 0`` would
        miss impactors that ride the wall under a light load: their penetration settles
        within the smoothing width, below zero (-0.3 to -0.9 um at 16-35 N in `da` at 3 mm)."""
        delta = safe_norm(f.rel_pos) - self.clearance
        return (delta > -CONTACT_REACH * self.gap_width).astype(float)

    def energy(self, y: State, f: Forces | None = None):
        """Mechanical energy (J) relative to the rigid rotation at the spin speed: modal kinetic
        and strain energy of the string, impactor kinetic energy (translation, and spin
        relative to the spin speed), the damper's kinetic energy relative to the spin speed,
        Hertz contact potential. Pass `f` (`forces` at `y`, any time) to reuse it.

        Everything at rest reads the same as the rigid rotation's ``0.5 J spin^2`` per body.
        It changes by minus the dissipated power plus the power of the loads not counted as
        dissipation (bit torque, unbalance, mud drag of the rigid rotation, and the cross-coupled
        stiffness, not conservative: ``qd_w . (kc q_v) - qd_v . (kc q_w)`` with `ReducedModel.kc`), and, with friction
        between impactor and collar while the string turns, by the spin times the friction
        couple ``tangential (R2 - R1)``: the twist is measured from the rigid rotation but the
        lateral motion is not, so the part of the contact's moment that turns the impactors'
        orbit does not appear in this energy. During a spin-up (`top_drive`) the string's
        motion is counted relative to the accelerating top drive and the rest relative to the
        full spin, and the top drive's work is not counted: the balance closes only after it."""
        lam = jnp.concatenate([self.model.lam_lat, self.model.lam_lat, self.model.lam_tor])
        f = self.forces(0.0, y) if f is None else f
        delta = f.contact["penetration"]
        return (0.5 * jnp.sum(y.qd**2) + 0.5 * jnp.sum(lam * y.q**2)
                + 0.5 * jnp.sum(self.imp_mass * jnp.sum(y.imp_vel**2, -1))
                + 0.5 * jnp.sum(self.imp_inertia * (y.imp_spin - self.spin)**2)
                + 0.5 * self.damper_inertia * (y.damper_speed - self.spin)**2 * self.damper_enabled
                + 0.4 * self.k_contact * jnp.sum(delta**2.5))


def spun_up(vf: VectorField) -> VectorField:
    """`vf` with the top drive at `spin` from t = 0 (no `top_drive` spin-up): the vector field
    that steady states and periodic orbits, which are about rotation at full speed, are taken of."""
    return dataclasses.replace(vf, spin_up=0.0)


def build_vector_field(case: Case) -> VectorField:
    """The `VectorField` of a case: reduced model plus force-law parameters."""
    sim, sm = case.simulation, case.smoothing
    model = reduce(case, sim.lateral_modes, sim.torsional_modes)
    imp, td, collar = case.impactors, case.torsional_damper, case.collar
    stations = collar_stations(case)
    masses = imp.masses if imp.enabled else imp.masses[:0]
    n_imp = masses.shape[0]
    r2 = imp.radius + imp.clearance
    k = contact_stiffness(imp.radius, r2, imp.youngs_modulus, imp.poisson_ratio,
                          collar.youngs_modulus, collar.poisson_ratio)
    rows = model.rows(stations.tolist()[:n_imp]) if n_imp else np.zeros(0, int)
    bit_row = int(model.rows([case.node("B")])[0])
    unb_row = int(model.rows([case.node(case.unbalance.point)])[0])
    r = model.lat_rows.shape[0]
    return VectorField(
        model=model,
        spin=case.spin,
        spin_up=case.operation.spin_up,
        imp_mass=masses,
        imp_inertia=0.5 * masses * imp.radius**2,
        clearance=imp.clearance,
        k_contact=k,
        alpha=imp.alpha,
        friction=imp.friction,
        r_impactor=imp.radius,
        r_housing=r2,
        damper_inertia=td.inertia,
        damper_damping=td.damping,
        damper_friction_torque=td.friction * td.mass * case.gravity * td.friction_radius,
        bit_static=case.bit_static_torque,
        bit_ratio=case.bit.sliding_ratio,
        bit_lambda=case.bit.stribeck_lambda,
        unbalance_me=case.unbalance.mass * case.unbalance.eccentricity,
        gap_width=sm.gap,
        sliding_width=sm.sliding_speed,
        angular_width=sm.angular_speed,
        coulomb_decay=sm.coulomb_decay,
        station_op=model.node_op[np.concatenate([rows, r + rows, 2 * r + rows])],
        point_op=model.node_op[np.array([2 * r + bit_row, 2 * r + unb_row, unb_row, r + unb_row])],
        n_lat=int(model.lam_lat.shape[0]),
        n_tor=int(model.lam_tor.shape[0]),
        station_rows=rows,
        bit_row=bit_row,
        unbalance_row=unb_row,
        bit_model=case.bit.model,
        damper_enabled=case.torsional_damper.enabled,
        damping_along=imp.damping_along,
    )


def initial_state(vf: VectorField, start: str = "rest") -> State:
    """The state at t = 0, each impactor at the centre of its cup and moving with it.

    - ``"rest"``: the whole string, bit, impactors and damper at rest while the top
      drive already turns at the spin speed (twist rate ``-spin`` at every node,
      zero twist): the bit starts stuck, as when rotation starts on bottom. "At rest"
      holds as far as the kept torsional modes can express a rigid rotation against a
      fixed top: in `da` (8 modes) the bit starts at 0.082 rad/s and the stations at
      -0.08 to +0.08 rad/s, a transient of a few milliseconds. With a spin-up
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
      its wall on the outer side of its station (`drilljax.steady.initial_guess`, the
      start of the fixed-point solve); without impactors, ``"rotating"``.
    """
    m, nl = vf.model, vf.n_lat
    ni = vf.n_imp
    if start in ("rotating", "straight"):
        tob = bit_torque(vf.bit_model, vf.spin, vf.bit_static, vf.bit_ratio, vf.bit_lambda,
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
        from .steady import initial_guess  # the riding whirl is the steady-state module's business

        return initial_guess(vf)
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
    plus synchronously rotating lateral loads `phasors` (rows,) complex, ``F_y + i F_z`` at
    t = 0 at each model row, with point masses `added_mass` (rows,) kg turning rigidly with it
    (their centripetal load): modal ``(q_v, q_w, dq_v, dq_w)`` at t = 0.

    Solves the complex synchronous problem ``(Lambda - W^2 + i W C) Q_v + i W^2 g Q_w + k_c Q_w = F``,
    ``-i W^2 g Q_v - k_c Q_v + (Lambda - W^2 + i W C) Q_w = -i F`` for spin ``W``, with the
    unbalance phasor at the collar's initial rotation angle. With neither `phasors` nor
    `added_mass` it is the unbalance orbit of the ``rotating`` start.
    """
    m, W, nl = vf.model, vf.spin, vf.n_lat
    D = jnp.diag(m.lam_lat) - W**2 * jnp.eye(nl) + 1j * W * m.c_lat
    if added_mass is not None:
        D = D - W**2 * (m.lat_rows.T * added_mass) @ m.lat_rows
    G = 1j * W**2 * m.gyro + m.kc
    A = jnp.block([[D, G], [-G, D]])
    angle0 = (m.tor_rows @ qt)[vf.unbalance_row]
    f = vf.unbalance_me * W**2 * jnp.exp(1j * angle0) * m.lat_rows[vf.unbalance_row]
    if phasors is not None:
        f = f + m.lat_rows.T @ phasors
    Q = jnp.linalg.solve(A, jnp.concatenate([f, -1j * f]))
    return jnp.real(Q[:nl]), jnp.real(Q[nl:]), jnp.real(1j * W * Q[:nl]), jnp.real(1j * W * Q[nl:])
