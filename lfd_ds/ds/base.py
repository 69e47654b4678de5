"""What a dynamical system is in this package: the :class:`DynamicalSystem` protocol.

A dynamical system (DS) is a vector field ``x' = f(x)``: a callable ``ds(X) -> X_dot``
vectorised over positions ``X`` of shape (N, d) (a single point of shape (d,) gives shape
(d,)), with the state dimension ``dim`` and the ``attractor`` x* (shape (d,), or ``None``
for a DS without one, such as :class:`~lfd_ds.ds.analytic.NullDS`). The analytic systems
(:mod:`lfd_ds.ds.analytic`), the GMM-weighted linear DS (:class:`~lfd_ds.ds.gmm_ds.GMMDS`)
and a fitted :class:`~lfd_ds.ds.seds.SEDS` all follow it; nothing has to inherit from it.

A DS may also offer the fast path of :class:`SupportsAtPoint`, ``at_point(x) -> list``
on a plain sequence of d floats: the controller's 1 kHz loop looks it up with
``getattr(task, "at_point", None)`` and falls back to ``ds(x)`` without it.

Both protocols are :func:`typing.runtime_checkable`, so ``isinstance(obj, DynamicalSystem)``
tests that the members exist (not their signatures). An unfitted
:class:`~lfd_ds.ds.seds.SEDS` has no ``dim`` yet and is not a DS.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

__all__ = ["DynamicalSystem", "SupportsAtPoint"]


@runtime_checkable
class DynamicalSystem(Protocol):
    """A vector field ``x' = f(x)`` with an attractor.

    Attributes
    ----------
    dim : int
        State dimension d.
    attractor : ndarray, shape (d,), or None
        The equilibrium x* every trajectory converges to; None when there is none.

    Examples
    --------
    >>> from lfd_ds.ds import LinearDS
    >>> isinstance(LinearDS(-2.0), DynamicalSystem)
    True
    """

    @property
    def dim(self) -> int:
        """State dimension d."""
        ...

    @property
    def attractor(self) -> np.ndarray | None:
        """x*, shape (d,), or None."""
        ...

    def __call__(self, X: npt.ArrayLike) -> np.ndarray:
        """Velocities of the field.

        Parameters
        ----------
        X : array-like, shape (N, d) or (d,)
            Positions.

        Returns
        -------
        X_dot : ndarray, shape (N, d) or (d,)
            ``f(X)``, the shape of ``X``.
        """
        ...


@runtime_checkable
class SupportsAtPoint(Protocol):
    """The optional single-point fast path of a DS (the controller's hot loop)."""

    def at_point(self, x: Sequence[float]) -> list[float]:
        """``f(x)`` at one point.

        Parameters
        ----------
        x : sequence of float, length d
            One position (a list is the cheapest input).

        Returns
        -------
        list of float, length d
            The velocity; equal to ``ds(np.asarray(x))`` (the analytic systems agree bit for
            bit).
        """
        ...
