"""Docstring coverage of the public API (as python-control does): every exported function and class is
documented, and every exported function with more than one parameter has a numpydoc ``Parameters`` section."""

from __future__ import annotations

import importlib
import inspect

import pytest

PACKAGES = [
    "aeroprim",
    "aeroprim.primitives",
    "aeroprim.learning",
    "aeroprim.analysis",
    "aeroprim.systems",
    "aeroprim.control",
    "aeroprim.control.mpc",
    "aeroprim.library",
    "aeroprim.io",
    "aeroprim.experiments",
    "aeroprim.plotting",
    "aeroprim.planning",
    "aeroprim.sim",
]


def public_callables() -> list[tuple[str, object]]:
    out = []
    for pkg in PACKAGES:
        module = importlib.import_module(pkg)
        for name in module.__all__:
            obj = getattr(module, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                out.append((f"{pkg}.{name}", obj))
    return out


PUBLIC = public_callables()


def test_every_package_exports_something() -> None:
    assert len(PUBLIC) > 150


@pytest.mark.parametrize(("name", "obj"), PUBLIC, ids=[n for n, _ in PUBLIC])
def test_public_names_are_documented(name: str, obj: object) -> None:
    doc = inspect.getdoc(obj)
    assert doc and len(doc.splitlines()[0]) > 10, f"{name} has no docstring"
    if inspect.isfunction(obj):
        params = [p for p in inspect.signature(obj).parameters.values() if p.name not in ("self", "cls")]
        if len(params) > 1:
            assert "Parameters\n----------" in doc, f"{name} takes {len(params)} parameters but documents none"
