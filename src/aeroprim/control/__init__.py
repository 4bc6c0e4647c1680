"""Controllers that make the vehicle models follow primitives, and closed-loop simulation.

- :class:`Reference`: a sampled trajectory with derivatives (from a DMP rollout or any samples).
- :class:`HelicopterFeedbackLinearization` (eqs. 32-33, outer travel loop through roll).
- :class:`UnicycleIOLinearization` (eqs. 43-46, dynamic extension, ``v = 0`` handled) and
  :class:`UnicycleFeedforward` (eqs. 37-41).
- :class:`DMPController`: the DMP as the controller (eq. 28).
- :func:`track`: closed-loop simulation returning a :class:`ClosedLoopResult`.

Model predictive control lives in :mod:`aeroprim.control.mpc`.
"""

from __future__ import annotations

from aeroprim.control._dmp_controller import DMPController
from aeroprim.control._helicopter_fl import HelicopterFeedbackLinearization, HelicopterFLGains
from aeroprim.control._reference import Reference
from aeroprim.control._track import ClosedLoopResult, Controller, track
from aeroprim.control._uav_fl import UnicycleFeedforward, UnicycleIOLGains, UnicycleIOLinearization

__all__ = [
    "ClosedLoopResult",
    "Controller",
    "DMPController",
    "HelicopterFLGains",
    "HelicopterFeedbackLinearization",
    "Reference",
    "UnicycleFeedforward",
    "UnicycleIOLGains",
    "UnicycleIOLinearization",
    "track",
]
