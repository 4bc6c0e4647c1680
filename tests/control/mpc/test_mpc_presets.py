"""The named point-stabilization setups: ``"paper"`` reproduces ref. [43], ``"default"`` reaches its goals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeroprim._errors import SolverError, UnknownNameError, ValidationError
from aeroprim.control.mpc import STABILIZE_PRESETS, MPCSettings, stabilize, stabilize_preset

#: The 7 x 7 x 4 grid of the issue: positions within 0.9 of the 2 m bound, headings -pi, -pi/2, 0, pi/2.
_XS = np.linspace(-1.8, 1.8, 7)
_HEADINGS = -math.pi + 2 * math.pi * np.arange(4) / 4
GRID = [(float(x), float(y), float(h)) for x in _XS for y in _XS for h in _HEADINGS]

#: Goals the paper's setup misses (measured): lateral offsets at rest, far corners, turns in place.
HARD = [(1.0, 1.0, 0.0), (0.0, 0.6, 0.0), (0.0, 1.8, 0.0), (1.8, 0.0, math.pi / 2),
        (-1.8, -1.8, -math.pi / 2), (0.0, 0.0, -math.pi), (-0.6, 0.0, 0.0), (1.8, -1.8, math.pi / 2)]


def test_paper_preset_reproduces_mehrez_35_steps() -> None:
    run = stabilize((0.0, 0.0, 0.0), (1.5, 1.5, 0.0), stabilize_preset("paper"))
    assert run.steps == 35 and run.reached
    np.testing.assert_allclose(run.final_state, (1.5003, 1.4917, 0.0052), atol=1e-3)


@pytest.mark.parametrize("goal", HARD)
def test_default_preset_reaches_goals_the_paper_setup_misses(goal: tuple[float, float, float]) -> None:
    cfg = stabilize_preset()
    run = stabilize((0.0, 0.0, 0.0), goal, cfg)
    assert run.reached and run.final_error <= cfg.goal_tolerance
    assert run.t[-1] <= cfg.max_time


def test_paper_setup_misses_a_lateral_goal() -> None:
    run = stabilize((0.0, 0.0, 0.0), (0.0, 0.6, 0.0), stabilize_preset("paper"))
    assert not run.reached


@pytest.mark.slow
def test_default_preset_reaches_a_sample_of_the_7x7x4_grid() -> None:
    cfg = stabilize_preset()
    rng = np.random.default_rng(15)
    for i in rng.choice(len(GRID), 24, replace=False):
        run = stabilize((0.0, 0.0, 0.0), GRID[i], cfg)
        assert run.reached, (GRID[i], run.final_error)


def test_goal_beyond_the_horizon_falls_back_to_the_terminal_weight() -> None:
    cfg = stabilize_preset()
    # 5.1 m at 0.6 m/s takes 8.5 s, longer than the 6 s horizon: the first samples cannot meet x_N = goal.
    with pytest.raises(SolverError):
        stabilize((-1.8, -1.8, 0.0), (1.8, 1.8, 0.0), stabilize_preset(relax_terminal=False))
    run = stabilize((-1.8, -1.8, 0.0), (1.8, 1.8, 0.0), cfg)
    assert run.reached


def test_presets_are_settings_and_overrides_are_validated() -> None:
    assert set(STABILIZE_PRESETS) == {"default", "paper"}
    assert all(isinstance(s, MPCSettings) for s in STABILIZE_PRESETS.values())
    assert stabilize_preset("paper") == MPCSettings(integrator="euler", plant_integrator="euler", plant_substeps=1)
    assert stabilize_preset(horizon=12).horizon == 12 and stabilize_preset().horizon == 30
    with pytest.raises(UnknownNameError):
        stabilize_preset("fast")
    with pytest.raises(ValidationError, match="horizon"):
        stabilize_preset(horizon=0)


def test_default_preset_starts_from_rest_within_the_demonstration_limits() -> None:
    """A primitive that starts at rest can imitate it: the inputs ramp up and keep 5 % headroom."""
    from aeroprim.control.mpc import DEMO_LIMIT_FRACTION

    run = stabilize((0.0, 0.0, 0.0), (1.0, 1.0, 0.0), stabilize_preset())
    v, w = run.inputs[:, 0], run.inputs[:, 1]
    assert np.abs(v).max() <= DEMO_LIMIT_FRACTION * 0.6 + 1e-6  # IPOPT keeps bounds to ~1e-8
    assert np.abs(w).max() <= DEMO_LIMIT_FRACTION * math.pi / 4 + 1e-6
    assert abs(v[0]) < 0.5 * DEMO_LIMIT_FRACTION * 0.6  # the input-rate weight: no jump to full speed at t = 0
    assert np.abs(np.diff(np.r_[0.0, v])).max() < 0.5 * 0.6
