"""DMP fit and rollout: aeroprim against movement_primitives, pydmps and mp_pytorch, the same work, interleaved.

Workload: a 3-D demonstration of 1000 samples over 1 s, 50 basis functions, rollouts of 1000 steps. Every row
measures the same outputs for every library (positions only where the library can give positions alone; else
full against full, and the row says what each one returns), batches are measured, never multiplied, and the
implementations of a row alternate in rounds (A B C A B C ...) so that a change of load hits all alike. The
ratio is the peer's median over aeroprim's; the spread is (max - min) / median over the rounds.

- movement_primitives ``DMP.open_loop`` (its Cython RK4 or Euler, the faster) integrates y and y' and returns y;
- pydmps ``DMPs_discrete.rollout`` integrates and returns y, y', y'';
- mp_pytorch (CPU torch, one intra-op thread) ``ProDMP.get_traj_pos``: closed form, positions only, batched;
  ``DMP.get_traj_pos``: Euler in torch over the batch, positions (it also fills velocities).
movement_primitives and pydmps have no batch API: their batch rows run a Python loop over the batch (the
only way they offer), at 100 rollouts; larger batches would take minutes for them and are not run. mp_pytorch's
ProDMP is run up to 1,000 rollouts (seconds per call on this machine); 10,000 rows are aeroprim's alone.
"""

from __future__ import annotations

import copy
from collections.abc import Callable

import numpy as np

from aeroprim.primitives import DMPParams, clear_operator_cache, fit_dmp, rollout_batch, rollout_buffer
from benchmarks import _machine
from benchmarks._record import record
from benchmarks._timing import fmt_time, interleaved, summary

N_SAMPLES, N_BASIS, DURATION, N_DIMS = 1000, 50, 1.0, 3
DT = DURATION / (N_SAMPLES - 1)
Case = dict[str, Callable[[], object]]


def demo() -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, DURATION, N_SAMPLES)
    s = t / DURATION
    y = np.stack([np.sin(2 * np.pi * s) + s, 1 - np.cos(np.pi * s), s**2], axis=1)
    return t, y


def _weights(dmp_weights: np.ndarray, n: int, seed: int = 0) -> np.ndarray:
    return dmp_weights[None] + np.random.default_rng(seed).normal(0.0, 1.0, size=(n, *dmp_weights.shape))


class Peers:
    """The other libraries, each set up once on the same demonstration (None where not installed)."""

    def __init__(self, t: np.ndarray, y: np.ndarray) -> None:
        self.t, self.y = t, y
        self.mp = self._movement_primitives()
        self.pydmps = self._pydmps()
        self.torch = self._mp_pytorch()

    def _movement_primitives(self) -> object | None:
        try:
            from movement_primitives.dmp import DMP
        except ImportError:
            return None
        dmp = DMP(n_dims=N_DIMS, execution_time=DURATION, dt=DT, n_weights_per_dim=N_BASIS)
        dmp.imitate(self.t, self.y)
        dmp.configure(start_y=self.y[0], goal_y=self.y[-1])
        return dmp

    def _pydmps(self) -> object | None:
        try:
            from pydmps.dmp_discrete import DMPs_discrete
        except ImportError:
            return None
        dmp = DMPs_discrete(n_dmps=N_DIMS, n_bfs=N_BASIS, dt=1.0 / N_SAMPLES)
        dmp.imitate_path(self.y.T.copy())
        return dmp

    def _mp_pytorch(self) -> dict[str, object] | None:
        try:
            import torch
            from mp_pytorch.mp import MPFactory
        except ImportError:
            return None
        # One intra-op thread: like aeroprim's one BLAS thread per product, and it avoids the spin-wait stalls that
        # a second thread suffers on a busy machine (the condition of the independent run in issue 20).
        torch.set_num_threads(1)
        out: dict[str, object] = {"torch": torch, "factory": MPFactory, "threads": torch.get_num_threads()}
        return out

    def torch_mp(self, kind: str, dtype: str) -> object:
        """A new mp_pytorch ProDMP or DMP with aeroprim's basis count, damping and duration.

        ProDMP's construction precomputes its basis (seconds; like aeroprim's operator, not timed): built once
        per kind and dtype, then copied for each row.
        """
        assert self.torch is not None
        key = f"{kind}-{dtype}"
        if key not in self.torch:
            self.torch[key] = self._new_torch_mp(kind, dtype)
        return copy.deepcopy(self.torch[key])

    def _new_torch_mp(self, kind: str, dtype: str) -> object:
        assert self.torch is not None
        torch = self.torch["torch"]
        tdt = torch.float64 if dtype == "float64" else torch.float32  # type: ignore[attr-defined]
        if kind == "dmp":
            args = {"num_basis": N_BASIS, "basis_bandwidth_factor": 2, "num_basis_outside": 0, "alpha": 25,
                    "alpha_phase": 3, "dt": DT, "weights_scale": 1.0, "goal_scale": 1.0}
            return self.torch["factory"].init_mp(kind, args, num_dof=N_DIMS, tau=DURATION,  # type: ignore[attr-defined]
                                                 dtype=tdt)
        from mp_pytorch.basis_gn import ProDMPBasisGenerator
        from mp_pytorch.mp import ProDMP
        from mp_pytorch.phase_gn import ExpDecayPhaseGenerator

        # Its basis precomputation is quadratic in its length: one duration (every time asked lies in it)
        # instead of the factory's six.
        phase = ExpDecayPhaseGenerator(tau=DURATION, alpha_phase=3, dtype=tdt)
        basis = ProDMPBasisGenerator(phase, num_basis=N_BASIS, basis_bandwidth_factor=2, num_basis_outside=0,
                                     dt=DT, alpha=25, pre_compute_length_factor=1, dtype=tdt)
        return ProDMP(basis, num_dof=N_DIMS, weights_scale=1.0, goal_scale=1.0, dtype=tdt)

    def torch_rollout(self, kind: str, dtype: str, n: int) -> Callable[[], object] | None:
        """mp_pytorch positions of ``n`` parameter sets (new parameters every call, as aeroprim gets)."""
        if self.torch is None:
            return None
        torch = self.torch["torch"]
        mp = self.torch_mp(kind, dtype)
        tdt = torch.float64 if dtype == "float64" else torch.float32  # type: ignore[attr-defined]
        rng = np.random.default_rng(1)
        params = torch.as_tensor(rng.normal(size=(n, N_DIMS * (N_BASIS + 1))) * 50, dtype=tdt)  # type: ignore[attr-defined]
        times = torch.as_tensor(np.tile(self.t, (n, 1)), dtype=tdt)  # type: ignore[attr-defined]
        y0 = torch.as_tensor(np.tile(self.y[0], (n, 1)), dtype=tdt)  # type: ignore[attr-defined]
        mp.update_inputs(times=times, params=params, init_time=times[:, 0], init_pos=y0,  # type: ignore[attr-defined]
                         init_vel=torch.zeros_like(y0))  # type: ignore[attr-defined]

        def run() -> object:
            mp.update_inputs(params=params)  # type: ignore[attr-defined]
            return mp.get_traj_pos()  # type: ignore[attr-defined]

        return run

    def mp_open_loop(self, n: int) -> Callable[[], object] | None:
        if self.mp is None:
            return None
        mp = self.mp
        base = mp.get_weights()  # type: ignore[attr-defined]
        ws = _weights(base, n)
        import time

        step = "rk4-cython"
        best = float("inf")
        for s in ("rk4-cython", "euler-cython"):
            t0 = time.perf_counter()
            mp.open_loop(step_function=s)  # type: ignore[attr-defined]
            if time.perf_counter() - t0 < best:
                best, step = time.perf_counter() - t0, s

        def run() -> object:
            out = []
            for w in ws:
                mp.set_weights(w)  # type: ignore[attr-defined]
                out.append(mp.open_loop(step_function=step)[1])  # type: ignore[attr-defined]
            return out

        return run

    def pydmps_rollout(self, n: int) -> Callable[[], object] | None:
        if self.pydmps is None:
            return None
        dmp = self.pydmps
        ws = _weights(np.asarray(dmp.w), n)  # type: ignore[attr-defined]

        def run() -> object:
            out = []
            for w in ws:
                dmp.w = w  # type: ignore[attr-defined]
                out.append(dmp.rollout(timesteps=N_SAMPLES))  # type: ignore[attr-defined]
            return out

        return run


def _cases(t: np.ndarray, y: np.ndarray, peers: Peers) -> list[tuple[str, Case, int]]:
    params = DMPParams(n_basis=N_BASIS)
    dmp = fit_dmp(t, y, params=params, evaluate=False).dmp
    cases: list[tuple[str, Case, int]] = []

    def fit_cold() -> object:
        clear_operator_cache()
        return fit_dmp(t, y, params=params, evaluate=False)

    # The peers all regress the forcing term on the demonstration: aeroprim's method="forcing" is the like-for-like
    # row (the ratio's base); its default fits in trajectory space (the rolled-out primitive matches the demo).
    fit: Case = {"aeroprim, forcing regression": lambda: fit_dmp(t, y, params=params, method="forcing",
                                                                  evaluate=False),
                 "aeroprim, trajectory space (default)": lambda: fit_dmp(t, y, params=params, evaluate=False),
                 "aeroprim, trajectory, operator rebuilt": fit_cold}
    if peers.mp is not None:
        fit["movement_primitives"] = lambda: peers.mp.imitate(t, y)  # type: ignore[attr-defined]
    if peers.pydmps is not None:
        fit["pydmps"] = lambda: peers.pydmps.imitate_path(y.T.copy())  # type: ignore[attr-defined]
    if peers.torch is not None:
        torch = peers.torch["torch"]
        tt = torch.as_tensor(t[None], dtype=torch.float64)  # type: ignore[attr-defined]
        yy = torch.as_tensor(y[None], dtype=torch.float64)  # type: ignore[attr-defined]
        pro = peers.torch_mp("prodmp", "float64")
        fit["mp_pytorch ProDMP f64"] = lambda: pro.learn_mp_params_from_trajs(tt, yy)  # type: ignore[attr-defined]
    cases.append(("fit (1000 samples, 3-D, 50 bases)", fit, 5))

    def cold() -> object:
        clear_operator_cache()
        return rollout_batch(dmp, dt=DT, derivatives=False)

    one: Case = {"aeroprim": lambda: rollout_batch(dmp, dt=DT, derivatives=False),
                 "aeroprim, operator rebuilt": cold}
    for label, fn in (("mp_pytorch ProDMP f64", peers.torch_rollout("prodmp", "float64", 1)),
                      ("mp_pytorch DMP f64 (Euler)", peers.torch_rollout("dmp", "float64", 1)),
                      ("movement_primitives (y, y')", peers.mp_open_loop(1))):
        if fn is not None:
            one[label] = fn
    cases.append(("one rollout, positions", one, 5))

    full: Case = {"aeroprim (y, y', y'')": lambda: rollout_batch(dmp, dt=DT)}
    fn = peers.pydmps_rollout(1)
    if fn is not None:
        full["pydmps (y, y', y'')"] = fn
    cases.append(("one rollout, y, y', y''", full, 5))

    w100 = _weights(dmp.weights, 100)
    b100: Case = {"aeroprim": lambda: rollout_batch(dmp, weights=w100, dt=DT, derivatives=False)}
    for label, fn in (("mp_pytorch ProDMP f64", peers.torch_rollout("prodmp", "float64", 100)),
                      ("mp_pytorch DMP f64 (Euler)", peers.torch_rollout("dmp", "float64", 100)),
                      ("movement_primitives loop (y, y')", peers.mp_open_loop(100)),
                      ("pydmps loop (y, y', y'')", peers.pydmps_rollout(100))):
        if fn is not None:
            b100[label] = fn
    cases.append(("batch of 100, positions", b100, 2))

    for n in (1000, 10_000):
        w = _weights(dmp.weights, n)
        buf64 = rollout_buffer(n, N_SAMPLES, N_DIMS)
        buf32 = rollout_buffer(n, N_SAMPLES, N_DIMS, dtype=np.float32)
        batch: Case = {
            "aeroprim f64": lambda w=w: rollout_batch(dmp, weights=w, dt=DT, derivatives=False),
            "aeroprim f64, out=": lambda w=w, b=buf64: rollout_batch(dmp, weights=w, dt=DT, derivatives=False, out=b),
            "aeroprim f32, out=": lambda w=w, b=buf32: rollout_batch(dmp, weights=w, dt=DT, derivatives=False, out=b),
        }
        if n == 1000:  # mp_pytorch takes seconds per call here: 10,000 at once would take minutes per round
            for label, fn in (("mp_pytorch ProDMP f64", peers.torch_rollout("prodmp", "float64", n)),
                              ("mp_pytorch ProDMP f32", peers.torch_rollout("prodmp", "float32", n))):
                if fn is not None:
                    batch[label] = fn
        cases.append((f"batch of {n:,}, positions", batch, 2 if n == 1000 else 3))
    return cases


def _float32_error(t: np.ndarray, y: np.ndarray) -> float:
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=N_BASIS), evaluate=False).dmp
    w = _weights(dmp.weights, 1000)
    a = rollout_batch(dmp, weights=w, dt=DT, derivatives=False).y
    b = rollout_batch(dmp, weights=w, dt=DT, derivatives=False, dtype=np.float32).y
    return float(np.abs(b - a).max() / np.abs(a).max())


def main() -> None:
    t, y = demo()
    peers = Peers(t, y)
    if peers.torch is not None:
        print(f"mp_pytorch on CPU torch {peers.torch['torch'].__version__}, "  # type: ignore[attr-defined]
              f"{peers.torch['threads']} threads")
    missing = [n for n, v in (("movement_primitives", peers.mp), ("pydmps", peers.pydmps),
                              ("mp_pytorch", peers.torch)) if v is None]
    if missing:
        print(f"not installed (make bench builds .venv-bench with them): {', '.join(missing)}")
    print(f"{'case / implementation':<44s}{'median':>11s}{'spread':>8s}{'ratio':>9s}")
    rates: dict[str, float] = {}
    for title, case, rounds in _cases(t, y, peers):
        samples = interleaved(case, rounds=rounds, min_time=0.02 if rounds > 3 else 0.0)
        print(title)
        base_name = next(iter(case))
        base = summary(samples[base_name])[0]
        for name, s in samples.items():
            med, spread = summary(s)
            ref = base
            if "f32" in name and any("aeroprim f32" in k for k in samples):
                ref = summary(samples["aeroprim f32, out="])[0]
            ratio = "" if name.startswith("aeroprim") else f"{med / ref:.1f}x"
            print(f"  {name:<42s}{fmt_time(med):>11s}{spread:>7.0%}{ratio:>9s}")
            record(title, name, med, note=ratio and f"{ratio} aeroprim's time")
            if title.startswith("batch of 1") and name.startswith("aeroprim f"):
                n = int(title.split()[2].replace(",", ""))
                rates[f"{n:,} {name[9:]}"] = n / med
    _machine.measure.cache_clear()  # the limits from figures measured now, right after the rows
    mach = _machine.measure()
    m, k, n = _machine.SKINNY
    print(f"\nmachine now: write {mach.first_touch / 1e9:.2f} GB/s first touch, {mach.rewrite / 1e9:.2f} GB/s "
          f"rewrite;\nskinny {m}x{k}x{n} product {mach.best_skinny('float64') / 1e9:.1f} GFLOP/s float64, "
          f"{mach.best_skinny('float32') / 1e9:.1f} float32 (best of 1 and {mach.cores} threads); peak "
          f"{mach.peak_flops('float64') / 1e9:.1f} / {mach.peak_flops('float32') / 1e9:.1f} GFLOP/s (square or "
          f"skinny product on {mach.cores} cores, or {mach.cores} x its one-thread rate)")
    print("limit = 1 / max(flops per rollout / peak rate, bytes per rollout / write bandwidth)")
    print("batched positions, rollouts/s against that limit (first touch for new arrays, rewrite for out=):")
    for key, rate in rates.items():
        dtype = "float32" if "f32" in key else "float64"
        limit = mach.rollouts_limit(N_SAMPLES, N_DIMS, N_BASIS, dtype, reused="out=" in key)
        print(f"  {key:<24s}{rate:>12,.0f}/s  limit {limit:>10,.0f}/s  achieved/limit {rate / limit:5.2f}")
        record("batched positions against the machine's limit", key, rate, "rollouts/s",
               note=f"{rate / limit:.2f} of the limit")
    print(f"float32 against float64 (1,000 rollouts): max |error| / max |y| = {_float32_error(t, y):.1e}")


if __name__ == "__main__":
    main()
