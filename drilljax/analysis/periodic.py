r"""Periodic orbits by shooting: a stick-slip limit cycle at constant top-drive speed.

In the frame turning with the string the motion is autonomous (see
`drilljax.analysis.steady`), so a limit cycle of period ``T`` is a *relative* periodic
orbit in the fixed frame,

    phi_T(y0) = S(spin T) y0,

with ``phi_T`` the flow over ``T`` and ``S(a)`` the rotation of every lateral
pair by ``a``. Shooting solves this together with a phase condition (the bit
passes the top-drive speed at ``t = 0``) for ``(y0, T)`` by Newton's method, with
the Jacobian from forward-mode differentiation through the solve
(`diffrax.ForwardMode`). Its Floquet multipliers are the eigenvalues of the
monodromy ``S(-spin T) d phi_T / d y0``; one is 1 (the time shift along the orbit),
and the orbit is stable when all others lie inside the unit circle.

Gradients of an orbit functional with respect to case parameters follow from
the implicit function theorem, ``dz/dp = -(dG/dz)^{-1} dG/dp``, all forward mode
(`orbit_gradient`), so their cost grows with the number of parameters.
"""

from __future__ import annotations

from collections.abc import Callable

import diffrax
import equinox as eqx
import jax
import jax.flatten_util
import jax.numpy as jnp
import numpy as np

from drilljax.analysis.steady import pack, rotate, unpack
from drilljax.model.case import Case
from drilljax.simulation.dynamics import State, VectorField, build_vector_field, spun_up
from drilljax.simulation.simulate import SOLVERS, flat_term, simulate


def _solve(vf: VectorField, y0: State, T, ts=None, *, rtol: float, atol: float, max_steps: int):
    term, y_flat, unravel = flat_term(spun_up(vf), y0)  # an orbit of rotation at full speed
    fn = lambda t, y, args: unravel(y)  # noqa: E731
    saveat = diffrax.SaveAt(ts=ts, fn=fn) if ts is not None else diffrax.SaveAt(t1=True, fn=fn)
    return diffrax.diffeqsolve(
        term, SOLVERS["tsit5"](), 0.0, T, dt0=None, y0=y_flat, saveat=saveat,
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol), max_steps=max_steps,
        adjoint=diffrax.ForwardMode(), throw=False,
    )


NEUTRAL = 1e-9  # multipliers this close to 1 belong to coordinates the flow leaves unchanged


class Shooting(eqx.Module):
    """Settings of the shooting solve (static)."""

    rtol: float = eqx.field(static=True, default=1e-9)
    atol: float = eqx.field(static=True, default=1e-11)
    max_steps: int = eqx.field(static=True, default=200_000)
    newton_steps: int = eqx.field(static=True, default=12)
    tol: float = eqx.field(static=True, default=1e-7)  # converged: max |G| <= tol * (1 + max |y0|)

    def residual(self, z, vf: VectorField):
        """``G(y0, T) = [phi_T(y0) - S(spin T) y0, bit speed(0) - spin]``."""
        x0, T = z[:-1], z[-1]
        y0 = unpack(vf, x0)
        sol = _solve(vf, y0, T, rtol=self.rtol, atol=self.atol, max_steps=self.max_steps)
        yT = jax.tree.map(lambda a: a[-1], sol.ys)
        mismatch = pack(yT) - pack(rotate(vf, y0, vf.spin * T))
        phase = spun_up(vf).forces(0.0, y0).bit_speed - vf.spin
        return jnp.concatenate([mismatch, phase[None]])


DEFAULT = Shooting()


class PeriodicOrbit(eqx.Module):
    state: State  # on the orbit at t = 0 (bit at the top-drive speed)
    period: jax.Array  # s
    residual: jax.Array  # max |G|
    converged: jax.Array
    multipliers: jax.Array  # Floquet multipliers, the trivial one (closest to 1) removed
    stable: jax.Array  # converged and all nontrivial |multipliers| < 1
    newton_steps: jax.Array

    @property
    def ok(self):
        return self.converged


def orbit_guess(case: Case, settle: float, *, spread_periods: int = 3):
    """A start for shooting from a transient of `settle` s: the state at the last
    upward crossing of the top-drive speed by the bit, and the time since the
    crossing before it. Host-side (it looks at a sampled time series)."""
    r = simulate(case, settle)
    w = np.asarray(r.outputs["bit_speed"]) - float(case.spin)
    ts = np.asarray(r.ts)
    late = ts >= settle / 2
    band = 0.25 * (w[late].max() - w[late].min())  # hysteresis: ignore ripples on the cycle
    t_cross, armed = [], False
    for i in range(len(w) - 1):
        armed = armed or w[i] < -band
        if armed and w[i] < 0 <= w[i + 1]:
            t_cross.append(ts[i] - w[i] * (ts[i + 1] - ts[i]) / (w[i + 1] - w[i]))
            armed = False
    if len(t_cross) < 3 or band < 1e-3 * float(case.spin):
        raise ValueError("orbit_guess: the bit speed does not cycle about the top-drive speed "
                         f"in {settle} s; no limit cycle to shoot for")
    period = float(np.median(np.diff(t_cross[-spread_periods - 1:])))
    y0 = simulate(case, float(t_cross[-1])).final
    return y0, period


@eqx.filter_jit
def _residual_and_jacobian(settings: Shooting, z, vf: VectorField):
    return settings.residual(z, vf), jax.jacfwd(settings.residual)(z, vf)


@eqx.filter_jit
def monodromy(settings: Shooting, vf: VectorField, y0: State, period):
    """``S(-spin T) d phi_T / d y0`` over the packed state (the turning-frame monodromy)."""

    def turned_flow(x0):
        sol = _solve(vf, unpack(vf, x0), period, rtol=settings.rtol, atol=settings.atol,
                     max_steps=settings.max_steps)
        return pack(rotate(vf, jax.tree.map(lambda a: a[-1], sol.ys), -vf.spin * period))

    return jax.jacfwd(turned_flow)(pack(y0))


def shoot(vf: VectorField, y0: State, period, settings: Shooting = DEFAULT) -> PeriodicOrbit:
    """Newton's method on the shooting residual from ``(y0, period)``, then the Floquet
    multipliers. The Newton loop runs on the host around jitted residual/Jacobian
    evaluations (the linear algebra is small and dense)."""
    z = np.concatenate([np.asarray(pack(y0)), [float(period)]])
    scale = 1.0 + np.max(np.abs(z))
    steps, res = 0, np.inf
    for steps in range(settings.newton_steps + 1):  # noqa: B007
        G, J = (np.asarray(a) for a in _residual_and_jacobian(settings, jnp.asarray(z), vf))
        res = float(np.max(np.abs(G)))
        if not np.isfinite(res) or res <= settings.tol * scale or steps == settings.newton_steps:
            break
        z = z + np.linalg.lstsq(J, -G, rcond=None)[0]  # least squares: neutral coordinates stay put
    converged = bool(np.isfinite(res) and res <= settings.tol * scale)
    y_star, T = unpack(vf, jnp.asarray(z[:-1])), jnp.asarray(z[-1])
    mu = np.linalg.eigvals(np.asarray(monodromy(settings, vf, y_star, T))) if converged else np.full(1, np.nan)
    mu = mu[np.abs(mu - 1.0) > NEUTRAL]  # coordinates nothing acts on (a disabled damper)
    others = np.delete(mu, int(np.argmin(np.abs(mu - 1.0)))) if mu.size else mu  # drop the time shift
    stable = converged and bool(np.max(np.abs(others), initial=0.0) < 1.0)
    return PeriodicOrbit(y_star, T, jnp.asarray(res), jnp.asarray(converged), jnp.asarray(others),
                         jnp.asarray(stable), jnp.asarray(steps))


def orbit_samples(vf: VectorField, orbit_state: State, period, n: int = 400, settings: Shooting = DEFAULT):
    """States at `n` equally spaced times over one period (a pytree with a leading axis)."""
    ts = period * jnp.linspace(0.0, 1.0, n, endpoint=False)
    sol = _solve(vf, orbit_state, period, ts, rtol=settings.rtol, atol=settings.atol, max_steps=settings.max_steps)
    return ts, sol.ys


def bit_speed_range(vf: VectorField, orbit_state: State, period, n: int = 400, settings: Shooting = DEFAULT):
    """``(max - min)`` bit speed over the orbit / top-drive speed (a smooth-max would be
    smoother; the sampled max is differentiable almost everywhere)."""
    _, ys = orbit_samples(vf, orbit_state, period, n, settings)
    w = jax.vmap(lambda y: spun_up(vf).forces(0.0, y).bit_speed)(ys)
    return (jnp.max(w) - jnp.min(w)) / vf.spin


@eqx.filter_jit
def _orbit_jacobians(case_fn, unravel, functional, settings, z, flat):
    def G(z, p):
        return settings.residual(z, build_vector_field(case_fn(unravel(p))))

    def J(z, p):
        vf = build_vector_field(case_fn(unravel(p)))
        return functional(vf, unpack(vf, z[:-1]), z[-1], settings=settings)

    return J(z, flat), jax.jacfwd(G, 0)(z, flat), jax.jacfwd(G, 1)(z, flat), jax.jacfwd(J, 0)(z, flat), \
        jax.jacfwd(J, 1)(z, flat)


def orbit_gradient(case_fn: Callable[[dict], Case], params: dict, orbit: PeriodicOrbit,
                   functional: Callable = bit_speed_range, settings: Shooting = DEFAULT):
    """Value and implicit gradient of ``functional(vf, y0, T)`` on the orbit with respect
    to `params` (``case_fn(params) -> Case``), by forward mode:
    ``dJ/dp = J_p - J_z (G_z)^{-1} G_p``. Returns ``(value, grad, flagged)``; `flagged` is
    true when the orbit did not converge or is unstable (the gradient is then not
    that of anything a transient would show)."""
    flat, unravel = jax.flatten_util.ravel_pytree(params)
    z = jnp.concatenate([pack(orbit.state), orbit.period[None]])
    value, Gz, Gp, Jz, Jp = (np.asarray(a) for a in _orbit_jacobians(case_fn, unravel, functional, settings, z, flat))
    dzdp = -np.linalg.lstsq(Gz, Gp, rcond=None)[0]  # least squares: a neutral coordinate has a zero row
    grad = jnp.asarray(Jp + Jz @ dzdp)
    return jnp.asarray(value), unravel(grad), ~(orbit.converged & orbit.stable)
