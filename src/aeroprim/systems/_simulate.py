"""Open- and closed-loop simulation of a :class:`~aeroprim.systems.System`: fixed-step RK4 and adaptive solve_ivp.

Inputs are given either as a policy ``u = policy(t, x)`` (vectorized over a batch of states) or as an
array of piecewise-constant inputs, one per step (zero-order hold). The applied input is projected on the
admissible set with :meth:`System.saturate` unless ``saturate=False``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from aeroprim._checks import check_array, check_choice, check_increasing, check_positive
from aeroprim._errors import DivergenceError, ShapeError, SolverError
from aeroprim.systems._base import System

__all__ = ["Policy", "Trajectory", "simulate"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
#: A feedback law: time (s) and state (..., n) -> input (..., m).
Policy = Callable[[float, FloatArray], ArrayLike]


@dataclass(frozen=True)
class Trajectory:
    """A simulated trajectory.

    Attributes
    ----------
    t : ndarray, shape (N,)
    x : ndarray, shape (N, n) or (..., N, n) for a batch of initial states
    u : ndarray, shape (N, m) or (..., N, m)
        Applied (saturated) input; ``u[k]`` acts on ``[t[k], t[k+1])``; the last row is the policy's
        value at the final state (not applied).
    u_requested : ndarray, same shape as ``u``
        The input before saturation.
    state_names, input_names : tuple of str
    method : str
        ``"rk4"`` or ``"solve_ivp"``.
    """

    t: FloatArray
    x: FloatArray
    u: FloatArray
    u_requested: FloatArray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    method: str

    @property
    def n_saturated(self) -> int:
        """Number of time steps (over the batch) at which at least one input was clipped."""
        return int(np.sum(np.any(np.abs(self.u - self.u_requested) > 1e-12, axis=-1)[..., :-1]))


def _input_source(
    system: System, inputs: Policy | ArrayLike, n_steps: int
) -> Callable[[int, float, FloatArray], FloatArray]:
    if callable(inputs):
        policy = inputs

        def from_policy(k: int, t: float, x: FloatArray) -> FloatArray:
            return system.check_input(np.asarray(policy(t, x), dtype=np.float64), "policy(t, x)")

        return from_policy
    arr = check_array(inputs, "inputs", ndim=(1, 2))
    if arr.ndim == 1:
        arr = np.broadcast_to(system.check_input(arr, "inputs"), (n_steps, system.n_inputs))
    if arr.shape[-1] != system.n_inputs or arr.shape[0] not in (n_steps - 1, n_steps):
        raise ShapeError(
            f"inputs: expected shape ({n_steps - 1}, {system.n_inputs}) (one input per step), got {arr.shape}"
        )
    table = np.asarray(arr)

    def from_table(k: int, t: float, x: FloatArray) -> FloatArray:
        return np.broadcast_to(table[min(k, table.shape[0] - 1)], (*x.shape[:-1], system.n_inputs))

    return from_table


def _integrate(
    system: System,
    source: Callable[[int, float, FloatArray], FloatArray],
    tt: FloatArray,
    xs: FloatArray,
    us: FloatArray,
    ureq: FloatArray,
    *,
    saturate: bool,
    method: str,
    rtol: float,
    atol: float,
) -> None:
    """Fill ``xs``, ``us`` and ``ureq`` step by step; DivergenceError at the first non-finite state."""
    n_steps = tt.size
    for k in range(n_steps):
        xk = xs[k]
        uk_req = source(k, float(tt[k]), xk)
        uk = system.saturate(uk_req) if saturate else uk_req
        ureq[k] = uk_req
        us[k] = uk
        if k == n_steps - 1:
            break
        h = float(tt[k + 1] - tt[k])
        if method == "rk4":
            xs[k + 1] = system.step_rk4(xk, uk, h, check=False)
        else:
            u_hold = uk

            def rhs(_t: float, y: FloatArray, u_hold: FloatArray = u_hold) -> FloatArray:
                return system.f(y, u_hold, check=False)

            sol = solve_ivp(rhs, (tt[k], tt[k + 1]), xk, method="RK45", rtol=rtol, atol=atol)
            if not sol.success:
                raise SolverError(f"solve_ivp failed on [{tt[k]:.6g}, {tt[k + 1]:.6g}] s", status=str(sol.message))
            xs[k + 1] = sol.y[:, -1]
        if not np.all(np.isfinite(xs[k + 1])):
            raise DivergenceError(f"simulation of {system.name}: the state became non-finite", time=float(tt[k + 1]))


def simulate(
    system: System,
    x0: ArrayLike,
    inputs: Policy | ArrayLike,
    t: ArrayLike,
    *,
    method: str = "rk4",
    saturate: bool = True,
    rtol: float = 1e-8,
    atol: float = 1e-10,
) -> Trajectory:
    """Simulate ``x' = f(x, u)`` from ``x0`` on the time grid ``t``.

    Parameters
    ----------
    system : System
    x0 : array_like, shape (n,) or (B, n)
        Initial state(s); a batch is integrated at once (``method="rk4"`` only).
    inputs : callable or array_like
        ``policy(t, x) -> u`` with ``x`` of shape (..., n) and ``u`` of shape (..., m); or an array of
        shape (N-1, m) (one input per step, held constant), or (m,) (constant).
    t : array_like, shape (N,)
        Strictly increasing time grid (s). RK4 takes one step per interval; solve_ivp reports the
        solution at these times and holds the input constant over each interval (sample and hold).
    method : {"rk4", "solve_ivp"}
    saturate : bool
        Project inputs on the admissible set before applying them.
    rtol, atol : float
        Tolerances of solve_ivp (RK45).

    Returns
    -------
    Trajectory

    Raises
    ------
    DivergenceError
        The state left the finite numbers.
    SolverError
        solve_ivp failed.
    """
    check_choice(method, "method", ("rk4", "solve_ivp"))
    tt = check_increasing(t, "t")
    x_init = system.check_state(x0, "x0")
    if x_init.ndim > 2:
        raise ShapeError(f"x0: expected shape (n,) or (B, n), got {x_init.shape}")
    if method == "solve_ivp" and x_init.ndim != 1:
        raise ShapeError(f"x0: method='solve_ivp' integrates one initial state of shape (n,), got {x_init.shape}")
    check_positive(rtol, "rtol")
    check_positive(atol, "atol")
    n_steps = tt.size
    source = _input_source(system, inputs, n_steps)
    xs = np.empty((n_steps, *x_init.shape))
    us = np.empty((n_steps, *x_init.shape[:-1], system.n_inputs))
    ureq = np.empty_like(us)
    xs[0] = x_init
    with np.errstate(over="ignore", invalid="ignore"):  # a blow-up is reported as DivergenceError below
        _integrate(system, source, tt, xs, us, ureq, saturate=saturate, method=method, rtol=rtol, atol=atol)
    # time-major -> batch-first
    x_out = np.moveaxis(xs, 0, -2) if x_init.ndim == 2 else xs
    u_out = np.moveaxis(us, 0, -2) if x_init.ndim == 2 else us
    r_out = np.moveaxis(ureq, 0, -2) if x_init.ndim == 2 else ureq
    logger.debug("simulated %s over %d steps with %s", system.name, n_steps, method)
    return Trajectory(
        t=tt,
        x=x_out,
        u=u_out,
        u_requested=r_out,
        state_names=system.state_names,
        input_names=system.input_names,
        method=method,
    )
