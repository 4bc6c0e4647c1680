"""Figure 7: the DMP internals for the x-axis of the MPC demonstration to (1.5, 1.5, 0)."""

from __future__ import annotations

import numpy as np
import pytest

from aeroprim.experiments._figure6_figure9_mpc import uav_demonstrations
from aeroprim.experiments._figure7_dmp_internals import figure7_dmp_internals


@pytest.mark.parametrize("formulation", ["perk2022", "ijspeert2013"])
def test_figure7_internals_of_the_x_axis(formulation: str) -> None:
    (run,) = uav_demonstrations(goals=((1.5, 1.5, 0.0),))
    r = figure7_dmp_internals(run.plant_t, run.plant_states, n_basis=10, formulation=formulation)
    assert r.fit.dmp.params.formulation == formulation
    assert r.basis.shape == (run.plant_t.size, 10)
    np.testing.assert_allclose(r.basis.sum(axis=1), 1.0)
    if formulation == "perk2022":  # the paper's eqs. A3-A4: a critically damped phase rising from 0 to 1
        assert r.phase[0] == 0.0 and np.all(np.diff(r.phase) > 0) and r.phase[-1] > 0.98
    else:  # Ijspeert 2013: exp(-alpha_x t / tau) from 1
        assert r.phase[0] == 1.0 and np.all(np.diff(r.phase) < 0)
    # The demonstration goes from 0 to 1.5 m in x; ten bases imitate it to well under 1 % of that.
    assert abs(r.demo[-1] - 1.5) < 2e-2
    assert r.rmse < 0.01 * 1.5
    # The reported error is the stored primitive's, rolled out from rest on the demonstration's times.
    again = r.fit.dmp.rollout(t=r.t)
    assert r.rmse == pytest.approx(float(np.sqrt(np.mean((again.y[:, 0] - r.demo) ** 2))), rel=1e-9)
    # The classic forcing regression is the least-squares projection of the target onto the bases: it explains
    # most of it; but from rest (where every consumer starts) the trajectory-space fit imitates better.
    classic = figure7_dmp_internals(run.plant_t, run.plant_states, n_basis=10, formulation=formulation,
                                    method="forcing")
    resid = classic.forcing_target - classic.forcing_fit
    assert np.sum(resid**2) < 0.2 * np.sum((classic.forcing_target - classic.forcing_target.mean()) ** 2)
    assert r.rmse < 0.5 * classic.rmse
    # More bases imitate better.
    more = figure7_dmp_internals(run.plant_t, run.plant_states, n_basis=30, formulation=formulation)
    assert more.rmse < r.rmse
