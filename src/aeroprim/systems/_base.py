"""The one protocol every vehicle model follows: ``x' = f(x, u)`` with names, units, Jacobians and limits.

The contract has two sides:

- **Callers** (controllers, integrators, certificates, learning) use only the public methods :meth:`System.f`,
  :meth:`System.dfdx`, :meth:`System.dfdu`, :meth:`System.jacobians` and :meth:`System.step_rk4`. By default they
  validate their inputs (last axis length, finiteness) and broadcast the leading axes of ``x`` and ``u`` against
  each other. ``check=False`` skips both, for inner loops whose arrays were validated once: ``x`` (..., n) and
  ``u`` (..., m) must then be float arrays with equal leading axes (non-finite values pass through, so a
  diverging batch can be detected by the caller).
- **Implementers** (a new vehicle model) derive from :class:`System` and override the kernels ``_f``, ``_dfdx``
  and ``_dfdu`` (vectorized over any leading axes) and the bounds; nothing outside a model's own class calls them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array
from aeroprim._errors import ShapeError
from aeroprim.systems._rk4 import rk4_step

__all__ = ["System"]

FloatArray = NDArray[np.float64]


class System(ABC):
    """A continuous-time, input-affine or general vehicle model ``x' = f(x, u)``.

    Subclasses set the class attributes ``name``, ``state_names``, ``state_units``, ``input_names`` and
    ``input_units`` and implement ``_f``, ``_dfdx``, ``_dfdu`` and the properties ``input_lower`` /
    ``input_upper``.
    """

    name: str = ""
    state_names: tuple[str, ...] = ()
    state_units: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    input_units: tuple[str, ...] = ()

    # ------------------------------------------------------------------ sizes and limits
    @property
    def n_states(self) -> int:
        """Number of states ``n``."""
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        """Number of inputs ``m``."""
        return len(self.input_names)

    @property
    def units(self) -> dict[str, str]:
        """Unit of every state and input, by name."""
        return dict(zip(self.state_names + self.input_names, self.state_units + self.input_units, strict=True))

    @property
    @abstractmethod
    def input_lower(self) -> FloatArray:
        """Lower input bounds, shape (m,)."""

    @property
    @abstractmethod
    def input_upper(self) -> FloatArray:
        """Upper input bounds, shape (m,)."""

    def saturate(self, u: ArrayLike) -> FloatArray:
        """Project inputs onto the admissible set (a box unless a model says otherwise).

        Parameters
        ----------
        u : array_like, shape (..., m)

        Returns
        -------
        ndarray, shape (..., m)
        """
        arr = self.check_input(u)
        return np.clip(arr, self.input_lower, self.input_upper)

    def is_admissible(self, u: ArrayLike, *, atol: float = 1e-12) -> NDArray[np.bool_]:
        """True where ``u`` (shape (..., m)) lies in the admissible input set (within ``atol``)."""
        arr = self.check_input(u)
        return np.all(np.abs(self.saturate(arr) - arr) <= atol, axis=-1)

    # ------------------------------------------------------------------ validation
    def check_state(self, x: ArrayLike, name: str = "x") -> FloatArray:
        """Return ``x`` as a finite float array whose last axis has length ``n_states``."""
        arr = check_array(x, name, ndim=None)
        if arr.ndim == 0 or arr.shape[-1] != self.n_states:
            raise ShapeError(
                f"{name}: expected shape (..., {self.n_states}) for the {self.name} states "
                f"{', '.join(self.state_names)}, got {arr.shape}"
            )
        return arr

    def check_input(self, u: ArrayLike, name: str = "u") -> FloatArray:
        """Return ``u`` as a finite float array whose last axis has length ``n_inputs``."""
        arr = check_array(u, name, ndim=None)
        if arr.ndim == 0 or arr.shape[-1] != self.n_inputs:
            raise ShapeError(
                f"{name}: expected shape (..., {self.n_inputs}) for the {self.name} inputs "
                f"{', '.join(self.input_names)}, got {arr.shape}"
            )
        return arr

    def _pair(self, x: ArrayLike, u: ArrayLike) -> tuple[FloatArray, FloatArray]:
        xa = self.check_state(x)
        ua = self.check_input(u)
        try:
            lead = np.broadcast_shapes(xa.shape[:-1], ua.shape[:-1])
        except ValueError:
            raise ShapeError(f"x, u: leading (batch) axes must broadcast, got x {xa.shape} and u {ua.shape}") from None
        return (
            np.broadcast_to(xa, (*lead, self.n_states)),
            np.broadcast_to(ua, (*lead, self.n_inputs)),
        )

    # ------------------------------------------------------------------ dynamics (the callers' contract)
    def _args(self, x: ArrayLike, u: ArrayLike, check: bool) -> tuple[FloatArray, FloatArray]:
        if check:
            return self._pair(x, u)
        return x, u  # type: ignore[return-value]  # check=False: the caller guarantees float arrays

    def f(self, x: ArrayLike, u: ArrayLike, *, check: bool = True) -> FloatArray:
        """State derivative ``x' = f(x, u)``.

        Parameters
        ----------
        x : array_like, shape (..., n)
        u : array_like, shape (..., m)
            Leading axes broadcast against those of ``x`` (equal leading axes with ``check=False``).
        check : bool
            Validate and broadcast (default); ``False`` for inner loops over validated float arrays.

        Returns
        -------
        ndarray, shape (..., n)
        """
        return self._f(*self._args(x, u, check))

    def dfdx(self, x: ArrayLike, u: ArrayLike, *, check: bool = True) -> FloatArray:
        """Jacobian ``df/dx``, shape (..., n, n) (analytic); arguments as in :meth:`f`."""
        return self._dfdx(*self._args(x, u, check))

    def dfdu(self, x: ArrayLike, u: ArrayLike, *, check: bool = True) -> FloatArray:
        """Jacobian ``df/du``, shape (..., n, m) (analytic); arguments as in :meth:`f`."""
        return self._dfdu(*self._args(x, u, check))

    def jacobians(self, x: ArrayLike, u: ArrayLike, *, check: bool = True) -> tuple[FloatArray, FloatArray]:
        """Both Jacobians ``(df/dx, df/du)``, shapes (..., n, n) and (..., n, m); arguments as in :meth:`f`."""
        xa, ua = self._args(x, u, check)
        return self._dfdx(xa, ua), self._dfdu(xa, ua)

    def step_rk4(self, x: ArrayLike, u: ArrayLike, h: float, *, check: bool = True) -> FloatArray:
        """One RK4 step of length ``h`` (s) with the input ``u`` held constant (zero-order hold).

        Parameters
        ----------
        x : array_like, shape (..., n)
        u : array_like, shape (..., m)
            As in :meth:`f`.
        h : float
            Step, s.
        check : bool
            As in :meth:`f`.

        Returns
        -------
        ndarray, shape (..., n)
            The state after ``h`` (:func:`~aeroprim.systems.rk4_step`).
        """
        xa, ua = self._args(x, u, check)
        kernel = self._f
        return rk4_step(lambda _t, xs: kernel(xs, ua), 0.0, float(h), xa)

    # ------------------------------------------------------------------ kernels (the implementers' contract)
    @abstractmethod
    def _f(self, x: FloatArray, u: FloatArray) -> FloatArray:
        """Unchecked kernel of :meth:`f`; ``x`` (..., n), ``u`` (..., m) with equal leading axes.

        Implemented by every model; called only through :meth:`f`, :meth:`step_rk4` and the other public methods.
        """

    @abstractmethod
    def _dfdx(self, x: FloatArray, u: FloatArray) -> FloatArray:
        """Unchecked kernel of :meth:`dfdx`."""

    @abstractmethod
    def _dfdu(self, x: FloatArray, u: FloatArray) -> FloatArray:
        """Unchecked kernel of :meth:`dfdu`."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, states={self.state_names}, inputs={self.input_names})"
