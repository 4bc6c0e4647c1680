"""The paper's scenarios as functions returning result objects (no plotting inside).

- Figure 4: :func:`helicopter_figure4` -> :class:`HelicopterFigure4Result`.
- Figures 6 and 9: :func:`figure6_point_stabilization`, :func:`uav_demonstrations`, :func:`figure9_tracking`,
  :func:`figure9_from_rollout` -> :class:`Figure6Result`, :class:`Figure9Result`.
- Figure 8: :func:`uav_combination` -> :class:`UAVCombinationResult` (with :class:`aeroprim.systems.Feasibility`).
- Figure 7: :func:`figure7_dmp_internals` -> :class:`Figure7Result`.
- Figures 10-12: :func:`pi2_transfer` -> :class:`PI2TransferResult` (:class:`PrimitiveLearning` per primitive).
- The whole section 3: :func:`reproduce` -> :class:`ReproduceResult` (figures, :class:`AgreementRow`,
  :class:`CertificateEntry`, :class:`ReproduceSettings`).
"""

from __future__ import annotations

from aeroprim.experiments._dmp_internals import Figure7Result, figure7_dmp_internals
from aeroprim.experiments._helicopter import HelicopterFigure4Result, helicopter_figure4
from aeroprim.experiments._pi2 import PI2TransferResult, PrimitiveLearning, pi2_transfer, synthetic_unicycle_demo
from aeroprim.experiments._reproduce import ProgressCallback, ReproduceResult, reproduce
from aeroprim.experiments._reproduce_settings import ReproduceSettings
from aeroprim.experiments._reproduce_types import (
    FIGURE_KEYS,
    FIGURE_TITLES,
    AgreementRow,
    CertificateEntry,
    FigureOutcome,
)
from aeroprim.experiments._uav_combination import UAVCombinationResult, uav_combination
from aeroprim.experiments._uav_mpc import (
    DEMONSTRATION_SETTINGS,
    Figure6Result,
    Figure9Result,
    figure6_point_stabilization,
    figure9_from_rollout,
    figure9_tracking,
    uav_demonstrations,
)

__all__ = [
    "DEMONSTRATION_SETTINGS",
    "FIGURE_KEYS",
    "FIGURE_TITLES",
    "AgreementRow",
    "CertificateEntry",
    "Figure6Result",
    "Figure7Result",
    "Figure9Result",
    "FigureOutcome",
    "HelicopterFigure4Result",
    "PI2TransferResult",
    "PrimitiveLearning",
    "ProgressCallback",
    "ReproduceResult",
    "ReproduceSettings",
    "UAVCombinationResult",
    "figure6_point_stabilization",
    "figure7_dmp_internals",
    "figure9_from_rollout",
    "figure9_tracking",
    "helicopter_figure4",
    "pi2_transfer",
    "reproduce",
    "synthetic_unicycle_demo",
    "uav_combination",
    "uav_demonstrations",
]
