"""Worlds in and out: RotorPy's world JSON, a simple aeroprim JSON file, and seeded random forests.

RotorPy (``rotorpy.world.World``) reads ``{"bounds": {"extents": [x0, x1, y0, y1, z0, z1]}, "blocks":
[{"extents": [...], "color": [...]}, ...]}``; its ``World.random_forest`` and ``grid_forest`` build such
dictionaries (square trees of a given width). A 2-D world made from one keeps the blocks' x-y footprints (the
2-D UAV flies below the trees' tops).

The aeroprim file is JSON, never code::

    {"format": "aeroprim-world", "version": 1, "name": "gap", "low": [0, 0], "high": [10, 10],
     "boxes": [{"low": [4, 0], "high": [5, 4.5]}],
     "cylinders": [{"center": [7, 7], "radius": 0.5}]}          (3-D: also "z_low", "z_high")

:func:`random_forest` draws square trees like RotorPy's ``random_forest`` (lower-left corners uniform in the
bounds) from a ``numpy.random.Generator`` (same seed, same world), keeping a clear disc around given points.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from aeroprim._checks import check_array, check_int, check_positive, check_rng
from aeroprim._errors import DataError
from aeroprim.planning._world import Box, Cylinder, World

__all__ = ["WORLD_FORMAT", "load_world", "random_forest", "rotorpy_forest", "save_world", "world_from_dict",
           "world_to_dict"]

WORLD_FORMAT = "aeroprim-world"
_VERSION = 1


def _rotorpy(data: Mapping[str, Any], dims: int, name: str) -> World:
    try:
        ext = np.asarray(data["bounds"]["extents"], dtype=np.float64)
        blocks = [np.asarray(b["extents"], dtype=np.float64) for b in data.get("blocks", [])]
    except (KeyError, TypeError, ValueError) as exc:
        raise DataError(f"world: expected RotorPy's {{'bounds': {{'extents': [...]}}, 'blocks': [...]}}, got an "
                        f"error reading it ({exc!r})") from None
    if ext.shape != (6,) or any(b.shape != (6,) for b in blocks):
        raise DataError("world: expected 6 extents [x0, x1, y0, y1, z0, z1] for the bounds and every block")
    lo, hi = ext[0::2][:dims], ext[1::2][:dims]
    boxes = tuple(Box(b[0::2][:dims], b[1::2][:dims]) for b in blocks)
    return World(lo, hi, boxes, (), name=name)


def world_from_dict(data: Mapping[str, Any], *, dims: int | None = None, name: str = "world") -> World:
    """A :class:`World` from an aeroprim world dictionary or RotorPy's world dictionary.

    Parameters
    ----------
    data : mapping
        Parsed JSON (see the module docstring).
    dims : {2, 3}, optional
        For a RotorPy world (always 3-D): 2 keeps the x-y footprints. Default 3 for RotorPy; an aeroprim world
        has its own dimension (a mismatch is an error).
    name : str
        Used when the data carries none.
    """
    if not isinstance(data, Mapping):
        raise DataError(f"world: expected a JSON object, got {type(data).__name__}")
    if "bounds" in data and "format" not in data:
        return _rotorpy(data, 3 if dims is None else check_int(dims, "dims", minimum=2, maximum=3), name)
    if data.get("format") != WORLD_FORMAT:
        raise DataError(f"world: expected format {WORLD_FORMAT!r} or a RotorPy world (with 'bounds'), got "
                        f"format {data.get('format')!r}")
    if data.get("version") != _VERSION:
        raise DataError(f"world: expected version {_VERSION}, got {data.get('version')!r}")
    try:
        boxes = tuple(Box(b["low"], b["high"]) for b in data.get("boxes", []))
        cyls = tuple(Cylinder(c["center"], c["radius"], c.get("z_low"), c.get("z_high"))
                     for c in data.get("cylinders", []))
        world = World(data["low"], data["high"], boxes, cyls, name=str(data.get("name", name)))
    except (KeyError, TypeError) as exc:
        raise DataError(f"world: missing or malformed entry ({exc!r})") from None
    if dims is not None and world.dims != dims:
        raise DataError(f"world: expected a {dims}-D world, got a {world.dims}-D one")
    return world


def world_to_dict(world: World) -> dict[str, Any]:
    """The aeroprim world dictionary of ``world`` (JSON-ready)."""
    cyls = []
    for c in world.cylinders:
        entry: dict[str, Any] = {"center": c.center.tolist(), "radius": c.radius}
        if c.z_low is not None:
            entry.update(z_low=float(c.z_low), z_high=float(c.z_high) if c.z_high is not None else None)
        cyls.append(entry)
    return {"format": WORLD_FORMAT, "version": _VERSION, "name": world.name, "low": world.low.tolist(),
            "high": world.high.tolist(), "boxes": [{"low": b.low.tolist(), "high": b.high.tolist()}
                                                   for b in world.boxes], "cylinders": cyls}


def load_world(path: str | Path, *, dims: int | None = None) -> World:
    """Read an aeroprim or RotorPy world JSON file (never runs code); see :func:`world_from_dict`.

    Parameters
    ----------
    path : path-like
    dims : {2, 3}, optional
        As for :func:`world_from_dict`; the file's name (without suffix) names the world.
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DataError(f"world: no such file {str(p)!r}") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataError(f"world: {str(p)!r} is not a readable JSON file ({exc})") from None
    return world_from_dict(data, dims=dims, name=p.stem)


def save_world(world: World, path: str | Path) -> Path:
    """Write ``world`` as an aeroprim world file, all or nothing (a temporary file renamed into place).

    Parameters
    ----------
    world : World
    path : path-like
    """
    p = Path(path)
    tmp = p.with_name(f".{p.name}.tmp")
    tmp.write_text(json.dumps(world_to_dict(world), indent=1), encoding="utf-8")
    tmp.replace(p)
    return p


def random_forest(
    low: ArrayLike,
    high: ArrayLike,
    n_trees: int,
    *,
    tree_width: float = 0.5,
    keep_clear: Sequence[ArrayLike] = (),
    clear_radius: float = 1.0,
    rng: np.random.Generator | int | None = None,
    name: str = "random-forest",
) -> World:
    """Square trees at uniformly random lower-left corners (as RotorPy's ``World.random_forest``), seeded.

    Parameters
    ----------
    low, high : array_like, shape (dims,)
        The envelope; in 3-D the trees stand from ``low[2]`` to ``high[2]``.
    n_trees : int
        Trees drawn (before removing those that come within ``clear_radius`` of a ``keep_clear`` point).
    tree_width : float
        Side of the square trunk (m).
    keep_clear : sequence of array_like, shape (dims,)
        Points (e.g. start and goal) whose disc of ``clear_radius`` stays free.
    rng : Generator, int or None
    """
    lo = check_array(low, "low", ndim=1)
    hi = check_array(high, "high", shape=lo.shape)
    n = check_int(n_trees, "n_trees", minimum=0)
    w = check_positive(tree_width, "tree_width")
    r = check_positive(clear_radius, "clear_radius", allow_zero=True)
    gen = check_rng(rng)
    corners = gen.uniform(lo[:2], hi[:2], size=(n, 2))
    clear = np.array([check_array(p, "keep_clear", shape=lo.shape) for p in keep_clear]).reshape(-1, lo.size)
    boxes = []
    for c in corners:
        box = Box(np.concatenate([c, lo[2:]]), np.concatenate([c + w, hi[2:]]))
        if clear.shape[0] == 0 or np.all(World(lo, hi, (box,)).signed_distance(clear) >= r):
            boxes.append(box)
    return World(lo, hi, tuple(boxes), (), name=name)


def rotorpy_forest(seed: int, n_trees: int, *, size: Sequence[float] = (10.0, 10.0, 4.0), tree_width: float = 0.5,
                   tree_height: float = 3.0, keep_clear: Sequence[ArrayLike] = (), clear_radius: float = 1.0,
                   name: str | None = None) -> World:
    """RotorPy's own ``World.random_forest`` (seeded), as a 3-D :class:`World`, trees near given points removed.

    RotorPy draws the trees' corners from numpy's global generator after ``np.random.seed(seed)``; the global
    state is restored afterwards.

    Parameters
    ----------
    seed : int
    n_trees : int
    size : sequence of 3 floats
        ``(x_max, y_max, z_max)`` (m); the envelope starts at 0.
    tree_width, tree_height : float
        m.
    keep_clear : sequence of array_like, shape (3,)
        Trees closer than ``clear_radius`` to one of these points are removed.
    clear_radius : float
    name : str, optional
    """
    from rotorpy.world import World as RotorPyWorld

    state = np.random.get_state()  # noqa: NPY002 -- RotorPy seeds the global generator; it is put back
    try:
        rw = RotorPyWorld.random_forest(world_dims=tuple(float(v) for v in size), tree_width=float(tree_width),
                                        tree_height=float(tree_height), num_trees=check_int(n_trees, "n_trees",
                                                                                            minimum=0),
                                        seed=check_int(seed, "seed", minimum=0))
    finally:
        np.random.set_state(state)  # noqa: NPY002
    w = world_from_dict(rw.world, dims=3, name=name or f"rotorpy-forest-{seed}-{n_trees}")
    pts = np.array([check_array(p, "keep_clear", shape=(3,)) for p in keep_clear]).reshape(-1, 3)
    r = check_positive(clear_radius, "clear_radius", allow_zero=True)
    keep = tuple(b for b in w.boxes if pts.shape[0] == 0 or float(np.min(World(w.low, w.high, (b,)).signed_distance(
        pts))) >= r)
    return World(w.low, w.high, keep, (), name=w.name)
