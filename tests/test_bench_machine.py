"""The roofline of ``benchmarks._machine``: no measured product rate can put a batch above its limit."""

from __future__ import annotations

from benchmarks._machine import Machine
from hypothesis import given
from hypothesis import strategies as st

rate = st.floats(1e9, 1e11)


@given(gemm1=rate, gemm2=rate, skinny1=rate, skinny2=rate, rewrite=st.floats(1e9, 2e10), cores=st.integers(2, 8))
def test_a_batch_as_fast_as_any_measured_product_is_within_its_limit(
    gemm1: float, gemm2: float, skinny1: float, skinny2: float, rewrite: float, cores: int
) -> None:
    """A batch that ran its product at any rate the machine was measured to reach (one thread on every core at
    once included) and wrote its output at the measured bandwidth is at most 1 of the limit."""
    mach = Machine(
        cores=cores,
        first_touch=rewrite / 2,
        rewrite=rewrite,
        load=(0.0, 0.0, 0.0),
        gemm={("float64", 1): gemm1, ("float64", cores): gemm2},
        skinny={("float64", 1): skinny1, ("float64", cores): skinny2},
    )
    flops, nbytes = 2.0 * 1000 * 53 * 3, 1000 * 3 * 8
    limit = mach.rollouts_limit(1000, 3, 50, "float64", reused=True)
    for achieved in (gemm1 * cores, gemm2, skinny1 * cores, skinny2):
        batch = 1.0 / max(flops / achieved, nbytes / rewrite)
        assert batch <= limit * (1 + 1e-12)


def test_a_two_thread_figure_measured_beside_a_busy_core_does_not_lower_the_limit() -> None:
    """As in make bench on 2026-12-22: the skinny product's two-thread figure came out at its one-thread rate;
    the limit is two cores at the best one-thread rate (the square product's, 18.5 GFLOP/s): 116,352 rollouts/s
    of 1000 steps, 3 dims, 50 bases, where the skinny figure alone gave 47,170/s."""
    mach = Machine(
        cores=2,
        first_touch=5e9,
        rewrite=8.3e9,
        load=(1.0, 1.0, 1.0),
        gemm={("float64", 1): 18.5e9, ("float64", 2): 20e9},
        skinny={("float64", 1): 15e9, ("float64", 2): 14.8e9},
    )
    assert round(mach.rollouts_limit(1000, 3, 50, "float64", reused=True)) == round(37e9 / 318_000)
    assert round(mach.best_skinny("float64") / 318_000) == 47_170
