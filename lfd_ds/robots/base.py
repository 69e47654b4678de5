"""What every robot of lfd_ds offers: the :class:`Robot` protocol and its :class:`Observation`.

The session, the teleoperator and the kinesthetic recorder drive a robot only through this
protocol, so the same code runs the perfect-tracking :class:`~lfd_ds.robots.point.PointRobot`,
the PyBullet :class:`~lfd_ds.robots.ur5.UR5Sim` and a real arm. It is written for a real arm:

* **time** comes from the robot. ``step`` blocks until the control period is over (a simulator
  simply advances), and every observation carries the robot's own clock, so a caller never
  assumes that a period took exactly ``dt``;
* **latency**: an observation is what the robot last measured, not the state at the instant of
  the command; :attr:`Observation.time` says when;
* **the robot can stop on its own** (a protective or emergency stop, a lost connection, a watchdog):
  every observation reports :attr:`Observation.status`, and a caller must stop commanding as soon
  as ``status`` is not :data:`RobotStatus.OK`;
* **every command is bounded** by the robot itself (speed and workspace limits), whatever the
  controller asks for; a non-finite or mis-shaped command raises :class:`~lfd_ds.errors.DataError`
  before anything moves;
* ``close()`` always leaves the arm at rest, is idempotent, and the robot is a context manager.

A simulated robot also takes external forces (:class:`SimulatedRobot`): that is how simulated
people and disturbances push on it. A real arm has no such method: the people are real.

:func:`~lfd_ds.robots.check.check_robot` is the contract checker (same seed, same rollout;
``close`` twice; bad commands refused), as Gymnasium's ``check_env``.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

__all__ = ["Robot", "SimulatedRobot", "Observation", "RobotStatus"]


class RobotStatus(str, enum.Enum):
    """Safety state of a robot, reported with every observation.

    ``OK`` is the only state in which a caller may keep commanding motion.
    """

    OK = "ok"
    #: The robot was stopped by the caller (``stop()``) and holds still.
    STOPPED = "stopped"
    #: A protective stop (collision detection, safety limit) halted the arm.
    PROTECTIVE_STOP = "protective-stop"
    #: The emergency stop was pressed.
    EMERGENCY_STOP = "emergency-stop"
    #: The connection to the controller is lost.
    DISCONNECTED = "disconnected"
    #: Anything else that makes the state untrustworthy (sensor fault, missed deadlines).
    FAULT = "fault"


@dataclass(frozen=True, slots=True)
class Observation:
    """What a robot reports after a control tick (base frame, SI units).

    Attributes
    ----------
    time : float
        Robot time (s) at which the state was measured (simulation time for simulators).
    ee_position, ee_velocity : ndarray, shape (d,)
        TCP position (m) and linear velocity (m/s); d = 3 for arms, any d for point robots.
    wrench : ndarray, shape (6,) or (d,)
        External wrench at the TCP from the wrist F/T sensor: force (N) then moment about the
        TCP (N m), base frame. A d-D point robot reports its d force components only.
    joint_positions, joint_velocities : ndarray, shape (n,)
        rad, rad/s; empty for a point robot.
    ee_orientation : ndarray, shape (4,)
        TCP orientation quaternion (x, y, z, w); ``(0, 0, 0, 1)`` for a point robot.
    ee_angular_velocity : ndarray, shape (3,)
        rad/s.
    min_singular_value : float
        Smallest singular value of the TCP Jacobian at the last command (inf for a point robot).
    status : RobotStatus
        Safety state; see :class:`RobotStatus`.
    """

    time: float
    joint_positions: np.ndarray
    joint_velocities: np.ndarray
    ee_position: np.ndarray
    ee_velocity: np.ndarray
    ee_orientation: np.ndarray
    ee_angular_velocity: np.ndarray
    wrench: np.ndarray
    min_singular_value: float = float("inf")
    status: RobotStatus = RobotStatus.OK

    @property
    def force(self) -> np.ndarray:
        """External force at the TCP, shape (3,) (or (d,) for a point robot), N: the paper's F_e."""
        return self.wrench[:3]

    @property
    def torque(self) -> np.ndarray:
        """External moment about the TCP, shape (3,), N m (empty for a point robot)."""
        return self.wrench[3:]

    @property
    def ok(self) -> bool:
        """Whether the robot may keep moving (``status`` is OK)."""
        return self.status is RobotStatus.OK


@runtime_checkable
class Robot(Protocol):
    """A velocity-controlled robot with a wrist force sensor.

    Attributes
    ----------
    dt : float
        Control period (s): one :meth:`step` per period.
    dim : int
        Dimension of the TCP position (3 for an arm).
    """

    dt: float
    dim: int

    def reset(self, *, position: npt.ArrayLike | None = None, orientation: npt.ArrayLike | None = None,
              seed: int | None = None) -> Observation:
        """Start an episode at rest, with the TCP at ``position`` (m, base frame) and ``orientation``
        (x, y, z, w) if given, and return the state.

        ``seed`` reseeds everything random in the robot (a simulator's sensor noise).
        """
        ...

    def step(self, twist: npt.ArrayLike) -> Observation:
        """Command a TCP twist (m/s, and rad/s for 6 entries) for one control period."""
        ...

    def stop(self) -> Observation:
        """Bring the arm to rest now and hold it; later commands need a new :meth:`reset`."""
        ...

    def close(self) -> None:
        """Stop the arm and release every resource; safe to call more than once."""
        ...

    def __enter__(self) -> Robot: ...

    def __exit__(self, *exc) -> None: ...


@runtime_checkable
class SimulatedRobot(Robot, Protocol):
    """A :class:`Robot` in simulation: forces can be applied at its TCP."""

    def apply_external_force(self, force: npt.ArrayLike | Callable[[float], npt.ArrayLike] | None) -> None:
        """Apply a force (N, base frame) at the TCP, held until changed.

        A callable ``force(t)`` is evaluated at the robot's internal rate (every physics step).
        ``None`` removes it. A simulator may also take six values, a wrench: the force, then a
        moment about the TCP (N m, base frame), as :class:`~lfd_ds.robots.ur5.UR5Sim` does.
        """
        ...
