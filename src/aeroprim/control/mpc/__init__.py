"""Model predictive control of the 2D UAV (unicycle, eq. 34) with CasADi and IPOPT, multiple shooting.

- :class:`MPCSettings`, :func:`stabilize`, :class:`StabilizationResult`: point stabilization, the
  demonstrations of the paper's Figure 6 (its ref. [43]).
- :class:`TrackingSettings`, :func:`track_reference`, :class:`TrackingResult`: following a time-varying
  reference such as a (combined) DMP rollout, Figure 9.
- :data:`STABILIZE_PRESETS`, :func:`stabilize_preset`: the named setups, ``"default"`` (reaches its goals;
  what the CLI and library builds use) and ``"paper"`` (ref. [43] exactly).
- :class:`MultipleShootingMPC`, :class:`MPCStep`: the NLP, built once and solved per sample.
- :func:`save_demonstration`, :func:`demonstration_arrays`: a run as an NPZ demonstration for the DMP fit.
"""

from __future__ import annotations

from aeroprim.control.mpc._demonstration import demonstration_arrays, save_demonstration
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
from aeroprim.control.mpc._tracking import TrackingResult, track_reference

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
    "save_demonstration",
    "settings_from_dict",
    "stabilize",
    "stabilize_preset",
    "track_reference",
]
