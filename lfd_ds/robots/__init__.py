"""Robots: what a controller drives, behind one :class:`~lfd_ds.robots.base.Robot` protocol.

The perfect-tracking :class:`~lfd_ds.robots.point.PointRobot` of the paper's simulations, the
PyBullet :class:`~lfd_ds.robots.ur5.UR5Sim` with its kinematics, F/T sensor model and URDF
asset, faults of the sensor reading (:class:`~lfd_ds.robots.faults.WrenchFaults`), the UR5's
reachability check of a task, and the protocol's contract checker (:func:`check_robot`); a real UR
arm over ur_rtde (:class:`~lfd_ds.robots.ur.URRobot`, extra ``ur``) and its sim-backed stand-in for
tests (:class:`~lfd_ds.robots.ur_emulator.UREmulator`, :class:`~lfd_ds.robots.ur_emulator.EmulatedUR`).
"""

from lfd_ds.robots.base import Observation, Robot, RobotStatus, SimulatedRobot
from lfd_ds.robots.check import check_robot
from lfd_ds.robots.faults import FaultyRobot, SensorFaults
from lfd_ds.robots.ft_sensor import FTSensorModel
from lfd_ds.robots.point import PointRobot
from lfd_ds.robots.reach import check_reachable
from lfd_ds.robots.ur import URRobot
from lfd_ds.robots.ur5 import HOME_Q, TOOL_DOWN, UR5Sim
from lfd_ds.robots.ur_emulator import EmulatedUR, UREmulator

__all__ = ["Observation", "Robot", "RobotStatus", "SimulatedRobot", "check_robot", "FaultyRobot",
           "SensorFaults",
           "FTSensorModel", "PointRobot", "check_reachable", "HOME_Q", "TOOL_DOWN", "UR5Sim", "URRobot",
           "UREmulator", "EmulatedUR"]
