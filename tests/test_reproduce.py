"""`drilljax reproduce`: the verdict on an ensemble trend, the paired differences it is
judged on, the ensemble summary, and (slow) the whole pipeline on small runs."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from drilljax import replace
from drilljax.design.sweep import _dataset
from drilljax.io.grid import Axis
from drilljax.simulation.starts import ensemble_keys, random_offsets
from drilljax.studies.paper import reproduce as rp
from drilljax.studies.paper.claims import CLAIMS
from drilljax.studies.paper.runs import (
    ENSEMBLES,
    EVEN,
    MODAL_RUNS,
    RUNS,
    STEADY_RUNS,
    Ensemble,
    ModalRun,
    Run,
    SteadyRun,
)


def test_verdict_is_a_t_interval_on_the_mean():
    assert rp.verdict(0.5, 0.2, 12) == "holds"  # t(0.975, 11) = 2.20: 0.5 - 0.44 > 0
    assert rp.verdict(0.4, 0.2, 12) == "unresolved"
    assert rp.verdict(0.5, 0.2, 4) == "unresolved"  # t(0.975, 3) = 3.18: the same numbers from 4 starts
    assert rp.verdict(-0.5, 0.2, 12) == "fails"
    assert rp.verdict(1.0, float("nan"), 1) == "unresolved"  # one start: no standard error


VALUES = [0.01, 0.02, 0.03]
ROB_PAIRED = {c.text for c in CLAIMS if c.kind == "paired" and c.text.startswith("ROB")}


def _summaries(members: dict) -> dict:
    return {"rob-clearance": {"axis": "impactors.clearance", "values": VALUES, "members": members}}


B = [[17.0, 18.0, 17.5, 18.5], [15.0, 16.5, 15.0, np.nan], [17.0, 18.0, 17.0, 16.0]]
C = [[10.0, 11.0, 10.0, 10.5], [9.0, 9.5, 9.5, 9.0], [9.5, 9.0, 9.6, 8.8]]
RATE = [[5.0, 6.0, 5.5, 6.0], [3.0, 3.5, 3.0, 3.2], [2.0, 2.2, 1.8, 2.1]]
FRAC = [[0.98, 0.97, 0.99, 0.98], [0.06, 0.07, 0.05, 0.06], [0.07, 0.02, 0.08, 0.03]]  # 20 vs 30: mixed
SPEED = [[0.002, 0.003, 0.002, 0.002], [0.045, 0.042, 0.044, 0.049], [0.079, 0.092, 0.084, 0.090]]  # m/s


def test_paired_claims_are_per_start_differences():
    """Each ensemble claim is judged on the mean and standard error of the per-start
    difference between two clearances, skipping starts that failed (NaN) at either."""
    rows = rp.compare(_summaries({"amplitude_B": B, "amplitude_C": C, "impact_rate": RATE, "contact_fraction": FRAC,
                                  "impact_speed": SPEED}))
    paired = [r for r in rows if "verdict" in r]
    assert len(paired) == len(ROB_PAIRED) == 9
    assert len(rows) == 9  # claims on runs and ensembles that are missing are left out
    by = {r["claim"]: r for r in paired}
    b30 = by["ROB, random starts: d = 20 mm suppresses more than d = 30 mm at B (amplitude d30 - d20)"]
    d = np.array(B[2][:3]) - np.array(B[1][:3])  # the fourth start failed at d = 20 mm
    assert b30["starts"] == 3
    assert b30["difference"] == pytest.approx(d.mean(), rel=1e-3)
    assert b30["stderr"] == pytest.approx(d.std(ddof=1) / np.sqrt(3), rel=1e-2)
    assert b30["verdict"] == "holds" and b30["agrees"]
    c30 = by["ROB, random starts: d = 20 mm suppresses more than d = 30 mm at C (amplitude d30 - d20)"]
    dc = np.array(C[2]) - np.array(C[1])
    assert c30["difference"] == pytest.approx(-0.025) and c30["stderr"] == pytest.approx(dc.std(ddof=1) / 2, rel=1e-2)
    assert c30["verdict"] == "unresolved" and not c30["agrees"]
    c10 = by["ROB, random starts: d = 10 mm leaves more whirl at C than d = 20 mm (amplitude d10 - d20)"]
    assert c10["difference"] == pytest.approx(1.125) and c10["verdict"] == "holds"
    assert [r["verdict"] for r in paired if "impact rate" in r["claim"]] == ["holds", "holds"]
    f10 = by["ROB, random starts: in contact more of the time at d = 10 mm than at 20 mm (contact fraction d10 - d20)"]
    assert f10["verdict"] == "holds"
    f20 = by["ROB, random starts: in contact more of the time at d = 20 mm than at 30 mm (contact fraction d20 - d30)"]
    df = np.array(FRAC[1]) - np.array(FRAC[2])
    assert f20["difference"] == pytest.approx(df.mean(), abs=1e-4) and f20["verdict"] == "unresolved"
    s10 = by["ROB, random starts: impactors strike their walls more slowly at d = 10 mm than at 20 mm "
             "(impact speed d20 - d10)"]
    assert s10["difference"] == pytest.approx(np.mean(np.subtract(SPEED[1], SPEED[0])))
    assert s10["verdict"] == "holds" and s10["agrees"]
    s20 = by["ROB, random starts: impactors strike their walls more slowly at d = 20 mm than at 30 mm "
             "(impact speed d30 - d20)"]
    assert s20["difference"] == pytest.approx(np.mean(np.subtract(SPEED[2], SPEED[1]))) and s20["verdict"] == "holds"
    # a difference of the wrong sign fails
    flipped = rp.compare(_summaries({"amplitude_B": B, "amplitude_C": C, "impact_rate": RATE[::-1],
                                     "contact_fraction": FRAC, "impact_speed": SPEED}))
    assert [r["verdict"] for r in flipped if "impact rate" in r["claim"]] == ["fails", "fails"]
    table = rp.markdown_table(rows)
    assert "| +1.83 ± 0.17 mm (3 starts) | trend holds |" in table
    assert "| -0.025 ± 0.21 mm (4 starts) | not resolved (the 95 % interval contains 0) |" in table
    assert json.loads(json.dumps(rows)) == rows


def test_claims_on_one_value_ensembles():
    """The DA magnitudes are ensemble means; even against mode-oriented masses is a per-start
    difference between two one-value ensembles of the same starts."""
    even, mode = [[5.0, 5.1, 4.9, np.nan]], [[3.2, 3.4, 3.1, 3.3]]
    s = {"da-even-random": {"members": {"amplitude_D": even}, "mean": {"amplitude_D": [5.0]},
                            "stderr": {"amplitude_D": [0.058]}, "n_ok": [3]},
         "da-mode-random": {"members": {"amplitude_D": mode}, "mean": {"amplitude_D": [3.25]},
                            "stderr": {"amplitude_D": [0.065]}, "n_ok": [4]}}
    def rows_of(s):
        return {r["claim"]: r for r in rp.compare(s)}

    rows = rows_of(s)
    even_row = rows["DA amplitude at D, even masses (mean of random impactor starts)"]
    assert even_row["deviation"] == pytest.approx(5 / 7 - 1, abs=1e-3)
    assert even_row["stderr"] == 0.058 and even_row["starts"] == 3 and not even_row["within_25_percent"]
    assert "| 7.0 mm | 5.00 ± 0.058 mm (3 starts) | -29 % (outside 25 %) |" in rp.markdown_table([even_row])
    assert rows["DA amplitude at D, mode-oriented masses (mean of random impactor starts)"]["drilljax"] == 3.25
    d = np.array([1.8, 1.7, 1.8])  # the fourth start failed with even masses
    r = rows["DA, random starts: mode-oriented masses suppress more than even (amplitude at D, even - mode)"]
    assert r["starts"] == 3 and r["difference"] == pytest.approx(d.mean(), rel=1e-3)
    assert r["stderr"] == pytest.approx(d.std(ddof=1) / np.sqrt(3), rel=1e-2) and r["verdict"] == "holds"
    s["da-even-random"]["mean"]["amplitude_D"] = [float("nan")]  # every start failed
    failed = rows_of(s)["DA amplitude at D, even masses (mean of random impactor starts)"]
    assert failed["drilljax"] is None and failed["deviation"] is None and not failed["within_25_percent"]
    assert "| no value (3 starts) | not finite |" in rp.markdown_table(list(rows_of(s).values()))
    json.dumps(list(rows_of(s).values()), allow_nan=False)
    s["da-mode-random"]["members"]["amplitude_D"] = [[3.2, 3.4, 3.1]]
    with pytest.raises(ValueError, match="one-value ensembles of the same starts"):
        rp.compare(s)


def test_paired_claim_without_starts_or_value():
    """No start that succeeded at both clearances: no number (JSON null), not resolved. A claim
    on a clearance the ensemble lacks is an error, not a silent skip."""
    nan = [[np.nan] * 4] * 3
    rows = rp.compare(_summaries({"amplitude_B": nan, "amplitude_C": C, "impact_rate": RATE, "contact_fraction": FRAC,
                                  "impact_speed": SPEED}))
    r = rows[0]
    assert r["starts"] == 0 and r["difference"] is None and r["stderr"] is None and r["verdict"] == "unresolved"
    assert "(0 starts) | not resolved" in rp.markdown_table(rows)
    json.dumps(rows, allow_nan=False)
    short = {"rob-clearance": {"axis": "impactors.clearance", "values": [0.01, 0.02], "members": {
        "amplitude_B": B[:2], "amplitude_C": C[:2], "impact_rate": RATE[:2]}}}
    with pytest.raises(ValueError, match="no impactors.clearance = 0.03"):
        rp.compare(short)


def test_riding_claims_read_the_fixed_points():
    """The wall-riding rows compare the fixed point's amplitudes with the paper's ROB figures
    and report whether drilljax finds that whirl stable."""
    fp = {"amplitude_mm": {"B": 14.3, "C": 7.64}, "stable": False, "ok": True}
    rows = {r["claim"]: r for r in rp.compare({"rob-286-riding": fp})}
    assert len(rows) == 3
    b = rows["ROB amplitude at B, 286 kg, d = 10 mm, wall-riding whirl (fixed point)"]
    assert b["drilljax"] == 14.3 and b["deviation"] == pytest.approx(0.021, abs=1e-3) and b["within_25_percent"]
    stable = next(r for k, r in rows.items() if "is stable" in k)
    assert stable["drilljax"] == "no" and not stable["agrees"]


def test_modal_claims_read_the_linear_models():
    """The linear rows take the critical speed nearest the paper's, the collar peak of that
    forward mode, and the growth rate, frequency and damping ratio of the least stable root."""
    s = {"rob-modes": {"forward_rpm": [100.0, 118.9, 150.0], "forward_collar_peak_m": [3.0, 4.5, 6.0],
                       "torsional_rpm": [294.5]},
         "da-long-modes": {"forward_rpm": [], "forward_collar_peak_m": [], "torsional_rpm": [33.9, 103.5]},
         "kxy-modes": {"least_stable": [0.5, 10.0]}}
    rows = {r["claim"]: r for r in rp.compare(s)}
    assert len(rows) == 6  # rob-143-modes and da-modes are missing: their rows are left out
    assert rows["ROB forward critical speed, 286 kg of impactors (Fig. 6)"]["drilljax"] == 118.9
    peak = next(r for k, r in rows.items() if k.startswith("ROB whirl mode at 119 rpm"))
    assert peak["drilljax"] == 4.5 and peak["deviation"] == 0.0
    assert rows["1.2 km string: first torsional critical speed (Figs 20-21)"]["drilljax"] == 33.9
    zeta = next(r for k, r in rows.items() if "damping ratio" in k)
    assert zeta["drilljax"] == pytest.approx(-0.5 / np.hypot(0.5, 10.0), abs=1e-3)
    assert next(r for k, r in rows.items() if "growth rate" in k)["drilljax"] == 0.5


def test_long_string_wob_claim_needs_every_member_inside_the_band():
    """The 1.2 km 'up to 30 kN' row holds only if no start at any WOB is flagged as stick-slip over
    the final window; the Kxy rows read the whirl's growth rate."""
    text = "1.2 km, Coulomb: suppressed with dampers at every WOB from 1 to 30 kN (2 random impactor starts each)"
    swing = {"bit_rpm_min": [20.0, 27.0], "bit_rpm_max": [48.0, 40.0]}  # narrower at the larger WOB
    inside = {"members": {"stick_slip": [[False, False], [False, False]]}, "mean": swing}
    rows = {r["claim"]: r for r in rp.compare({"long-c-wob": inside})}
    assert rows[text]["agrees"] and rows[text]["drilljax"] == "yes"
    sudden = next(k for k in rows if "wider at 30 kN" in k and "from t = 0" in k)
    assert not rows[sudden]["agrees"]  # 28 rpm wide at 1 kN, 13 at 30 kN
    one_out = {"members": {"stick_slip": [[False, False], [False, True]]}, "mean": swing}
    assert not {r["claim"]: r for r in rp.compare({"long-c-wob": one_out})}[text]["agrees"]
    # the WOB trend compares the mean swing (max - min) at the last WOB with that at the first
    grows = next(c for c in CLAIMS if "spun up" in c.text and "wider" in c.text)
    wider = {"long-c-up-wob": {"mean": {"bit_rpm_min": [33.0, 31.0, 26.0], "bit_rpm_max": [35.0, 37.0, 42.0]}}}
    narrower = {"long-c-up-wob": {"mean": {"bit_rpm_min": [20.0, 22.0, 27.0], "bit_rpm_max": [48.0, 46.0, 40.0]}}}
    assert grows.measure(wider) is True and grows.measure(narrower) is False
    # every start at 30 kN failed: no value, not a failed trend
    failed = {"long-c-up-wob": {"mean": {"bit_rpm_min": [33.0, 31.0, np.nan], "bit_rpm_max": [35.0, 37.0, np.nan]},
                                "members": {"stick_slip": [[False, False], [False, False], [True, True]]}}}
    assert grows.measure(failed) is None
    row = next(r for r in rp.compare(failed) if r["claim"] == grows.text)
    assert row["drilljax"] is None and not row["agrees"]
    assert f"| {grows.text} | yes | no value | no value |" in rp.markdown_table([row])
    json.dumps(row, allow_nan=False)
    # growth verdicts: the fitted rate against the one-sided 97.5 % t point of its 6 degrees of
    # freedom (2.447) times its standard error, from the run's own scatter
    def fit(rate, stderr):
        return {"rate": rate, "stderr": stderr, "dof": 6}

    kxy = {"kxy-none": {"whirl_growth_fit_per_s": {"D": fit(0.55, 0.01)}, "stick_slip": True,
                        "amplitude_mm": {"D": 400.0}},
           "kxy": {"whirl_growth_fit_per_s": {"D": fit(0.01, 0.02)}, "stick_slip": False, "amplitude_mm": {"D": 12.0}}}
    rows = {r["claim"]: r for r in rp.compare(kxy)}
    unstable = "Kxy = 7 kN/m Coulomb, no dampers: unstable (the whirl at D grows over 6-10 s)"
    stable = "Kxy = 7 kN/m Coulomb with dampers: stable (the whirl at D does not grow over 6-10 s)"
    assert rows[unstable]["agrees"] and rows[stable]["agrees"]
    kxy["kxy"]["whirl_growth_fit_per_s"]["D"] = fit(0.05, 0.02)  # 2.5 errors above 0: growing, not stable
    assert not {r["claim"]: r for r in rp.compare(kxy)}[stable]["agrees"]
    kxy["kxy"]["whirl_growth_fit_per_s"]["D"] = fit(0.048, 0.02)  # 2.4 errors: not resolved as growth, stable
    assert {r["claim"]: r for r in rp.compare(kxy)}[stable]["agrees"]
    del kxy["kxy"]["whirl_growth_fit_per_s"]["D"]  # no fitted rate (a run too short): no value, not "stable"
    row = {r["claim"]: r for r in rp.compare(kxy)}[stable]
    assert row["drilljax"] is None and not row["agrees"]


def test_one_run_against_another_is_a_tie_within_the_resolution():
    """Fig. 10's row compares the impactor speed at C of two runs: apart by less than 1 % (what
    the metrics are converged to) they are a tie, not a trend either way."""
    text = "ROB: the impactor at C moves faster relative to the collar with 286 kg than with 143 kg (peak speed)"

    def row(a, b):
        other = {"amplitude_mm": {"B": 14.0, "C": 8.0}, "whirl_speed_mm_s": {"B": 180.0, "C": 105.0}}  # other rows'
        s = {k: {"impactor_speed_mm_s": {"C": v}, **other} for k, v in (("rob-286", a), ("rob-143", b))}
        return next(r for r in rp.compare(s) if r["claim"] == text)

    assert row(124.68, 123.85)["verdict"] == "tie" and not row(124.68, 123.85)["agrees"]  # +0.67 %
    assert row(124.68, 124.75)["verdict"] == "tie"  # -0.06 %
    assert row(130.0, 124.0)["verdict"] == "holds" and row(130.0, 124.0)["agrees"]
    assert row(120.0, 124.0)["verdict"] == "fails"
    r = row(124.68, 123.85)
    assert r["drilljax"] == 124.68 and r["versus"] == 123.85 and r["deviation"] == pytest.approx(0.0067, abs=1e-4)
    assert r["kind"] == "exceeds"
    line = rp.markdown_table([r])
    assert "124.68 against 123.85 mm/s (+0.67 %) | not resolved (a tie: apart by less than 1 %)" in line
    # no value where either figure is missing or the reference is zero; the rows stay JSON without NaN
    for a, b in ((float("nan"), 124.0), (124.0, 0.0), (None, 124.0)):
        r = row(a, b)
        assert r["verdict"] == "no value" and not r["agrees"] and r["deviation"] is None
        assert rp.markdown_table([r]).rstrip().endswith("| yes | no value | no value |")
        json.dumps(r, allow_nan=False)


def test_a_run_without_the_metric_a_claim_reads_is_an_error():
    """A claim whose run is missing is left out (a partial reproduce); one whose run lacks the
    metric it reads raises, so that a renamed metric cannot silently drop a row."""
    assert rp.compare({}) == []
    with pytest.raises(KeyError, match="whirl_growth_fit_per_s"):
        rp.compare({"kxy": {"stick_slip": False, "amplitude_mm": {"D": 12.0}}})


def _forward_shape_peak(case, rpm):
    """The forward critical speed nearest `rpm` (rpm) and the depth below A (m) of the largest
    interior maximum of its deflection in the collar, computed apart from `modal_summary`:
    scipy's ``K x = Omega^2 (M - G_vw) x`` on the assembled matrices, and the deflection
    between nodes from the cubic through each element's end deflections and slopes."""
    import scipy.linalg

    from drilljax import assemble
    from drilljax.model.assembly import NODE_DOFS, PSI_V, V
    from drilljax.model.modal import blocks
    from drilljax.model.reports import node_depths

    mats = {k: np.asarray(v) for k, v in assemble(case).items()}
    b = blocks(case)
    lam, X = scipy.linalg.eigh(mats["stiffness"][np.ix_(b.v, b.v)],
                               mats["mass"][np.ix_(b.v, b.v)] - mats["gyroscopic"][np.ix_(b.v, b.w)])
    speeds = np.sqrt(lam) * 30.0 / np.pi
    k = int(np.argmin(np.abs(speeds - rpm)))
    x = np.zeros(NODE_DOFS * case.n_nodes)
    x[b.v] = X[:, k]
    v, slope = x[V::NODE_DOFS], x[PSI_V::NODE_DOFS]  # psi_v = dv/dz
    z = np.asarray(node_depths(case))
    top, bottom = case.node("A"), case.node("B")
    s = np.linspace(0.0, 1.0, 2000, endpoint=False)
    depth, amp = [], []
    for e in range(top, bottom):
        h = z[e + 1] - z[e]
        depth.append(z[e] + s * h)
        amp.append(np.abs((1 - 3 * s**2 + 2 * s**3) * v[e] + h * (s - 2 * s**2 + s**3) * slope[e]
                          + (3 * s**2 - 2 * s**3) * v[e + 1] + h * (s**3 - s**2) * slope[e + 1]))
    depth, amp = np.concatenate(depth) - z[top], np.concatenate(amp)
    inner = [j for j in range(1, len(amp) - 1) if amp[j] >= amp[j - 1] and amp[j] >= amp[j + 1]]
    j = max(inner, key=lambda j: amp[j])
    nodes = np.abs(v[top:bottom + 1])
    return speeds[k], depth[j], z[top:bottom + 1] - z[top], nodes / nodes.max()


def test_modal_summary_of_the_rob_string():
    """`modal_summary` lists the forward critical speeds with the peak of each shape inside the
    collar: at 119 rpm it is C, 4.5 m below A (Fig. 6); the least stable root is [re, im]."""
    from drilljax import load_case

    case = load_case("rob")
    m = rp.modal_summary(case)
    i = int(np.argmin(np.abs(np.asarray(m["forward_rpm"]) - 119.0)))
    assert m["forward_rpm"][i] == pytest.approx(118.9, abs=0.05)  # measured 118.86 rpm
    # The nodes are 1.5 m apart, so the peak can only be a node: check it against the peak of the
    # continuous shape, computed apart. Measured: 118.8589 rpm, peak 4.959 m below A, 0.29 m short
    # of the midpoint to the next node, and |v| at 4.5 m 3.1 % above 6.0 m and 14 % above 3.0 m.
    rpm, peak, nodes, amp = _forward_shape_peak(case, 119.0)
    assert m["forward_rpm"][i] == pytest.approx(rpm, rel=1e-9)
    assert peak == pytest.approx(4.959, abs=0.01)
    assert m["forward_collar_peak_m"][i] == nodes[np.argmin(np.abs(nodes - peak))] == 4.5
    j = int(np.nonzero(nodes == 4.5)[0][0])
    assert amp[j] > 1.02 * amp[j + 1] and amp[j] > 1.09 * amp[j - 1]  # measured 1.031 and 1.142
    assert np.isnan(m["forward_collar_peak_m"][0])  # the pendulum mode bends nowhere inside the collar
    assert len(m["least_stable"]) == 2 and m["rpm"] == 119.0
    assert m["torsional_rpm"] and all(0.0 <= r <= 300.0 for r in m["torsional_rpm"])


def test_ensemble_needs_two_starts_and_its_own_key(tmp_path):
    with pytest.raises(ValueError, match="at least 2"):
        Ensemble("e", "rob", (), "impactors.clearance", (0.01,), "one start", quick_members=1)
    runs = [Run("same", "rob", (), "a run")]
    ens = [Ensemble("same", "rob", (), "impactors.clearance", (0.01,), "an ensemble")]
    with pytest.raises(ValueError, match="keys must differ"):
        rp.reproduce(tmp_path, quick=True, progress=False, runs=runs, ensembles=ens)
    assert not any(tmp_path.iterdir())


def test_ensemble_summary_from_a_sweep_dataset():
    """Amplitudes and RMS come out in mm per value and start, the contact fraction as it is."""
    axis = Axis("impactors.clearance", np.array([0.01, 0.02]), "m")
    rng = np.random.default_rng(0)
    m = {name: rng.uniform(0.005, 0.02, 6) for name in ("amplitude_B", "amplitude_C", "rms_C")}
    m["contact_fraction"] = rng.uniform(0.0, 0.2, 6)
    for stat in ("min", "max", "mean"):
        m[f"bit_speed_{stat}"] = rng.uniform(7.0, 11.0, 6)
    m["impact_rate"] = rng.uniform(0.0, 10.0, 6)
    m["impact_speed"] = rng.uniform(0.0, 0.5, 6)
    m["steps"] = np.full(6, 1000)
    m["result"] = np.zeros(6, dtype=int)
    m["stick_slip_flag"] = np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    m["result"][4] = 1  # a failed solve: its flag (NaN in the dataset) does not show it is free of stick-slip
    ds = _dataset([axis], 3, m, {})
    s = rp.ensemble_summary(ds)
    assert s["axis"] == "impactors.clearance" and s["values"] == [0.01, 0.02] and s["starts"] == 3
    assert s["n_ok"] == [3, 2]
    assert s["members"]["stick_slip"] == [[False, True, False], [False, True, False]]
    assert "stick_slip" not in s["mean"] and np.isnan(ds["stick_slip_flag"].values[1, 1])
    np.testing.assert_allclose(ds["stick_slip_flag_mean"].values, [1 / 3, 0.0])  # the share of members flagged
    m["result"][4] = 0
    s = rp.ensemble_summary(_dataset([axis], 3, m, {}))
    np.testing.assert_allclose(s["members"]["amplitude_C"], 1e3 * m["amplitude_C"].reshape(2, 3))
    np.testing.assert_allclose(s["members"]["contact_fraction"], m["contact_fraction"].reshape(2, 3))
    np.testing.assert_allclose(s["members"]["impact_rate"], m["impact_rate"].reshape(2, 3))
    np.testing.assert_allclose(s["members"]["impact_speed"], m["impact_speed"].reshape(2, 3))
    np.testing.assert_allclose(s["mean"]["rms_C"], 1e3 * m["rms_C"].reshape(2, 3).mean(-1))
    np.testing.assert_allclose(s["members"]["bit_rpm_min"], 30 / np.pi * m["bit_speed_min"].reshape(2, 3))
    np.testing.assert_allclose(s["stderr"]["bit_rpm_min"],
                               30 / np.pi * m["bit_speed_min"].reshape(2, 3).std(-1, ddof=1) / np.sqrt(3))
    assert "steps" not in s["members"]
    json.dumps(s)  # JSON-ready


def test_summaries_are_written_without_nan():
    """A failed member's NaN becomes JSON null in summaries.json, as in comparison.json."""
    s = {"run": {"amplitude_mm": {"B": float("nan"), "D": 1.5}}, "ens": {"members": {"a": [[1.0, float("inf")]]}}}
    out = rp.json_ready(s)
    assert out == {"run": {"amplitude_mm": {"B": None, "D": 1.5}}, "ens": {"members": {"a": [[1.0, None]]}}}
    json.dumps(out, allow_nan=False)


def _offsets(key, case):
    imp = case.impactors
    return np.asarray(jnp.concatenate(random_offsets(key, imp.masses.shape[0], imp.clearance, case.spin)))


def test_random_start_runs_share_the_ensembles_first_start():
    """A run that names an ensemble starts where that ensemble's first member starts at the
    run's clearance: the same impactor offsets and velocities relative to the collar (they
    depend on the key, the clearance, the spin and the impactor count). Only the Kxy runs,
    at 93 rpm, borrow a key from an ensemble run at 91 rpm."""
    by_key = {e.key: e for e in ENSEMBLES}
    shared = set()
    for r in (r for r in RUNS if r.ensemble):
        e = by_key[r.ensemble]
        for quick in (False, True):
            key = rp.first_start_key(e, quick)
            np.testing.assert_array_equal(np.asarray(key), np.asarray(ensemble_keys(rp.ENSEMBLE_SEED,
                                                                                    rp.n_members(e, quick))[0]))

            run_case, ens_case = rp._case(r, quick), rp._case(e, quick)
            same = [np.array_equal(_offsets(key, run_case), _offsets(key, replace(ens_case, e.axis, v)))
                    for v in e.values]
            if any(same):
                shared.add(r.key)
    assert shared == {r.key for r in RUNS if r.ensemble} - {"kxy", "kxy-st"}
    assert {"rob-d10r", "rob-d20r", "rob-d30r", "da-even", "da-mode", "st-mu035"} <= shared


def _same_case(a, b):
    la, ta = jax.tree_util.tree_flatten(a)
    lb, tb = jax.tree_util.tree_flatten(b)
    return ta == tb and all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(la, lb, strict=True))


@pytest.mark.parametrize("quick", [False, True])
def test_each_run_and_ensemble_has_a_command_that_reruns_it(quick):
    """`reproduce.command` parsed by the CLI builds the same case, from the same start, and for an
    ensemble the same axis values, starts and seed."""
    import shlex

    from drilljax.cli.main import build_parser
    from drilljax.io.casefile import load_case_dict
    from drilljax.io.grid import prepare
    from drilljax.model.build import build
    from drilljax.simulation.starts import start_key

    parser = build_parser()
    for item in MODAL_RUNS:  # a linear model: `drilljax modes` at the run's speed
        args = parser.parse_args(shlex.split(rp.command(item, quick))[1:])
        assert args.command == "modes" and args.json and args.rpm == item.rpm
        assert _same_case(build(load_case_dict(args.case, args.overrides)),
                          build(load_case_dict(item.case, item.overrides))), item.key
    for item in STEADY_RUNS:  # a fixed point: `drilljax sweep --method steady` at the case's clearance
        args = parser.parse_args(shlex.split(rp.command(item, quick))[1:])
        job = prepare(args.case, args.overrides, args.grid, args.duration)
        case, axes = build(job.resolved), job.axes
        assert args.command == "sweep" and args.method == "steady" and args.ensemble is None
        expected = build(load_case_dict(item.case, item.overrides))
        assert [a.key for a in axes] == ["impactors.clearance"]
        assert axes[0].values == (float(expected.impactors.clearance[0]),)
        assert _same_case(case, expected), item.key
    for item in (*RUNS, *ENSEMBLES):
        argv = shlex.split(rp.command(item, quick))
        assert argv[0] == "drilljax"
        keys = [a.split("=", 2)[1] for a in argv if a.startswith(("--set=", "--grid="))]
        assert len(keys) == len(set(keys)), f"{item.key}: a key set twice in {argv}"
        args = parser.parse_args(argv[1:])
        if isinstance(item, Ensemble):
            job = prepare(args.case, args.overrides, args.grid, args.duration)
            case, axes = build(job.resolved), job.axes
            assert args.command == "sweep" and len(axes) == 1 and axes[0].key == item.axis
            assert axes[0].values == tuple(item.values)
            assert args.ensemble == rp.n_members(item, quick) and args.seed == rp.ENSEMBLE_SEED
            # every design of the sweep: the command's case at each grid value against the run's
            for v in item.values:
                at = f"{item.axis}={float(v)!r}"
                assert _same_case(build(load_case_dict(args.case, [*args.overrides, at])),
                                  build(load_case_dict(item.case, [*rp.run_overrides(item, quick), at]))), item.key
            continue
        else:
            assert args.command == "simulate" and args.duration is None
            case = build(load_case_dict(args.case, args.overrides))
            expected = rp._case(item, quick)
            if item.ensemble is None:
                assert args.random_start is None
            else:  # the run's start is the first of its ensemble, which start 0 of the seed is
                assert args.random_start == 0 and args.seed == rp.ENSEMBLE_SEED
                by_key = {e.key: e for e in ENSEMBLES}
                np.testing.assert_array_equal(np.asarray(start_key(args.seed, 0)),
                                              np.asarray(rp.first_start_key(by_key[item.ensemble], quick)))
        assert _same_case(case, expected), item.key


@pytest.mark.slow
def test_reproduce_pipeline_on_small_runs(tmp_path):
    """`reproduce --quick` on a reduced model: a random-start run, a two-start ensemble, every
    output file, and rows for the claims whose runs were made."""
    small = ("simulation.lateral_modes=6", "simulation.torsional_modes=2")
    runs = [Run("rob-d20r", "rob", (EVEN, "impactors.clearance=0.02", *small), "d = 20 mm", ensemble="rob-clearance")]
    ens = [Ensemble("rob-clearance", "rob", (EVEN, *small), "impactors.clearance", (0.01, 0.02, 0.03), "clearance",
                    quick_members=2)]
    steady = [SteadyRun("rob-286-riding", "rob", (EVEN, *small), "riding")]
    modal = [ModalRun("rob-modes", "rob", (EVEN,), "modes")]
    rows = rp.reproduce(tmp_path, quick=True, progress=False, runs=runs, ensembles=ens, steady_runs=steady,
                        modal_runs=modal)
    riding = {c.text for c in CLAIMS if "286 kg, d = 10 mm" in c.text and "wall-riding" in c.text}
    linear = {c.text for c in CLAIMS if c.text.startswith(("ROB forward critical speed, 286 kg", "ROB whirl mode"))}
    assert len(riding) == 3 and len(linear) == 2 and {r["claim"] for r in rows} == ROB_PAIRED | riding | linear
    paired = [r for r in rows if r["claim"] in ROB_PAIRED]
    assert all(r["starts"] == 2 and np.isfinite(r["difference"]) for r in paired)
    # The fixed point of this 6-mode model whirls at 4.763 / 5.146 mm at B / C (measured; the full
    # model's is 14.3 / 7.6 mm): held to the rows' last digit (the rows round to 1e-3 mm).
    measured = {"B": 4.763, "C": 5.146}
    amplitudes = {r["claim"].split(" at ")[1][0]: r["drilljax"] for r in rows
                  if r["claim"] in riding and r.get("unit") == "mm"}
    assert amplitudes == pytest.approx(measured, abs=1e-3)
    summaries = json.loads((tmp_path / "summaries.json").read_text())
    assert summaries["rob-d20r"]["impacts"] > 0  # the moving start reaches the 20 mm wall
    assert np.shape(summaries["rob-clearance"]["members"]["amplitude_C"]) == (3, 2)
    assert np.shape(summaries["rob-clearance"]["members"]["impact_rate"]) == (3, 2)
    assert json.loads((tmp_path / "comparison.json").read_text()) == rows
    md = (tmp_path / "comparison.md").read_text()
    assert "| claim |" in md and f"`{rp.command(runs[0], True)}`" in md
    assert md.startswith(rp.QUICK_NOTE)  # a quick table says that its verdicts are not the full run's
    assert summaries["rob-d20r"]["command"] == rp.command(runs[0], True)
    assert summaries["rob-clearance"]["command"] == rp.command(ens[0], True)
    assert summaries["rob-286-riding"]["command"] == rp.command(steady[0], True)
    assert summaries["rob-modes"]["command"] == rp.command(modal[0], True) and f"`{rp.command(modal[0])}`" in md
    assert summaries["rob-286-riding"]["ok"] and summaries["rob-286-riding"]["contact_fraction"] == 1.0
    # --quick runs last 3 s: the clearance figures (whose whirl settles in 60 s) are left out, and said to be
    assert not (tmp_path / "fig11-13_rob_clearance.png").exists()
    assert "`fig11-13_rob_clearance` (60 s)" in md and "`fig12-13_rob_impactor` (60 s)" in md
    table = [line for line in md.splitlines() if line.startswith("| ")]
    assert len(table) == len(rows) + 1 and not [line for line in table if "  " in line]  # no empty unit gaps
