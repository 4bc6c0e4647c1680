"""Every script in examples/ runs and does what it says (each returns the numbers it prints)."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_example_is_tested() -> None:
    tested = {"imitate_and_retarget", "mpc_to_library", "pi2_via_point", "certify_combination", "px4_hop"}
    assert {p.stem for p in EXAMPLES.glob("*.py")} == tested


def test_imitate_and_retarget(capsys: pytest.CaptureFixture[str]) -> None:
    out = load("imitate_and_retarget").main()
    # The demonstration's y starts at 0.47 m/s; the primitive starts from rest (as it is always used), which costs
    # 0.27 mm RMSE in y (10.7 mm with the classic forcing-term fit).
    assert out["rmse"] < 5e-4 and out["miss"] < 1e-3 and out["exact_vs_ref"] < 1e-6
    assert "1,000 goals at once" in capsys.readouterr().out


def test_mpc_to_library(tmp_path: Path) -> None:
    out = load("mpc_to_library").main(tmp_path / "lib.sqlite")
    assert out["goal_error"] < 1e-9  # (1.25, 1.25, 0) exactly, by alpha = (0.5, 0.5)
    assert out["rmse"] < 0.05  # MPC follows the synthesized maneuver within a few cm
    assert (tmp_path / "lib.sqlite").is_file()


def test_pi2_via_point() -> None:
    out = load("pi2_via_point").main(n_updates=60)
    assert out["before"] > 0.25 and out["after"] < 0.03


def test_certify_combination() -> None:
    out = load("certify_combination").main()
    assert out["identity_mu2"] > 0  # the identity metric fails
    assert 12.0 < out["rate"] <= 12.5 and out["direct"] == pytest.approx(out["rate"], rel=1e-6)


def test_px4_hop(px4_dir: Path) -> None:
    out = load("px4_hop").main(px4_dir / "sample_px4_events.ulg")
    assert out["rmse"] < 0.03 and 2.0 < out["height"] < 2.3
