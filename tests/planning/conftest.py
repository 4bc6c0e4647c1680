"""Fixtures shared by the quadrotor planning tests."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from aeroprim.library import Library, open_library
from aeroprim.planning import store_planning_pieces


@pytest.fixture(scope="module")
def quad_pieces_library(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Library]:
    """A library of the 8 minimum-snap planning pieces (reach 2 x 2 x 1 m), opened read-only."""
    path = tmp_path_factory.mktemp("quadlib") / "lib.sqlite"
    with open_library(path) as lib:
        store_planning_pieces(lib, reach=(2.0, 2.0, 1.0))
    with open_library(path, readonly=True) as lib:
        yield lib
