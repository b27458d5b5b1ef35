r"""The coupled lateral–torsional vector field with impactors and a torsional damper.

State (`State`): modal coordinates of the string and their rates, the planar
motion of every impactor (absolute lateral position and velocity, absolute spin),
the absolute speed of the torsional damper, and the energy dissipated so far.
Lateral motion is in the fixed (inertial) frame; the twist is measured from the
rigid rotation of the top drive ($\Omega t$, or its spin-up `top_drive`), so angles
stay small and precise.

Forces (paper Eqs 2–24): Hunt–Crossley impacts with sliding friction between each
impactor and its collar station (`drilljax.physics.contact`), the collar's mass
unbalance at its own rotation angle (Eqs 11–12), torque on bit (Coulomb or
Stribeck, `drilljax.physics.bit`), the torsional damper on the collar base (Eq. 23),
cross-coupled stiffness, mud damping and the gyroscopic coupling at the spin
speed (`drilljax.model.reduced`), and, where the case has a borehole, the wall's contact
with the string and its stabilisers (`drilljax.physics.wall`).
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.scipy.linalg import block_diag
from jaxtyping import Array, Float

from drilljax.model.case import Case
from drilljax.model.reduced import ReducedModel, reduce
from drilljax.physics.bit import bit_torque, damper_coupling_torque
from drilljax.physics.contact import contact_stiffness, impact_forces
from drilljax.physics.smoothing import safe_norm
from drilljax.physics.wall import wall_forces
from drilljax.simulation.state import Forces, PointOps, State, StationOps, WallOps

CONTACT_REACH = 3.0  # smoothing widths: `VectorField.contact_state`


class VectorField(eqx.Module):
    """``d(State)/dt`` for one case; a pure function of its fields."""

    model: ReducedModel
    spin: Float[Array, ""]  # rad/s, the top-drive speed (once spun up)
    # per impactor: mass, polar inertia, clearance, Hertz stiffness, Hunt-Crossley constant,
    # friction coefficient, lever arms R1 (impactor) and R2 (cup)
    imp_mass: Float[Array, " ni"]
    imp_inertia: Float[Array, " ni"]
    clearance: Float[Array, " ni"]
    k_contact: Float[Array, " ni"]
    alpha: Float[Array, " ni"]
    friction: Float[Array, " ni"]
    r_impactor: Float[Array, " ni"]
    r_housing: Float[Array, " ni"]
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
    # per borehole-wall contact site: radial clearance, contact radius, stiffness (N/m), Hunt-Crossley
    # constant, friction coefficient; the slip's smoothing width
    wall_clearance: Float[Array, " nw"]
    wall_radius: Float[Array, " nw"]
    wall_k: Float[Array, " nw"]
    wall_alpha: Float[Array, " nw"]
    wall_friction: Float[Array, " nw"]
    wall_sliding_width: Float[Array, ""]
    # The rows of `model.node_op` that the force laws need, gathered once.
    stations: StationOps
    walls: WallOps
    points: PointOps
    damper_row: Float[Array, " n"]  # modal twist at the damper's base (the bit's row where it sits there)
    n_lat: int = eqx.field(static=True)
    n_tor: int = eqx.field(static=True)
    bit_row: int = eqx.field(static=True)
    unbalance_row: int = eqx.field(static=True)
    bit_law: Array  # index of the torque-on-bit law in `BIT_MODELS` (`drilljax.physics.bit.bit_torque`)
    damper_enabled: bool = eqx.field(static=True)
    # The damper's base: on the bit (the paper's, whose twist row it shares) or elsewhere, where
    # `damper_row` interpolates the twist of the two nodes around it.
    damper_at_bit: bool = eqx.field(static=True, default=True)
    damping_along: str = eqx.field(static=True, default="relative_velocity")  # contact damping direction
    spin_up: float = eqx.field(static=True, default=0.0)  # s, `top_drive`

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
        pos, _ = self.stations.motion(q)
        vel, twist_rate = self.stations.motion(qd)
        return pos, vel, (self.spin if top_speed is None else top_speed) + twist_rate

    def forces(self, t, y: State) -> Forces:
        pos, vel, _, twist_rate = self.string_motion(y)  # every node (outputs); unused by `__call__`
        top_angle, top_speed, top_accel = self.top_drive(t)
        st_pos, st_vel, st_speed = self.station_motion(y.q, y.qd, top_speed)
        _, unbalance_twist = self.points.twists(y.q)
        bit_twist_rate, unbalance_twist_rate = self.points.twists(y.qd)
        rel_pos = y.imp_pos - st_pos
        c = impact_forces(
            rel_pos, y.imp_vel - st_vel, st_speed, y.imp_spin, self.clearance, self.k_contact,
            self.alpha, self.friction, self.r_impactor, self.r_housing,
            gap_width=self.gap_width, speed_width=self.sliding_width, damping_along=self.damping_along,
        )
        w_pos, _ = self.walls.motion(y.q)
        w_vel, w_twist_rate = self.walls.motion(y.qd)
        wall = wall_forces(w_pos, w_vel, top_speed + w_twist_rate, self.wall_clearance, self.wall_radius, self.wall_k,
                           self.wall_alpha, self.wall_friction, gap_width=self.gap_width,
                           speed_width=self.wall_sliding_width)
        bit_speed = top_speed + bit_twist_rate
        tob = bit_torque(self.bit_law, bit_speed, self.bit_static, self.bit_ratio, self.bit_lambda,
                         speed_width=self.angular_width, decay_speed=self.coulomb_decay)
        base_speed = bit_speed if self.damper_at_bit else top_speed + self.damper_row @ y.qd
        if self.damper_enabled:
            damper = damper_coupling_torque(y.damper_speed - base_speed, self.damper_damping,
                                            self.damper_friction_torque, speed_width=self.angular_width)
        else:
            damper = jnp.zeros(())
        angle = top_angle + unbalance_twist
        w = top_speed + unbalance_twist_rate
        unb = self.unbalance_me * w**2 * jnp.stack([jnp.cos(angle), jnp.sin(angle)])
        return Forces(lateral=pos, lateral_velocity=vel, twist_rate=twist_rate, station_pos=st_pos,
                      station_vel=st_vel, station_speed=st_speed, rel_pos=rel_pos, contact=c, wall=wall,
                      bit_speed=bit_speed,
                      bit_torque=tob, damper_torque=damper, damper_base_speed=base_speed, unbalance=unb,
                      top_speed=top_speed,
                      top_accel=top_accel)

    def __call__(self, t, y: State, args=None) -> State:
        return self.rates(y, self.forces(t, y))

    def rates(self, y: State, f: Forces) -> State:
        """The state derivative at `y`, given its forces `f` (`forces` at the same time)."""
        m, n = self.model, self.model.stiffness_op.shape[0]
        rate = m.rate_ops @ y.qd  # [C qd; g-blocks qd]
        damping = rate[:n]
        acc = (m.stiffness_op @ y.q - damping + f.top_speed * rate[n:]
               + self.stations.load(f.contact.force_on_collar, f.contact.torque_on_collar)
               + self.walls.load(f.wall.force, f.wall.torque)
               + (self.points.load(f.bit_torque + f.damper_torque, f.unbalance) if self.damper_at_bit
                  else self.points.load(f.bit_torque, f.unbalance) + f.damper_torque * self.damper_row))
        # mud drag of the rigid rotation, and the inertia of the string that the top drive accelerates
        tor = f.top_speed * m.f0_per_spin
        acc = acc.at[2 * self.n_lat:].add(tor - f.top_accel * m.inertia_per_accel if self.spin_up > 0 else tor)
        dissipation = sum(self.dissipated_powers(y, f, damping))
        acc_imp = f.contact.force_on_impactor / self.imp_mass[:, None]
        spin_imp = f.contact.torque_on_impactor / self.imp_inertia
        dmp = -f.damper_torque / self.damper_inertia if self.damper_enabled else jnp.zeros(())
        return State(
            q=y.qd, qd=acc, imp_pos=y.imp_vel, imp_vel=acc_imp,
            imp_spin=spin_imp, damper_speed=dmp, dissipated=dissipation,
        )

    def dissipated_powers(self, y: State, f: Forces, damping=None):
        """``(mud, contact, damper, wall)``, W: the power dissipated by mud damping of the motion
        relative to the rigid rotation, by contact damping and friction (the contact forces'
        work on collar and impactor, elastic part excluded), in the damper coupling, and by the
        borehole wall's contact damping and friction (`drilljax.physics.wall.wall_forces`).
        `damping` (``C qd``, the first block of ``rate_ops @ qd``) may be passed to reuse it."""
        if damping is None:
            damping = (self.model.rate_ops @ y.qd)[: self.model.stiffness_op.shape[0]]
        return (y.qd @ damping, jnp.sum(f.contact.dissipated_power),
                f.damper_torque * (y.damper_speed - f.damper_base_speed), jnp.sum(f.wall.dissipated_power))

    def contact_state(self, f: Forces):
        """1.0 for each impactor in contact, else 0.0: within `CONTACT_REACH` smoothing widths
        of its wall (``delta > -3 gap_width``), where the smoothed law still carries
        ``k (0.049 gap_width)^1.5`` (0.6 N for the default steel contact). ``delta > 0`` would
        miss impactors that ride the wall under a light load: the smoothed law carries
        ``k (ln 2 gap_width)^1.5`` at ``delta = 0`` (33 N for the default steel contact), so an
        impactor pressed on its wall by less settles below zero, within the smoothing width."""
        delta = safe_norm(f.rel_pos) - self.clearance
        return (delta > -CONTACT_REACH * self.gap_width).astype(float)

    def wall_contact_state(self, f: Forces):
        """1.0 at each borehole-wall site in contact, else 0.0: within `CONTACT_REACH` smoothing
        widths of the wall (``delta > -3 gap_width``), as `contact_state` for the impactors."""
        return (f.wall.in_contact > jax.nn.sigmoid(-CONTACT_REACH)).astype(float)

    def energy(self, y: State, f: Forces | None = None):
        """Mechanical energy (J) relative to the rigid rotation at the spin speed: modal kinetic
        and strain energy of the string, impactor kinetic energy (translation, and spin
        relative to the spin speed), the damper's kinetic energy relative to the spin speed,
        Hertz contact potential and the borehole wall's contact potential. Pass `f` (`forces`
        at `y`, any time) to reuse it.

        Everything at rest reads the same as the rigid rotation's ``0.5 J spin^2`` per body.
        It changes by minus the dissipated power plus the power of the loads not counted as
        dissipation (bit torque, unbalance, mud drag of the rigid rotation, and the cross-coupled
        stiffness, not conservative: ``qd_w . (kc q_v) - qd_v . (kc q_w)`` with `ReducedModel.kc`), and, with friction
        between impactor and collar while the string turns, by the spin times the friction
        couple ``tangential (R2 - R1)``: the twist is measured from the rigid rotation but the
        lateral motion is not, so the part of the contact's moment that turns the impactors'
        orbit does not appear in this energy; likewise by the top drive's speed times the wall
        friction's torque on the string (which brakes the rigid rotation). During a spin-up (`top_drive`) the string's
        motion is counted relative to the accelerating top drive and the rest relative to the
        full spin, and the top drive's work is not counted: the balance closes only after it."""
        lam = jnp.concatenate([self.model.lam_lat, self.model.lam_lat, self.model.lam_tor])
        f = self.forces(0.0, y) if f is None else f
        delta = f.contact.penetration
        return (0.5 * jnp.sum(y.qd**2) + 0.5 * jnp.sum(lam * y.q**2)
                + 0.5 * jnp.sum(self.imp_mass * jnp.sum(y.imp_vel**2, -1))
                + 0.5 * jnp.sum(self.imp_inertia * (y.imp_spin - self.spin)**2)
                + 0.5 * self.damper_inertia * (y.damper_speed - self.spin)**2 * self.damper_enabled
                + 0.4 * jnp.sum(self.k_contact * delta**2.5) + jnp.sum(f.wall.potential))


def spun_up(vf: VectorField) -> VectorField:
    """`vf` with the top drive at `spin` from t = 0 (no `top_drive` spin-up): the vector field
    that steady states and periodic orbits, which are about rotation at full speed, are taken of."""
    return dataclasses.replace(vf, spin_up=0.0)


def build_vector_field(case: Case) -> VectorField:
    """The `VectorField` of a case: reduced model plus force-law parameters."""
    sim, sm = case.simulation, case.smoothing
    model = reduce(case, sim.lateral_modes, sim.torsional_modes)
    imp, td = case.impactors, case.torsional_damper
    n_imp = imp.count if imp.enabled else 0
    on = lambda x: x[:n_imp]  # noqa: E731  (the simulated impactors: all of them, or none)
    cup = [case.section(name) for name in imp.sections[:n_imp]]
    e2 = jnp.stack([s.youngs_modulus for s in cup]) if cup else jnp.zeros(0)
    nu2 = jnp.stack([s.poisson_ratio for s in cup]) if cup else jnp.zeros(0)
    k = contact_stiffness(on(imp.radius), on(imp.housing_radius), on(imp.youngs_modulus), on(imp.poisson_ratio),
                          e2, nu2, on(imp.axial_curvature_radius))
    bit_row = int(model.rows([case.node("B")])[0])
    unb_row = int(model.rows([case.node(case.unbalance.point)])[0])
    r = model.lat_rows.shape[0]
    lat, tor = model.station_lat[:n_imp], model.station_tor[:n_imp]
    at_bit = td.node == case.node("B") and td.xi == 0.0
    wall, w_rows = case.wall, model.rows(case.wall.nodes)
    w_lat, w_tor = model.lat_rows[w_rows], model.tor_rows[w_rows]
    if at_bit:
        damper_row = model.node_op[2 * r + bit_row]
    else:
        a = int(model.rows([td.node])[0])
        b = int(model.rows([td.node + 1])[0]) if td.xi > 0 else a
        damper_row = (1.0 - td.xi) * model.node_op[2 * r + a] + td.xi * model.node_op[2 * r + b]
    return VectorField(
        model=model,
        spin=case.spin,
        spin_up=case.operation.spin_up,
        imp_mass=on(imp.masses),
        imp_inertia=on(imp.polar_inertia),
        clearance=on(imp.clearance),
        k_contact=k,
        alpha=on(imp.alpha),
        friction=on(imp.friction),
        r_impactor=on(imp.radius),
        r_housing=on(imp.housing_radius),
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
        wall_clearance=wall.clearance,
        wall_radius=wall.radius,
        wall_k=wall.stiffness * wall.length,
        wall_alpha=wall.damping,
        wall_friction=wall.friction,
        wall_sliding_width=sm.wall_sliding_speed,
        stations=StationOps(block_diag(lat, lat, tor)),
        walls=WallOps(block_diag(w_lat, w_lat, w_tor)),
        points=PointOps(model.node_op[np.array([2 * r + bit_row, 2 * r + unb_row, unb_row, r + unb_row])]),
        damper_row=damper_row,
        damper_at_bit=at_bit,
        n_lat=int(model.lam_lat.shape[0]),
        n_tor=int(model.lam_tor.shape[0]),
        bit_row=bit_row,
        unbalance_row=unb_row,
        bit_law=case.bit.law,
        damper_enabled=case.torsional_damper.enabled,
        damping_along=imp.damping_along,
    )
