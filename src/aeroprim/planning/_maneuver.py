"""A maneuver through waypoints from library primitives: synthesized pieces, one after the other.

The 2-D UAV's dynamics do not change under translations and rotations of the plane, so a library built from
the origin, heading 0 (e.g. ``aeroprim library build`` over goals ``x = 0.5:1.5``, ``y = -0.5:0.5``) serves every
piece in its own frame: piece ``k`` starts where piece ``k - 1`` handed over, its frame has its x axis along the
UAV's direction of flight there (as the library's demonstrations start along x), and its primitive is
synthesized (:func:`aeroprim.library.synthesize`: convex weights of stored primitives, eq. 25) for the target
in that frame, ``(a_k, b_k)``, heading towards it. It is rolled out
in that frame from the handed-over velocity (rotated into it), and the positions, velocities and accelerations
are rotated back. Hand-over (serial combination, position and velocity continuous): when the piece's reference
comes within ``handover`` times its length of its target, except for the last piece, which runs to its end.
Route segments are cut into equal pieces ``(1 - handover)`` times the library's reach long, so that the next
target stays within the reach after a hand-over (lengths obey ``L' <= handover L + spacing``); a target
outside the hull of the library's goals is reached by a goal change of the nearest combination
(``extrapolated``). Each piece is slowed down (exact temporal scaling) until its reference
keeps a speed and acceleration limit.

Optional weight offsets (one ``(n_dims, n_basis)`` array per piece) are added to the synthesized weights: that
is what the sampling refinement (:mod:`aeroprim.planning._refine`) perturbs.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_positive, check_range
from aeroprim._errors import ValidationError
from aeroprim.library import OutsideHullError, synthesize
from aeroprim.primitives import DMP

__all__ = ["Maneuver", "ManeuverPart", "PieceSource", "build_maneuver"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ManeuverPart:
    """One synthesized piece of a maneuver.

    Attributes
    ----------
    names : tuple of str
        The library primitives combined, by decreasing weight.
    alpha : ndarray, shape (n_used,)
    dmp : DMP
        The combined primitive in the piece's frame (x along the direction of flight at its start), weight
        offsets and temporal scaling included.
    origin : ndarray, shape (2,)
        Where the piece starts (m).
    angle : float
        Direction of its frame's x axis (rad).
    length : float
        Distance to its target (m).
    extrapolated : bool
    t_start, t_end : float
        When it drives the maneuver (s).
    """

    names: tuple[str, ...]
    alpha: FloatArray
    dmp: DMP
    origin: FloatArray
    angle: float
    length: float
    extrapolated: bool
    t_start: float
    t_end: float


@dataclass(frozen=True, eq=False)
class Maneuver:
    """A reference in the plane, stitched from pieces.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Uniform times from 0 (s).
    y, yd, ydd : ndarray, shape (N, 2)
        Positions (m), velocities, accelerations of ``(x, y)``.
    parts : tuple of ManeuverPart
    """

    t: FloatArray
    y: FloatArray
    yd: FloatArray
    ydd: FloatArray
    parts: tuple[ManeuverPart, ...]

    @property
    def duration(self) -> float:
        """s."""
        return float(self.t[-1])

    def reference(self) -> Any:
        """The :class:`aeroprim.control.Reference` the controller tracks (names ``x``, ``y``)."""
        from aeroprim.control import Reference

        return Reference(self.t, self.y, self.yd, self.ydd, ("x", "y"))


@dataclass
class PieceSource:
    """Synthesized library primitives for straight pieces of a given length, cached (the warm library).

    Parameters
    ----------
    library : Library
        An open library with ``uav2d`` primitives from the origin, heading 0.
    system : str
    resolution : float
        Lengths are rounded to this (m) for the cache.
    """

    library: Any
    system: str = "uav2d"
    resolution: float = 1e-3
    _cache: dict[tuple[int, int], tuple[DMP, tuple[str, ...], FloatArray, bool]] = field(default_factory=dict,
                                                                                        repr=False)
    _reach: tuple[float, float] | None = field(default=None, repr=False)
    syntheses: int = 0

    def reach(self) -> tuple[float, float]:
        """Shortest and longest straight piece (m) the library's goals span along its x axis at y = 0."""
        if self._reach is None:
            table = self.library.goal_table(self.system, n_dims=3)
            goals = np.asarray(table.goals, dtype=np.float64).reshape(-1, 3)
            if goals.shape[0] == 0:
                raise ValidationError(f"library: no 3-dimensional {self.system!r} primitives in {self.library.path}")
            ahead = goals[goals[:, 0] > 0]
            if ahead.shape[0] == 0 or not (ahead[:, 1].min() <= 0.0 <= ahead[:, 1].max()):
                raise ValidationError(f"library: its {self.system!r} goals must span y = 0 ahead of the start "
                                      f"(x > 0) to make straight pieces; got x in [{goals[:, 0].min():.3g}, "
                                      f"{goals[:, 0].max():.3g}], y in [{goals[:, 1].min():.3g}, "
                                      f"{goals[:, 1].max():.3g}]")
            lo, hi = float(ahead[:, 0].min()), float(ahead[:, 0].max())
            for _ in range(30):  # the longest length inside the hull (bisection on the synthesis' hull test)
                if self._inside(hi):
                    break
                hi = 0.5 * (hi + lo)
            self._reach = (lo, hi)
        return self._reach

    def _inside(self, length: float) -> bool:
        try:
            self.piece(length, 0.0, extrapolate=False)
        except OutsideHullError:
            return False
        return True

    def piece(self, ahead: float, side: float = 0.0, *,
              extrapolate: bool = True) -> tuple[DMP, tuple[str, ...], FloatArray, bool]:
        """``(dmp, names, alpha, extrapolated)`` for the local goal ``(ahead, side)`` (heading towards it)."""
        key = (round(check_positive(ahead, "ahead") / self.resolution), round(side / self.resolution))
        hit = self._cache.get(key)
        if hit is not None and (extrapolate or not hit[3]):
            return hit
        gx, gy = key[0] * self.resolution, key[1] * self.resolution
        res = synthesize(self.library, [gx, gy, math.atan2(gy, gx)], system=self.system,
                         extrapolate=extrapolate, rollout=False)
        self.syntheses += 1
        out = (res.dmp, res.names, res.alpha, res.extrapolated)
        self._cache[key] = out
        return out


def _rot(angle: float) -> FloatArray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def targets(waypoints: FloatArray, longest: float) -> FloatArray:
    """The route's vertices with every segment longer than ``longest`` cut into equal pieces, shape (M, 2)."""
    out = [waypoints[:1]]
    for a, b in itertools.pairwise(waypoints):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / longest - 1e-9))
        out.append(a + (b - a) * (np.arange(1, n + 1) / n)[:, None])
    return np.concatenate(out)


def build_maneuver(
    source: PieceSource,
    waypoints: FloatArray,
    start_velocity: FloatArray,
    *,
    dt: float = 0.05,
    handover: float = 0.3,
    offsets: Sequence[FloatArray | None] | None = None,
    speed_limit: float = 0.45,
    accel_limit: float = 0.3,
) -> Maneuver:
    """Stitch library pieces along ``waypoints`` (K, 2) from ``start_velocity`` (2,); see the module docstring.

    Parameters
    ----------
    source : PieceSource
    waypoints : ndarray, shape (K, 2)
        Start first, goal last (e.g. an OMPL route).
    start_velocity : ndarray, shape (2,)
        Velocity at the start (m/s).
    dt : float
        Sample step of the maneuver (s).
    handover : float
        Fraction of a piece's length left when the next piece takes over, in [0, 1).
    offsets : sequence of ndarray or None, optional
        Weight offsets per piece (see the module docstring).
    speed_limit, accel_limit : float
        Each piece is slowed down by the DMP's exact temporal scaling (a longer duration) until its reference
        keeps below these (m/s, m/s^2); never sped up.

    Returns
    -------
    Maneuver
    """
    dt = check_positive(dt, "dt")
    handover = check_range(handover, "handover", 0.0, 1.0)
    _, longest = source.reach()
    # a piece of length L hands over at most handover * L from its target, so the next one is at most
    # handover * L + spacing long: with spacing = (1 - handover) * longest every length stays within the reach
    pts = targets(np.asarray(waypoints, dtype=np.float64), longest * (1.0 - handover))
    pos, vel = pts[0].copy(), np.asarray(start_velocity, dtype=np.float64).copy()
    ys: list[FloatArray] = []
    yds: list[FloatArray] = []
    ydds: list[FloatArray] = []
    parts = []
    t_now = 0.0
    n_pieces = pts.shape[0] - 1
    for k in range(n_pieces):
        delta = pts[k + 1] - pos
        length = float(np.linalg.norm(delta))
        if length < 1e-6:
            continue
        speed_now = float(np.linalg.norm(vel))
        angle = math.atan2(float(vel[1]), float(vel[0])) if speed_now > 1e-6 else math.atan2(
            float(delta[1]), float(delta[0]))
        rot = _rot(angle)
        local = rot.T @ delta
        if local[0] <= 0.0:
            raise ValidationError(f"waypoints: the target {pts[k + 1].round(3).tolist()} lies behind the UAV's "
                                  f"direction of flight at {pos.round(3).tolist()}")
        dmp, names, alpha, extrapolated = source.piece(float(local[0]), float(local[1]))
        off = None if offsets is None or k >= len(offsets) else offsets[k]
        if off is not None:
            dmp = dmp.with_(weights=dmp.weights + off)
        v_local = rot.T @ vel
        sv = [v_local[0], v_local[1], 0.0]
        tau = dmp.duration
        for _ in range(8):  # temporal scaling: speeds go like 1/tau, accelerations like 1/tau^2
            ro = dmp.rollout(dt, start=np.zeros(3), start_velocity=sv, duration=tau)
            assert ro.yd is not None and ro.ydd is not None
            speed = float(np.max(np.linalg.norm(ro.yd[:, :2], axis=1)))
            accel = float(np.max(np.linalg.norm(ro.ydd[:, :2], axis=1)))
            factor = max(speed / speed_limit, math.sqrt(accel / accel_limit))
            if factor <= 1.0:
                break
            tau = dt * math.ceil(tau * min(factor, 4.0) * 1.02 / dt)
        if tau != dmp.duration:
            dmp = dmp.with_(duration=tau)
        assert ro.yd is not None and ro.ydd is not None
        y_loc = ro.y[:, :2]
        last = k == n_pieces - 1
        if last:
            stop = y_loc.shape[0] - 1
        else:
            near = np.flatnonzero(np.linalg.norm(y_loc - local, axis=1) <= handover * length)
            stop = int(near[0]) if near.size else y_loc.shape[0] - 1
            stop = max(stop, 1)
        first = 0 if not ys else 1  # the first piece brings its initial sample, the others continue
        y_w = pos + y_loc[first : stop + 1] @ rot.T
        yd_w = ro.yd[first : stop + 1, :2] @ rot.T
        ydd_w = ro.ydd[first : stop + 1, :2] @ rot.T
        ys.append(y_w)
        yds.append(yd_w)
        ydds.append(ydd_w)
        parts.append(ManeuverPart(names=names, alpha=alpha, dmp=dmp, origin=pos.copy(), angle=angle, length=length,
                                  extrapolated=extrapolated, t_start=t_now, t_end=t_now + stop * dt))
        t_now += stop * dt
        pos, vel = y_w[-1].copy(), yd_w[-1].copy()
    if not ys:
        raise ValidationError("waypoints: expected a route with a positive length")
    y, yd, ydd = np.concatenate(ys), np.concatenate(yds), np.concatenate(ydds)
    t = dt * np.arange(y.shape[0], dtype=np.float64)
    return Maneuver(t=t, y=y, yd=yd, ydd=ydd, parts=tuple(parts))
