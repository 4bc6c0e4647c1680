"""Batched rollouts into caller buffers, in float32, streamed in chunks; the size guard before any work."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aeroprim import ShapeError, ValidationError
from aeroprim._lru import ByteLRU
from aeroprim.primitives import DMP, DMPParams, rollout_batch
from aeroprim.primitives._operator import _uniform_cache, clear_operator_cache, rollout_operator
from aeroprim.primitives._rollout import iter_rollouts, rollout_buffer

FORMS = ["ijspeert2013", "perk2022"]


def _dmp(form: str = "ijspeert2013", n_basis: int = 20, seed: int = 0) -> DMP:
    rng = np.random.default_rng(seed)
    return DMP(weights=rng.normal(scale=50.0, size=(3, n_basis)), start=np.array([0.0, 0.5, -1.0]),
               goal=np.array([1.0, -0.5, 2.0]), duration=1.5,
               params=DMPParams(n_basis=n_basis, formulation=form))  # type: ignore[arg-type]


def _batch(dmp: DMP, n: int, seed: int = 1) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {"weights": dmp.weights[None] + rng.normal(scale=20.0, size=(n, *dmp.weights.shape)),
            "goals": dmp.goal[None] + rng.normal(size=(n, 3)),
            "starts": dmp.start[None] + rng.normal(scale=0.1, size=(n, 3)),
            "start_velocities": rng.normal(scale=0.2, size=(n, 3))}


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize(("derivatives", "forcing"), [(False, False), (True, False), (True, True)])
def test_out_buffer_gives_the_default_result_and_is_reused(form: str, derivatives: bool, forcing: bool) -> None:
    dmp = _dmp(form)
    args = _batch(dmp, 40)
    ref = rollout_batch(dmp, **args, dt=0.01, derivatives=derivatives, forcing=forcing)
    n_out = 1 if not derivatives else (4 if forcing else 3)
    buf = rollout_buffer(40, ref.n_steps, 3, n_outputs=n_out)
    buf[...] = np.nan
    for _ in range(2):  # the second call rewrites the same memory
        got = rollout_batch(dmp, **args, dt=0.01, derivatives=derivatives, forcing=forcing, out=buf)
        assert np.shares_memory(got.y, buf)
        for a, b in ((got.y, ref.y), (got.yd, ref.yd), (got.ydd, ref.ydd), (got.forcing, ref.forcing)):
            assert (a is None) == (b is None)
            if a is not None:
                np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())
    # the y of an earlier positions-only call is a valid buffer too
    if not derivatives:
        again = rollout_batch(dmp, **args, dt=0.01, derivatives=False, out=ref.y)
        assert np.shares_memory(again.y, ref.y)


def _float32_bound(dmp: DMP, args: dict[str, np.ndarray], dt: float) -> np.ndarray:
    """The stated float32 error bound (n_basis + 5) 2^-24 sum |terms| for every position (R, n, D)."""
    op = rollout_operator(dmp.duration, dmp.params, dt=dt, n_steps=round(dmp.duration / dt) + 1)
    n = op.t.size
    s = dmp.spatial_scale(args["starts"], args["goals"])
    cols = np.concatenate([args["weights"] * s[:, :, None], (args["starts"] - args["goals"])[:, :, None],
                           (args["start_velocities"] * dmp.duration)[:, :, None], args["goals"][:, :, None]], axis=2)
    terms = np.einsum("nk,rdk->rnd", np.abs(op.stacked[:n]), np.abs(cols))
    return np.asarray((dmp.n_basis + 5) * 2.0**-24 * terms)


@pytest.mark.parametrize("form", FORMS)
def test_float32_is_within_the_stated_error_of_float64(form: str) -> None:
    dmp = _dmp(form, n_basis=50)
    args = _batch(dmp, 200)
    ref = rollout_batch(dmp, **args, dt=0.002, derivatives=False)
    got = rollout_batch(dmp, **args, dt=0.002, derivatives=False, dtype=np.float32)
    assert got.y.dtype == np.float32 and got.t.dtype == np.float64
    err = np.abs(got.y.astype(np.float64) - ref.y)
    assert np.all(err <= _float32_bound(dmp, args, 0.002))
    assert err.max() > 0.0  # it really ran in single precision


@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 30), n_basis=st.integers(1, 40),
       form=st.sampled_from(FORMS))
def test_float32_error_bound_holds_for_any_batch(seed: int, n: int, n_basis: int, form: str) -> None:
    dmp = _dmp(form, n_basis=n_basis, seed=seed)
    args = _batch(dmp, n, seed=seed + 1)
    ref = rollout_batch(dmp, **args, dt=0.01, derivatives=False)
    buf = rollout_buffer(n, ref.n_steps, 3, dtype=np.float32)
    got = rollout_batch(dmp, **args, dt=0.01, derivatives=False, out=buf)  # dtype taken from out
    assert got.y.dtype == np.float32
    assert np.all(np.abs(got.y - ref.y) <= _float32_bound(dmp, args, 0.01))


def test_a_large_batch_split_over_the_cores_equals_the_single_product() -> None:
    dmp = _dmp(n_basis=50)
    args = _batch(dmp, 600)  # 2 x 1001 x 53 x 1800 flops: above the parallel threshold
    big = rollout_batch(dmp, **args, dt=0.0015, derivatives=False)
    for i in (0, 299, 599):
        one = rollout_batch(dmp, **{k: v[i] for k, v in args.items()}, dt=0.0015, derivatives=False)
        np.testing.assert_allclose(big.y[i], one.y[0], rtol=1e-12, atol=1e-12 * np.abs(one.y).max())


@pytest.mark.parametrize("derivatives", [False, True])
def test_streamed_chunks_equal_one_batch(tmp_path: object, derivatives: bool) -> None:
    from pathlib import Path

    dmp = _dmp()
    args = _batch(dmp, 23)
    path = Path(str(tmp_path)) / "w.npy"
    np.save(path, args["weights"])
    weights = np.load(path, mmap_mode="r")  # a memory map: sliced per chunk, never read whole
    ref = rollout_batch(dmp, **args, dt=0.01, derivatives=derivatives)
    seen = []
    for i, part in iter_rollouts(dmp, chunk=5, weights=weights, goals=args["goals"], starts=args["starts"],
                                 start_velocities=args["start_velocities"], dt=0.01, derivatives=derivatives):
        k = part.y.shape[0]
        np.testing.assert_allclose(part.y, ref.y[i:i + k], rtol=1e-12, atol=1e-12)
        if derivatives:
            assert part.ydd is not None and ref.ydd is not None
            np.testing.assert_allclose(part.ydd, ref.ydd[i:i + k], rtol=1e-12, atol=1e-9)
        seen.append((i, k))
    assert seen == [(0, 5), (5, 5), (10, 5), (15, 5), (20, 3)]


def test_bad_buffers_and_dtypes_are_refused_naming_the_argument() -> None:
    dmp = _dmp()
    w = _batch(dmp, 4)["weights"]
    n = 151
    with pytest.raises(ShapeError, match=r"out: expected shape \(4, 151, 3\)"):
        rollout_batch(dmp, weights=w, dt=0.01, derivatives=False, out=rollout_buffer(4, 150, 3))
    with pytest.raises(ValidationError, match="out: expected dtype float32"):
        rollout_batch(dmp, weights=w, dt=0.01, derivatives=False, out=rollout_buffer(4, n, 3), dtype=np.float32)
    with pytest.raises(ValidationError, match="out: expected the time-major layout"):
        rollout_batch(dmp, weights=w, dt=0.01, derivatives=False, out=np.empty((4, n, 3)))
    ro = rollout_buffer(4, n, 3)
    ro.flags.writeable = False
    with pytest.raises(ValidationError, match="out: expected a writable array"):
        rollout_batch(dmp, weights=w, dt=0.01, derivatives=False, out=ro)
    with pytest.raises(ValidationError, match="dtype: expected float64 or float32"):
        rollout_batch(dmp, weights=w, dt=0.01, dtype=np.int32)
    with pytest.raises(ValidationError, match="n_outputs: expected 1, 3 or 4"):
        rollout_buffer(4, n, 3, n_outputs=2)
    with pytest.raises(ValidationError, match="out: iter_rollouts keeps its own buffer"):
        next(iter_rollouts(dmp, weights=w, out=ro))
    with pytest.raises(ShapeError, match="n_rollouts disagree"):
        next(iter_rollouts(dmp, weights=w, goals=np.ones((3, 3))))


def test_an_oversized_grid_is_refused_before_its_operator_is_built() -> None:
    dmp = _dmp(n_basis=5)
    clear_operator_cache()
    with pytest.raises(ValidationError, match=r"would need 2.4 GB; at most 1.6 GB per call"):
        rollout_batch(dmp, goals=np.ones((100, 3)), dt=1.5e-6, derivatives=False)
    with pytest.raises(ValidationError, match=r"would need 7.2 GB; at most 1.6 GB per call"):
        rollout_batch(dmp, goals=np.ones((100, 3)), dt=1.5e-6)
    with pytest.raises(ValidationError, match=r"dt: a grid of 1000001 steps .* for its rollout operator"):
        rollout_batch(_dmp(n_basis=50), dt=1.5e-6, derivatives=False, out=rollout_buffer(1, 1_000_001, 3))
    assert len(_uniform_cache) == 0  # nothing was built


def test_operator_cache_is_bounded_by_bytes(monkeypatch: pytest.MonkeyPatch) -> None:
    clear_operator_cache()
    dmp = _dmp(n_basis=20)
    one = rollout_operator(dmp.duration, dmp.params, dt=0.01, n_steps=151).nbytes
    monkeypatch.setattr(_uniform_cache, "max_bytes", int(3.5 * one))
    for i in range(10):
        dmp.with_(duration=1.5 + i * 1e-6).rollout(dt=0.01)  # same size, new grid each time
        assert _uniform_cache.nbytes <= _uniform_cache.max_bytes
    assert len(_uniform_cache) == 3
    clear_operator_cache()


@given(sizes=st.lists(st.integers(0, 100), max_size=40), max_bytes=st.integers(0, 300),
       max_items=st.integers(1, 8))
def test_byte_lru_never_holds_more_than_its_bounds(sizes: list[int], max_bytes: int, max_items: int) -> None:
    cache: ByteLRU[int] = ByteLRU(max_bytes, max_items, lambda v: v)
    for i, size in enumerate(sizes):
        assert cache.get(i % 7, lambda size=size: size) >= 0
        assert cache.nbytes <= max_bytes and len(cache) <= max_items
        assert cache.nbytes == sum(v for v, _ in cache._data.values())


@given(st.integers(min_value=4, max_value=40))
def test_quadrature_nodes_kept_read_only_and_exact(n: int) -> None:
    """The kept Gauss-Legendre rule on [0, 1] integrates polynomials of degree 2n - 1 exactly (here t^(2n-1),
    whose integral is 1 / 2n), and a caller cannot change what the next operator build reads."""
    from aeroprim.primitives._operator import _gauss_legendre

    nodes, weights = _gauss_legendre(n)
    assert nodes is _gauss_legendre(n)[0]
    assert float(weights @ nodes ** (2 * n - 1)) == pytest.approx(1.0 / (2 * n), rel=1e-12)
    assert float(weights.sum()) == pytest.approx(1.0, rel=1e-14)
    with pytest.raises(ValueError):
        nodes[0] = 0.5
