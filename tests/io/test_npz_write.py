"""The one demonstration writer: the NPZ layout round-trips through load_npz, and a failed write changes nothing."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import aeroprim._atomic as atomic
from aeroprim._errors import ShapeError, ValidationError
from aeroprim.control.mpc import MPCSettings, demonstration_arrays, save_demonstration, stabilize
from aeroprim.io import load_npz, save_npz

T = np.linspace(0.0, 1.0, 11)
Y = np.stack([T, T**2], axis=1)


def test_every_field_round_trips(tmp_path: Path) -> None:
    u = np.ones((10, 1))
    path = save_npz(tmp_path / "d.npz", T, Y, yd=np.gradient(Y, T, axis=0), u=u, state_names=("a", "b"),
                    units=("m", "m/s"), input_names=("thrust",), input_units=("N",), system="toy",
                    metadata={"mpc": {"horizon": np.int64(10), "q": (1.0, 2.0)}})
    demo = load_npz(path)
    np.testing.assert_array_equal(demo.t, T)
    np.testing.assert_array_equal(demo.y, Y)
    assert demo.state_names == ("a", "b") and demo.units == ("m", "m/s") and demo.system == "toy"
    assert demo.metadata["input_names"] == ["thrust"] and demo.metadata["input_units"] == ["N"]
    assert demo.metadata["file_metadata"] == {"mpc": {"horizon": 10, "q": [1.0, 2.0]}}
    with np.load(path, allow_pickle=False) as z:  # no object arrays
        assert all(z[k].dtype.kind in "fU" for k in z.files)


def test_bad_input_is_refused_before_anything_is_written(tmp_path: Path) -> None:
    with pytest.raises(ShapeError, match="t, y: expected shapes"):
        save_npz(tmp_path / "d.npz", T, Y[:-1])
    with pytest.raises(ValidationError, match=r"metadata\['x'\]: expected finite numbers"):
        save_npz(tmp_path / "d.npz", T, Y, metadata={"x": math.nan})
    assert not list(tmp_path.iterdir())


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                                             ) -> None:
    path = save_npz(tmp_path / "d.npz", T, Y)
    before = path.read_bytes()

    def broken(*args: object, **kwargs: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(atomic.np, "savez", broken)
    with pytest.raises(OSError, match="disk full"):
        save_npz(path, T, 2 * Y)
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["d.npz"]


def test_the_mpc_demonstration_is_written_in_the_same_layout(tmp_path: Path) -> None:
    run = stabilize(settings=MPCSettings(max_time=1.0))
    arrays = demonstration_arrays(run)
    path = save_demonstration(tmp_path / "demo", run)
    with np.load(path, allow_pickle=False) as z:
        assert sorted(z.files) == sorted(arrays)
        for key in arrays:
            np.testing.assert_array_equal(z[key], arrays[key])
    assert load_npz(path).metadata["file_metadata"]["kind"] == "point_stabilization"
