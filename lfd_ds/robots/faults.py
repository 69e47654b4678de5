"""Faults of a robot: of the wrist F/T reading a controller sees, and of the velocity loop.

:class:`SensorFaults` describes how a real sensor chain fails, between the sensor and the
controller (not in the physics): a constant offset (an uncompensated tool, a poor zeroing), a
drifting offset (temperature), single-sample in-range spikes, non-finite samples and dropouts
(the previous sample repeats). :class:`FaultyRobot` wraps any
:class:`~lfd_ds.robots.base.SimulatedRobot` and adds those faults to its observations, plus a
transport delay of the velocity commands and a first-order lag of the velocity loop. Everything
is seeded: the same seed gives the same faults.

The session's reference run (the metric ``max_deviation_m``) is the same scenario without
disturbances and without these faults.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError
from lfd_ds.robots.base import Observation, SimulatedRobot

__all__ = ["SensorFaults", "FaultyRobot", "DEFAULT_FAULT_RATES"]

#: Per-tick fault rates of an ordinary sensor chain (NaN samples, in-range spikes, dropouts); the
#: campaign's fault families use multiples of them.
DEFAULT_FAULT_RATES = {"nan_rate": 0.01, "spike_rate": 0.01, "dropout_rate": 0.005}


def _vec3(name: str, value) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name}: expected 3 finite numbers, found {np.asarray(value).tolist()}")
    return float(arr[0]), float(arr[1]), float(arr[2])


@dataclass(frozen=True)
class SensorFaults:
    """Faults of the force reading, applied per control tick in this order: offset and drift,
    dropout (the previous output repeats), spike, NaN.

    Parameters
    ----------
    bias : (float, float, float)
        Constant force offset (N, base frame).
    drift : (float, float, float)
        Offset growth (N/s) from the start of the run.
    step : (float, float, float)
        An offset that appears at ``step_time`` (N, base frame): a cable plugged in, a tool that
        warms, a knock on the sensor; what a zeroing at the start cannot remove.
    step_time : float
        When ``step`` appears (s from the start of the run).
    spike_rate : float
        Probability per tick of a spike on one force axis (random axis and sign).
    spike_magnitude : float
        Spike size (N): uniform in [0.25, 1] times this (70-280 N for 280).
    nan_rate : float
        Probability per tick that one force component reads NaN.
    dropout_rate : float
        Probability per tick that the previous output repeats.
    seed : int
    """

    bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    drift: tuple[float, float, float] = (0.0, 0.0, 0.0)
    step: tuple[float, float, float] = (0.0, 0.0, 0.0)
    step_time: float = 0.0
    spike_rate: float = 0.0
    spike_magnitude: float = 100.0
    nan_rate: float = 0.0
    dropout_rate: float = 0.0
    seed: int = 0

    def __post_init__(self):
        object.__setattr__(self, "bias", _vec3("SensorFaults.bias", self.bias))
        object.__setattr__(self, "drift", _vec3("SensorFaults.drift", self.drift))
        object.__setattr__(self, "step", _vec3("SensorFaults.step", self.step))
        if not (isinstance(self.step_time, (int, float)) and not isinstance(self.step_time, bool)
                and math.isfinite(self.step_time) and self.step_time >= 0):
            raise ConfigError(f"SensorFaults.step_time: expected a time >= 0 (s), found {self.step_time!r}")
        for name in ("nan_rate", "spike_rate", "dropout_rate"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 <= v <= 1.0):
                raise ConfigError(f"SensorFaults.{name}: expected a probability in [0, 1], found {v!r}")
        if not (math.isfinite(self.spike_magnitude) and self.spike_magnitude >= 0):
            raise ConfigError(f"SensorFaults.spike_magnitude: expected a force >= 0 (N), "
                              f"found {self.spike_magnitude!r}")

    @property
    def any(self) -> bool:
        """Whether any fault is on (``spike_magnitude`` and ``step_time`` only shape the faults)."""
        return (any(self.bias) or any(self.drift) or any(self.step) or self.spike_rate > 0
                or self.nan_rate > 0 or self.dropout_rate > 0)

    def injector(self) -> Callable[[np.ndarray, float], np.ndarray]:
        """A stateful ``inject(wrench, t) -> wrench`` that applies the faults tick by tick."""
        rng = np.random.default_rng([int(self.seed), 77])
        bias, drift, jump = np.asarray(self.bias), np.asarray(self.drift), np.asarray(self.step)
        t_jump = float(self.step_time)
        state: dict = {"last": None}

        def inject(wrench: np.ndarray, t: float) -> np.ndarray:
            w = np.array(wrench, dtype=float)
            n = min(3, w.shape[0])
            w[:n] += (bias + drift * t + (jump if t >= t_jump else 0.0))[:n]
            r_drop, r_spike, r_nan = rng.random(3)
            if r_drop < self.dropout_rate and state["last"] is not None:
                return state["last"].copy()
            if r_spike < self.spike_rate:
                axis, sign, size = int(rng.integers(0, n)), rng.choice((-1.0, 1.0)), rng.uniform(0.25, 1.0)
                w[axis] += sign * size * self.spike_magnitude
            if r_nan < self.nan_rate:
                w[int(rng.integers(0, n))] = math.nan
            state["last"] = w
            return w.copy()

        return inject


class FaultyRobot:
    """A :class:`~lfd_ds.robots.base.SimulatedRobot` with sensor faults, command delay and lag.

    Parameters
    ----------
    robot : SimulatedRobot
        The robot to wrap; :meth:`close` closes it.
    sensor : SensorFaults, optional
        Faults added to the wrench of every observation.
    command_delay : float
        Transport delay of the velocity commands (s), rounded to whole control periods; zero
        velocity is sent until the first command arrives.
    velocity_lag : float
        Time constant (s) of a first-order lag between the (delayed) command and the robot's
        velocity loop.

    Notes
    -----
    Commands are validated when they are given (a NaN or mis-shaped twist raises
    :class:`~lfd_ds.errors.DataError` at once, not when the delay lets it through).
    """

    def __init__(self, robot: SimulatedRobot, sensor: SensorFaults | None = None, command_delay: float = 0.0,
                 velocity_lag: float = 0.0):
        for name, v in (("command_delay", command_delay), ("velocity_lag", velocity_lag)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"FaultyRobot.{name}: expected a time >= 0 (s), found {v!r}")
        self.robot = robot
        self.sensor = sensor if sensor is not None else SensorFaults()
        self.command_delay = float(command_delay)
        self.velocity_lag = float(velocity_lag)
        self._delay_ticks = int(round(self.command_delay / robot.dt))
        self._alpha = 1.0 if self.velocity_lag == 0 else -math.expm1(-robot.dt / self.velocity_lag)
        self._inject = None
        self._queue: deque = deque()
        self._y = None

    # -- the protocol --------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        return self.robot.dt

    @property
    def dim(self) -> int:
        return self.robot.dim

    def _faulty(self, obs: Observation) -> Observation:
        if not self.sensor.any:
            return obs
        return dataclasses.replace(obs, wrench=self._inject(obs.wrench, obs.time))

    def reset(self, *, position: npt.ArrayLike | None = None, orientation: npt.ArrayLike | None = None,
              seed: int | None = None) -> Observation:
        obs = self.robot.reset(position=position, orientation=orientation, seed=seed)
        self._inject = self.sensor.injector()
        self._queue.clear()
        self._y = None
        return self._faulty(obs)

    def step(self, twist: npt.ArrayLike) -> Observation:
        try:
            cmd = np.asarray(twist, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise DataError(f"twist: expected numbers, found {type(twist).__name__}") from exc
        if cmd.shape not in ((self.dim,), (6,)) or not np.all(np.isfinite(cmd)):
            raise DataError(f"twist: expected {self.dim} (or 6) finite values, found {cmd.tolist()}")
        self._queue.append(cmd)
        sent = self._queue.popleft() if len(self._queue) > self._delay_ticks else np.zeros_like(cmd)
        if self._y is None or self._y.shape != sent.shape:
            self._y = np.zeros_like(sent)
        self._y = self._y + self._alpha * (sent - self._y)
        return self._faulty(self.robot.step(self._y.copy()))

    def stop(self) -> Observation:
        self._queue.clear()
        self._y = None
        return self._faulty(self.robot.stop())

    def close(self) -> None:
        self.robot.close()

    def __enter__(self) -> FaultyRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def apply_external_force(self, force) -> None:
        self.robot.apply_external_force(force)

    def __getattr__(self, name: str):
        # simulator extras (markers, rendering, timing counters) pass through
        if name == "robot":
            raise AttributeError(name)
        return getattr(self.robot, name)
