from pathlib import Path

from drilljax.schema import reference_markdown

ROOT = Path(__file__).resolve().parents[1]


def test_case_reference_is_up_to_date():
    assert (ROOT / "docs" / "case-reference.md").read_text() == reference_markdown()


def test_every_issue_key_is_documented():
    text = reference_markdown()
    for key in ("length", "outer_diameter", "inner_diameter", "elements", "density", "youngs_modulus",
                "poisson_ratio", "lateral_damping", "torsional_damping", "masses", "clearance", "friction", "alpha",
                "mass", "inertia", "damping", "condition", "rpm", "wob", "model", "static_torque", "sliding_ratio",
                "stribeck_lambda", "kxy", "eccentricity", "gravity"):
        assert f"`{key}`" in text, key
