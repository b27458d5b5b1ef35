"""Numbers the documents quote from the paper's runs beyond the comparison table: the whirl over
earlier windows, the impactors' contact, the bit's speed range."""

from __future__ import annotations

from drilljax.studies.tier.record import Claim, at


def _c(run, name, path, unit, text, scale=1.0):
    return Claim(f"{run}.{name}", text, unit, (f"paper.{run}",), at(f"paper.{run}", path, scale))


CLAIMS = [
    *(_c("rob-286", f"window-{t}-{p}", f"windows.{t}.amplitude_mm.{p}", "mm",
         f"ROB 286 kg at 10 mm: amplitude at {p} over the 2 s ending at {t} s") for t in ("10", "30", "60") for p in "BC"),
    _c("rob-286", "contact-percent", "contact_fraction", "%", "ROB 286 kg at 10 mm, 98-100 s: share of samples in contact", 100.0),
    _c("rob-143", "window-10-B", "windows.10.amplitude_mm.B", "mm", "ROB 143 kg at 117 rpm: amplitude at B, 8-10 s"),
    _c("rob-143", "contact-fraction", "contact_fraction", "1", "ROB 143 kg at 117 rpm, 98-100 s: contact fraction"),
    _c("rob-143", "impact-rate", "impact_rate", "1/s", "ROB 143 kg, 98-100 s: contact onsets per impactor and second"),
    _c("rob-143", "impact-speed-mm", "impact_speed", "mm/s", "ROB 143 kg, 98-100 s: mean impact speed", 1e3),
    *(_c(run, f"bit-{e}", f"bit_rpm.{e}", "rpm", f"{label}: bit speed {e} over the final 2 s")
      for run, label in (("da-mu035", "DA Coulomb, even, mu_A = 0.35, random start 0"),
                         ("da-even", "DA Coulomb, even, mu_A = 0.002, random start 0"),
                         ("st-none", "DA Stribeck, no dampers"), ("st-mode", "DA Stribeck, mu_A = 0.002, d = 20 mm"),
                         ("long-c-none", "1.2 km Coulomb 30 kN, no dampers"), ("long-c", "1.2 km Coulomb 30 kN, dampers"),
                         ("long-s", "1.2 km Stribeck 3 kN, dampers"))
      for e in ("min", "max")),
    *(_c(run, f"window-{t}-{e}", f"windows.{t}.bit_rpm.{e}", "rpm", f"{label}: bit speed {e} over {int(t) - 2}-{t} s")
      for run, label in (("long-c-none", "1.2 km Coulomb 30 kN, no dampers"), ("long-c", "1.2 km Coulomb 30 kN, dampers"))
      for t in ("6", "22", "42", "74") for e in ("min", "max")),
]
MEASUREMENTS = []
