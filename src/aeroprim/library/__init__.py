"""The maneuver library: primitives in an SQLite file, queries, export/import and synthesis of new maneuvers.

- :func:`open_library` / :class:`Library`: add, get (any revision), update (new revision), remove, list,
  query by system / goal box / name pattern, nearest goals, sequences of primitives.
- :class:`PrimitiveRecord`, :class:`SequenceRecord`: what is stored.
- :func:`export_primitive` / :func:`import_primitive`: one primitive as a versioned ``.npz`` file.
- :func:`synthesize`: convex weights of stored primitives that reach a requested goal (LP), or
  :class:`OutsideHullError`.

Location: an explicit path, else ``$AEROPRIM_LIBRARY``, else ``library.sqlite`` in the user data directory.
Arrays are stored as raw bytes with dtype and shape; loading never unpickles or runs code.
"""

from __future__ import annotations

from aeroprim.library._exchange import EXPORT_FORMAT, EXPORT_VERSION, export_primitive, import_primitive
from aeroprim.library._library import ENV_VAR, KEEP, Library, default_library_path, open_library
from aeroprim.library._queries import GoalTable
from aeroprim.library._records import PrimitiveRecord, SequencePart, SequenceRecord
from aeroprim.library._schema import APPLICATION_ID, SCHEMA_VERSION
from aeroprim.library._synthesis import OutsideHullError, SynthesisResult, hull_dims, hull_vertices, synthesize

__all__ = [
    "APPLICATION_ID",
    "ENV_VAR",
    "EXPORT_FORMAT",
    "EXPORT_VERSION",
    "KEEP",
    "SCHEMA_VERSION",
    "GoalTable",
    "Library",
    "OutsideHullError",
    "PrimitiveRecord",
    "SequencePart",
    "SequenceRecord",
    "SynthesisResult",
    "default_library_path",
    "export_primitive",
    "hull_dims",
    "hull_vertices",
    "import_primitive",
    "open_library",
    "synthesize",
]
