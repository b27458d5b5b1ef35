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


def test_readme_python_names_exist():
    """Every ``drilljax.NAME`` the README's Python examples call is in the public API."""
    import re

    import drilljax

    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    names = {m for b in blocks for m in re.findall(r"\bdrilljax\.([A-Za-z_]\w*)", b)}
    assert {"simulate", "summary", "check", "steady_metrics", "design_gradient", "objective"} <= names
    missing = sorted(n for n in names if not hasattr(drilljax, n))
    assert not missing, missing
    assert callable(drilljax.simulate) and callable(drilljax.design_gradient)  # the functions, not their modules


def test_readme_lists_the_summary_fields():
    """The README's table of `drilljax simulate --json` is `metrics.SUMMARY_FIELDS`, row by row."""
    from drilljax.metrics import SUMMARY_FIELDS

    text = (ROOT / "README.md").read_text()
    for key, (unit, meaning) in SUMMARY_FIELDS.items():
        assert f"| `{key}` | {unit} | {meaning} |" in text, key
    table = text.split("| key | unit | meaning |\n|---|---|---|\n", 1)[1].split("\n\n", 1)[0]
    assert [row.split("`")[1] for row in table.splitlines()] == list(SUMMARY_FIELDS)  # no stale rows
