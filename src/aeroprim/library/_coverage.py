"""Coverage of a library: which part of its goal box synthesis can reach (inside a hull of stored goals).

:func:`synthesize` reaches a goal exactly when it lies in the convex hull of the goals of one group of
combinable primitives (same DMP parameters), over the dimensions of :func:`hull_dims` (x and y for ``uav2d``,
whose heading is reached by a goal change; every dimension otherwise). :func:`inside_hulls` answers that for
many points at once with a Delaunay triangulation per group (in the group's affine span: a flat set of goals
covers only its own plane); :func:`library_coverage` samples the box of the build's goals on a regular grid and
reports the fraction that is reachable, with the stored and failed goals for the plot.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_int

if TYPE_CHECKING:
    from aeroprim.library._library import Library

__all__ = ["CoverageReport", "inside_hull", "inside_hulls", "library_coverage"]

FloatArray = NDArray[np.float64]
_REL_TOL = 1e-9


def inside_hull(points: ArrayLike, queries: ArrayLike) -> NDArray[np.bool_]:
    """Whether each query lies in the convex hull of ``points``.

    Degenerate point sets are handled in their affine span (a query off the span is outside).

    Parameters
    ----------
    points : array_like, shape (n, d)
    queries : array_like, shape (m, d)

    Returns
    -------
    ndarray of bool, shape (m,)
    """
    p = check_array(points, "points", ndim=2)
    q = check_array(queries, "queries", ndim=2)
    out = np.zeros(q.shape[0], dtype=bool)
    if p.shape[0] == 0 or q.shape[0] == 0:
        return out
    scale = max(1.0, float(np.max(np.abs(p))))
    tol = _REL_TOL * scale * 1e3
    centre = p.mean(axis=0)
    _, s, vt = np.linalg.svd(p - centre, full_matrices=False)
    rank = int(np.sum(s > 1e-10 * max(float(s[0]) if s.size else 0.0, 1e-300)))
    if rank == 0:
        return np.all(np.abs(q - p[0]) <= tol, axis=1)
    basis = vt[:rank]
    pc, qc = (p - centre) @ basis.T, (q - centre) @ basis.T
    on_span = np.linalg.norm((q - centre) - qc @ basis, axis=1) <= tol
    if rank == 1:
        lo, hi = pc[:, 0].min(), pc[:, 0].max()
        return on_span & (qc[:, 0] >= lo - tol) & (qc[:, 0] <= hi + tol)
    from scipy.spatial import Delaunay

    tri = Delaunay(pc)
    return on_span & (tri.find_simplex(qc, tol=tol) >= 0)


def inside_hulls(goals: ArrayLike, signatures: tuple[str, ...], queries: ArrayLike) -> NDArray[np.bool_]:
    """Whether each query lies in the hull of at least one group of goals with equal ``signatures``.

    Parameters
    ----------
    goals : array_like, shape (n, d)
    signatures : tuple of str, length n
        Goals with equal signatures form a group (:attr:`GoalTable.signatures`: combinable primitives).
    queries : array_like, shape (m, d)

    Returns
    -------
    ndarray of bool, shape (m,)
    """
    g = check_array(goals, "goals", ndim=2)
    q = check_array(queries, "queries", ndim=2)
    sig = np.asarray(signatures, dtype=object)
    out = np.zeros(q.shape[0], dtype=bool)
    for s in dict.fromkeys(signatures):
        out |= inside_hull(g[sig == s], q)
    return out


@dataclass(frozen=True, eq=False)
class CoverageReport:
    """Which goals of a system's box the library reaches by synthesis.

    Attributes
    ----------
    system : str
    state_names : tuple of str
    low, high : ndarray, shape (n_dims,)
        The goal box: the bounds of the build's goals (stored and failed).
    stored_goals : ndarray, shape (n_stored, n_dims)
        Goals of the stored primitives.
    failed_goals : ndarray, shape (n_failed, n_dims)
    failed_kinds : tuple of str
        Why each failed.
    samples : ndarray, shape (resolution ** n_dims, n_dims)
        Regular grid over the box.
    reachable : ndarray of bool, shape (n_samples,)
        Inside the hull of a group of combinable stored primitives over :func:`hull_dims` (what
        :func:`synthesize` reaches without extrapolating).
    """

    system: str
    state_names: tuple[str, ...]
    low: FloatArray
    high: FloatArray
    stored_goals: FloatArray
    failed_goals: FloatArray
    failed_kinds: tuple[str, ...]
    samples: FloatArray
    reachable: NDArray[np.bool_]

    @property
    def fraction(self) -> float:
        """Share of the box's samples synthesis reaches."""
        return float(np.mean(self.reachable)) if self.reachable.size else 0.0

    @property
    def failures(self) -> dict[str, int]:
        """Failed goals by kind."""
        return dict(Counter(self.failed_kinds))

    def summary(self) -> dict[str, Any]:
        """JSON-ready numbers."""
        return {"system": self.system, "state_names": list(self.state_names), "box_low": self.low.tolist(),
                "box_high": self.high.tolist(), "n_stored": int(self.stored_goals.shape[0]),
                "n_failed": int(self.failed_goals.shape[0]), "failures": self.failures,
                "n_samples": int(self.samples.shape[0]), "reachable_fraction": self.fraction}


def library_coverage(library: Library, system: str, *, resolution: int = 9,
                     box: tuple[ArrayLike, ArrayLike] | None = None) -> CoverageReport:
    """Coverage of ``system``'s goal box by the library's stored primitives.

    Parameters
    ----------
    library : Library
    system : str
    resolution : int
        Samples per dimension of the regular test grid (>= 2).
    box : (array_like, array_like), optional
        ``(low, high)`` of the goal box; default the bounds of the build's goals and the stored goals.

    Returns
    -------
    CoverageReport
    """
    from aeroprim._errors import NotFoundError
    from aeroprim.library._build_store import read_tasks
    from aeroprim.library._synthesis import hull_dims

    resolution = check_int(resolution, "resolution", minimum=2, maximum=200)
    table = library.goal_table(system)
    tasks = read_tasks(library.conn, system)
    failed = [t for t in tasks if t.status == "failed"]
    d = table.goals.shape[1] if table.names else (len(tasks[0].goal) if tasks else 0)
    if d == 0:
        raise NotFoundError(f"system: no primitives or build tasks of {system!r} in {library.path}")
    failed_goals = np.array([t.goal for t in failed if len(t.goal) == d], dtype=np.float64).reshape(-1, d)
    every = np.vstack([table.goals, failed_goals])
    if box is None:
        low, high = every.min(axis=0), every.max(axis=0)
    else:
        low = check_array(box[0], "box[0]", shape=(d,))
        high = check_array(box[1], "box[1]", shape=(d,))
    axes = [np.linspace(lo, hi, resolution) if hi > lo else np.array([lo]) for lo, hi in zip(low, high, strict=True)]
    samples = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, d)
    dims = list(hull_dims(system, d)[0])  # what synthesis tests (x, y for uav2d: the heading by goal change)
    reachable = inside_hulls(table.goals[:, dims], table.signatures, samples[:, dims])
    names = next((t.details.get("state_names") for t in tasks if t.details.get("state_names")), None)
    if names is None and table.names:
        names = list(library.get(table.names[0]).dmp.state_names)
    state_names = tuple(names) if names and len(names) == d else tuple(f"q{i}" for i in range(d))
    return CoverageReport(system=system, state_names=state_names, low=low, high=high,
                          stored_goals=table.goals, failed_goals=failed_goals,
                          failed_kinds=tuple(str(t.kind) for t in failed if len(t.goal) == d),
                          samples=samples, reachable=reachable)
