"""2D-UAV point-stabilization MPC: aeroprim against do-mpc, the same problem in one run.

Problem (DESIGN.md, the paper's ref. [43]): dt 0.2 s, horizon 10, v in [-0.6, 0.6] m/s, w in [-pi/4, pi/4]
rad/s, Q = diag(1, 5, 0.1), R = diag(0.5, 0.05), x, y in [-2, 2] m, RK4 prediction (one step per sample),
no terminal cost, from (0, 0, 0) to (1.5, 1.5, 0), stop at ||x - goal|| <= 1e-2 or after 20 s. Both
controllers use IPOPT (CasADi 3.8.2) with print_level 0 and drive the same plant (aeroprim's RK4 with 10
substeps). The two closed loops run in lockstep, one sample of aeroprim then one of do-mpc, so that a change of
load on this shared machine hits both alike. Per-step times: "solve" is the wall time around the NLP solver
call, "step" the whole controller call (do-mpc's ``make_step``: bookkeeping included; aeroprim's
``MultipleShootingMPC.solve``).
"""

from __future__ import annotations

import logging
import math
import time
import warnings

import numpy as np

from aeroprim.control.mpc import MPCSettings, MultipleShootingMPC
from aeroprim.control.mpc._plant import Plant
from benchmarks._record import record
from benchmarks._timing import fmt_time

GOAL = np.array([1.5, 1.5, 0.0])
SETTINGS = MPCSettings()  # the reference setup, RK4 prediction


def _lockstep(step_fns: dict[str, object]) -> dict[str, dict[str, object]]:
    """Run the closed loops side by side, one sample of each in turn, until each reaches the goal or times out."""
    state = {name: {"plant": Plant(SETTINGS), "x": np.zeros(3), "solve": [], "step": [], "steps": 0, "done": False}
             for name in step_fns}
    for _ in range(SETTINGS.max_steps):
        for name, fn in step_fns.items():
            st = state[name]
            x = st["x"]
            if st["done"] or np.linalg.norm(x - GOAL) <= SETTINGS.goal_tolerance:  # type: ignore[operator]
                st["done"] = True
                continue
            t0 = time.perf_counter()
            u, t_solve = fn(x)  # type: ignore[operator]
            st["step"].append(time.perf_counter() - t0)  # type: ignore[attr-defined]
            st["solve"].append(t_solve)  # type: ignore[attr-defined]
            st["x"] = st["plant"].step(x, u)[-1]  # type: ignore[attr-defined]
            st["steps"] += 1  # type: ignore[operator]
        if all(st["done"] for st in state.values()):
            break
    out = {}
    for name, st in state.items():
        err = float(np.linalg.norm(st["x"] - GOAL))  # type: ignore[operator]
        out[name] = {"steps": st["steps"], "reached": err <= SETTINGS.goal_tolerance, "error": err,
                     "solve": np.array(st["solve"]), "step": np.array(st["step"])}
    return out


def bench_aeroprim() -> tuple[object, float]:
    """aeroprim's controller step and its build time."""
    t0 = time.perf_counter()
    mpc = MultipleShootingMPC(SETTINGS)
    build = time.perf_counter() - t0
    u_prev = np.zeros(2)

    def step(x: np.ndarray) -> tuple[np.ndarray, float]:
        nonlocal u_prev
        sol = mpc.solve(x, GOAL, u_prev=u_prev)
        u_prev = sol.inputs[0]
        return u_prev, sol.solve_time

    return step, build


def bench_do_mpc() -> tuple[object, float] | None:
    """do-mpc's controller step and its build time (None when do-mpc is not installed)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import casadi as ca
            import do_mpc
    except ImportError:
        return None
    logging.getLogger("do_mpc").setLevel(logging.ERROR)
    t0 = time.perf_counter()
    model = do_mpc.model.Model("discrete")
    px, py, beta = (model.set_variable("_x", n) for n in ("px", "py", "beta"))
    v, w = model.set_variable("_u", "v"), model.set_variable("_u", "w")
    h = SETTINGS.dt

    def f(s: ca.SX) -> ca.SX:
        return ca.vertcat(v * ca.cos(s[2]), v * ca.sin(s[2]), w)

    s0 = ca.vertcat(px, py, beta)
    k1 = f(s0)
    k2 = f(s0 + h / 2 * k1)
    k3 = f(s0 + h / 2 * k2)
    k4 = f(s0 + h * k3)
    nxt = s0 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    for i, name in enumerate(("px", "py", "beta")):
        model.set_rhs(name, nxt[i])
    model.setup()
    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = SETTINGS.horizon
    mpc.settings.t_step = h
    mpc.settings.store_full_solution = False
    mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": 0}
    q, r = SETTINGS.q, SETTINGS.r
    lterm = (q[0] * (px - GOAL[0]) ** 2 + q[1] * (py - GOAL[1]) ** 2 + q[2] * (beta - GOAL[2]) ** 2
             + r[0] * v**2 + r[1] * w**2)
    mpc.set_objective(lterm=lterm, mterm=ca.DM(0))
    mpc.set_rterm(v=0.0, w=0.0)
    for name, lim in (("px", 2.0), ("py", 2.0)):
        mpc.bounds["lower", "_x", name] = -lim
        mpc.bounds["upper", "_x", name] = lim
    mpc.bounds["lower", "_u", "v"], mpc.bounds["upper", "_u", "v"] = -0.6, 0.6
    mpc.bounds["lower", "_u", "w"], mpc.bounds["upper", "_u", "w"] = -math.pi / 4, math.pi / 4
    mpc.setup()
    mpc.x0 = np.zeros((3, 1))
    mpc.set_initial_guess()
    build = time.perf_counter() - t0
    solve_time = [0.0]
    solve = mpc.solve  # make_step calls self.solve(), which calls the nlpsol: time that call alone

    def timed_solve() -> None:
        t1 = time.perf_counter()
        solve()
        solve_time[0] = time.perf_counter() - t1

    mpc.solve = timed_solve

    def step(x: np.ndarray) -> tuple[np.ndarray, float]:
        u = np.asarray(mpc.make_step(x.reshape(3, 1))).ravel()
        stats = mpc.solver_stats
        if not stats["success"]:
            raise RuntimeError(f"do-mpc: IPOPT failed: {stats['return_status']}")
        return u, solve_time[0]

    return step, build


def main() -> None:
    a_step, a_build = bench_aeroprim()
    other = bench_do_mpc()
    runs = _lockstep({"aeroprim": a_step} if other is None else {"aeroprim": a_step, "do-mpc": other[0]})
    ours: dict[str, object] = {**runs["aeroprim"], "build": a_build}
    theirs: dict[str, object] | None = None if other is None else {**runs["do-mpc"], "build": other[1]}
    print("2D-UAV point stabilization, reference setup (dt 0.2 s, N 10, RK4), one closed loop each, in lockstep")
    print(f"{'':32s}{'aeroprim':>14s}{'do-mpc':>14s}{'do-mpc/aeroprim':>18s}")
    rows: list[tuple[str, str, str, str]] = []
    for key, label in (("steps", "samples to goal"), ("reached", "goal reached"), ("error", "final error (m)")):
        other = "n/a" if theirs is None else str(theirs[key] if key != "error" else f"{theirs[key]:.4f}")
        mine = str(ours[key] if key != "error" else f"{ours[key]:.4f}")
        rows.append((label, mine, other, ""))
    for key in ("solve", "step"):
        a = np.asarray(ours[key])
        for stat, fn in (("median", np.median), ("max", np.max)):
            mine_v = float(fn(a))
            if theirs is None:
                rows.append((f"{key} time per sample, {stat}", fmt_time(mine_v), "n/a", ""))
            else:
                other_v = float(fn(np.asarray(theirs[key])))
                rows.append((f"{key} time per sample, {stat}", fmt_time(mine_v), fmt_time(other_v),
                             f"{other_v / mine_v:.2f}x"))
    b_other = "n/a" if theirs is None else fmt_time(float(theirs["build"]))  # type: ignore[arg-type]
    rows.append(("build (NLP + solver)", fmt_time(float(ours["build"])), b_other, ""))  # type: ignore[arg-type]
    for label, mine, other, ratio in rows:
        print(f"{label:32s}{mine:>14s}{other:>14s}{ratio:>18s}")
    for key in ("solve", "step"):
        record("aeroprim", f"{key} time per sample, median", float(np.median(np.asarray(ours[key]))))
        if theirs is not None:
            record("do-mpc", f"{key} time per sample, median", float(np.median(np.asarray(theirs[key]))))
    if theirs is None:
        print("do-mpc not installed (make .venv-bench/.installed); aeroprim only")


if __name__ == "__main__":
    main()
