"""The UR backend's call protocol, against autospec fakes of ur_rtde's own classes.

The fakes are ``create_autospec`` of the wheel's ``RTDEControlInterface`` and
``RTDEReceiveInterface`` (:func:`lfd_ds.robots.rtde_spec.strict_autospec`: every call is also
checked against the signatures in the wheel's docstrings). They assert the order of the calls:
the watchdog armed before the first ``speedL`` and kicked every cycle, the zeroing, a
``speedStop`` on every fault path (each of these tests fails when that path's stop is removed),
and ``close`` stopping the arm. Skipped when the ``ur`` extra is not installed; the pure parts
at the end run everywhere.
"""

from __future__ import annotations

import datetime
import importlib
import importlib.util
import math
import sys
from unittest import mock

import numpy as np
import pytest

from lfd_ds.errors import DataError, MissingExtraError, RobotError
from lfd_ds.interaction.limits import CommandLimits
from lfd_ds.robots.base import RobotStatus
from lfd_ds.robots.rtde_spec import strict_autospec
from lfd_ds.robots.ur import URRobot
from lfd_ds.robots.ur_connect import load_rtde, rtde_wheel_exists
from lfd_ds.robots.ur_safety import LoopTiming, safety_problem

HAS_RTDE = importlib.util.find_spec("rtde_control") is not None
needs_rtde = pytest.mark.skipif(not HAS_RTDE, reason="ur_rtde is not installed (pip install 'lfd-ds[ur]')")

BOX = ((-0.35, -0.60, 0.10), (0.35, -0.22, 0.42))
LIMITS = CommandLimits(max_speed=0.25, max_acceleration=1.0, workspace=BOX)
TOOL_DOWN_ROTVEC = [0.0, math.pi, 0.0]


class FakeArm:
    """The state behind the two autospec fakes; tests change it to inject faults."""

    def __init__(self, step_time: float = 0.008, dt: float = 0.008):
        rtde_control = importlib.import_module("rtde_control")
        rtde_receive = importlib.import_module("rtde_receive")
        self.t = 100.0
        self.dt = dt
        self.late = 0.0                        # extra time per period (a slow client)
        self.stamp = None                      # a robot timestamp stuck here (a stalled receive side)
        self.pose = [0.0, -0.45, 0.30, *TOOL_DOWN_ROTVEC]
        self.wrench = [0.0] * 6
        self.noise = 0.0
        self.rng = np.random.default_rng(0)
        self.bits = 1
        c = strict_autospec(rtde_control.RTDEControlInterface,
                            initPeriod=lambda: datetime.timedelta(seconds=self.t),
                            waitPeriod=self._wait)
        r = strict_autospec(rtde_receive.RTDEReceiveInterface,
                            getTimestamp=lambda: self.t if self.stamp is None else self.stamp,
                            getActualTCPPose=lambda: list(self.pose),
                            getActualTCPForce=self._force, getSafetyStatusBits=lambda: self.bits)
        for name in ("speedL", "speedStop", "setWatchdog", "kickWatchdog", "zeroFtSensor", "isConnected",
                     "isProgramRunning", "reuploadScript"):
            getattr(c, name).return_value = True
        c.getStepTime.return_value = step_time
        r.isConnected.return_value = True
        r.getRobotMode.return_value = 7
        r.getActualTCPSpeed.return_value = [0.0] * 6
        r.getActualQ.return_value = [0.1] * 6
        r.getActualQd.return_value = [0.0] * 6
        self.control, self.receive = c, r
        self.calls = mock.Mock()
        self.calls.attach_mock(c, "control")
        self.calls.attach_mock(r, "receive")

    def _wait(self, t0):
        self.t = max(self.t, t0.total_seconds() + self.dt) + self.late

    def _force(self):
        w = np.asarray(self.wrench, dtype=float)
        if self.noise:
            w = w + self.rng.normal(0.0, self.noise, 6)
        return w.tolist()

    def robot(self, **kw) -> URRobot:
        kw.setdefault("limits", LIMITS)
        return URRobot("fake", control=self.control, receive=self.receive, **kw)

    def names(self) -> list[str]:
        """The control calls in order (method names)."""
        return [c[0].split(".")[1] for c in self.calls.mock_calls if c[0].startswith("control.")]


@pytest.fixture
def arm():
    return FakeArm()


@needs_rtde
def test_the_watchdog_is_armed_before_the_first_command_and_kicked_every_cycle(arm):
    robot = arm.robot()
    assert arm.names() == ["getStepTime"]                    # constructing arms and moves nothing
    robot.reset()
    arm.calls.reset_mock()
    for _ in range(20):
        robot.step([0.01, 0.0, 0.0])
    names = arm.names()
    cycle = ["kickWatchdog", "speedL", "waitPeriod", "initPeriod", "isConnected", "isProgramRunning"]
    assert names == cycle * 20                               # kicked, commanded, waited: every period
    robot.close()


@needs_rtde
def test_setwatchdog_precedes_every_motion_of_the_reset_and_the_first_step(arm):
    robot = arm.robot()
    robot.reset()
    names = arm.names()
    first_motion = names.index("speedL")
    assert "setWatchdog" in names[:first_motion]
    assert names.count("kickWatchdog") == names.count("speedL")
    arm.control.setWatchdog.assert_called_once_with(25.0)
    robot.close()


@needs_rtde
def test_speedl_gets_the_bounded_twist_and_the_limits_acceleration(arm):
    robot = arm.robot()
    robot.reset()
    arm.control.speedL.reset_mock()
    robot.step([2.0, 0.0, 0.0, 0.0, 0.0, 3.0])              # far above every limit
    (xd, acc, t), _ = arm.control.speedL.call_args
    assert acc == LIMITS.max_acceleration and t == 0.0
    assert np.linalg.norm(xd[:3]) == pytest.approx(LIMITS.max_acceleration * robot.dt)   # one tick's change
    assert np.linalg.norm(xd[3:]) == pytest.approx(robot.max_angular_speed)
    for _ in range(100):
        robot.step([2.0, 0.0, 0.0])
    xd = arm.control.speedL.call_args[0][0]
    assert np.linalg.norm(xd[:3]) == pytest.approx(LIMITS.max_speed)
    robot.close()


@needs_rtde
def test_commands_toward_a_workspace_face_slow_down_to_stop_at_it(arm):
    arm.pose[2] = BOX[0][2] + 0.002                         # 2 mm above the floor of the box
    robot = arm.robot()
    robot.reset()
    for _ in range(15):
        robot.step([0.0, 0.0, -0.2])
    vz = arm.control.speedL.call_args[0][0][2]
    assert vz == pytest.approx(-0.0594, abs=0.001)           # what can still stop within 2 mm at 1 m/s^2
    robot.close()


@needs_rtde
def test_bad_commands_are_refused_before_anything_is_sent(arm):
    robot = arm.robot()
    robot.reset()
    arm.calls.reset_mock()
    for bad in ([np.nan, 0.0, 0.0], [0.0] * 4, "fast"):
        with pytest.raises(DataError):
            robot.step(bad)
    assert arm.names() == []
    robot.close()


@needs_rtde
def test_a_cb3_is_zeroed_in_software_at_rest(arm):
    arm.wrench = [4.0, -3.0, 6.0, 0.2, 0.0, -0.1]            # the joint-current estimate's offset
    arm.noise = 0.3
    robot = arm.robot()
    assert robot.series == "cb3"
    obs = robot.reset()
    np.testing.assert_allclose(robot.offset, arm.wrench, atol=0.15)
    assert np.abs(obs.wrench[:3]).max() < 1.2                 # one sample of 0.3 N noise
    arm.control.zeroFtSensor.assert_not_called()
    robot.close()


@needs_rtde
def test_an_e_series_is_zeroed_with_zerofsensor_before_guidance():
    arm = FakeArm(step_time=0.002)
    robot = arm.robot(frequency=125.0)
    assert robot.series == "e-series" and robot.dt == pytest.approx(0.008)
    robot.reset()
    names = arm.names()
    assert names.count("zeroFtSensor") == 1
    assert names.index("setWatchdog") < names.index("zeroFtSensor")
    arm.calls.reset_mock()
    robot.step([0.0, 0.0, 0.0])
    assert "zeroFtSensor" not in arm.names()                 # not in the loop: only at rest
    robot.zero_sensor()                                      # the re-zero at rest
    assert arm.names().count("zeroFtSensor") == 1
    robot.close()


@needs_rtde
def test_zeroing_refuses_a_touched_tool_and_stops(arm):
    arm.noise = 6.0                                          # a hand on the tool
    robot = arm.robot()
    with pytest.raises(RobotError, match="nobody may touch the tool"):
        robot.reset()
    arm.control.speedStop.assert_called()
    with pytest.raises(RobotError, match="safety stop"):
        robot.step([0.0, 0.0, 0.0])
    robot.close()


@needs_rtde
def test_reset_refuses_a_robot_that_is_protective_stopped(arm):
    arm.bits = 1 << 2
    robot = arm.robot()
    with pytest.raises(RobotError, match="protective stopped"):
        robot.reset()
    arm.control.speedL.assert_not_called()
    robot.close()


@needs_rtde
def test_reset_uploads_a_stopped_script_again_and_rearms_the_watchdog(arm):
    arm.control.isProgramRunning.return_value = False
    robot = arm.robot()
    arm.control.isProgramRunning.return_value = False

    def upload():
        arm.control.isProgramRunning.return_value = True
        return True

    arm.control.reuploadScript.side_effect = upload
    robot.reset()
    names = arm.names()
    assert names.index("reuploadScript") < names.index("setWatchdog") < names.index("speedL")
    robot.close()


# -- the safety stops: each path, and a speedStop on it -----------------------------------------

def _protective(arm):
    arm.bits = 1 << 2


def _safeguard(arm):
    arm.bits = 1 << 4


def _emergency(arm):
    arm.bits = 1 << 6 | 1 << 7


def _lost_connection(arm):
    arm.receive.isConnected.return_value = False


def _interface_fails(arm):
    arm.control.speedL.side_effect = RuntimeError("RTDE control script is not running")


def _script_stopped(arm):
    arm.control.isProgramRunning.return_value = False


def _speedl_refused(arm):
    arm.control.speedL.side_effect = None
    arm.control.speedL.return_value = False


def _nan_wrench(arm):
    arm.wrench = [math.nan, 0.0, 0.0, 0.0, 0.0, 0.0]


def _huge_wrench(arm):
    arm.wrench = [400.0, 0.0, 0.0, 0.0, 0.0, 0.0]


def _slow_client(arm):
    arm.late = 0.004                                          # 12 ms periods, deadline 8 + 2 ms


def _frozen_state(arm):
    arm.stamp = arm.t                                         # the state stops updating


def _left_the_box(arm):
    arm.pose[1] = BOX[1][1] + 0.03                           # 3 cm beyond the y face


FAULTS = {
    "protective stop": (_protective, RobotStatus.PROTECTIVE_STOP, "protective stopped", 1),
    "safeguard stop": (_safeguard, RobotStatus.PROTECTIVE_STOP, "safeguard stopped", 1),
    "emergency stop": (_emergency, RobotStatus.EMERGENCY_STOP, "emergency stopped", 1),
    "lost connection": (_lost_connection, RobotStatus.DISCONNECTED, "connection", 1),
    "interface failure": (_interface_fails, RobotStatus.DISCONNECTED, "control interface failed", 1),
    "script stopped": (_script_stopped, RobotStatus.FAULT, "control script stopped", 1),
    "speedL refused": (_speedl_refused, RobotStatus.FAULT, "refused speedL", 1),
    "non-finite wrench": (_nan_wrench, RobotStatus.FAULT, "non-finite or out of range", 13),
    "out-of-range wrench": (_huge_wrench, RobotStatus.FAULT, "non-finite or out of range", 13),
    "missed deadlines": (_slow_client, RobotStatus.FAULT, "in a row missed", 5),
    "left the workspace": (_left_the_box, RobotStatus.FAULT, "left the workspace", 1),
    "stale state": (_frozen_state, RobotStatus.FAULT, "stopped updating", 3),
}


@needs_rtde
@pytest.mark.parametrize("name", list(FAULTS))
def test_every_fault_path_stops_the_arm_with_speedstop_and_says_why(arm, name):
    inject, status, words, ticks = FAULTS[name]
    robot = arm.robot()
    robot.reset()
    for _ in range(3):
        assert robot.step([0.02, 0.0, 0.0]).ok
    arm.control.speedStop.assert_not_called()
    inject(arm)
    seen = []
    for _ in range(ticks + 2):
        obs = robot.step([0.02, 0.0, 0.0])
        seen.append(obs.status)
        if not obs.ok:
            break
    assert obs.status is status and robot.status is status
    assert len(seen) == ticks, f"stopped after {len(seen)} ticks, expected {ticks}"
    arm.control.speedStop.assert_called_with(robot.stop_deceleration)   # the stop itself
    assert words in robot.fault and robot.fault.startswith("URRobot fake: safety stop")
    with pytest.raises(RobotError, match="safety stop") as err:
        robot.step([0.0, 0.0, 0.0])
    assert err.value.status == status.value
    robot.close()


@needs_rtde
def test_short_wrench_faults_and_isolated_deadline_misses_do_not_stop(arm):
    robot = arm.robot()
    robot.reset()
    arm.wrench = [math.nan, 0.0, 0.0, 0.0, 0.0, 0.0]
    for _ in range(10):                                       # 80 ms < 0.1 s
        assert robot.step([0.0, 0.0, 0.0]).ok
    arm.wrench = [0.0] * 6
    for k in range(40):
        arm.late = 0.004 if k % 2 == 0 else 0.0              # every other period late
        assert robot.step([0.0, 0.0, 0.0]).ok
    stats = robot.loop_stats
    assert stats["deadline_misses"] == 20 and stats["longest_miss_streak"] == 1
    assert stats["jitter_max_s"] == pytest.approx(0.004) and stats["periods"] == 50
    arm.control.speedStop.assert_not_called()
    robot.close()


@needs_rtde
def test_close_always_stops_first_and_is_idempotent(arm):
    robot = arm.robot()
    robot.reset()
    robot.step([0.05, 0.0, 0.0])
    arm.calls.reset_mock()
    robot.close()
    robot.close()
    assert [c[0] for c in arm.calls.mock_calls] == ["control.speedStop", "control.stopScript",
                                                     "control.disconnect", "receive.disconnect"]
    with pytest.raises(RobotError, match="closed"):
        robot.step([0.0, 0.0, 0.0])


@needs_rtde
def test_close_stops_even_when_the_connection_is_gone_and_the_context_manager_closes(arm):
    arm.control.stopScript.side_effect = RuntimeError("not connected")
    with pytest.raises(ZeroDivisionError), arm.robot() as robot:
        robot.reset()
        raise ZeroDivisionError
    arm.control.speedStop.assert_called()
    arm.control.disconnect.assert_called_once()               # reached despite the failed stopScript
    assert robot.closed and robot.close_errors == ["stopScript: not connected"]


@needs_rtde
def test_stop_reports_stopped_and_needs_a_reset(arm):
    robot = arm.robot()
    robot.reset()
    obs = robot.stop()
    assert obs.status is RobotStatus.STOPPED
    arm.control.speedStop.assert_called_once()
    with pytest.raises(RobotError, match="reset"):
        robot.step([0.0, 0.0, 0.0])
    assert robot.reset().ok
    robot.close()


@needs_rtde
def test_a_dry_run_report_commands_nothing(arm):
    robot = arm.robot()
    report = robot.state_report()
    assert report["problems"] == [] and report["inside_workspace"] is True
    assert "setWatchdog" not in arm.names() and "speedL" not in arm.names()
    arm.bits = 1 << 7
    arm.pose[0] = 1.0
    problems = robot.state_report()["problems"]
    assert any("emergency" in p for p in problems) and any("outside the workspace" in p for p in problems)
    robot.close()


@needs_rtde
def test_without_a_robot_the_connection_fails_with_one_clear_error():
    with pytest.raises(RobotError, match=r"ur:127\.0\.0\.1: could not connect") as err:
        URRobot("127.0.0.1")
    assert "\n" not in str(err.value) and err.value.status == "disconnected"


# -- the pure parts ----------------------------------------------------------------------

def test_a_python_without_the_wheel_is_told_why(monkeypatch):
    monkeypatch.setitem(sys.modules, "rtde_control", None)
    with pytest.raises(MissingExtraError, match="ur-rtde") as err:
        load_rtde()
    assert "rtde_control" in str(err.value)
    assert rtde_wheel_exists("CPython", (3, 10), "linux", "x86_64")
    assert rtde_wheel_exists("CPython", (3, 11), "linux", "x86_64")
    assert rtde_wheel_exists("CPython", (3, 11), "win32", "AMD64")
    assert not rtde_wheel_exists("CPython", (3, 9), "linux", "x86_64")
    assert not rtde_wheel_exists("CPython", (3, 11), "linux", "aarch64")
    assert rtde_wheel_exists("CPython", (3, 12), "linux", "x86_64")
    assert not rtde_wheel_exists("CPython", (3, 13), "linux", "x86_64")
    assert not rtde_wheel_exists("CPython", (3, 12), "darwin", "arm64")
    assert not rtde_wheel_exists("PyPy", (3, 11), "linux", "x86_64")


def test_safety_bits_are_classified_emergency_first():
    assert safety_problem(1) is None and safety_problem(0b11) is None          # normal, reduced
    assert safety_problem(1 << 2)[0] is RobotStatus.PROTECTIVE_STOP
    assert safety_problem(1 << 7 | 1 << 2)[0] is RobotStatus.EMERGENCY_STOP
    assert safety_problem(1 << 9)[0] is RobotStatus.FAULT
    assert "violation" in safety_problem(1 << 8)[1]


def test_loop_timing_counts_misses_streaks_and_jitter():
    timing = LoopTiming(0.008, 0.002)
    for p in (0.008, 0.011, 0.011, 0.008, 0.0105, 0.007):
        timing.add(p)
    d = timing.as_dict()
    assert d["deadline_misses"] == 3 and d["longest_miss_streak"] == 2 and timing.streak == 0
    assert d["jitter_max_s"] == pytest.approx(0.003) and d["period_max_s"] == pytest.approx(0.011)
    errs = np.array([0, 3, 3, 0, 2.5, -1]) * 1e-3
    assert d["jitter_rms_s"] == pytest.approx(np.sqrt(np.mean(errs ** 2)), abs=1e-7)
