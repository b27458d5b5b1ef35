"""Re-measuring the claims record in the test run (the claims tier): one test per measurement, in
one test file per topic (`drilljax.studies.tier.catalogue`; pyproject's ``--dist loadfile`` keeps a file on
one worker, so the topics share the workers)."""

from __future__ import annotations

from drilljax.studies.tier import catalogue as tier
from drilljax.studies.tier.record import BASE, compare, load_record, where_quoted


def names(topic: str, which: str) -> list[str]:
    """The measurements of `topic` in tier `which` ("ci" or "slow"), in the registry's order."""
    return [n for n, m in tier.MEASUREMENTS.items() if m.topic == topic and m.tier == which]


def check_measurement(name: str, results: dict) -> None:
    """Measure `name` (and, where a claim reads others too, those) and compare every claim whose
    last measurement in the registry's order is `name` with the record; fail naming each claim
    that moved, its text, where the documents quote it, and by how much."""
    order = list(tier.MEASUREMENTS)
    record = load_record()
    due = [c for c in tier.CLAIMS.values() if max(c.needs, key=order.index) == name]
    assert due, f"{name}: no claim reads it (a measurement that the record does not use)"
    failures = []
    for c in due:
        for n in c.needs:
            if n not in results:
                results[n] = tier.MEASUREMENTS[n].fn(BASE)
        if c.id not in record:
            failures.append(f"{c.id}: not in the record (python -m drilljax.studies.tier measure {name})")
            continue
        why = compare(record[c.id], c.read({n: results[n] for n in c.needs}))
        if why:
            failures.append(f"{c.id} ({c.text}; quoted in {', '.join(where_quoted(c.id)) or 'no document'}): {why}")
    assert not failures, f"{len(failures)} claim(s) of {name} moved:\n" + "\n".join(failures)
