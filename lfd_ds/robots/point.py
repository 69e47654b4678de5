"""A perfect-tracking point robot (``x' = x_d'``) of any dimension.

The paper's simulations (Section 5, Appendix A.5) assume a velocity-controlled robot that
tracks the desired velocity perfectly. :class:`PointRobot` is that robot, behind the
:class:`~lfd_ds.robots.base.SimulatedRobot` protocol: its "F/T sensor" is ideal and reads the
external force applied with :meth:`PointRobot.apply_external_force`.
:func:`lfd_ds.experiments.rollout.rollout` closes the loop around it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError, LfdDsError
from lfd_ds.robots.base import Observation, RobotStatus

__all__ = ["PointRobot"]


class PointRobot:
    """Velocity-controlled point robot with perfect tracking: ``x_{k+1} = x_k + x_d' dt``.

    Parameters
    ----------
    x0 : array-like, shape (d,)
        Initial position (m).
    dt : float
        Control period (s).

    Notes
    -----
    ``velocity`` is the last command (what a perfect velocity controller realises), so it is
    the measured robot velocity ``x_r'`` of the next tick. A non-finite command is refused
    with :class:`~lfd_ds.errors.DataError`: controllers must never send one. The external
    force (:meth:`apply_external_force`) is reported, unfiltered, as the observation's wrench
    (d force components); a callable force is evaluated at the time of the observation.
    """

    def __init__(self, x0: npt.ArrayLike, dt: float):
        x0 = np.array(x0, dtype=float).reshape(-1)
        if x0.size == 0 or not np.all(np.isfinite(x0)):
            raise ConfigError(f"x0: expected finite coordinates, found {x0.tolist()}")
        if not (math.isfinite(dt) and dt > 0):
            raise ConfigError(f"dt: expected a positive period (s), found {dt!r}")
        self._x0 = x0
        self._dt = float(dt)
        self._force: np.ndarray | Callable | None = None
        self._closed = False
        self.reset()

    # -- the Robot protocol ------------------------------------------------------------------
    def reset(self, *, position: npt.ArrayLike | None = None, orientation=None,
              seed: int | None = None) -> Observation:
        """Back to ``x0`` (or ``position``) at rest, t = 0, no external force.

        ``orientation`` and ``seed`` are accepted for the protocol and ignored (nothing rotates
        or is random here).
        """
        self._check_open()
        if position is not None:
            x = np.array(position, dtype=float).reshape(-1)
            if x.shape != self._x0.shape or not np.all(np.isfinite(x)):
                raise ConfigError(f"position: expected {self._x0.shape[0]} finite coordinates, found "
                                  f"{np.asarray(position).tolist()}")
            self._x = x
        else:
            self._x = self._x0.copy()
        self._v = np.zeros_like(self._x0)
        self._k = 0
        self._force = None
        self._status = RobotStatus.OK
        return self.observe()

    def step(self, velocity: npt.ArrayLike) -> Observation:
        """Apply a velocity command for one period; returns the observation at the period's end."""
        self._check_open()
        v = np.asarray(velocity, dtype=float).reshape(-1)
        if v.shape != self._x.shape:
            raise DataError(f"velocity: expected shape {self._x.shape}, found {np.shape(velocity)}")
        if not np.all(np.isfinite(v)):
            raise DataError(f"velocity: expected a finite command, found {v.tolist()}")
        if self._status is not RobotStatus.OK:
            raise LfdDsError(f"PointRobot: the robot is {self._status.value}; reset() before commanding it")
        self._v = v.copy()
        self._x = self._x + v * self._dt
        self._k += 1
        return self.observe()

    def stop(self) -> Observation:
        """Zero velocity; :meth:`step` refuses commands until :meth:`reset`."""
        self._check_open()
        self._v = np.zeros_like(self._x)
        self._status = RobotStatus.STOPPED
        return self.observe()

    def close(self) -> None:
        """Nothing to release; later calls raise. Safe to call more than once."""
        self._closed = True

    def __enter__(self) -> PointRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def apply_external_force(self, force: npt.ArrayLike | Callable[[float], npt.ArrayLike] | None) -> None:
        """Set the external force (N) the ideal sensor reads: a (d,) vector, ``force(t)``, or None."""
        self._check_open()
        if force is None or callable(force):
            self._force = force
            return
        f = np.array(force, dtype=float).reshape(-1)
        if f.shape != self._x.shape:
            raise DataError(f"external force: expected shape {self._x.shape}, found {np.shape(force)}")
        self._force = f

    def observe(self) -> Observation:
        """The current state as an :class:`~lfd_ds.robots.base.Observation`."""
        d = self._x.shape[0]
        f = self._force
        if f is None:
            wrench = np.zeros(d)
        elif callable(f):
            wrench = np.asarray(f(self.t), dtype=float).reshape(-1)
        else:
            wrench = f.copy()
        return Observation(time=self.t, joint_positions=np.zeros(0), joint_velocities=np.zeros(0),
                           ee_position=self._x.copy(), ee_velocity=self._v.copy(),
                           ee_orientation=np.array([0.0, 0.0, 0.0, 1.0]), ee_angular_velocity=np.zeros(3),
                           wrench=wrench, status=self._status)

    def _check_open(self) -> None:
        if self._closed:
            raise LfdDsError("PointRobot: the robot is closed")

    # -- state ---------------------------------------------------------------------------
    @property
    def position(self) -> np.ndarray:
        """Position (m), shape (d,)."""
        return self._x.copy()

    @property
    def velocity(self) -> np.ndarray:
        """Velocity (m/s), shape (d,): the last command."""
        return self._v.copy()

    @property
    def t(self) -> float:
        """Time since reset (s)."""
        return self._k * self._dt

    @property
    def dt(self) -> float:
        """Control period (s)."""
        return self._dt

    @property
    def dim(self) -> int:
        """Dimension d."""
        return self._x.shape[0]

    @property
    def status(self) -> RobotStatus:
        """Safety state."""
        return self._status
