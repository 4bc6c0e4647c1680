"""PI^2 learning of a DMP's weights: batched rollouts, importance sampling, annealed exploration.

Every update rolls out the current parameters (noiseless, for the learning curve) together with the K exploring
rollouts in one fused matrix product (:class:`~aeroprim.learning._roller.LinearRoller`); only the optional closed
loop and the cost are user code, and they see the whole batch at once (or chunks of it on an executor).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from concurrent.futures import Executor
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_int, check_rng
from aeroprim._errors import ShapeError, ValidationError
from aeroprim._threads import single_threaded
from aeroprim.learning._costs import CallableCost, Cost, CostTerms, as_cost, as_terms
from aeroprim.learning._kernel import UpdateKernel
from aeroprim.learning._pi2 import probabilities
from aeroprim.learning._result import LearningResult
from aeroprim.learning._roller import LinearRoller
from aeroprim.learning._settings import PI2Settings, noise_schedule
from aeroprim.primitives import DMP
from aeroprim.systems import Trajectories

__all__ = ["ClosedLoop", "learn"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: Maps the batched DMP rollout (the desired trajectories) to the batched trajectories the vehicle flies.
ClosedLoop = Callable[[Trajectories], Any]


def _as_trajectories(out: Any, ref: Trajectories) -> Trajectories:
    """Bring a closed loop's answer (Trajectories or anything with ``y``, optional ``yd``/``ydd``) to the grid."""
    if isinstance(out, Trajectories):
        traj = out
    else:
        y = getattr(out, "y", None)
        if y is None:
            raise ValidationError(f"closed_loop: expected trajectories with a 'y' attribute, got {type(out).__name__}")
        traj = Trajectories(t=ref.t, y=np.asarray(y, dtype=np.float64), goal=ref.goal, step_weights=ref.step_weights,
                            yd=None if getattr(out, "yd", None) is None else np.asarray(out.yd, dtype=np.float64),
                            ydd=None if getattr(out, "ydd", None) is None else np.asarray(out.ydd, dtype=np.float64))
    if traj.y.ndim != 3 or traj.y.shape[:2] != ref.y.shape[:2]:
        raise ShapeError(f"closed_loop: expected y of shape ({ref.y.shape[0]}, {ref.y.shape[1]}, D) on the rollout "
                         f"grid, got {traj.y.shape}")
    return traj


def _evaluate_chunk(traj: Trajectories, cost: Cost, closed_loop: ClosedLoop | None) -> CostTerms:
    """Closed loop (if any) and cost of a batch; module level so that process pools can pickle it."""
    if closed_loop is not None:
        traj = _as_trajectories(closed_loop(traj), traj)
    with np.errstate(all="ignore"):  # a diverging rollout gives inf/NaN costs, handled by the caller
        return as_terms(cost(traj), traj.y.shape[0], traj.y.shape[1])


def _evaluate(traj: Trajectories, cost: Cost, closed_loop: ClosedLoop | None, executor: Executor | None,
              chunks: int | None) -> CostTerms:
    if executor is None:
        return _evaluate_chunk(traj, cost, closed_loop)
    k = traj.n_rollouts
    parts = np.array_split(np.arange(k), min(k, chunks or k))
    futures = [executor.submit(_evaluate_chunk, traj.take(idx), cost, closed_loop) for idx in parts]
    done = [f.result() for f in futures]  # in submission order: results do not depend on scheduling
    return CostTerms(running=np.concatenate([d.running for d in done]),
                     terminal=np.concatenate([d.terminal for d in done]))


def _length_scale(dmp: DMP) -> FloatArray:
    """Per dimension, how far the primitive moves: its demonstration's range or amplitude (the larger; a flat
    dimension takes the largest of all, 1 when nothing moves) -- the ``L_d`` of :class:`ScaledEq47Cost`."""
    rng = np.asarray(dmp.demo_range if dmp.demo_range is not None else np.abs(dmp.goal - dmp.start))
    length = np.maximum(rng, np.abs(np.asarray(dmp.goal) - np.asarray(dmp.start)))
    ref = float(length.max())
    if not ref > 1e-9:
        return np.ones(dmp.n_dims)
    return np.where(length > 1e-3 * ref, length, ref)


def _initial_noise(dmp: DMP, settings: PI2Settings, roller: LinearRoller) -> FloatArray:
    d = dmp.n_dims
    if settings.noise_std is None and settings.noise_relative_to == "velocity":
        # sigma_d changes dimension d's velocity by noise_fraction * L_d / tau (RMS over time): an isotropic
        # perturbation eps of the weights changes yd_d(t_k) by scale_d * Gd_k eps, of variance sigma^2 ||Gd_k||^2.
        n = roller.n_steps
        gain = np.sqrt(np.mean(np.sum(roller.maps[:, n:2 * n] ** 2, axis=0)))  # RMS over time of ||Gd_k||
        moved = gain * np.abs(roller.scale) * dmp.duration
        return np.asarray(settings.noise_fraction * _length_scale(dmp) / np.where(moved > 0, moved, 1.0))
    if settings.noise_std is None:
        peak = np.abs(np.asarray(dmp.weights)).max(axis=1)
        ref = float(peak.max())
        if ref == 0.0:
            return np.ones(d)
        # A dimension the demonstration hardly moved (a flat line, weights ~0) explores at the scale of the
        # others: 0.1 x its own tiny weights could never reach a via point off that line.
        return settings.noise_fraction * np.where(peak >= 1e-3 * ref, peak, ref)
    std = np.asarray(settings.noise_std, dtype=np.float64).reshape(-1)
    if std.size == 1:
        return np.full(d, float(std[0]))
    if std.size != d:
        raise ShapeError(f"settings.noise_std: expected 1 or {d} values (one per dimension), got {std.size}")
    return std


@single_threaded  # small products: one BLAS thread (aeroprim._threads); the caller's setting comes back
def learn(
    dmp: DMP,
    cost: Cost | Callable[[Trajectories], Any],
    settings: PI2Settings | None = None,
    *,
    rng: np.random.Generator | int | None = None,
    closed_loop: ClosedLoop | None = None,
    executor: Executor | None = None,
    chunks: int | None = None,
) -> LearningResult:
    """Improve a primitive's weights with PI^2 (the paper's eqs. 19-24).

    Parameters
    ----------
    dmp : DMP
        Start, goal, duration and basis stay; only the weights (D, B) are learned.
    cost : Cost or callable
        :class:`Eq47Cost`, :class:`ViaPointCost`, or ``fn(traj) -> CostTerms | (running (K, n), terminal (K,))
        | running (K, n) | total (K,)`` on the batched :class:`Trajectories`.
    settings : PI2Settings, optional
        Defaults to the paper's protocol (100 updates, 10 rollouts, reuse 5, h = 10).
    rng : numpy.random.Generator, int or None
        Exploration noise source. The same seed gives the same result, bit for bit (also with an executor).
    closed_loop : callable, optional
        ``closed_loop(traj) -> Trajectories`` (or any object with ``y`` (K, n, D') and optional ``yd``, ``ydd``
        on the same grid): what the vehicle does when it follows the batched DMP rollouts. The cost sees its
        answer.
    executor : concurrent.futures.Executor, optional
        Spreads the closed loop and cost over ``chunks`` parts of each batch (default one per rollout).
    chunks : int, optional

    Returns
    -------
    LearningResult

    Notes
    -----
    A rollout whose cost is not finite (it diverged) gets probability 0; an update in which no rollout has a
    finite cost is skipped with a warning. Exploration is constant over each rollout (Schaal's reference code).
    """
    s = PI2Settings() if settings is None else settings
    if not isinstance(s, PI2Settings):
        raise ValidationError(f"settings: expected PI2Settings or None, got {type(s).__name__}")
    if not isinstance(dmp, DMP):
        raise ValidationError(f"dmp: expected a DMP, got {type(dmp).__name__}")
    if chunks is not None:
        chunks = check_int(chunks, "chunks", minimum=1)
    seed = int(rng) if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) else None
    gen = check_rng(rng)
    fn = as_cost(cost)
    r_weight = fn.control_weight if s.control_weight is None else s.control_weight
    # a cost that reads jerk and snap (e.g. QuadrotorCost) gets them in closed form with the rollouts
    higher = bool(getattr(fn, "higher_derivatives", False) or getattr(getattr(fn, "fn", None), "higher_derivatives",
                                                                     False))
    roller = LinearRoller.build(dmp, s.dt, higher=higher)
    kern = UpdateKernel.build(roller.features, roller.activations, roller.step_weights, r_weight, s.h,
                              s.time_weighting)
    sigma0 = _initial_noise(dmp, s, roller)
    mult = noise_schedule(s)
    n_up, k, n_reuse = s.n_updates, s.n_rollouts, s.n_reuse
    d, b = dmp.weights.shape

    theta = np.array(dmp.weights, dtype=np.float64)
    history = np.empty((n_up + 1, d, b))
    curve = np.empty(n_up + 1)
    noise = np.empty((n_up, d))
    roll_costs = np.empty((n_up, k))
    reused = np.zeros((n_up, k), dtype=bool)
    skipped = np.zeros(n_up, dtype=bool)
    n_failed = np.zeros(n_up, dtype=np.int64)
    prev_thetas: FloatArray | None = None
    prev_totals: FloatArray | None = None

    def evaluate(batch: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        traj, g_w = roller.roll_projected(batch)  # batch[0] is theta: g^T eps = g^T w - g^T theta
        terms = _evaluate(traj, fn, closed_loop, executor, chunks)
        g_eps = g_w - g_w[:1]
        s_all, totals = kern.cost_to_go(theta, g_eps, terms.running, terms.terminal)
        return s_all, totals, g_eps

    for u in range(n_up):
        history[u] = theta
        sigma = sigma0 * mult[u]
        noise[u] = sigma
        carry = n_reuse if (u > 0 and n_reuse > 0) else 0
        new = theta[None] + gen.standard_normal((k - carry, d, b)) * sigma[None, :, None]
        if carry:
            assert prev_thetas is not None and prev_totals is not None
            best = np.argsort(prev_totals, kind="stable")[:carry]  # inf (failed) sort last
            new = np.concatenate([new, prev_thetas[best]])
            reused[u, k - carry:] = True
        s_all, totals, g_eps = evaluate(np.concatenate([theta[None], new]))
        curve[u] = totals[0]
        s_roll = s_all[1:]
        failed = ~np.isfinite(s_roll[:, 0])
        n_failed[u] = int(failed.sum())
        roll_costs[u] = totals[1:]
        if failed.all():
            skipped[u] = True
            logger.warning("PI2 update %d skipped: none of the %d rollouts has a finite cost", u, k)
        else:
            if failed.any():
                logger.warning("PI2 update %d: %d of %d rollouts have non-finite costs (probability 0)",
                               u, n_failed[u], k)
            p = kern.probabilities(s_roll) if not failed.any() else probabilities(s_roll, s.h)
            theta = theta + kern.update(g_eps[1:], p)
        prev_thetas, prev_totals = new, totals[1:]
        logger.debug("PI2 update %d: noiseless cost %.6g, noise %s", u, curve[u], sigma)
    history[n_up] = theta
    _, last, _ = evaluate(theta[None])
    curve[n_up] = last[0]
    logger.info("PI2: %d updates x %d rollouts, cost %.6g -> %.6g", n_up, k, curve[0], curve[n_up])
    return LearningResult(dmp=dmp.with_(weights=theta), initial_dmp=dmp, weights=history, curve=curve,
                          noise=noise, rollout_costs=roll_costs, reused=reused, skipped=skipped,
                          n_failed=n_failed, settings=s, seed=seed, cost_name=_cost_name(fn))


def _cost_name(fn: Cost) -> str:
    if isinstance(fn, CallableCost):
        return str(getattr(fn.fn, "__name__", type(fn.fn).__name__))
    return type(fn).__name__
