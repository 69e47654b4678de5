"""The DS-based admittance with h-gated input (Khoramshahi & Billard 2020, eqs. 3, 13-17, 41-42).

One explicit Euler step per control tick of

.. math:: M_a \\ddot x_a = -D_a(\\dot x_t)\\, \\dot x_a + \\tilde h\\, G\\, H(x)\\, F_e,
    \\qquad \\tilde h = \\max(\\underline h(\\lVert \\dot x \\rVert), h)

* eq. 3 with ``F~_h = h F_e`` (eq. 4) when nothing else is configured;
* eqs. 13-15: a minimum compliance ``h_(v)`` from the robot speed (piecewise linear between
  ``v_low`` and ``v_high``);
* eq. 16: constant diagonal direction gains ``G``;
* eq. 17: state-dependent gains ``H(x)`` (a callable);
* eqs. 41-42: damping ``d_par`` along the task velocity ``x_t'`` and ``d_perp`` across it,
  ``D_a = Q diag(d_par, d_perp, ...) Q^T``;
* velocity and acceleration norm limits (the authors' robot code: 1.5 m/s, 1 m/s^2).

The pure law is :func:`admittance_step`; :class:`Admittance` holds the velocity.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from lfd_ds._checks import positive as _positive
from lfd_ds.errors import ConfigError, DataError
from lfd_ds.interaction._tank import clamp_norm, mass_damper_step
from lfd_ds.interaction.detector import _diagonal, _dims_of, check_euler_stable

__all__ = ["Admittance", "admittance_step", "min_compliance"]

DIRECTION_EPS = 1e-9
"""Task speeds (m/s) below this have no direction: the damping is ``d_perp`` in every direction."""


def min_compliance(speed: float, low: float, high: float) -> float:
    """Minimum compliance ``h_(v)`` of eq. 15: 0 below ``low``, 1 above ``high``, linear between.

    Parameters
    ----------
    speed : float
        Robot speed ``||x'||`` (m/s).
    low, high : float
        ``v_`` and ``v^-`` (m/s), ``0 <= low < high``.
    """
    if speed <= low:
        return 0.0
    if speed >= high:
        return 1.0
    return (speed - low) / (high - low)


def admittance_step(
    velocity: Sequence[float],
    force: Sequence[float],
    ratio: float,
    inv_mass: Sequence[float],
    damping: Sequence[float],
    dt: float,
    gains: Sequence[float] | None = None,
    damping_parallel: float | None = None,
    damping_orthogonal: float | None = None,
    task_velocity: Sequence[float] | None = None,
    max_acceleration: float | None = None,
    max_velocity: float | None = None,
) -> list[float]:
    """One explicit Euler step of the admittance (pure; lists of floats).

    Parameters
    ----------
    velocity : sequence of float, length n
        ``x_a'`` at k-1 (m/s).
    force : sequence of float, length n
        External force ``F_e`` (N), already sanitised and multiplied by any ``H(x)``.
    ratio : float
        Input gain ``h~`` in [0, 1].
    inv_mass, damping : sequence of float, length n
        Diagonals of ``M_a^-1`` (1/kg) and ``D_a`` (N s/m) (``damping`` is unused when both
        ``damping_parallel`` and ``damping_orthogonal`` are given).
    dt : float
        Control period (s).
    gains : sequence of float, length n, optional
        Diagonal ``G`` of eq. 16.
    damping_parallel, damping_orthogonal : float, optional
        ``d_par``, ``d_perp`` of eq. 41 (N s/m); both or neither.
    task_velocity : sequence of float, length n, optional
        ``x_t'`` (m/s), defining the parallel direction.
    max_acceleration, max_velocity : float, optional
        Norm limits (m/s^2, m/s).

    Returns
    -------
    list of float, length n
        ``x_a'`` at k. May be non-finite on overflow; the caller checks.
    """
    n = len(velocity)
    if gains is None:
        u = [ratio * force[0], ratio * force[1], ratio * force[2]] if n == 3 else [ratio * f for f in force]
    else:
        u = [ratio * gains[i] * force[i] for i in range(n)]
    if damping_parallel is None:
        return mass_damper_step(velocity, u, inv_mass, damping, dt, max_acceleration, max_velocity)
    # D v = d_perp v + (d_par - d_perp) (e^T v) e, with e = x_t' / ||x_t'|| (eq. 42)
    dperp = damping_orthogonal
    e = None
    if task_velocity is not None:
        s = 0.0
        for a in task_velocity:
            s += a * a
        norm = math.sqrt(s)
        if norm > DIRECTION_EPS and math.isfinite(norm):
            e = [a / norm for a in task_velocity]
    if e is None:
        return mass_damper_step(velocity, u, inv_mass, [dperp] * n, dt, max_acceleration, max_velocity)
    proj = 0.0
    for i in range(n):
        proj += e[i] * velocity[i]
    extra = (damping_parallel - dperp) * proj
    acc = [(u[i] - dperp * velocity[i] - extra * e[i]) * inv_mass[i] for i in range(n)]
    if max_acceleration is not None:
        acc = clamp_norm(acc, max_acceleration)
    new = [velocity[i] + acc[i] * dt for i in range(n)]
    if max_velocity is not None:
        new = clamp_norm(new, max_velocity)
    return new


class Admittance:
    """Admittance controller ``M_a x_a'' = -D_a x_a' + h~ G H(x) F_e`` (eqs. 3, 13-17, 41-42).

    Parameters
    ----------
    mass : float or array-like, shape (n,)
        ``M_a`` (kg), scalar or diagonal.
    damping : float or array-like, shape (n,)
        ``D_a`` (N s/m), scalar or diagonal, non-negative. With ``damping_parallel`` /
        ``damping_orthogonal`` it is the default for whichever of the two is not given.
    dt : float
        Control period (s); ``dt D / M < 2`` is required (explicit Euler).
    dim : int, optional
        Dimension n when mass and damping are scalars (default 1).
    gains : float or array-like, shape (n,), optional
        Direction gains ``G`` (eq. 16), diagonal, non-negative.
    state_gain : callable, optional
        ``H(x) -> float or (n,)``: state-dependent diagonal gains (eq. 17), evaluated at the
        robot position each step. Without a position (``x=None``) H is taken as 0 (unknown
        state: no compliance).
    min_compliance : (float, float), optional
        ``(v_low, v_high)`` of eq. 15 (m/s): the input gain is ``max(h_(speed), h)`` (eq. 14).
    damping_parallel, damping_orthogonal : float, optional
        Damping along and across the task velocity (eqs. 41-42), N s/m. Below a task speed of
        ``DIRECTION_EPS`` the direction is undefined and ``damping_orthogonal`` applies in every
        direction.
    max_velocity, max_acceleration : float, optional
        Norm limits of ``x_a'`` (m/s) and ``x_a''`` (m/s^2).

    Notes
    -----
    Eq. 9: with the h-gated input the admittance behaves like ``(M_a / h) x'' = -(D_a / h) x' + F_e``,
    a variable admittance whose mass-to-damping ratio is fixed, so varying h cannot destabilise it.
    A step whose result would overflow (absurd finite forces) is replaced by a step with zero
    input and counted in :attr:`faults`.
    """

    def __init__(self, mass, damping, dt: float, *, dim: int | None = None, gains=None,
                 state_gain: Callable[[np.ndarray], npt.ArrayLike] | None = None,
                 min_compliance: tuple[float, float] | None = None,
                 damping_parallel: float | None = None, damping_orthogonal: float | None = None,
                 max_velocity: float | None = None, max_acceleration: float | None = None):
        n = _dims_of(mass, damping)
        if dim is not None:
            if n is not None and n != dim:
                raise ConfigError(f"dim: mass and damping have {n} entries, found dim={dim}")
            n = int(dim)
        self._mass = _diagonal("mass", mass, n, positive=True)
        self._dim = len(self._mass)
        self._inv_mass = [1.0 / m for m in self._mass]
        self._damping = _diagonal("damping", damping, self._dim, positive=False)
        self._dt = _positive("dt", dt)
        self._gains = None if gains is None else _diagonal("gains", gains, self._dim, positive=False)
        if state_gain is not None and not callable(state_gain):
            raise ConfigError(f"state_gain: expected a callable H(x), found {type(state_gain).__name__}")
        self._state_gain = state_gain
        if min_compliance is not None:
            try:
                low, high = (float(v) for v in min_compliance)
            except (TypeError, ValueError):
                raise ConfigError(f"min_compliance: expected (v_low, v_high) in m/s, found "
                                  f"{min_compliance!r}") from None
            if not (0.0 <= low < high < math.inf):
                raise ConfigError(f"min_compliance: expected 0 <= v_low < v_high, found {min_compliance!r}")
            self._min_comp = (low, high)
        else:
            self._min_comp = None
        if damping_parallel is None and damping_orthogonal is None:
            self._dpar = self._dperp = None
            check_damp = self._damping
        else:
            if len(set(self._damping)) != 1 and (damping_parallel is None or damping_orthogonal is None):
                raise ConfigError("damping_parallel/damping_orthogonal: give both when damping is not "
                                  "isotropic")
            base = self._damping[0]
            self._dpar = base if damping_parallel is None else float(damping_parallel)
            self._dperp = base if damping_orthogonal is None else float(damping_orthogonal)
            for name, v in (("damping_parallel", self._dpar), ("damping_orthogonal", self._dperp)):
                if not (math.isfinite(v) and v >= 0):
                    raise ConfigError(f"{name}: expected a non-negative finite damping, found {v!r}")
            check_damp = [max(self._dpar, self._dperp)] * self._dim
        self._max_vel = _positive("max_velocity", max_velocity, allow_none=True)
        self._max_acc = _positive("max_acceleration", max_acceleration, allow_none=True)
        check_euler_stable("Admittance", self._inv_mass, check_damp, self._dt)
        self.reset()

    def reset(self) -> None:
        """Zero the admittance velocity."""
        self._v = [0.0] * self._dim
        self._ratio = 0.0
        self._faults = 0

    def step(self, force: npt.ArrayLike, h: float = 1.0, *, x: npt.ArrayLike | None = None,
             task_velocity: npt.ArrayLike | None = None, speed: float | None = None) -> np.ndarray:
        """Advance one period and return the admittance velocity ``x_a'`` (m/s), shape (n,).

        Parameters
        ----------
        force : array-like, shape (n,)
            External force ``F_e`` (N). Non-finite samples are treated as zero force (the
            controller sanitises through the detector; this keeps direct use safe too).
        h : float, default 1
            Human-interaction ratio from the detector, clipped to [0, 1].
        x : array-like, shape (n,), optional
            Robot position (m), for ``state_gain``.
        task_velocity : array-like, shape (n,), optional
            ``x_t'`` (m/s), for the parallel/orthogonal damping.
        speed : float, optional
            Robot speed (m/s) for the minimum compliance; required with ``min_compliance`` (the
            admittance's own velocity is zero at rest, so eq. 15's minimum would never act).
        """
        f = _as_list("force", force, self._dim)
        if not all(math.isfinite(a) for a in f):
            f = [0.0] * self._dim
        xl = None if x is None else _as_list("x", x, self._dim)
        xt = None if task_velocity is None else _as_list("task_velocity", task_velocity, self._dim)
        return np.array(self._step_list(f, h, xl, xt, speed))

    def _step_list(self, force: list[float], h: float, x: list[float] | None,
                   task_velocity: list[float] | None, speed: float | None) -> list[float]:
        """:meth:`step` on lists of floats (the controller's fast path); ``force`` is finite."""
        ratio = 0.0 if not h > 0.0 else (1.0 if h > 1.0 else h)  # NaN -> 0
        if self._min_comp is not None:
            if speed is None:
                raise DataError("Admittance with min_compliance: expected the robot speed (speed=...), "
                                "found none; "
                                "the admittance's own velocity is zero at rest, so eq. 15 would never act")
            if not math.isfinite(speed):
                speed = 0.0                                  # a faulty speed: no minimum compliance
            hmin = min_compliance(speed, *self._min_comp)
            if hmin > ratio:
                ratio = hmin
        if self._state_gain is not None:
            force = self._apply_state_gain(force, x)
        v = admittance_step(self._v, force, ratio, self._inv_mass, self._damping, self._dt,
                            self._gains, self._dpar, self._dperp, task_velocity, self._max_acc,
                            self._max_vel)
        for a in v:
            if not math.isfinite(a):
                self._faults += 1
                v = admittance_step(self._v, [0.0] * self._dim, 0.0, self._inv_mass, self._damping,
                                    self._dt, None, self._dpar, self._dperp, task_velocity,
                                    self._max_acc, self._max_vel)
                break
        self._v = v
        self._ratio = ratio
        return v

    def _apply_state_gain(self, force: list[float], x: list[float] | None) -> list[float]:
        if x is None or not all(math.isfinite(a) for a in x):
            return [0.0] * self._dim
        g = np.asarray(self._state_gain(np.array(x)), dtype=float)
        if g.ndim == 0:
            g = np.full(self._dim, float(g))
        if g.shape != (self._dim,):
            raise DataError(f"state_gain: expected a scalar or shape ({self._dim},), found {g.shape}")
        if not np.all(np.isfinite(g)):
            return [0.0] * self._dim
        gl = g.tolist()
        return [gl[i] * force[i] for i in range(self._dim)]

    @property
    def velocity(self) -> np.ndarray:
        """Admittance velocity ``x_a'`` (m/s), shape (n,)."""
        return np.array(self._v)

    @property
    def ratio(self) -> float:
        """The input gain ``h~`` used in the last step (eq. 14)."""
        return self._ratio

    @property
    def faults(self) -> int:
        """Steps whose input was dropped because the result overflowed."""
        return self._faults

    @property
    def dim(self) -> int:
        """Dimension n."""
        return self._dim

    @property
    def dt(self) -> float:
        """Control period (s)."""
        return self._dt

    @property
    def mass(self) -> np.ndarray:
        """Diagonal of ``M_a`` (kg), shape (n,)."""
        return np.array(self._mass)

    @property
    def damping(self) -> np.ndarray:
        """Diagonal of ``D_a`` (N s/m), shape (n,)."""
        return np.array(self._damping)

    @property
    def damping_parallel(self) -> float | None:
        """``d_par`` of eq. 41 (N s/m), or None."""
        return self._dpar

    @property
    def damping_orthogonal(self) -> float | None:
        """``d_perp`` of eq. 41 (N s/m), or None."""
        return self._dperp

    @property
    def gains(self) -> np.ndarray | None:
        """Diagonal of ``G`` (eq. 16), shape (n,), or None."""
        return None if self._gains is None else np.array(self._gains)

    @property
    def state_gain(self):
        """``H(x)`` (eq. 17), or None."""
        return self._state_gain

    @property
    def max_velocity(self) -> float | None:
        """Velocity norm limit (m/s), or None."""
        return self._max_vel

    def __repr__(self) -> str:
        return f"Admittance(mass={self._mass}, damping={self._damping}, dt={self._dt}, dim={self._dim})"


def _as_list(name: str, value, dim: int) -> list[float]:
    if isinstance(value, np.ndarray) and value.shape == (dim,):
        return value.tolist()
    if dim == 1 and isinstance(value, (int, float)) and not isinstance(value, bool):
        return [float(value)]
    try:
        out = [float(a) for a in np.asarray(value, dtype=float).reshape(-1)]
    except (TypeError, ValueError):
        raise DataError(f"{name}: expected {dim} numbers, found {value!r}") from None
    if len(out) != dim or np.ndim(value) > 1:
        raise DataError(f"{name}: expected shape ({dim},), found {np.shape(value)}")
    return out
