"""The Robot protocol: both simulated robots keep its contract, and the checker catches a robot
that breaks it."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_ds.errors import LfdDsError
from lfd_ds.robots import Observation, PointRobot, Robot, RobotStatus, SimulatedRobot, UR5Sim, check_robot


def test_point_robot_keeps_the_contract():
    passed = check_robot(lambda: PointRobot([0.1, -0.2, 0.3], 0.008))
    assert "external force sensed" in passed and "same seed, same rollout" in passed
    assert isinstance(PointRobot([0.0], 0.01), SimulatedRobot)


@pytest.mark.sim
def test_simulated_ur5_keeps_the_contract():
    passed = check_robot(lambda: UR5Sim(seed=3), steps=5)
    assert passed[-1] == "context manager" and "external force sensed" in passed


@pytest.mark.sim
def test_ur5_reset_to_a_tcp_position_and_stop():
    with UR5Sim(seed=0) as sim:
        obs = sim.reset(position=[0.05, -0.45, 0.25])
        np.testing.assert_allclose(obs.ee_position, [0.05, -0.45, 0.25], atol=1e-6)
        assert obs.ok and obs.status is RobotStatus.OK
        obs = sim.stop()
        assert obs.status is RobotStatus.STOPPED and not obs.ok
        with pytest.raises(LfdDsError, match="stopped"):
            sim.step([0.01, 0.0, 0.0])
        assert sim.reset().ok


class _AcceptsNaN(PointRobot):
    """A broken backend: it lets a NaN command through (and then holds still)."""

    def step(self, velocity):
        v = np.asarray(velocity, dtype=float)
        if v.shape == (self.dim,) and not np.all(np.isfinite(v)):
            return super().step(np.zeros(self.dim))
        return super().step(velocity)


class _NoStop(PointRobot):
    """A broken backend: ``stop`` does not report it."""

    def stop(self):
        return self.observe()


def test_the_checker_catches_broken_robots():
    with pytest.raises(AssertionError, match="was accepted"):
        check_robot(lambda: _AcceptsNaN([0.0, 0.0], 0.01))
    with pytest.raises(AssertionError, match="STOPPED"):
        check_robot(lambda: _NoStop([0.0, 0.0], 0.01))
    with pytest.raises(AssertionError, match="does not implement"):
        check_robot(lambda: object())


def test_observation_views():
    obs = Observation(time=0.0, joint_positions=np.zeros(6), joint_velocities=np.zeros(6),
                      ee_position=np.zeros(3), ee_velocity=np.zeros(3),
                      ee_orientation=np.array([0, 0, 0, 1.0]),
                      ee_angular_velocity=np.zeros(3), wrench=np.arange(6.0))
    np.testing.assert_array_equal(obs.force, [0, 1, 2])
    np.testing.assert_array_equal(obs.torque, [3, 4, 5])
    assert obs.ok and isinstance(PointRobot([0.0], 0.01), Robot)
