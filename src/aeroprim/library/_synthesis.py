"""Synthesis of a new maneuver from the library: convex weights of stored primitives that reach a goal.

For a requested goal ``g`` the candidates are the latest primitives of the system, in groups that can be
combined with each other (same dimension and DMP parameters; differing durations are brought onto a common one
by temporal scaling); the group with the primitive nearest to ``g`` is tried first, and the first group whose
goals' hull contains ``g`` is used. Within a group the weights solve

``min ||sum_i alpha_i g_i - g||  s.t.  sum_i alpha_i = 1,  alpha >= 0``

by NNLS with a heavily weighted sum-1 row, over the nearest ``n_dims + 1`` primitives, then the nearest
``2 (n_dims + 1)``, ... up to all of them, so that the combination uses the nearest primitives whose hull
contains ``g`` (an active-set solution has at most ``n_dims + 1`` of them). The equality is then polished on
that support, so the combined goal ``sum alpha_i g_i`` (eq. 25) reproduces ``g`` to rounding. If ``g`` is
outside the convex hull of every group, :class:`OutsideHullError` names the hull of the largest group, unless
``extrapolate=True``: then alpha projects ``g`` onto that hull (the same NNLS, in the metric of ``scale``) and
the combined primitive is sent to ``g`` by the DMP's own goal change (spatial scaling).

With ``method="simplex"`` (the default for ``quadrotor``, :func:`default_method`) the weights are instead the
barycentric coordinates of the goal in the simplex of the group's Delaunay triangulation that holds it (built
once per state of the library, like the index): one small solve, and weights that change continuously with the
goal (nearest-first NNLS jumps where the set of nearest primitives changes). A flat group (goals that do not
span the hull dimensions) falls back to the nearest-first weights.

The hull test runs over the dimensions ``dims`` (default :func:`hull_dims`: the positions x, y of a
``uav2d`` primitive, every dimension otherwise); the other dimensions of the request are reached by the DMP's
goal change. Angle dimensions (``angles``, default the heading of ``uav2d``) wrap around: the requested angle
is taken on the branch ``angle + 2 pi k`` nearest to the candidates' goals, so pi and -pi are the same heading.
Outside the hull the error carries the nearest goal inside it (:attr:`OutsideHullError.nearest`).

The search runs on an index of the library's goals (:mod:`aeroprim.library._goal_index`: per group a k-d tree
and the hull's facets, built once per state of the library), so its cost grows with the logarithm of the
library's size, not with the size: 10^5 primitives are searched as fast as 10^2.

When the chosen primitives' durations differ they are retimed onto a common duration (alpha-weighted by
default), rounded to a multiple of the rollout step so that the maneuver ends on a sample.

A warm library answers without reading SQLite or building a primitive: the stored primitives used are kept
decoded per state of the library (:mod:`aeroprim.library._warm`), the combined primitive
:attr:`SynthesisResult.dmp` is built on first access, and :meth:`SynthesisResult.maneuver` is the maneuver as
RotorPy flies it, the weighted sum of the parts' exact flat outputs (:class:`aeroprim.sim.LazyManeuver`; equal
to the combined primitive's own, to rounding).
"""

from __future__ import annotations

import functools
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import nnls

from aeroprim._barycentric import Barycentric, clamped
from aeroprim._checks import check_array, check_positive
from aeroprim._errors import NotFoundError, ValidationError
from aeroprim._format import format_exact
from aeroprim.library._goal_index import GoalGroup, goal_index, table_bounds
from aeroprim.library._queries import GoalTable
from aeroprim.library._warm import WarmParts, warm_parts
from aeroprim.primitives import DMP, Rollout, combine_parallel, common_duration

if TYPE_CHECKING:
    from aeroprim.library._library import Library

__all__ = ["METHODS", "OutsideHullError", "SynthesisResult", "default_method", "hull_dims", "hull_vertices",
           "synthesize"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
_DROP = 1e-10
_F64 = np.dtype(np.float64)

#: Per system and dimension count: (the dimensions the hull test runs over by default, the angle dimensions).
#: A quadrotor's (x, y, z, yaw): the hull over the position, the yaw reached by the goal change.
_SYSTEM_DIMS: dict[tuple[str, int], tuple[tuple[int, ...], tuple[int, ...]]] = {
    ("uav2d", 3): ((0, 1), (2,)), ("quadrotor", 4): ((0, 1, 2), ())}
#: Per system, how the weights are chosen by default (else ``"nearest"``).
_SYSTEM_METHOD: dict[str, str] = {"quadrotor": "simplex"}
METHODS = ("nearest", "simplex")
#: Fields of a :class:`SynthesisResult` that a warm library's result computes when first read.
_LAZY_FIELDS = frozenset({"combined_goal", "residual"})


def hull_dims(system: str, n_dims: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Default ``(dims, angles)`` of :func:`synthesize` for ``system``.

    ``uav2d`` (x, y, beta): the hull over the positions ``(0, 1)``, the heading ``2`` an angle; ``quadrotor``
    (x, y, z, yaw): the hull over the position ``(0, 1, 2)``, no angle (the yaw is unwrapped); any other
    system: every dimension, none an angle.

    Parameters
    ----------
    system : str
    n_dims : int
        Dimension of the primitives.

    Returns
    -------
    dims, angles : tuple of int
    """
    return _SYSTEM_DIMS.get((system, n_dims), (tuple(range(n_dims)), ()))


def default_method(system: str) -> str:
    """How :func:`synthesize` chooses the weights for ``system`` by default: ``"simplex"`` for ``quadrotor``,
    ``"nearest"`` for every other system."""
    return _SYSTEM_METHOD.get(system, "nearest")


def _check_dims(value: Sequence[int] | None, name: str, n_dims: int, default: tuple[int, ...],
                allow_empty: bool) -> tuple[int, ...]:
    if value is None:
        return default
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= int(v) < n_dims:
            raise ValidationError(f"{name}: expected dimension indices in [0, {n_dims}), got {list(value)!r}")
        out.append(int(v))
    if len(set(out)) != len(out) or (not out and not allow_empty):
        raise ValidationError(f"{name}: expected distinct dimension indices{'' if allow_empty else ', at least one'}"
                              f", got {list(value)!r}")
    return tuple(sorted(out))


def _nearest_branch(angle: float, values: FloatArray) -> float:
    """``angle + 2 pi k`` closest to the interval spanned by ``values``."""
    lo, hi = float(values.min()), float(values.max())
    mid = 0.5 * (lo + hi)
    best = angle + 2.0 * math.pi * round((mid - angle) / (2.0 * math.pi))
    candidates = [best - 2.0 * math.pi, best, best + 2.0 * math.pi]
    return min(candidates, key=lambda a: max(lo - a, a - hi, 0.0) + 1e-12 * abs(a - mid))


class OutsideHullError(ValidationError):
    """The requested goal lies outside the convex hull of the candidate primitives' goals.

    Attributes
    ----------
    goal : ndarray, shape (n_dims,)
    low, high : ndarray, shape (len(dims),)
        Bounding box of the candidates' goals over ``dims``.
    vertices : ndarray, shape (n_vertices, len(dims))
        Goals (over ``dims``) of the primitives that span the hull.
    names : tuple of str
        Their names.
    nearest : ndarray, shape (n_dims,)
        The goal inside the hull closest to ``goal`` (the request with its hull dimensions projected).
    dims : tuple of int
        The dimensions the hull test ran over (``low``, ``high``, ``vertices`` are in these).
    """

    def __init__(self, message: str, *, goal: FloatArray, low: FloatArray, high: FloatArray,
                 vertices: FloatArray, names: tuple[str, ...], nearest: FloatArray | None = None,
                 dims: tuple[int, ...] | None = None) -> None:
        super().__init__(message)
        self.goal, self.low, self.high, self.vertices, self.names = goal, low, high, vertices, names
        self.nearest = goal if nearest is None else nearest
        self.dims = tuple(range(goal.size)) if dims is None else dims


@dataclass(frozen=True, eq=False)
class SynthesisResult:
    """A maneuver synthesized from the library.

    Attributes
    ----------
    names : tuple of str
        The primitives combined, by decreasing weight.
    revisions : tuple of int
    alpha : ndarray, shape (n_used,)
        Their weights (> 0, sum 1).
    goal : ndarray, shape (n_dims,)
        Requested goal (its angles on the branch ``+ 2 pi k`` of the stored goals).
    combined_goal : ndarray, shape (n_dims,)
        ``sum alpha_i g_i``.
    residual : float
        ``||combined_goal - goal||`` over ``dims``: rounding inside the hull, the distance to the hull when
        extrapolating.
    extrapolated : bool
    n_candidates : int
        Compatible primitives considered.
    rollout : Rollout or None
        The combined primitive rolled out (when asked for).
    dims : tuple of int
        The dimensions the hull test ran over.
    method : str
        How the weights were chosen (``"nearest"`` or ``"simplex"``).
    parts : tuple of DMP
        The stored primitives combined (in the order of ``names``).
    duration : float or None
        The common duration they were retimed onto, None when they agree.
    """

    names: tuple[str, ...]
    revisions: tuple[int, ...]
    alpha: FloatArray
    goal: FloatArray
    combined_goal: FloatArray
    residual: float
    extrapolated: bool
    n_candidates: int
    rollout: Rollout | None
    dims: tuple[int, ...] = ()
    method: str = "nearest"
    parts: tuple[DMP, ...] = field(default=(), repr=False)
    duration: float | None = None
    _warm: Any = field(default=None, repr=False)
    _rows: Any = field(default=None, repr=False)
    _info: Any = field(default=None, repr=False)
    _goals: Any = field(default=None, repr=False)

    def __getattr__(self, name: str) -> Any:
        """``combined_goal`` and ``residual`` of a result from a warm library, computed when first read."""
        d = self.__dict__
        if name in _LAZY_FIELDS and d.get("_goals") is not None:
            goals, gl = d["_goals"]
            combined_goal = d["alpha"] @ goals
            cg = combined_goal.tolist()
            d["combined_goal"] = combined_goal
            d["residual"] = math.sqrt(math.fsum((cg[i] - gl[i]) ** 2 for i in d["dims"]))
            return d[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @cached_property
    def dmp(self) -> DMP:
        """The combined primitive (eq. 25), goal ``combined_goal`` (= ``goal`` to rounding); when extrapolating,
        or where ``combined_goal`` differs from ``goal`` outside ``dims``, the combination sent to ``goal`` by a
        goal change. Built on first access."""
        combined = combine_parallel(self.parts, self.alpha, duration=self.duration)
        g = self.goal
        tol = 1e-9 * max(1.0, float(np.max(np.abs(g))))
        return combined.with_(goal=g) if np.max(np.abs(np.asarray(combined.goal) - g)) > tol else combined

    def maneuver(self, dt: float = 0.01, *, yaw: float = 0.0) -> Any:
        """The maneuver as RotorPy's trajectory: ``update(t)`` gives its exact flat outputs, lazily.

        The weighted sum of the parts' flat tables on ``dt`` (kept by the warm library, rolled out once per
        part), which is :attr:`dmp` rolled out with jerk and snap (:class:`aeroprim.sim.PrimitiveTrajectory`) to
        rounding; where that sum does not apply (parts retimed onto a common duration, a goal change that is not
        a scaling) the exact primitive, rolled out when first asked.

        Parameters
        ----------
        dt : float
            The simulator's step, s.
        yaw : float
            Heading of a primitive without a yaw dimension, rad.

        Returns
        -------
        aeroprim.sim.LazyManeuver
            Also its ``t_end`` (1.25 x the duration) and ``dmp()`` (this :attr:`dmp`).
        """
        lazy = _lazy_maneuver()
        if not (type(dt) is float and 0.0 < dt < math.inf):
            dt = check_positive(dt, "dt")
        warm, rows, parts = self._warm, self._rows, self.parts
        if self.duration is not None or warm is None:
            return lazy(parts, self.alpha, self.goal, dt, exact=lambda: self.dmp, yaw=yaw)
        info = warm.info[rows] if self._info is None else self._info
        return lazy(parts, self.alpha, self.goal, dt, tables=lambda: warm.tables(rows, parts, dt),
                    exact=lambda: self.dmp, yaw=yaw, info=info)


@functools.cache
def _lazy_maneuver() -> Any:
    """:class:`aeroprim.sim.LazyManeuver` (imported on first use: ``sim`` is a layer below, and costly to import)."""
    from aeroprim.sim import LazyManeuver

    return LazyManeuver


def hull_vertices(points: ArrayLike) -> NDArray[np.intp]:
    """Indices of the points (shape (n, d)) that are vertices of their convex hull, in its affine span."""
    p = check_array(points, "points", ndim=2)
    n = p.shape[0]
    if n <= 2:
        return np.arange(n)
    centred = p - p.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    rank = int(np.sum(s > 1e-10 * max(float(s[0]), 1e-300)))
    if rank == 0:
        return np.arange(1)
    coords = centred @ vt[:rank].T
    if rank == 1:
        return np.unique([int(np.argmin(coords[:, 0])), int(np.argmax(coords[:, 0]))])
    from scipy.spatial import ConvexHull

    return np.sort(ConvexHull(coords).vertices)


def _polish(goals: FloatArray, g: FloatArray, alpha: FloatArray) -> FloatArray:
    """Solve the equality exactly on the support of ``alpha`` (keeps alpha if that would leave the simplex)."""
    support = np.flatnonzero(alpha > _DROP)
    a = np.vstack([goals[support].T, np.ones((1, support.size))])
    sol, *_ = np.linalg.lstsq(a, np.append(g, 1.0), rcond=None)
    before = np.linalg.norm(alpha @ goals - g)
    out = np.zeros_like(alpha)
    out[support] = sol
    if np.all(sol > 0) and np.linalg.norm(out @ goals - g) <= before:
        return out
    return alpha


def _on_face(goals: FloatArray, g: FloatArray, scale: FloatArray, alpha: FloatArray) -> FloatArray:
    """The projection ``alpha`` made exact on its face: least squares over its support with the weights summing
    to 1 (the KKT system); keeps ``alpha`` if that would leave the simplex or land farther from ``g``.

    NNLS with a weighted sum-1 row (:func:`_projection`) ends about 1e-7 off the face; the nearest goal a refusal
    suggests is this point, so it is made exact (a goal on an edge reads as the edge's value, not 0.9999999).
    """
    support = np.flatnonzero(alpha > _DROP)
    a = goals[support] / scale
    k = support.size
    kkt = np.block([[a @ a.T, np.ones((k, 1))], [np.ones((1, k)), np.zeros((1, 1))]])
    sol = np.linalg.lstsq(kkt, np.append(a @ (g / scale), 1.0), rcond=None)[0][:k]
    out = np.zeros_like(alpha)
    out[support] = sol

    def miss(w: FloatArray) -> float:
        return float(np.linalg.norm((w @ goals - g) / scale))

    if np.all(sol >= 0.0) and miss(out) <= miss(alpha) * (1.0 + 1e-12) + 1e-15:
        return out
    return alpha


def _projection(goals: FloatArray, g: FloatArray, scale: FloatArray) -> FloatArray:
    """alpha on the simplex closest to reaching ``g`` (NNLS with a heavily weighted sum-1 row)."""
    w = 1e3 * (1.0 + float(np.max(np.abs(goals / scale))))
    a = np.vstack([(goals / scale).T, w * np.ones((1, goals.shape[0]))])
    alpha, _ = nnls(a, np.append(g / scale, w), maxiter=50 * goals.shape[0])
    return np.asarray(alpha / alpha.sum(), dtype=np.float64)


def _convex_weights(group: GoalGroup, g: FloatArray) -> tuple[NDArray[np.intp], FloatArray] | None:
    """Convex weights over the nearest goals of ``group`` reproducing ``g``, or None outside their hull.

    The group's hull facets decide at once whether ``g`` is inside (:meth:`GoalGroup.contains`); then NNLS
    with the sum-1 row runs on the nearest ``n_dims + 1`` goals (a k-d tree query), then twice as many, ...
    up to all: the smallest set of nearest primitives whose hull contains ``g`` is used, and the equality is
    polished. Returns the members' table rows (nearest first) and their weights.
    """
    n, d = group.goals.shape
    tol = 1e-9 * max(1.0, group.max_abs, float(np.max(np.abs(g))))
    pos, _ = group.nearest(g, 1)
    if np.max(np.abs(group.goals[pos[0]] - g)) <= tol:
        return group.rows[pos], np.ones(1)
    if not group.contains(g, tol):
        return None
    k = d + 1
    while True:
        k = min(k, n)
        pos, _ = group.nearest(g, k)
        goals = group.goals[pos]
        sub = _polish(goals, g, _projection(goals, g, np.ones_like(g)))
        if np.linalg.norm(sub @ goals - g) <= tol:
            return group.rows[pos], sub
        if k == n:
            return None
        k *= 2


def _hull_error(goal: FloatArray, goals: FloatArray, names: tuple[str, ...], system: str,
                n_other_groups: int, dims: tuple[int, ...], nearest: FloatArray) -> OutsideHullError:
    idx = hull_vertices(goals)
    low, high = goals.min(axis=0), goals.max(axis=0)
    shown = ", ".join(f"{names[i]} {np.round(goals[i], 6).tolist()}" for i in idx[:8])
    more = f" and {idx.size - 8} more" if idx.size > 8 else ""
    over = "" if dims == tuple(range(goal.size)) else f" over dimensions {list(dims)}"
    return OutsideHullError(
        f"goal: {goal.tolist()} lies outside the convex hull{over} of the goals of {goals.shape[0]} compatible "
        f"{system!r} primitive(s): bounds low {low.tolist()}, high {high.tolist()}; hull vertices {shown}{more}"
        + (f" ({n_other_groups} other group(s) of primitives with other DMP parameters do not contain it "
           "either)" if n_other_groups else "")
        + f". The nearest goal inside is [{format_exact(nearest).replace(',', ', ')}]; extrapolate=True goes to the "
        "requested one by goal scaling anyway",
        goal=goal, low=low, high=high, vertices=goals[idx], names=tuple(names[i] for i in idx), nearest=nearest,
        dims=dims,
    )


@functools.cache
def _ones(n: int) -> FloatArray:
    """A read-only vector of n ones (the default scale)."""
    out = np.ones(n)
    out.setflags(write=False)
    return out


@functools.cache
def _index_array(dims: tuple[int, ...]) -> NDArray[np.intp]:
    """``dims`` as a read-only index array."""
    out = np.asarray(dims, dtype=np.intp)
    out.setflags(write=False)
    return out


def _simplex_weights(group: GoalGroup, g: FloatArray) -> tuple[NDArray[np.intp], FloatArray] | None:
    """The Delaunay simplex of ``group`` holding ``g`` (table rows, barycentric weights), None if there is none."""
    found = group.simplex(g)
    if found is None:
        return None
    pos, alpha = found
    return group.rows[pos], alpha


def _from_simplex(library: Library, warm: WarmParts, group: GoalGroup, tri: Barycentric, g: FloatArray,
                  gl: list[float], gs: list[float], hd: tuple[int, ...], meth: str) -> SynthesisResult | None:
    """The result from the simplex of ``group`` (triangulation ``tri``) holding ``gs`` (the goal ``g``, also as
    the floats ``gl``, over ``hd``), from what the warm library keeps per simplex.

    The same arithmetic as the general path of :func:`synthesize` (so the same result, bit for bit); None when
    no simplex holds ``gs`` or the simplex's primitives differ in duration (the general path retimes them).
    ``combined_goal`` and ``residual`` are computed when first read (a flight needs neither).
    """
    s, row, low = tri.find(gs if group.unit else [v / c for v, c in zip(gs, group.scale.tolist(), strict=True)])
    if not low >= -1e-9:
        return None
    part = warm.simplex(library, group, tri, s)
    if not part.same_duration:
        return None
    weights = clamped(row, low)
    if min(weights) > _DROP:
        used = sorted(range(len(weights)), key=weights.__getitem__, reverse=True)
    else:
        used = sorted((i for i, v in enumerate(weights) if v > _DROP), key=weights.__getitem__, reverse=True)
    kept = [weights[i] for i in used]
    total = math.fsum(kept)
    alpha = np.array([v / total for v in kept] if len(used) < len(weights) or abs(total - 1.0) > 1e-15 else kept)
    o = part.ordered(tuple(used))
    # the frozen dataclass's __init__ sets its fields one object.__setattr__ at a time; the same fields at once
    res = object.__new__(SynthesisResult)
    res.__dict__.update(
        names=o.names, revisions=o.revisions, alpha=alpha, goal=g, extrapolated=False, n_candidates=len(weights),
        rollout=None, dims=hd, method=meth, parts=o.dmps, duration=None, _warm=warm, _rows=o.rows, _info=o.info,
        _goals=(o.goals, gl))
    return res


def _warm_simplex(library: Library, system: str, g: FloatArray, gl: list[float], meth: str
                  ) -> SynthesisResult | None:
    """:func:`synthesize` with the default scale, dimensions and angles, from what the warm library prepared.

    Per library state (:meth:`Library._state`) and ``(system, n_dims, method)`` the library keeps the default
    hull dimensions, the one group of combinable primitives, its triangulation and the warm parts; None (the
    general path answers) when the method is not ``"simplex"``, there are angles, several groups or no
    triangulation, or the goal is outside every simplex.
    """
    key = (system, len(gl), meth)
    stamp = library._state()
    hit = library._plans.get(key)
    if hit is None or hit[0] != stamp:
        table = library.goal_table(system, n_dims=len(gl))
        if not table.names:
            return None
        warm = warm_parts(table)
        plan = warm.plans.get(key)
        if plan is None:
            plan = warm.plans[key] = _plan(table, system, len(gl), meth)
        hit = library._plans[key] = (stamp, table, warm, plan)  # the table: what the warm parts belong to
    plan = hit[3]
    if plan is False:
        return None
    hd: tuple[int, ...]
    group: GoalGroup
    tri: Barycentric
    sel: Any
    hd, sel, group, tri = plan
    gs = gl[sel] if type(sel) is slice else [gl[i] for i in hd]
    return _from_simplex(library, hit[2], group, tri, g.copy(), gl, gs, hd, meth)


def _plan(table: GoalTable, system: str, n_dims: int, meth: str) -> tuple[Any, ...] | bool:
    """``(dims, selector, group, triangulation)`` of :func:`_warm_simplex`, or False when it does not apply."""
    hd, ang = hull_dims(system, n_dims)
    if meth != "simplex" or ang:
        return False
    index = goal_index(table, hd, _ones(len(hd)))
    if len(index.groups) != 1:
        return False
    group = index.groups[0]
    tri = group.triangulation()
    if tri is None:
        return False
    sel: Any = slice(hd[0], hd[-1] + 1) if hd == tuple(range(hd[0], hd[-1] + 1)) else _index_array(hd)
    return hd, sel, group, tri


def synthesize(
    library: Library,
    goal: ArrayLike,
    *,
    system: str,
    extrapolate: bool = False,
    scale: ArrayLike | None = None,
    rollout: bool = True,
    dt: float = 0.01,
    start: ArrayLike | None = None,
    start_velocity: ArrayLike | None = None,
    duration: float | Literal["max", "min", "weighted"] = "weighted",
    dims: Sequence[int] | None = None,
    angles: Sequence[int] | None = None,
    method: Literal["nearest", "simplex"] | None = None,
) -> SynthesisResult:
    """Make a primitive to ``goal`` from the library's primitives of ``system`` by convex combination.

    Parameters
    ----------
    library : Library
    goal : array_like, shape (n_dims,)
    system : str
    extrapolate : bool
        Outside the hull: project onto it and change the goal (else :class:`OutsideHullError`).
    scale : array_like, shape (n_dims,), optional
        Per-dimension length scales of the "nearness" cost (default 1).
    rollout : bool
        Also roll the combined primitive out (``dt``, from ``start``/``start_velocity``, default its own).
    duration : float or {"max", "min", "weighted"}
        Common duration when the chosen primitives' durations differ (each is retimed onto it first, see
        :func:`combine_parallel`; the named ones are rounded to a multiple of ``dt``); unused when they agree.
    dims : sequence of int, optional
        Dimensions the hull test and the weights use (default :func:`hull_dims`: x, y for ``uav2d``, x, y, z
        for ``quadrotor``, else all); the others are reached by a goal change of the combination.
    angles : sequence of int, optional
        Angle dimensions (radians) that wrap around (default :func:`hull_dims`: the heading of ``uav2d``).
    method : {"nearest", "simplex"}, optional
        The weights: nearest primitives first (NNLS), or the barycentric coordinates of the Delaunay simplex
        holding the goal (default :func:`default_method`: ``"simplex"`` for ``quadrotor``, else ``"nearest"``).

    Returns
    -------
    SynthesisResult
        Its :attr:`~SynthesisResult.dmp` is built on first access, :meth:`~SynthesisResult.maneuver` is the
        maneuver as RotorPy flies it.
    """
    # the checks, fast for what a warm library's caller passes (a float vector, a float step)
    gl: list[float] | None = None
    if type(goal) is np.ndarray and goal.ndim == 1 and goal.size and (goal.dtype is _F64 or goal.dtype == _F64):
        gl = goal.tolist()
        if not all(map(math.isfinite, gl)):
            gl = None
    g: FloatArray = goal if gl is not None else check_array(goal, "goal", ndim=1, min_size=1)  # type: ignore[assignment]
    if not (type(dt) is float and 0.0 < dt < math.inf):
        dt = check_positive(dt, "dt")
    meth = default_method(system) if method is None else method
    if meth not in METHODS:
        raise ValidationError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    if scale is None and dims is None and angles is None:  # a warm library's common case: all prepared
        fast = _warm_simplex(library, system, g, g.tolist() if gl is None else gl, meth)
        if fast is not None:
            return fast if not rollout else _rolled(fast, dt, start, start_velocity)
    if scale is None:
        s = _ones(g.size)
    else:
        s = check_array(scale, "scale", shape=g.shape)
        for i, si in enumerate(s):
            check_positive(si, f"scale[{i}]")
    default_dims, default_angles = hull_dims(system, g.size)
    hd = default_dims if dims is None else _check_dims(dims, "dims", g.size, default_dims, allow_empty=False)
    ang = default_angles if angles is None else _check_dims(angles, "angles", g.size, default_angles,
                                                            allow_empty=True)
    table = library.goal_table(system, n_dims=g.size)
    if not table.names:
        raise NotFoundError(f"system: no {g.size}-dimensional primitives of {system!r} in {library.path}")
    requested = g
    g = g.copy()
    if ang:
        low, high = table_bounds(table)
        for a in ang:  # the request's angles on the branch of the stored goals
            g[a] = _nearest_branch(float(g[a]), np.array([low[a], high[a]]))
    sel = _index_array(hd)
    gs, ss = g[sel], s[sel]
    # groups of mutually combinable primitives (same DMP parameters), the one with the nearest goal first;
    # an index over their goals (k-d trees, hull facets, triangulations), so a dense library is not scanned
    groups = goal_index(table, hd, ss).by_distance(gs)
    warm = warm_parts(table)
    alpha_c: FloatArray | None = None
    cand = np.zeros(0, dtype=np.intp)
    for group in groups:
        tri = group.triangulation() if meth == "simplex" and not ang else None
        if tri is not None:
            fast = _from_simplex(library, warm, group, tri, g, g.tolist(), gs.tolist(), hd, meth)
            if fast is not None:
                return fast if not rollout else _rolled(fast, dt, start, start_velocity)
        found = (_simplex_weights(group, gs) if meth == "simplex" else None) or _convex_weights(group, gs)
        if found is not None:
            cand, alpha_c = found
            break
    if alpha_c is None:  # none contains g: the largest group, nearest first
        largest = max(groups, key=lambda grp: grp.rows.size)
        cand = largest.rows[largest.nearest(gs, largest.rows.size)[0]]
    extrapolated = alpha_c is None
    if alpha_c is None:
        goals = table.goals[np.ix_(cand, sel)]
        names_c = tuple(table.names[i] for i in cand)
        alpha_p = _projection(goals, gs, ss)
        if not extrapolate:
            alpha_p = _on_face(goals, gs, ss, alpha_p)
            nearest = requested.copy()
            nearest[sel] = alpha_p @ goals
            raise _hull_error(requested, goals, names_c, system, len(groups) - 1, hd, nearest)
        alpha_c = alpha_p
        logger.info("synthesis: goal %s outside the hull; extrapolating from its projection", g.tolist())
    # a few weights: in Python lists, faster than array calls; by decreasing weight (stable for ties)
    weights, cand_list = alpha_c.tolist(), cand.tolist()
    used = sorted((i for i, v in enumerate(weights) if v > _DROP), key=weights.__getitem__, reverse=True)
    kept = [weights[i] for i in used]
    total = math.fsum(kept)
    alpha = np.array([v / total for v in kept] if len(used) < len(weights) or abs(total - 1.0) > 1e-15 else kept)
    row_list = [cand_list[i] for i in used]
    rows = np.array(row_list, dtype=np.intp)
    dmps = warm.dmps(library, row_list)
    tau: float | None = None
    d0 = dmps[0].duration
    if not all(d.duration == d0 for d in dmps):
        tau = common_duration(dmps, alpha, duration)
        if isinstance(duration, str):  # end on a sample of the rollout grid
            tau = max(1, round(tau / dt)) * dt
    combined_goal = alpha @ table.goals[rows]
    cg, gl = combined_goal.tolist(), g.tolist()
    residual = math.sqrt(math.fsum((cg[i] - gl[i]) ** 2 for i in hd))
    for a in ang:  # angles outside the hull test: the branch nearest the combination's
        if a not in hd:
            g[a] = _nearest_branch(float(requested[a]), combined_goal[a : a + 1])
    names, revisions = table.names, warm.revisions
    res = SynthesisResult(
        names=tuple(names[i] for i in row_list), revisions=tuple(revisions[i] for i in row_list),
        alpha=alpha, goal=g, combined_goal=combined_goal, residual=residual, extrapolated=extrapolated,
        n_candidates=int(cand.size), rollout=None, dims=hd, method=meth, parts=tuple(dmps), duration=tau,
        _warm=warm, _rows=rows,
    )
    return res if not rollout else _rolled(res, dt, start, start_velocity)


def _rolled(res: SynthesisResult, dt: float, start: ArrayLike | None, start_velocity: ArrayLike | None
            ) -> SynthesisResult:
    """``res`` with its rollout (set once, before anyone has seen the result: frozen for users)."""
    object.__setattr__(res, "rollout", res.dmp.rollout(dt, start=start, start_velocity=start_velocity))
    return res
