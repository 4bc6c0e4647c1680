"""Sampling updates of a maneuver's piece weights on a cost with a clearance term (PI^2-style, episodic).

Each update draws ``K`` perturbations ``eps_j`` of the x-y weights of every piece (standard deviation
``noise`` times the piece's largest weight, annealed by ``1 / (update + 1)``), stitches each maneuver
(:func:`build_maneuver`) and scores its reference

    S_j = 10^4 sum_k max(0, need - c(y_k))^2 + sum_k max(0, |y''_k| - a_lim)^2 + 10^-3 ||eps_j||^2 / noise^2,

``c`` the clearance from the obstacles and the envelope, ``need`` the tube radius plus the margin plus the step
allowance. The offsets move by the probability-weighted perturbations, ``P_j = exp(-h (S_j - min S) /
(max S - min S))`` normalized, ``h = 10`` (as PI^2's eq. 21, over whole episodes). The reference is only
the proposal: whether the result counts is decided by its flown tube (:func:`aeroprim.planning._certify.assess`).
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import ValidationError
from aeroprim.planning._maneuver import Maneuver, PieceSource, build_maneuver
from aeroprim.planning._world import World

__all__ = ["refine_offsets"]

FloatArray = NDArray[np.float64]


def _score(world: World, m: Maneuver, need: float, a_lim: float) -> float:
    clear = np.minimum(world.signed_distance(m.y), world.bounds_distance(m.y))
    short = np.maximum(0.0, need - clear)
    over = np.maximum(0.0, np.linalg.norm(m.ydd, axis=1) - a_lim)
    return float(1e4 * np.sum(short**2) + np.sum(over**2))


#: Score of a candidate whose maneuver cannot be built.
_FAILED = 1e12


def refine_offsets(
    world: World,
    source: PieceSource,
    waypoints: FloatArray,
    start_velocity: FloatArray,
    first: Maneuver,
    *,
    need: float,
    a_lim: float,
    updates: int,
    rollouts: int,
    noise: float,
    dt: float,
    handover: float,
    rng: np.random.Generator,
    time_limit: float = float("inf"),
    speed_limit: float | None = None,
    accel_limit: float | None = None,
) -> tuple[Maneuver, int]:
    """The best maneuver found by ``updates`` sampling updates from ``first``, and the updates run.

    Parameters
    ----------
    world : World
    source : PieceSource
    waypoints : ndarray, shape (K, 2)
    start_velocity : ndarray, shape (2,)
    first : Maneuver
        The unperturbed maneuver (its parts give the pieces' weights).
    need : float
        Clearance (m) the reference should keep.
    a_lim : float
        Acceleration (m/s^2) above which the reference is penalized.
    updates, rollouts : int
    noise : float
    dt, handover : float
        As for :func:`build_maneuver`.
    rng : Generator
    time_limit : float
        Wall-clock budget (s): no candidate is built after it (the best so far is returned), so the result
        depends on the machine's speed only when the budget ends the search first.
    speed_limit, accel_limit : float, optional
        The candidates' limits (:func:`build_maneuver`); default those ``first`` was built with
        (:attr:`Maneuver.limits`), so that the candidates of a slowed maneuver are slowed as it was (and their
        first piece aims as ``first``'s did, :attr:`Maneuver.lead`).
    """
    limits = {"speed_limit": first.limits[0] if speed_limit is None else speed_limit,
              "accel_limit": first.limits[1] if accel_limit is None else accel_limit}
    deadline = time.perf_counter() + time_limit
    weights = [p.spec.weights if p.offset is None else p.spec.weights + p.offset for p in first.parts]
    scales = [max(1e-9, float(np.max(np.abs(w[:2])))) for w in weights]
    shapes = [w.shape for w in weights]
    offsets = [np.zeros(s) for s in shapes]
    best, best_score = first, _score(world, first, need, a_lim)
    used = 0
    for u in range(updates):
        if best_score == 0.0 or time.perf_counter() > deadline:
            break
        used += 1
        sigma = noise / (u + 1)
        eps = [[np.zeros(s) for s in shapes] for _ in range(rollouts)]
        scores = np.empty(rollouts)
        for j in range(rollouts):
            if time.perf_counter() > deadline:
                scores[j:] = _FAILED
                break
            for i, s in enumerate(shapes):
                eps[j][i][:2] = rng.normal(0.0, sigma * scales[i], size=(2, s[1]))
            try:
                cand = build_maneuver(source, waypoints, start_velocity, dt=dt, handover=handover,
                                      offsets=[o + e for o, e in zip(offsets, eps[j], strict=True)], lead=first.lead,
                                      **limits)
            except ValidationError:  # a perturbed piece the next cannot follow (a target behind): the worst
                scores[j] = _FAILED
                continue
            reg = sum(float(np.sum((e / max(sigma * sc, 1e-12)) ** 2)) for e, sc in zip(eps[j], scales, strict=True))
            scores[j] = _score(world, cand, need, a_lim) + 1e-3 * reg
            if scores[j] < best_score:
                best, best_score = cand, float(scores[j])
        span = float(scores.max() - scores.min())
        p = np.exp(-10.0 * (scores - scores.min()) / span) if span > 0 else np.ones(rollouts)
        p /= p.sum()
        offsets = [o + sum(p[j] * eps[j][i] for j in range(rollouts)) for i, o in enumerate(offsets)]
        try:
            mean = build_maneuver(source, waypoints, start_velocity, dt=dt, handover=handover, offsets=offsets,
                                  lead=first.lead, **limits)
        except ValidationError:
            continue
        score = _score(world, mean, need, a_lim)
        if score < best_score:
            best, best_score = mean, score
    return best, used
