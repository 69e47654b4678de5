"""Closed-loop rollouts of a controller on a simulated robot under an external force.

:func:`rollout` is the loop of the paper's simulations (Khoramshahi & Billard 2020, Section 5,
Appendix A.5): at every tick the external force is evaluated from the robot's state (a simulated
human reacts to the robot), applied to the robot, measured by its sensor, and given to the
controller, whose command moves the robot.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from lfd_ds.errors import ConfigError, DataError
from lfd_ds.robots.base import SimulatedRobot

__all__ = ["Rollout", "rollout"]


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


def rollout(controller, robot: SimulatedRobot, force: Callable, duration: float, *,
            record: Mapping[str, Callable] | None = None) -> Rollout:
    """Run ``controller`` on ``robot`` for ``duration`` seconds under an external force.

    The robot is reset first. At tick k (time ``k dt``): read ``x`` and ``x_r'`` from the robot's
    observation, evaluate ``F = force(t, x, x_r')`` (a :class:`~lfd_ds.actors.signals.Signal`,
    any :class:`~lfd_ds.actors.base.ForceSource` or callable), apply it to the robot (whose ideal
    sensor reads it), call ``controller.step(x, F, x_r')`` and send the command to the robot.

    Parameters
    ----------
    controller : object with ``step(x, force, x_dot_real) -> x_dot``
        E.g. :class:`~lfd_ds.interaction.controller.MotionComplianceController`. It is used
        as is (not reset).
    robot : SimulatedRobot
        E.g. :class:`~lfd_ds.robots.point.PointRobot` (perfect tracking, ideal sensor); reset here.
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
    obs = robot.reset()
    t0 = obs.time
    has_parts = all(hasattr(controller, a) for a in ("task_velocity", "admittance_velocity"))
    for k in range(T):
        t = t0 + k * dt
        x = obs.ee_position
        v = obs.ee_velocity
        f = np.asarray(force(t, x, v), dtype=float).reshape(-1)
        if f.shape != (d,):
            raise DataError(f"force(t, x, x_dot): expected shape ({d},), found {f.shape}")
        robot.apply_external_force(f)
        xd = controller.step(x, f, v)
        obs = robot.step(xd)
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
