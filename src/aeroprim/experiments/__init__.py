"""The paper's scenarios as functions returning result objects (no plotting inside), and the whole section 3.

One function per figure, named ``figure<N>_<topic>``, returning a ``Figure<N>Result``:

- Figure 4: :func:`figure4_helicopter` -> :class:`Figure4Result`.
- Figures 6 and 9: :func:`figure6_point_stabilization` -> :class:`Figure6Result`; :func:`figure9_tracking` and
  :func:`figure9_from_rollout` -> :class:`Figure9Result`; :func:`uav_demonstrations` (the MPC flights Figure 8
  imitates).
- Figure 7: :func:`figure7_dmp_internals` -> :class:`Figure7Result`.
- Figure 8: :func:`figure8_combination` -> :class:`Figure8Result` (with :class:`aeroprim.systems.Feasibility`).
- Figures 10-12 (one PI^2 run): :func:`figure10_pi2_transfer` -> :class:`Figure10Result`
  (:class:`PrimitiveLearning` per primitive).
- Beyond the paper, in 3-D on RotorPy: :func:`quadrotor_px4_hop` -> :class:`QuadrotorHopResult` (a real PX4 hop,
  re-targeted, flown in wind) and :func:`quadrotor_synthesized` -> :class:`QuadrotorSynthesisResult` (a maneuver
  synthesized from a minimum-snap library, flown beside RotorPy's MinSnap).
- The whole section 3: :func:`reproduce` -> :class:`ReproduceResult` (:class:`FigureOutcome` per figure,
  :class:`AgreementRow`, :class:`CertificateEntry`, :class:`ReproduceSettings`); the pipeline's parts are in
  :mod:`aeroprim.experiments.reproduce`.
"""

from __future__ import annotations

from aeroprim.experiments._beyond_planning import PlanningForestResult, planning_forest_2d, planning_forest_3d
from aeroprim.experiments._beyond_quadrotor import (
    QuadrotorHopResult,
    QuadrotorSynthesisResult,
    find_px4_log,
    quadrotor_px4_hop,
    quadrotor_synthesized,
)
from aeroprim.experiments._figure4_helicopter import Figure4Result, figure4_helicopter
from aeroprim.experiments._figure6_figure9_mpc import (
    Figure6Result,
    Figure9Result,
    figure6_point_stabilization,
    figure9_from_rollout,
    figure9_tracking,
    uav_demonstrations,
)
from aeroprim.experiments._figure7_dmp_internals import Figure7Result, figure7_dmp_internals
from aeroprim.experiments._figure8_combination import Figure8Result, figure8_combination
from aeroprim.experiments._figure10_pi2_transfer import Figure10Result, PrimitiveLearning, figure10_pi2_transfer
from aeroprim.experiments.reproduce import (
    FIGURE_KEYS,
    AgreementRow,
    CertificateEntry,
    FigureOutcome,
    ReproduceResult,
    ReproduceSettings,
    reproduce,
)

__all__ = [
    "FIGURE_KEYS",
    "AgreementRow",
    "CertificateEntry",
    "Figure4Result",
    "Figure6Result",
    "Figure7Result",
    "Figure8Result",
    "Figure9Result",
    "Figure10Result",
    "FigureOutcome",
    "PlanningForestResult",
    "PrimitiveLearning",
    "QuadrotorHopResult",
    "QuadrotorSynthesisResult",
    "ReproduceResult",
    "ReproduceSettings",
    "figure4_helicopter",
    "figure6_point_stabilization",
    "figure7_dmp_internals",
    "figure8_combination",
    "figure9_from_rollout",
    "figure9_tracking",
    "figure10_pi2_transfer",
    "find_px4_log",
    "planning_forest_2d",
    "planning_forest_3d",
    "quadrotor_px4_hop",
    "quadrotor_synthesized",
    "reproduce",
    "uav_demonstrations",
]
