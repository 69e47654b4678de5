"""A sim-backed stand-in for ur_rtde: its two interfaces over the PyBullet UR5, for CI.

:class:`UREmulator` holds a :class:`~lfd_ds.robots.ur5.UR5Sim` and offers, as
:attr:`UREmulator.control` and :attr:`UREmulator.receive`, exactly the ur_rtde methods
:class:`~lfd_ds.robots.ur.URRobot` calls (:data:`~lfd_ds.robots.ur.CONTROL_CALLS` and
:data:`~lfd_ds.robots.ur.RECEIVE_CALLS`, plus ur_rtde's ``triggerProtectiveStop``), under the wheel's
names and signatures (a test compares them with the installed wheel's classes). The same
``URRobot`` code then drives a whole session with no robot; :class:`EmulatedUR` is that pair as a
:class:`~lfd_ds.robots.base.SimulatedRobot`, so simulated people can push on the emulated arm.

What it emulates of a UR controller running ur_rtde's control script:

* **speedL** accelerates toward the target twist at the given acceleration, then holds it: the
  script's speed thread runs the *last* target whatever the client does, until ``speedStop``
  (blocking until the arm stands still), a stop of the script, or the watchdog;
* **the watchdog**: after ``setWatchdog(f)``, a period that starts more than ``1 / f`` after the
  last ``kickWatchdog`` stops the script, and the arm decelerates at ``halt_deceleration``;
* **time**: the physics advances one control period at a time, on the robot's clock, whenever
  the client's clock has passed the end of a period. ``waitPeriod`` sleeps the client to the
  period's deadline. With ``clock="virtual"`` (the default, deterministic) the client's compute
  time costs no robot time and a stall is emulated with :meth:`UREmulator.stall`; with
  ``clock="wall"`` the client's wall time between the calls is robot time, so a slow client misses
  deadlines and a stalled one leaves the arm running (the trap the watchdog closes). The
  emulator never sleeps: a period the client ends early ends at once in wall time;
* **the wrench**: ``getActualTCPForce`` is the simulated wrist F/T estimate (base frame, at the
  TCP), plus a constant ``force_offset`` (the CB3's current-based estimate carries one), minus
  what ``zeroFtSensor`` zeroed (e-Series only; a CB3 emulator refuses it);
* **safety**: ``triggerProtectiveStop``, :meth:`~UREmulator.emergency_stop`,
  :meth:`~UREmulator.drop_connection` and :meth:`~UREmulator.wrench_fault`, reported through
  ``getSafetyStatusBits``, ``isProgramRunning``, ``isConnected`` and the wrench. A stop brakes the
  arm at once; the script must be uploaded again (``reuploadScript``) after it is cleared.

What it does not emulate: the arm's own dynamics (the PyBullet model's are used), PolyScope's
safety limits (joint, TCP speed and force limits, safety planes), the dashboard server, the
``time`` argument of ``speedL``, and the point-to-point moves (:meth:`UREmulator.reset_world`
places the arm, as a person in the lab would).
"""

from __future__ import annotations

import datetime
import math
from collections.abc import Callable
from time import perf_counter

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, RobotError
from lfd_ds.interaction.limits import CommandLimits
from lfd_ds.robots.base import Observation
from lfd_ds.robots.kinematics import quat_to_rotvec
from lfd_ds.robots.ur import URRobot
from lfd_ds.robots.ur5 import UR5Sim

__all__ = ["UREmulator", "EmulatedUR", "CLOCKS", "EMULATOR_EXTRAS"]

#: Clocks of the emulator (see the module docstring).
CLOCKS = ("virtual", "wall")
#: The ur_rtde methods the emulator has beyond what URRobot calls (tests use them).
EMULATOR_EXTRAS = {"control": ("triggerProtectiveStop",), "receive": ()}
_EPS = 1e-9


def _seconds(t) -> float:
    return t.total_seconds() if hasattr(t, "total_seconds") else float(t)


def _ramp(current: np.ndarray, target: np.ndarray, step: float) -> np.ndarray:
    """``current`` moved toward ``target`` by at most ``step`` in norm (linear and angular apart)."""
    out = current.copy()
    for part in (slice(0, 3), slice(3, 6)):
        d = target[part] - current[part]
        n = float(np.linalg.norm(d))
        out[part] = target[part] if n <= step else current[part] + d * (step / n)
    return out


class _Control:
    """``RTDEControlInterface``'s methods (names and signatures of ur_rtde 1.6) over a :class:`UREmulator`."""

    def __init__(self, emulator: UREmulator):
        self._e = emulator

    def initPeriod(self) -> datetime.timedelta:
        """The client clock's time now, as ur_rtde's steady-clock ``timedelta``."""
        e = self._e
        e._sync()
        return datetime.timedelta(seconds=e._now())

    def waitPeriod(self, arg0: datetime.timedelta) -> None:
        """Sleep the client until ``arg0`` + the period (at once if that has passed), running the
        physics of the periods that end meanwhile."""
        self._e._wait(_seconds(arg0))

    def speedL(self, xd: list[float], acceleration: float = 0.25, time: float = 0.0) -> bool:
        """Accelerate the tool toward the twist ``xd`` (m/s, rad/s, base frame) and hold it."""
        e = self._e
        e._link("control")
        v = np.asarray(xd, dtype=float).reshape(-1)
        if v.shape != (6,) or not np.all(np.isfinite(v)):
            raise ValueError(f"speedL: expected 6 finite values, found {np.asarray(xd).tolist()}")
        if not (math.isfinite(acceleration) and acceleration > 0):
            raise ValueError(f"speedL: expected an acceleration > 0, found {acceleration!r}")
        if not e._moving_allowed():
            return False
        e._target = v
        e._accel = float(acceleration)
        return True

    def speedStop(self, a: float = 10.0) -> bool:
        """Decelerate to rest at ``a`` (m/s^2); returns when the arm stands still."""
        e = self._e
        e._link("control")
        if not e._moving_allowed():
            return False
        e._target = np.zeros(6)
        e._accel = float(a)
        e._run_until_rest()
        return True

    def setWatchdog(self, min_frequency: float = 10.0) -> bool:
        """Stop the script when it is not kicked at least ``min_frequency`` times a second."""
        e = self._e
        e._link("control")
        if not e._running:
            return False
        e._watchdog = float(min_frequency)
        e._last_kick = e._now()
        return True

    def kickWatchdog(self) -> bool:
        e = self._e
        e._link("control")
        if not e._running:
            return False
        e._last_kick = e._now()
        return True

    def zeroFtSensor(self) -> bool:
        """Subtract the current wrench from later readings (e-Series; a CB3 has no wrist sensor)."""
        e = self._e
        e._link("control")
        if e.series != "e-series" or not e._running:
            return False
        e._ft_zero = e._ft_zero + e._wrench()
        return True

    def getStepTime(self) -> float:
        """The robot's step time: 0.002 s on e-Series, 0.008 s on CB3."""
        return 0.002 if self._e.series == "e-series" else 0.008

    def isConnected(self) -> bool:
        e = self._e
        return e._network and e._control_link

    def isProgramRunning(self) -> bool:
        e = self._e
        e._sync()
        return e._running

    def reuploadScript(self) -> bool:
        """Start the control script again (after a stop is cleared); the watchdog is off then."""
        e = self._e
        e._link("control")
        if e._protective or e._emergency:
            return False
        if not e._running:
            e._running = True
            e._watchdog = None
            e.halt_reason = None
            e._target = np.zeros(6)
        return True

    def stopScript(self) -> None:
        e = self._e
        e._link("control")
        e._halt("stopScript")

    def disconnect(self) -> None:
        self._e._control_link = False

    def triggerProtectiveStop(self) -> bool:
        """A protective stop, as a collision would trigger: the arm brakes, the script stops."""
        e = self._e
        e._link("control")
        e._protective = True
        e._brake("protective stop")
        return True


class _Receive:
    """``RTDEReceiveInterface``'s methods (names and signatures of ur_rtde 1.6) over a :class:`UREmulator`."""

    def __init__(self, emulator: UREmulator):
        self._e = emulator

    def getTimestamp(self) -> float:
        """Robot time of the state (s since the controller started)."""
        e = self._e
        e._sync()
        return e._T

    def getActualTCPPose(self) -> list[float]:
        o = self._e._state()
        return [*o.ee_position.tolist(), *quat_to_rotvec(o.ee_orientation).tolist()]

    def getActualTCPSpeed(self) -> list[float]:
        o = self._e._state()
        return [*o.ee_velocity.tolist(), *o.ee_angular_velocity.tolist()]

    def getActualTCPForce(self) -> list[float]:
        e = self._e
        e._sync()
        w = e._wrench() - e._ft_zero
        if e._fault is not None:
            w = np.asarray(e._fault(e._T, w), dtype=float)
        return w.tolist()

    def getActualQ(self) -> list[float]:
        return self._e._state().joint_positions.tolist()

    def getActualQd(self) -> list[float]:
        return self._e._state().joint_velocities.tolist()

    def getSafetyStatusBits(self) -> int:
        e = self._e
        e._sync()
        if e._emergency:
            return 1 << 6 | 1 << 7
        if e._protective:
            return 1 << 2
        return 1

    def getRobotMode(self) -> int:
        """7 (running), 5 (idle) after an emergency stop."""
        return 5 if self._e._emergency else 7

    def isConnected(self) -> bool:
        e = self._e
        return e._network and e._receive_link

    def disconnect(self) -> None:
        self._e._receive_link = False


class UREmulator:
    """ur_rtde's control and receive interfaces over a simulated UR5 (see the module docstring).

    Parameters
    ----------
    sim : UR5Sim, optional
        The simulated arm (its control period is the loop's); closed with the emulator. Default:
        ``UR5Sim(seed=seed, **sim_options)``.
    seed : int
    series : {"cb3", "e-series"}
        What ``getStepTime`` reports and whether ``zeroFtSensor`` works.
    clock : {"virtual", "wall"}
        Whether the client's compute time is robot time (see the module docstring).
    force_offset : array-like, shape (6,), optional
        Constant offset added to every wrench reading (N, N m).
    halt_deceleration : float
        Deceleration when the script stops (watchdog, ``stopScript``), m/s^2.
    **sim_options
        Passed to :class:`UR5Sim` when ``sim`` is None.

    Attributes
    ----------
    control, receive
        The two interfaces.
    sim : UR5Sim
    halt_reason : str or None
        Why the script stopped last (``"watchdog"``, ``"protective stop"``, ...).
    """

    def __init__(self, sim: UR5Sim | None = None, *, seed: int = 0, series: str = "cb3",
                 clock: str = "virtual", force_offset: npt.ArrayLike | None = None,
                 halt_deceleration: float = 10.0, **sim_options):
        if series not in ("cb3", "e-series"):
            raise ConfigError(f"UREmulator.series: expected 'cb3' or 'e-series', found {series!r}")
        if clock not in CLOCKS:
            raise ConfigError(f"UREmulator.clock: expected one of {CLOCKS}, found {clock!r}")
        offset = np.zeros(6) if force_offset is None else np.asarray(force_offset, dtype=float).reshape(-1)
        if offset.shape != (6,) or not np.all(np.isfinite(offset)):
            raise ConfigError(f"UREmulator.force_offset: expected 6 finite numbers, found {offset.tolist()}")
        if not (math.isfinite(halt_deceleration) and halt_deceleration > 0):
            raise ConfigError(f"UREmulator.halt_deceleration: expected > 0 (m/s^2), found "
                              f"{halt_deceleration!r}")
        self.sim = UR5Sim(seed=seed, **sim_options) if sim is None else sim
        self.series = series
        self.clock = clock
        self._wall = clock == "wall"
        self.dt = float(self.sim.dt)
        self.frequency = 1.0 / self.dt
        self.halt_deceleration = float(halt_deceleration)
        self._offset = offset
        self._ticks = 0
        self._T = 0.0                     # robot time: the physics has run up to here
        self._client = 0.0                # the client's clock at _mark
        self._mark = perf_counter()
        self._target = np.zeros(6)
        self._current = np.zeros(6)
        self._accel = 0.25
        self._running = True
        self._watchdog: float | None = None
        self._last_kick = 0.0
        self.halt_reason: str | None = None
        self._network = self._control_link = self._receive_link = True
        self._protective = self._emergency = False
        self._ft_zero = np.zeros(6)
        self._fault: Callable | None = None
        self._obs: Observation | None = None
        self.control = _Control(self)
        self.receive = _Receive(self)
        self.reset_world()

    # -- the world (not ur_rtde) ---------------------------------------------------------
    def reset_world(self, *, position: npt.ArrayLike | None = None, orientation: npt.ArrayLike | None = None,
                    seed: int | None = None) -> Observation:
        """Place the arm at rest (at ``position``, or home) and clear the forces: what a person in
        the lab does, not the controller. The script, the watchdog and the clocks go on."""
        self._obs = self.sim.reset(position=position, orientation=orientation, seed=seed)
        self._target = np.zeros(6)
        self._current = np.zeros(6)
        return self._obs

    def apply_external_force(self, force) -> None:
        """A force on the tool (N, base frame): see :meth:`UR5Sim.apply_external_force`."""
        self.sim.apply_external_force(force)

    def stall(self, seconds: float) -> None:
        """The client loses ``seconds`` (a stalled Python process); the robot's time runs on."""
        if not (math.isfinite(seconds) and seconds >= 0):
            raise ConfigError(f"stall: expected a time >= 0 (s), found {seconds!r}")
        self._client += float(seconds)

    def emergency_stop(self) -> None:
        """Press the emergency stop: the arm brakes, the script stops."""
        self._emergency = True
        self._brake("emergency stop")

    def clear_stops(self) -> None:
        """Release the emergency stop and unlock a protective stop (the script stays stopped)."""
        self._emergency = self._protective = False

    def drop_connection(self) -> None:
        """The network goes down: ``isConnected()`` is False and commands raise ``RuntimeError``."""
        self._network = False

    def wrench_fault(self, fault: Callable[[float, np.ndarray], npt.ArrayLike] | None) -> None:
        """Corrupt the wrench readings: ``fault(t, wrench) -> wrench`` (robot time t in s); None ends it."""
        self._fault = fault

    @property
    def state(self) -> Observation:
        """The simulated arm's last state, without running any physics (what a simulated person sees)."""
        return self._obs

    @property
    def robot_time(self) -> float:
        """Robot time (s): how far the physics has run."""
        return self._T

    @property
    def commanded_twist(self) -> np.ndarray:
        """The twist the arm executes now (6,), after speedL's ramp."""
        return self._current.copy()

    def close(self) -> None:
        """Close the simulation; safe to call twice."""
        self.sim.close()

    def __enter__(self) -> UREmulator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- the controller's inside -----------------------------------------------------------
    def _now(self) -> float:
        if self._wall:
            return self._client + (perf_counter() - self._mark)
        return self._client

    def _sync(self) -> None:
        """Run the physics of every period that ended on the client's clock."""
        self._run_to(self._now())

    def _run_to(self, t: float) -> None:
        while t >= self._T + self.dt - _EPS:
            self._period()

    def _wait(self, t0: float) -> None:
        self._sync()
        wake = max(t0 + self.dt, self._now())
        self._client = wake
        self._mark = perf_counter()
        self._run_to(wake)

    def _state(self) -> Observation:
        self._sync()
        return self._obs

    def _wrench(self) -> np.ndarray:
        return np.asarray(self._obs.wrench, dtype=float) + self._offset

    def _link(self, which: str) -> None:
        if not (self._network and (self._control_link if which == "control" else self._receive_link)):
            raise RuntimeError(f"RTDE {which} interface: not connected to the robot")
        self._sync()

    def _moving_allowed(self) -> bool:
        return self._running and not (self._protective or self._emergency)

    def _halt(self, why: str) -> None:
        if self._running:
            self._running = False
            self.halt_reason = why
        self._target = np.zeros(6)
        self._accel = self.halt_deceleration

    def _brake(self, why: str) -> None:
        self._halt(why)
        self._current = np.zeros(6)

    def _period(self) -> None:
        """One control period of the robot; the client's wall clock stands still meanwhile."""
        wall = perf_counter()
        if (self._running and self._watchdog is not None
                and self._T - self._last_kick > 1.0 / self._watchdog + _EPS):
            self._halt("watchdog")
        if self._protective or self._emergency:
            self._current = np.zeros(6)
        else:
            self._current = _ramp(self._current, self._target, self._accel * self.dt)
        self._obs = self.sim.step(self._current.copy())
        self._ticks += 1
        self._T = self._ticks * self.dt
        self._mark += perf_counter() - wall

    def _run_until_rest(self) -> None:
        n = int(math.ceil(float(np.max(np.abs(self._current))) / (self._accel * self.dt))) + 2
        for _ in range(n):
            if not np.any(self._current):
                break
            self._period()
        self._client = max(self._now(), self._T)      # the client waited for the stop
        self._mark = perf_counter()


class EmulatedUR:
    """A :class:`~lfd_ds.robots.ur.URRobot` driving a :class:`UREmulator`, with the simulated world's
    forces: a :class:`~lfd_ds.robots.base.SimulatedRobot` whose every motion goes through URRobot.

    Parameters
    ----------
    emulator : UREmulator, optional
        Default ``UREmulator(seed=seed)``; closed with this object.
    limits : CommandLimits, optional
        URRobot's limits.
    seed : int
    **robot_options
        Passed to :class:`URRobot` (``watchdog_hz``, ``miss_streak``, ...).

    Notes
    -----
    :meth:`reset` first places the simulated arm (:meth:`UREmulator.reset_world`: at ``position``,
    or home, reseeded with ``seed``), then runs ``URRobot.reset`` (checks, watchdog, zeroing).
    """

    def __init__(self, emulator: UREmulator | None = None, *, limits: CommandLimits | None = None,
                 seed: int = 0, **robot_options):
        self.emulator = UREmulator(seed=seed) if emulator is None else emulator
        try:
            self.robot = URRobot("emulator", frequency=self.emulator.frequency, control=self.emulator.control,
                                 receive=self.emulator.receive, limits=limits, **robot_options)
        except BaseException:
            self.emulator.close()
            raise

    @property
    def dt(self) -> float:
        return self.robot.dt

    @property
    def dim(self) -> int:
        return 3

    @property
    def status(self):
        return self.robot.status

    @property
    def fault(self) -> str | None:
        return self.robot.fault

    @property
    def loop_stats(self) -> dict:
        return self.robot.loop_stats

    def reset(self, *, position: npt.ArrayLike | None = None, orientation: npt.ArrayLike | None = None,
              seed: int | None = None) -> Observation:
        if self.robot.closed:
            raise RobotError("EmulatedUR: closed", "stopped")
        self.emulator.reset_world(position=position, orientation=orientation, seed=seed)
        return self.robot.reset(position=position, orientation=orientation)

    def step(self, twist: npt.ArrayLike) -> Observation:
        return self.robot.step(twist)

    def stop(self) -> Observation:
        return self.robot.stop()

    def zero_sensor(self) -> Observation:
        return self.robot.zero_sensor()

    def apply_external_force(self, force) -> None:
        self.emulator.apply_external_force(force)

    def close(self) -> None:
        """Close the robot (it stops the arm), then the emulator; safe to call twice."""
        self.robot.close()
        self.emulator.close()

    def __enter__(self) -> EmulatedUR:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
