"""`drilljax reproduce`: the verdict on an ensemble trend, the paired differences it is
judged on, the ensemble summary, and (slow) the whole pipeline on small runs."""

import json

import numpy as np
import pytest

from drilljax import reproduce as rp
from drilljax.ensemble import ensemble_keys
from drilljax.grid import Axis
from drilljax.paper import CLAIMS, ENSEMBLES, EVEN, Ensemble, Run
from drilljax.sweep import _dataset


def test_verdict_needs_two_standard_errors():
    assert rp.verdict(0.5, 0.2) == "holds"
    assert rp.verdict(0.3, 0.2) == "unresolved"
    assert rp.verdict(-0.3, 0.2) == "unresolved"
    assert rp.verdict(-0.5, 0.2) == "fails"
    assert rp.verdict(1.0, float("nan")) == "unresolved"  # one start: no standard error


def _summaries(members: dict) -> dict:
    return {"rob-clearance": {"members": members}}


def test_paired_claims_are_per_start_differences():
    """Each ensemble claim is judged on the mean and standard error of the per-start
    difference, skipping starts that failed (NaN) at either value."""
    b = [[17.0, 18.0, 17.5, 18.5], [15.0, 16.5, 15.0, np.nan], [17.0, 18.0, 17.0, 16.0]]
    c = [[10.0, 11.0, 10.0, 10.5], [9.0, 9.5, 9.5, 9.0], [9.5, 9.0, 9.6, 8.8]]
    cf = [[0.12, 0.13, 0.11, 0.12], [0.05, 0.04, 0.05, 0.04], [0.03, 0.03, 0.02, 0.03]]
    rows = rp.compare(_summaries({"amplitude_B": b, "amplitude_C": c, "contact_fraction": cf}))
    paired = [r for r in rows if "verdict" in r]
    assert len(paired) == sum(cl.kind == "paired" for cl in CLAIMS) == 5
    assert len(rows) == 5  # claims on runs that are missing are left out
    by = {r["claim"]: r for r in paired}
    b30 = by["ROB, random starts: d = 20 mm suppresses more than d = 30 mm at B (amplitude d30 - d20)"]
    d = np.array(b[2][:3]) - np.array(b[1][:3])  # the fourth start failed at d = 20 mm
    assert b30["starts"] == 3
    assert b30["difference"] == pytest.approx(d.mean(), abs=1e-4)
    assert b30["stderr"] == pytest.approx(d.std(ddof=1) / np.sqrt(3), abs=1e-4)
    assert b30["verdict"] == "holds" and b30["agrees"]
    c30 = by["ROB, random starts: d = 20 mm suppresses more than d = 30 mm at C (amplitude d30 - d20)"]
    dc = np.array(c[2]) - np.array(c[1])
    assert c30["difference"] == pytest.approx(-0.025) and c30["stderr"] == pytest.approx(dc.std(ddof=1) / 2, abs=1e-4)
    assert c30["verdict"] == "unresolved" and not c30["agrees"]
    c10 = by["ROB, random starts: d = 10 mm leaves more whirl at C than d = 20 mm (amplitude d10 - d20)"]
    assert c10["verdict"] == "holds"
    # a difference of the wrong sign fails
    flipped = rp.compare(_summaries({"amplitude_B": b, "amplitude_C": c, "contact_fraction": cf[::-1]}))
    freq = [r for r in flipped if "contact fraction" in r["claim"]]
    assert [r["verdict"] for r in freq] == ["fails", "fails"]
    table = rp.markdown_table(rows)
    assert "trend holds" in table and "not resolved (within 2 standard errors)" in table
    assert "| -0.025 ± 0.21 mm (4 starts) | not resolved" in table


def test_ensemble_summary_from_a_sweep_dataset():
    """Amplitudes and RMS come out in mm per value and start, the contact fraction as it is."""
    axis = Axis("impactors.clearance", np.array([0.01, 0.02]), "m")
    rng = np.random.default_rng(0)
    m = {name: rng.uniform(0.005, 0.02, 6) for name in ("amplitude_B", "amplitude_C", "rms_C")}
    m["contact_fraction"] = rng.uniform(0.0, 0.2, 6)
    m["steps"] = np.full(6, 1000)
    m["result"] = np.zeros(6, dtype=int)
    ds = _dataset([axis], 3, m, {})
    s = rp.ensemble_summary(ds)
    assert s["axis"] == "impactors.clearance" and s["values"] == [0.01, 0.02] and s["starts"] == 3
    assert s["n_ok"] == [3, 3]
    np.testing.assert_allclose(s["members"]["amplitude_C"], 1e3 * m["amplitude_C"].reshape(2, 3))
    np.testing.assert_allclose(s["members"]["contact_fraction"], m["contact_fraction"].reshape(2, 3))
    np.testing.assert_allclose(s["mean"]["rms_C"], 1e3 * m["rms_C"].reshape(2, 3).mean(-1))
    assert "steps" not in s["members"]
    json.dumps(s)  # JSON-ready


def test_random_start_runs_share_the_ensembles_first_start():
    """The figure's random-start runs start where every ensemble's first member starts."""
    for n in {e.members for e in ENSEMBLES} | {e.quick_members for e in ENSEMBLES}:
        np.testing.assert_array_equal(np.asarray(ensemble_keys(rp.ENSEMBLE_SEED, n)[0]),
                                      np.asarray(rp.first_start_key()))


@pytest.mark.slow
def test_reproduce_pipeline_on_small_runs(tmp_path):
    """`reproduce --quick` on a reduced model: a random-start run, a two-start ensemble, every
    output file, and rows for the claims whose runs were made."""
    small = ("simulation.lateral_modes=6", "simulation.torsional_modes=2")
    runs = [Run("rob-d20r", "rob", (EVEN, "impactors.clearance=0.02", *small), "d = 20 mm", random_start=True)]
    ens = [Ensemble("rob-clearance", "rob", (EVEN, *small), "impactors.clearance", (0.01, 0.02, 0.03), "clearance",
                    quick_members=2)]
    rows = rp.reproduce(tmp_path, quick=True, progress=False, runs=runs, ensembles=ens)
    assert {r["claim"] for r in rows} == {c.text for c in CLAIMS if c.kind == "paired"}
    assert all(r["starts"] == 2 and np.isfinite(r["difference"]) for r in rows)
    summaries = json.loads((tmp_path / "summaries.json").read_text())
    assert summaries["rob-d20r"]["impacts"] > 0  # the moving start reaches the 20 mm wall
    assert np.shape(summaries["rob-clearance"]["members"]["amplitude_C"]) == (3, 2)
    assert json.loads((tmp_path / "comparison.json").read_text()) == rows
    assert "| claim |" in (tmp_path / "comparison.md").read_text()
    assert (tmp_path / "fig11-13_rob_clearance.png").exists()
