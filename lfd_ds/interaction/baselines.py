"""The paper's baselines: first-order low-pass filters (Fig. 5) and fixed admittance (Fig. 6).

Both follow the same sensor-fault rule as the detector: a non-finite sample is counted and
replaced by zero force.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from lfd_ds._checks import positive as _positive
from lfd_ds.errors import ConfigError, DataError
from lfd_ds.interaction import _tank
from lfd_ds.interaction.admittance import Admittance
from lfd_ds.interaction.controller import MotionComplianceController, _list

__all__ = ["LowPassFilter", "FixedAdmittance"]


class LowPassFilter:
    """First-order low-pass filter ``y_k = y_{k-1} + alpha (u_k - y_{k-1})`` (Fig. 5 baseline).

    ``alpha = 1 - exp(-2 pi f_c dt)`` is the exact zero-order-hold discretisation of
    ``tau y' = u - y`` with ``tau = 1 / (2 pi f_c)``.

    Parameters
    ----------
    dt : float
        Sample period (s).
    cutoff : float, optional
        Cut-off frequency ``f_c`` (Hz). Give this or ``alpha``.
    alpha : float, optional
        Smoothing factor in (0, 1].
    dim : int, default 1
        Signal dimension.

    Notes
    -----
    For white noise the output variance is ``alpha / (2 - alpha)`` of the input's; a step
    reaches 90 % after ``ln(10) / (2 pi f_c)`` seconds.
    """

    def __init__(self, dt: float, cutoff: float | None = None, *, alpha: float | None = None, dim: int = 1):
        self._dt = _positive("dt", dt)
        if (cutoff is None) == (alpha is None):
            raise ConfigError("LowPassFilter: expected exactly one of cutoff (Hz) or alpha")
        if cutoff is not None:
            c = _positive("cutoff", cutoff)
            alpha = -math.expm1(-2.0 * math.pi * c * self._dt)
        if not (0.0 < alpha <= 1.0):
            raise ConfigError(f"alpha: expected 0 < alpha <= 1, found {alpha!r}")
        self._alpha = float(alpha)
        self._cutoff = None if cutoff is None else float(cutoff)
        if int(dim) != dim or dim < 1:
            raise ConfigError(f"dim: expected a positive integer, found {dim!r}")
        self._dim = int(dim)
        self.reset()

    def reset(self) -> None:
        """Zero the output."""
        self._y = [0.0] * self._dim
        self._faults = 0

    def step(self, u: npt.ArrayLike) -> np.ndarray:
        """Filter one sample; returns the output, shape (dim,)."""
        ul, fault = _tank.sanitize_force(_list("u", u, self._dim), None)
        self._faults += fault
        a = self._alpha
        self._y = [y + a * (x - y) for y, x in zip(self._y, ul, strict=True)]
        return np.array(self._y)

    def run(self, U: npt.ArrayLike) -> np.ndarray:
        """Filter a sequence, continuing from the current state.

        Parameters
        ----------
        U : array-like, shape (T, dim) or (T,) when dim = 1

        Returns
        -------
        ndarray, shape like ``U``
        """
        A = np.asarray(U, dtype=float)
        flat = A.ndim == 1 and self._dim == 1
        if flat:
            A = A[:, None]
        if A.ndim != 2 or A.shape[1] != self._dim:
            raise DataError(f"U: expected shape (T, {self._dim}), found {np.shape(U)}")
        out = np.empty_like(A)
        for k, row in enumerate(A):
            out[k] = self.step(row)
        return out[:, 0] if flat else out

    @property
    def alpha(self) -> float:
        """Smoothing factor."""
        return self._alpha

    @property
    def cutoff(self) -> float:
        """Cut-off frequency (Hz)."""
        if self._cutoff is not None:
            return self._cutoff
        return -math.log1p(-self._alpha) / (2 * math.pi * self._dt)

    @property
    def output(self) -> np.ndarray:
        """Current output, shape (dim,)."""
        return np.array(self._y)

    @property
    def faults(self) -> int:
        """Non-finite samples replaced by zero."""
        return self._faults

    def __repr__(self) -> str:
        return f"LowPassFilter(dt={self._dt}, cutoff={self.cutoff:.4g}, dim={self._dim})"


class _PassThrough:
    """A 'detector' that passes every (sanitised) force: h = 1, no tank."""

    def __init__(self, dim: int, dt: float, max_force: float | None = None):
        self.dim = dim
        self.dt = dt
        self._max_force = max_force
        self.reset()

    def reset(self) -> None:
        self._f = [0.0] * self.dim
        self.faults = 0

    def _step_list(self, force: list[float]) -> float:
        self._f, fault = _tank.sanitize_force(force, self._max_force)
        self.faults += fault
        return 1.0

    def step(self, force) -> float:
        return self._step_list(_list("force", force, self.dim))

    h = 1.0
    energy = math.nan

    @property
    def force(self) -> np.ndarray:
        return np.array(self._f)


class FixedAdmittance(MotionComplianceController):
    """Fixed admittance around the DS, no guidance detection (Fig. 6 and 8 baselines).

    ``M_a x_a'' = -D_a x_a' + F_e`` and ``x_d' = x_t' + x_a'``: every force passes (h = 1).
    Low damping lets the human move the robot easily but lets every disturbance through;
    high damping tracks the task but makes the human push hard.

    Parameters
    ----------
    task : DS callable or adaptive task
        As for :class:`~lfd_ds.interaction.controller.MotionComplianceController`.
    mass, damping : float or array-like, shape (d,)
        ``M_a`` (kg), ``D_a`` (N s/m).
    dt : float
        Control period (s).
    dim : int, optional
        Dimension when mass and damping are scalars (default: the task's ``dim``, else 1).
    max_speed : float, optional
        Norm limit of the desired velocity (m/s).
    max_force : float, optional
        Sensor range (N): larger samples are faults.
    **admittance_options
        Passed to :class:`~lfd_ds.interaction.admittance.Admittance` (limits, gains, ...).

    Notes
    -----
    Same interface as the proposed controller (``step(x, force, x_dot_real)``, ``h`` is
    always 1, ``energy`` is NaN), so simulations can swap one for the other.
    """

    def __init__(self, task, mass, damping, dt: float, *, dim: int | None = None,
                 max_speed: float | None = None, max_force: float | None = None, **admittance_options):
        if dim is None and np.ndim(mass) == 0 and np.ndim(damping) == 0:
            dim = int(getattr(task, "dim", None) or 1)
        adm = Admittance(mass, damping, dt, dim=dim, **admittance_options)
        det = _PassThrough(adm.dim, adm.dt, _positive("max_force", max_force, allow_none=True))
        super().__init__(task, det, adm, composition="additive", max_speed=max_speed)

    @property
    def damping(self) -> np.ndarray:
        """Diagonal of ``D_a`` (N s/m), shape (d,)."""
        return self.admittance.damping

    def __repr__(self) -> str:
        return (f"FixedAdmittance(task={self.task!r}, mass={self.admittance.mass.tolist()}, "
                f"damping={self.damping.tolist()}, dt={self.dt})")
