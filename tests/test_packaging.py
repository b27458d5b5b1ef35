"""Packaging: the Python floor that pyproject.toml declares is the one the code needs."""

import re
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _declared() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def _floor(spec: str) -> tuple[int, int]:
    m = re.fullmatch(r">=\s*(\d+)\.(\d+)", spec.strip())
    assert m, f"requires-python should read '>=X.Y', got {spec!r}"
    return int(m[1]), int(m[2])


def test_declared_python_floor_is_what_the_code_needs():
    """vermin reads every module's imports and syntax and reports the oldest Python that runs
    them all (e.g. `tomllib` needs 3.11): that is the floor pyproject declares, and ruff lints for it."""
    meta = _declared()
    floor = _floor(meta["project"]["requires-python"])
    assert meta["tool"]["ruff"]["target-version"] == f"py{floor[0]}{floor[1]}"
    paths = [str(ROOT / p) for p in ("drilljax", "optimize", "benchmarks", "tests")]
    p = subprocess.run([sys.executable, "-c", "import sys, vermin; sys.exit(vermin.main())", "--no-tips",
                        "--eval-annotations", "--backport", "typing_extensions", *paths],
                       capture_output=True, text=True, check=True)
    m = re.search(r"Minimum required versions:\s*(\d+)\.(\d+)", p.stdout)
    assert m, p.stdout
    assert (int(m[1]), int(m[2])) == floor, p.stdout
    assert sys.version_info[:2] >= floor
