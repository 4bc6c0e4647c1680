"""Worlds of axis-aligned boxes and vertical cylinders (2-D: rectangles and discs) and their signed distance.

The signed distance of a point to the obstacles is the Euclidean distance to the nearest obstacle's surface,
negative inside an obstacle (the depth of penetration). It is 1-Lipschitz, so a box of half-widths ``r``
around a point ``p`` is clear by at least ``sd(p) - ||r||_2``: that is how the planner turns a reachable
tube into a certified clearance. The world's bounds are a flight envelope, not an obstacle: the distance to
them is reported apart (:meth:`World.bounds_distance`).

* box ``[low, high]``: ``q = |p - c| - h`` (centre ``c``, half-widths ``h``),
  ``sd = ||max(q, 0)|| + min(max_i q_i, 0)``;
* disc / vertical cylinder of radius ``R`` around the axis through ``c`` (x, y), in 3-D from ``z_low`` to
  ``z_high``: ``d_r = ||p_xy - c|| - R``, ``d_z = |z - z_c| - h_z``,
  ``sd = ||max((d_r, d_z), 0)|| + min(max(d_r, d_z), 0)`` (2-D: ``d_r``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_int, check_positive
from aeroprim._errors import ShapeError, ValidationError

__all__ = ["Box", "Cylinder", "World"]

FloatArray = NDArray[np.float64]
#: Points times obstacles evaluated at once (bounds the temporary memory of a batched query).
_CHUNK = 1 << 18


@dataclass(frozen=True, eq=False)
class Box:
    """An axis-aligned box (2-D: rectangle), ``low <= p <= high``.

    Attributes
    ----------
    low, high : ndarray, shape (dims,)
        Corners (m), ``dims`` 2 or 3, ``low < high`` in every component.
    """

    low: FloatArray
    high: FloatArray

    def __post_init__(self) -> None:
        lo = check_array(self.low, "low", ndim=1)
        hi = check_array(self.high, "high", shape=lo.shape)
        if lo.size not in (2, 3):
            raise ShapeError(f"low: expected 2 or 3 coordinates, got {lo.size}")
        if np.any(hi <= lo):
            raise ValidationError(f"high: expected high > low in every component, got low {lo.tolist()}, "
                                  f"high {hi.tolist()}")
        object.__setattr__(self, "low", lo)
        object.__setattr__(self, "high", hi)

    @property
    def dims(self) -> int:
        """2 or 3."""
        return int(self.low.size)


@dataclass(frozen=True, eq=False)
class Cylinder:
    """A vertical cylinder (2-D: a disc) of radius ``radius`` around the axis through ``center``.

    Attributes
    ----------
    center : ndarray, shape (2,)
        Axis position (x, y), m.
    radius : float
        m, > 0.
    z_low, z_high : float or None
        Vertical extent (m) in a 3-D world; both None for a 2-D disc.
    """

    center: FloatArray
    radius: float
    z_low: float | None = None
    z_high: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", check_array(self.center, "center", shape=(2,)))
        object.__setattr__(self, "radius", check_positive(self.radius, "radius"))
        if (self.z_low is None) != (self.z_high is None):
            raise ValidationError("z_low, z_high: expected both (a 3-D cylinder) or neither (a 2-D disc)")
        if self.z_low is not None and self.z_high is not None and not float(self.z_low) < float(self.z_high):
            raise ValidationError(f"z_high: expected z_high > z_low, got {self.z_low} and {self.z_high}")

    @property
    def dims(self) -> int:
        """2 (disc) or 3 (cylinder)."""
        return 2 if self.z_low is None else 3


@dataclass(frozen=True, eq=False)
class World:
    """Obstacles inside a rectangular flight envelope.

    Attributes
    ----------
    low, high : ndarray, shape (dims,)
        The envelope's corners (m).
    boxes : tuple of Box
    cylinders : tuple of Cylinder
    name : str
    """

    low: FloatArray
    high: FloatArray
    boxes: tuple[Box, ...] = ()
    cylinders: tuple[Cylinder, ...] = ()
    name: str = "world"
    _box_c: FloatArray = field(init=False, repr=False)
    _box_h: FloatArray = field(init=False, repr=False)
    _cyl: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        lo = check_array(self.low, "low", ndim=1)
        hi = check_array(self.high, "high", shape=lo.shape)
        if lo.size not in (2, 3) or np.any(hi <= lo):
            raise ValidationError(f"low, high: expected 2 or 3 coordinates with high > low, got {lo.tolist()}, "
                                  f"{hi.tolist()}")
        object.__setattr__(self, "low", lo)
        object.__setattr__(self, "high", hi)
        object.__setattr__(self, "boxes", tuple(self.boxes))
        object.__setattr__(self, "cylinders", tuple(self.cylinders))
        for i, ob in enumerate((*self.boxes, *self.cylinders)):
            if not isinstance(ob, (Box, Cylinder)):
                raise ValidationError(f"obstacles[{i}]: expected a Box or a Cylinder, got {type(ob).__name__}")
            if ob.dims != lo.size:
                raise ShapeError(f"obstacles[{i}]: expected a {lo.size}-D obstacle in a {lo.size}-D world, "
                                 f"got a {ob.dims}-D {type(ob).__name__}")
        d = lo.size
        bc = np.array([0.5 * (b.low + b.high) for b in self.boxes]).reshape(-1, d)
        bh = np.array([0.5 * (b.high - b.low) for b in self.boxes]).reshape(-1, d)
        rows = []
        for c in self.cylinders:
            z = () if c.z_low is None or c.z_high is None else (0.5 * (c.z_low + c.z_high), 0.5 * (c.z_high - c.z_low))
            rows.append([*c.center, c.radius, *z])
        cyl = np.array(rows, dtype=np.float64).reshape(-1, 3 if d == 2 else 5)
        object.__setattr__(self, "_box_c", bc)
        object.__setattr__(self, "_box_h", bh)
        object.__setattr__(self, "_cyl", cyl)

    @property
    def dims(self) -> int:
        """2 or 3."""
        return int(self.low.size)

    @property
    def n_obstacles(self) -> int:
        """Boxes plus cylinders."""
        return len(self.boxes) + len(self.cylinders)

    def with_obstacles(self, *obstacles: Box | Cylinder) -> World:
        """A copy with ``obstacles`` added (e.g. one just seen, for replanning)."""
        boxes = self.boxes + tuple(o for o in obstacles if isinstance(o, Box))
        cyls = self.cylinders + tuple(o for o in obstacles if isinstance(o, Cylinder))
        if len(boxes) + len(cyls) != self.n_obstacles + len(obstacles):
            raise ValidationError("obstacles: expected Box or Cylinder objects")
        return World(self.low, self.high, boxes, cyls, name=self.name)

    def _per_obstacle(self, p: FloatArray) -> FloatArray:
        """Signed distance of points (P, dims) to each obstacle: (P, n_obstacles)."""
        parts = []
        if len(self.boxes):
            outside = np.zeros((p.shape[0], len(self.boxes)))
            deepest = np.full_like(outside, -np.inf)
            for i in range(self.dims):  # one (P, B) array per dimension: no short trailing axis
                q = np.abs(p[:, i, None] - self._box_c[:, i]) - self._box_h[:, i]
                outside += np.square(np.maximum(q, 0.0))
                np.maximum(deepest, q, out=deepest)
            parts.append(np.sqrt(outside) + np.minimum(deepest, 0.0))
        if len(self.cylinders):
            c = self._cyl
            dr = np.hypot(p[:, None, 0] - c[:, 0], p[:, None, 1] - c[:, 1]) - c[:, 2]  # (P, C)
            if self.dims == 2:
                parts.append(dr)
            else:
                dz = np.abs(p[:, None, 2] - c[:, 3]) - c[:, 4]
                parts.append(np.hypot(np.maximum(dr, 0.0), np.maximum(dz, 0.0)) + np.minimum(np.maximum(dr, dz), 0.0))
        return np.concatenate(parts, axis=1)

    def signed_distance(self, points: ArrayLike) -> FloatArray:
        """Signed distance (m) of points to the nearest obstacle, batched over any leading shape.

        Parameters
        ----------
        points : array_like, shape (..., dims)
            E.g. rollouts ``(n_rollouts, n_steps, dims)``; extra trailing state components are not allowed
            (slice the positions first).

        Returns
        -------
        ndarray, shape (...)
            ``+inf`` in a world without obstacles.
        """
        return self.nearest_obstacle(points)[0]

    def nearest_obstacle(self, points: ArrayLike) -> tuple[FloatArray, NDArray[np.intp]]:
        """Signed distance (..., ) and the index of the nearest obstacle (boxes first, then cylinders; -1 if none).

        Parameters
        ----------
        points : array_like, shape (..., dims)

        Returns
        -------
        distance : ndarray, shape (...)
        index : ndarray of intp, shape (...)
        """
        p = check_array(points, "points", ndim=None)
        if p.ndim < 1 or p.shape[-1] != self.dims:
            raise ShapeError(f"points: expected shape (..., {self.dims}), got {p.shape}")
        lead = p.shape[:-1]
        flat = p.reshape(-1, self.dims)
        dist = np.full(flat.shape[0], np.inf)
        idx = np.full(flat.shape[0], -1, dtype=np.intp)
        if self.n_obstacles:
            step = max(1, _CHUNK // max(1, self.n_obstacles))
            for s in range(0, flat.shape[0], step):
                per = self._per_obstacle(flat[s : s + step])
                k = np.argmin(per, axis=1)
                idx[s : s + step] = k
                dist[s : s + step] = per[np.arange(per.shape[0]), k]
        return dist.reshape(lead), idx.reshape(lead)

    def bounds_distance(self, points: ArrayLike) -> FloatArray:
        """Distance (m) of points (..., dims) inside the envelope to its nearest face, negative outside."""
        p = check_array(points, "points", ndim=None)
        if p.ndim < 1 or p.shape[-1] != self.dims:
            raise ShapeError(f"points: expected shape (..., {self.dims}), got {p.shape}")
        return np.asarray(np.minimum(p - self.low, self.high - p).min(axis=-1), dtype=np.float64)

    def obstacle_label(self, index: int) -> str:
        """``"box 3"`` / ``"cylinder 0"`` for an index of :meth:`nearest_obstacle`."""
        i = check_int(index, "index", minimum=0, maximum=self.n_obstacles - 1)
        return f"box {i}" if i < len(self.boxes) else f"cylinder {i - len(self.boxes)}"

    def __repr__(self) -> str:
        return (f"World({self.name!r}, {self.dims}-D, low={self.low.tolist()}, high={self.high.tolist()}, "
                f"{len(self.boxes)} boxes, {len(self.cylinders)} cylinders)")
