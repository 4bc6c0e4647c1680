"""Dynamic Movement Primitives: basis and phase, imitation, exact batched rollout, parallel combination."""

from __future__ import annotations

from aeroprim.primitives._basis import Features, basis_centres, features, gaussian_activations, phase
from aeroprim.primitives._combination_weights import AlphaResult, optimize_alpha, terminal_cost, waypoint_cost
from aeroprim.primitives._combine import combine_parallel, common_duration
from aeroprim.primitives._dmp import DMP
from aeroprim.primitives._fit import FIT_METHODS, LIMIT_CHECK_DT, FitMethod, FitResult, fit_dmp
from aeroprim.primitives._fit_limits import LIMIT_FIT_SYSTEMS
from aeroprim.primitives._higher import FlatRollout, forcing_derivatives, rollout_flat
from aeroprim.primitives._operator import RolloutOperator, clear_operator_cache, rollout_operator, system_matrix
from aeroprim.primitives._params import FORMULATIONS, DMPParams, Formulation
from aeroprim.primitives._reference_integrator import integrate_reference
from aeroprim.primitives._retarget import aim_at, retarget_smoothly
from aeroprim.primitives._rollout import Rollout, iter_rollouts, rollout_batch, rollout_buffer
from aeroprim.primitives._rollout_feasibility import primitive_feasibility, rollout_feasibility
from aeroprim.primitives._serial import SerialResult, serial_combine
from aeroprim.primitives._serialize import dmp_from_record, dmp_to_record, load_dmp, save_dmp

__all__ = [
    "DMP",
    "FIT_METHODS",
    "FORMULATIONS",
    "LIMIT_CHECK_DT",
    "LIMIT_FIT_SYSTEMS",
    "AlphaResult",
    "DMPParams",
    "Features",
    "FitMethod",
    "FitResult",
    "FlatRollout",
    "Formulation",
    "Rollout",
    "RolloutOperator",
    "SerialResult",
    "aim_at",
    "basis_centres",
    "clear_operator_cache",
    "combine_parallel",
    "common_duration",
    "dmp_from_record",
    "dmp_to_record",
    "features",
    "fit_dmp",
    "forcing_derivatives",
    "gaussian_activations",
    "integrate_reference",
    "iter_rollouts",
    "load_dmp",
    "optimize_alpha",
    "phase",
    "primitive_feasibility",
    "retarget_smoothly",
    "rollout_batch",
    "rollout_buffer",
    "rollout_feasibility",
    "rollout_flat",
    "rollout_operator",
    "save_dmp",
    "serial_combine",
    "system_matrix",
    "terminal_cost",
    "waypoint_cost",
]
