"""The multiple-shooting NLP of the 2D-UAV MPC, built once and solved with IPOPT at every sample.

Decision variables are the predicted states ``X = (x_0 .. x_N)`` and inputs ``U = (u_0 .. u_{N-1})``;
the dynamics ``x_{k+1} = F(x_k, u_k)`` and ``x_0 = x(t)`` are equality constraints (multiple shooting),
the state and input limits are simple bounds. Everything that changes from one sample to the next (the
measured state, the reference over the horizon, the last applied input) is an NLP parameter, so the
expression graph, its derivatives and the IPOPT instance are made once and reused.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from aeroprim._checks import check_array
from aeroprim._errors import ShapeError, SolverError
from aeroprim._interrupt import raise_if_interrupted
from aeroprim.control.mpc._dynamics import discrete_model
from aeroprim.control.mpc._guess import turn_drive_turn
from aeroprim.control.mpc._settings import MPCSettings, TrackingSettings

__all__ = ["MPCStep", "MultipleShootingMPC"]

logger = logging.getLogger(__name__)

_NX, _NU = 3, 2


@dataclass(frozen=True, eq=False)
class MPCStep:
    """The solution of one MPC sample.

    Attributes
    ----------
    states : ndarray, shape (N + 1, 3)
        Predicted states, ``states[0]`` is the measured state.
    inputs : ndarray, shape (N, 2)
        Optimal inputs; ``inputs[0]`` is applied.
    cost : float
        Optimal objective value.
    status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations.
    solve_time : float
        Wall time of the solver call in s.
    """

    states: np.ndarray
    inputs: np.ndarray
    cost: float
    status: str
    iterations: int
    solve_time: float


def _block(value: ArrayLike | None, name: str, rows: int, cols: int) -> np.ndarray:
    """A (cols,) vector held over ``rows`` or a full (rows, cols) array; ``None`` gives zeros."""
    if value is None:
        return np.zeros((rows, cols))
    arr = check_array(value, name, ndim=(1, 2))
    if arr.shape == (cols,):
        return np.broadcast_to(arr, (rows, cols)).copy()
    if arr.shape != (rows, cols):
        raise ShapeError(f"{name}: expected shape ({cols},) or ({rows}, {cols}), got {arr.shape}")
    return arr


class MultipleShootingMPC:
    """Multiple-shooting MPC of the 2D UAV with IPOPT, built once from ``settings``.

    Parameters
    ----------
    settings : MPCSettings or TrackingSettings

    Notes
    -----
    The objective is ``sum_k (x_k - r_k)' Q (x_k - r_k) + (u_k - ur_k)' R (u_k - ur_k)
    + (u_k - u_{k-1})' R_delta (u_k - u_{k-1}) + (x_N - r_N)' Q_terminal (x_N - r_N)`` with ``k = 0 .. N-1``,
    as in ref. [43] (which has no terminal term). With ``warm_start`` each solve starts from the previous
    solution shifted by one sample (last input repeated) and from its multipliers.
    """

    def __init__(self, settings: MPCSettings | TrackingSettings) -> None:
        self.settings = settings
        n = settings.horizon
        self._n = n
        step = discrete_model(settings.dt, settings.integrator)
        X = ca.SX.sym("X", _NX, n + 1)
        U = ca.SX.sym("U", _NU, n)
        x0 = ca.SX.sym("x0", _NX)
        u_prev = ca.SX.sym("u_prev", _NU)
        r_x = ca.SX.sym("r_x", _NX, n + 1)
        r_u = ca.SX.sym("r_u", _NU, n)
        q, r, rd, qt = (ca.DM(w) for w in (settings.q, settings.r, settings.r_delta, settings.q_terminal))
        cost = ca.SX(0)
        constraints = [X[:, 0] - x0]
        last = u_prev
        for k in range(n):
            ex, eu, du = X[:, k] - r_x[:, k], U[:, k] - r_u[:, k], U[:, k] - last
            cost += ca.dot(q * ex, ex) + ca.dot(r * eu, eu) + ca.dot(rd * du, du)
            constraints.append(X[:, k + 1] - step(X[:, k], U[:, k]))
            last = U[:, k]
        e_n = X[:, n] - r_x[:, n]
        cost += ca.dot(qt * e_n, e_n)
        if settings.terminal_constraint:
            constraints.append(e_n)
        params = ca.vertcat(x0, u_prev, ca.vec(r_x), ca.vec(r_u))
        nlp = {"x": ca.vertcat(ca.vec(X), ca.vec(U)), "f": cost, "g": ca.vertcat(*constraints), "p": params}
        ipopt: dict[str, Any] = {
            "print_level": 0,
            "sb": "yes",
            "tol": settings.tol,
            "max_iter": settings.max_iter,
        }
        # A cold solve (first sample, after reset) uses IPOPT's default barrier start; the warm solver
        # starts from the shifted primal-dual point with a small barrier parameter and little bound push,
        # which takes ~3 iterations per sample instead of ~8 on the reference setup.
        self._cold = ca.nlpsol("uav2d_mpc_cold", "ipopt", nlp, {"ipopt": ipopt, "print_time": False})
        self._warm = self._cold
        if settings.warm_start:
            warm = dict(
                ipopt,
                warm_start_init_point="yes",
                warm_start_bound_push=1e-9,
                warm_start_bound_frac=1e-9,
                warm_start_slack_bound_push=1e-9,
                warm_start_slack_bound_frac=1e-9,
                warm_start_mult_bound_push=1e-9,
                mu_init=1e-4,
            )
            self._warm = ca.nlpsol("uav2d_mpc_warm", "ipopt", nlp, {"ipopt": warm, "print_time": False})
        n_states = _NX * (n + 1)
        self._n_states = n_states
        lo_x = np.tile(np.asarray(settings.state_lower), n + 1)
        hi_x = np.tile(np.asarray(settings.state_upper), n + 1)
        self._lbx = np.concatenate([lo_x, np.tile(settings.input_lower, n)])
        self._ubx = np.concatenate([hi_x, np.tile(settings.input_upper, n)])
        self._n_g = int(nlp["g"].shape[0])
        self.reset()

    @property
    def horizon(self) -> int:
        """Prediction horizon N."""
        return self._n

    def reset(self) -> None:
        """Forget the previous solution (the next solve starts cold)."""
        self._w: np.ndarray | None = None
        self._lam_x: np.ndarray | None = None
        self._lam_g: np.ndarray | None = None

    def _cold_guess(self, x0: np.ndarray, goal: np.ndarray, r_u: np.ndarray) -> np.ndarray:
        cfg = self.settings
        if cfg.cold_start == "path":
            xs, us = turn_drive_turn(x0, goal, self._n, cfg.dt, cfg.v_limits, cfg.w_limits)
        else:
            xs, us = np.tile(x0, (self._n + 1, 1)), np.clip(r_u, cfg.input_lower, cfg.input_upper)
        return np.concatenate([xs.ravel(), us.ravel()])

    def _initial_guess(
        self, x0: np.ndarray, goal: np.ndarray, r_u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n, ns = self._n, self._n_states
        if self._w is None or self._lam_x is None or self._lam_g is None or not self.settings.warm_start:
            w = self._cold_guess(x0, goal, r_u)
            return w, np.zeros(self._lbx.size), np.zeros(self._n_g)
        xs = self._w[:ns].reshape(n + 1, _NX)
        us = self._w[ns:].reshape(n, _NU)
        xs = np.vstack([x0, xs[2:], xs[-1:]]) if n > 1 else np.vstack([x0, xs[-1:]])
        us = np.vstack([us[1:], us[-1:]])
        lxs = self._lam_x[:ns].reshape(n + 1, _NX)
        lus = self._lam_x[ns:].reshape(n, _NU)
        lam_x = np.concatenate([np.vstack([lxs[1:], lxs[-1:]]).ravel(), np.vstack([lus[1:], lus[-1:]]).ravel()])
        gd = self._lam_g[: _NX * (n + 1)].reshape(n + 1, _NX)
        lam_g = np.concatenate([np.vstack([gd[1:], gd[-1:]]).ravel(), self._lam_g[_NX * (n + 1):]])
        return np.concatenate([xs.ravel(), us.ravel()]), lam_x, lam_g

    def solve(
        self,
        x0: ArrayLike,
        x_ref: ArrayLike,
        u_ref: ArrayLike | None = None,
        u_prev: ArrayLike | None = None,
    ) -> MPCStep:
        """Solve the MPC problem of one sample.

        Parameters
        ----------
        x0 : array_like, shape (3,)
            Measured state ``(x, y, beta)``.
        x_ref : array_like, shape (3,) or (N + 1, 3)
            Reference state over the horizon (a goal is held).
        u_ref : array_like, shape (2,) or (N, 2), optional
            Reference input over the horizon; zero by default.
        u_prev : array_like, shape (2,), optional
            Input applied at the previous sample (for ``r_delta``); zero by default.

        Returns
        -------
        MPCStep

        Raises
        ------
        SolverError
            IPOPT did not converge (``status`` is its return status, e.g. ``Infeasible_Problem_Detected``).
        """
        n = self._n
        x = check_array(x0, "x0", shape=(_NX,))
        rx = _block(x_ref, "x_ref", n + 1, _NX)
        ru = _block(u_ref, "u_ref", n, _NU)
        up = np.zeros(_NU) if u_prev is None else check_array(u_prev, "u_prev", shape=(_NU,))
        solver = self._cold if self._w is None else self._warm
        w0, lam_x0, lam_g0 = self._initial_guess(x, rx[-1], ru)
        p = np.concatenate([x, up, rx.ravel(), ru.ravel()])
        t0 = time.perf_counter()
        sol = solver(x0=w0, p=p, lbx=self._lbx, ubx=self._ubx, lbg=0.0, ubg=0.0, lam_x0=lam_x0, lam_g0=lam_g0)
        raise_if_interrupted()  # IPOPT turns Ctrl-C into a status of its own; it must end the run
        elapsed = time.perf_counter() - t0
        stats = solver.stats()
        status = str(stats.get("return_status", "unknown"))
        w = np.asarray(sol["x"]).ravel()
        if not stats.get("success", False) or not np.all(np.isfinite(w)):
            self.reset()
            raise SolverError(f"MPC step from x0 = {x.tolist()} towards {rx[-1].tolist()} failed", status=status)
        self._w = w
        self._lam_x = np.asarray(sol["lam_x"]).ravel()
        self._lam_g = np.asarray(sol["lam_g"]).ravel()
        ns = self._n_states
        return MPCStep(
            states=w[:ns].reshape(n + 1, _NX),
            inputs=w[ns:].reshape(n, _NU),
            cost=float(sol["f"]),
            status=status,
            iterations=int(stats.get("iter_count", -1)),
            solve_time=elapsed,
        )
