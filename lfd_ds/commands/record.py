"""``lfd-ds record``: record demonstrations of a task: with the scripted teleoperator on the simulated
UR5, or kinesthetically (``--kinesthetic``), guided by hand through the guidance-gated admittance,
by a simulated person in simulation or by you on a real UR arm (``--robot ur:HOST``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tqdm import tqdm

from lfd_ds._version import __version__
from lfd_ds.actors import teleop
from lfd_ds.commands._arm import (
    add_robot_arguments,
    arm_limits,
    confirm_motion,
    connect_arm,
    limits_lines,
    parse_robot,
    report_lines,
)
from lfd_ds.data.demos import DemoSet
from lfd_ds.data.tasks import FRAME, load_task
from lfd_ds.errors import ConfigError, DataError, RobotError
from lfd_ds.experiments.controllers import controller_config
from lfd_ds.experiments.kinesthetic import (
    GripCues,
    kinesthetic_config,
    record_guided,
    record_kinesthetic_demo,
    session_sensor,
)
from lfd_ds.experiments.session import robot_limits
from lfd_ds.robots.ft_sensor import FTSensorModel
from lfd_ds.robots.ur5 import UR5Sim
from lfd_ds.robots.ur_emulator import EmulatedUR, UREmulator

SUMMARY = ("record demonstrations of a task: scripted 6-D mouse teleoperator on the simulated UR5, or "
           "kinesthetic (guided by hand) in simulation or on a real UR arm")
EXAMPLES = """\
  lfd-ds record --task reach-left --n 25 --seed 0 --out demos
  lfd-ds record --task retreat --n 5 --seed 1 --out /tmp/demos --gui     watch it in the PyBullet window
  lfd-ds record --task path/to/my-task.toml --n 10 --seed 0 --out out
  lfd-ds record --kinesthetic --task reach-left --n 25 --out kdemos      a simulated person guides the arm
  lfd-ds record --kinesthetic --robot ur:192.168.1.10 --task reach-left --n 25 --out kdemos   you guide it
"""

#: The sensor chain the teleoperator's recordings are measured with (the authors' FT 300 chain).
RECORDING_SENSOR = "authors"
#: Longest kinesthetic episode (s) on a real arm: waiting for the grip, guiding, letting go.
ARM_EPISODE = 120.0

UNITS = {"time": "s", "position": "m", "velocity": "m/s", "force": "N", "torque": "N m",
         "orientation": "quaternion (x, y, z, w)", "joint_positions": "rad"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", required=True, help="task name (see tasks/) or path to a task .toml")
    parser.add_argument("--n", type=int, default=25, help="number of demonstrations (default 25)")
    parser.add_argument("--seed", type=int, default=0, help="seed; demonstration i depends on (seed, i) only")
    parser.add_argument("--out", required=True, help="output folder; the file is OUT/<task>.npz")
    parser.add_argument("--gui", action="store_true", help="show the PyBullet window (needs a display)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--kinesthetic", action="store_true",
                        help="guide the arm by hand through the guidance-gated admittance over the null DS; "
                             "recording starts on the detected grip and ends on the release")
    add_robot_arguments(parser)


def command_line(args: argparse.Namespace) -> str:
    """The canonical command that makes this recording (stored as the file's ``source``)."""
    extra = " --kinesthetic" if getattr(args, "kinesthetic", False) else ""
    robot = getattr(args, "robot", "sim")
    extra += "" if robot == "sim" else f" --robot {robot}"
    return f"lfd-ds record{extra} --task {args.task} --n {args.n} --seed {args.seed} --out {args.out}"


def _kinesthetic_arm(args, task, choice, bar) -> tuple[list, list, dict, Exception | None, bool]:
    """Kinesthetic recording on a real arm: connect, check, ask, then one guided episode per demonstration."""
    config = kinesthetic_config()
    limits = arm_limits(robot_limits(config, task.workspace), args.max_speed, task.workspace)
    config = config.replace(max_speed=min(config.max_speed, limits.max_speed), limits=limits)
    demos, infos, failure, interrupted = [], [], None, False
    with connect_arm(choice, args.frequency, limits) as robot:
        report = robot.state_report()
        print("\n".join(report_lines(report)))
        if report["problems"]:
            raise RobotError(f"{robot.host} is not ready: {'; '.join(report['problems'])}")
        confirm_motion(limits_lines(robot), f"Each demonstration: the arm moves to a start in the task's "
                                            f"start box, zeroes, then you take the tool, guide it to "
                                            f"{task.attractor.tolist()} m and let go there.")
        try:
            for i in range(args.n):
                start = teleop.plan_demo(task, teleop.demo_rng(args.seed, i)).start
                print(f"demonstration {i + 1}/{args.n}: moving to the start {start.round(3).tolist()} m; "
                      f"hands off until it has zeroed, then guide the tool to the target and let go")
                demo, info = record_guided(robot, task, start=start, config=config, max_time=ARM_EPISODE)
                demos.append(demo)
                infos.append({"index": i, "start": start.round(6).tolist(), **info})
                bar.update(1)
        except KeyboardInterrupt:
            interrupted = True
        except (DataError, RobotError) as exc:
            failure = exc
        rates = {"control_hz": 1.0 / robot.dt}
        robot_info = {"robot": f"UR ({robot.series}) at {robot.host} over ur_rtde",
                      "limits": limits.as_dict(), "controller_parameters": config.as_dict()}
    return demos, infos, {**rates, **robot_info}, failure, interrupted


def run(args: argparse.Namespace) -> int:
    if args.n < 1:
        raise ConfigError(f"--n: expected at least 1 demonstration, found {args.n}")
    choice = parse_robot(args.robot)
    if choice.kind != "sim" and not args.kinesthetic:
        raise ConfigError(f"--robot {args.robot}: the scripted teleoperator drives the simulated UR5 only; "
                          f"expected --kinesthetic with another robot")
    task = load_task(args.task)
    out = Path(args.out) / f"{task.name}.npz"
    demos, infos, failure, interrupted = [], [], None, False
    bar = tqdm(total=args.n, desc=f"record {task.name}", unit="demo", disable=args.quiet, file=sys.stderr)
    try:
        if choice.kind == "ur":
            demos, infos, about, failure, interrupted = _kinesthetic_arm(args, task, choice, bar)
        else:
            sensor = session_sensor() if args.kinesthetic else FTSensorModel.authors()
            sim = UR5Sim(gui=args.gui, seed=args.seed, workspace=task.workspace, sensor=sensor)
            robot = sim
            if choice.kind == "emulator":
                config = controller_config("proposed")
                limits = robot_limits(config, task.workspace)
                robot = EmulatedUR(UREmulator(sim, clock=choice.clock), limits=limits)
            with sim, robot:
                if sim.gui:
                    sim.add_marker(task.attractor, radius=0.02, rgba=(0.1, 0.7, 0.2, 1.0))
                try:
                    for i in range(args.n):
                        if args.kinesthetic:
                            demo, info = record_kinesthetic_demo(robot, task, args.seed, i)
                        else:
                            demo, info = teleop.record_demo(sim, task, args.seed, i)
                        demos.append(demo)
                        infos.append(info)
                        bar.update(1)
                except KeyboardInterrupt:
                    interrupted = True
                except (DataError, RobotError) as exc:
                    failure = exc
                about = {"physics_hz": 1.0 / sim.physics_dt, "control_hz": 1.0 / sim.control_dt,
                         "robot": "UR5 (CB3) + FT 300-like sensor and handle, lfd_ds/robots/assets/ur5.urdf"
                                  + (", driven through URRobot over the ur_rtde emulator"
                                     if choice.kind == "emulator" else ""),
                         "sensor": sensor.__dict__}
                about["wrench"] = ("external wrench at the TCP in the base frame from the wrist F/T sensor, "
                                   "tool gravity and inertia compensated, through "
                                   + ("the session's nominal chain (noise and zeroing, no dead-zone)"
                                      if args.kinesthetic else
                                      "the authors' sensor chain (FTSensorModel.authors())"))
    finally:
        bar.close()
    if not demos:
        if failure is not None:
            raise failure
        print("lfd-ds record: interrupted before the first demonstration finished; nothing written",
              file=sys.stderr)
        return 130
    partial = interrupted or failure is not None
    if partial and out.exists():
        out = out.with_name(f"{task.name}.partial.npz")  # never replace a full recording by a partial one
    extra = {"lfd_ds_version": __version__, "seed": args.seed, "n_requested": args.n,
             "n_recorded": len(demos), "interrupted": interrupted, **about, "task_definition": task.as_dict(),
             "demonstrations": infos}
    if args.kinesthetic:
        who = "a person on the real arm" if choice.kind == "ur" else "a simulated person"
        extra["method"] = ("kinesthetic: guided by hand through the guidance-gated admittance over the null "
                           f"DS (lfd_ds.experiments.kinesthetic); {who}")
        extra["cues"] = GripCues().__dict__
    else:
        extra["method"] = "scripted 6-D mouse teleoperator (lfd_ds.actors.teleop)"
    rate = about["control_hz"]
    DemoSet(demos, units=UNITS, frame=FRAME, rate_hz=rate, source=command_line(args), task=task.name,
            attractor=task.attractor, extra=extra).save(out)
    if failure is not None:
        raise type(failure)(f"{failure} (saved the {len(demos)} finished of {args.n} demonstrations to "
                            f"{out})")
    if interrupted:
        print(f"lfd-ds record: interrupted; saved the {len(demos)} finished of {args.n} demonstrations "
              f"to {out}", file=sys.stderr)
        return 130
    print(f"wrote {len(demos)} demonstrations of {task.name!r} to {out}")
    return 0
