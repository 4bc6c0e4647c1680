"""The import layers of the package: data flows one way, and no subpackage reaches into another's internals.

:data:`LAYERS` is the one table of the layers (ARCHITECTURE.md draws the same table): a module may import from
its own layer and the layers below, never from a layer above. Across subpackages only public names are
imported: never a private module (``aeroprim.pkg._mod``) nor a private name (``_x``); the package-wide helpers
directly under ``aeroprim`` (``aeroprim._checks``, ``aeroprim._errors``, ...) are the bottom layer every
subpackage shares. Imports inside functions and under ``TYPE_CHECKING`` count like any other.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "aeroprim"

#: Layers from the bottom up; the root ``aeroprim`` stands for the package's own helpers (``aeroprim/_*.py``).
LAYERS: tuple[tuple[str, ...], ...] = (
    ("aeroprim",),
    ("io", "systems", "control"),
    ("primitives",),
    ("learning", "analysis", "sim"),
    ("library", "planning"),
    ("experiments",),
    ("plotting", "cli"),
)

LAYER_OF: dict[str, int] = {pkg: i for i, layer in enumerate(LAYERS) for pkg in layer}


def _package(module: str) -> str:
    """The subpackage a dotted module name belongs to (``aeroprim`` for the root and its ``_*.py`` helpers)."""
    parts = module.split(".")
    if len(parts) >= 2 and parts[1] == "__main__":  # ``python -m aeroprim``: the command line's entry point
        return "cli"
    if len(parts) < 2 or parts[1].startswith("_"):
        return "aeroprim"
    return parts[1]


def _module_name(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _imports(path: Path, source: str | None = None) -> list[tuple[int, str, tuple[str, ...]]]:
    """``(line, module, names)`` of every ``aeroprim`` import of a file (or of ``source`` as that file)."""
    text = path.read_text(encoding="utf-8") if source is None else source
    tree = ast.parse(text, filename=str(path))
    here = _module_name(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name, ()) for a in node.names if a.name.split(".")[0] == "aeroprim"]
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join([*base, module] if module else base)
            if module == "aeroprim":  # from aeroprim import experiments: the names are the modules
                found += [(node.lineno, f"aeroprim.{a.name}", ()) for a in node.names]
            elif module.split(".")[0] == "aeroprim":
                found.append((node.lineno, module, tuple(a.name for a in node.names)))
    return found


def layer_violations(path: Path, source: str | None = None) -> list[str]:
    """Imports of ``path`` (or of ``source`` as that file) from a layer above its own."""
    own = _package(_module_name(path))
    bad = []
    for line, module, _ in _imports(path, source):
        target = _package(module)
        if target in LAYER_OF and own in LAYER_OF and LAYER_OF[target] > LAYER_OF[own]:
            bad.append(f"{path.relative_to(SRC.parent)}:{line} ({own}, layer {LAYER_OF[own]}) imports "
                       f"{module} ({target}, layer {LAYER_OF[target]})")
    return bad


def private_violations(path: Path, source: str | None = None) -> list[str]:
    """Imports of ``path`` (or of ``source`` as that file) of another subpackage's private modules or names."""
    own = _package(_module_name(path))
    bad = []
    for line, module, names in _imports(path, source):
        target = _package(module)
        if target in (own, "aeroprim"):
            continue
        private_module = [p for p in module.split(".")[2:] if p.startswith("_")]
        private_names = [n for n in names if n.startswith("_")]
        if private_module or private_names:
            what = module if private_module else f"{module}: {', '.join(private_names)}"
            bad.append(f"{path.relative_to(SRC.parent)}:{line} imports the private {what}")
    return bad


def _sources() -> list[Path]:
    return sorted(SRC.rglob("*.py"))


def test_every_subpackage_has_a_layer() -> None:
    packages = {_package(_module_name(p)) for p in _sources()}
    missing = sorted(packages - set(LAYER_OF))
    assert not missing, f"subpackages without a layer in LAYERS: {missing} (add them where they belong)"


def test_no_module_imports_from_a_layer_above_its_own() -> None:
    bad = [v for path in _sources() for v in layer_violations(path)]
    assert not bad, "imports against the layers:\n" + "\n".join(bad)


def test_no_module_imports_a_private_name_from_another_subpackage() -> None:
    bad = [v for path in _sources() for v in private_violations(path)]
    assert not bad, "imports of another subpackage's internals:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    ("source", "layer", "private"),
    [
        ("from aeroprim.systems import System\n", 0, 0),
        ("from aeroprim.primitives._dmp import DMP\n", 0, 0),  # its own subpackage
        ("from aeroprim._checks import check_array\n", 0, 0),  # the shared helpers
        ("from aeroprim.library import open_library\n", 1, 0),
        ("def f():\n    from aeroprim.cli import app\n", 1, 0),  # inside a function too
        ("from aeroprim.systems._base import System\n", 0, 1),
        ("from aeroprim.systems import _private\n", 0, 1),
        ("from aeroprim.experiments._figure import x\n", 1, 1),
        ("from .. import experiments\n", 1, 0),  # relative imports are resolved
    ],
)
def test_the_checks_catch_what_they_are_meant_to(source: str, layer: int, private: int) -> None:
    """The two checks on a made-up module of ``primitives`` (read from a string; nothing is written)."""
    path = SRC / "primitives" / "_made_up.py"
    assert len(layer_violations(path, source)) == layer
    assert len(private_violations(path, source)) == private
