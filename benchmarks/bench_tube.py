"""Reachable tubes of the UAV closed loop (IO linearization, eqs. 43-46): soundness under Monte-Carlo
samples and tightness against the sampled hull, for the linearization tube and the growth-bound methods.

Boxes +-1e-3 (one part) and +-1e-2 (cut into 2^4 parts, ``split=2``) around the start, t in [0, 10] s
(100 grid points). The samples are integrated by
Kutta's 3/8 rule with 16 steps per interval, independently of the tubes' own RK4 reference. Not a timing
benchmark: it prints, per tube, how many of the samples lie outside and the median and largest ratio
``tube width / sampled hull width`` (goal: 0 outside, median <= 1.5). ``AEROPRIM_TUBE_SAMPLES`` sets the
number of samples (default 2,000, some 15 s of CPU; ``--full`` 10^6, most of an hour at about 1.4 ms of CPU
per sample; the 2^4 box corners are always added).
"""

from __future__ import annotations

import os
import time

import numpy as np

from aeroprim._errors import AeroprimError
from aeroprim.analysis import certify_closed_loop, linearization_tube, reachable_tube, validate_tube
from aeroprim.control import Reference, UnicycleIOLGains, UnicycleIOLinearization
from aeroprim.systems import get_system
from benchmarks._record import record
from benchmarks._timing import full


def _setup():
    t = np.linspace(0.0, 10.0, 100)
    ref = Reference.from_samples(t, np.stack([0.3 * t, 0.5 * np.sin(0.2 * t)], 1), names=("x", "y"))
    ctrl = UnicycleIOLinearization(UnicycleIOLGains(v0=float(np.hypot(0.3, 0.1))))
    x0 = np.array([0.0, 0.0, np.arctan2(0.1, 0.3)])
    return certify_closed_loop(get_system("uav2d"), ctrl, ref, x0, t), t


def main() -> None:
    n = int(os.environ.get("AEROPRIM_TUBE_SAMPLES", "1000000" if full() else "2000"))
    print(f"{n:,} samples per tube" + ("" if full() else " (--full: 10^6)"))
    res, t = _setup()
    field = res.field
    print(f"{'tube':<28}{'box':>8}{'samples':>10}{'outside':>9}{'median':>9}{'max':>9}{'seconds':>9}")
    for half, split in ((1e-3, 1), (1e-2, 2)):
        lo, hi = res.x[0] - half, res.x[0] + half
        builders = {
            f"linearization (split {split})": lambda lo=lo, hi=hi, split=split: linearization_tube(
                field.f, field.jac, t, lo, hi, split=split),
            "matrix-measure (SDP metric)": lambda lo=lo, hi=hi: reachable_tube(
                field.f, field.jac, t, lo, hi, method="matrix-measure", metric=res.certificate.metric, rng=0),
        }
        for name, build in builders.items():
            start = time.perf_counter()
            try:
                tube = build()
            except AeroprimError as exc:
                print(f"{name:<28}{half:>8.0e}  not computed: {exc}")
                continue
            samples = n if name.startswith("linearization") else min(n, 10_000)
            check = validate_tube(tube, field.f, n_trajectories=samples, rng=1, integrator="rk38")
            finite = check.tightness[1:][np.isfinite(check.tightness[1:])]
            record(f"half-width {half:.0e}", name, time.perf_counter() - start,
                   note=f"{check.n_outside} of {check.n_trajectories} outside")
            print(f"{name:<28}{half:>8.0e}{check.n_trajectories:>10}{check.n_outside:>9}"
                  f"{check.median_tightness:>9.3f}{float(np.max(finite)):>9.3f}{time.perf_counter() - start:>9.1f}",
                  flush=True)


if __name__ == "__main__":
    main()
