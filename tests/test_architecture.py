"""The package's structure (docs/architecture.md): sub-packages in layers with imports pointing
only down, no import cycle, no private name imported across modules, and a public API whose every
name exists, is documented and hides no module."""

import ast
import importlib
import pathlib

import pytest

import drilljax

ROOT = pathlib.Path(drilljax.__file__).resolve().parent
# Layer of each top-level part of the package: a module may import from lower layers and from its
# own sub-package; `physics` and `model` share a layer and import neither the other.
LAYERS = {"_version": 0, "_env": 0, "_config": 0.5, "errors": 0, "io": 1, "physics": 2, "model": 2, "simulation": 3,
          "analysis": 4, "design": 5, "plots": 6, "studies": 7, "cli": 8}


def _modules() -> dict[str, pathlib.Path]:
    out = {}
    for p in ROOT.rglob("*.py"):
        parts = ("drilljax", *p.relative_to(ROOT).with_suffix("").parts)
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = p
    return out


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _imports(name: str) -> list[tuple[str, str, int]]:
    """``(imported module, imported name or "", line)`` of every import in module `name`, at any
    depth (functions included), relative imports resolved; only drilljax's own modules."""
    tree = ast.parse(MODULES[name].read_text())
    package = name if _is_package(name) else name.rsplit(".", 1)[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, "", node.lineno) for a in node.names if a.name.split(".")[0] == "drilljax"]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")
                base = ".".join(up[: len(up) - node.level + 1] + ([base] if base else []))
            if base.split(".")[0] != "drilljax":
                continue
            for a in node.names:
                full = f"{base}.{a.name}"
                out.append((full, "", node.lineno) if full in MODULES else (base, a.name, node.lineno))
    return out


def _part(name: str) -> str:
    return name.split(".")[1] if name.count(".") else ""


def _edges() -> dict[str, set[str]]:
    edges = {}
    for m in MODULES:
        edges[m] = set()
        for target, _, _ in _imports(m):
            while target not in MODULES:
                target = target.rsplit(".", 1)[0]
            if target != m:
                edges[m].add(target)
    return edges


def test_import_graph_has_no_cycle():
    """Among the modules (a package's `__init__` re-exporting its children is not an edge back),
    at any depth: a function-level import counts, so no lazy import hides a cycle."""
    edges = {m: {t for t in ts if not _is_package(t)} for m, ts in _edges().items() if not _is_package(m)}
    state, cycles = {}, []

    def visit(u, stack):
        state[u] = 1
        for v in sorted(edges.get(u, ())):
            if state.get(v) == 1:
                cycles.append(stack[stack.index(v):] + [v])
            elif v not in state:
                visit(v, stack + [v])
        state[u] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m, [m])
    assert not cycles, " ; ".join(" -> ".join(c) for c in cycles[:5])


def test_imports_point_down_the_layers():
    wrong = []
    for m in MODULES:
        if m == "drilljax":
            continue  # the public API: it names everything
        part = _part(m)
        assert part in LAYERS, f"{m}: not in a layer of docs/architecture.md"
        for target, name, line in _imports(m):
            t = target
            while t not in MODULES:
                t = t.rsplit(".", 1)[0]
            if t == "drilljax":  # the public API: for the layers built on it
                if LAYERS[part] < LAYERS["studies"]:
                    wrong.append(f"{m}:{line} imports drilljax's public API ({name}); lower layers import its modules")
                continue
            tp = _part(t)
            if tp != part and LAYERS[tp] >= LAYERS[part]:
                wrong.append(f"{m}:{line} imports {t} (layer {tp}, not below {part})")
    assert not wrong, "\n".join(wrong)


def test_no_private_name_is_imported_across_modules():
    """A name with a leading underscore is its module's own (private modules such as `_config`
    are imported whole, as modules)."""
    wrong = [f"{m}:{line} imports {name} from {t}" for m in MODULES for t, name, line in _imports(m)
             if name.startswith("_") and name != "__version__"]
    assert not wrong, "\n".join(wrong)


def test_the_paper_study_uses_only_the_public_api():
    """`drilljax.studies.paper` is a study built on drilljax as a user would build one: it imports
    the names of `drilljax.__all__` and its own modules, nothing else of drilljax."""
    wrong = []
    for m in (m for m in MODULES if m.startswith("drilljax.studies.paper")):
        for target, name, line in _imports(m):
            if target.startswith("drilljax.studies.paper"):
                continue
            if target == "drilljax" and (name in drilljax.__all__ or name == ""):
                continue
            wrong.append(f"{m}:{line} imports {target} {name}".rstrip())
    assert not wrong, "\n".join(wrong)


def test_the_case_file_layer_needs_no_jax():
    """`drilljax.io` is plain Python (the command line checks a case before it loads JAX)."""
    heavy = ("jax", "jaxlib", "equinox", "diffrax", "optax", "lineax", "optimistix", "xarray", "matplotlib")
    for m in (m for m in MODULES if m.startswith("drilljax.io")):
        tree = ast.parse(MODULES[m].read_text())
        for node in ast.walk(tree):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else []
            assert not any(n.split(".")[0] in heavy for n in names), (m, names)
        assert all(_part(t) in ("io", "_version", "errors") for t, _, _ in _imports(m)), m


@pytest.mark.parametrize("name", sorted(set(drilljax.__all__) - {"__version__"}))
def test_every_public_name_exists_is_documented_and_hides_no_module(name):
    obj = getattr(drilljax, name)
    assert (obj.__doc__ or "").strip(), f"drilljax.{name} has no docstring"
    assert f"drilljax.{name}" not in MODULES, f"drilljax.{name} names a function and a module"
    assert name in dir(drilljax)


def test_public_names_resolve_to_their_defining_module_lazily():
    """``import drilljax`` loads neither JAX nor xarray; each name is loaded when first used
    (checked in a fresh interpreter, since this test session has loaded everything already)."""
    import subprocess
    import sys

    code = ("import sys, drilljax; assert 'jax' not in sys.modules and 'xarray' not in sys.modules, 'eager'; "
            "drilljax.load_case_dict('da'); assert 'jax' not in sys.modules, 'load_case_dict loaded jax'; "
            "drilljax.load_case('da'); assert 'jax' in sys.modules and 'xarray' not in sys.modules, 'lazy'; "
            "print(drilljax.sweep.__module__)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "drilljax.design.sweep"
    with pytest.raises(AttributeError, match="no attribute 'simulation_x'"):
        drilljax.simulation_x  # noqa: B018
    assert importlib.import_module("drilljax.simulation.simulate").simulate is drilljax.simulate
