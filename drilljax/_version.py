"""The package version (the same as pyproject.toml's; tests/test_cli.py checks that they agree)."""

__version__ = "0.1.0"
