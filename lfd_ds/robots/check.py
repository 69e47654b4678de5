"""The :class:`~lfd_ds.robots.base.Robot` contract, as a checker anyone can run on a new backend.

Like Gymnasium's ``check_env``, :func:`check_robot` drives a robot through the protocol and
raises :class:`AssertionError` naming the first broken rule:

* it implements the protocol (``dt``, ``dim``, ``reset``, ``step``, ``stop``, ``close``, context
  manager) and returns :class:`~lfd_ds.robots.base.Observation` objects of consistent shapes;
* its clock advances by ``dt`` per step;
* the same seed gives the same rollout;
* a NaN or mis-shaped command raises :class:`~lfd_ds.errors.DataError` and moves nothing;
* after ``stop()`` it reports ``STOPPED`` and refuses commands until ``reset()``;
* ``close()`` is idempotent and a closed robot refuses work;
* a simulated robot's sensor reads a force applied at its TCP.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from lfd_ds.errors import DataError, LfdDsError
from lfd_ds.robots.base import Observation, Robot, RobotStatus, SimulatedRobot

__all__ = ["check_robot"]


def _check_observation(obs, dim: int, where: str) -> None:
    assert isinstance(obs, Observation), f"{where}: expected an Observation, found {type(obs).__name__}"
    for name in ("ee_position", "ee_velocity"):
        arr = getattr(obs, name)
        assert np.shape(arr) == (dim,), f"{where}: {name}: expected shape ({dim},), found {np.shape(arr)}"
        assert np.all(np.isfinite(arr)), f"{where}: {name}: expected finite values, found {arr}"
    assert np.ndim(obs.wrench) == 1 and np.size(obs.wrench) in (dim, 6), \
        f"{where}: wrench: expected shape (6,) or ({dim},), found {np.shape(obs.wrench)}"
    assert np.shape(obs.ee_orientation) == (4,), f"{where}: ee_orientation: expected shape (4,)"
    assert isinstance(obs.status, RobotStatus), f"{where}: status: expected a RobotStatus"


def _rollout(robot, seed: int, commands: np.ndarray) -> np.ndarray:
    obs = robot.reset(seed=seed)
    rows = [np.concatenate([obs.ee_position, obs.wrench])]
    for c in commands:
        obs = robot.step(c)
        rows.append(np.concatenate([obs.ee_position, obs.wrench]))
    return np.array(rows)


def check_robot(make_robot: Callable[[], Robot], *, steps: int = 10, seed: int = 0, speed: float = 0.02,
                force: float = 5.0, force_tolerance: float = 1.0) -> list[str]:
    """Check that ``make_robot()`` builds a robot that keeps the protocol's contract.

    Parameters
    ----------
    make_robot : callable
        Builds a fresh robot (called three times).
    steps : int
        Length of the test rollouts.
    seed : int
        Seed of the determinism check.
    speed : float
        Speed of the test commands (m/s), small enough for any workspace.
    force, force_tolerance : float
        Test force (N) applied to a simulated robot, and how closely its sensor must read it.

    Returns
    -------
    list of str
        The checks that passed, in order.

    Raises
    ------
    AssertionError
        With the first broken rule.
    """
    passed: list[str] = []
    robot = make_robot()
    assert isinstance(robot, Robot), f"{type(robot).__name__} does not implement the Robot protocol"
    try:
        dt, dim = float(robot.dt), int(robot.dim)
        assert dt > 0 and dim >= 1, f"expected dt > 0 and dim >= 1, found dt={dt}, dim={dim}"
        passed.append("protocol")
        obs = robot.reset(seed=seed)
        _check_observation(obs, dim, "reset()")
        assert obs.status is RobotStatus.OK, f"reset(): expected status OK, found {obs.status}"
        rng = np.random.default_rng(seed)
        commands = rng.uniform(-speed, speed, (steps, dim))
        t0 = obs.time
        for k, c in enumerate(commands, start=1):
            obs = robot.step(c)
            _check_observation(obs, dim, f"step {k}")
        assert abs(obs.time - t0 - steps * dt) < 1e-6 + 0.5 * dt, \
            f"expected the clock to advance by {steps} x dt = {steps * dt:.4f} s, found {obs.time - t0:.4f} s"
        passed.append("observations and clock")
        a = _rollout(robot, seed, commands)
        b = _rollout(robot, seed, commands)
        assert np.array_equal(a, b), "the same seed and commands gave different rollouts"
        passed.append("same seed, same rollout")
        before = robot.reset(seed=seed)
        for bad in (np.full(dim, np.nan), np.zeros(dim + 1)):
            try:
                robot.step(bad)
            except DataError:
                pass
            else:
                raise AssertionError(f"step({bad.tolist()}) was accepted; expected a DataError")
        after = robot.step(np.zeros(dim))
        assert abs(after.time - before.time - dt) < 1e-6 + 0.5 * dt, "a refused command advanced the robot"
        passed.append("bad commands refused")
        stopped = robot.stop()
        assert stopped.status is RobotStatus.STOPPED, \
            f"stop(): expected status STOPPED, found {stopped.status}"
        try:
            robot.step(np.zeros(dim))
        except LfdDsError:
            pass
        else:
            raise AssertionError("a stopped robot accepted a command before reset()")
        assert robot.reset(seed=seed).status is RobotStatus.OK, "reset() after stop(): expected status OK"
        passed.append("stop")
        if isinstance(robot, SimulatedRobot):
            f = np.zeros(dim)
            f[0] = force
            robot.apply_external_force(f if dim != 3 else f[:3])
            for _ in range(3):
                obs = robot.step(np.zeros(dim))
            sensed = np.asarray(obs.force)[:dim]
            assert np.linalg.norm(sensed - f) <= force_tolerance, \
                f"a force of {f.tolist()} N at the TCP was sensed as {sensed.tolist()} N"
            robot.apply_external_force(None)
            passed.append("external force sensed")
    finally:
        robot.close()
    robot.close()
    try:
        robot.step(np.zeros(dim))
    except LfdDsError:
        pass
    else:
        raise AssertionError("a closed robot accepted a command")
    passed.append("close twice, closed refuses")
    with make_robot() as r:
        r.reset(seed=seed)
    try:
        r.step(np.zeros(dim))
    except LfdDsError:
        pass
    else:
        raise AssertionError("the context manager did not close the robot")
    passed.append("context manager")
    return passed
