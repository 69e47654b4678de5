"""Human-guidance detection: a virtual admittance feeding an energy tank (Khoramshahi & Billard 2020).

The external force drives a virtual mass-damper (eq. 5). Its input power (eq. 6) fills a tank
that leaks at ``(1 - h) P_d`` (eq. 7); the fill level above a trigger maps to the
human-interaction ratio ``h`` (eq. 8), and the estimated human force is ``h F_e`` (eq. 4).
Only persistent, direction-consistent forces fill the tank: noise, impulses and shocks
leave ``h = 0``.

The update laws are the pure functions of :mod:`lfd_ds.interaction._tank`;
:class:`GuidanceDetector` holds the state and calls them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd_ds._checks import positive as _positive
from lfd_ds.errors import ConfigError, DataError
from lfd_ds.interaction import _tank

__all__ = ["GuidanceDetector", "DetectorTrace"]


def _diagonal(name: str, value, dim: int | None, positive: bool) -> list[float]:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 2:
        if arr.shape[0] != arr.shape[1] or np.any(arr != np.diag(np.diag(arr))):
            raise ConfigError(f"{name}: expected a scalar, an (n,) diagonal or a diagonal (n, n) "
                              f"matrix, found a non-diagonal array of shape {arr.shape}")
        arr = np.diag(arr)
    if arr.ndim > 1:
        raise ConfigError(f"{name}: expected a scalar or an (n,) diagonal, found shape {arr.shape}")
    if arr.ndim == 0:
        arr = np.full(dim or 1, float(arr))
    elif dim is not None and arr.shape[0] != dim:
        raise ConfigError(f"{name}: expected {dim} diagonal entries, found {arr.shape[0]}")
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name}: expected finite values, found {arr.tolist()}")
    if positive and np.any(arr <= 0):
        raise ConfigError(f"{name}: expected positive values, found {arr.tolist()}")
    if not positive and np.any(arr < 0):
        raise ConfigError(f"{name}: expected non-negative values, found {arr.tolist()}")
    return [float(a) for a in arr]


def _dims_of(mass, damping) -> int | None:
    dims = {np.asarray(m).shape[0] for m in (mass, damping) if np.ndim(m) >= 1}
    if len(dims) > 1:
        raise ConfigError(f"mass and damping: expected the same dimension, found {sorted(dims)}")
    return dims.pop() if dims else None


def check_euler_stable(name: str, inv_mass: list[float], damping: list[float], dt: float) -> None:
    """Refuse ``dt D / M >= 1``.

    The explicit Euler step of a mass-damper, ``v <- (1 - dt D / M) v + dt F / M``, diverges for
    ``dt D / M >= 2``; between 1 and 2 it converges but the factor is negative, so the velocity flips
    sign every step: a virtual admittance that oscillates at the sample rate no longer integrates
    the force, and its input power ``v . F`` stops measuring persistence.
    """
    worst = max(d * im for d, im in zip(damping, inv_mass, strict=True)) * dt
    if worst >= 1.0:
        raise ConfigError(f"{name}: the explicit Euler step of the mass-damper flips sign every step for "
                          f"dt * D / M = {worst:.3g}; expected < 1 (use a smaller dt, a larger mass or a "
                          f"smaller damping)")


@dataclass(frozen=True)
class DetectorTrace:
    """What :meth:`GuidanceDetector.run` recorded, one row per sample.

    Attributes
    ----------
    h : ndarray, shape (T,)
        Human-interaction ratio after each sample.
    energy : ndarray, shape (T,)
        Tank energy E (J).
    human_force : ndarray, shape (T, n)
        Estimated human force ``h F_e`` (N), eq. 4.
    force : ndarray, shape (T, n)
        The sanitised external force the detector used (faults replaced by zero), N.
    virtual_velocity : ndarray, shape (T, n)
        Velocity of the virtual admittance (m/s), eq. 5.
    input_power, output_power : ndarray, shape (T,)
        ``P_i`` and ``P_o`` as used in the tank update (W), eq. 6.
    fault : ndarray of bool, shape (T,)
        True where the sample was a sensor fault.
    dt : float
        Sample period (s).
    """

    h: np.ndarray
    energy: np.ndarray
    human_force: np.ndarray
    force: np.ndarray
    virtual_velocity: np.ndarray
    input_power: np.ndarray
    output_power: np.ndarray
    fault: np.ndarray
    dt: float

    @property
    def t(self) -> np.ndarray:
        """Sample times ``k dt`` (s), shape (T,), starting at 0 for the first row."""
        return np.arange(self.h.shape[0]) * self.dt

    def first_time(self, level: float) -> float:
        """Time (s) of the first sample with ``h >= level``; ``inf`` if never reached."""
        idx = np.flatnonzero(self.h >= level)
        return float(idx[0] * self.dt) if idx.size else math.inf


class GuidanceDetector:
    """Human-guidance detector of Khoramshahi & Billard (2020), eqs. 4-8, for n-D forces.

    .. math::

        M \\ddot{\\tilde x} = -D \\dot{\\tilde x} + F_e, \\qquad
        \\tilde P_i = \\dot{\\tilde x}^T F_e, \\qquad \\tilde P_o = h \\tilde P_i, \\\\
        \\dot E = \\tilde P_i - \\tilde P_o - (1 - h) \\tilde P_d, \\qquad
        h = \\max(0, \\min(1, (E - E_t) / (E_m - E_t))), \\qquad \\tilde F_h = h F_e.

    Parameters
    ----------
    mass : float or array-like, shape (n,)
        Virtual admittance mass ``M`` (kg), scalar or diagonal.
    damping : float or array-like, shape (n,)
        Virtual admittance damping ``D`` (N s/m), scalar or diagonal, non-negative.
    tank_size : float
        ``E_m`` (J).
    trigger : float
        ``E_t`` (J), ``0 <= E_t < E_m``.
    dissipation : float
        ``P_d`` (W), positive.
    dt : float
        Sample period (s). ``dt D / M < 2`` is required (explicit Euler).
    dim : int, optional
        Force dimension n when mass and damping are both scalars (default 1).
    max_fill : float, default 0.99
        The tank is capped at ``max_fill * E_m`` (the authors' code). With the exact equations
        a full tank (h = 1) never drains, because the dissipation ``(1 - h) P_d`` vanishes;
        the cap keeps ``h <= h_max = (max_fill E_m - E_t) / (E_m - E_t)`` (0.98 for the paper's
        parameters), so after the force stops h returns to 0 in
        :func:`~lfd_ds.interaction.tuning.predicted_release_time` ``(E_m, E_t, P_d, h_max)``
        seconds. ``max_fill = 1`` is the paper's equations, with h = 1 absorbing.
    lag_output_power : bool, default False
        Discrete-time order. False (default): the faithful Euler step of eq. 7 with h held
        over the step, ``E_k = E_{k-1} + (P_i,k - h_{k-1} P_i,k - (1 - h_{k-1}) P_d) dt``, with
        ``P_i,k`` from the freshly integrated virtual velocity. True: the authors' code, where
        the output power is that of the previous sample,
        ``E_k = E_{k-1} + (P_i,k - h_{k-1} P_i,k-1 - (1 - h_{k-1}) P_d) dt``.
    max_force : float, optional
        Sensor range (N): samples with a larger norm are faults. Default: no range check.
    max_acceleration, max_velocity : float, optional
        Norm limits of the virtual admittance (m/s^2, m/s), as in the authors' code
        (2 m/s^2 and 0.3 m/s on the robot). Default: none (the paper). A velocity limit
        bounds the input power by ``max_velocity * |F|``, so forces below
        ``P_d / max_velocity`` can never be detected.

    Notes
    -----
    *Order of one step* (:meth:`step`): sanitise ``F_k``; ``x~'_k = x~'_{k-1} + dt M^-1
    (-D x~'_{k-1} + F_k)``; ``P_i,k = x~'_k^T F_k``; tank update (above) clamped to
    ``[0, max_fill E_m]``; ``h_k`` from eq. 8; ``F~_h,k = h_k F_k``.

    *Sensor faults.* A sample with a NaN or infinite component, with a norm above
    ``max_force``, or so large that the virtual velocity or the input power would overflow,
    is counted in :attr:`faults` and replaced by zero force for that step (no trustworthy
    measurement means no guidance). ``h``, ``energy`` and ``human_force`` stay finite, with
    ``0 <= E <= E_m`` and ``0 <= h <= 1`` under any input.

    Examples
    --------
    >>> det = GuidanceDetector(mass=1.0, damping=8.0, tank_size=2.0, trigger=1.0,
    ...                        dissipation=2.0, dt=1e-3)
    >>> trace = det.run(np.full((2000, 1), 10.0))   # a 10 N push for 2 s
    >>> round(trace.first_time(0.9), 3)              # detection delay (s)
    0.455
    >>> round(float(trace.h[-1]), 3)                 # h_max with the 0.99 cap
    0.98
    """

    def __init__(self, mass, damping, tank_size: float, trigger: float, dissipation: float,
                 dt: float, *, dim: int | None = None, max_fill: float = 0.99,
                 lag_output_power: bool = False, max_force: float | None = None,
                 max_acceleration: float | None = None, max_velocity: float | None = None):
        n = _dims_of(mass, damping)
        if dim is not None:
            if n is not None and n != dim:
                raise ConfigError(f"dim: mass and damping have {n} entries, found dim={dim}")
            if int(dim) < 1:
                raise ConfigError(f"dim: expected a positive integer, found {dim!r}")
            n = int(dim)
        m = _diagonal("mass", mass, n, positive=True)
        self._dim = len(m)
        self._mass = m
        self._inv_mass = [1.0 / a for a in m]
        self._damping = _diagonal("damping", damping, self._dim, positive=False)
        self._dt = _positive("dt", dt)
        self._tank_size = _positive("tank_size", tank_size)
        try:
            self._trigger = float(trigger)
        except (TypeError, ValueError):
            raise ConfigError(f"trigger: expected a number, found {trigger!r}") from None
        if not (0.0 <= self._trigger < self._tank_size):
            raise ConfigError(f"trigger: expected 0 <= trigger < tank_size = {self._tank_size}, "
                              f"found {trigger!r}")
        self._dissipation = _positive("dissipation", dissipation)
        max_fill = float(max_fill)
        if not (self._trigger / self._tank_size < max_fill <= 1.0):
            raise ConfigError(f"max_fill: expected trigger / tank_size = "
                              f"{self._trigger / self._tank_size:.3g} < max_fill <= 1, found {max_fill!r}")
        self._max_fill = max_fill
        self._cap = max_fill * self._tank_size
        self._lag = bool(lag_output_power)
        self._max_force = _positive("max_force", max_force, allow_none=True)
        self._max_acc = _positive("max_acceleration", max_acceleration, allow_none=True)
        self._max_vel = _positive("max_velocity", max_velocity, allow_none=True)
        check_euler_stable("GuidanceDetector", self._inv_mass, self._damping, self._dt)
        if self._max_vel is None and min(self._damping) == 0.0:
            raise ConfigError("GuidanceDetector: with a zero damping and no max_velocity the virtual "
                              "velocity integrates any constant force without bound, so any small bias "
                              "fills the tank; "
                              "expected damping > 0 or a max_velocity")
        self.reset()

    # -- state ---------------------------------------------------------------------------
    def reset(self) -> None:
        """Empty the tank and stop the virtual admittance (E = 0, h = 0, x~' = 0)."""
        n = self._dim
        self._v = [0.0] * n
        self._f = [0.0] * n
        self._energy = 0.0
        self._h = 0.0
        self._p_in = 0.0
        self._p_out = 0.0
        self._faults = 0
        self._fault = False

    def step(self, force) -> float:
        """Process one force sample and return the new human-interaction ratio h.

        Parameters
        ----------
        force : float or array-like, shape (n,)
            External force ``F_e`` (N); a float is accepted when n = 1.

        Returns
        -------
        h : float
            In [0, 1].
        """
        return self._step_list(self._as_list(force))

    def _step_list(self, force: list[float]) -> float:
        """:meth:`step` on a list of n floats (the controller's fast path)."""
        f, fault = _tank.sanitize_force(force, self._max_force)
        v_prev = self._v
        v = _tank.mass_damper_step(v_prev, f, self._inv_mass, self._damping, self._dt,
                                   self._max_acc, self._max_vel)
        p_in = _tank.dot(v, f)
        if not math.isfinite(p_in):  # overflow (huge finite force): treat as a fault
            fault = True
            f = [0.0] * self._dim
            v = _tank.mass_damper_step(v_prev, f, self._inv_mass, self._damping, self._dt,
                                       self._max_acc, self._max_vel)
            p_in = 0.0
        h_prev = self._h
        self._p_out = h_prev * (self._p_in if self._lag else p_in)
        self._energy = _tank.tank_update(self._energy, h_prev, p_in, self._p_in, self._dissipation,
                                         self._dt, self._cap, self._lag)
        self._h = _tank.interaction_ratio(self._energy, self._trigger, self._tank_size)
        self._p_in = p_in
        self._v = v
        self._f = f
        self._fault = fault
        if fault:
            self._faults += 1
        return self._h

    def run(self, forces: npt.ArrayLike) -> DetectorTrace:
        """Process a sequence of samples with :meth:`step`, continuing from the current state.

        Parameters
        ----------
        forces : array-like, shape (T, n) or (T,) when n = 1
            External force samples (N), one per period ``dt``. Non-finite entries are faults.

        Returns
        -------
        DetectorTrace
            The state after each sample. Call :meth:`reset` first for a fresh run.
        """
        try:
            F = np.asarray(forces, dtype=float)
        except (TypeError, ValueError):
            raise DataError(f"forces: expected a numeric array of shape (T, {self._dim}), found "
                            f"{type(forces).__name__}") from None
        if F.ndim == 1 and self._dim == 1:
            F = F[:, None]
        if F.ndim != 2 or F.shape[1] != self._dim:
            raise DataError(f"forces: expected shape (T, {self._dim}), found {F.shape}")
        T = F.shape[0]
        h = np.empty(T)
        energy = np.empty(T)
        force = np.empty((T, self._dim))
        vel = np.empty((T, self._dim))
        p_in = np.empty(T)
        p_out = np.empty(T)
        fault = np.empty(T, dtype=bool)
        step = self._step_list
        for k, row in enumerate(F.tolist()):
            h[k] = step(row)
            energy[k] = self._energy
            force[k] = self._f
            vel[k] = self._v
            p_in[k] = self._p_in
            p_out[k] = self._p_out
            fault[k] = self._fault
        return DetectorTrace(h=h, energy=energy, human_force=h[:, None] * force, force=force,
                             virtual_velocity=vel, input_power=p_in, output_power=p_out,
                             fault=fault, dt=self._dt)

    def _as_list(self, force) -> list[float]:
        if isinstance(force, np.ndarray):
            if force.shape == (self._dim,):
                return force.tolist()
            if force.ndim == 0 and self._dim == 1:
                return [float(force)]
        elif isinstance(force, (float, int)) and not isinstance(force, bool) and self._dim == 1:
            return [float(force)]
        else:
            try:
                out = [float(f) for f in force]
            except (TypeError, ValueError):
                raise DataError(f"force: expected {self._dim} numbers, found {force!r}") from None
            if len(out) == self._dim:
                return out
        shape = getattr(force, "shape", None) or (len(force) if hasattr(force, "__len__") else "a scalar")
        raise DataError(f"force: expected shape ({self._dim},), found {shape}")

    # -- read-only state -----------------------------------------------------------------
    @property
    def h(self) -> float:
        """Human-interaction ratio h in [0, 1] (eq. 8)."""
        return self._h

    @property
    def energy(self) -> float:
        """Tank energy E (J), in ``[0, max_fill * tank_size]``."""
        return self._energy

    @property
    def human_force(self) -> np.ndarray:
        """Estimated human force ``h F_e`` (N), shape (n,), eq. 4 (from the sanitised force)."""
        h = self._h
        return np.array([h * f for f in self._f])

    @property
    def force(self) -> np.ndarray:
        """The last sanitised external force (N), shape (n,): zeros after a fault."""
        return np.array(self._f)

    @property
    def virtual_velocity(self) -> np.ndarray:
        """Virtual admittance velocity ``x~'`` (m/s), shape (n,), eq. 5."""
        return np.array(self._v)

    @property
    def input_power(self) -> float:
        """Last input power ``P~_i = x~'^T F_e`` (W), eq. 6."""
        return self._p_in

    @property
    def output_power(self) -> float:
        """Output power ``P~_o`` used by the last tank update (W): ``h_{k-1} P_i,k`` (or
        ``h_{k-1} P_i,k-1`` with ``lag_output_power``)."""
        return self._p_out

    @property
    def faults(self) -> int:
        """Number of sensor-fault samples since construction or :meth:`reset`."""
        return self._faults

    @property
    def fault(self) -> bool:
        """Whether the last sample was a fault."""
        return self._fault

    @property
    def h_max(self) -> float:
        """Largest reachable h, ``(max_fill E_m - E_t) / (E_m - E_t)``."""
        return _tank.max_interaction_ratio(self._tank_size, self._trigger, self._max_fill)

    @property
    def dim(self) -> int:
        """Force dimension n."""
        return self._dim

    @property
    def dt(self) -> float:
        """Sample period (s)."""
        return self._dt

    @property
    def mass(self) -> np.ndarray:
        """Diagonal of the virtual mass M (kg), shape (n,)."""
        return np.array(self._mass)

    @property
    def damping(self) -> np.ndarray:
        """Diagonal of the virtual damping D (N s/m), shape (n,)."""
        return np.array(self._damping)

    @property
    def tank_size(self) -> float:
        """``E_m`` (J)."""
        return self._tank_size

    @property
    def trigger(self) -> float:
        """``E_t`` (J)."""
        return self._trigger

    @property
    def dissipation(self) -> float:
        """``P_d`` (W)."""
        return self._dissipation

    @property
    def max_fill(self) -> float:
        """Tank cap as a fraction of ``E_m``."""
        return self._max_fill

    @property
    def lag_output_power(self) -> bool:
        """True for the authors' order (output power lagged by one sample)."""
        return self._lag

    @property
    def max_force(self) -> float | None:
        """Sensor range (N), or None."""
        return self._max_force

    def params(self) -> dict:
        """The constructor arguments as a JSON-able dict (``GuidanceDetector(**d.params())``)."""
        return {
            "mass": list(self._mass), "damping": list(self._damping), "tank_size": self._tank_size,
            "trigger": self._trigger, "dissipation": self._dissipation, "dt": self._dt,
            "max_fill": self._max_fill, "lag_output_power": self._lag, "max_force": self._max_force,
            "max_acceleration": self._max_acc, "max_velocity": self._max_vel,
        }

    def __repr__(self) -> str:
        m = self._mass[0] if len(set(self._mass)) == 1 else self._mass
        d = self._damping[0] if len(set(self._damping)) == 1 else self._damping
        return (f"GuidanceDetector(mass={m}, damping={d}, tank_size={self._tank_size}, "
                f"trigger={self._trigger}, dissipation={self._dissipation}, dt={self._dt}, "
                f"dim={self._dim})")
