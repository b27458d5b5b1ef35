"""`drilljax.simulation.audit.dissipation_audit`: the split of the dissipated energy by mechanism."""

import equinox as eqx
import jax
import jax.numpy as jnp
import pytest

from drilljax.io.casefile import load_case_dict
from drilljax.model.build import build
from drilljax.simulation.audit import MECHANISMS, dissipation_audit
from drilljax.simulation.dynamics import build_vector_field
from drilljax.simulation.starts import case_start, initial_state, start_key

SHORT = ["simulation.duration=0.3", "simulation.window=0.1"]
NO_MUD = ["sections.drill_pipe.lateral_damping=0.0", "sections.drill_pipe.torsional_damping=0.0",
          "sections.drill_collar.lateral_damping=0.0", "sections.drill_collar.torsional_damping=0.0"]
CLOSED = ["unbalance.eccentricity=0.0", "impactors.friction=0.0"]  # no load does work unaccounted for


AUDIT = jax.jit(lambda c, y: dissipation_audit(c, y0=y))


def _audit(overrides, key=None):
    case = build(load_case_dict("rob", SHORT + overrides))
    return AUDIT(case, case_start(case, key))


def _drag_work(case, y0, y1):
    """Work (J) of the mud drag of the rigid rotation, a constant modal load ``spin f0_per_spin``
    on the torsional coordinates, from `y0` to `y1`: `VectorField.energy` counts it neither as
    dissipation nor as stored energy (rob has no bit torque, and here no unbalance or Kxy)."""
    vf = build_vector_field(case)
    nl = vf.n_lat
    return float((vf.spin * vf.model.f0_per_spin) @ (y1.q[2 * nl:] - y0.q[2 * nl:]))


def test_mechanisms_account_for_the_energy_lost():
    """From a random impactor start the impactors strike, so mud and contacts both dissipate
    (about half each here). Without unbalance and contact friction no other load does work
    on what `VectorField.energy` counts but the constant drag of the rigid rotation, so the
    mechanical energy computed from the final state falls by the two mechanisms' integrated
    powers, less that drag's work: measured to 3.5e-5 of the 0.14 J lost."""
    case = build(load_case_dict("rob", SHORT + CLOSED))
    y0 = case_start(case, start_key(0, 0))
    a = AUDIT(case, y0)  # rob has no torsional damper
    assert int(a["result"]) == 0
    assert float(a["mud"]) > 0 and float(a["contact"]) > 0 and float(a["damper"]) == 0.0
    share = float(a["mud"]) / (float(a["mud"]) + float(a["contact"]))
    assert 0.4 < share < 0.6, share  # each mechanism carries a good part of the balance (mud: 0.54)
    lost = sum(float(a[m]) for m in MECHANISMS) * 0.3
    drag = _drag_work(case, y0, a["final"])
    assert -(float(a["energy_change"]) - drag) == pytest.approx(lost, rel=1e-4)  # measured 3.5e-5
    # the state's own record of the dissipated energy closes the same balance
    assert -(float(a["energy_change"]) - drag) == pytest.approx(float(a["total"]) * 0.3, rel=1e-4)


def test_mud_alone_accounts_for_the_energy_lost():
    """Without impactors and unbalance, a straight string set moving laterally (in both planes)
    and in torsion loses its energy to the mud only: the energy computed from the state changes
    by minus the integrated mud power plus the rigid-rotation drag's work (here 88 % of the
    change: the torsion swings about its wound-up equilibrium). Measured: 1.0e-9 of the 0.021 J
    lost (lateral motion alone: 7e-6 of 1.3 mJ)."""
    case = build(load_case_dict("rob", SHORT + ["unbalance.eccentricity=0.0", "impactors.enabled=false",
                                                "simulation.start='straight'"]))
    vf = build_vector_field(case)
    y, nl = initial_state(vf, "straight"), vf.n_lat
    y0 = eqx.tree_at(lambda s: s.qd, y, y.qd.at[0].set(0.05).at[nl + 1].set(0.03).at[2 * nl].set(0.2))
    a = AUDIT(case, y0)
    assert int(a["result"]) == 0
    assert float(a["contact"]) == 0.0 and float(a["damper"]) == 0.0
    lost = float(a["mud"]) * 0.3  # 0.0212 J of the 0.0217 J given (0.5 |qd|^2)
    drag = _drag_work(case, y0, a["final"])
    assert -(float(a["energy_change"]) - drag) == pytest.approx(lost, rel=3e-9)  # measured 1.0e-9


def test_without_mud_the_contacts_dissipate_everything():
    """With the mud damping off (and rob has no torsional damper), an impactor thrown at its
    wall in a still, straight string without unbalance loses energy only in its contacts.
    Without friction nothing else does work, so the mechanical energy falls by what they
    dissipate; with it, the energy also changes by the spin times the friction couple, which
    `VectorField.energy` leaves out (see its docstring)."""
    case = build(load_case_dict("rob", SHORT + NO_MUD + ["unbalance.eccentricity=0.0", "impactors.friction=0.0",
                                                         "simulation.start='straight'"]))
    y = initial_state(build_vector_field(case), "straight")
    y0 = eqx.tree_at(lambda s: s.imp_vel, y, y.imp_vel.at[0].add(jnp.array([0.24, 0.32])))  # 0.4 m/s
    a = AUDIT(case, y0)
    assert int(a["result"]) == 0
    assert float(a["mud"]) == 0.0 and float(a["damper"]) == 0.0
    assert float(a["contact"]) > 0
    lost = float(a["contact"]) * 0.3
    assert -float(a["energy_change"]) == pytest.approx(lost, rel=2e-4)  # measured: -8.0e-5 of 0.907 J


def test_no_contact_dissipation_without_impactors():
    a = _audit(["impactors.enabled=false"])
    assert int(a["result"]) == 0
    assert float(a["contact"]) == 0.0 and float(a["mud"]) > 0
