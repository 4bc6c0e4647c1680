"""Sizes the user controls on the command line, checked against the memory and time budgets before any work.

Each check turns options into an estimate of the dominant arrays (bytes) or of the work (seconds, from a
per-unit cost measured on the reference machine and rounded up) and refuses what does not fit with a message
naming the options, the need and the largest value that fits (see :mod:`aeroprim._budget`).

Estimates (float64 = 8 bytes):

* fitting (``imitate``): the basis matrix and its weighted copy, ``2 n B``, the Gram matrix ``B^2`` and the
  rollout that measures the imitation error, ``8 n D`` numbers;
* learning (``learn``): ``K = rollouts + reuse`` noisy rollouts of ``n = duration / dt + 1`` steps in ``D``
  dimensions, held about ten times over (positions, velocities, accelerations, projected noise, costs), the
  weight history ``(updates + 1) D B`` and the basis ``4 n B``;
* MPC (``mpc stabilize`` / ``track``): ``max_time / dt`` solves of an NLP with ``horizon`` stages; a solve
  costs about 0.1 ms per stage (measured: 0.06 ms at horizon 640) and its NLP about 20 KiB per stage.
"""

from __future__ import annotations

import math

from aeroprim._budget import check_memory, check_time, memory_budget, time_budget
from aeroprim._errors import ValidationError

__all__ = ["MAX_DURATION", "check_duration", "check_fit_size", "check_learn_size", "check_mpc_size"]

#: Longest primitive duration the CLI accepts, s: 10,000,000 rollout steps at the default 0.01 s.
MAX_DURATION = 1.0e5
_MPC_SECONDS_PER_STAGE = 1.0e-4
_MPC_BYTES_PER_STAGE = 20 * 2**10


def _count(n: float) -> str:
    return f"{n:,.0f}" if n < 1e15 else f"{n:.3g}"


def check_duration(duration: float, option: str = "--duration") -> float:
    """``duration`` (s) if positive, finite and at most :data:`MAX_DURATION`."""
    if not (math.isfinite(duration) and 0.0 < duration <= MAX_DURATION):
        raise ValidationError(f"{option}: expected a duration in (0, {MAX_DURATION:g}] s (a primitive is rolled out "
                              f"at 0.01 s steps, at most 10,000,000 of them), got {duration:g}")
    return duration


def check_fit_size(n_samples: int, n_dims: int, n_basis: int) -> None:
    """``imitate``: ``--n-basis`` against the demonstration's samples and dimensions."""
    need = 8.0 * (2.0 * n_samples * n_basis + float(n_basis) ** 2 + 8.0 * n_samples * n_dims)
    spare = memory_budget() / 8.0 - 8.0 * n_samples * n_dims
    largest = int(max(0.0, -n_samples + math.sqrt(n_samples**2 + max(spare, 0.0)))) if spare > 0 else 0
    check_memory(need, f"--n-basis {n_basis} with {_count(n_samples)} samples of {n_dims} dimension(s)",
                 f"at most {largest:,} basis functions" if largest >= 1 else "no basis functions")


def check_learn_size(n_dims: int, n_basis: int, duration: float, dt: float, rollouts: int, reuse: int,
                     updates: int) -> None:
    """``learn``: rollouts x steps x dimensions (``--rollouts``, ``--reuse``, ``--dt``) and ``--updates``."""
    if not (math.isfinite(dt) and dt > 0):
        raise ValidationError(f"--dt: expected a finite step > 0 s, got {dt:g}")
    if dt > duration:
        raise ValidationError(f"--dt: expected a step no longer than the primitive ({duration:g} s), got {dt:g}")
    n = duration / dt + 1.0
    k = float(rollouts + reuse)
    need = 8.0 * (10.0 * k * n * n_dims + (updates + 1.0) * n_dims * n_basis + 4.0 * n * n_basis)
    per_step = 8.0 * (10.0 * k * n_dims + 4.0 * n_basis)
    largest_steps = (memory_budget() - 8.0 * (updates + 1.0) * n_dims * n_basis) / per_step
    smallest_dt = duration / max(largest_steps - 1.0, 1.0)
    check_memory(need, f"--dt {dt:g} s over the {duration:g} s primitive ({_count(n)} steps) with "
                       f"{rollouts + reuse} rollouts (--rollouts + --reuse) in {n_dims} dimension(s)",
                 f"--dt >= {smallest_dt:.3g} s" if largest_steps > 2 else "no step")


def check_mpc_size(dt: float, horizon: int, run_time: float) -> None:
    """``mpc``: ``run_time / --dt`` solves of a ``--horizon``-stage NLP, against the time and memory budgets."""
    steps = math.ceil(run_time / dt) if dt > 0 else math.inf
    check_memory(float(horizon) * _MPC_BYTES_PER_STAGE, f"--horizon {horizon:,}",
                 f"at most {int(memory_budget() // _MPC_BYTES_PER_STAGE):,} stages")
    seconds = steps * horizon * _MPC_SECONDS_PER_STAGE
    largest = int(time_budget() / (_MPC_SECONDS_PER_STAGE * max(steps, 1)))
    check_time(seconds, f"{_count(steps)} MPC solves ({run_time:g} s at --dt {dt:g}) with --horizon {horizon:,}",
               f"at most --horizon {largest:,} (or a larger --dt)" if largest >= 1 else "only a larger --dt would")
