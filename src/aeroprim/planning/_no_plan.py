"""The planners' refusal: no plan whose tube keeps the margin, where and by how much."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import NotCertifiedError

__all__ = ["NoPlanError"]


class NoPlanError(NotCertifiedError):
    """No plan whose tube keeps the margin: where it fails and by how much.

    Attributes
    ----------
    clearance : float
        The tightest passage's clearance (m; its width is twice that), or the best tube's clearance.
    where : ndarray, shape (dims,)
    tube_radius : float
    margin : float
    stage : {"route", "maneuver", "tube"}
    """

    def __init__(self, message: str, *, clearance: float, where: NDArray[np.float64], tube_radius: float,
                 margin: float, stage: str) -> None:
        super().__init__(message)
        self.clearance, self.where, self.tube_radius, self.margin, self.stage = (clearance, where, tube_radius,
                                                                                  margin, stage)
