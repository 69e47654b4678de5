"""A perfect-tracking point robot (``x' = x_d'``) and a closed-loop rollout helper.

The paper's simulations (Section 5, Appendix A.5) assume a velocity-controlled robot that
tracks the desired velocity perfectly. :func:`rollout` closes the loop: at every tick the
external force is evaluated from the robot's state (a simulated human reacts to the robot),
measured, and given to the controller, whose command moves the robot.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError

__all__ = ["PointRobot", "Rollout", "rollout"]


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
    with :class:`~lfd_ds.errors.DataError`: controllers must never send one.
    """

    def __init__(self, x0: npt.ArrayLike, dt: float):
        x0 = np.array(x0, dtype=float).reshape(-1)
        if x0.size == 0 or not np.all(np.isfinite(x0)):
            raise ConfigError(f"x0: expected finite coordinates, found {x0.tolist()}")
        if not (math.isfinite(dt) and dt > 0):
            raise ConfigError(f"dt: expected a positive period (s), found {dt!r}")
        self._x0 = x0
        self._dt = float(dt)
        self.reset()

    def reset(self) -> None:
        """Back to ``x0`` at rest, t = 0."""
        self._x = self._x0.copy()
        self._v = np.zeros_like(self._x0)
        self._k = 0

    def step(self, velocity: npt.ArrayLike) -> np.ndarray:
        """Apply a velocity command for one period; returns the new position (m), shape (d,)."""
        v = np.asarray(velocity, dtype=float).reshape(-1)
        if v.shape != self._x.shape:
            raise DataError(f"velocity: expected shape {self._x.shape}, found {np.shape(velocity)}")
        if not np.all(np.isfinite(v)):
            raise DataError(f"velocity: expected a finite command, found {v.tolist()}")
        self._v = v.copy()
        self._x = self._x + v * self._dt
        self._k += 1
        return self._x.copy()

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


@dataclass(frozen=True)
class Rollout:
    """Arrays of a closed-loop run, one row per tick k at time ``t[k] = k dt``.

    Row k holds the state measured at ``t[k]`` (``x``, ``x_dot`` = measured velocity, the
    external ``force``) and what the controller made of it (``h``, ``energy``, the velocities).

    Attributes
    ----------
    t : ndarray, shape (T,)
    x, x_dot, force : ndarray, shape (T, d)
        Position (m), measured velocity (m/s), external force at the sensor (N).
    desired_velocity, task_velocity, admittance_velocity : ndarray, shape (T, d)
        ``x_d'``, ``x_t'``, ``x_a'`` (m/s).
    h, energy : ndarray, shape (T,)
        Human-interaction ratio and tank energy (J); NaN when the controller has none.
    extra : dict of str to ndarray
        Anything recorded through ``record``.
    """

    t: np.ndarray
    x: np.ndarray
    x_dot: np.ndarray
    force: np.ndarray
    desired_velocity: np.ndarray
    task_velocity: np.ndarray
    admittance_velocity: np.ndarray
    h: np.ndarray
    energy: np.ndarray
    extra: dict = field(default_factory=dict)

    @property
    def dt(self) -> float:
        """Control period (s)."""
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else math.nan


def rollout(controller, robot: PointRobot, force: Callable, duration: float, *,
            record: Mapping[str, Callable] | None = None) -> Rollout:
    """Run ``controller`` on ``robot`` for ``duration`` seconds under an external force.

    At tick k (time ``k dt``): read ``x`` and ``x_r'`` from the robot, evaluate
    ``F = force(t, x, x_r')`` (a :class:`~lfd_ds.actors.signals.Signal` or any callable), call
    ``controller.step(x, F, x_r')`` and send the command to the robot.

    Parameters
    ----------
    controller : object with ``step(x, force, x_dot_real) -> x_dot``
        E.g. :class:`~lfd_ds.interaction.controller.MotionComplianceController`. It is used
        as is (not reset).
    robot : PointRobot
        Used from its current state.
    force : callable ``(t, x, x_dot) -> (d,)``
        External force at the sensor (N).
    duration : float
        Seconds; ``round(duration / dt)`` ticks.
    record : mapping of str to callable, optional
        ``name -> fn(controller)`` evaluated after every tick, stored in ``extra[name]``.

    Returns
    -------
    Rollout
    """
    dt = robot.dt
    T = int(round(duration / dt))
    if T < 1:
        raise ConfigError(f"duration: expected at least one period ({dt} s), found {duration!r}")
    d = robot.dim
    out = {k: np.empty((T, d)) for k in ("x", "x_dot", "force", "xd", "xt", "xa")}
    h = np.full(T, np.nan)
    energy = np.full(T, np.nan)
    extra_fns = dict(record or {})
    extra: dict[str, list] = {k: [] for k in extra_fns}
    t0 = robot.t
    has_parts = all(hasattr(controller, a) for a in ("task_velocity", "admittance_velocity"))
    for k in range(T):
        t = t0 + k * dt
        x = robot.position
        v = robot.velocity
        f = np.asarray(force(t, x, v), dtype=float).reshape(-1)
        if f.shape != (d,):
            raise DataError(f"force(t, x, x_dot): expected shape ({d},), found {f.shape}")
        xd = controller.step(x, f, v)
        robot.step(xd)
        out["x"][k] = x
        out["x_dot"][k] = v
        out["force"][k] = f
        out["xd"][k] = xd
        if has_parts:
            out["xt"][k] = controller.task_velocity
            out["xa"][k] = controller.admittance_velocity
        h[k] = getattr(controller, "h", math.nan)
        energy[k] = getattr(controller, "energy", math.nan)
        for name, fn in extra_fns.items():
            extra[name].append(np.asarray(fn(controller)))
    if not has_parts:
        out["xt"][:] = np.nan
        out["xa"][:] = np.nan
    return Rollout(t=t0 + np.arange(T) * dt, x=out["x"], x_dot=out["x_dot"], force=out["force"],
                   desired_velocity=out["xd"], task_velocity=out["xt"], admittance_velocity=out["xa"],
                   h=h, energy=energy, extra={k: np.array(v) for k, v in extra.items()})
