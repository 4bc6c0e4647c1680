"""Contraction analysis: matrix measures, metrics, certificates, the combination rule and reachable tubes.

* :func:`matrix_measure` — ``mu_1``, ``mu_2``, ``mu_inf``, weighted by a metric, batched.
* :func:`measure_along`, :func:`measure_over_box` — the measure of a Jacobian along a trajectory / over a box,
  with a bound on what lies between samples.
* :func:`find_metric` (SDP, cvxpy + Clarabel) and :func:`jordan_metric` (Appendix B.3).
* :func:`certify_linear`, :func:`certify_trajectory`, :func:`certify_box`, :func:`certify_dmp`,
  :func:`combine_certificates` (Appendix B.4) -> :class:`ContractionCertificate`.
* :func:`verify_metric` — re-checks a certificate's metric and rate independently (rigorous only if it passes).
* :func:`certify_flight` — what flies: vehicle + controller tracking a primitive's rollout, with
  :func:`diagnose_closed_loop` saying where and why it is not contracting; the 2-D UAV under IO linearization
  in its linearizing coordinates (:func:`iol_generalized_jacobian`, a state-dependent metric).
* :func:`certify_closed_loop` — a model + controller + reference closed loop along its trajectory.
* :func:`certify_quadrotor` -> :class:`QuadrotorCertificate` — the quadrotor under RotorPy's SE3Control along a
  primitive, over a tube (:class:`DeviationBox`) in reduced attitude coordinates (MRP), its Jacobian enclosed
  by interval arithmetic over every time interval x the tube.
* :func:`linearization_tube` — a tight tube: the linearization along the reference plus a remainder bound.
* :func:`reachable_tube` (growth bound, as TIRA) -> :class:`ReachableTube`, checked against
  :class:`StateBox` constraints; :func:`validate_tube` and :func:`pairwise_convergence` measure soundness.
"""

from aeroprim.analysis._certify_jacobians import certify_box, certify_linear, certify_trajectory
from aeroprim.analysis._closed_loop_certificate import (
    ClosedLoopCertificate,
    ClosedLoopField,
    certify_closed_loop,
    closed_loop_field,
)
from aeroprim.analysis._constraints import ConstraintCheck, StateBox, check_boxes
from aeroprim.analysis._contraction_certificate import CERTIFICATE_SCHEMA, REGION_KINDS, ContractionCertificate
from aeroprim.analysis._diagnose import ClosedLoopDiagnosis, diagnose_closed_loop
from aeroprim.analysis._dmp import certify_dmp, combine_certificates, dmp_jacobian, dmp_phase_rate
from aeroprim.analysis._flight import FLIGHT_CONTROLLERS, FLIGHT_SPANS, certify_flight, flight_retime_factor
from aeroprim.analysis._integrate import simulate_batch
from aeroprim.analysis._iol_coordinates import IOL_COORDINATES, iol_generalized_jacobian, iol_transform
from aeroprim.analysis._jordan import JordanMetric, jordan_metric
from aeroprim.analysis._linear_tube import linearization_tube
from aeroprim.analysis._measures import matrix_measure, metric_transform, weighted_norm
from aeroprim.analysis._metric_search import MetricSearchResult, find_metric
from aeroprim.analysis._monte_carlo import PairConvergence, TubeValidation, pairwise_convergence, validate_tube
from aeroprim.analysis._quadrotor_certificate import DeviationBox, QuadrotorCertificate, certify_quadrotor
from aeroprim.analysis._rates import BoxMeasure, TrajectoryMeasure, measure_along, measure_over_box
from aeroprim.analysis._tube import TUBE_METHODS, ReachableTube, reachable_tube
from aeroprim.analysis._verify import MAX_CONDITION, MetricVerification, verify_metric

__all__ = [
    "CERTIFICATE_SCHEMA",
    "FLIGHT_CONTROLLERS",
    "FLIGHT_SPANS",
    "IOL_COORDINATES",
    "MAX_CONDITION",
    "REGION_KINDS",
    "TUBE_METHODS",
    "BoxMeasure",
    "ClosedLoopCertificate",
    "ClosedLoopDiagnosis",
    "ClosedLoopField",
    "ConstraintCheck",
    "ContractionCertificate",
    "DeviationBox",
    "JordanMetric",
    "MetricSearchResult",
    "MetricVerification",
    "PairConvergence",
    "QuadrotorCertificate",
    "ReachableTube",
    "StateBox",
    "TrajectoryMeasure",
    "TubeValidation",
    "certify_box",
    "certify_closed_loop",
    "certify_dmp",
    "certify_flight",
    "certify_linear",
    "certify_quadrotor",
    "certify_trajectory",
    "check_boxes",
    "closed_loop_field",
    "combine_certificates",
    "diagnose_closed_loop",
    "dmp_jacobian",
    "dmp_phase_rate",
    "find_metric",
    "flight_retime_factor",
    "iol_generalized_jacobian",
    "iol_transform",
    "jordan_metric",
    "linearization_tube",
    "matrix_measure",
    "measure_along",
    "measure_over_box",
    "metric_transform",
    "pairwise_convergence",
    "reachable_tube",
    "simulate_batch",
    "validate_tube",
    "verify_metric",
    "weighted_norm",
]
