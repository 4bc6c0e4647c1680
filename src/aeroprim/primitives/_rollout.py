"""Exact, batched DMP rollouts: one matrix product for any number of weight sets, goals and starts."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, DTypeLike, NDArray

from aeroprim._checks import check_array, check_increasing, check_int, check_positive
from aeroprim._errors import ShapeError, ValidationError
from aeroprim._threads import n_cores, parallel_blocks, parallel_ranges, single_threaded_blas
from aeroprim.primitives._dmp import DMP
from aeroprim.primitives._operator import operator_nbytes, rollout_operator
from aeroprim.systems import Trajectories

__all__ = ["Rollout", "iter_rollouts", "rollout_batch", "rollout_buffer"]

FloatArray = NDArray[np.float64]
_MAX_STEPS = 10_000_000
_MAX_BYTES = 1_600_000_000  # per call: the output it allocates, and the operator it builds
_BLAS_ONE_THREAD_MNK = 65536 * 4  # OpenBLAS multiplies m n k <= this on one thread (interface/gemm.c)
_PARALLEL_FLOPS = 5e7  # products smaller than this run on the calling thread alone
_BLOCK_BYTES = 16 * 2**20  # output bytes per column block at most (outputs of few time steps only)
_COL_BLOCKS = 16  # column blocks at least (as many whatever the threads: float32 results differ between splits)
_MIN_ROWS = 64  # output rows (time steps x outputs) per block at least: a block of rows reads every parameter
# column, which BLAS packs again for each block (0.18 ms for 1,000 rollouts, 0.8 % of their product)
_F64_GRAIN = 16  # float64 row blocks start at multiples of this: OpenBLAS's dgemm then computes every row as one
# product does, bit for bit (any even boundary did, 2026-12-22), so the result does not depend on the split
_F32_TILE = 128  # float32 large products run as fixed tiles of this many rows, one BLAS call each: sgemm's rows
# differ in the last bit between any two splits, so the tiles are the same whatever the threads (1,000 rollouts
# on one thread: +1.8 % CPU against one product; 10,000: -2 %)


@dataclass(frozen=True, eq=False, kw_only=True)
class Rollout(Trajectories):
    """A DMP rollout with the internals that the paper's Figure 7 shows (a :class:`Trajectories`).

    Attributes
    ----------
    t : ndarray, shape (n_steps,)
        Times from the start, s.
    y, yd, ydd : ndarray, shape (n_steps, n_dims) or (n_rollouts, n_steps, n_dims)
        Position, velocity, acceleration. ``yd``/``ydd`` are None for a batch asked without derivatives.
    forcing : ndarray or None, same shape as ``y``
        The forcing term ``f`` (including the spatial scale).
    phase : ndarray, shape (n_steps,)
    basis : ndarray, shape (n_steps, n_basis)
        Normalized basis activations ``psi_i / sum_j psi_j``.
    goal, start : ndarray, shape (n_dims,) or (n_rollouts, n_dims)
    names, units : tuple of str
        The primitive's state names and units.
    """

    forcing: FloatArray | None
    phase: FloatArray
    basis: FloatArray
    goal: FloatArray
    start: FloatArray

    def single(self) -> Rollout:
        """The first rollout of a batch, as arrays of shape (n_steps, n_dims)."""
        if self.y.ndim == 2:
            return self

        def first(a: FloatArray | None) -> FloatArray | None:
            return None if a is None else a[0]

        y = self.y[0]
        return replace(self, y=y, yd=first(self.yd), ydd=first(self.ydd), forcing=first(self.forcing),
                       goal=self.goal[0], start=self.start[0])


def _batch_arg(value: ArrayLike | None, default: FloatArray, name: str, trailing: tuple[int, ...]) -> FloatArray:
    arr = default if value is None else check_array(value, name)
    if arr.shape == trailing:
        return arr[None]
    if arr.ndim == len(trailing) + 1 and arr.shape[1:] == trailing:
        return arr
    want = ", ".join(str(s) for s in trailing)
    raise ShapeError(f"{name}: expected shape ({want}) or (n_rollouts, {want}), got {arr.shape}")


def _grid(dt: float, t: ArrayLike | None, t_end: float | None, tau: float) -> dict[str, Any]:
    """Keyword arguments of :func:`rollout_operator` for explicit times ``t`` or a uniform grid to ``t_end``."""
    if t is not None:
        tt = check_increasing(t, "t", min_size=1) if np.size(t) > 1 else check_array(t, "t", shape=(1,))
        if tt[0] != 0.0:
            raise ValidationError(f"t: expected times from the start of the movement (t[0] = 0), got t[0] = {tt[0]}")
        return {"t": tt}
    dt = check_positive(dt, "dt")
    end = tau if t_end is None else check_positive(t_end, "t_end", allow_zero=True)
    n_steps = round(end / dt) + 1
    if n_steps > _MAX_STEPS:
        raise ValidationError(f"dt: {dt} gives {n_steps} steps over {end} s; at most {_MAX_STEPS} are allowed")
    return {"dt": dt, "n_steps": n_steps}


def _n_outputs(derivatives: bool, forcing: bool) -> int:
    return 1 if not derivatives else (4 if forcing else 3)


def _check_dtype(dtype: DTypeLike | None, out: NDArray[Any] | None) -> np.dtype[Any]:
    if dtype is None:
        return np.dtype(np.float64) if out is None else np.dtype(out.dtype)
    try:
        dt = np.dtype(dtype)
    except TypeError as exc:
        raise ValidationError(f"dtype: expected float64 or float32, got {dtype!r}") from exc
    if dt not in (np.dtype(np.float64), np.dtype(np.float32)):
        raise ValidationError(f"dtype: expected float64 or float32, got {dt}")
    return dt


def _check_out(out: Any, n_out: int, n_roll: int, n: int, n_dims: int, dtype: np.dtype[Any]) -> NDArray[Any]:
    """The caller's buffer as the (n_out * n, n_roll * n_dims) matrix the product writes into."""
    want = (n_roll, n, n_dims) if n_out == 1 else (n_out, n_roll, n, n_dims)
    if not isinstance(out, np.ndarray):
        raise ValidationError(f"out: expected a numpy array of shape {want}, got {type(out).__name__}")
    if out.shape != want:
        raise ShapeError(f"out: expected shape {want} (n_outputs = {n_out}), got {out.shape}")
    if out.dtype != dtype:
        raise ValidationError(f"out: expected dtype {dtype} (the dtype asked for), got {out.dtype}")
    if not out.flags.writeable:
        raise ValidationError("out: expected a writable array, got a read-only one")
    flat = np.swapaxes(out, -3, -2)
    if not flat.flags.c_contiguous:
        raise ValidationError(
            "out: expected the time-major layout of rollout_buffer() (or the y of an earlier rollout_batch), "
            "got another memory layout"
        )
    return flat.reshape(n_out * n, n_roll * n_dims)


def rollout_buffer(n_rollouts: int, n_steps: int, n_dims: int, *, n_outputs: int = 1,
                   dtype: DTypeLike = np.float64) -> NDArray[Any]:
    """An empty buffer for ``rollout_batch(..., out=...)``, laid out as the product writes it.

    Parameters
    ----------
    n_rollouts, n_steps, n_dims : int
    n_outputs : int
        1 (positions, ``derivatives=False``), 3 (y, yd, ydd) or 4 (and the forcing term).
    dtype : float64 or float32

    Returns
    -------
    ndarray, shape (n_rollouts, n_steps, n_dims), or (n_outputs, n_rollouts, n_steps, n_dims)
        Time-major in memory (a view with the first two (or middle two) axes swapped).
    """
    r = check_int(n_rollouts, "n_rollouts", minimum=1)
    n = check_int(n_steps, "n_steps", minimum=1)
    d = check_int(n_dims, "n_dims", minimum=1)
    k = check_int(n_outputs, "n_outputs", minimum=1)
    if k not in (1, 3, 4):
        raise ValidationError(f"n_outputs: expected 1, 3 or 4, got {k}")
    dt = _check_dtype(dtype, None)
    buf = np.empty((k, n, r, d), dtype=dt)
    view = np.swapaxes(buf, 1, 2)
    return view[0] if k == 1 else view


class _Rows:
    """The product's right-hand side, one row per (rollout, dimension): ``[s w, y0 - g, z0, g]``.

    Filled in the product's dtype (float32 rows are rounded once from the float64 values, never built in
    float64 and copied) and block by block, by the thread that multiplies the block, while its rows are in cache.

    Parameters
    ----------
    w : ndarray, shape (1 or R, D, n_basis)
    scale, start, goal : ndarray, shape (R, D)
        Spatial scale, start and goal of every rollout.
    z0 : ndarray, shape (1 or R, D)
        ``tau`` times the start velocity.
    dtype : float64 or float32
    """

    def __init__(self, w: FloatArray, scale: FloatArray, start: FloatArray, goal: FloatArray, z0: FloatArray,
                 dtype: np.dtype[Any]) -> None:
        self.w, self.scale, self.start, self.goal, self.z0 = w, scale, start, goal, z0
        n_roll, n_dims = scale.shape
        self.n_roll, self.n_dims, self.n_basis = n_roll, n_dims, w.shape[2]
        self.rows = np.empty((n_roll, n_dims, self.n_basis + 3), dtype=dtype)

    def columns(self, i: int, j: int) -> NDArray[Any]:
        """Rollouts ``[i, j)`` filled, as the (n_basis + 3, (j - i) D) matrix the product reads (a transposed view)."""
        b, rows = self.n_basis, self.rows[i:j]

        def part(a: FloatArray) -> FloatArray:
            return a if a.shape[0] == 1 else a[i:j]

        np.multiply(part(self.w), self.scale[i:j, :, None], out=rows[:, :, :b])
        np.subtract(self.start[i:j], self.goal[i:j], out=rows[:, :, b])
        rows[:, :, b + 1] = part(self.z0)
        rows[:, :, b + 2] = self.goal[i:j]
        cols = rows.reshape((j - i) * self.n_dims, b + 3).T
        if cols.shape[1] < 64:  # a few columns: BLAS is twice as fast on a row-major copy (cheap at this size)
            cols = np.ascontiguousarray(cols)
        return cols


def _product(stacked: NDArray[Any], rows: _Rows, flat: NDArray[Any]) -> None:
    """``flat = stacked @ rows``, in blocks over the cores when the product is large.

    A large product fills every parameter column first, then splits the output by rows (time steps): each block
    writes whole rows of the output, contiguous memory. Threads on disjoint CPUs take row ranges sized by their
    measured speed (:func:`aeroprim._threads.parallel_ranges`, about five ranges on a quiet machine), so a core
    that another process holds slows the ranges it happens to run, not the whole product. An output of few rows
    (time steps) is split by columns (rollouts) instead, in as many blocks whatever the threads, each block
    filling its own parameter columns.

    The result does not depend on the threads, bit for bit: float64 ranges start at multiples of
    :data:`_F64_GRAIN` rows, where OpenBLAS's dgemm gives every row the bits of one product, and float32 runs in
    fixed tiles of :data:`_F32_TILE` rows (one BLAS call each, on any number of threads), as sgemm's rows differ
    in the last bit between any two splits.
    """
    n_roll, d = rows.n_roll, rows.n_dims
    flops = 2.0 * stacked.shape[0] * stacked.shape[1] * n_roll * d
    large = flops >= _PARALLEL_FLOPS
    workers = n_cores() if large else 1
    if large and flat.shape[0] >= 2 * _MIN_ROWS:
        cols = rows.columns(0, n_roll)
        f32 = flat.dtype == np.float32
        tile = _F32_TILE if f32 else flat.shape[0]

        def row_block(rr: tuple[int, int]) -> None:
            for r in range(rr[0], rr[1], tile):
                e = min(r + tile, rr[1])
                np.matmul(stacked[r:e], cols, out=flat[r:e])

        grain = tile if f32 else _F64_GRAIN
        with single_threaded_blas():
            parallel_ranges(row_block, flat.shape[0], workers=workers, min_size=max(_MIN_ROWS, grain), grain=grain)
        return
    if not large:
        if stacked.shape[0] * stacked.shape[1] * n_roll * d <= _BLAS_ONE_THREAD_MNK:
            np.matmul(stacked, rows.columns(0, n_roll), out=flat)  # BLAS runs this on one thread anyway
        else:
            with single_threaded_blas():
                np.matmul(stacked, rows.columns(0, n_roll), out=flat)
        return
    n_blocks = max(_COL_BLOCKS, -(-flat.nbytes // _BLOCK_BYTES))  # not the threads': the same blocks on any number
    step = max(-(-64 // d), -(-n_roll // n_blocks))

    def col_block(i: int) -> None:
        j = min(i + step, n_roll)
        np.matmul(stacked, rows.columns(i, j), out=flat[:, i * d:j * d])

    with single_threaded_blas():
        parallel_blocks(col_block, range(0, n_roll, step), workers=workers)


def rollout_batch(
    dmp: DMP,
    *,
    weights: ArrayLike | None = None,
    goals: ArrayLike | None = None,
    starts: ArrayLike | None = None,
    start_velocities: ArrayLike | None = None,
    dt: float = 0.01,
    t: ArrayLike | None = None,
    t_end: float | None = None,
    duration: float | None = None,
    derivatives: bool = True,
    forcing: bool = False,
    out: NDArray[Any] | None = None,
    dtype: DTypeLike | None = None,
) -> Rollout:
    """Roll out many variants of one primitive at once, exactly (no loop over time steps).

    Parameters
    ----------
    dmp : DMP
    weights : array_like, shape (n_rollouts, n_dims, n_basis) or (n_dims, n_basis), optional
    goals, starts, start_velocities : array_like, shape (n_rollouts, n_dims) or (n_dims,), optional
        Default to the primitive's goal and start, and zero velocity. Batched arguments must agree on
        ``n_rollouts``; single ones are shared by every rollout.
    dt : float
        Step of the uniform output grid, s (ignored when ``t`` is given).
    t : array_like, shape (n_steps,), optional
        Output times from 0, strictly increasing, not necessarily uniform.
    t_end : float, optional
        End of the uniform grid, s; defaults to the duration.
    duration : float, optional
        Temporal scaling: a new ``tau`` (the movement runs faster or slower), s.
    derivatives : bool
        Also compute ``yd`` and ``ydd`` (three times the work of positions alone).
    forcing : bool
        Also return the forcing term ``f`` (with ``derivatives``).
    out : ndarray, optional
        A buffer to write the result into instead of new memory (rewriting pages already touched is faster
        than writing fresh ones): from :func:`rollout_buffer`, or the ``y`` of an earlier positions-only call of
        the same size. Shape (n_rollouts, n_steps, n_dims) for positions only, else
        (n_outputs, n_rollouts, n_steps, n_dims) with n_outputs 3 (y, yd, ydd) or 4 (and f).
    dtype : float64 or float32, optional
        Precision of the product and of the outputs (default: ``out``'s, else float64). In float32 every value
        differs from float64 by at most ``(n_basis + 5) * 2**-24`` times the sum of the absolute values of
        its terms (rounding of the operator, of the parameters and of the ``n_basis + 3`` products and sums);
        for typical primitives about 1e-7 to 1e-6 of the trajectory's scale.

    Returns
    -------
    Rollout
        Arrays of shape (n_rollouts, n_steps, n_dims), time-major in memory (views of one buffer, or of ``out``).
        ``t``, ``phase``, ``basis``, ``goal`` and ``start`` stay float64.

    Notes
    -----
    The product runs on one BLAS thread per core in use (:mod:`aeroprim._threads`): a large batch is split into
    blocks of time steps (of rollouts, when there are few steps) that threads on disjoint CPUs take one at a time,
    so another process holding a core slows the blocks run there rather than stalling all.
    """
    tau = dmp.duration if duration is None else check_positive(duration, "duration")
    n_dims, n_basis = dmp.n_dims, dmp.n_basis
    w = _batch_arg(weights, np.asarray(dmp.weights), "weights", (n_dims, n_basis))
    g = _batch_arg(goals, np.asarray(dmp.goal), "goals", (n_dims,))
    y0 = _batch_arg(starts, np.asarray(dmp.start), "starts", (n_dims,))
    v0 = _batch_arg(start_velocities, np.zeros(n_dims), "start_velocities", (n_dims,))
    sizes = {a.shape[0] for a in (w, g, y0, v0)} - {1}
    if len(sizes) > 1:
        raise ShapeError(f"weights, goals, starts, start_velocities: n_rollouts disagree ({sorted(sizes)})")
    n_roll = sizes.pop() if sizes else 1
    fdtype = _check_dtype(dtype, out)
    grid = _grid(dt, t, t_end, tau)
    n = int(grid["n_steps"]) if "n_steps" in grid else int(grid["t"].size)
    n_out = _n_outputs(derivatives, forcing)
    values = n_out * n * n_roll * n_dims
    if out is None and values * fdtype.itemsize > _MAX_BYTES:
        raise ValidationError(
            f"dt, n_rollouts: {n_roll} rollout(s) x {n} steps x {n_dims} dims x {n_out} outputs would need "
            f"{values * fdtype.itemsize / 1e9:.1f} GB; at most {_MAX_BYTES / 1e9:.1f} GB per call "
            "(use a larger dt, fewer rollouts per call (iter_rollouts), derivatives=False or dtype=float32)"
        )
    flat = None if out is None else _check_out(out, n_out, n_roll, n, n_dims, fdtype)
    if operator_nbytes(n, dmp.params) > _MAX_BYTES:
        raise ValidationError(
            f"dt: a grid of {n} steps with {n_basis} basis functions needs "
            f"{operator_nbytes(n, dmp.params) / 1e9:.1f} GB for its rollout operator; at most "
            f"{_MAX_BYTES / 1e9:.1f} GB (use a larger dt)"
        )
    op = rollout_operator(tau, dmp.params, **grid)

    def full(a: FloatArray) -> FloatArray:  # (1 or R, ...) -> (R, ...); no copy when already full
        return a if a.shape[0] == n_roll else np.broadcast_to(a, (n_roll, *a.shape[1:]))

    g, y0 = full(g), full(y0)
    if flat is None:
        flat = np.empty((n_out * n, n_roll * n_dims), dtype=fdtype)
    rows = _Rows(w, dmp.spatial_scale(y0, g), y0, g, v0 * tau, fdtype)
    _product(op.stacked_as(fdtype)[: n_out * n], rows, flat)  # final values, no further arithmetic

    def part(i: int) -> NDArray[Any]:
        return np.swapaxes(flat[i * n:(i + 1) * n].reshape(n, n_roll, n_dims), 0, 1)

    return Rollout(t=op.t, y=part(0), yd=part(1) if derivatives else None, ydd=part(2) if derivatives else None,
                   forcing=part(3) if n_out == 4 else None, phase=op.feats.phase, basis=op.feats.basis,
                   goal=np.array(g), start=np.array(y0), names=dmp.state_names, units=dmp.units)


def _n_batched(value: Any, trailing: int) -> int | None:
    if value is None:
        return None
    shape = np.shape(value)
    return int(shape[0]) if len(shape) == trailing + 1 else None


def iter_rollouts(
    dmp: DMP,
    *,
    chunk: int = 1000,
    weights: ArrayLike | None = None,
    goals: ArrayLike | None = None,
    starts: ArrayLike | None = None,
    start_velocities: ArrayLike | None = None,
    **kwargs: Any,
) -> Iterator[tuple[int, Rollout]]:
    """Stream a batch too large for memory: rollouts ``[i, i + chunk)`` one chunk at a time, in one buffer.

    The batched arguments are sliced per chunk before anything is read from them, so they may be memory maps
    (``numpy.load(..., mmap_mode="r")``) larger than memory; memory use is one chunk's output and parameters.

    Parameters
    ----------
    dmp : DMP
    chunk : int
        Rollouts per chunk.
    weights, goals, starts, start_velocities : array_like, optional
        As for :func:`rollout_batch`; batched ones must agree on ``n_rollouts``.
    **kwargs
        Any other argument of :func:`rollout_batch` (``dt``, ``t``, ``derivatives``, ``dtype``, ...; not ``out``).

    Yields
    ------
    start : int
        Index of the chunk's first rollout.
    rollout : Rollout
        Arrays of shape (chunk or fewer, n_steps, n_dims). They live in a buffer that the next chunk
        overwrites: copy what must outlive the iteration step.
    """
    chunk = check_int(chunk, "chunk", minimum=1)
    if "out" in kwargs:
        raise ValidationError("out: iter_rollouts keeps its own buffer per chunk; pass out to rollout_batch")
    batched = {"weights": (weights, 2), "goals": (goals, 1), "starts": (starts, 1),
               "start_velocities": (start_velocities, 1)}
    sizes = {k: n for k, (v, d) in batched.items() if (n := _n_batched(v, d)) is not None}
    if len(set(sizes.values())) > 1:
        raise ShapeError(f"{', '.join(sizes)}: n_rollouts disagree ({sorted(set(sizes.values()))})")
    total = next(iter(sizes.values())) if sizes else 1
    buf: NDArray[Any] | None = None
    for i in range(0, total, chunk):
        j = min(i + chunk, total)
        args: dict[str, Any] = {k: (v[i:j] if k in sizes else v) for k, (v, _) in batched.items()}  # type: ignore[index]
        res = rollout_batch(dmp, **args, **kwargs, out=buf if j - i == chunk else None)
        if buf is None and j < total:  # more full chunks follow: one buffer for all of them
            n_out = sum(a is not None for a in (res.y, res.yd, res.ydd, res.forcing))
            buf = rollout_buffer(chunk, res.n_steps, dmp.n_dims, n_outputs=n_out, dtype=res.y.dtype)
        yield i, res
