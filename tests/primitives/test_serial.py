"""Serial combination: state hand-over, continuity at every junction, blending, and refusals."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aeroprim._errors import IncompatibleError, ShapeError, ValidationError
from aeroprim.primitives import DMP, DMPParams, serial_combine
from aeroprim.primitives._serial import smoothstep

DT = 0.01


def _dmp(seed: int, duration: float, formulation: str = "ijspeert2013", n_dims: int = 2,
         scale: float = 80.0) -> DMP:
    rng = np.random.default_rng(seed)
    params = DMPParams(n_basis=12, formulation=formulation)  # type: ignore[arg-type]
    return DMP(weights=rng.normal(scale=scale, size=(n_dims, 12)), start=rng.normal(size=n_dims),
               goal=rng.normal(size=n_dims) * 2, duration=duration, params=params)


def _taylor_gap(res, j: int) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """How far the steps into and out of sample j are from ``dt * yd[j]``, and the bound C^1 allows.

    For y continuously differentiable with |y''| <= A around j, ``|y[j +- 1] - y[j] -+ dt yd[j]| <= A dt^2 / 2``;
    a jump of the velocity by dv at j would add ``dv dt`` to one of them.
    """
    acc = float(np.max(np.abs(res.ydd[j - 1: j + 2]))) + float(np.max(np.abs([p.ydd[:2] for p in res.parts])))
    gap = max(float(np.max(np.abs(res.y[j + 1] - res.y[j] - DT * res.yd[j]))),
              float(np.max(np.abs(res.y[j] - res.y[j - 1] - DT * res.yd[j]))))
    return gap, 0.5 * acc * DT**2 * 1.05 + 1e-12


@given(
    seeds=st.lists(st.integers(0, 10_000), min_size=2, max_size=4),
    durations=st.lists(st.sampled_from([0.6, 1.0, 1.5]), min_size=4, max_size=4),
    formulation=st.sampled_from(["ijspeert2013", "perk2022"]),
    blend=st.sampled_from([0.0, 0.1, 0.3]),
    v0=st.lists(st.floats(-2.0, 2.0), min_size=2, max_size=2),
)
def test_each_part_starts_from_the_state_where_the_last_left_off(  # type: ignore[no-untyped-def]
    seeds, durations, formulation, blend, v0
) -> None:
    dmps = [_dmp(s, d, formulation) for s, d in zip(seeds, durations, strict=False)]
    res = serial_combine(dmps, dt=DT, blend=blend, start_velocity=v0)
    nb = round(blend / DT)
    assert res.junctions.size == len(dmps) - 1
    assert res.t.size == 1 + sum(round(d.duration / DT) for d in dmps) - nb * (len(dmps) - 1)
    np.testing.assert_allclose(res.yd[0], v0, atol=1e-9)
    for i, (h, j) in enumerate(zip(res.handovers, res.junctions, strict=True), start=1):
        part = res.parts[i]
        assert part.y is not None and part.yd is not None
        assert j - h == nb
        # the state handed over is exactly the stitched one where the new primitive starts ...
        np.testing.assert_array_equal(res.starts[i], res.y[h])
        np.testing.assert_array_equal(res.start_velocities[i], res.yd[h])
        # ... and the new primitive really starts there, at that velocity
        np.testing.assert_allclose(part.y[0], res.y[h], rtol=0, atol=1e-12)
        np.testing.assert_allclose(part.yd[0], res.yd[h], rtol=1e-9, atol=1e-9)
        # continuity of y and y' at the hand-over and at the end of the window (Taylor bound)
        for k in {int(h), int(j)}:
            gap, bound = _taylor_gap(res, k)
            assert gap <= bound, (k, gap, bound)
    np.testing.assert_allclose(res.goals, np.vstack([d.goal for d in dmps]))


def _spike(arr: np.ndarray, j: int) -> float:
    """One-step change at j over the largest of the two neighbouring changes on either side."""
    d = np.abs(np.diff(arr, axis=0)).max(axis=1)
    return float(d[j] / max(d[j - 2], d[j - 1], d[j + 1], d[j + 2], 1e-12))


def test_blending_makes_acceleration_continuous_too() -> None:
    dmps = [_dmp(3, 1.0, scale=20.0), _dmp(4, 1.2, scale=20.0), _dmp(5, 0.8, scale=20.0)]
    hard = serial_combine(dmps, dt=DT)
    soft = serial_combine(dmps, dt=DT, blend=0.2)
    # a new goal and forcing: y'' jumps at a hard junction, an isolated spike in its one-step changes ...
    assert all(_spike(hard.ydd, int(j)) > 2.0 for j in hard.junctions)
    # ... and with blending there is no spike at the hand-over or at the end of the window
    for h, j in zip(soft.handovers, soft.junctions, strict=True):
        assert _spike(soft.ydd, int(h)) < 1.5 and _spike(soft.ydd, int(j)) < 1.5
    assert soft.blend == pytest.approx(0.2)
    np.testing.assert_array_equal(soft.junctions - soft.handovers, [20, 20])
    # the stitched y' and y'' are the derivatives of the stitched y (central differences; y'' is C^0 but its
    # slope, the jerk, jumps at the window's ends, so the samples there are left out of the second check)
    mid = slice(1, -1)
    np.testing.assert_allclose((soft.y[2:] - soft.y[:-2]) / (2 * DT), soft.yd[mid], atol=1e-2 * np.abs(soft.yd).max())
    smooth = np.ones(soft.t.size, dtype=bool)
    for k in np.concatenate([soft.handovers, soft.junctions]):
        smooth[k] = False
    fd = (soft.yd[2:] - soft.yd[:-2]) / (2 * DT)
    np.testing.assert_allclose(fd[smooth[mid]], soft.ydd[mid][smooth[mid]], atol=2e-2 * np.abs(soft.ydd).max())
    # the last primitive still converges to its goal
    np.testing.assert_allclose(soft.y[-1], dmps[-1].goal, atol=1e-2)
    assert soft.segment[soft.handovers[0] + 1] == 0 and soft.segment[soft.junctions[0]] == 1


def test_smoothstep_has_zero_end_derivatives() -> None:
    s, ds, dds = smoothstep([0.0, 0.5, 1.0])
    np.testing.assert_allclose(s, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(ds[[0, 2]], 0.0)
    np.testing.assert_allclose(dds[[0, 2]], 0.0, atol=1e-12)
    np.testing.assert_allclose(ds[1], 1.875)


def test_single_primitive_is_its_own_rollout() -> None:
    d = _dmp(6, 1.0)
    res = serial_combine([d], dt=DT)
    ro = d.rollout(DT)
    np.testing.assert_array_equal(res.y, ro.y)
    assert res.junctions.size == 0


def test_refusals() -> None:
    with pytest.raises(ShapeError):
        serial_combine([])
    with pytest.raises(IncompatibleError, match="dimensions"):
        serial_combine([_dmp(1, 1.0), _dmp(2, 1.0, n_dims=3)])
    with pytest.raises(ValidationError, match="blend"):
        serial_combine([_dmp(1, 1.0), _dmp(2, 0.3)], blend=0.2)
    with pytest.raises(ShapeError, match="start"):
        serial_combine([_dmp(1, 1.0)], start=[0.0, 0.0, 0.0])
