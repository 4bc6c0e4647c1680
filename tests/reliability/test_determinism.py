"""Same seed, same answer, bit for bit: DMP fit and rollout, PI^2, MPC demonstrations and ``reproduce``.

Results are compared field by field, arrays by their bytes; only wall-clock measurements (``seconds``,
``solve_times``) may differ between two runs. And no module of ``src/`` touches numpy's global random state.
"""

from __future__ import annotations

import ast
import dataclasses
import json
import math
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import aeroprim.control.mpc as mpc
import aeroprim.learning as lrn
import aeroprim.primitives as prim

SRC = Path(__file__).resolve().parents[2] / "src" / "aeroprim"
#: Wall-clock measurements, the only fields allowed to differ between two identical runs.
TIMING_FIELDS = frozenset({"seconds", "solve_times", "solve_time", "solve_ms_median", "solve_ms_max"})


def differences(a: Any, b: Any, path: str = "result") -> list[str]:
    """Paths at which ``a`` and ``b`` are not bit-identical (NaN equals NaN; timing fields skipped)."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            return [f"{path}: {type(a).__name__} != {type(b).__name__}"]
        return [d for f in dataclasses.fields(a) if f.name not in TIMING_FIELDS
                for d in differences(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")]
    if isinstance(a, dict):
        if not isinstance(b, dict) or set(a) != set(b):
            return [f"{path}: keys differ"]
        return [d for k in a if k not in TIMING_FIELDS for d in differences(a[k], b[k], f"{path}[{k!r}]")]
    if isinstance(a, (list, tuple)):
        if not isinstance(b, (list, tuple)) or len(a) != len(b):
            return [f"{path}: lengths differ"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True)) for d in differences(x, y, f"{path}[{i}]")]
    if isinstance(a, np.ndarray):
        same = isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
        return [] if same else [f"{path}: arrays differ"]
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return []
    return [] if (type(a) is type(b) and a == b) else [f"{path}: {a!r} != {b!r}"]


def test_differences_sees_one_ulp() -> None:
    x = np.linspace(0.0, 1.0, 5)
    y = x.copy()
    y[2] = np.nextafter(y[2], 2.0)
    assert differences({"x": x}, {"x": y}) == ["result['x']: arrays differ"]
    assert differences({"x": x, "seconds": 1.0}, {"x": x.copy(), "seconds": 2.0}) == []


# ---------------------------------------------------------------------------------------------------- DMPs
def _demo() -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 2.0, 201)
    return t, np.stack([np.sin(2 * t), t**2 - t, np.exp(-t)], axis=1)


@pytest.mark.parametrize("formulation", ["ijspeert2013", "perk2022"])
def test_fit_and_rollout_are_bit_equal(formulation: str) -> None:
    t, y = _demo()
    params = prim.DMPParams(n_basis=20, formulation=formulation)  # type: ignore[arg-type]
    a, b = prim.fit_dmp(t, y, params=params), prim.fit_dmp(t.copy(), y.copy(), params=params)
    assert differences(a, b) == []
    goals = np.array([[1.0, 2.0, 0.5], [0.0, -1.0, 1.0]])
    ra = prim.rollout_batch(a.dmp, goals=goals, dt=0.005, forcing=True)
    rb = prim.rollout_batch(b.dmp, goals=goals.copy(), dt=0.005, forcing=True)
    assert differences(ra, rb) == []
    assert differences(prim.combine_parallel([a.dmp, b.dmp], [0.25, 0.75]),
                       prim.combine_parallel([a.dmp, b.dmp], [0.25, 0.75])) == []


# ---------------------------------------------------------------------------------------------------- PI^2
@pytest.fixture(scope="module")
def pi2_setup() -> tuple[prim.DMP, lrn.Eq47Cost, lrn.PI2Settings]:
    t, y = _demo()
    dmp = prim.fit_dmp(t, y[:, :2], params=prim.DMPParams(n_basis=10)).dmp
    return dmp, lrn.Eq47Cost(), lrn.PI2Settings(n_updates=8, n_rollouts=6, n_reuse=2, dt=0.02)


def test_pi2_same_seed_same_result(pi2_setup: tuple[prim.DMP, lrn.Eq47Cost, lrn.PI2Settings]) -> None:
    dmp, cost, settings = pi2_setup
    first = lrn.learn(dmp, cost, settings, rng=7)
    again = lrn.learn(dmp, cost, settings, rng=7)
    from_generator = lrn.learn(dmp, cost, settings, rng=np.random.default_rng(7))
    assert differences(first.weights, again.weights) == []
    assert differences(first.curve, again.curve) == []
    assert differences(first.rollout_costs, again.rollout_costs) == []
    assert differences(first.dmp.weights, from_generator.dmp.weights) == []
    # the seed matters: another one explores differently
    other = lrn.learn(dmp, cost, settings, rng=8)
    assert differences(first.weights, other.weights) != []


def test_pi2_result_does_not_depend_on_an_executor(pi2_setup: tuple[prim.DMP, lrn.Eq47Cost, lrn.PI2Settings]) -> None:
    dmp, cost, settings = pi2_setup
    serial = lrn.learn(dmp, cost, settings, rng=3)
    with ThreadPoolExecutor(max_workers=2) as pool:
        threaded = lrn.learn(dmp, cost, settings, rng=3, executor=pool, chunks=3)
    assert differences(serial.weights, threaded.weights) == []
    assert differences(serial.curve, threaded.curve) == []


def test_pi2_does_not_touch_the_global_random_state(pi2_setup: tuple[prim.DMP, lrn.Eq47Cost, lrn.PI2Settings]) -> None:
    dmp, cost, settings = pi2_setup
    np.random.seed(12345)  # noqa: NPY002 - the legacy global state is what this test watches
    before: Any = np.random.get_state()  # noqa: NPY002
    lrn.learn(dmp, cost, settings, rng=1)
    after: Any = np.random.get_state()  # noqa: NPY002
    assert np.array_equal(after[1], before[1]) and after[2] == before[2]


# ---------------------------------------------------------------------------------------------------- MPC
def test_mpc_demonstrations_are_bit_equal() -> None:
    a = mpc.stabilize()
    b = mpc.stabilize()
    assert a.steps > 10 and a.reached
    assert differences(a, b) == []
    da, db = mpc.demonstration_arrays(a), mpc.demonstration_arrays(b)
    meta_a, meta_b = (json.loads(str(d.pop("metadata_json"))) for d in (da, db))
    assert differences(da, db) == []
    assert differences(meta_a, meta_b) == []  # solve_ms_* (wall clock) skipped


def test_mpc_tracking_is_bit_equal() -> None:
    t = np.linspace(0.0, 4.0, 41)
    states = np.stack([0.2 * t, 0.1 * t, np.full_like(t, math.atan2(0.1, 0.2))], axis=1)
    settings = mpc.TrackingSettings(horizon=5)
    a = mpc.track_reference(t, states, settings=settings)
    b = mpc.track_reference(t, states.copy(), settings=settings)
    assert differences(a, b) == []


# ---------------------------------------------------------------------------------------------------- reproduce
@pytest.mark.slow
def test_reproduce_is_bit_equal() -> None:
    from aeroprim.experiments.reproduce._pipeline import reproduce

    a = reproduce(reduced=True, seed=0)
    b = reproduce(reduced=True, seed=0)
    assert len(a.figures) >= 5
    assert differences(a, b) == []


# ---------------------------------------------------------------------------------------------------- source scan
_ALLOWED_NUMPY_RANDOM = {"default_rng", "Generator", "SeedSequence", "BitGenerator", "PCG64", "PCG64DXSM", "Philox",
                         "SFC64", "MT19937"}


def global_random_uses(tree: ast.Module) -> list[str]:
    """Uses of numpy's legacy global random state (``np.random.seed``, ``.rand``, ``.normal`` ...) or of the
    standard ``random`` module in ``tree``."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Attribute):
            inner = node.value
            if (inner.attr == "random" and isinstance(inner.value, ast.Name) and inner.value.id in ("np", "numpy")
                    and node.attr not in _ALLOWED_NUMPY_RANDOM):
                found.append(f"np.random.{node.attr}")
        elif isinstance(node, ast.ImportFrom) and node.module == "numpy.random":
            found += [f"from numpy.random import {a.name}" for a in node.names if a.name not in _ALLOWED_NUMPY_RANDOM]
        elif isinstance(node, ast.Import):
            found += [f"import {a.name}" for a in node.names if a.name == "random"]
        elif isinstance(node, ast.ImportFrom) and node.module == "random":
            found.append("from random import ...")
    return found


def test_the_random_scan_sees_legacy_calls() -> None:
    code = ("import numpy as np\nimport random\nnp.random.seed(0)\nx = np.random.rand(3)\n"
            "y = np.random.normal(size=3)\nfrom numpy.random import randn\nrng = np.random.default_rng(0)\n")
    assert len(global_random_uses(ast.parse(code))) == 5


#: Files that touch numpy's global state only to put it back: RotorPy's ``World.random_forest`` seeds the global
#: generator, so ``planning.rotorpy_forest`` saves it before the call and restores it after (it draws nothing).
_RESTORES_GLOBAL_STATE = {"planning/_world_io.py": ["np.random.get_state", "np.random.set_state"]}


def test_no_global_random_state_in_src() -> None:
    report = {}
    for path in sorted(SRC.rglob("*.py")):
        uses = global_random_uses(ast.parse(path.read_text(encoding="utf-8")))
        name = str(path.relative_to(SRC))
        uses = [u for u in uses if u not in _RESTORES_GLOBAL_STATE.get(name, [])]
        if uses:
            report[name] = uses
    assert report == {}


def test_rotorpy_forest_leaves_the_global_generator_as_it_was() -> None:
    from aeroprim.planning import rotorpy_forest

    np.random.seed(12345)  # noqa: NPY002 -- the state the call must leave as it found
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    rotorpy_forest(seed=3, n_trees=10)
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002
