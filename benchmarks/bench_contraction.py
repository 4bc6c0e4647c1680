"""Contraction certificates: the UAV closed loop (IO linearization, eqs. 43-46) along a 100-point trajectory.

No other Python library certifies contraction (TIRA is MATLAB), so the comparisons are against the
straightforward ways of doing the same in this process: one SDP with every Jacobian's LMI instead of
constraint generation, and a Python loop over matrices instead of the batched matrix measure.
Target: the whole certificate (simulation, Jacobians, metric search, bounds) under 1 s.
"""

from __future__ import annotations

import numpy as np

from aeroprim.analysis import certify_closed_loop, certify_trajectory, find_metric, matrix_measure
from aeroprim.control import Reference, UnicycleIOLGains, UnicycleIOLinearization
from aeroprim.systems import get_system
from benchmarks._record import record
from benchmarks._timing import fmt_time, median_seconds


def _setup():
    t = np.linspace(0.0, 10.0, 100)
    ref = Reference.from_samples(t, np.stack([0.3 * t, 0.5 * np.sin(0.2 * t)], 1), names=("x", "y"))
    ctrl = UnicycleIOLinearization(UnicycleIOLGains(v0=float(np.hypot(0.3, 0.1))))
    x0 = np.array([0.0, 0.0, np.arctan2(0.1, 0.3)])
    return get_system("uav2d"), ctrl, ref, x0, t


def main() -> None:
    system, ctrl, ref, x0, t = _setup()
    res = certify_closed_loop(system, ctrl, ref, x0, t)
    jacs = res.field.jac(res.x, res.t)
    cert = res.certificate

    def full_sdp() -> object:
        return find_metric(jacs, max_constraints=10_000)

    def loop_measure() -> object:
        return [np.linalg.eigvalsh(0.5 * (a + a.T))[-1] for a in jacs]

    rows = [
        (
            "certify_closed_loop (sim + SDP + bounds)",
            median_seconds(lambda: certify_closed_loop(system, ctrl, ref, x0, t), repeat=5, min_time=0.0),
            None,
        ),
        (
            "certify_trajectory (given trajectory)",
            median_seconds(lambda: certify_trajectory(res.field.jac, t, res.x), repeat=5, min_time=0.0),
            None,
        ),
        (
            "find_metric, constraint generation",
            median_seconds(lambda: find_metric(jacs), repeat=5, min_time=0.0),
            "sdp",
        ),
        ("find_metric, all 100 LMIs (baseline)", median_seconds(full_sdp, repeat=5, min_time=0.0), "sdp-base"),
        ("matrix_measure mu_2, batched", median_seconds(lambda: matrix_measure(jacs, 2)), "mu"),
        ("mu_2 Python loop (baseline)", median_seconds(loop_measure), "mu-base"),
    ]
    times = {tag: s for _, s, tag in rows if tag}
    print(
        f"UAV closed loop, 100 points: rate {cert.rate:.4f} 1/s, cond(M) {cert.condition_number:.1f}, "
        f"method {cert.method}, rigorous={cert.rigorous}"
    )
    print(f"{'case':<44}{'median':>12}")
    for name, sec, _ in rows:
        print(f"{name:<44}{fmt_time(sec):>12}")
        record("", name, sec)
    print(
        f"speed-up constraint generation vs full SDP: {times['sdp-base'] / times['sdp']:.1f}x "
        f"(rates {find_metric(jacs).rate:.4f} vs {full_sdp().rate:.4f})"
    )  # type: ignore[attr-defined]
    print(f"speed-up batched mu_2 vs loop: {times['mu-base'] / times['mu']:.1f}x")
    print(f"target: certify_closed_loop < 1 s -> {'met' if rows[0][1] < 1.0 else 'MISSED'}")


if __name__ == "__main__":
    main()
