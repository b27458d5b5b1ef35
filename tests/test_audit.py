"""`drilljax.audit.dissipation_audit`: the split of the dissipated energy by mechanism."""

import equinox as eqx
import jax
import jax.numpy as jnp
import pytest

from drilljax.audit import MECHANISMS, dissipation_audit
from drilljax.casefile import build, load_case_dict
from drilljax.dynamics import build_vector_field, initial_state
from drilljax.ensemble import case_start, start_key

SHORT = ["simulation.duration=0.3", "simulation.window=0.1"]
NO_MUD = ["sections.drill_pipe.lateral_damping=0.0", "sections.drill_pipe.torsional_damping=0.0",
          "sections.drill_collar.lateral_damping=0.0", "sections.drill_collar.torsional_damping=0.0"]


def _audit(overrides, key=None):
    case = build(load_case_dict("rob", SHORT + overrides))
    return jax.jit(lambda c, y: dissipation_audit(c, y0=y))(case, case_start(case, key))


def test_mechanisms_add_up_to_the_recorded_dissipation():
    """From a random impactor start the impactors strike, so mud and contacts both dissipate;
    their powers add up to the state's own record of dissipated energy."""
    a = _audit([], start_key(0, 0))  # rob has no torsional damper
    assert int(a["result"]) == 0
    assert float(a["mud"]) > 0 and float(a["contact"]) > 0 and float(a["damper"]) == 0.0
    parts = sum(float(a[m]) for m in MECHANISMS)
    assert parts == pytest.approx(float(a["total"]), rel=1e-6)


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
    a = jax.jit(lambda c, y: dissipation_audit(c, y0=y))(case, y0)
    assert int(a["result"]) == 0
    assert float(a["mud"]) == 0.0 and float(a["damper"]) == 0.0
    assert float(a["contact"]) > 0
    assert float(a["contact"]) == pytest.approx(float(a["total"]), rel=1e-6)
    lost = float(a["contact"]) * 0.3
    assert -float(a["energy_change"]) == pytest.approx(lost, rel=5e-4)  # measured: 8e-5 of 0.907 J


def test_no_contact_dissipation_without_impactors():
    a = _audit(["impactors.enabled=false"])
    assert int(a["result"]) == 0
    assert float(a["contact"]) == 0.0 and float(a["mud"]) > 0
