"""``aeroprim imitate`` reports the error of the primitive it stores, as ``aeroprim rollout`` flies it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroprim.cli import app
from aeroprim.primitives import load_dmp

runner = CliRunner()


@pytest.mark.parametrize("fit", ["trajectory", "forcing"])
def test_the_reported_error_is_what_the_stored_primitive_flies(tmp_path: Path, fit: str) -> None:
    demo = tmp_path / "d.npz"
    res = runner.invoke(app, ["mpc", "stabilize", "--goal", "1.5,1.5,0", "--out", str(demo), "--json"])
    assert res.exit_code == 0, res.output
    prim = tmp_path / "p.npz"
    res = runner.invoke(app, ["imitate", str(demo), "--n-basis", "30", "--fit", fit, "--out", str(prim), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    dmp = load_dmp(prim)
    np.testing.assert_allclose(dmp.goal, [1.5, 1.5, 0.0])  # aimed at the MPC's target, which it reached
    with np.load(demo) as d:
        t, y = d["t"] - d["t"][0], d["y"]
    flown = runner.invoke(app, ["rollout", str(prim), "--dt", str(float(t[1] - t[0])), "--out",
                                str(tmp_path / "r.npz"), "--json"])
    assert flown.exit_code == 0, flown.output
    with np.load(tmp_path / "r.npz") as r:
        err = r["y"][: t.size] - y
    np.testing.assert_allclose(out["rmse"], np.sqrt(np.mean(err**2, axis=0)), rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(out["max_error"], np.abs(err).max(axis=0), rtol=1e-6, atol=1e-12)
    assert out["fit"] == fit and "from its start at rest" in out["error_of"]
    if fit == "trajectory":  # 30 bases imitate the MPC flight from rest to millimetres
        assert out["rmse"][0] < 5e-3
    else:  # the classic fit, started from rest instead of the demonstration's 0.6 m/s, misses by centimetres
        assert out["rmse"][0] > 2e-2
