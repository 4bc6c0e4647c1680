"""Goal grids: ranges with counts form the Cartesian product; CSV and NPZ files list points; bad specs are refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aeroprim._errors import DataError, ValidationError
from aeroprim.library import parse_grid

NAMES = ("x", "y", "beta")


def test_the_issue_grid_has_13_x_13_x_8_points_with_the_given_ends() -> None:
    g = parse_grid("x=-1.5:1.5:13,y=-1.5:1.5:13,beta=-3.14:3.14:8", NAMES)
    assert g.shape == (13 * 13 * 8, 3)
    assert g.min(axis=0).tolist() == [-1.5, -1.5, -3.14] and g.max(axis=0).tolist() == [1.5, 1.5, 3.14]
    assert np.allclose(np.unique(g[:, 0]), np.linspace(-1.5, 1.5, 13))
    assert g[0].tolist() == [-1.5, -1.5, -3.14] and g[1].tolist() == [-1.5, -1.5, -3.14 + 6.28 / 7]


@given(st.lists(st.integers(1, 5), min_size=3, max_size=3), st.permutations(NAMES))
def test_any_order_of_items_gives_the_same_product(counts: list[int], order: list[str]) -> None:
    spec = {n: (f"{n}=-1:1:{c}" if c > 1 else f"{n}=0.25") for n, c in zip(NAMES, counts, strict=True)}
    g = parse_grid(",".join(spec[n] for n in order), NAMES)
    assert g.shape == (int(np.prod(counts)), 3)
    assert np.array_equal(g, parse_grid(",".join(spec[n] for n in NAMES), NAMES))
    assert len({tuple(r) for r in g}) == g.shape[0]


def test_csv_and_npz_files_list_points(tmp_path: Path) -> None:
    (tmp_path / "g.csv").write_text("beta,x,y\n0,1,2\n0.5,1.5,-1\n\n")
    assert parse_grid(tmp_path / "g.csv", NAMES).tolist() == [[1.0, 2.0, 0.0], [1.5, -1.0, 0.5]]
    np.savez(tmp_path / "g.npz", goals=np.array([[1.0, 2.0, 0.0], [1.0, 2.0, 0.0], [0.0, 1.0, 0.0]]))
    assert parse_grid(str(tmp_path / "g.npz"), NAMES).tolist() == [[1.0, 2.0, 0.0], [0.0, 1.0, 0.0]]


@pytest.mark.parametrize(("spec", "match"), [
    ("x=-1:1:3,y=0", "missing state"),
    ("x=-1:1:3,y=0,beta=0,z=1", "unknown state 'z'"),
    ("x=1:-1:3,y=0,beta=0", "low < high"),
    ("x=-1:1:0,y=0,beta=0", "count >= 1"),
    ("x=-1:1:2.5,y=0,beta=0", "integer count"),
    ("x=-1:1,y=0,beta=0", "low:high:count"),
    ("x=a,y=0,beta=0", "expected a number"),
    ("x=nan,y=0,beta=0", "finite"),
    ("x=0,x=1,y=0,beta=0", "given twice"),
    ("x=-1:1:1000,y=-1:1:1000,beta=-1:1:1000", "exceed the limit"),
])
def test_bad_specs_name_the_problem(spec: str, match: str) -> None:
    with pytest.raises(ValidationError, match=match):
        parse_grid(spec, NAMES)


def test_bad_files_are_refused(tmp_path: Path) -> None:
    (tmp_path / "bad.csv").write_text("x,y\n1,2\n")
    with pytest.raises(DataError, match="header naming the states"):
        parse_grid(tmp_path / "bad.csv", NAMES)
    np.savez(tmp_path / "bad.npz", goals=np.zeros((2, 2)))
    with pytest.raises(ValidationError, match=r"shape \(n, 3\)"):
        parse_grid(tmp_path / "bad.npz", NAMES)
    with pytest.raises(FileNotFoundError):
        parse_grid(tmp_path / "absent.csv", NAMES)
