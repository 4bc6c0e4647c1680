"""The maneuver library: primitives in an SQLite file, queries, export/import and synthesis of new maneuvers.

- :func:`open_library` / :class:`Library`: add, get (any revision), update (new revision), remove, list,
  query by system / goal box / name pattern, nearest goals, sequences of primitives.
- :class:`PrimitiveRecord`, :class:`SequenceRecord`: what is stored.
- :func:`export_primitive` / :func:`import_primitive`: one primitive as a versioned ``.npz`` file.
- :func:`build_library` / :class:`BuildSettings` / :class:`BuildResult`: a library over a goal grid
  (:func:`parse_grid`), one task per goal (MPC, imitation, feasibility, certificate) on Dask; resumable.
- :func:`library_coverage` / :class:`CoverageReport`: the part of the goal box synthesis reaches.
- :func:`synthesize`: convex weights of stored primitives that reach a requested goal (LP), or
  :class:`OutsideHullError`.

Location: an explicit path, else ``$AEROPRIM_LIBRARY``, else ``library.sqlite`` in the user data directory.
Arrays are stored as raw bytes with dtype and shape; loading never unpickles or runs code.
"""

from __future__ import annotations

from aeroprim.library._build import BuildResult, build_library, default_workers
from aeroprim.library._build_store import TaskRow, read_tasks
from aeroprim.library._build_task import FAILURE_KINDS, BuildSettings, run_task, task_key
from aeroprim.library._coverage import CoverageReport, inside_hull, inside_hulls, library_coverage
from aeroprim.library._exchange import EXPORT_FORMAT, EXPORT_VERSION, export_primitive, import_primitive
from aeroprim.library._grid import parse_grid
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
    "FAILURE_KINDS",
    "KEEP",
    "SCHEMA_VERSION",
    "BuildResult",
    "BuildSettings",
    "CoverageReport",
    "GoalTable",
    "Library",
    "OutsideHullError",
    "PrimitiveRecord",
    "SequencePart",
    "SequenceRecord",
    "SynthesisResult",
    "TaskRow",
    "build_library",
    "default_library_path",
    "default_workers",
    "export_primitive",
    "hull_dims",
    "hull_vertices",
    "import_primitive",
    "inside_hull",
    "inside_hulls",
    "library_coverage",
    "open_library",
    "parse_grid",
    "read_tasks",
    "run_task",
    "synthesize",
    "task_key",
]
