"""The claims record (docs/claims.toml) and the documents that quote it: one source for every
simulated number the README, docs/ and optimize/README.md state. The numbers themselves are
re-measured by tests/test_claims_*.py."""

import math

import numpy as np
import pytest

from drilljax.studies.tier import catalogue as tier
from drilljax.studies.tier import paper as paper_record
from drilljax.studies.tier.record import (
    BASE,
    CHANCE,
    K_SIGMA,
    K_TRANSIENT,
    MARKER,
    ROOT,
    TRANSIENT_VARIANTS,
    Claim,
    Estimate,
    Measurement,
    Variant,
    assess,
    compare,
    load_record,
    quotes,
    shown_as,
)

RECORD = load_record()


def test_every_claim_is_recorded_and_every_record_entry_defined():
    defined, recorded = set(tier.CLAIMS), set(RECORD)
    assert not defined - recorded, f"not recorded: {sorted(defined - recorded)}"
    assert not recorded - defined, f"recorded but no longer defined: {sorted(recorded - defined)}"


@pytest.mark.parametrize("cid", sorted(tier.CLAIMS))
def test_record_entry_is_complete(cid):
    """Value, unit, measurements and command, commit, and (for a number) an uncertainty, how it was
    measured, and the tolerance K u."""
    e, c = RECORD[cid], tier.CLAIMS[cid]
    assert e["needs"] == list(c.needs) and e["unit"] == c.unit and e["text"] == c.text
    assert e["command"] and e["recorded"] and e["uncertainty_from"]
    assert e["tier"] == ("slow" if any(tier.MEASUREMENTS[n].tier == "slow" for n in c.needs) else "ci")
    if isinstance(e["value"], float):
        assert math.isfinite(e["value"])
        # a zero that every variant gives exactly is exact; any other number has an uncertainty
        assert e["uncertainty"] > 0 or (e["value"] == 0.0 and e["uncertainty_from"].endswith("every one gives 0)"))
        assert e["k"] == (K_TRANSIENT if e["uncertainty_from"].startswith(("transient", "linear/transient"))
                          else K_SIGMA)
        assert e["tolerance"] == pytest.approx(e["k"] * e["uncertainty"], rel=1e-12)
    else:
        assert "exact" in e["uncertainty_from"]


def test_a_claims_measurements_share_a_topic_and_a_tier():
    """A claim is checked in its topic's test file, where all its measurements are run, and by the
    default run or the slow one, never half by each."""
    for c in tier.CLAIMS.values():
        assert len({tier.MEASUREMENTS[n].topic for n in c.needs}) == 1, c.id
        assert len({tier.MEASUREMENTS[n].tier for n in c.needs}) == 1, c.id


def test_every_quoted_number_is_the_recorded_value():
    """Each ``<!--c ID-->NUMBER`` in the documents names a recorded claim and shows its value as
    recorded, rounded to the digits shown: a number the code no longer gives cannot stay."""
    found = quotes()
    assert len(found) > 50
    wrong = []
    for file, line, cid, written in found:
        if cid not in RECORD:
            wrong.append(f"{file}:{line}: {cid} is not a recorded claim")
        elif isinstance(RECORD[cid]["value"], bool) or not shown_as(float(RECORD[cid]["value"]), written):
            wrong.append(f"{file}:{line}: {cid} is written {written}, recorded {RECORD[cid]['value']!r}")
    assert not wrong, "\n".join(wrong)


def test_every_stated_slow_claim_has_a_ci_counterpart():
    """A number whose measurement is too long for CI, quoted in a document or in the paper's
    table, names a claim that CI does measure, of the same quantity from a shorter or smaller run:
    every figure the documents state has a CI-run counterpart."""
    tabled = {c.id + p for c in paper_record.paper_claims.CLAIMS for p in paper_record.PARTS[c.kind]}
    for cid in {c for _, _, c, _ in quotes()} | tabled:
        e = RECORD[cid]
        if e["tier"] == "slow":
            assert e.get("ci") in RECORD and RECORD[e["ci"]]["tier"] == "ci", cid


def test_paper_comparison_table_is_the_record():
    """docs/paper-comparison.md's table is rendered from the record (`python -m
    drilljax.studies.tier.catalogue table`), row by row."""
    from drilljax.studies.paper.reproduce import markdown_table

    text = (ROOT / "docs" / "paper-comparison.md").read_text()
    table = markdown_table(paper_record.comparison_rows(RECORD))
    assert table in text


def test_every_claim_is_stated_by_a_document():
    """No number is recorded that no document states: each claim is quoted, in the paper's table,
    or the CI counterpart of one that is; and every quote names a defined claim."""
    quoted = {cid for _, _, cid, _ in quotes()}
    tabled = {c.id + p for c in paper_record.paper_claims.CLAIMS for p in paper_record.PARTS[c.kind]}
    counterparts = {tier.CLAIMS[c].ci for c in quoted | tabled if c in tier.CLAIMS and tier.CLAIMS[c].ci}
    assert set(tier.CLAIMS) == quoted | tabled | counterparts


# --- the machinery -----------------------------------------------------------------------------


def test_shown_as_rounds_to_the_digits_written():
    assert shown_as(14.296, "14.3") and shown_as(14.296, "14.30") and not shown_as(14.296, "14.2")
    assert shown_as(2.07, "+2.1") and shown_as(-0.0634, "-0.063") and not shown_as(-0.0634, "-0.064")
    assert shown_as(5170.0, "5.2e3") and shown_as(118.86, "119") and not shown_as(118.86, "118")
    assert [m[2] for m in MARKER.finditer("a <!--c x.y-->14.3 mm and <!--c z-->-0.46 + j")] == ["14.3", "-0.46"]


def _toy(kind):
    """A measurement whose reading under each variant is known: 1.0 at the base, and the variant's
    tolerance factor minus 1 added, so that its RMS change is known in closed form."""
    def fn(v: Variant):
        return {"x": 1.0 + (v.tol - 1.0) + 10 * v.nudge, "flag": True, "mean": 2.0, "se": 0.1}
    return Measurement("toy", fn, kind, "ci", "toy", "toy")


def test_the_tolerance_factors_are_the_t_quantiles_of_their_variant_counts():
    """K is the two-sided Student t quantile at CHANCE for the number of re-measurements the
    uncertainty comes from: the transient variants, and six for the others."""
    from scipy import stats

    assert K_TRANSIENT == pytest.approx(stats.t.ppf(1 - CHANCE / 2, len(TRANSIENT_VARIANTS)), abs=0.005)
    assert K_SIGMA == pytest.approx(stats.t.ppf(1 - CHANCE / 2, 6), abs=0.02)


def test_uncertainty_is_the_rms_change_under_the_variants():
    from drilljax.studies.tier.record import run_measurement

    m = _toy("transient")
    runs = {"toy": run_measurement(m)}
    c = Claim("toy.x", "x", "m", ("toy",), lambda r: r["toy"]["x"])
    e = assess(c, {"toy": m}, runs)
    diffs = np.array([(v.tol - 1.0) + 10 * v.nudge for v in TRANSIENT_VARIANTS])
    assert e["value"] == 1.0 and e["uncertainty"] == pytest.approx(np.sqrt(np.mean(diffs**2)), rel=1e-12)
    assert e["tolerance"] == pytest.approx(K_TRANSIENT * e["uncertainty"])
    assert compare(e, 1.0 + 0.9 * e["tolerance"]) is None
    assert "off by" in compare(e, 1.0 + 1.1 * e["tolerance"])
    flag = assess(Claim("toy.f", "f", "", ("toy",), lambda r: r["toy"]["flag"]), {"toy": m}, runs)
    assert flag["value"] is True
    assert f"every one of {len(TRANSIENT_VARIANTS)} variants agrees" in flag["uncertainty_from"]
    assert compare(flag, False) and compare(flag, True) is None
    mean = assess(Claim("toy.m", "m", "m", ("toy",), lambda r: Estimate(r["toy"]["mean"], r["toy"]["se"])),
                  {"toy": m}, runs)
    assert mean["uncertainty"] == pytest.approx(math.sqrt(2) * 0.1)


def test_variants_change_the_case_they_say():
    from drilljax import load_case_dict

    d = load_case_dict("da")
    v = Variant("all", tol=0.1, pipe_mesh=2, modes=1.5).apply(d)
    assert v["simulation"]["rtol"] == pytest.approx(0.1 * d["simulation"]["rtol"])
    assert v["simulation"]["atol"] == pytest.approx(0.1 * d["simulation"]["atol"])
    assert v["sections"]["drill_pipe"]["elements"] == 2 * d["sections"]["drill_pipe"]["elements"]
    assert v["sections"]["drill_collar"]["elements"] == d["sections"]["drill_collar"]["elements"]
    assert v["simulation"]["lateral_modes"] == 48 and v["simulation"]["torsional_modes"] == 12
    assert BASE.apply(d) == d and d["simulation"]["lateral_modes"] == 32  # the input is not modified

