"""The public surface: every subpackage's ``__all__``, as a snapshot.

A name in ``__all__`` is a promise to users; this test makes every change to the promise deliberate. When a
package's surface changes on purpose, update :data:`SURFACE` (``python tests/test_public_api.py`` prints the
current one). Internals stay importable from their private modules (tests do so); they do not belong here.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys

import pytest

import aeroprim

#: Package -> its ``__all__``, sorted.
SURFACE: dict[str, tuple[str, ...]] = {
    "aeroprim": (
        "AeroprimError",
        "DataError",
        "DivergenceError",
        "DuplicateNameError",
        "IncompatibleError",
        "LibraryBusyError",
        "LibraryError",
        "NotCertifiedError",
        "NotFoundError",
        "SchemaError",
        "ShapeError",
        "SolverError",
        "UnknownNameError",
        "ValidationError",
        "__version__",
    ),
    "aeroprim.analysis": (
        "BoxMeasure",
        "CERTIFICATE_SCHEMA",
        "ClosedLoopCertificate",
        "ClosedLoopDiagnosis",
        "ClosedLoopField",
        "ConstraintCheck",
        "ContractionCertificate",
        "FLIGHT_CONTROLLERS",
        "JordanMetric",
        "MAX_CONDITION",
        "MetricSearchResult",
        "MetricVerification",
        "PairConvergence",
        "REGION_KINDS",
        "ReachableTube",
        "StateBox",
        "TUBE_METHODS",
        "TrajectoryMeasure",
        "TubeValidation",
        "certify_box",
        "certify_closed_loop",
        "certify_dmp",
        "certify_flight",
        "certify_linear",
        "certify_trajectory",
        "check_boxes",
        "closed_loop_field",
        "combine_certificates",
        "diagnose_closed_loop",
        "dmp_jacobian",
        "dmp_phase_rate",
        "find_metric",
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
    ),
    "aeroprim.cli": (
        "app",
        "main",
    ),
    "aeroprim.control": (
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
    ),
    "aeroprim.control.mpc": (
        "COLD_STARTS",
        "DEMO_LIMIT_FRACTION",
        "INTEGRATORS",
        "MPCSettings",
        "MPCStep",
        "MultipleShootingMPC",
        "STABILIZE_PRESETS",
        "StabilizationResult",
        "TrackingResult",
        "TrackingSettings",
        "demonstration_arrays",
        "save_demonstration",
        "settings_from_dict",
        "stabilize",
        "stabilize_preset",
        "track_reference",
    ),
    "aeroprim.experiments": (
        "AgreementRow",
        "CertificateEntry",
        "FIGURE_KEYS",
        "Figure10Result",
        "Figure4Result",
        "Figure6Result",
        "Figure7Result",
        "Figure8Result",
        "Figure9Result",
        "FigureOutcome",
        "PrimitiveLearning",
        "ReproduceResult",
        "ReproduceSettings",
        "figure10_pi2_transfer",
        "figure4_helicopter",
        "figure6_point_stabilization",
        "figure7_dmp_internals",
        "figure8_combination",
        "figure9_from_rollout",
        "figure9_tracking",
        "reproduce",
        "uav_demonstrations",
    ),
    "aeroprim.experiments.reproduce": (
        "AgreementRow",
        "CertificateEntry",
        "FIGURES",
        "FIGURE_KEYS",
        "FIGURE_TITLES",
        "FigureOutcome",
        "FigureResult",
        "FigureSpec",
        "ProgressCallback",
        "ReproduceResult",
        "ReproduceSettings",
        "failures",
        "reproduce",
    ),
    "aeroprim.io": (
        "DEFAULT_FIELDS",
        "Defect",
        "Demonstration",
        "FieldInfo",
        "IntendedGoal",
        "NAN_POLICIES",
        "Segment",
        "TopicInfo",
        "ULogSummary",
        "detect_format",
        "euler_to_quaternion",
        "find_maneuvers",
        "intended_goal",
        "is_ulog",
        "load_csv",
        "load_demonstration",
        "load_npz",
        "load_ulog",
        "npz_arrays",
        "parse_window",
        "quaternion_to_euler",
        "save_npz",
        "summarize_ulog",
        "synthetic_unicycle_demo",
    ),
    "aeroprim.learning": (
        "ANNEALING",
        "CallableCost",
        "ClosedLoop",
        "ClosedLoopRollouts",
        "ClosedLoopTrajectories",
        "Cost",
        "CostTerms",
        "Eq47Cost",
        "LearningResult",
        "LinearRoller",
        "NOISE_REFERENCES",
        "PI2Settings",
        "ScaledEq47Cost",
        "Selection",
        "Trajectories",
        "ViaPointCost",
        "WithLimits",
        "as_cost",
        "as_terms",
        "best_feasible",
        "learn",
        "noise_schedule",
    ),
    "aeroprim.library": (
        "BuildResult",
        "BuildSettings",
        "CoverageReport",
        "ENV_VAR",
        "EXPORT_FORMAT",
        "EXPORT_VERSION",
        "KEEP",
        "Library",
        "OutsideHullError",
        "PrimitiveRecord",
        "SCHEMA_VERSION",
        "SequencePart",
        "SequenceRecord",
        "SynthesisResult",
        "TaskRow",
        "build_library",
        "default_library_path",
        "export_primitive",
        "import_primitive",
        "library_coverage",
        "open_library",
        "parse_grid",
        "read_tasks",
        "synthesize",
        "validate_name",
    ),
    "aeroprim.planning": (
        "Bottleneck",
        "Box",
        "Cylinder",
        "Flights",
        "Maneuver",
        "ManeuverPart",
        "NoPlanError",
        "PieceSource",
        "Plan",
        "PlanSettings",
        "Planner",
        "ROUTE_PLANNERS",
        "Route",
        "Uncertainty",
        "WORLD_FORMAT",
        "World",
        "build_maneuver",
        "error_radius",
        "fly",
        "global_route",
        "load_world",
        "plan",
        "random_forest",
        "sample_conditions",
        "save_world",
        "tightest_passage",
        "world_from_dict",
        "world_to_dict",
    ),
    "aeroprim.plotting": (
        "coverage_figure",
        "history_figure",
        "learned_revisions",
        "plot_coverage",
        "plot_figure10",
        "plot_figure11",
        "plot_figure12",
        "plot_figure4",
        "plot_figure6",
        "plot_figure7",
        "plot_figure8",
        "plot_figure9",
        "plot_history",
        "plot_plan",
        "render_report",
        "save_figures",
        "write_report",
    ),
    "aeroprim.primitives": (
        "AlphaResult",
        "DMP",
        "DMPParams",
        "FIT_METHODS",
        "FORMULATIONS",
        "Features",
        "FitMethod",
        "FitResult",
        "Formulation",
        "LIMIT_CHECK_DT",
        "LIMIT_FIT_SYSTEMS",
        "Rollout",
        "RolloutOperator",
        "SerialResult",
        "aim_at",
        "clear_operator_cache",
        "combine_parallel",
        "common_duration",
        "dmp_from_record",
        "dmp_to_record",
        "features",
        "fit_dmp",
        "gaussian_activations",
        "integrate_reference",
        "iter_rollouts",
        "load_dmp",
        "optimize_alpha",
        "phase",
        "primitive_feasibility",
        "rollout_batch",
        "rollout_buffer",
        "rollout_feasibility",
        "rollout_operator",
        "save_dmp",
        "serial_combine",
        "system_matrix",
        "terminal_cost",
        "waypoint_cost",
    ),
    "aeroprim.systems": (
        "FEASIBILITY_SYSTEMS",
        "Feasibility",
        "Helicopter3DOF",
        "HelicopterParams",
        "LimitCheck",
        "Policy",
        "SYSTEM_NAMES",
        "System",
        "Trajectories",
        "Trajectory",
        "Unicycle2D",
        "UnicycleParams",
        "check_feasibility",
        "get_system",
        "limit_quantities",
        "rk4_step",
        "simulate",
    ),
}


def _packages() -> list[str]:
    names = ["aeroprim"]
    for info in pkgutil.walk_packages(aeroprim.__path__, "aeroprim."):
        if info.ispkg and not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return sorted(names)


def current_surface() -> dict[str, tuple[str, ...]]:
    """Package -> sorted ``__all__`` of every public (sub)package, as installed."""
    return {name: tuple(sorted(importlib.import_module(name).__all__)) for name in _packages()}


def test_every_public_package_is_in_the_snapshot() -> None:
    missing, gone = sorted(set(_packages()) - set(SURFACE)), sorted(set(SURFACE) - set(_packages()))
    assert not missing and not gone, (
        f"packages without a snapshot: {missing}; snapshots of packages that are gone: {gone}. Print the current "
        "surface with `PYTHONPATH=src python tests/test_public_api.py` and update SURFACE"
    )


@pytest.mark.parametrize("package", sorted(SURFACE))
def test_the_exported_names_are_the_snapshot(package: str) -> None:
    module = importlib.import_module(package)
    exported = list(module.__all__)
    assert len(exported) == len(set(exported)), f"{package}.__all__ lists a name twice"
    assert tuple(sorted(exported)) == SURFACE[package], (
        f"{package}.__all__ changed: added {sorted(set(exported) - set(SURFACE[package]))}, removed "
        f"{sorted(set(SURFACE[package]) - set(exported))}; if on purpose, update SURFACE (`PYTHONPATH=src python "
        "tests/test_public_api.py` prints it)"
    )


@pytest.mark.parametrize("package", sorted(SURFACE))
def test_every_exported_name_exists_and_is_public(package: str) -> None:
    module = importlib.import_module(package)
    for name in module.__all__:
        assert hasattr(module, name), f"{package}.__all__ lists {name!r}, which {package} does not define"
        assert not name.startswith("_") or name == "__version__", f"{package} exports the private {name!r}"


if __name__ == "__main__":  # print the current surface in SURFACE's layout
    sys.stdout.write("SURFACE: dict[str, tuple[str, ...]] = {\n")
    for pkg, names in current_surface().items():
        sys.stdout.write(f'    "{pkg}": (\n' + "".join(f'        "{n}",\n' for n in names) + "    ),\n")
    sys.stdout.write("}\n")
