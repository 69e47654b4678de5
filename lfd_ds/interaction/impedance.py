"""Fixed-impedance baseline: a body of mass M tied to the DS flow by a fixed damper D.

The model (Fig. 8 of Khoramshahi & Billard 2020 [1]_, Appendix A.5: robot inertia ``M``, no
Coriolis term, ``C = 0``) is

.. math::  M \\ddot x = -D (\\dot x - \\dot x_d) + F_e,

with :math:`\\dot x_d` the task velocity (a DS, or the output of
:class:`~lfd_ds.interaction.adaptation.TaskAdaptation`) and :math:`F_e` the external force. There
is no guidance detection: every force moves the robot, and the only tuning knob is ``D``. A low
``D`` lets a person move the robot easily but tracks the task poorly (the DS velocity reaches the
body through the low-pass ``M / D``); a high ``D`` tracks well but takes large forces to move
(the trade-off of Fig. 8, lower row, and the reason for the paper's detector).

Two ways to use it
------------------
*Torque-controlled robot* (the paper's simulation): :meth:`FixedImpedance.force` is the control
force :math:`u = -D(\\dot x_r - \\dot x_d)` to apply; the robot's own inertia closes the loop.
:meth:`FixedImpedance.step` integrates the same closed loop for a simulated point mass.

*Velocity-controlled arm* (the UR5, through its Jacobian): the arm cannot be given a force, so
"fixed impedance" means the arm renders that closed loop in software. Each control period it reads
the wrist F/T force, integrates the body above with :meth:`FixedImpedance.step`, and commands the
body's velocity :math:`v`. The person then feels a mass ``M`` dragged along the DS flow through a
damper ``D``: the DS velocity reaches the command only through the first-order lag ``M / D``,
which is what distinguishes it from a fixed *admittance* with DS feed-forward
(:math:`v = \\dot x_d + \\dot x_a`, :math:`M \\ddot x_a = -D \\dot x_a + F_e`, eq. 12 with h = 1).
Writing :math:`v = \\dot x_d + e` gives :math:`M \\dot e = -D e + F_e - M \\ddot x_d`: the
impedance is that admittance minus the feed-forward of the DS acceleration.

The step is the exact zero-order-hold solution of the linear ODE (force and desired velocity held
over ``dt``), so it is stable for any ``dt`` and its result does not depend on the control rate
beyond the sampling of its inputs.

A non-finite force sample is replaced by zero force (no trustworthy measurement, no reaction,
as in the guidance detector) and a non-finite desired velocity by the last finite one; both are
counted in :attr:`FixedImpedance.n_faults`. The commanded velocity is always finite.

References
----------
.. [1] M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to
   human guidance in physical human-robot interaction", Autonomous Robots 44, 1411-1429, 2020.
.. [2] N. Hogan, "Impedance control: an approach to manipulation", ASME J. Dyn. Syst. Meas.
   Control 107(1), 1-24, 1985.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError

__all__ = ["FixedImpedance", "FixedImpedanceController", "impedance_step"]


def impedance_step(velocity: np.ndarray, desired_velocity: np.ndarray, force: np.ndarray,
                   mass: np.ndarray, damping: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact step of :math:`M \\dot v = -D (v - \\dot x_d) + F` with inputs held over ``dt``.

    Parameters
    ----------
    velocity : ndarray, shape (d,)
        Velocity :math:`v` at the start of the step, m/s.
    desired_velocity : ndarray, shape (d,)
        :math:`\\dot x_d` in m/s, held over the step.
    force : ndarray, shape (d,)
        External force :math:`F` in N, held over the step.
    mass : ndarray, shape (d,)
        Diagonal of M in kg (> 0).
    damping : ndarray, shape (d,)
        Diagonal of D in N s/m (>= 0; 0 is a free mass on that axis).
    dt : float
        Step in s (> 0).

    Returns
    -------
    velocity : ndarray, shape (d,)
        Velocity at the end of the step, m/s.
    displacement : ndarray, shape (d,)
        :math:`\\int v\\, dt` over the step, m.
    """
    v = np.asarray(velocity, dtype=float)
    xd = np.asarray(desired_velocity, dtype=float)
    F = np.asarray(force, dtype=float)
    M = np.asarray(mass, dtype=float)
    D = np.asarray(damping, dtype=float)
    free = D <= 0.0
    Dsafe = np.where(free, 1.0, D)
    a = Dsafe / M
    decay = np.exp(-a * dt)
    v_ss = xd + F / Dsafe                       # steady velocity under the held inputs
    v_new = v_ss + (v - v_ss) * decay
    disp = v_ss * dt + (v - v_ss) * (-np.expm1(-a * dt)) / a
    if np.any(free):                            # D = 0: uniformly accelerated mass
        acc = F / M
        v_new = np.where(free, v + acc * dt, v_new)
        disp = np.where(free, v * dt + 0.5 * acc * dt * dt, disp)
    return v_new, disp


class FixedImpedance:
    """Fixed impedance around the DS velocity: :math:`M \\ddot x = -D(\\dot x - \\dot x_d) + F_e`.

    Parameters
    ----------
    mass : float or array_like of shape (d,) or diagonal (d, d)
        Rendered (or, for a torque-controlled robot, actual) inertia M in kg, > 0.
    damping : float or array_like of shape (d,) or diagonal (d, d)
        Impedance damping :math:`D_i` in N s/m, >= 0. Fig. 8 of the paper uses 4 and 40.
    dt : float, optional
        Default step in s for :meth:`step` (a ``dt`` passed to :meth:`step` wins).
    dim : int, optional
        State dimension d when ``mass`` and ``damping`` are scalars (otherwise taken from them or
        from the first call).
    max_velocity : float, optional
        Norm limit of the commanded velocity in m/s (e.g. the 1.5 m/s of the UR5 admittance
        node); the body's state is clamped too, so the limit cannot wind up. Default: none.

    Attributes
    ----------
    velocity : ndarray, shape (d,)
        Current velocity of the body (the command of a velocity-controlled arm), m/s.
    displacement : ndarray, shape (d,)
        :math:`\\int v\\, dt` over the last step, m (exact under the zero-order hold).
    n_faults : int
        Number of non-finite inputs replaced (see the module docstring).

    Examples
    --------
    >>> imp = FixedImpedance(mass=1.0, damping=40.0, dim=2)
    >>> v = imp.step(force=[0.0, 2.0], desired_velocity=[0.2, 0.0], dt=1.0)
    >>> np.round(v, 3).tolist()          # steady state: x_d' + F / D
    [0.2, 0.05]
    """

    def __init__(self, mass: float | npt.ArrayLike, damping: float | npt.ArrayLike,
                 dt: float | None = None, *, dim: int | None = None,
                 max_velocity: float | None = None):
        self._mass_in = mass
        self._damping_in = damping
        sizes = {np.asarray(a).shape[0] for a in (mass, damping) if np.ndim(a) >= 1}
        if dim is not None:
            sizes.add(int(dim))
        if len(sizes) > 1:
            raise ConfigError(f"mass, damping and dim must agree on the dimension, found {sorted(sizes)}")
        self._dim: int | None = sizes.pop() if sizes else None
        if dt is not None:
            dt = float(dt)
            if not np.isfinite(dt) or dt <= 0.0:
                raise ConfigError(f"dt must be a finite positive step in s, got {dt!r}")
        self.dt = dt
        if max_velocity is not None:
            max_velocity = float(max_velocity)
            if not np.isfinite(max_velocity) or max_velocity <= 0.0:
                raise ConfigError(f"max_velocity must be a finite positive speed in m/s, "
                                  f"got {max_velocity!r}")
        self.max_velocity = max_velocity
        self._M = self._D = None
        if self._dim is not None:
            self._build(self._dim)
        else:  # validate now anyway
            _diagonal("mass", mass, 1, positive=True)
            _diagonal("damping", damping, 1, positive=False)
        self.reset()

    def _build(self, d: int) -> None:
        self._dim = d
        self._M = _diagonal("mass", self._mass_in, d, positive=True)
        self._D = _diagonal("damping", self._damping_in, d, positive=False)

    @property
    def mass(self) -> np.ndarray | None:
        """Diagonal of M in kg, shape (d,) (``None`` until the dimension is known)."""
        return None if self._M is None else self._M.copy()

    @property
    def damping(self) -> np.ndarray | None:
        """Diagonal of D in N s/m, shape (d,) (``None`` until the dimension is known)."""
        return None if self._D is None else self._D.copy()

    @property
    def velocity(self) -> np.ndarray:
        """Current body velocity, shape (d,), m/s (a copy)."""
        return self._v.copy()

    @property
    def displacement(self) -> np.ndarray:
        """Displacement over the last step, shape (d,), m (a copy)."""
        return self._disp.copy()

    def reset(self, velocity: npt.ArrayLike | None = None) -> FixedImpedance:
        """Set the body velocity (default zero) and clear the fault counter; returns ``self``."""
        d = self._dim or 0
        if velocity is not None:
            v = np.asarray(velocity, dtype=float).reshape(-1)
            if self._dim is None:
                self._build(v.shape[0])
                d = self._dim
            if v.shape != (d,) or not np.all(np.isfinite(v)):
                raise DataError(f"velocity must be a finite vector of shape ({d},), got {v!r}")
            self._v = v.copy()
        else:
            self._v = np.zeros(d)
        self._disp = np.zeros(d)
        self._last_xd = np.zeros(d)
        self.n_faults = 0
        return self

    def _vector(self, name: str, value: npt.ArrayLike) -> np.ndarray:
        a = np.asarray(value, dtype=float).reshape(-1)
        if self._dim is None:
            self._build(a.shape[0])
            self._v = np.zeros(self._dim)
            self._disp = np.zeros(self._dim)
            self._last_xd = np.zeros(self._dim)
        if a.shape != (self._dim,):
            raise DataError(f"{name} must have shape ({self._dim},), got {a.shape}")
        return a

    def force(self, x_dot_real: npt.ArrayLike, x_dot_desired: npt.ArrayLike) -> np.ndarray:
        """Control force :math:`u = -D(\\dot x_r - \\dot x_d)` for a torque-controlled robot, N.

        Parameters
        ----------
        x_dot_real, x_dot_desired : array_like, shape (d,)
            Measured and desired velocities, m/s.

        Returns
        -------
        ndarray, shape (d,)
            The force; zero on axes where an input is not finite.
        """
        vr = self._vector("x_dot_real", x_dot_real)
        vd = self._vector("x_dot_desired", x_dot_desired)
        with np.errstate(all="ignore"):
            u = -self._D * (vr - vd)
        return np.where(np.isfinite(u), u, 0.0)

    def step(self, force: npt.ArrayLike, desired_velocity: npt.ArrayLike,
             dt: float | None = None) -> np.ndarray:
        """Advance the body by ``dt`` and return its velocity (the velocity command).

        Parameters
        ----------
        force : array_like, shape (d,)
            External force :math:`F_e` in N (the F/T reading, in the task frame).
        desired_velocity : array_like, shape (d,)
            :math:`\\dot x_d` in m/s (from the DS or the task adaptation).
        dt : float, optional
            Step in s; default the constructor's ``dt``.

        Returns
        -------
        ndarray, shape (d,)
            Velocity at the end of the step, m/s. Always finite.
        """
        dt = self.dt if dt is None else float(dt)
        if dt is None or not np.isfinite(dt) or dt <= 0.0:
            raise DataError(f"dt must be a finite positive step in s, got {dt!r}")
        F = self._vector("force", force)
        xd = self._vector("desired_velocity", desired_velocity)
        if not np.all(np.isfinite(F)):
            self.n_faults += 1
            F = np.zeros_like(F)
        if not np.all(np.isfinite(xd)):
            self.n_faults += 1
            xd = self._last_xd
        with np.errstate(all="ignore"):
            v, disp = impedance_step(self._v, xd, F, self._M, self._D, dt)
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(disp))):
            self.n_faults += 1        # overflow from absurd but finite inputs: hold still
            v, disp = self._v.copy(), np.zeros_like(self._v)
        if self.max_velocity is not None:
            big = float(np.max(np.abs(v))) if v.size else 0.0
            if big > 0.0:
                unit = v / big                      # scaled first: no overflow in the norm
                speed_over_big = float(np.linalg.norm(unit))
                if big * speed_over_big > self.max_velocity:
                    v = unit * (self.max_velocity / speed_over_big)
        self._v, self._disp, self._last_xd = v, disp, xd.copy()
        return v.copy()

    def __repr__(self) -> str:
        return f"FixedImpedance(mass={self._mass_in!r}, damping={self._damping_in!r})"


class FixedImpedanceController:
    """A task (DS or task adaptation) driving a :class:`FixedImpedance`: the baseline controller.

    Same call as :meth:`~lfd_ds.interaction.controller.MotionComplianceController.step`, so a
    session can swap the two: per tick, the task gives :math:`\\dot x_d` (``task.step(x,
    x_dot_real, dt)`` for an adaptive task, ``task(x)`` for a DS) and the impedance turns the
    measured force and :math:`\\dot x_d` into the velocity command. No guidance detection.

    Parameters
    ----------
    task : DS callable or object with ``step(x, x_dot_real, dt) -> x_dot``
        The motion generator.
    impedance : FixedImpedance
        The impedance; its ``dt`` is the control period and must be set.

    Notes
    -----
    A non-finite position skips the task for that tick (zero task velocity, as in the
    motion-compliance controller); a non-finite or missing measured velocity is replaced by the
    previous command. Force faults are handled by the impedance. Counts are in :attr:`faults`.
    """

    def __init__(self, task, impedance: FixedImpedance):
        if not (hasattr(task, "step") or callable(task)):
            raise ConfigError(f"task must be a DS callable or have step(x, x_dot_real, dt), got "
                              f"{type(task).__name__}")
        if not isinstance(impedance, FixedImpedance) or impedance.dt is None:
            raise ConfigError("impedance must be a FixedImpedance with its control period dt set")
        self._task = task
        self._adaptive = hasattr(task, "step")
        self.impedance = impedance
        self.reset()

    @property
    def task(self):
        """The task (DS or adaptive task)."""
        return self._task

    @property
    def dt(self) -> float:
        """Control period in s."""
        return float(self.impedance.dt)

    @property
    def task_velocity(self) -> np.ndarray:
        """:math:`\\dot x_d` of the last tick, m/s (a copy)."""
        return self._xt.copy()

    @property
    def desired_velocity(self) -> np.ndarray:
        """Velocity command of the last tick, m/s (a copy)."""
        return self.impedance.velocity

    @property
    def faults(self) -> dict[str, int]:
        """Counts of handled faults: ``position``, ``velocity``, ``task`` and ``impedance``."""
        return {"position": self._faults["position"], "velocity": self._faults["velocity"],
                "task": self._faults["task"], "impedance": self.impedance.n_faults}

    def reset(self) -> None:
        """Reset the impedance (zero velocity), the task (if it can) and the fault counters."""
        self.impedance.reset()
        if hasattr(self._task, "reset"):
            self._task.reset()
        self._xt = np.zeros(0)
        self._faults = {"position": 0, "velocity": 0, "task": 0}

    def step(self, x: npt.ArrayLike, force: npt.ArrayLike,
             x_dot_real: npt.ArrayLike | None = None) -> np.ndarray:
        """One control tick: the velocity command, shape (d,), m/s (always finite).

        Parameters
        ----------
        x : array_like, shape (d,)
            Measured position, m.
        force : array_like, shape (d,)
            External force from the F/T sensor, N.
        x_dot_real : array_like, shape (d,), optional
            Measured velocity, m/s; default the previous command.
        """
        x = np.asarray(x, dtype=float).reshape(-1)
        d = x.shape[0]
        prev = self.impedance.velocity
        if prev.shape != (d,):
            prev = np.zeros(d)
        vr = prev if x_dot_real is None else np.asarray(x_dot_real, dtype=float).reshape(-1)
        if vr.shape != (d,):
            raise DataError(f"x_dot_real must have shape ({d},), got {vr.shape}")
        if not np.all(np.isfinite(vr)):
            self._faults["velocity"] += 1
            vr = prev
        if not np.all(np.isfinite(x)):
            self._faults["position"] += 1
            xt = np.zeros(d)
        else:
            if self._adaptive:
                xt = np.asarray(self._task.step(x, vr, self.dt), dtype=float).reshape(-1)
            else:
                xt = np.asarray(self._task(x), dtype=float).reshape(-1)
            if xt.shape != (d,):
                raise DataError(f"the task returned shape {xt.shape}, expected ({d},)")
            if not np.all(np.isfinite(xt)):
                self._faults["task"] += 1
                xt = np.zeros(d)
        self._xt = xt
        return self.impedance.step(force, xt)

    def __repr__(self) -> str:
        return f"FixedImpedanceController(task={self._task!r}, impedance={self.impedance!r})"


def _diagonal(name: str, value, d: int, positive: bool) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 2:
        if a.shape != (d, d) or np.any(a != np.diag(np.diag(a))):
            raise ConfigError(f"{name} must be a scalar, a ({d},) diagonal or a diagonal ({d}, {d}) "
                              f"matrix; got an array of shape {a.shape} that is not that")
        a = np.diag(a)
    if a.ndim == 0:
        a = np.full(d, float(a))
    if a.shape != (d,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be finite with {d} diagonal entries, "
                          f"got {np.asarray(value).tolist()}")
    if positive and np.any(a <= 0.0):
        raise ConfigError(f"{name} must be > 0, got {a.tolist()}")
    if not positive and np.any(a < 0.0):
        raise ConfigError(f"{name} must be >= 0, got {a.tolist()}")
    return a.copy()
