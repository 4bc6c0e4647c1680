"""The one exception hierarchy of aeroprim.

Every error that aeroprim raises on purpose is an :class:`AeroprimError`. The subclasses also derive
from the matching built-in exception, so ``except ValueError`` keeps working for callers who do not
know aeroprim::

    AeroprimError
    ├── ValidationError (ValueError)      a value is out of range, not finite, of the wrong kind
    │   ├── ShapeError                     an array has the wrong number of dimensions or shape
    │   ├── IncompatibleError              objects that must agree (primitives to combine) do not
    │   └── UnknownNameError (KeyError)    a model, topic, field or option name that does not exist
    ├── DataError (ValueError)             a file or data set is malformed, truncated or of another format
    ├── SolverError (RuntimeError)         an optimizer (IPOPT, Clarabel, ...) failed; carries ``status``
    ├── DivergenceError (RuntimeError)     a simulation left the finite numbers; carries ``time``
    ├── NotCertifiedError                  a requested certificate could not be established
    └── LibraryError                       the maneuver library refused an operation
        ├── DuplicateNameError             a primitive of that name exists already
        ├── NotFoundError (KeyError)       no primitive of that name
        ├── LibraryBusyError               another process holds the write lock beyond the busy timeout
        └── SchemaError                    the database is corrupt, foreign or of a newer schema

Messages name the argument, what was expected and what came.
"""

from __future__ import annotations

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
]


class AeroprimError(Exception):
    """Base class of every error aeroprim raises on purpose."""


class ValidationError(AeroprimError, ValueError):
    """An argument has a value that is not allowed (range, finiteness, type)."""


class ShapeError(ValidationError):
    """An array argument has the wrong number of dimensions or the wrong shape."""


class IncompatibleError(ValidationError):
    """Objects that must agree with each other (e.g. primitives to combine) do not."""


class UnknownNameError(ValidationError, KeyError):
    """A name (model, topic, field, option) that does not exist."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class DataError(AeroprimError, ValueError):
    """A file or data set is malformed, truncated, empty or not of the expected format."""


class SolverError(AeroprimError, RuntimeError):
    """A numerical optimizer failed. ``status`` is the solver's own status string."""

    def __init__(self, message: str, status: str = "unknown") -> None:
        super().__init__(f"{message} (solver status: {status})")
        self.status = status


class DivergenceError(AeroprimError, RuntimeError):
    """A simulation or rollout produced non-finite values. ``time`` is when, in seconds."""

    def __init__(self, message: str, time: float | None = None) -> None:
        super().__init__(message if time is None else f"{message} (at t = {time:.6g} s)")
        self.time = time


class NotCertifiedError(AeroprimError):
    """A contraction certificate or reachability guarantee could not be established."""


class LibraryError(AeroprimError):
    """The maneuver library refused an operation; the database is unchanged."""


class DuplicateNameError(LibraryError):
    """A primitive with that name already exists in the library."""


class NotFoundError(LibraryError, KeyError):
    """No primitive with that name in the library."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class LibraryBusyError(LibraryError):
    """Another process held the library's write lock for longer than the busy timeout; nothing changed."""


class SchemaError(LibraryError):
    """The database file is corrupt, not an aeroprim library, or of a newer schema version."""
