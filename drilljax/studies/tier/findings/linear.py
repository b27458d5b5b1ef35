"""Findings from the linear model and the fixed points (topic "modal"): how the paper's whirl
amplitudes scale with the eccentricity, the slow root of the hanging string, buckling, the
torsional damper against the strings' modal inertia, the Kxy thresholds and the energy balance
of the Kxy whirl, and the stability of the wall-riding whirl against the friction smoothing."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import brentq

from drilljax.analysis.steady import steady_metrics
from drilljax.model.assembly import NODE_DOFS, V, W, assemble
from drilljax.model.attached import attach_impactors
from drilljax.model.case import replace
from drilljax.model.modal import complex_modes
from drilljax.model.reports import modal_analysis
from drilljax.physics.contact import hertz_qk
from drilljax.simulation.dynamics import build_vector_field
from drilljax.studies.tier.findings.common import EVEN, HALF, MODE, claims, measure_command
from drilljax.studies.tier.record import Claim, Measurement, Variant
from drilljax.studies.tier.runner import case_of, to_host

OFF = ("impactors.enabled=false", "torsional_damper.enabled=false")
KXY = ("operation.rpm=93.0",)
KXY_DAMPERS = (MODE, "impactors.clearance=0.02", *KXY)


def _amp(m, p):
    return 1e3 * float(m[f"amplitude_{p}"])


def _lateral_root(modes):
    """The lateral mode of largest real part (the torsion of `da`, which nothing damps, has real
    parts of round-off: the case's least stable root would be one of those)."""
    lam = modes.eigenvalues
    lateral = modes.valid & (modes.kind_index == 0)
    return lam[jnp.argmax(jnp.where(lateral, lam.real, -jnp.inf))]


def _least_stable(case, rpm=None):
    return complex(np.asarray(_lateral_root(complex_modes(case, rpm))))


def threshold(case, rpm: float, lo: float, hi: float) -> float:
    """The cross-coupled stiffness (N/m) in ``[lo, hi]`` at which the least stable lateral mode of
    `case` at `rpm` crosses into the right half-plane (Brent's method to 0.1 N/m)."""
    f = jax.jit(lambda k: _lateral_root(complex_modes(_with_kxy(case, k), rpm)).real)
    return float(brentq(lambda k: float(f(k)), lo, hi, xtol=0.1))


def _with_kxy(case, k):
    return replace(case, "cross_coupling.kxy", k)


def whirl_energy_balance(case, rpm: float, point: str, radius: float) -> dict:
    """The energy balance of the least stable mode of `case` at `rpm`, as a circular whirl of
    `radius` (m) at `point`: the mean power (W) the cross-coupled stiffness feeds in and the mud
    damping takes out over one cycle, their difference (what anything else must take out to hold
    the orbit at that size), the mode's mechanical energy (J), and the growth rate
    ``(P_in - P_mud) / (2 E)`` that the balance implies (1/s; the mode's own real part to the
    extent that the growth over one cycle is small)."""
    modes = complex_modes(case, rpm)
    lam = np.asarray(modes.eigenvalues)
    lateral = np.asarray(modes.valid) & (np.asarray(modes.kind_index) == 0)
    i = int(np.argmax(np.where(lateral, lam.real, -np.inf)))
    x, omega = np.asarray(modes.shapes[i]), lam[i].imag
    mats = {k: np.asarray(v) for k, v in assemble(case).items()}
    node = case.node(point)
    ts = np.linspace(0.0, 2 * np.pi / omega, 256, endpoint=False)
    z = x[None, :] * np.exp(1j * omega * ts)[:, None]
    q, qd = np.real(z), np.real(1j * omega * z)
    r = np.hypot(q[:, NODE_DOFS * node + V], q[:, NODE_DOFS * node + W])
    s = radius / r.mean()
    q, qd = s * q, s * qd
    p_in = float(np.mean(np.einsum("ti,ti->t", -(q @ mats["circulatory"].T), qd)))
    p_mud = float(np.mean(np.einsum("ti,ij,tj->t", qd, mats["damping"], qd)))
    energy = float(np.mean(0.5 * np.einsum("ti,ij,tj->t", qd, mats["mass"], qd)
                           + 0.5 * np.einsum("ti,ij,tj->t", q, mats["stiffness"], q)))
    return dict(p_in=p_in, p_mud=p_mud, excess=p_in - p_mud, energy=energy, growth=(p_in - p_mud) / (2 * energy),
                real_part=float(lam[i].real), roundness=float(r.std() / r.mean()))


def _rob(v: Variant) -> dict:
    lin = steady_metrics(case_of("rob", ["impactors.enabled=false", "unbalance.eccentricity=0.001"], v))
    per_mm = {p: _amp(lin, p) for p in "BC"}
    m = modal_analysis(case_of("rob", [EVEN], v))
    att = modal_analysis(attach_impactors(case_of("rob", [EVEN], v)))
    near = lambda rep: min((e["rpm"] for e in rep["critical_speeds"] if e["whirl"] == "forward"),  # noqa: E731
                           key=lambda r: abs(r - 119.0))
    return dict(per_mm=per_mm, e_needed=dict(B=22.0 / per_mm["B"], C=12.0 / per_mm["C"]),
                overdamped=m["slowest_overdamped"], critical=near(m), attached_critical=near(att))


def _da(v: Variant) -> dict:
    lin = steady_metrics(case_of("da", ["impactors.enabled=false", "unbalance.eccentricity=0.001"], v))
    out = dict(per_mm_D=_amp(lin, "D"))
    for wob in (30000.0, 40000.0):
        case = case_of("da", [f"operation.wob={wob}"], v)
        out[f"wob{wob / 1e3:g}"] = dict(eigenvalue=float(build_vector_field(case).model.lam_lat[0]),
                                        least_stable=modal_analysis(case)["least_stable"]["eigenvalue"][0])
    long = case_of("da-long", ["operation.wob=30000.0"], v)
    out["long_wob30_eigenvalue"] = float(build_vector_field(long).model.lam_lat[0])
    for name, source in (("da", "da"), ("long", "da-long")):
        case = case_of(source, [], v)
        model = build_vector_field(case).model
        phi = float(model.tor_rows[model.rows([case.node("B")])[0], 0])
        j_modal = 1.0 / phi**2  # kg m^2: the first torsional mode's modal inertia at the bit
        out[name] = dict(modal_inertia=j_modal, damper_share=100 * float(case.torsional_damper.inertia) / j_modal,
                         omega=float(np.sqrt(model.lam_tor[0])))
    return out


def _kxy(v: Variant) -> dict:
    none = case_of("da", ["cross_coupling.kxy=7000.0", *OFF, *KXY], v)
    att = {name: _least_stable(attach_impactors(case_of("da", [masses, "cross_coupling.kxy=7000.0", *KXY], v)))
           for name, masses in (("mode", MODE), ("even", EVEN))}
    out = dict(max_re={f"{k / 1e3:g}": _least_stable(_with_kxy(none, k)).real for k in (4000.0, 5000.0, 6000.0)},
               attached={n: [lam.real, lam.imag] for n, lam in att.items()},
               attached_6=_least_stable(attach_impactors(case_of("da", [MODE, "cross_coupling.kxy=6000.0", *KXY],
                                                                  v))).real,
               threshold=threshold(none, 93.0, 4000.0, 7000.0) / 1e3,
               attached_threshold=threshold(attach_impactors(case_of("da", [MODE, *KXY], v)), 93.0,
                                            3000.0, 7000.0) / 1e3)
    out["energy_12mm"] = whirl_energy_balance(none, 93.0, "D", 0.012)
    # at D alone: the same forward whirl mode, the lateral mode nearest its frequency at every node
    whirl = _least_stable(none)
    modes = complex_modes(case_of("da", ["cross_coupling.kxy=7000.0", "cross_coupling.points=['D']", *OFF, *KXY], v))
    lam = np.asarray(modes.eigenvalues)
    lateral = np.asarray(modes.valid) & (np.asarray(modes.kind_index) == 0)
    at_d = lam[np.argmin(np.where(lateral, np.abs(lam.imag - whirl.imag), np.inf))]
    out["at_D"] = [float(at_d.real), float(at_d.imag)]
    return out


def _contact(v: Variant) -> dict:
    """The Hertz constant and stiffness of the default steel contact at 10 mm (Eq. A1): da's first
    station (every station of da is alike)."""
    case = case_of("da", [], v)
    imp = case.impactors
    r1, r2 = imp.radius[0], imp.housing_radius[0]
    b_over_a = r2 / (r2 - r1)
    return dict(qk=float(hertz_qk(b_over_a)), k=float(build_vector_field(case).k_contact[0]))


WIDTHS = (0.01, 0.005, 0.002, 0.001, 0.0005, 0.0002)  # m/s


def _riding(v: Variant) -> dict:
    f = jax.jit(steady_metrics)
    out = {}
    for name, source, overrides in (("rob286", "rob", [EVEN]), ("rob143", "rob", [HALF, "operation.rpm=117.0"]),
                                    ("da3", "da", ["impactors.clearance=0.003"]), ("da10", "da", [])):
        rows = {}
        for w in WIDTHS:
            m = to_host(f(case_of(source, [*overrides, f"smoothing.sliding_speed={w}"], v)))
            rows[f"{1e3 * w:g}"] = dict(max_re=m["max_real_eig"], stable=bool(m["stable"]))
        m = to_host(f(case_of(source, overrides, v)))
        out[name] = dict(widths=rows, amplitude_mm={p: _amp(m, p) for p in "BCD" if f"amplitude_{p}" in m})
    m = to_host(f(case_of("rob", [EVEN, "impactors.damping_along='normal'"], v)))
    out["rob286_normal"] = dict(max_re=m["max_real_eig"], amplitude_mm={p: _amp(m, p) for p in "BC"})
    return out


def _m(name, fn, doc):
    return Measurement(name, fn, "linear", "ci", "modal", measure_command(name), doc)


MEASUREMENTS = [
    _m("linear.rob", _rob, "rob: unbalance response per mm of eccentricity, slow root, attached impactors"),
    _m("linear.da", _da, "da: unbalance response, buckling, the torsional damper against the modal inertia"),
    _m("linear.kxy", _kxy, "Kxy: growth rates, stability thresholds, attached impactors, energy balance"),
    _m("linear.riding", _riding, "wall-riding fixed points under friction smoothing from 10 to 0.2 mm/s"),
    _m("linear.contact", _contact, "the Hertz constant and stiffness of the default contact"),
]

CLAIMS = claims("linear.rob", "rob.linear", {
    "per-mm-B": ("per_mm.B", "mm/mm", "rob at 119 rpm, no impactors: whirl at B per mm of eccentricity"),
    "per-mm-C": ("per_mm.C", "mm/mm", "rob at 119 rpm, no impactors: whirl at C per mm of eccentricity"),
    "e-for-22-B": ("e_needed.B", "mm", "eccentricity that would give the paper's 22 mm at B"),
    "e-for-12-C": ("e_needed.C", "mm", "eccentricity that would give the paper's 12 mm at C"),
    "slow-root": ("overdamped.real_part", "1/s", "rob: the slowest overdamped root (the hanging string's pendulum)"),
    "slow-root-time": ("overdamped.time_constant_s", "s", "rob: time constant of the slowest overdamped root"),
    "critical": ("critical", "rpm", "rob with 286 kg of impactors: forward critical speed near 119 rpm"),
    "attached-critical": ("attached_critical", "rpm", "rob: the same with the impactors fixed to the collar"),
}) + claims("linear.da", "da.linear", {
    "per-mm-D": ("per_mm_D", "mm/mm", "da at 91 rpm, no impactors: whirl at D per mm of eccentricity"),
    "eig-30kN": ("wob30.eigenvalue", "rad^2/s^2", "da at 30 kN on bit: lowest non-rotating lateral eigenvalue"),
    "eig-40kN": ("wob40.eigenvalue", "rad^2/s^2", "da at 40 kN on bit: lowest non-rotating lateral eigenvalue"),
    "root-40kN": ("wob40.least_stable", "1/s", "da at 40 kN on bit: the real root of the buckled string"),
    "long-eig-30kN": ("long_wob30_eigenvalue", "rad^2/s^2", "da-long at 30 kN: lowest lateral eigenvalue"),
    "modal-inertia": ("da.modal_inertia", "kg m^2", "da: modal inertia of the first torsional mode at the bit"),
    "damper-share": ("da.damper_share", "%", "da: the damper's 0.4 kg m^2 as a share of that modal inertia"),
    "torsion-1": ("da.omega", "rad/s", "da: first torsional natural frequency"),
    "long-modal-inertia": ("long.modal_inertia", "kg m^2", "da-long: modal inertia of the first torsional mode"),
    "long-damper-share": ("long.damper_share", "%", "da-long: the damper's inertia as a share of it"),
    "long-torsion-1": ("long.omega", "rad/s", "da-long: first torsional natural frequency"),
}) + claims("linear.contact", "contact", {
    "qk": ("qk", "1", "Hertz constant q_k of the default steel contact at 10 mm (R1 = 50 mm)"),
    "k": ("k", "N/m^1.5", "Hertz stiffness of that contact"),
}) + [Claim("da.linear.lanchester-cm", "da: the optimal c_M = J_A w of an untuned viscous damper at the first "
            "torsional mode", "N m s/rad", ("linear.da",), lambda r: 0.4 * float(r["linear.da"]["da"]["omega"]))] + claims("linear.kxy", "kxy.linear", {
    "max-re-4": ("max_re.4", "1/s", "da at 93 rpm, no dampers: largest real part at Kxy = 4 kN/m"),
    "max-re-5": ("max_re.5", "1/s", "the same at 5 kN/m"),
    "max-re-6": ("max_re.6", "1/s", "the same at 6 kN/m"),
    "threshold": ("threshold", "kN/m", "da at 93 rpm, no dampers: Kxy at which the forward mode turns unstable"),
    "attached-threshold": ("attached_threshold", "kN/m", "the same with the mode-oriented impactors fixed to the collar"),
    "attached-mode-re": ("attached.mode.0", "1/s", "Kxy 7 kN/m, mode-oriented impactors fixed: growth rate"),
    "attached-mode-im": ("attached.mode.1", "rad/s", "Kxy 7 kN/m, mode-oriented impactors fixed: frequency"),
    "attached-even-re": ("attached.even.0", "1/s", "Kxy 7 kN/m, even impactors fixed: growth rate"),
    "attached-even-im": ("attached.even.1", "rad/s", "Kxy 7 kN/m, even impactors fixed: frequency"),
    "attached-6": ("attached_6", "1/s", "Kxy 6 kN/m, mode-oriented impactors fixed: growth rate"),
    "p-in-12": ("energy_12mm.p_in", "W", "Kxy 7 kN/m, a 12 mm whirl at D: power the cross-coupling feeds in"),
    "p-mud-12": ("energy_12mm.p_mud", "W", "the same orbit: power the mud damping takes out"),
    "excess-12": ("energy_12mm.excess", "W", "the same orbit: what the impactors must take out to hold it"),
    "growth-12": ("energy_12mm.growth", "1/s", "the growth rate that energy balance implies"),
    "at-D-re": ("at_D.0", "1/s", "Kxy 7 kN/m at D alone, no dampers: real part of the least stable lateral mode"),
    "at-D-im": ("at_D.1", "rad/s", "the same: its frequency"),
}) + claims("linear.riding", "riding", {
    **{f"rob286-{k}": (f"rob286.widths.{k}.max_re", "1/s",
                       f"rob 286 kg riding whirl: largest real part at a sliding width of {k} mm/s") for k in
       ("10", "5", "2", "1", "0.5", "0.2")},
    **{f"rob143-{k}": (f"rob143.widths.{k}.max_re", "1/s",
                       f"rob 143 kg riding whirl: largest real part at a sliding width of {k} mm/s") for k in
       ("10", "5", "2", "1", "0.5", "0.2")},
    **{f"da3-{k}": (f"da3.widths.{k}.max_re", "1/s", f"da at 3 mm riding: largest real part at {k} mm/s")
       for k in ("10", "1", "0.2")},
    **{f"da10-{k}": (f"da10.widths.{k}.max_re", "1/s", f"da at 10 mm riding: largest real part at {k} mm/s")
       for k in ("10", "1", "0.2")},
    "da10-D": ("da10.amplitude_mm.D", "mm", "da at 10 mm: the riding whirl's amplitude at D"),
    "da3-D": ("da3.amplitude_mm.D", "mm", "da at 3 mm: the riding whirl's amplitude at D"),
    "normal-B": ("rob286_normal.amplitude_mm.B", "mm", "rob 286 kg riding, normal contact damping: amplitude at B"),
    "normal-C": ("rob286_normal.amplitude_mm.C", "mm", "the same at C"),
    "normal-re": ("rob286_normal.max_re", "1/s", "the same: largest real part"),
})
