"""PI^2, the paper's protocol (100 updates x 10 rollouts, reuse 5, 10 basis functions, eq. 47) on the UAV primitive.

No peer library offers PI^2 for DMPs (movement_primitives, pydmps and mp_pytorch have none), so there is no
like-for-like PI^2 peer. What is compared:

- the whole protocol: aeroprim's :func:`aeroprim.learning.learn` against aeroprim's own PI^2 arithmetic (its
  update functions) driving movement_primitives' rollouts, ``DMP.set_weights`` + ``DMP.open_loop`` (Cython RK4 at
  ``int_dt = 1 ms``, velocities by finite differences). That row is labelled for what it is: it measures what
  a user would get by pairing movement_primitives with a PI^2 written around it. The two end at different costs
  because they roll out different DMPs (formulation, forcing term, integration), not because the updates differ;
- the rollout cost inside one update (11 rollouts: theta and 10 noisy ones), the part a library does provide:
  aeroprim's fused batch against 11 ``open_loop`` calls.

Both on a 0.05 s grid over the demonstration's 6.8 s (137 steps); rows alternate in rounds (A B A B ...).
The whole-protocol peer row takes about 25 s a run on a quiet machine, so ``make bench`` measures it only with
``--full`` (``FULL=1``); the default compares the rollout cost inside one update.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from benchmarks._record import record
from benchmarks._timing import fmt_time, full, interleaved, summary

DT = 0.05


def _demo() -> tuple[np.ndarray, np.ndarray]:
    try:
        from aeroprim.experiments._figure6_figure9_mpc import uav_demonstrations

        run = uav_demonstrations(goals=((1.5, 1.5, 0.0),))[0]
        return np.asarray(run.t), np.asarray(run.states)
    except Exception:  # no CasADi here: the synthetic unicycle path of the same maneuver
        from aeroprim.io import synthetic_unicycle_demo

        return synthetic_unicycle_demo((1.5, 1.5, 0.0), duration=6.8)


def _mp_protocol(t: np.ndarray, y: np.ndarray, seed: int = 0) -> float:
    """PI^2 with movement_primitives rollouts, one per call; returns the final noiseless cost."""
    from movement_primitives.dmp import DMP as MPDMP

    from aeroprim.learning import Eq47Cost, PI2Settings, Trajectories, noise_schedule
    from aeroprim.learning._kernel import UpdateKernel

    s = PI2Settings(dt=DT)
    mp = MPDMP(n_dims=3, execution_time=float(t[-1]), dt=DT, n_weights_per_dim=10)
    mp.imitate(t, y)
    theta = mp.get_weights().reshape(3, 10)
    g = mp.forcing_term.design_matrix(np.arange(round(t[-1] / DT) + 1) * DT).T  # (n, B)
    n = g.shape[0]
    quad = np.full(n, DT)
    quad[[0, -1]] = DT / 2
    kern = UpdateKernel.build(g, g, quad, 1.0, s.h)
    cost = Eq47Cost()
    goal = y[-1]
    rng = np.random.default_rng(seed)
    sigma0 = 0.1 * np.abs(theta).max(axis=1)
    mult = noise_schedule(s)

    def costs(batch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ys = []
        for w in batch:
            mp.set_weights(w.reshape(-1))
            _, yk = mp.open_loop()
            ys.append(yk[:n])
        yy = np.stack(ys)
        traj = Trajectories(t=np.arange(n) * DT, y=yy, yd=np.gradient(yy, DT, axis=1), ydd=None, goal=goal,
                            step_weights=quad)
        terms = cost(traj)
        g_eps = kern.project(batch - theta[None])
        s_all, _ = kern.cost_to_go(theta, g_eps, terms.running, terms.terminal)
        return s_all, g_eps

    prev = None
    for u in range(s.n_updates):
        carry = s.n_reuse if u > 0 else 0
        new = theta[None] + rng.standard_normal((s.n_rollouts - carry, 3, 10)) * (sigma0 * mult[u])[None, :, None]
        if carry and prev is not None:
            new = np.concatenate([new, prev[0][np.argsort(prev[1])[:carry]]])
        s_all, g_eps = costs(np.concatenate([theta[None], new]))
        theta = theta + kern.update(g_eps[1:], kern.probabilities(s_all[1:]))
        prev = (new, s_all[1:, 0])
    return float(costs(theta[None])[0][0, 0])


def _mp_rollouts(t: np.ndarray, y: np.ndarray, thetas: np.ndarray) -> Callable[[], object]:
    """11 rollouts through movement_primitives (what one update of the protocol above needs)."""
    from movement_primitives.dmp import DMP as MPDMP

    mp = MPDMP(n_dims=3, execution_time=float(t[-1]), dt=DT, n_weights_per_dim=10)
    mp.imitate(t, y)

    def run() -> object:
        out = []
        for w in thetas:
            mp.set_weights(w.reshape(-1))
            out.append(mp.open_loop()[1])
        return out

    return run


def main() -> None:
    """Print the medians of the whole protocol and of one update's rollouts, interleaved."""
    from aeroprim.learning import Eq47Cost, LinearRoller, PI2Settings, learn
    from aeroprim.primitives import DMPParams, fit_dmp

    t, y = _demo()
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=10)).dmp
    settings = PI2Settings(dt=DT)
    cost = Eq47Cost()
    res = learn(dmp, cost, settings, rng=0)
    roller = LinearRoller.build(dmp, DT)
    thetas = dmp.weights[None] + np.random.default_rng(0).normal(size=(11, 3, 10))
    whole: dict[str, Callable[[], object]] = {"aeroprim learn (fused batch)": lambda: learn(dmp, cost, settings, rng=0)}
    inner: dict[str, Callable[[], object]] = {"aeroprim, 11 rollouts (fused)": lambda: roller.roll_projected(thetas)}
    notes = {"aeroprim learn (fused batch)": f"{res.initial_cost:.4g} -> {res.final_cost:.4g}"}
    try:
        inner["movement_primitives, 11 open_loop calls"] = _mp_rollouts(t, y, thetas)
        if full():
            final = _mp_protocol(t, y)
            whole["aeroprim PI^2 arithmetic + movement_primitives rollouts"] = lambda: _mp_protocol(t, y)
            notes["aeroprim PI^2 arithmetic + movement_primitives rollouts"] = f"-> {final:.4g}"
        else:
            print("(the whole-protocol peer row, aeroprim's PI^2 around movement_primitives' rollouts: --full)")
    except ImportError:
        print("movement_primitives not installed (make bench): aeroprim only")
    n = round(dmp.duration / DT) + 1
    print(f"PI^2 protocol: {settings.n_updates} updates x {settings.n_rollouts} rollouts, reuse {settings.n_reuse}, "
          f"10 basis x 3 dims,\n{n} steps (dt {DT} s), eq. 47; no peer library offers PI^2")
    print(f"{'implementation':<58} {'median':>10} {'spread':>7} {'ratio':>7}  cost")
    groups = (("whole protocol", whole, 3, 0.0), ("one update's rollouts", inner, 7, 0.05))
    for title, group, rounds, min_time in groups:
        samples = interleaved(group, rounds=rounds, min_time=min_time)
        base = summary(next(iter(samples.values())))[0]
        print(title)
        for name, sm in samples.items():
            med, spread = summary(sm)
            print(f"  {name:<56} {fmt_time(med):>10} {spread:>6.0%} {med / base:>6.1f}x  {notes.get(name, '')}")
            record(title, name, med, note=f"{med / base:.1f}x" if med != base else "")


if __name__ == "__main__":
    main()
