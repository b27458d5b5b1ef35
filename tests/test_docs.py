from pathlib import Path

from drilljax.io.schema import reference_markdown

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
    assert {"simulate", "summary", "check", "steady_metrics", "load_case", "replace"} <= names
    missing = sorted(n for n in names if not hasattr(drilljax, n))
    assert not missing, missing
    assert callable(drilljax.simulate) and callable(drilljax.steady_metrics)  # the functions, not their modules


def test_outputs_list_the_summary_fields():
    """docs/outputs.md's table of `drilljax simulate --json` is `metrics.SUMMARY_FIELDS`, row by row."""
    from drilljax.simulation.metrics import SUMMARY_FIELDS

    text = (ROOT / "docs" / "outputs.md").read_text()
    for key, (unit, meaning) in SUMMARY_FIELDS.items():
        assert f"| `{key}` | {unit} | {meaning} |" in text, key
    table = text.split("| key | unit | meaning |\n|---|---|---|\n", 1)[1].split("\n\n", 1)[0]
    assert [row.split("`")[1] for row in table.splitlines()] == list(SUMMARY_FIELDS)  # no stale rows


def test_readme_example_string_runs(tmp_path):
    """A newcomer's path: the README's three-section TOML, written to a file, loads, has three
    sections, and `drilljax modes` and a short `drilljax simulate` run on it."""
    import json
    import re
    import subprocess
    import sys

    text = (ROOT / "README.md").read_text()
    toml = re.search(r"```toml\n(.*?)```", text, flags=re.S)[1]
    path = tmp_path / "three-sections.toml"
    path.write_text(toml)
    import drilljax

    case = drilljax.load_case(path)
    assert [s.name for s in case.sections] == ["drill_pipe", "heavy_weight", "drill_collar"]
    commands = [c for c in re.findall(r"^drilljax .*three-sections\.toml.*$", text, flags=re.M)]
    assert [c.split()[1] for c in commands] == ["modes", "simulate"]
    for c in commands:
        argv = c.split()[1:]
        p = subprocess.run([sys.executable, "-m", "drilljax.cli", *argv], cwd=tmp_path, capture_output=True,
                           text=True)
        assert p.returncode == 0, p.stderr
        if "--json" in argv:
            s = json.loads(p.stdout)
            assert s["ok"] and not s["buckled"] and s["amplitude_mm"]["D"] > 0
        else:
            assert "critical speeds" in p.stdout
