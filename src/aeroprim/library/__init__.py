"""The maneuver library: primitives in an SQLite file, queries, export/import and synthesis of new maneuvers.

- :func:`open_library` / :class:`Library`: add, get (any revision), update (new revision; :data:`KEEP` carries
  a field over), remove, list, query by system / goal box / name pattern, nearest goals, sequences of
  primitives; :func:`validate_name` says whether a name can be stored.
- :class:`PrimitiveRecord`, :class:`SequenceRecord` (of :class:`SequencePart`): what is stored.
- :func:`export_primitive` / :func:`import_primitive`: one primitive as a versioned ``.npz`` file.
- :func:`build_library` / :class:`BuildSettings` / :class:`BuildResult`: a library over a goal grid
  (:func:`parse_grid`), one task per goal (MPC, imitation, feasibility, certificate) on Dask; resumable;
  :func:`read_tasks` lists the tasks (:class:`TaskRow`) a build recorded.
- :func:`library_coverage` / :class:`CoverageReport`: the part of the goal box synthesis reaches.
- :class:`Barycentric`: the barycentric weights of a point in the Delaunay simplex of a set of goals holding it
  (the nearest hull point's outside), shared by simplex synthesis and the planner's pieces.
- :func:`synthesize` -> :class:`SynthesisResult`: convex weights of stored primitives that reach a requested goal
  (NNLS with a weighted sum-1 row, then the equality polished on the support), or :class:`OutsideHullError`.

Location: an explicit path, else ``$AEROPRIM_LIBRARY`` (:data:`ENV_VAR`), else ``library.sqlite`` in the user data
directory (:func:`default_library_path`). Arrays are stored as raw bytes with dtype and shape; loading never
unpickles or runs code.

Modules: ``_library`` (the :class:`Library` handle), ``_schema`` (tables, versions, migrations), ``_sql_rows``
(table rows to and from records), ``_record_types`` (the records), ``_codec`` (arrays as bytes, strict JSON),
``_queries``, ``_goal_index``, ``_warm``, ``_synthesis``, ``_coverage``, ``_exchange``,
``_grid``, ``_build*``.
"""

from __future__ import annotations

from aeroprim._barycentric import Barycentric
from aeroprim.library._build import BuildResult, build_library
from aeroprim.library._build_store import TaskRow, read_tasks
from aeroprim.library._build_task import BuildSettings
from aeroprim.library._coverage import CoverageReport, library_coverage
from aeroprim.library._exchange import EXPORT_FORMAT, EXPORT_VERSION, export_primitive, import_primitive
from aeroprim.library._grid import parse_grid
from aeroprim.library._library import ENV_VAR, KEEP, Library, default_library_path, open_library
from aeroprim.library._record_types import PrimitiveRecord, SequencePart, SequenceRecord
from aeroprim.library._schema import SCHEMA_VERSION
from aeroprim.library._sql_rows import validate_name
from aeroprim.library._synthesis import OutsideHullError, SynthesisResult, synthesize

__all__ = [
    "ENV_VAR",
    "EXPORT_FORMAT",
    "EXPORT_VERSION",
    "KEEP",
    "SCHEMA_VERSION",
    "Barycentric",
    "BuildResult",
    "BuildSettings",
    "CoverageReport",
    "Library",
    "OutsideHullError",
    "PrimitiveRecord",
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
]
