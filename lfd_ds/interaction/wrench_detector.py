"""Human-guidance detection on the full wrench: force and torque fill one energy tank.

The detector of :mod:`lfd_ds.interaction.detector` (eqs. 4-8 of Khoramshahi & Billard 2020) on
the 6-D wrench ``F_e = [f; tau]``, as the authors' robot code runs it (``lasa-code-notes`` Sec.
1.2): a virtual admittance of mass ``diag(2, 2, 2, 1, 1, 1)`` and damping ``diag(2, ..., 2)``
(App. A.6, eq. 48), whose linear and angular parts are limited separately (norm of the
acceleration, then of the velocity), and whose input power is the full 6-D product

.. math:: \\tilde P_i = \\dot{\\tilde x}^T f + \\tilde\\omega^T \\tau .

The tank, its trigger and h are those of the force detector: a persistent, direction-consistent
twist fills the tank like a persistent push, while torque impacts, vibration and noise leave
h = 0. A persistent torque below ``sqrt(P_d D_rot)`` (2.2 N m for A.6's values) can never be
detected, exactly as a force below ``sqrt(P_d D)``.

The update laws are the pure functions of :mod:`lfd_ds.interaction._tank`, in the order of
:class:`~lfd_ds.interaction.detector.GuidanceDetector`; with zero torque, h and E are the force
detector's bit for bit (``P_i + 0.0``).

:class:`WrenchDetector` is written to sit inside
:class:`~lfd_ds.interaction.controller.MotionComplianceController` as its detector: the
controller passes the (guarded) force to :meth:`WrenchDetector.step` as usual, and the torque of
the same sample arrives just before through :meth:`WrenchDetector.set_torque`
(:class:`~lfd_ds.interaction.wrench_controller.WrenchComplianceController` does both), so one h
gates both the translational and the rotational admittance.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from lfd_ds._checks import positive as _positive
from lfd_ds.errors import ConfigError, DataError
from lfd_ds.interaction import _tank
from lfd_ds.interaction.detector import _diagonal, check_euler_stable

__all__ = ["WrenchDetector"]


class WrenchDetector:
    """Eqs. 4-8 on the 6-D wrench (see the module docstring).

    Parameters
    ----------
    mass, damping : float or array-like, shape (3,)
        Linear virtual mass (kg) and damping (N s/m): A.6's 2 and 2.
    angular_mass, angular_damping : float or array-like, shape (3,)
        Rotational virtual inertia (kg m^2) and damping (N m s/rad): A.6's 1 and 2.
    tank_size, trigger, dissipation : float
        ``E_m``, ``E_t`` (J) and ``P_d`` (W), ``0 <= E_t < E_m``.
    dt : float
        Sample period (s).
    max_fill : float, default 0.99
        The tank cap (see :class:`~lfd_ds.interaction.detector.GuidanceDetector`).
    max_force, max_torque : float, optional
        Sensor ranges (N, N m): a sample whose force (torque) norm exceeds it, or that is not
        finite, is a fault and becomes zero force (zero torque) for that step.
    max_acceleration, max_velocity : float, optional
        Norm limits of the linear virtual admittance (m/s^2, m/s).
    max_angular_acceleration, max_angular_velocity : float, optional
        Norm limits of the rotational one (rad/s^2, rad/s); the authors' code has 0.2 and 0.2.

    Notes
    -----
    ``dim`` is 3: :meth:`step` takes the force (what a translational controller hands its
    detector); the torque of the sample is given first with :meth:`set_torque` and is zero until
    then. :meth:`step_wrench` does both.

    Examples
    --------
    >>> det = WrenchDetector(2.0, 2.0, 1.0, 2.0, tank_size=4.0, trigger=2.0, dissipation=2.5,
    ...                      dt=0.008, max_angular_acceleration=10.0, max_angular_velocity=2.0)
    >>> h = [det.step_wrench([0.0, 0.0, 0.0, 0.0, 0.0, 6.0]) for _ in range(250)]  # 6 N m, 2 s
    >>> round(0.008 * (1 + next(k for k, a in enumerate(h) if a >= 0.5)), 3)      # detected after (s)
    0.624
    >>> round(h[-1], 2)
    0.98

    The time to detect a twist step falls steeply with its size: 2.58 s for 3 N m, 1.23 s for 4,
    0.82 s for 5, 0.62 s for 6 and 0.42 s for 8 N m (the steady input power is ``tau^2 / D_rot``,
    4.5 W for 3 N m against ``P_d`` = 2.5 W).
    """

    #: The controller does not need to pass the robot's motion.
    uses_motion = False

    def __init__(self, mass, damping, angular_mass, angular_damping, *, tank_size: float, trigger: float,
                 dissipation: float, dt: float, max_fill: float = 0.99, max_force: float | None = None,
                 max_torque: float | None = None, max_acceleration: float | None = None,
                 max_velocity: float | None = None, max_angular_acceleration: float | None = None,
                 max_angular_velocity: float | None = None):
        self._mass = _diagonal("mass", mass, 3, positive=True)
        self._damping = _diagonal("damping", damping, 3, positive=False)
        self._angular_mass = _diagonal("angular_mass", angular_mass, 3, positive=True)
        self._angular_damping = _diagonal("angular_damping", angular_damping, 3, positive=False)
        self._inv_mass = [1.0 / a for a in self._mass]
        self._inv_angular_mass = [1.0 / a for a in self._angular_mass]
        self._dt = _positive("dt", dt)
        self._tank_size = _positive("tank_size", tank_size)
        trigger = float(trigger)
        if not 0.0 <= trigger < self._tank_size:
            raise ConfigError(f"trigger: expected 0 <= trigger < tank_size = {self._tank_size}, "
                              f"found {trigger!r}")
        self._trigger = trigger
        self._dissipation = _positive("dissipation", dissipation)
        max_fill = float(max_fill)
        if not self._trigger / self._tank_size < max_fill <= 1.0:
            ratio = self._trigger / self._tank_size
            raise ConfigError(f"max_fill: expected trigger / tank_size = {ratio:.3g} < max_fill <= 1, "
                              f"found {max_fill!r}")
        self._max_fill = max_fill
        self._cap = max_fill * self._tank_size
        self._max_force = _positive("max_force", max_force, allow_none=True)
        self._max_torque = _positive("max_torque", max_torque, allow_none=True)
        self._max_acc = _positive("max_acceleration", max_acceleration, allow_none=True)
        self._max_vel = _positive("max_velocity", max_velocity, allow_none=True)
        self._max_ang_acc = _positive("max_angular_acceleration", max_angular_acceleration, allow_none=True)
        self._max_ang_vel = _positive("max_angular_velocity", max_angular_velocity, allow_none=True)
        check_euler_stable("WrenchDetector (linear)", self._inv_mass, self._damping, self._dt)
        check_euler_stable("WrenchDetector (angular)", self._inv_angular_mass, self._angular_damping,
                           self._dt)
        for part, d, vmax in (("linear", self._damping, self._max_vel),
                              ("angular", self._angular_damping, self._max_ang_vel)):
            if vmax is None and min(d) == 0.0:
                raise ConfigError(f"WrenchDetector ({part}): expected a damping > 0 or a velocity limit, "
                                  f"found neither (the virtual velocity would integrate any offset)")
        self.reset()

    def reset(self) -> None:
        """Empty the tank and stop the virtual admittance."""
        self._v = [0.0, 0.0, 0.0]
        self._w = [0.0, 0.0, 0.0]
        self._f = [0.0, 0.0, 0.0]          # the sanitised force (read by the controller's fast path)
        self._tau = [0.0, 0.0, 0.0]        # the sanitised torque
        self._tau_in = [0.0, 0.0, 0.0]     # the torque of the next sample (set_torque)
        self._energy = 0.0
        self._h = 0.0
        self._p_in = 0.0
        self._faults = 0
        self._fault = False

    def set_torque(self, torque: npt.ArrayLike) -> None:
        """The moment (N m, base frame) of the sample :meth:`step` processes next."""
        try:
            t = [float(a) for a in (torque.tolist() if isinstance(torque, np.ndarray) else torque)]
        except (TypeError, ValueError):
            raise DataError(f"torque: expected 3 numbers, found {torque!r}") from None
        if len(t) != 3:
            raise DataError(f"torque: expected shape (3,), found {len(t)} values")
        self._tau_in = t

    def step(self, force) -> float:
        """Process one sample: ``force`` (N, 3 values) with the torque of :meth:`set_torque`; return h."""
        try:
            f = [float(a) for a in (force.tolist() if isinstance(force, np.ndarray) else force)]
        except (TypeError, ValueError):
            raise DataError(f"force: expected 3 numbers, found {force!r}") from None
        if len(f) != 3:
            raise DataError(f"force: expected shape (3,), found {len(f)} values")
        return self._step_list(f)

    def step_wrench(self, wrench: npt.ArrayLike) -> float:
        """Process one 6-D sample ``[f; tau]`` (N, N m); return h."""
        w = np.asarray(wrench, dtype=float).reshape(-1)
        if w.shape != (6,):
            raise DataError(f"wrench: expected shape (6,), found {np.shape(wrench)}")
        self.set_torque(w[3:])
        return self._step_list(w[:3].tolist())

    def _step_list(self, force: list[float]) -> float:
        """:meth:`step` on a list of 3 floats (the controller's fast path)."""
        f, f_fault = _tank.sanitize_force(force, self._max_force)
        tau, t_fault = _tank.sanitize_force(self._tau_in, self._max_torque)
        v_prev, w_prev = self._v, self._w
        v = _tank.mass_damper_step(v_prev, f, self._inv_mass, self._damping, self._dt, self._max_acc,
                                   self._max_vel)
        w = _tank.mass_damper_step(w_prev, tau, self._inv_angular_mass, self._angular_damping, self._dt,
                                   self._max_ang_acc, self._max_ang_vel)
        p_in = _tank.dot(v, f) + _tank.dot(w, tau)
        if not math.isfinite(p_in):            # overflow of huge finite samples: a fault
            f_fault = t_fault = True
            f = [0.0, 0.0, 0.0]
            tau = [0.0, 0.0, 0.0]
            v = _tank.mass_damper_step(v_prev, f, self._inv_mass, self._damping, self._dt, self._max_acc,
                                       self._max_vel)
            w = _tank.mass_damper_step(w_prev, tau, self._inv_angular_mass, self._angular_damping, self._dt,
                                       self._max_ang_acc, self._max_ang_vel)
            p_in = 0.0
        h_prev = self._h
        self._energy = _tank.tank_update(self._energy, h_prev, p_in, self._p_in, self._dissipation, self._dt,
                                         self._cap, False)
        self._h = _tank.interaction_ratio(self._energy, self._trigger, self._tank_size)
        self._p_in = p_in
        self._v, self._w, self._f, self._tau = v, w, f, tau
        self._fault = f_fault or t_fault
        if self._fault:
            self._faults += 1
        return self._h

    def run(self, wrenches: npt.ArrayLike) -> dict[str, np.ndarray]:
        """Process samples (T, 6) with :meth:`step_wrench`; return ``{"h", "energy"}`` arrays (T,)."""
        W = np.asarray(wrenches, dtype=float)
        if W.ndim != 2 or W.shape[1] != 6:
            raise DataError(f"wrenches: expected shape (T, 6), found {W.shape}")
        h, e = np.empty(len(W)), np.empty(len(W))
        for k, row in enumerate(W):
            h[k] = self.step_wrench(row)
            e[k] = self._energy
        return {"h": h, "energy": e}

    # -- read-only state -----------------------------------------------------------------
    @property
    def h(self) -> float:
        """Human-interaction ratio in [0, 1] (eq. 8)."""
        return self._h

    @property
    def energy(self) -> float:
        """Tank energy E (J)."""
        return self._energy

    @property
    def force(self) -> np.ndarray:
        """The last sanitised force (N), shape (3,)."""
        return np.array(self._f)

    @property
    def torque(self) -> np.ndarray:
        """The last sanitised torque (N m), shape (3,)."""
        return np.array(self._tau)

    @property
    def torque_list(self) -> list[float]:
        """:attr:`torque` as a list (the controller's fast path)."""
        return list(self._tau)

    @property
    def virtual_velocity(self) -> np.ndarray:
        """Linear virtual velocity (m/s), shape (3,)."""
        return np.array(self._v)

    @property
    def virtual_angular_velocity(self) -> np.ndarray:
        """Angular virtual velocity (rad/s), shape (3,)."""
        return np.array(self._w)

    @property
    def input_power(self) -> float:
        """Last ``P_i = v^T f + w^T tau`` (W)."""
        return self._p_in

    @property
    def faults(self) -> int:
        """Samples with a force or torque fault since the last reset."""
        return self._faults

    @property
    def dim(self) -> int:
        """3: the force part that :meth:`step` takes."""
        return 3

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def h_max(self) -> float:
        """Largest reachable h."""
        return _tank.max_interaction_ratio(self._tank_size, self._trigger, self._max_fill)

    def params(self) -> dict:
        """The constructor arguments as a JSON-able dict."""
        return {"mass": list(self._mass), "damping": list(self._damping),
                "angular_mass": list(self._angular_mass), "angular_damping": list(self._angular_damping),
                "tank_size": self._tank_size, "trigger": self._trigger, "dissipation": self._dissipation,
                "dt": self._dt, "max_fill": self._max_fill, "max_force": self._max_force,
                "max_torque": self._max_torque, "max_acceleration": self._max_acc,
                "max_velocity": self._max_vel,
                "max_angular_acceleration": self._max_ang_acc, "max_angular_velocity": self._max_ang_vel}

    def __repr__(self) -> str:
        return (f"WrenchDetector(mass={self._mass}, angular_mass={self._angular_mass}, "
                f"tank_size={self._tank_size}, trigger={self._trigger}, dissipation={self._dissipation}, "
                f"dt={self._dt})")
