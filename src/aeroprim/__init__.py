"""aeroprim: safe motion planning and learning for unmanned aerial systems.

Dynamic Movement Primitives imitate feasible maneuvers, combine in parallel and in series, improve by
PI^2, are certified by contraction analysis and are flown on vehicle models (Perk & Inalhan, 2022).
"""

from __future__ import annotations

from aeroprim._errors import (
    AeroprimError,
    DataError,
    DivergenceError,
    DuplicateNameError,
    IncompatibleError,
    LibraryBusyError,
    LibraryError,
    NotCertifiedError,
    NotFoundError,
    SchemaError,
    ShapeError,
    SolverError,
    UnknownNameError,
    ValidationError,
)

__version__ = "0.1.0"

__all__ = [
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
]
