"""The ``--robot`` option shared by ``lfd-ds session`` and ``lfd-ds record``: the simulated UR5, the UR
backend over the sim-backed emulator, or a real UR arm over ur_rtde; the printed limits, the
confirmation before motion and the dry-run report of a real arm."""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

from lfd_ds.errors import ConfigError, RobotError
from lfd_ds.interaction.limits import CommandLimits
from lfd_ds.robots.ur import URRobot

__all__ = ["RobotChoice", "parse_robot", "add_robot_arguments", "arm_limits", "connect_arm", "limits_lines",
           "report_lines", "confirm_motion"]

ROBOT_HELP = ("sim (the simulated UR5, default), emulator (the UR backend over the sim-backed ur_rtde "
              "emulator; emulator:wall counts the client's compute time as robot time) or ur:HOST (a real UR "
              "arm over ur_rtde, extra 'ur')")


@dataclass(frozen=True)
class RobotChoice:
    """What ``--robot`` asked for: ``kind`` in ``"sim"``, ``"emulator"``, ``"ur"``; the host of a
    real arm; the emulator's clock."""

    kind: str
    host: str | None = None
    clock: str = "virtual"

    @property
    def text(self) -> str:
        if self.kind == "ur":
            return f"ur:{self.host}"
        return "emulator:wall" if self.kind == "emulator" and self.clock == "wall" else self.kind


def parse_robot(text: str) -> RobotChoice:
    """``"sim"``, ``"emulator"``, ``"emulator:wall"`` or ``"ur:HOST"``."""
    t = str(text).strip()
    if t in ("sim", "emulator", "emulator:virtual"):
        return RobotChoice(t.split(":")[0])
    if t == "emulator:wall":
        return RobotChoice("emulator", clock="wall")
    if t.startswith("ur:") and t[3:].strip():
        return RobotChoice("ur", host=t[3:].strip())
    raise ConfigError(f"--robot: expected 'sim', 'emulator', 'emulator:wall' or 'ur:HOST' (e.g. "
                      f"ur:192.168.1.10), found {text!r}")


def add_robot_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", default="sim", help=ROBOT_HELP)
    parser.add_argument("--frequency", type=float, default=125.0,
                        help="control rate on a real arm (Hz; default 125, the paper's, on CB3 and e-Series)")
    parser.add_argument("--max-speed", type=float, default=0.25,
                        help="speed limit on a real arm (m/s; default 0.25, reduced): the controller's and "
                             "every speedL command's")


def arm_limits(base: CommandLimits, max_speed: float, workspace) -> CommandLimits:
    """``base``'s limits with the speed reduced to ``max_speed`` and the workspace box."""
    if not (np.isfinite(max_speed) and max_speed > 0):
        raise ConfigError(f"--max-speed: expected a positive speed (m/s), found {max_speed}")
    return CommandLimits(min(base.max_speed, float(max_speed)), base.max_acceleration, workspace)


def connect_arm(choice: RobotChoice, frequency: float, limits: CommandLimits) -> URRobot:
    """Connect to the real arm of ``--robot ur:HOST`` (no motion, no watchdog yet)."""
    if not (np.isfinite(frequency) and frequency > 0):
        raise ConfigError(f"--frequency: expected a positive rate (Hz), found {frequency}")
    return URRobot(choice.host, frequency=frequency, limits=limits)


def _box(limits: CommandLimits) -> str:
    if limits.workspace is None:
        return "none"
    lo, hi = limits.workspace
    return f"{[round(a, 3) for a in lo]} .. {[round(a, 3) for a in hi]} m"


def limits_lines(robot: URRobot, start=None) -> list[str]:
    """The limits of ``robot`` and how each reaches ur_rtde, as printed before any motion."""
    L, dt = robot.limits, robot.dt
    acc = L.max_acceleration
    robot_zero = robot.series == "e-series" and robot.wrench_source == "tcp"
    zero = "zeroFtSensor() then the mean residual" if robot_zero else "a software offset: the mean reading"
    lines = [
        f"limits on {robot.host} ({robot.series}), applied to every command:",
        f"  speed         <= {L.max_speed:g} m/s (norm of speedL's linear part)",
        f"  acceleration  <= {acc:g} m/s^2 (change per period, and speedL's acceleration)" if acc is not None
        else "  acceleration  speedL's default ramp only",
        f"  angular speed <= {robot.max_angular_speed:g} rad/s",
        f"  workspace box {_box(L)} (base frame): speed toward a face is cut to what stops at it; the TCP "
        f"{robot.workspace_margin:g} m outside stops the arm",
        f"  loop          {1 / dt:g} Hz with initPeriod/waitPeriod; watchdog {robot.watchdog_hz:g} Hz "
        f"(setWatchdog before the first command, kickWatchdog every period)",
        f"  safety stop   speedStop({robot.stop_deceleration:g}) on a protective or emergency stop, a lost "
        f"connection, a stopped script, a wrench non-finite or above {robot.max_force:g} N / "
        f"{robot.max_torque:g} N m for {robot.wrench_fault_time:g} s, {robot.miss_streak} periods in a row "
        f"later than {1000 * (dt + robot.timing.tolerance):.3g} ms",
        f"  zeroing       at rest before guidance: {zero} over {robot.zero_time:g} s; nobody may touch the "
        f"tool",
    ]
    if start is not None:
        lines.append(f"  first motion  a straight move to {np.round(start, 4).tolist()} m at "
                     f"{min(robot.approach_speed, L.max_speed):g} m/s")
    return lines


def report_lines(report: dict) -> list[str]:
    """A :meth:`URRobot.state_report` as printed by a dry run."""
    lines = [f"robot {report['host']}: {report['series']}, step time {1000 * report['step_time_s']:g} ms, "
             f"loop {report['frequency_hz']:g} Hz",
             f"  connected {report['connected']}, mode {report['robot_mode']!r}, control script running "
             f"{report['program_running']}, safety: {', '.join(report['safety']) or 'no bit set'}",
             f"  TCP {np.round(report['tcp_position_m'], 4).tolist()} m, rotation vector "
             f"{np.round(report['tcp_rotation_vector_rad'], 4).tolist()} rad, inside the box: "
             f"{report['inside_workspace']}",
             f"  wrench {np.round(report['wrench'], 2).tolist()} (N, N m; push the tool along +x: Fx must "
             f"rise)"]
    lines += [f"  PROBLEM: {p}" for p in report["problems"]]
    return lines


def confirm_motion(lines: list[str], what: str) -> None:
    """Print ``lines`` and ask for an explicit ``yes`` before ``what`` moves the arm.

    Raises
    ------
    RobotError
        Without a ``yes`` (nothing has moved).
    """
    print("\n".join(lines))
    print(f"check: the emergency stop is at hand, the workspace box is clear, the payload and TCP are set on "
          f"the pendant. {what}")
    try:
        answer = input("type 'yes' to start the motion (anything else aborts): ")
    except EOFError:
        answer = ""
    if answer.strip().lower() != "yes":
        raise RobotError(f"motion not confirmed (expected 'yes', found {answer.strip()!r}); nothing moved")
