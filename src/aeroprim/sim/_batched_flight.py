"""Many RotorPy flights at once, each as :func:`fly` would have flown it alone.

:func:`fly_many` flies a list of :class:`FlightJob` (a trajectory, its wind draw, initial offset and length)
and returns one :class:`Flight` per job. Every backend tabulates the flat outputs and the winds at the
simulator's own times (the same float sums RotorPy's loop makes), from the same trajectory objects and the
same seeded gust draws as :func:`fly`, and stops each drone by :func:`fly`'s exit test (RotorPy's
hover-at-the-end, 2 cm, 3 cm/s, 0.02 rad, after the maneuver's end; or over speed / spin; or ``t_final``).

- ``backend="numpy"`` (``auto``'s choice): RotorPy's loop over every drone at once, on RotorPy's equations
  vectorized in numpy (:class:`aeroprim.sim._batched_engine.BatchedQuadrotor`, RK4 in one step of ``dt``).
  Needs nothing beyond RotorPy's own dependencies.
- ``backend="torch"``: RotorPy's own ``simulate_batch`` (``BatchedMultirotor`` with torchdiffeq's ``dopri5``,
  ``BatchedSE3Control``), in float64 (torch's default dtype is set for the batch, then restored). Needs
  ``torch``, ``torchdiffeq`` and ``roma``, which the main environment does not install (CPU torch from PyPI
  is a multi-GB download). On this 2-core CPU each torch step costs tens of milliseconds whatever the batch
  (small-tensor overhead in ``dopri5``'s 6-14 evaluations), so it is slower than ``numpy`` by 10x or more.
- ``backend="pool"``: :func:`fly` per job in ``workers`` processes (``workers=1``: in this process).

All three agree with :func:`fly` to well under a millimetre in flown position (``tests/sim/test_batched_flight.py``
states the tolerances); the integrators differ (scipy's adaptive ``RK45`` one drone at a time in :func:`fly`).
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_choice, check_int, check_positive
from aeroprim._errors import ValidationError
from aeroprim.sim._flight import Flight, _wind_profile, fly
from aeroprim.sim._wind import WindSpec
from aeroprim.systems import QuadrotorParams, quadrotor_params

__all__ = ["FLIGHT_BACKENDS", "FlightJob", "FlownPositions", "batched_backend_available", "fly_many", "fly_positions"]

log = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]
FLIGHT_BACKENDS = ("auto", "numpy", "torch", "pool")


@dataclass(frozen=True, eq=False)
class FlightJob:
    """One flight for :func:`fly_many`: the arguments :func:`fly` takes for it.

    Attributes
    ----------
    trajectory : object with ``update(t) -> dict``
        Jobs may share one trajectory object (tabulated once).
    t_final : float
        Longest flight (s).
    maneuver_end : float
        End of the maneuver (s); the exit test starts there.
    wind : WindSpec or None
    seed : int or None
        Of the Dryden gusts.
    start_offset : array_like, shape (6,) or (3,), optional
        Initial position (m)[, velocity (m/s)] off the trajectory's start.
    """

    trajectory: Any
    t_final: float
    maneuver_end: float
    wind: WindSpec | None = None
    seed: int | None = None
    start_offset: Any = None


@dataclass(frozen=True, eq=False)
class FlownPositions:
    """The flown and commanded positions of a batch of flights, without the rest of :class:`Flight`.

    Attributes
    ----------
    t : ndarray, shape (N,)
        The loop's times (s), up to the longest flight.
    position, reference : ndarray, shape (B, N, 3)
        Flown and commanded (m); each flight padded after its end with its last sample.
    steps : ndarray of int, shape (B,)
        Samples each flight has (the rest is padding).
    exit_status : tuple of str
        As :attr:`Flight.exit_status`.
    """

    t: FloatArray
    position: FloatArray
    reference: FloatArray
    steps: NDArray[np.intp]
    exit_status: tuple[str, ...]


def batched_backend_available() -> bool:
    """Whether RotorPy's batched simulator can run here (torch, torchdiffeq and roma importable)."""
    try:
        import roma  # noqa: F401
        import torch  # noqa: F401
        import torchdiffeq  # noqa: F401
    except ImportError:
        return False
    return True


def _chunks(fn: Any, jobs: list[FlightJob], params: QuadrotorParams | str, dt: float, size: int) -> list[Flight]:
    out: list[Flight] = []
    for i in range(0, len(jobs), size):
        out.extend(fn(jobs[i:i + size], params, dt))
    return out


def _fly_job(params: QuadrotorParams | str, dt: float, job: FlightJob) -> Flight:
    return fly(job.trajectory, params, wind=job.wind, dt=dt, t_final=job.t_final, maneuver_end=job.maneuver_end,
               rng=job.seed, start_offset=job.start_offset)


def fly_many(jobs: Sequence[FlightJob], params: QuadrotorParams | str = "crazyflie", *, dt: float = 0.01,
             backend: str = "auto", workers: int | None = None, batch_size: int = 256) -> list[Flight]:
    """Fly every job in RotorPy; see the module docstring.

    Parameters
    ----------
    jobs : sequence of FlightJob
    params : QuadrotorParams or str
        One vehicle for all.
    dt : float
        Simulator step (s).
    backend : {"auto", "torch", "pool"}
    workers : int, optional
        Processes of the ``pool`` backend (default: ``os.cpu_count()``; 1 flies in this process).
    batch_size : int
        Most drones in one batch of the ``torch`` backend.

    Returns
    -------
    list of Flight
        In the order of ``jobs``.
    """
    check_choice(backend, "backend", FLIGHT_BACKENDS)
    dt = check_positive(dt, "dt")
    batch_size = check_int(batch_size, "batch_size", minimum=1)
    jobs = list(jobs)
    for j in jobs:
        if not isinstance(j, FlightJob):
            raise ValidationError(f"jobs: expected FlightJob, got {type(j).__name__}")
    if not jobs:
        return []
    if backend == "auto":
        backend = "numpy"
    if backend == "torch":
        if not batched_backend_available():
            raise ValidationError("backend: 'torch' needs torch, torchdiffeq and roma (pip install torch "
                                  "torchdiffeq roma), which are not importable here; use 'pool'")
        return _chunks(_fly_torch, jobs, params, dt, batch_size)
    if backend == "numpy":
        return _chunks(_fly_numpy, jobs, params, dt, batch_size)
    n = check_int(workers if workers is not None else (os.cpu_count() or 1), "workers", minimum=1)
    if n == 1 or len(jobs) == 1:
        return [_fly_job(params, dt, j) for j in jobs]
    with ProcessPoolExecutor(min(n, len(jobs))) as pool:
        return list(pool.map(_fly_job, [params] * len(jobs), [dt] * len(jobs), jobs))


def fly_positions(jobs: Sequence[FlightJob], params: QuadrotorParams | str = "crazyflie", *, dt: float = 0.01,
                  backend: str = "auto", workers: int | None = None, batch_size: int = 2048) -> FlownPositions:
    """:func:`fly_many`, keeping only the positions (a batch of 2,048 twenty-second flights keeps 0.1 GB, not 1 GB).

    The ``numpy`` backend records only positions; the others fly whole flights and pack their positions.

    Parameters
    ----------
    jobs : sequence of FlightJob
    params : QuadrotorParams or str
        One vehicle for all.
    dt : float
        Simulator step (s).
    backend : {"auto", "numpy", "torch", "pool"}
    workers : int, optional
        Processes: of the ``pool`` backend; of the ``numpy`` backend, each flying whole batches (default 1: in
        this process). A flight does not depend on its batch, so the result is the same for any ``workers``.
    batch_size : int
        Most flights in one batch (bounds the memory of a batch).

    Returns
    -------
    FlownPositions
        Flown and commanded positions of every flight, in the order of ``jobs``.
    """
    check_choice(backend, "backend", FLIGHT_BACKENDS)
    dt = check_positive(dt, "dt")
    batch_size = check_int(batch_size, "batch_size", minimum=1)
    jobs = list(jobs)
    if not jobs:
        raise ValidationError("jobs: expected at least one flight")
    chunks = [jobs[i:i + batch_size] for i in range(0, len(jobs), batch_size)]
    if backend not in ("auto", "numpy"):
        return _concat([_pack(fly_many(c, params, dt=dt, backend=backend, workers=workers), dt) for c in chunks])
    for j in jobs:
        if not isinstance(j, FlightJob):
            raise ValidationError(f"jobs: expected FlightJob, got {type(j).__name__}")
    n = 1 if workers is None else check_int(workers, "workers", minimum=1)
    if n == 1 or len(chunks) == 1:
        return _concat([_fly_numpy(c, params, dt, positions_only=True) for c in chunks])
    with ProcessPoolExecutor(min(n, len(chunks))) as pool:  # each batch pickled with its trajectories
        return _concat(list(pool.map(_fly_numpy_positions, chunks, [params] * len(chunks), [dt] * len(chunks))))


def _fly_numpy_positions(jobs: list[FlightJob], params: QuadrotorParams | str, dt: float) -> FlownPositions:
    """One batch of :func:`fly_positions` (numpy backend), in a worker process."""
    out: FlownPositions = _fly_numpy(jobs, params, dt, positions_only=True)
    return out


def _pack(flights: list[Flight], dt: float) -> FlownPositions:
    m = max(f.t.size for f in flights)
    pad = lambda a: np.concatenate([a, np.repeat(a[-1:], m - a.shape[0], axis=0)])  # noqa: E731
    longest = max(flights, key=lambda f: f.t.size)
    return FlownPositions(t=longest.t.copy(), position=np.stack([pad(f.position) for f in flights]),
                          reference=np.stack([pad(f.reference) for f in flights]),
                          steps=np.array([f.t.size for f in flights], dtype=np.intp),
                          exit_status=tuple(f.exit_status for f in flights))


def _concat(parts: list[FlownPositions]) -> FlownPositions:
    if len(parts) == 1:
        return parts[0]
    m = max(p.t.size for p in parts)
    t = max(parts, key=lambda p: p.t.size).t

    def pad(a: FloatArray) -> FloatArray:
        return np.concatenate([a, np.repeat(a[:, -1:], m - a.shape[1], axis=1)], axis=1)

    return FlownPositions(t=t, position=np.concatenate([pad(p.position) for p in parts]),
                          reference=np.concatenate([pad(p.reference) for p in parts]),
                          steps=np.concatenate([p.steps for p in parts]),
                          exit_status=tuple(s for p in parts for s in p.exit_status))


@contextlib.contextmanager
def _float64() -> Iterator[None]:
    import torch

    old = torch.get_default_dtype()
    torch.set_default_dtype(torch.float64)
    try:
        yield
    finally:
        torch.set_default_dtype(old)


_FLAT_KEYS = ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")
_YAW_KEYS = ("yaw", "yaw_dot", "yaw_ddot")


class _TabulatedTrajectories:
    """RotorPy's batched-trajectory interface over tables of every drone's flat outputs at the loop's times."""

    def __init__(self, tables: dict[str, Any], index: NDArray[np.intp], dt: float, final: dict[str, Any]) -> None:
        self._tables = tables  # key -> tensor (U, N, ...) of the unique trajectories
        self._index = index
        self._dt = dt
        self._final = final  # key -> tensor (B, ...), the flat outputs at t = inf
        self._n = next(iter(tables.values())).shape[1]

    def update(self, t: Any) -> dict[str, Any]:
        t0 = float(np.asarray(t).ravel()[0])
        if not math.isfinite(t0):
            return self._final
        k = min(max(round(t0 / self._dt), 0), self._n - 1)
        return {key: tab[self._index, k] for key, tab in self._tables.items()}


class _TabulatedWind:
    """RotorPy's batched-wind interface over a table (B, N, 3) of every drone's wind at the loop's times."""

    def __init__(self, table: Any, dt: float) -> None:
        self._table = table
        self._dt = dt

    def update(self, t: Any, position: Any) -> Any:
        k = min(max(round(float(np.asarray(t).ravel()[0]) / self._dt), 0), self._table.shape[1] - 1)
        return self._table[:, k].clone()


class _NoIMU:
    def measurement(self, *args: Any, **kwargs: Any) -> dict[str, Any]:
        return {}


def _tabulate(trajectory: Any, times: FloatArray) -> dict[str, FloatArray]:
    """``trajectory.update(t)`` at every time of ``times`` (N,), the same numbers: (N, 3) for the position keys
    (``x`` ... ``x_ddddot``), (N,) for ``yaw``, ``yaw_dot``, ``yaw_ddot``.

    At once where it can be: a trajectory's own ``table(times)`` (e.g. aeroprim's
    :class:`~aeroprim.planning.SampledTrajectory`), RotorPy's ``MinSnap`` by its polynomials evaluated as its
    ``update`` evaluates them (the same segment, Horner's rule as ``np.polyval``: the same floating-point
    operations, elementwise); any other trajectory one ``update`` a time.
    """
    t = np.asarray(times, dtype=np.float64)
    own = getattr(trajectory, "table", None)
    if callable(own):
        return dict(own(t))
    if type(trajectory).__name__ == "MinSnap" and type(trajectory).__module__ == "rotorpy.trajectories.minsnap" \
            and not trajectory.null:
        return _minsnap_table(trajectory, t)
    out = {k: np.zeros((t.size, 3)) for k in _FLAT_KEYS} | {k: np.zeros(t.size) for k in _YAW_KEYS}
    for k, tk in enumerate(t):
        row = trajectory.update(float(tk))
        for key in (*_FLAT_KEYS, *_YAW_KEYS):
            out[key][k] = row[key]
    return out


def _minsnap_table(traj: Any, t: FloatArray) -> dict[str, FloatArray]:
    """RotorPy ``MinSnap.update`` at every time of ``t``: the segment its loop picks (the first whose end
    ``t_keyframes[i] + delta_t[i]`` is at least the clipped time, else the last), the polynomials by Horner's rule
    in ``np.polyval``'s order (``y = y * x + c`` from the leading coefficient)."""
    tk = np.asarray(traj.t_keyframes, dtype=np.float64)
    m = tk.size - 1
    tc = np.clip(t, tk[0], tk[-1])
    ends = tk[:m] + np.asarray(traj.delta_t, dtype=np.float64)[:m]
    hit = ends[None, :] >= tc[:, None]
    seg = np.where(hit.any(axis=1), np.argmax(hit, axis=1), m - 1)
    x = tc - tk[seg]

    def horner(polys: FloatArray) -> FloatArray:  # (m, k, d) -> (N, k)
        p = np.asarray(polys, dtype=np.float64)[seg]
        y = np.zeros(p.shape[:2])
        for c in range(p.shape[2]):
            y = y * x[:, None] + p[:, :, c]
        return y

    out = {"x": horner(traj.x_poly), "x_dot": horner(traj.x_dot_poly), "x_ddot": horner(traj.x_ddot_poly),
           "x_dddot": horner(traj.x_dddot_poly), "x_ddddot": horner(traj.x_ddddot_poly)}
    out["yaw"] = horner(traj.yaw_poly)[:, 0]
    out["yaw_dot"] = horner(traj.yaw_dot_poly)[:, 0]
    out["yaw_ddot"] = horner(traj.yaw_ddot_poly)[:, 0]
    return out


def _loop_times(dt: float, t_final: float) -> FloatArray:
    """The times RotorPy's loop visits (``t += dt`` from 0 while ``t < t_final``, then one more), as it sums them."""
    n = math.ceil(t_final / dt) + 3
    t = np.empty(n)
    acc = 0.0
    for k in range(n):
        t[k] = acc
        acc = acc + dt
    return t


@dataclass(frozen=True, eq=False)
class _Batch:
    """What every backend needs, tabulated at the loop's times: flat outputs, winds, initial states, exit test."""

    params: QuadrotorParams
    times: FloatArray  # (N,)
    flat: dict[str, FloatArray]  # per distinct trajectory: (U, N, 3) or (U, N)
    final: dict[str, FloatArray]  # (U, 3) or (U,)
    index: NDArray[np.intp]  # (B,) job -> distinct trajectory
    wind: FloatArray  # (B, N, 3)
    x0: FloatArray  # (B, 3)
    v0: FloatArray
    yaw0: FloatArray  # (B,)
    t_final: FloatArray  # (B,)
    ends: FloatArray  # (B,)
    min_time: FloatArray  # (B,)
    specs: tuple[WindSpec, ...]

    def settled(self, t: float, x: FloatArray, v: FloatArray, q: FloatArray, rows: NDArray[np.intp]) -> Any:
        """fly()'s exit test (RotorPy's hover at the end after the maneuver) for drones ``rows``; the attitude
        (scipy's rotations) is only looked at where the time, position and speed tests already hold."""
        from scipy.spatial.transform import Rotation

        xf = self.final["x"][self.index[rows]]
        out = ((t >= self.ends[rows] - 1e-9) & (t >= self.min_time[rows]) & (np.linalg.norm(x - xf, axis=1) < 0.02)
               & (np.linalg.norm(v, axis=1) <= 0.03))
        k = np.flatnonzero(out)
        if k.size:
            yawf = self.final["yaw"][self.index[rows[k]]]
            rotf = Rotation.from_rotvec(np.outer(yawf, [0.0, 0.0, 1.0]))
            qk = q[k].copy()
            qk[~(np.linalg.norm(qk, axis=1) > 0.5)] = [0.0, 0.0, 0.0, 1.0]  # drones already stopped may hold zeros
            angle = np.linalg.norm((rotf * Rotation.from_quat(qk).inv()).as_rotvec(), axis=1)
            out[k] = angle <= 0.02
        return out


def _prepare(jobs: list[FlightJob], params: QuadrotorParams | str, dt: float) -> _Batch:
    p = quadrotor_params(params) if isinstance(params, str) else params
    if not isinstance(p, QuadrotorParams):
        raise ValidationError(f"params: expected QuadrotorParams or a name, got {type(params).__name__}")
    b = len(jobs)
    t_final = np.array([check_positive(j.t_final, "t_final") for j in jobs])
    ends = np.array([float(j.maneuver_end) for j in jobs])
    times = _loop_times(dt, float(t_final.max()))
    n = times.size
    uniq: dict[int, int] = {}
    trajs: list[Any] = []
    for j in jobs:
        if id(j.trajectory) not in uniq:
            uniq[id(j.trajectory)] = len(trajs)
            trajs.append(j.trajectory)
    index = np.array([uniq[id(j.trajectory)] for j in jobs], dtype=np.intp)
    flat = {k: np.zeros((len(trajs), n, 3)) for k in _FLAT_KEYS} | {k: np.zeros((len(trajs), n)) for k in _YAW_KEYS}
    final = {k: np.zeros((len(trajs), 3)) for k in _FLAT_KEYS} | {k: np.zeros(len(trajs)) for k in _YAW_KEYS}
    for u, traj in enumerate(trajs):
        table = _tabulate(traj, times)
        for key in (*_FLAT_KEYS, *_YAW_KEYS):
            flat[key][u] = table[key]
        out = traj.update(np.inf)
        for key in (*_FLAT_KEYS, *_YAW_KEYS):
            final[key][u] = out[key]
    wind = np.zeros((b, n, 3))
    specs = tuple(WindSpec() if j.wind is None else j.wind for j in jobs)
    for i, j in enumerate(jobs):
        prof = _wind_profile(specs[i], dt, float(j.t_final), j.seed)  # the same seeded draw fly() makes
        gusts = getattr(prof, "gusts", None)
        if gusts is not None:  # DrydenWind.update, vectorized
            k = np.clip(np.rint(times / prof.dt).astype(np.intp), 0, gusts.shape[0] - 1)
            wind[i] = prof.mean + gusts[k]
        else:
            wind[i] = np.array([prof.update(float(tk), None) for tk in times])
    x0 = flat["x"][index, 0].copy()
    v0 = flat["x_dot"][index, 0].copy()
    for i, j in enumerate(jobs):
        if j.start_offset is not None:
            off = np.asarray(j.start_offset, dtype=np.float64).ravel()
            if off.shape not in ((3,), (6,)) or not np.all(np.isfinite(off)):
                raise ValidationError(f"start_offset: expected 3 or 6 finite numbers, got shape {off.shape}")
            x0[i] += off[:3]
            if off.size == 6:
                v0[i] += off[3:]
    xf = final["x"][index]
    min_time = np.array([1.0 if np.array_equal(x0[i], xf[i]) else 0.0 for i in range(b)])
    return _Batch(params=p, times=times, flat=flat, final=final, index=index, wind=wind, x0=x0, v0=v0,
                  yaw0=flat["yaw"][index, 0], t_final=t_final, ends=ends, min_time=min_time, specs=specs)


def _flights(bt: _Batch, steps: NDArray[np.intp], status: list[str], t: FloatArray, s: FloatArray, cmd: FloatArray,
             ref: FloatArray) -> list[Flight]:
    """One Flight per drone from histories ``s`` (N, B, 16 + n), ``cmd`` (N, B, n), ``ref`` (N, B, 3)."""
    p = bt.params
    out = []
    for i in range(s.shape[1]):
        m = int(steps[i])
        rotors = np.ascontiguousarray(s[:m, i, 16:], dtype=np.float64)
        out.append(Flight(
            params=p.name, wind=bt.specs[i], exit_status=status[i], t=np.asarray(t[:m], dtype=np.float64),
            position=s[:m, i, 0:3].copy(), reference=ref[:m, i].copy(), velocity=s[:m, i, 3:6].copy(),
            quaternion=s[:m, i, 6:10].copy(), body_rates=s[:m, i, 10:13].copy(), rotor_speeds=rotors,
            commanded_speeds=cmd[:m, i].copy(), thrust=p.k_eta * np.sum(rotors * rotors, axis=1),
            wind_velocity=s[:m, i, 13:16].copy(), maneuver_end=float(bt.ends[i]),
            rotor_speed_range=(p.limits.rotor_speed_min, p.limits.rotor_speed_max)))
    return out


def _fly_numpy(jobs: list[FlightJob], params: QuadrotorParams | str, dt: float, *,
               positions_only: bool = False) -> Any:
    """RotorPy's simulate() loop for every drone at once over :class:`BatchedQuadrotor`."""
    from aeroprim.sim._batched_engine import BatchedQuadrotor

    bt = _prepare(jobs, params, dt)
    p = bt.params
    quad = BatchedQuadrotor(p.rotorpy)
    b, n = len(jobs), bt.times.size
    hover = float(np.sqrt(p.weight / (p.n_rotors * p.k_eta)))
    s = np.zeros((b, 16 + p.n_rotors))
    s[:, 0:3], s[:, 3:6] = bt.x0, bt.v0
    s[:, 8], s[:, 9] = np.sin(bt.yaw0 / 2), np.cos(bt.yaw0 / 2)
    s[:, 13:16] = bt.wind[:, 0]
    s[:, 16:] = hover

    def flat_at(k: int, rows: NDArray[np.intp]) -> dict[str, FloatArray]:
        u = bt.index[rows]
        return {key: tab[u, k] for key, tab in bt.flat.items()}

    all_rows = np.arange(b)
    hist_s = np.zeros((n, b, 3 if positions_only else s.shape[1]))
    hist_c = np.zeros((0 if positions_only else n, b, p.n_rotors))
    cmd = quad.control(s, flat_at(0, all_rows))
    hist_s[0] = s[:, :hist_s.shape[2]]
    if not positions_only:
        hist_c[0] = cmd
    steps = np.zeros(b, dtype=np.intp)
    status = ["timeout"] * b
    running = np.ones(b, dtype=bool)
    k = 0
    while True:
        rows = np.flatnonzero(running)
        sr = s[rows]
        t = bt.times[k]
        over_speed = np.any(np.abs(sr[:, 3:6]) > 20, axis=1)
        over_spin = np.any(np.abs(sr[:, 10:13]) > 100, axis=1) & ~over_speed
        safe = ~(over_speed | over_spin)
        settled = safe & bt.settled(t, sr[:, 0:3], sr[:, 3:6], sr[:, 6:10], rows)
        timed = safe & ~settled & (t >= bt.t_final[rows])
        for mask, name in ((over_speed, "over_speed"), (over_spin, "over_spin"), (settled, "complete"),
                           (timed, "timeout")):
            for i in rows[mask]:
                status[i] = name
        stop = rows[over_speed | over_spin | settled | timed]
        steps[stop] = k + 1
        running[stop] = False
        if not running.any():
            break
        rows = np.flatnonzero(running)
        k += 1
        s[rows, 13:16] = bt.wind[rows, k]  # RotorPy sets the wind of the state it steps from (and records it)
        if not positions_only:
            hist_s[k - 1, rows, 13:16] = bt.wind[rows, k]
        s[rows] = quad.step(s[rows], cmd[rows], dt)
        cmd[rows] = quad.control(s[rows], flat_at(k, rows))
        hist_s[k, rows] = s[rows, :hist_s.shape[2]]
        if not positions_only:
            hist_c[k, rows] = cmd[rows]
    m = int(steps.max())
    ref = np.transpose(bt.flat["x"][bt.index, :m], (1, 0, 2))  # (m, B, 3)
    if positions_only:
        pos = np.transpose(hist_s[:m], (1, 0, 2)).copy()
        ref_b = np.transpose(ref, (1, 0, 2)).copy()
        for i in range(b):  # padded with the last sample
            pos[i, steps[i]:] = pos[i, steps[i] - 1]
            ref_b[i, steps[i]:] = ref_b[i, steps[i] - 1]
        return FlownPositions(t=bt.times[:m].copy(), position=pos, reference=ref_b, steps=steps.copy(),
                              exit_status=tuple(status))
    return _flights(bt, steps, status, bt.times, hist_s, hist_c, ref)


def _fly_torch(jobs: list[FlightJob], params: QuadrotorParams | str, dt: float) -> list[Flight]:
    """RotorPy's own simulate_batch (torch)."""
    import roma  # noqa: F401  (RotorPy's batched classes need it)
    import torch
    from rotorpy.controllers.quadrotor_control import BatchedSE3Control
    from rotorpy.simulate import simulate_batch
    from rotorpy.vehicles.multirotor import BatchedMultirotor, BatchedMultirotorParams

    bt = _prepare(jobs, params, dt)
    p = bt.params
    b = len(jobs)
    hover = float(np.sqrt(p.weight / (p.n_rotors * p.k_eta)))

    def terminate(t: Any, st: dict[str, Any]) -> NDArray[np.bool_]:
        rows = np.arange(b)
        return np.asarray(bt.settled(float(np.asarray(t).ravel()[0]), st["x"].cpu().numpy(), st["v"].cpu().numpy(),
                                     st["q"].cpu().numpy(), rows))

    with _float64():
        dev = torch.device("cpu")
        tensor = lambda a: torch.as_tensor(np.ascontiguousarray(a), dtype=torch.float64, device=dev)  # noqa: E731
        y = bt.yaw0
        state0 = {"x": tensor(bt.x0), "v": tensor(bt.v0),
                  "q": tensor(np.stack([np.zeros(b), np.zeros(b), np.sin(y / 2), np.cos(y / 2)], axis=1)),
                  "w": tensor(np.zeros((b, 3))), "wind": tensor(np.zeros((b, 3))),
                  "rotor_speeds": tensor(np.full((b, p.n_rotors), hover))}
        bparams = BatchedMultirotorParams([p.rotorpy] * b, b, dev)
        vehicles = BatchedMultirotor(bparams, b, state0, dev, control_abstraction="cmd_motor_speeds")
        controller = BatchedSE3Control(bparams, b, dev)
        trajectories = _TabulatedTrajectories({k: tensor(v) for k, v in bt.flat.items()}, bt.index, dt,
                                              {k: tensor(v[bt.index]) for k, v in bt.final.items()})
        winds = _TabulatedWind(tensor(bt.wind), dt)
        out = simulate_batch(None, state0, vehicles, controller, trajectories, winds, _NoIMU(), bt.t_final, dt, 0.0,
                             terminate=terminate, check_collisions=False)
    time_, state, control, flat_out, exit_status, exit_steps = out[0], out[1], out[2], out[3], out[6], out[7]
    hist = np.concatenate([state[k] for k in ("x", "v", "q", "w", "wind", "rotor_speeds")], axis=2)
    status = [str(e.name).lower() if e is not None else "timeout" for e in exit_status]
    t = np.asarray(time_)[:, 0] if np.asarray(time_).ndim == 2 else np.asarray(time_)
    return _flights(bt, np.asarray(exit_steps, dtype=np.intp), status, t, hist,
                    np.asarray(control["cmd_motor_speeds"]), np.asarray(flat_out["x"]))
