"""Serial combination: primitives one after the other, each starting from the state where the last left off.

Each primitive ``i + 1`` is rolled out from the position *and* velocity of primitive ``i`` at the hand-over
time, so ``y`` and ``y'`` are continuous at every junction by construction (the transformation system's state
``(y, z = tau y')`` is handed over; at phase 0 the forcing term does not act on ``y'``). Without blending the
acceleration jumps at a junction (the new primitive has its own goal and forcing).

With a blending window of length ``T_b`` the next primitive is started ``T_b`` before the current one ends,
from the current state, and the two outputs are cross-faded with the quintic smoothstep
``sigma(s) = 6 s^5 - 15 s^4 + 10 s^3`` (``sigma, sigma', sigma''`` are 0 at the start and 1, 0, 0 at the end):
``y = (1 - sigma) y_i + sigma y_{i+1}``, with ``y'`` and ``y''`` by the product rule. The stitched trajectory
is then continuous in ``y``, ``y'`` and ``y''``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_positive
from aeroprim._errors import IncompatibleError, ShapeError, ValidationError
from aeroprim.primitives._dmp import DMP
from aeroprim.primitives._rollout import Rollout
from aeroprim.systems import Trajectories

__all__ = ["SerialResult", "serial_combine", "smoothstep"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False, kw_only=True)
class SerialResult(Trajectories):
    """A sequence of primitives stitched into one trajectory on a uniform grid (a :class:`Trajectories`).

    Attributes
    ----------
    t : ndarray, shape (n_steps,)
        Times from the start of the sequence, s.
    y, yd, ydd : ndarray, shape (n_steps, n_dims)
    junctions : ndarray of int, shape (n_parts - 1,)
        Index into ``t`` where primitive ``i + 1`` takes over (the end of the blending window, if any).
    handovers : ndarray of int, shape (n_parts - 1,)
        Index where primitive ``i + 1`` starts (its state is the current one there); equals ``junctions``
        without blending.
    segment : ndarray of int, shape (n_steps,)
        Which primitive drives each sample (strictly inside a blending window: the outgoing one).
    starts, start_velocities : ndarray, shape (n_parts, n_dims)
        The state each primitive was started from.
    goals : ndarray, shape (n_parts, n_dims)
    parts : tuple of Rollout
        Each primitive's own rollout (from its hand-over state, on its own time axis from 0).
    blend : float
        Blending window actually used, s (a multiple of ``dt``).
    """

    yd: FloatArray
    ydd: FloatArray
    junctions: NDArray[np.intp]
    handovers: NDArray[np.intp]
    segment: NDArray[np.intp]
    starts: FloatArray
    start_velocities: FloatArray
    goals: FloatArray
    parts: tuple[Rollout, ...]
    blend: float

    def junction_jumps(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Largest change of ``y``, ``y'`` and ``y''`` across one step at each junction, each (n_parts - 1,)."""
        out = []
        for arr in (self.y, self.yd, self.ydd):
            jumps = [float(np.max(np.abs(arr[j + 1] - arr[j]))) if j + 1 < arr.shape[0] else 0.0
                     for j in self.junctions]
            out.append(np.asarray(jumps, dtype=np.float64))
        return out[0], out[1], out[2]


def smoothstep(s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Quintic smoothstep on ``[0, 1]`` and its first two derivatives (with respect to ``s``)."""
    x = np.clip(np.asarray(s, dtype=np.float64), 0.0, 1.0)
    return (x**3 * (10 - 15 * x + 6 * x**2), 30 * x**2 * (1 - x) ** 2, 60 * x * (1 - x) * (1 - 2 * x))


def serial_combine(
    dmps: Sequence[DMP],
    *,
    dt: float = 0.01,
    start: ArrayLike | None = None,
    start_velocity: ArrayLike | None = None,
    blend: float = 0.0,
) -> SerialResult:
    """Run primitives one after the other, handing position and velocity over at each junction.

    Parameters
    ----------
    dmps : sequence of DMP
        At least one, all with the same number of dimensions (durations and bases may differ).
    dt : float
        Output step, s. Each primitive runs ``round(duration / dt)`` steps.
    start, start_velocity : array_like, shape (n_dims,), optional
        State of the first primitive; default its own start and rest.
    blend : float
        Blending window, s (rounded to a multiple of ``dt``); at most half of the shortest primitive.

    Returns
    -------
    SerialResult
    """
    if len(dmps) == 0:
        raise ShapeError("dmps: expected at least one primitive, got none")
    for i, d in enumerate(dmps):
        if not isinstance(d, DMP):
            raise ValidationError(f"dmps[{i}]: expected a DMP, got {type(d).__name__}")
        if d.n_dims != dmps[0].n_dims:
            raise IncompatibleError(f"dmps[{i}]: has {d.n_dims} dimensions, dmps[0] has {dmps[0].n_dims}")
    n_dims = dmps[0].n_dims
    dt = check_positive(dt, "dt")
    y0 = dmps[0].start if start is None else check_array(start, "start", shape=(n_dims,))
    v0 = np.zeros(n_dims) if start_velocity is None else check_array(start_velocity, "start_velocity",
                                                                       shape=(n_dims,))
    steps = [max(1, round(d.duration / dt)) for d in dmps]
    nb = round(check_positive(blend, "blend", allow_zero=True) / dt)
    if nb > min(steps) // 2:
        raise ValidationError(f"blend: expected at most half of the shortest primitive "
                              f"({min(steps) // 2 * dt:g} s), got {blend:g} s")
    ys, yds, ydds, segs, parts = [], [], [], [], []
    junctions, handovers, starts, vels = [], [], [], []
    y_cur, v_cur = np.asarray(y0, dtype=np.float64), np.asarray(v0, dtype=np.float64)
    offset = 0  # global index of the current primitive's first sample
    prev: tuple[FloatArray, FloatArray, FloatArray] | None = None  # outgoing tail inside the window
    for i, (d, n) in enumerate(zip(dmps, steps, strict=True)):
        ro = d.rollout(dt, t_end=n * dt, start=y_cur, start_velocity=v_cur)
        assert ro.yd is not None and ro.ydd is not None
        parts.append(ro)
        starts.append(y_cur)
        vels.append(v_cur)
        y, yd, ydd = ro.y.copy(), ro.yd.copy(), ro.ydd.copy()
        if prev is not None and nb:
            py, pyd, pydd = prev
            sig, dsig, ddsig = smoothstep(np.arange(nb + 1) / nb)
            dsig, ddsig = dsig / (nb * dt), ddsig / (nb * dt) ** 2
            s, ds, dds = sig[:, None], dsig[:, None], ddsig[:, None]
            w = slice(0, nb + 1)
            diff, ddiff = y[w] - py, yd[w] - pyd
            ydd[w] = (1 - s) * pydd + s * ydd[w] + 2 * ds * ddiff + dds * diff
            yd[w] = (1 - s) * pyd + s * yd[w] + ds * diff
            y[w] = (1 - s) * py + s * y[w]
        first = 0 if i == 0 else 1  # the hand-over sample is already in the output
        if i > 0:
            handovers.append(offset)
            junctions.append(offset + nb)
        last = i == len(dmps) - 1
        keep = n + 1 if last else n + 1 - nb  # the blending tail is produced together with the next primitive
        ys.append(y[first:keep])
        yds.append(yd[first:keep])
        ydds.append(ydd[first:keep])
        label = np.full(keep - first, i, dtype=np.intp)
        if i > 0 and nb:
            label[: nb - 1] = i - 1
        segs.append(label)
        if not last:
            h = n - nb  # hand over here
            prev = (y[h:], yd[h:], ydd[h:]) if nb else None
            y_cur, v_cur = y[h].copy(), yd[h].copy()
            offset += h
    t = dt * np.arange(sum(a.shape[0] for a in ys))
    return SerialResult(
        t=t, y=np.concatenate(ys), yd=np.concatenate(yds), ydd=np.concatenate(ydds),
        junctions=np.asarray(junctions, dtype=np.intp), handovers=np.asarray(handovers, dtype=np.intp),
        segment=np.concatenate(segs), starts=np.vstack(starts), start_velocities=np.vstack(vels),
        goals=np.vstack([d.goal for d in dmps]), parts=tuple(parts), blend=nb * dt,
    )
