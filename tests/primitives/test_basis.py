"""Basis functions: a partition of unity everywhere, equal to the textbook softmax form, phase in closed form."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from aeroprim.primitives import DMPParams, phase
from aeroprim.primitives._basis import basis_centres, normalized_basis


@given(
    n_basis=st.integers(1, 80),
    form=st.sampled_from(["ijspeert2013", "perk2022"]),
    x=st.lists(st.floats(-5.0, 5.0), min_size=1, max_size=30),
)
def test_normalized_basis_is_the_softmax_of_the_exponents_even_far_from_every_centre(
    n_basis: int, form: str, x: list[float]
) -> None:
    p = DMPParams(n_basis=n_basis, formulation=form)  # type: ignore[arg-type]
    c, h = basis_centres(p)
    xs = np.concatenate([np.asarray(x), c])
    got = normalized_basis(xs, p)
    e = -h * (xs[:, None] - c) ** 2
    e -= e.max(axis=1, keepdims=True)
    want = np.exp(e) / np.exp(e).sum(axis=1, keepdims=True)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.sum(axis=1), 1.0, atol=1e-12)
    assert np.all(got >= 0)


def test_closed_form_phases_solve_their_canonical_systems() -> None:
    t = np.linspace(0.0, 2.0, 2001)
    for form, tau in (("ijspeert2013", 1.0), ("perk2022", 1.5)):
        p = DMPParams(formulation=form)  # type: ignore[arg-type]
        x, gate = phase(t, tau, p)
        a = p.phase_gain
        dx = np.gradient(x, t)
        if form == "ijspeert2013":
            np.testing.assert_allclose(tau * dx[1:-1], -a * x[1:-1], atol=1e-4)
            assert x[0] == 1.0
        else:  # tau x' = v, tau v' = a (a/4 (1 - x) - v), from rest at 0
            dv = np.gradient(gate, t)
            np.testing.assert_allclose(tau * dx[1:-1], gate[1:-1], atol=1e-4)
            np.testing.assert_allclose(tau * dv[2:-2], a * (a / 4 * (1 - x[2:-2]) - gate[2:-2]), atol=1e-3)
            assert x[0] == 0.0 and gate[0] == 0.0
