"""Closed-loop tracking: a controller, a model and a reference in, states, inputs and errors out.

A :class:`Controller` turns a :class:`~aeroprim.control.Reference` into a feedback policy on the model. A
controller with internal states (the dynamic extension of the 2D UAV) integrates an augmented plant; the
result always reports the vehicle's own states and the inputs the vehicle received.
"""

from __future__ import annotations

import logging
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_positive
from aeroprim._errors import ShapeError, ValidationError
from aeroprim.control._reference import Reference
from aeroprim.systems import Policy, System, simulate

__all__ = ["ClosedLoopResult", "Controller", "track"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]


class Controller(ABC):
    """A feedback law built for a reference.

    Subclasses implement :meth:`policy`; those with internal states override :meth:`plant`,
    :meth:`initial_state`, :meth:`vehicle_state` and :meth:`vehicle_input`.

    Attributes
    ----------
    batched_references : bool
        True if :meth:`policy` accepts a batch of references (a :class:`Reference` with batch axes ``B``): the
        law then reads one reference row (*B, D) at each time and its inputs broadcast it against the states'
        leading axes, so states (*B, n_plant) get one reference each. False (the default) for a controller
        built for one reference; batched closed loops then build one policy per reference.
    """

    batched_references: ClassVar[bool] = False

    @abstractmethod
    def policy(self, system: System, reference: Reference) -> Policy:
        """The feedback law ``u = policy(t, x)`` on the plant's states (shape (..., n_plant)).

        With a batch of references (only if :attr:`batched_references`), ``u`` has shape
        (*broadcast(..., B), m_plant).
        """

    def plant(self, system: System) -> System:
        """The system actually integrated (the vehicle, or the vehicle with controller states)."""
        return system

    def initial_state(self, system: System, x0: FloatArray) -> FloatArray:
        """Plant initial state from the vehicle's initial state ``x0`` (n,)."""
        return x0

    def vehicle_state(self, system: System, x_plant: FloatArray) -> FloatArray:
        """The vehicle's states (..., n) from plant states."""
        return x_plant

    def vehicle_input(self, system: System, x_plant: FloatArray, u_plant: FloatArray) -> FloatArray:
        """The inputs the vehicle receives (..., m) from plant states and inputs."""
        return u_plant


@dataclass(frozen=True)
class ClosedLoopResult:
    """Outcome of :func:`track`.

    Attributes
    ----------
    t : ndarray, shape (N,)
    x : ndarray, shape (N, n)
        Vehicle states.
    u : ndarray, shape (N, m)
        Inputs applied to the vehicle (after saturation).
    u_requested : ndarray, shape (N, m_plant)
        Plant inputs the controller asked for, before saturation.
    u_plant : ndarray, shape (N, m_plant)
        Plant inputs applied.
    reference : ndarray, shape (N, D)
        Desired positions at ``t``; ``reference_rate`` likewise for velocities.
    reference_names : tuple of str, length D
    error : ndarray, shape (N, D)
        ``x[:, reference_names] - reference``.
    rmse, max_error : ndarray, shape (D,)
        Root-mean-square and largest absolute tracking error per referenced state.
    n_saturated : int
        Steps at which at least one input was clipped.
    saturation_counts : ndarray of int, shape (m_plant,)
        Steps at which each plant input was clipped.
    max_saturation_excess : ndarray, shape (m_plant,)
        Largest ``|requested - applied|`` of each plant input.
    state_names, input_names, plant_input_names : tuple of str
    """

    t: FloatArray
    x: FloatArray
    u: FloatArray
    u_requested: FloatArray
    u_plant: FloatArray
    reference: FloatArray
    reference_rate: FloatArray
    reference_names: tuple[str, ...]
    error: FloatArray
    rmse: FloatArray
    max_error: FloatArray
    n_saturated: int
    saturation_counts: NDArray[np.int64]
    max_saturation_excess: FloatArray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    plant_input_names: tuple[str, ...]

    @property
    def saturated_fraction(self) -> float:
        """Fraction of the applied steps at which some input was clipped."""
        return self.n_saturated / max(1, self.t.size - 1)

    def state(self, name: str) -> FloatArray:
        """The time series of one vehicle state by name, shape (N,)."""
        if name not in self.state_names:
            raise ValidationError(f"name: expected one of {self.state_names}, got {name!r}")
        return self.x[:, self.state_names.index(name)]


_MAX_STEPS = 10_000_000


def _rms(err: FloatArray) -> FloatArray:
    """Root mean square over axis 0; rescaled where huge (finite) errors would overflow to inf."""
    with np.errstate(over="ignore"):
        plain = np.sqrt(np.mean(err**2, axis=0))
    if np.all(np.isfinite(plain)):
        return plain
    scale = np.max(np.abs(err), axis=0)
    safe = np.where(scale > 0, scale, 1.0)
    return np.asarray(safe * np.sqrt(np.mean((err / safe) ** 2, axis=0)) * (scale > 0))


def track(
    system: System,
    controller: Controller,
    reference: Reference,
    x0: ArrayLike,
    *,
    dt: float = 0.01,
    t_end: float | None = None,
    method: str = "rk4",
) -> ClosedLoopResult:
    """Simulate ``controller`` making ``system`` follow ``reference`` from ``x0``.

    Parameters
    ----------
    system : System
    controller : Controller
    reference : Reference
        Its names must be states of ``system``.
    x0 : array_like, shape (n,)
    dt : float
        Control and integration step, s (the input is held over each step).
    t_end : float, optional
        Final time; default the reference's last sample time.
    method : {"rk4", "solve_ivp"}

    Returns
    -------
    ClosedLoopResult
    """
    if not isinstance(reference, Reference):
        raise ValidationError(f"reference: expected a Reference, got {type(reference).__name__}")
    if reference.batch_shape:
        raise ShapeError(f"reference: expected a single reference (y of shape (N, D)), got a batch {reference.y.shape}")
    idx = reference.index_in(system.state_names)
    x_init = system.check_state(x0, "x0")
    if x_init.ndim != 1:
        raise ShapeError(f"x0: expected shape ({system.n_states},), got {x_init.shape}")
    h = check_positive(dt, "dt")
    end = reference.t_end if t_end is None else check_positive(t_end, "t_end")
    n = max(2, round(end / h) + 1)
    if n > _MAX_STEPS:
        raise ValidationError(f"dt: {h:g} s gives {n} steps over {end:g} s; at most {_MAX_STEPS} are allowed")
    t = np.linspace(0.0, (n - 1) * h, n)
    plant = controller.plant(system)
    traj = simulate(
        plant, controller.initial_state(system, x_init), controller.policy(system, reference), t, method=method
    )
    x = controller.vehicle_state(system, traj.x)
    u = controller.vehicle_input(system, traj.x, traj.u)
    y_ref, yd_ref, _ = reference.at(t)
    err = x[:, idx] - y_ref
    excess = np.abs(traj.u_requested - traj.u)[:-1]
    clipped = excess > 1e-12
    result = ClosedLoopResult(
        t=t,
        x=x,
        u=u,
        u_requested=traj.u_requested,
        u_plant=traj.u,
        reference=y_ref,
        reference_rate=yd_ref,
        reference_names=reference.names,
        error=err,
        rmse=_rms(err),
        max_error=np.max(np.abs(err), axis=0),
        n_saturated=int(np.sum(np.any(clipped, axis=-1))),
        saturation_counts=np.sum(clipped, axis=0).astype(np.int64),
        max_saturation_excess=np.max(excess, axis=0) if excess.size else np.zeros(plant.n_inputs),
        state_names=system.state_names,
        input_names=system.input_names,
        plant_input_names=plant.input_names,
    )
    if result.n_saturated:
        logger.info(
            "%s: inputs saturated on %d of %d steps (max excess %s)",
            system.name,
            result.n_saturated,
            n - 1,
            np.array2string(result.max_saturation_excess, precision=3),
        )
    return result
