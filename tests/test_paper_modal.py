"""Modal results of the paper's cases (Hu, Palazzolo & Karkoub, J. Vib. Acoust. 2016) and gyroscopic physics.

Paper numbers: rob bending critical speed 119 rpm with peaks at C and B (Fig. 6); with 143 kg of
impactors 117 rpm (Fig. 9); da 91 rpm, the first bending mode of the pinned collar span
(Fig. 14); da-long first torsional mode 34 rpm (Figs 20-21); da with K_XY = 7000 N/m at 93 rpm
has the eigenvalue 0.46 + 9.78j (Figs 22-23).
"""

import numpy as np
import pytest
from helpers import RPM, pct

import drilljax
from drilljax.io.casefile import resolve
from drilljax.model.build import build
from drilljax.model.modal import blocks, synchronous_modes

HALF_IMPACTORS = "impactors.masses=[" + ",".join(["15.9"] * 9) + "]"


def forward_rpm(case):
    return np.asarray(drilljax.critical_speeds_rad(case)["forward"]) / RPM


def nearest(values, target):
    return values[np.argmin(np.abs(values - target))]


@pytest.fixture(scope="module")
def da_kxy():
    return drilljax.load_case("da", ["cross_coupling.kxy=7000"])


@pytest.fixture(scope="module")
def da_kxy_modes(da_kxy):
    return drilljax.complex_modes(da_kxy, 93.0)


def test_rob_critical_speed_and_shape(rob):
    cs = nearest(forward_rpm(rob), 119.0)
    # Held to drilljax's measured agreement with the paper (118.859 rpm, 0.119 %) with a 1.5x margin:
    # a check of drilljax against itself at its recorded accuracy.
    assert pct(cs, 119.0) < 0.18
    report = drilljax.critical_speeds_report(rob, 100.0, 130.0, shapes=True)
    entry = min((e for e in report if e["whirl"] == "forward"), key=lambda e: abs(e["rpm"] - 119.0))
    assert entry["rpm"] == pytest.approx(cs, rel=1e-12)
    depth = np.array(entry["shape"]["depth_m"])
    amp = np.abs(np.array(entry["shape"]["lateral"]))
    assert depth[rob.node("C")] == pytest.approx(84.5) and depth[rob.node("B")] == pytest.approx(95.0)
    # local maxima of |lateral| inside the collar (80..95 m), the node above included as neighbour
    peaks = [float(depth[i]) for i in range(1, len(depth))
             if 80.0 <= depth[i] <= 95.0 and amp[i] >= amp[i - 1] and (i == len(depth) - 1 or amp[i] >= amp[i + 1])]
    assert peaks == [84.5, 95.0], peaks
    # B, the free end, swings most in the collar; C and B move in opposite directions
    collar = depth >= 80.0
    assert amp[rob.node("B")] == amp[collar].max()
    lat = np.array(entry["shape"]["lateral"])
    assert lat[rob.node("C")] * lat[rob.node("B")] < 0


def test_rob_with_half_the_impactor_mass():
    light = drilljax.load_case("rob", [HALF_IMPACTORS])
    assert float(np.sum(light.impactors.masses)) == pytest.approx(143.1)
    cs = nearest(forward_rpm(light), 117.0)
    assert pct(cs, 117.0) < 1.05  # measured 117.818 rpm (0.70 %), held with a 1.5x margin
    # Impactor weight only stiffens (no inertia in the linear model): less of it, lower speed.
    assert cs < nearest(forward_rpm(drilljax.load_case("rob")), 119.0)


def test_da_critical_speed_is_the_collar_mode(da):
    speeds, shapes = synchronous_modes(da, "forward")
    speeds = np.asarray(speeds) / RPM
    i = int(np.argmin(np.abs(speeds - 91.0)))
    assert pct(speeds[i], 91.0) < 0.40  # measured 91.242 rpm (0.27 %), held with a 1.5x margin
    M = np.asarray(drilljax.assemble(da)["mass"])
    idx = blocks(da).v
    x = np.asarray(shapes)[:, i]
    energy = x * (M[np.ix_(idx, idx)] @ x)  # per-DOF share of v^T M v
    collar = idx // 6 >= da.node("A")
    share = energy[collar].sum() / energy.sum()
    assert share > 0.5, share  # measured 0.67
    # its shape is the first bending mode of the pinned span A-B: largest at D, one sign
    v = np.zeros(6 * da.n_nodes)
    v[idx] = x
    span = v[6 * da.node("A") + 1:6 * da.node("B") + 2:6]  # v of nodes A..B
    assert span[0] == 0 and span[-1] == 0  # pinned
    assert np.all(span[1:-1] * span[len(span) // 2] > 0)
    assert np.argmax(np.abs(span)) == da.node("D") - da.node("A")


def test_da_long_torsional_critical_speed():
    case = drilljax.load_case("da-long")
    tors = np.asarray(drilljax.critical_speeds_rad(case)["torsional"]) / RPM
    assert pct(tors[0], 34.0) < 0.31  # measured 33.930 rpm (0.20 %), held with a 1.5x margin


def test_cross_coupling_destabilises_the_collar_mode(da_kxy_modes, da):
    m = da_kxy_modes
    lam = np.asarray(m.eigenvalues)
    lateral_fwd = np.asarray(m.valid) & (np.asarray(m.kind_index) == 0) & (np.asarray(m.forward) > 0.5)
    unstable = np.nonzero(lateral_fwd & (lam.real > 0))[0]
    assert len(unstable) == 1, lam[unstable]
    ev = lam[unstable[0]]
    # measured 0.45899 + 9.77412j: 0.060 % and 0.22 % from the paper's, each held with a 1.5x margin
    assert pct(ev.imag, 9.78) < 0.09
    assert pct(ev.real, 0.46) < 0.33
    # the paper's zeta = -0.05 is its eigenvalue's -0.04698 rounded; measured -0.04691 (0.160 %)
    assert pct(-ev.real / abs(ev), -0.46 / abs(0.46 + 9.78j)) < 0.24
    # Without the cross coupling every lateral mode is damped.
    m0 = drilljax.complex_modes(da, 93.0)
    lat0 = np.asarray(m0.valid) & (np.asarray(m0.kind_index) == 0)
    assert np.all(np.asarray(m0.eigenvalues).real[lat0] < 0)


def test_reduced_and_full_methods_agree(da_kxy, da_kxy_modes):
    full = drilljax.complex_modes(da_kxy, 93.0, method="full")
    a, b = np.asarray(da_kxy_modes.eigenvalues[:10]), np.asarray(full.eigenvalues[:10])
    np.testing.assert_allclose(a, b, rtol=3e-8)  # measured 1.2e-8
    assert np.all(np.asarray(full.valid[:10])) and np.all(np.asarray(da_kxy_modes.valid[:10]))
    # measured 1.1e-16 (round-off); held well above round-off, far below the 1e-3 that shows a mode apart
    np.testing.assert_allclose(np.asarray(da_kxy_modes.fractions[:10]), np.asarray(full.fractions[:10]), atol=1e-10)


def test_campbell_crosses_synchronous_line_at_critical_speeds(rob):
    """The damped forward-whirl branch crosses the 1X line where the undamped synchronous
    analysis puts the critical speed. Mud damping (sigma ~ -0.95 1/s) lowers the damped
    frequency below |lambda|: the crossing comes at critical * sqrt(1 - zeta^2) (0.3 % early
    here), while |lambda| of that mode at the crossing equals the undamped critical speed
    (the damping is nearly mass proportional, so it barely shifts the undamped frequency)."""
    rpms = np.linspace(100.0, 130.0, 31)
    m = drilljax.campbell(rob, rpms)
    lam = np.asarray(m.eigenvalues)
    fwd = np.asarray(m.valid) & (np.asarray(m.kind_index) == 0) & (np.asarray(m.forward) > 0.5)
    spin = rpms * RPM
    crit = forward_rpm(rob)
    crit = crit[(crit >= 100.0) & (crit <= 130.0)]
    assert len(crit) == 1  # 118.86 rpm
    for cs in crit:
        branch = np.array([lam[j, fwd[j]][np.argmin(np.abs(lam[j, fwd[j]].imag - cs * RPM))] for j in range(len(rpms))])
        gap = branch.imag - spin
        k = np.nonzero((gap[:-1] > 0) & (gap[1:] <= 0))[0]
        assert len(k) == 1, gap
        k = int(k[0])
        t = gap[k] / (gap[k] - gap[k + 1])
        crossing = rpms[k] + t * (rpms[k + 1] - rpms[k])
        ev = branch[k] + t * (branch[k + 1] - branch[k])
        zeta = -ev.real / abs(ev)
        # measured: crossing 118.495 rpm, 0.306 % below the critical speed (zeta = 0.0764); the
        # interpolation on the 1 rpm grid leaves 0.0136 % against cs sqrt(1 - zeta^2) and on |lambda|.
        # Each held with a 1.5x margin. (The damped frequency at the crossing is the crossing
        # speed by construction, so it is not checked apart.)
        assert crossing < cs and pct(crossing, cs) < 0.46
        assert pct(crossing, cs * np.sqrt(1 - zeta**2)) < 0.021
        assert pct(abs(ev) / RPM, cs) < 0.021


@pytest.fixture(scope="module")
def overhung_rotor():
    """A 1 m solid shaft, 50 mm, pinned at O and at P (0.6 m), a heavy thin disk overhung at B
    (polar inertia twice the diametral one), no gravity, no damping."""
    raw = dict(
        name="rotor", gravity=0.0, operation=dict(condition="rob", rpm=0.0),
        sections=dict(shaft=dict(length=1.0, outer_diameter=0.05, inner_diameter=0.0, elements=10)),
        impactors=dict(masses=[]), torsional_damper=dict(geometry="paper", mass=0.0), cross_coupling=dict(points=[]),
        points=dict(P=dict(section="shaft", offset=0.6)), supports=dict(lateral_pins=["P"]),
        lumped_masses=[dict(point="B", mass=20.0, polar_inertia=0.4, diametral_inertia=0.2)],
    )
    return build(resolve(raw))


def test_gyroscopic_stiffening_splits_forward_and_backward(overhung_rotor):
    rpms = np.array([0.0, 3000.0, 6000.0, 12000.0])
    m = drilljax.campbell(overhung_rotor, rpms)
    lam, fwd = np.asarray(m.eigenvalues), np.asarray(m.forward)
    lateral = np.asarray(m.valid) & (np.asarray(m.kind_index) == 0)
    w0 = float(drilljax.natural_frequencies(overhung_rotor)["lateral"][0])
    assert lam[0, lateral[0]].imag.min() == pytest.approx(w0, rel=1e-6)
    forward, backward = [], []
    for j in range(1, len(rpms)):
        f = lam[j, lateral[j] & (fwd[j] > 0.5)].imag
        b = lam[j, lateral[j] & (fwd[j] < 0.5)].imag
        forward.append(f[np.argmin(np.abs(f - w0))])
        backward.append(b[np.argmin(np.abs(b - w0))])
    forward, backward = np.array(forward), np.array(backward)
    # measured: forward 249, 272, 314 rad/s; backward 201, 178, 140 rad/s; w0 = 225 rad/s
    assert np.all(np.diff(np.r_[w0, forward]) > 0), forward
    assert np.all(np.diff(np.r_[w0, backward]) < 0), backward
    assert forward[-1] > 1.3 * w0 and backward[-1] < 0.7 * w0


def test_overhung_disk_critical_speeds(overhung_rotor):
    """Synchronous critical speeds of the overhung disk: forward above and backward below the
    non-rotating frequency, and the undamped Campbell branch passes through each. The disk's
    polar inertia exceeds its diametral one, so the M - G_vw of forward whirl is indefinite
    and the tilting mode has no forward critical speed (flagged negative)."""
    cs = drilljax.critical_speeds_rad(overhung_rotor)
    fw, bw = np.asarray(cs["forward"]), np.asarray(cs["backward"])
    assert np.all(np.isfinite(fw)) and np.all(np.isfinite(bw))
    w0 = float(drilljax.natural_frequencies(overhung_rotor)["lateral"][0])
    f1, b1 = fw[fw > 0][0], bw[bw > 0][0]
    assert b1 < w0 < f1  # measured 208.7 < 224.7 < 243.6 rad/s
    assert np.any(fw < 0)
    for speed, whirl in ((f1, True), (b1, False)):
        m = drilljax.complex_modes(overhung_rotor, speed / RPM)
        lam = np.asarray(m.eigenvalues)
        sel = np.asarray(m.valid) & (np.asarray(m.kind_index) == 0) & ((np.asarray(m.forward) > 0.5) == whirl)
        assert np.min(np.abs(lam[sel].imag - speed)) < 1e-6 * speed


def test_least_stable_root_is_not_chosen_by_round_off():
    """`rob` has no torsional mud damping, so several roots sit on the imaginary axis up to
    round-off (real parts of order 1e-13 of either sign). The least stable root must then be the
    lowest of them in frequency, with positive frequency, not whichever round-off favoured."""
    import jax.numpy as jnp

    from drilljax.model.modal import ROUND_OFF, _least_stable

    lam = np.asarray(drilljax.complex_modes(drilljax.load_case("rob"), method="full").eigenvalues)
    modes = drilljax.complex_modes(drilljax.load_case("rob"))
    ls = complex(np.asarray(modes.least_stable))
    assert abs(ls.real) <= ROUND_OFF * abs(ls) and ls.imag > 0
    undamped = lam[np.abs(lam.real) <= ROUND_OFF * np.abs(lam)]
    assert len(undamped) >= 2 and ls.imag == pytest.approx(np.abs(undamped.imag).min(), rel=1e-6)
    # Synthetic: round-off of either sign on two undamped pairs, a damped pair, a divergence.
    roots = jnp.array([-1e-14 + 5j, 2e-14 - 5j, 3e-13 + 2j, -1e-13 - 2j, -0.5 + 1j, -0.5 - 1j])
    assert complex(_least_stable(roots)) == 3e-13 + 2j
    assert complex(_least_stable(jnp.append(roots, 0.3 + 0j))) == 0.3 + 0j
