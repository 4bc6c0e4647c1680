"""Model predictive control of the 2D UAV (unicycle, eq. 34) with CasADi and IPOPT, multiple shooting.

- :class:`MPCSettings`, :func:`stabilize`, :class:`StabilizationResult`: point stabilization, the
  demonstrations of the paper's Figure 6 (its ref. [43]).
- :class:`TrackingSettings`, :func:`track_reference`, :class:`TrackingResult`: following a time-varying
  reference such as a (combined) DMP rollout, Figure 9.
- :data:`STABILIZE_PRESETS`, :func:`stabilize_preset`: the named setups, ``"default"`` (reaches its goals;
  what the CLI and library builds use) and ``"paper"`` (ref. [43] exactly).
- :class:`MultipleShootingMPC`, :class:`MPCStep`: the NLP, built once and solved per sample.
- :func:`save_demonstration`, :func:`demonstration_arrays`: a run as an NPZ demonstration for the DMP fit.
- :func:`discrete_model`: the symbolic one-sample prediction (Euler or RK4).
"""

from __future__ import annotations

from aeroprim.control.mpc._demonstration import demonstration_arrays, save_demonstration
from aeroprim.control.mpc._dynamics import discrete_model, predict, unicycle_rhs
from aeroprim.control.mpc._guess import turn_drive_turn
from aeroprim.control.mpc._nlp import MPCStep, MultipleShootingMPC
from aeroprim.control.mpc._presets import DEMO_LIMIT_FRACTION, STABILIZE_PRESETS, stabilize_preset
from aeroprim.control.mpc._settings import (
    COLD_STARTS,
    INTEGRATORS,
    MPCSettings,
    TrackingSettings,
    settings_from_dict,
)
from aeroprim.control.mpc._stabilize import StabilizationResult, stabilize
from aeroprim.control.mpc._tracking import TrackingResult, reference_inputs, track_reference

__all__ = [
    "COLD_STARTS",
    "DEMO_LIMIT_FRACTION",
    "INTEGRATORS",
    "STABILIZE_PRESETS",
    "MPCSettings",
    "MPCStep",
    "MultipleShootingMPC",
    "StabilizationResult",
    "TrackingResult",
    "TrackingSettings",
    "demonstration_arrays",
    "discrete_model",
    "predict",
    "reference_inputs",
    "save_demonstration",
    "settings_from_dict",
    "stabilize",
    "stabilize_preset",
    "track_reference",
    "turn_drive_turn",
    "unicycle_rhs",
]
