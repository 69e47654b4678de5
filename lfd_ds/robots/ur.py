"""A real UR arm behind the :class:`~lfd_ds.robots.base.Robot` protocol, over ur_rtde.

:class:`URRobot` drives a Universal Robots arm (CB3 or e-Series) with Cartesian velocity
commands through ur_rtde's ``RTDEControlInterface`` and ``RTDEReceiveInterface`` (PyPI
``ur-rtde``, SDU Robotics; the extra ``lfd-ds[ur]``). The same controller and the same models as
on the simulated UR5 then run on the arm. What it does with the two interfaces:

* **The periodic loop.** Each :meth:`URRobot.step` kicks the watchdog, sends the bounded twist
  with ``speedL(xd, acceleration, time)``, waits for the end of the period with
  ``waitPeriod(t0)`` and starts the next one with ``t0 = initPeriod()``, then reads the state.
  The period runs from one ``initPeriod`` to the next, so it covers the caller's own work (the
  controller) as well: that is ur_rtde's ``t0 = initPeriod(); speedL(...); waitPeriod(t0)``
  loop with the reading at its top.
* **The watchdog.** ur_rtde's control script keeps executing the *last* ``speedl`` target when
  the Python side stalls. ``setWatchdog(watchdog_hz)`` is armed at every :meth:`~URRobot.reset`,
  before the first command, and ``kickWatchdog()`` is called every cycle: a client that stalls
  for longer than ``1 / watchdog_hz`` (40 ms by default) has the script stop the arm. Between
  :meth:`~URRobot.reset` and :meth:`~URRobot.step`, and between two steps, no more than that
  may pass.
* **Zeroing.** :meth:`~URRobot.reset` holds the arm still until it is at rest, then zeroes the
  wrench: on an e-Series with the built-in wrist sensor with ``zeroFtSensor()``, on a CB3 (whose
  TCP wrench is estimated from the joint currents) or with an external sensor by averaging the
  reading at rest over ``zero_time`` and subtracting it (a software offset). A reading that
  varies by more than ``zero_tolerance`` meanwhile means someone touched the tool: the reset
  fails. The session's controller then runs its own start-up zeroing and online offset
  estimate on top (:mod:`lfd_ds.interaction.bias`); :meth:`~URRobot.zero_sensor` re-zeroes at
  rest between episodes (the kinesthetic recorder does so before every demonstration).
* **Limits.** Every command goes through :func:`~lfd_ds.interaction.limits.limit_command` with
  the :class:`~lfd_ds.interaction.limits.CommandLimits` given (speed, acceleration per tick and
  the workspace box, the task files' values in a session), and its angular part is clamped to
  ``max_angular_speed``; ``speedL``'s own ramp uses the same acceleration.
* **Safety stops.** After every period the state is checked. A protective or safeguard stop, an
  emergency stop, a lost connection (or an interface call that fails), a control script that
  stopped running (its watchdog, a stop on the pendant), a wrench that is non-finite or out of
  range (``|F| > max_force`` or ``|M| > max_torque``) for longer than ``wrench_fault_time``, a
  streak of ``miss_streak`` missed deadlines, a state whose timestamp stops advancing for
  ``stale_periods`` periods, or a TCP more than ``workspace_margin`` outside the
  workspace box: each calls ``speedStop(stop_deceleration)`` at once, sets
  :attr:`~URRobot.status` and :attr:`~URRobot.fault` (a clear message), returns the observation
  with that status, and every later :meth:`~URRobot.step` raises
  :class:`~lfd_ds.errors.RobotError` with the message.
* **Timing.** The measured periods (from the times ``initPeriod`` returns) give the deadline
  misses (a period longer than ``dt + deadline_tolerance``) and the loop jitter (period minus
  ``dt``); :attr:`~URRobot.loop_stats` reports them for the episode since the last reset, and a
  session's metrics carry them (``robot_loop``).
* ``close()`` always stops the arm (``speedStop``, ``stopScript``, ``disconnect``), is idempotent
  and runs at interpreter exit if nobody called it; :class:`URRobot` is a context manager.

``control`` and ``receive`` accept any objects with ur_rtde's methods (:data:`CONTROL_CALLS`,
:data:`RECEIVE_CALLS`): autospec fakes of the wheel's classes in the tests, or the sim-backed
:class:`~lfd_ds.robots.ur_emulator.UREmulator`.

Frames and units: base frame, m, m/s, rad, N, N m. ``getActualTCPForce`` is the wrench at the TCP
in base-frame orientation (payload-compensated when the payload is set); its sign is taken as
the force *on* the tool, as the simulated sensor reports it (a push toward +x reads +x): check it
with a push before the first session (the README's checklist).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import weakref
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from lfd_ds._checks import positive
from lfd_ds.errors import ConfigError, DataError, RobotError
from lfd_ds.interaction.limits import CommandLimits, limit_command
from lfd_ds.robots.base import Observation, RobotStatus
from lfd_ds.robots.kinematics import rotation_error, rotvec_to_quat
from lfd_ds.robots.ur_connect import connect
from lfd_ds.robots.ur_safety import ROBOT_MODES, SAFETY_BITS, LoopTiming, safety_problem

__all__ = ["URRobot", "CONTROL_CALLS", "RECEIVE_CALLS", "DEFAULT_LIMITS"]

#: The ``RTDEControlInterface`` methods :class:`URRobot` calls (the emulator offers exactly these).
CONTROL_CALLS = ("setWatchdog", "kickWatchdog", "initPeriod", "waitPeriod", "speedL", "speedStop",
                 "zeroFtSensor", "getStepTime", "isConnected", "isProgramRunning", "reuploadScript",
                 "stopScript", "disconnect")
#: The ``RTDEReceiveInterface`` methods :class:`URRobot` calls.
RECEIVE_CALLS = ("getTimestamp", "getActualTCPPose", "getActualTCPSpeed", "getActualTCPForce", "getActualQ",
                 "getActualQd", "getSafetyStatusBits", "getRobotMode", "isConnected", "disconnect")

#: Limits when none are given: reduced speed, no workspace box.
DEFAULT_LIMITS = CommandLimits(max_speed=0.25, max_acceleration=1.0)
#: ``speedL``'s acceleration when the limits have none (m/s^2).
DEFAULT_ACCELERATION = 1.0
#: Below these the arm is at rest (m/s, rad/s).
REST_SPEED = 0.005
REST_ANGULAR_SPEED = 0.02
#: The arm must be at rest this long before zeroing (s), and gets this long to come to rest.
SETTLE_TIME = 0.1
SETTLE_TIMEOUT = 2.0
#: Gains (1/s) and tolerances (m, rad) of the slow move to a start pose.
APPROACH_GAIN = 2.0
APPROACH_TOLERANCE = 5e-4
APPROACH_ANGLE_TOLERANCE = 0.01
APPROACH_ANGULAR_SPEED = 0.2
#: Step time (s) at or below which the controller is an e-Series (500 Hz; CB3: 125 Hz).
E_SERIES_STEP = 0.004


def _one_line(text) -> str:
    return " ".join(str(text).split())


def _seconds(t) -> float:
    """Seconds of what ``initPeriod`` returns (a ``datetime.timedelta`` from the steady clock)."""
    return t.total_seconds() if hasattr(t, "total_seconds") else float(t)


def _positive(name: str, value, *, allow_zero: bool = False) -> float:
    return positive(f"URRobot.{name}", value, allow_zero=allow_zero)


def _shutdown(control, receive, deceleration: float, errors: list[str]) -> None:
    """Stop the arm, end the control script and disconnect; never raises (``close`` and exit)."""
    calls = (("speedStop", lambda: control.speedStop(deceleration)), ("stopScript", control.stopScript),
             ("control disconnect", control.disconnect), ("receive disconnect", receive.disconnect))
    for what, call in calls:
        try:
            call()
        except Exception as exc:  # noqa: BLE001 - closing must reach every step, whatever failed
            errors.append(f"{what}: {_one_line(exc)}")


class URRobot:
    """A UR arm (CB3 or e-Series) velocity-controlled over ur_rtde (see the module docstring).

    Parameters
    ----------
    host : str
        The robot's address (or a label when ``control`` and ``receive`` are given).
    frequency : float, optional
        Loop rate (Hz). None: the robot's own rate (``getStepTime()``: 125 Hz on CB3, 500 Hz on
        e-Series). With injected interfaces, the rate they run at.
    control, receive : objects with ur_rtde's interface, optional
        Injected ``RTDEControlInterface`` / ``RTDEReceiveInterface`` (tests, the emulator); the
        real ones are made from ``host`` otherwise (both or neither).
    wrench_source : "tcp" or callable
        ``"tcp"``: ``getActualTCPForce()`` (e-Series: the wrist sensor; CB3: the joint-current
        estimate). A callable ``() -> (6,)``: an external sensor's driver (a Robotiq FT 300), force
        (N) and moment (N m) at the TCP in the base frame; its failures count as invalid samples.
    limits : CommandLimits, optional
        Speed, acceleration and workspace limits of every command (default
        :data:`DEFAULT_LIMITS`: 0.25 m/s, 1 m/s^2, no box).
    series : {"cb3", "e-series"}, optional
        Default: from the robot's step time.
    max_angular_speed : float
        Clamp of the commanded angular velocity (rad/s).
    watchdog_hz : float
        ``setWatchdog`` minimum frequency (Hz): the script stops the arm after ``1 / watchdog_hz``
        without a kick.
    stop_deceleration : float
        ``speedStop`` deceleration of the safety stops, :meth:`stop` and :meth:`close` (m/s^2).
    max_force, max_torque : float
        Range of a valid wrench reading (N, N m).
    wrench_fault_time : float
        A non-finite or out-of-range wrench for longer than this stops the arm (s).
    deadline_tolerance : float, optional
        A period longer than ``dt`` plus this missed its deadline (s); default ``dt / 4``.
    miss_streak : int
        This many missed deadlines in a row stop the arm.
    stale_periods : int
        This many control periods in a row whose state carries no newer robot timestamp (the
        receive side stopped updating while the connection looks alive) stop the arm: the
        controller would otherwise act on an old position and wrench.
    workspace_margin : float
        The TCP more than this outside the workspace box stops the arm (m).
    approach_speed : float
        Speed of the move to a start pose in :meth:`reset` (m/s).
    zero_time, zero_tolerance : float
        Zeroing window (s) and the largest standard deviation of a force axis in it (N).
    speed_time : float
        ``speedL``'s ``time`` argument (s); 0, ur_rtde's default, holds the target until the next
        command (the watchdog guards a stall).

    Attributes
    ----------
    dt : float
        Control period (s).
    dim : int
        3.
    status : RobotStatus
    fault : str or None
        The message of the last safety stop.
    close_errors : list of str
        What failed while closing (the arm was still told to stop first).
    """

    dim = 3

    def __init__(self, host: str, *, frequency: float | None = None, control=None, receive=None,
                 wrench_source: str | Callable[[], npt.ArrayLike] = "tcp",
                 limits: CommandLimits | None = None, series: str | None = None,
                 max_angular_speed: float = 0.5, watchdog_hz: float = 25.0, stop_deceleration: float = 4.0,
                 max_force: float = 300.0, max_torque: float = 30.0, wrench_fault_time: float = 0.1,
                 deadline_tolerance: float | None = None, miss_streak: int = 5, stale_periods: int = 3,
                 workspace_margin: float = 0.02,
                 approach_speed: float = 0.05, zero_time: float = 0.3, zero_tolerance: float = 3.0,
                 speed_time: float = 0.0):
        self.host = str(host)
        if frequency is not None:
            frequency = _positive("frequency", frequency)
        self.limits = DEFAULT_LIMITS if limits is None else limits
        if not isinstance(self.limits, CommandLimits):
            raise ConfigError(f"URRobot.limits: expected CommandLimits, found {type(limits).__name__}")
        if self.limits.workspace is not None and len(self.limits.workspace[0]) != 3:
            raise ConfigError(f"URRobot.limits.workspace: expected a 3-D box, found {self.limits.workspace}")
        if not (wrench_source == "tcp" or callable(wrench_source)):
            raise ConfigError(f"URRobot.wrench_source: expected 'tcp' or a callable returning 6 numbers, "
                              f"found {wrench_source!r}")
        if series not in (None, "cb3", "e-series"):
            raise ConfigError(f"URRobot.series: expected None, 'cb3' or 'e-series', found {series!r}")
        if not (isinstance(miss_streak, int) and miss_streak >= 1):
            raise ConfigError(f"URRobot.miss_streak: expected an integer >= 1, found {miss_streak!r}")
        self.max_angular_speed = _positive("max_angular_speed", max_angular_speed)
        self.watchdog_hz = _positive("watchdog_hz", watchdog_hz)
        self.stop_deceleration = _positive("stop_deceleration", stop_deceleration)
        self.max_force = _positive("max_force", max_force)
        self.max_torque = _positive("max_torque", max_torque)
        self.wrench_fault_time = _positive("wrench_fault_time", wrench_fault_time, allow_zero=True)
        self.miss_streak = miss_streak
        if not (isinstance(stale_periods, int) and stale_periods >= 1):
            raise ConfigError(f"URRobot.stale_periods: expected an integer >= 1, found {stale_periods!r}")
        self.stale_periods = stale_periods
        self._stamp: float | None = None
        self._stale = 0
        self.workspace_margin = _positive("workspace_margin", workspace_margin, allow_zero=True)
        self.approach_speed = _positive("approach_speed", approach_speed)
        self.zero_time = _positive("zero_time", zero_time)
        self.zero_tolerance = _positive("zero_tolerance", zero_tolerance)
        self.speed_time = _positive("speed_time", speed_time, allow_zero=True)
        if (control is None) != (receive is None):
            raise ConfigError("URRobot: expected both control and receive interfaces, or neither")
        if control is None:
            control, receive = connect(self.host, frequency)
        self._c, self._r = control, receive
        self.close_errors: list[str] = []
        self._closed = False
        self._ready = False
        self.status = RobotStatus.STOPPED
        self.fault: str | None = None
        self._finalizer = weakref.finalize(self, _shutdown, control, receive, self.stop_deceleration,
                                           self.close_errors)
        try:
            step = float(control.getStepTime())
        except RuntimeError as exc:
            self.close()
            raise RobotError(f"ur:{self.host}: getStepTime failed ({_one_line(exc)})",
                             RobotStatus.DISCONNECTED.value) from exc
        if series is None:
            if not (math.isfinite(step) and step > 0):
                self.close()
                raise RobotError(f"ur:{self.host}: expected a positive robot step time, found {step!r} s; "
                                 f"give series='cb3' or 'e-series'")
            series = "e-series" if step <= E_SERIES_STEP else "cb3"
        self.series = series
        self.step_time = step
        self.dt = 1.0 / frequency if frequency is not None else step
        if not (math.isfinite(self.dt) and self.dt > 0):
            self.close()
            raise RobotError(f"ur:{self.host}: expected a positive control period, found {self.dt!r} s")
        self.wrench_source = wrench_source
        self._robot_zero = series == "e-series" and wrench_source == "tcp"
        tol = (0.25 * self.dt if deadline_tolerance is None
               else _positive("deadline_tolerance", deadline_tolerance))
        self.timing = LoopTiming(self.dt, tol)
        self._acceleration = (self.limits.max_acceleration if self.limits.max_acceleration is not None
                              else DEFAULT_ACCELERATION)
        self._offset = np.zeros(6)
        self._raw = np.zeros(6)
        self._prev = [0.0, 0.0, 0.0]
        self._last: Observation | None = None
        self._t0 = None
        self._t0_s = 0.0
        self._t_origin = 0.0
        self._bad_wrench = 0.0

    # -- the protocol ----------------------------------------------------------------------
    def reset(self, *, position: npt.ArrayLike | None = None, orientation: npt.ArrayLike | None = None,
              seed: int | None = None) -> Observation:
        """Start an episode: check the robot, arm the watchdog, move to ``position`` if given, zero.

        Parameters
        ----------
        position : array-like, shape (3,), optional
            TCP start (m, base frame), inside the workspace box; reached with a slow straight move
            at ``approach_speed`` through the same bounded loop. None: the arm stays where it is.
        orientation : array-like, shape (4,), optional
            TCP orientation (x, y, z, w) to turn to with ``position``; None keeps the current one.
        seed : int, optional
            Ignored: a real arm has nothing to seed.

        Returns
        -------
        Observation
            At time 0, at rest, with the zeroed wrench.

        Raises
        ------
        RobotError
            If the robot is not ready (a stop, a fault, no connection), the TCP is outside the
            workspace box, the start is not reached, the arm does not come to rest or someone
            touches the tool while zeroing. The arm is stopped first.
        """
        self._check_open()
        target = None if position is None else self._start_position(position)
        quat = None
        if orientation is not None:
            quat = np.asarray(orientation, dtype=float).reshape(-1)
            if quat.shape != (4,) or not np.all(np.isfinite(quat)) or not np.linalg.norm(quat) > 0:
                raise DataError(f"orientation: expected a quaternion (x, y, z, w), found {quat.tolist()}")
            quat = quat / np.linalg.norm(quat)
        self._start()                  # also refuses a TCP outside the workspace box
        if target is not None:
            self._approach(target, quat)
        obs = self._zero()
        self.timing.reset()
        return obs

    def step(self, twist: npt.ArrayLike) -> Observation:
        """Command a TCP twist (m/s, and rad/s for six entries) for one control period.

        Raises
        ------
        DataError
            If the twist is not 3 or 6 finite numbers (nothing is sent).
        RobotError
            If the robot is closed, stopped, faulted or not reset yet.
        """
        self._check_open()
        try:
            cmd = np.asarray(twist, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise DataError(f"twist: expected 3 or 6 numbers, found {type(twist).__name__}") from exc
        if cmd.shape not in ((3,), (6,)) or not np.all(np.isfinite(cmd)):
            raise DataError(f"twist: expected 3 or 6 finite values, found {cmd.tolist()}; nothing was sent")
        self._check_ready()
        w = cmd[3:].tolist() if cmd.shape == (6,) else (0.0, 0.0, 0.0)
        return self._cycle(*self._bounded(cmd[:3].tolist(), w))

    def stop(self) -> Observation:
        """``speedStop`` now and report :data:`~RobotStatus.STOPPED` (a fault status stays);
        :meth:`step` then needs a new :meth:`reset`."""
        self._check_open()
        self._ready = False
        self._prev = [0.0, 0.0, 0.0]
        try:
            self._c.speedStop(self.stop_deceleration)
        except RuntimeError as exc:
            return self._halt(RobotStatus.DISCONNECTED, f"speedStop failed ({_one_line(exc)})")
        obs = self._observe(0.0)
        if self.status in (RobotStatus.OK, RobotStatus.STOPPED):
            self.status = RobotStatus.STOPPED
        return dataclasses.replace(obs, status=self.status)

    def close(self) -> None:
        """Stop the arm (``speedStop``), end the control script and disconnect; safe to call twice."""
        if self._closed:
            return
        self._closed = True
        self._ready = False
        if self.status is RobotStatus.OK:
            self.status = RobotStatus.STOPPED
        self._finalizer()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> URRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- more than the protocol ----------------------------------------------------------
    def zero_sensor(self) -> Observation:
        """Re-zero the wrench at rest (as :meth:`reset` does, without moving); the episode goes on.

        Raises
        ------
        RobotError
            If the arm does not come to rest or the reading varies while zeroing.
        """
        self._check_open()
        self._check_ready()
        return self._zero()

    @property
    def loop_stats(self) -> dict:
        """Deadline misses and jitter of the loop since the last reset
        (:meth:`~lfd_ds.robots.ur_safety.LoopTiming.as_dict`),
        with the rates."""
        return {**self.timing.as_dict(), "frequency_hz": round(1.0 / self.dt, 6), "series": self.series,
                "watchdog_hz": self.watchdog_hz}

    @property
    def offset(self) -> np.ndarray:
        """The software wrench offset subtracted from every reading (6,), N and N m."""
        return self._offset.copy()

    def state_report(self) -> dict:
        """Read everything a dry run checks, without commanding anything (no watchdog either).

        Returns
        -------
        dict
            ``connected``, ``safety`` (set bits), ``robot_mode``, ``program_running``, the TCP pose,
            speed and raw wrench, ``inside_workspace`` and ``problems``: what would stop
            :meth:`reset` (empty when the arm is ready).
        """
        self._check_open()
        c, r = self._c, self._r
        problems: list[str] = []
        try:
            connected = bool(r.isConnected()) and bool(c.isConnected())
            bits = int(r.getSafetyStatusBits())
            mode = int(r.getRobotMode())
            running = bool(c.isProgramRunning())
            pose = np.asarray(r.getActualTCPPose(), dtype=float)
            speed = np.asarray(r.getActualTCPSpeed(), dtype=float)
            wrench = self._read_wrench()
        except RuntimeError as exc:
            raise RobotError(f"ur:{self.host}: reading the state failed ({_one_line(exc)})",
                             RobotStatus.DISCONNECTED.value) from exc
        if not connected:
            problems.append("the RTDE connection is down")
        found = safety_problem(bits)
        if found is not None:
            problems.append(found[1])
        if mode != 7:
            problems.append(f"robot mode is {ROBOT_MODES.get(mode, mode)!r}, expected 'running' (power on "
                            f"and release the brakes)")
        if not running:
            problems.append("the control script is not running")
        if not np.all(np.isfinite(wrench)) or np.linalg.norm(wrench[:3]) > self.max_force:
            problems.append(f"the wrench reading {np.round(wrench, 2).tolist()} is invalid or out of range")
        inside = None
        if self.limits.workspace is not None and pose.shape == (6,):
            inside = self._inside(pose[:3], 0.0)
            if not inside:
                problems.append(f"the TCP {np.round(pose[:3], 4).tolist()} m is outside the workspace box "
                                f"{list(self.limits.workspace[0])}..{list(self.limits.workspace[1])}")
        return {"host": self.host, "series": self.series, "step_time_s": self.step_time,
                "frequency_hz": 1.0 / self.dt, "connected": connected,
                "safety": [SAFETY_BITS[i] for i in range(len(SAFETY_BITS)) if bits >> i & 1],
                "robot_mode": ROBOT_MODES.get(mode, str(mode)), "program_running": running,
                "tcp_position_m": pose[:3].tolist(), "tcp_rotation_vector_rad": pose[3:].tolist(),
                "tcp_speed": speed.tolist(), "wrench": wrench.tolist(), "inside_workspace": inside,
                "problems": problems}

    def __repr__(self) -> str:
        return (f"URRobot({self.host!r}, series={self.series!r}, dt={self.dt}, status={self.status.value!r}, "
                f"limits={self.limits})")

    # -- the loop ------------------------------------------------------------------------
    def _check_open(self) -> None:
        if self._closed:
            raise RobotError(f"URRobot {self.host}: closed", RobotStatus.STOPPED.value)

    def _check_ready(self) -> None:
        if self.status is not RobotStatus.OK or not self._ready:
            if self.fault is not None:
                raise RobotError(self.fault, self.status.value)
            raise RobotError(f"URRobot {self.host}: the robot is {self.status.value}; reset() before "
                             f"commanding it", self.status.value)

    def _start(self) -> None:
        """Check that the robot can move, (re)start the control script, arm the watchdog, start
        the loop's clock and read the state."""
        c, r = self._c, self._r
        self._ready = False
        try:
            if not (r.isConnected() and c.isConnected()):
                raise RobotError(f"ur:{self.host}: the RTDE connection is down; expected a connected robot",
                                 RobotStatus.DISCONNECTED.value)
            found = safety_problem(r.getSafetyStatusBits())
            if found is not None:
                raise RobotError(f"ur:{self.host}: cannot start: {found[1]}; clear it on the teach pendant",
                                 found[0].value)
            if not c.isProgramRunning() and not c.reuploadScript():
                raise RobotError(f"ur:{self.host}: the control script is not running and could not be "
                                 f"uploaded again", RobotStatus.FAULT.value)
            c.setWatchdog(self.watchdog_hz)          # before the first command
            self._t0 = c.initPeriod()
        except RuntimeError as exc:
            raise RobotError(f"ur:{self.host}: starting failed ({_one_line(exc)})",
                             RobotStatus.DISCONNECTED.value) from exc
        self._t0_s = _seconds(self._t0)
        self.status = RobotStatus.OK
        self.fault = None
        self._prev = [0.0, 0.0, 0.0]
        self._bad_wrench = 0.0
        self._stamp, self._stale = None, 0
        self.timing.reset()
        obs = self._observe(0.0)
        if not obs.ok:
            raise RobotError(self.fault, self.status.value)
        self._ready = True

    def _bounded(self, v, w) -> tuple[list[float], list[float]]:
        """The twist after the limits: linear part by :func:`limit_command`, angular part clamped."""
        x = None if self._last is None else self._last.ee_position.tolist()
        lin = limit_command(v, self._prev, x, self.limits, self.dt)
        self._prev = lin
        w = [float(a) for a in w]
        n = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
        if n > self.max_angular_speed:
            k = self.max_angular_speed / n
            w = [a * k for a in w]
        return lin, w

    def _cycle(self, v: list[float], w: list[float]) -> Observation:
        """One period: kick, speedL, wait for the period's end, start the next, read and check."""
        c = self._c
        try:
            c.kickWatchdog()
            sent = c.speedL([v[0], v[1], v[2], w[0], w[1], w[2]], self._acceleration, self.speed_time)
            c.waitPeriod(self._t0)
            t0 = c.initPeriod()
        except RuntimeError as exc:
            return self._halt(RobotStatus.DISCONNECTED, f"the control interface failed ({_one_line(exc)})")
        now = _seconds(t0)
        period = now - self._t0_s
        self._t0, self._t0_s = t0, now
        self.timing.add(period)
        obs = self._observe(period)
        if not obs.ok:
            return obs
        if not sent:
            return self._halt(RobotStatus.FAULT, "the controller refused speedL (is the control script "
                                                 "running?)")
        if self.timing.streak >= self.miss_streak:
            return self._halt(RobotStatus.FAULT, f"{self.timing.streak} control periods in a row missed "
                                                 f"their deadline of {1000 * self.dt:.3g} ms + "
                                                 f"{1000 * self.timing.tolerance:.3g} ms (the last took "
                                                 f"{1000 * period:.3g} ms)")
        return obs

    def _read_wrench(self) -> np.ndarray:
        if self.wrench_source == "tcp":
            raw = self._r.getActualTCPForce()
        else:
            try:
                raw = self.wrench_source()
            except (RuntimeError, OSError, ValueError, TypeError):
                return np.full(6, math.nan)
        try:
            arr = np.asarray(raw, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            return np.full(6, math.nan)
        return arr if arr.shape == (6,) else np.full(6, math.nan)

    def _observe(self, period: float) -> Observation:
        """Read the state, build the observation and apply the safety checks (stopping on a fault)."""
        c, r = self._c, self._r
        try:
            linked = bool(r.isConnected()) and bool(c.isConnected())
            bits = int(r.getSafetyStatusBits())
            running = bool(c.isProgramRunning())
            stamp = float(r.getTimestamp())
            pose = [float(a) for a in r.getActualTCPPose()]
            speed = [float(a) for a in r.getActualTCPSpeed()]
            raw = self._read_wrench()
            q = np.asarray(r.getActualQ(), dtype=float)
            qd = np.asarray(r.getActualQd(), dtype=float)
        except (TypeError, ValueError) as exc:
            return self._halt(RobotStatus.FAULT, f"the robot reported a malformed state ({_one_line(exc)})")
        except RuntimeError as exc:
            return self._halt(RobotStatus.DISCONNECTED, f"reading the robot state failed ({_one_line(exc)})")
        if not linked:
            return self._halt(RobotStatus.DISCONNECTED, "the RTDE connection to the robot was lost")
        if len(pose) != 6 or len(speed) != 6 or not all(math.isfinite(a) for a in (*pose, *speed)):
            return self._halt(RobotStatus.FAULT, f"the robot reported an invalid TCP pose {pose} or speed "
                                                 f"{speed}")
        if period > 0.0 and self._stamp is not None and not stamp > self._stamp:
            self._stale += 1
            if self._stale >= self.stale_periods:
                return self._halt(RobotStatus.FAULT, f"the robot state stopped updating: its timestamp "
                                                     f"stayed at {stamp:.3f} s for {self._stale} control "
                                                     f"periods (RTDE receive stalled?)")
        elif period > 0.0:
            self._stale = 0
        self._stamp = stamp if self._stamp is None else max(self._stamp, stamp)
        self._raw = raw
        wrench = raw - self._offset
        self._last = Observation(
            time=stamp - self._t_origin, joint_positions=q, joint_velocities=qd,
            ee_position=np.array(pose[:3]), ee_velocity=np.array(speed[:3]),
            ee_orientation=rotvec_to_quat(pose[3:]),
            ee_angular_velocity=np.array(speed[3:]), wrench=wrench, status=RobotStatus.OK)
        found = safety_problem(bits)
        if found is not None:
            return self._halt(*found)
        if not running:
            return self._halt(RobotStatus.FAULT, "the control script stopped running (its watchdog, or a "
                                                 "stop from the teach pendant)")
        fx, fy, fz, mx, my, mz = wrench.tolist()
        bad = not (fx * fx + fy * fy + fz * fz <= self.max_force ** 2
                   and mx * mx + my * my + mz * mz <= self.max_torque ** 2)   # NaN compares False
        self._bad_wrench = self._bad_wrench + period if bad else 0.0
        if bad and self._bad_wrench > self.wrench_fault_time:
            return self._halt(RobotStatus.FAULT, f"the wrench reading was non-finite or out of range (|F| "
                                                 f"<= {self.max_force:g} N, |M| <= {self.max_torque:g} N m) "
                                                 f"for {self._bad_wrench:.3f} s, longer than "
                                                 f"{self.wrench_fault_time:g} s (last "
                                                 f"{np.round(wrench, 1).tolist()})")
        if self.limits.workspace is not None and not self._inside(pose, self.workspace_margin):
            return self._halt(RobotStatus.FAULT, f"the TCP {[round(a, 4) for a in pose[:3]]} m left the "
                                                 f"workspace box {list(self.limits.workspace[0])}.."
                                                 f"{list(self.limits.workspace[1])} by more than "
                                                 f"{self.workspace_margin:g} m")
        return self._last

    def _halt(self, status: RobotStatus, reason: str) -> Observation:
        """The safety stop: ``speedStop`` at once, then the status and the message."""
        self._ready = False
        self.status = status
        self.fault = f"URRobot {self.host}: safety stop ({status.value}): {reason}"
        with contextlib.suppress(RuntimeError):   # no connection: the watchdog stops the arm
            self._c.speedStop(self.stop_deceleration)
        if self._last is None:
            raise RobotError(self.fault, status.value)
        self._last = dataclasses.replace(self._last, status=status)
        return self._last

    def _inside(self, x, margin: float) -> bool:
        lo, hi = self.limits.workspace
        return all(lo[i] - margin <= x[i] <= hi[i] + margin for i in range(3))

    def _require_ok(self, obs: Observation) -> None:
        if not obs.ok:
            raise RobotError(self.fault, self.status.value)

    # -- reset's motions -----------------------------------------------------------------
    def _start_position(self, position) -> np.ndarray:
        try:
            x = np.asarray(position, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise DataError(f"position: expected 3 numbers, found {type(position).__name__}") from exc
        if x.shape != (3,) or not np.all(np.isfinite(x)):
            raise DataError(f"position: expected 3 finite values (m), found {x.tolist()}")
        if self.limits.workspace is not None and not self._inside(x, 0.0):
            raise ConfigError(f"start position {x.tolist()} m: expected a point inside the workspace box "
                              f"{list(self.limits.workspace[0])}..{list(self.limits.workspace[1])}")
        return x

    def _approach(self, target: np.ndarray, quat: np.ndarray | None) -> None:
        speed = min(self.approach_speed, self.limits.max_speed)
        dist = float(np.linalg.norm(target - self._last.ee_position))
        for _ in range(int(math.ceil((dist / speed + 5.0) / self.dt))):
            obs = self._last
            e = target - obs.ee_position
            w = np.zeros(3)
            if quat is not None:
                w = APPROACH_GAIN * rotation_error(quat, obs.ee_orientation)
            close = float(np.linalg.norm(e)) < APPROACH_TOLERANCE and float(np.linalg.norm(w)) < \
                APPROACH_GAIN * APPROACH_ANGLE_TOLERANCE
            if close and float(np.linalg.norm(obs.ee_velocity)) < REST_SPEED:
                return
            v = APPROACH_GAIN * e
            n = float(np.linalg.norm(v))
            if n > speed:
                v *= speed / n
            nw = float(np.linalg.norm(w))
            if nw > APPROACH_ANGULAR_SPEED:
                w *= APPROACH_ANGULAR_SPEED / nw
            self._require_ok(self._cycle(*self._bounded(v.tolist(), w.tolist())))
        self._halt(RobotStatus.FAULT, f"did not reach the start {target.tolist()} m (at "
                                      f"{np.round(self._last.ee_position, 4).tolist()} m)")
        raise RobotError(self.fault, self.status.value)

    def _hold(self) -> Observation:
        obs = self._cycle(*self._bounded([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]))
        self._require_ok(obs)
        return obs

    def _zero(self) -> Observation:
        """Hold still until at rest, zero (``zeroFtSensor`` and/or the software offset), restart the clock."""
        calm, need = 0, max(1, int(round(SETTLE_TIME / self.dt)))
        for _ in range(int(round(SETTLE_TIMEOUT / self.dt))):
            obs = self._hold()
            at_rest = (float(np.linalg.norm(obs.ee_velocity)) < REST_SPEED
                       and float(np.linalg.norm(obs.ee_angular_velocity)) < REST_ANGULAR_SPEED)
            calm = calm + 1 if at_rest else 0
            if calm >= need:
                break
        else:
            self._halt(RobotStatus.FAULT, f"the arm did not come to rest within {SETTLE_TIMEOUT:g} s for "
                                          f"zeroing")
            raise RobotError(self.fault, self.status.value)
        if self._robot_zero:
            try:
                zeroed = self._c.zeroFtSensor()
            except RuntimeError as exc:
                self._halt(RobotStatus.DISCONNECTED, f"zeroFtSensor failed ({_one_line(exc)})")
                raise RobotError(self.fault, self.status.value) from exc
            if not zeroed:
                self._halt(RobotStatus.FAULT, "the controller refused zeroFtSensor")
                raise RobotError(self.fault, self.status.value)
            self._hold()                              # it applies from the next sample on
        samples = []
        for _ in range(max(2, int(round(self.zero_time / self.dt)))):
            self._hold()
            samples.append(self._raw)
        S = np.array(samples)
        if not np.all(np.isfinite(S)):
            self._halt(RobotStatus.FAULT, "zeroing: the wrench reading was not finite")
            raise RobotError(self.fault, self.status.value)
        spread = float(S[:, :3].std(axis=0).max())
        if spread > self.zero_tolerance:
            self._halt(RobotStatus.FAULT, f"zeroing: the force varied by {spread:.2f} N (standard "
                                          f"deviation) while the arm was held still, expected at most "
                                          f"{self.zero_tolerance:g} N: nobody may touch the tool while "
                                          f"zeroing")
            raise RobotError(self.fault, self.status.value)
        self._offset = S.mean(axis=0)
        self._t_origin = self._last.time + self._t_origin
        self._last = dataclasses.replace(self._last, time=0.0, wrench=self._raw - self._offset)
        return self._last
