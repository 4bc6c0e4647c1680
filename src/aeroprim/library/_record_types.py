"""What the library hands out: immutable records of stored primitives and sequences."""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim.primitives import DMP

__all__ = ["PrimitiveRecord", "SequencePart", "SequenceRecord"]


@dataclass(frozen=True, eq=False)
class PrimitiveRecord:
    """One revision of a stored primitive.

    Attributes
    ----------
    name : str
        Unique in the library (shared by all revisions of the primitive).
    dmp : DMP
        The primitive itself (state names and units, start, goal, duration, formulation, basis, weights).
    system : str
        The vehicle or system it is for, e.g. ``"uav2d"`` or ``"helicopter"``.
    provenance : dict or None
        Where it came from: e.g. ``{"source": path, "sha256": hex}`` or the MPC setup that made it.
    learning : dict or None
        Learning history (costs per update, settings, seed), filled by PI^2.
    certificate : dict or None
        Contraction certificate, filled by the analysis.
    metadata : dict
        Anything else (JSON values).
    created : datetime
        When this revision was stored (UTC).
    revision : int
        1 for the first version; each :meth:`Library.update` adds one.
    """

    name: str
    dmp: DMP
    system: str
    provenance: dict[str, Any] | None = None
    learning: dict[str, Any] | None = None
    certificate: dict[str, Any] | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    created: datetime | None = None
    revision: int = 1

    @property
    def goal(self) -> NDArray[np.float64]:
        """The primitive's goal, shape (n_dims,)."""
        return np.asarray(self.dmp.goal)

    def summary(self) -> dict[str, Any]:
        """JSON-ready description for people and for ``--json`` (weights summarized by their shape)."""
        d = self.dmp
        return {
            "name": self.name,
            "revision": self.revision,
            "system": self.system,
            "created": None if self.created is None else self.created.isoformat(),
            "state_names": list(d.state_names),
            "units": list(d.units),
            "start": d.start.tolist(),
            "goal": d.goal.tolist(),
            "duration": d.duration,
            "formulation": d.params.formulation,
            "n_basis": d.n_basis,
            "weights_shape": list(d.weights.shape),
            "provenance": self.provenance,
            "has_learning": self.learning is not None,
            "has_certificate": self.certificate is not None,
            "metadata": self.metadata,
        }


@dataclass(frozen=True)
class SequencePart:
    """One primitive of a stored sequence, pinned to the revision it was built from."""

    name: str
    revision: int


@dataclass(frozen=True, eq=False)
class SequenceRecord:
    """A serial combination stored by reference: its parts (pinned revisions) and the blending window.

    Replaying it is ``serial_combine([library.get(p.name, p.revision).dmp for p in parts], blend=blend)``.
    """

    name: str
    system: str
    parts: tuple[SequencePart, ...]
    blend: float = 0.0
    metadata: dict[str, Any] = field(default_factory=dict)
    created: datetime | None = None
    revision: int = 1

    def summary(self) -> dict[str, Any]:
        """JSON-ready description."""
        return {
            "name": self.name,
            "kind": "sequence",
            "revision": self.revision,
            "system": self.system,
            "created": None if self.created is None else self.created.isoformat(),
            "parts": [{"name": p.name, "revision": p.revision} for p in self.parts],
            "blend": self.blend,
            "metadata": self.metadata,
        }
