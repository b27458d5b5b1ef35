"""Impactors riding their walls: the simulator against the linear model with the impactors
fixed to the collar (`drilljax.attach_impactors`), in the paper's cross-coupled case."""

import json

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import drilljax
from drilljax.cli.main import main
from drilljax.model.assembly import U, V, W, axial_tension, dof
from drilljax.simulation.dynamics import build_vector_field
from drilljax.simulation.simulate import simulate
from drilljax.simulation.starts import initial_state
from drilljax.studies.paper.runs import MODE  # the paper's mode-oriented masses

# Fig. 22's case (mode-oriented masses, d = 20 mm, Kxy = 7 kN/m at 93 rpm), steady rotation, no
# torsional damper (it acts on torsion only and would only slow the run).
KXY = (MODE, "impactors.clearance=0.02", "operation.rpm=93.0", "cross_coupling.kxy=7000.0",
       "simulation.start='rotating'", "torsional_damper.enabled=false")
# The paper's eigenvalue of the impactor-free string in that case (drilljax: 0.459 + 9.774j,
# tests/test_paper_modal.py).
PAPER_BARE = 0.46 + 9.78j


def _unstable(eigenvalues):
    ev = np.asarray(eigenvalues)
    return ev[np.argmax(ev.real)]


def _attached_linearisation(vf):
    """Eigenvalues and eigenvectors of the simulator's own lateral operators (reduced basis) with
    each impactor's mass added at its station's rows: an independent route to the attached model."""
    m, nl, ni = vf.model, vf.n_lat, vf.n_imp
    n = m.stiffness_op.shape[0]
    lat = slice(0, 2 * nl)
    S = np.asarray(m.stiffness_op)[lat, lat]
    D = -np.asarray(m.rate_ops[:n])[lat, lat] + float(vf.spin) * np.asarray(m.rate_ops[n:])[lat, lat]
    sv, sw = np.asarray(vf.stations.matrix[:ni, lat]), np.asarray(vf.stations.matrix[ni:2 * ni, lat])
    M = np.eye(2 * nl) + sum(np.einsum("i,ij,ik->jk", np.asarray(vf.imp_mass), s, s) for s in (sv, sw))
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((2 * nl, 2 * nl)), np.eye(2 * nl)], [Mi @ S, Mi @ D]])
    return np.linalg.eig(A)


def _riding_start(vf, lam, z, amplitude, row_d):
    """Steady rotation plus the unstable attached mode scaled to `amplitude` (m) at D, each
    impactor on the outer side of its cup, moving with its station and rolling on the wall."""
    nl, ni = vf.n_lat, vf.n_imp
    y0 = initial_state(vf, "rotating")
    zl = z[: 2 * nl]
    lat_d = np.asarray(vf.model.lat_rows)[row_d]
    scale = amplitude / np.hypot(abs(lat_d @ zl[:nl]), abs(lat_d @ zl[nl:]))
    q, qd = np.asarray(y0.q).copy(), np.asarray(y0.qd).copy()
    q[: 2 * nl] += np.real(scale * zl)
    qd[: 2 * nl] += np.real(scale * lam * zl)
    op = np.asarray(vf.stations.matrix)
    pos, vel = (op @ q).reshape(3, ni)[:2].T, (op @ qd).reshape(3, ni)[:2].T
    r = np.linalg.norm(pos, axis=-1)
    clearance, whirl = float(vf.clearance[0]), lam.imag
    load = np.asarray(vf.imp_mass) * whirl**2 * (r + clearance)  # centripetal load on the wall
    reach = clearance + (load / float(vf.k_contact[0])) ** (2 / 3)  # clearance plus Hertz penetration
    roll = float(vf.spin) + (float(vf.spin) - whirl) * clearance / float(vf.r_impactor[0])  # no slip
    return eqx.tree_at(
        lambda s: (s.q, s.qd, s.imp_pos, s.imp_vel, s.imp_spin), y0,
        (jnp.asarray(q), jnp.asarray(qd), jnp.asarray(pos * (1 + reach / r)[:, None]),
         jnp.asarray(vel * (1 + reach / r)[:, None]), jnp.full((ni,), roll)),
    )


def test_attach_impactors_adds_each_mass_once():
    case = drilljax.load_case("da", KXY)
    att = drilljax.attach_impactors(case)
    masses = np.asarray(case.impactors.masses)
    assert att.impactors.masses.shape == (0,)
    assert [dict(att.points)[f"impactor{i + 1}"] for i in range(9)] == list(case.impactors.nodes)
    # Their weight was carried before and is carried now, once: the axial load is unchanged.
    for before, after in zip(axial_tension(case), axial_tension(att), strict=True):
        np.testing.assert_allclose(after, before, rtol=1e-12)
    # Translational mass grows by each impactor's mass in u, v and w at its station; nothing else.
    dM = np.array(drilljax.assemble(att)["mass"] - drilljax.assemble(case)["mass"])
    dofs = np.array([[dof(i, j) for j in (U, V, W)] for i in case.impactors.nodes])
    np.testing.assert_allclose(dM[dofs, dofs], np.repeat(masses[:, None], 3, axis=1), rtol=1e-12)
    dM[dofs, dofs] = 0.0
    assert np.abs(dM).max() == 0.0
    # Disabled impactors: nothing to attach.
    off = drilljax.load_case("da", KXY + ("impactors.enabled=false",))
    assert drilljax.attach_impactors(off) is off
    # The finite-element route (lumped masses, 40-mode basis) and the simulator's reduced lateral
    # operators with station masses (32 modes) give the same unstable whirl.
    fe = _unstable(drilljax.complex_modes(att).eigenvalues)
    reduced = _unstable(_attached_linearisation(build_vector_field(case))[0])
    assert abs(reduced - fe) < 1.1e-6 * abs(fe)  # measured 4.3e-7 (the 32-mode basis against the 40-mode one)
    assert fe.real > 1.15 * PAPER_BARE.real and fe.imag < 0.92 * PAPER_BARE.imag  # heavier: slower, less damped
    # A pure function of the case tree: the impactor masses stay leaves of the design, so a
    # derivative reaches the attached masses (here the total mass, 3 DOFs per impactor).

    def total_mass(scale):
        scaled = drilljax.replace(case, "impactors.masses", case.impactors.masses * scale)
        return jnp.sum(drilljax.assemble(drilljax.attach_impactors(scaled))["mass"])

    np.testing.assert_allclose(jax.grad(total_mass)(1.0), 3 * masses.sum(), rtol=1e-12)


def test_riding_impactors_whirl_at_the_attached_rate():
    """With Kxy = 7 kN/m an orbit far wider than the clearance keeps every impactor on its wall,
    and the whirl grows and turns as the attached model's unstable mode: within 2 % in growth
    rate and 0.3 % in frequency from 1.5 m at D, closer than from 0.3 m (the impactors sit one
    clearance beyond their stations, which matters less the wider the orbit)."""
    case = drilljax.load_case("da", KXY)
    vf = build_vector_field(case)
    lam, Z = _attached_linearisation(vf)
    k = np.argmax(lam.real)
    expected = _unstable(drilljax.complex_modes(drilljax.attach_impactors(case)).eigenvalues)
    row_d = vf.model.rows([case.node("D")])[0]
    amplitudes = (0.3, 1.5)
    starts = [_riding_start(vf, lam[k], Z[:, k], a, row_d) for a in amplitudes]
    y0 = jax.tree.map(lambda *x: jnp.stack(x), *starts)
    res = jax.vmap(lambda y: simulate(case, 1.0, y0=y))(y0)
    assert bool(np.all(np.asarray(res.result) == 0))
    t = np.asarray(res.ts[0])
    fit = t >= 0.25
    # Riding over the whole fit window (from 0.3 m the end impactors bounce for the first 0.2 s).
    assert np.asarray(res.outputs["contact"])[:, fit].min() == 1.0
    d = np.asarray(res.outputs["lateral"])[:, :, list(res.nodes).index(case.node("D"))]
    errors = []
    for run in d:
        growth = np.polyfit(t[fit], np.log(np.hypot(run[fit, 0], run[fit, 1])), 1)[0]
        whirl = np.polyfit(t[fit], np.unwrap(np.arctan2(run[fit, 1], run[fit, 0])), 1)[0]
        errors.append((growth / expected.real - 1, whirl / expected.imag - 1))
    (g_small, w_small), (g_wide, w_wide) = errors
    assert abs(g_wide) < 0.02 and abs(w_wide) < 0.003
    assert abs(g_wide) < abs(g_small) and abs(w_wide) < abs(w_small)
    # The orbit is not the impactor-free one: that grows 19 % slower and turns 11 % faster.
    assert abs(g_wide) < 0.2 * abs(PAPER_BARE.real / expected.real - 1)


def test_modes_cli_attached_impactors(capsys):
    assert main(["modes", "da", "--rpm", "93", "--json", "--count", "30", "--attached-impactors"]
                + [f"--set={o}" for o in KXY]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["attached_impactors"] is True
    top = max(out["modes"], key=lambda m: m["eigenvalue"][0])
    assert top["whirl"] == "forward"
    case = drilljax.load_case("da", KXY)
    expected = _unstable(drilljax.complex_modes(drilljax.attach_impactors(case), 93.0).eigenvalues)
    np.testing.assert_allclose(top["eigenvalue"], [expected.real, expected.imag], rtol=1e-9)
    assert abs(expected - PAPER_BARE) > 0.5  # the flag changes the answer
    # With no impactors there is nothing to attach, and the output says so.
    assert main(["modes", "da", "--json", "--count", "2", "--attached-impactors", "--set=impactors.masses=[]"]) == 0
    assert json.loads(capsys.readouterr().out)["attached_impactors"] is False
