"""``lfd-ds session``: the proactive-follower session on the simulated UR5 (the main job), on the UR
backend over its emulator (``--robot emulator``), or on a real UR arm (``--robot ur:HOST``)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from lfd_ds._environment import environment
from lfd_ds._io import data_dir, write_json
from lfd_ds.commands._arm import (
    add_robot_arguments,
    arm_limits,
    confirm_motion,
    connect_arm,
    limits_lines,
    parse_robot,
    report_lines,
)
from lfd_ds.data.demos import load_demos
from lfd_ds.data.tasks import load_tasks
from lfd_ds.errors import ConfigError, DataError, RobotError
from lfd_ds.experiments.controllers import (
    CONTROLLERS,
    DEFAULT_DETECTOR,
    DETECTOR_KINDS,
    controller_config,
    with_detector,
)
from lfd_ds.experiments.report.animation import write_animation
from lfd_ds.experiments.report.figures import plot_path3d, plot_session
from lfd_ds.experiments.report.tables import compare_table
from lfd_ds.experiments.report.text import session_lines
from lfd_ds.experiments.scenarios import load_scenario, shipped_scenarios
from lfd_ds.experiments.session import candidate_tasks, emulated_robot, live_trial, robot_limits, run_trial
from lfd_ds.experiments.training import ensure_models
from lfd_ds.experiments.trial import draw_trial
from lfd_ds.robots.reach import check_reachable

SUMMARY = ("run the proactive-follower session on the simulated UR5 (paper's Fig. 13): metrics, "
           "time-series figure, 3-D path, animation; or on a real UR arm (--robot ur:HOST)")
EXAMPLES = """\
  lfd-ds session                                   Fig. 13 scenario -> session_out/
  lfd-ds session --out run1 --seed 3               another draw of the scenario's variations
  lfd-ds session --compare                         also the paper's method and the fixed baselines
  lfd-ds session --scenario short --no-video       the short test scenario, no animation
  lfd-ds session --scenario my_cell.toml           a scenario file of your own (format: README)
  lfd-ds session --scenario fig11                  Fig. 11: the null DS holds and follows guidance
  lfd-ds session --scenario fig12                  Fig. 12: reach-right with eq. 1, a smooth hand-back
  lfd-ds session --scenario torque                 6-D wrench: a person turns the tool
  lfd-ds session --controller paper                the paper's method as published
  lfd-ds session --models models                   use (or train into) models/<task>.json
  lfd-ds session --robot emulator --scenario short through the UR backend over its sim-backed emulator
  lfd-ds session --robot ur:192.168.1.10 --dry-run connect to a real arm, read and check; no motion
  lfd-ds session --robot ur:192.168.1.10 --scenario short   on the arm (asks before it moves; you guide)
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="session_out", help="output folder (default session_out)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the scenario's variations, the sensor noise and the faults (default 0)")
    parser.add_argument("--gui", action="store_true", help="show the PyBullet window (runs in real time)")
    parser.add_argument("--scenario", default="fig13",
                        help=f"a shipped scenario ({', '.join(shipped_scenarios())}) or a scenario .toml "
                             "file "
                             "(default fig13)")
    parser.add_argument("--controller", default="proposed", choices=list(CONTROLLERS),
                        help="controller (default proposed)")
    parser.add_argument("--detector", choices=list(DETECTOR_KINDS),
                        help="guidance detector of the proposed controller: the tank alone, or the tank "
                             f"under the learned gate (default {DEFAULT_DETECTOR})")
    parser.add_argument("--compare", action="store_true",
                        help="also run every other controller; write compare.md/.json")
    parser.add_argument("--models", help="folder of <task>.json models (default OUT/models; missing ones are "
                                         "trained there from the shipped demonstrations)")
    parser.add_argument("--no-video", action="store_true", help="skip the animation")
    add_robot_arguments(parser)
    parser.add_argument("--dry-run", action="store_true",
                        help="with --robot ur:HOST or emulator: connect, read and check everything; no "
                             "motion")


def _box(tasks, names):
    lo = np.min([tasks[n].workspace_low for n in names], axis=0)
    hi = np.max([tasks[n].workspace_high for n in names], axis=0)
    return lo, hi


def _arm_session(args: argparse.Namespace, choice, tasks, trial) -> int:
    """The session on a real arm (or the emulator's dry run): connect, read, check, ask, run."""
    names = candidate_tasks(trial, tasks)
    box = _box(tasks, names)
    config = controller_config(args.controller)
    limits = arm_limits(robot_limits(config, box), args.max_speed, box)
    config = config.replace(max_speed=min(config.max_speed, limits.max_speed),
                            limits=None if config.limits is None else limits)
    if choice.kind == "ur":
        robot = connect_arm(choice, args.frequency, limits)
        holder = robot
    else:
        used = {n: tasks[n] for n in names}
        holder = emulated_robot(trial, used, config, seed=args.seed, clock=choice.clock)
        robot = holder.robot
    out = Path(args.out)
    with holder:
        report = robot.state_report()
        print("\n".join(report_lines(report)))
        models_dir = Path(args.models) if args.models else out / "models"
        models = ensure_models(models_dir, names, log=lambda s: print(f"models: {s}"))
        print(f"models: {', '.join(names)} from {models_dir} (re-certified on load)")
        problems = list(report["problems"])
        start = np.asarray(trial.start_position)
        if not np.all((start >= box[0]) & (start <= box[1])):
            problems.append(f"the scenario's start {start.tolist()} m is outside the workspace box")
        lines = limits_lines(robot, start=start)
        if args.dry_run:
            print("\n".join(lines))
            if problems:
                raise RobotError(f"dry run on {robot.host}: {len(problems)} problem(s): "
                                 f"{'; '.join(problems)}")
            print(f"dry run on {robot.host}: connected, read and checked; ready (nothing moved)")
            return 0
        if problems:
            raise RobotError(f"{robot.host} is not ready: {'; '.join(problems)}")
        live = live_trial(trial)
        confirm_motion(lines, f"The arm then runs {args.controller!r} for {live.duration:g} s; you guide it.")
        res = run_trial(live, models, tasks, config, seed=args.seed, reference=False, robot=lambda: robot)
    out.mkdir(parents=True, exist_ok=True)
    outputs = {"metrics": out / "metrics.json", "figure": plot_session(res, out / "session.png"),
               "trace": res.save_npz(out / "session.npz")}
    write_json(outputs["metrics"], {**res.metrics.to_dict(), "robot": choice.text, "limits": limits.as_dict(),
                                    "controller_parameters": res.config.as_dict(), "trial": live.as_dict(),
                                    "environment": environment(),
                                    "outputs": {k: str(v) for k, v in outputs.items()}})
    print("\n".join(session_lines(res)))
    for k, v in outputs.items():
        print(f"  {k:<14} {v}")
    return 0


def run(args: argparse.Namespace) -> int:
    t_start = time.perf_counter()
    if args.seed < 0:
        raise ConfigError(f"--seed: expected a non-negative integer, found {args.seed}")
    args.controller = with_detector(args.controller, args.detector)
    choice = parse_robot(args.robot)
    if args.dry_run and choice.kind == "sim":
        raise ConfigError("--dry-run: expected --robot ur:HOST or emulator (the simulated UR5 has nothing to "
                          "check)")
    out = Path(args.out)
    tasks = {name: check_reachable(task) for name, task in load_tasks().items()}
    sc = load_scenario(args.scenario)
    trial = draw_trial(sc, args.seed, tasks)
    if choice.kind == "ur" or args.dry_run:
        return _arm_session(args, choice, tasks, trial)
    out.mkdir(parents=True, exist_ok=True)
    models_dir = Path(args.models) if args.models else out / "models"
    t0 = time.perf_counter()
    models = ensure_models(models_dir, tasks, log=lambda s: print(f"models: {s}"))
    t_models = time.perf_counter() - t0
    print(f"models: {', '.join(tasks)} from {models_dir} (re-certified on load, {t_models:.2f} s)")
    print(f"scenario {sc.name!r} (seed {args.seed}): {sc.duration:.0f} s simulated at 125 Hz control / 1 kHz "
          f"physics; {sc.description}")
    print(f"controller {args.controller!r}: {CONTROLLERS[args.controller]}")
    if sc.control.commit == "let-go":
        print('  [control] commit = "let-go": the task-fit gate offers a task, commits at the let-go')

    def robot_for(name: str):
        if choice.kind != "emulator":
            return None
        used = {n: tasks[n] for n in candidate_tasks(trial, models)}
        cfg = controller_config(name)
        return lambda: emulated_robot(trial, used, cfg, seed=args.seed, clock=choice.clock)

    if choice.kind == "emulator":
        print(f"robot: the UR backend (URRobot) over the sim-backed ur_rtde emulator, {choice.clock} clock")
    res = run_trial(trial, models, tasks, controller_config(args.controller), seed=args.seed, gui=args.gui,
                    robot=robot_for(args.controller))
    timing = {"models_s": t_models, "loop_s": res.timing["loop_s"],
              "reference_run_s": res.timing.get("reference_s")}
    t0 = time.perf_counter()
    demos = {}
    for name in tasks:
        try:
            demos[name] = load_demos(data_dir("demos") / f"{name}.npz")
        except (OSError, DataError):
            pass
    outputs = {"metrics": out / "metrics.json", "figure": plot_session(res, out / "session.png"),
               "path3d": plot_path3d(res, out / "path3d.png", demos=demos),
               "trace": res.save_npz(out / "session.npz")}
    timing["plots_s"] = time.perf_counter() - t0
    video = None
    if not args.no_video:
        video = write_animation(res, out / "session.gif")
        outputs["animation"] = video["gif"]
        if video["mp4"] is not None:
            outputs["animation_mp4"] = video["mp4"]
        timing["render_s"] = video["render_s"]
        timing["encode_s"] = video["encode_s"]
        timing["frames"] = video["frames"]
    compare = None
    if args.compare:
        results = {args.controller: res}
        for name in CONTROLLERS:
            if name == args.controller:
                continue
            t0 = time.perf_counter()
            results[name] = run_trial(trial, models, tasks, controller_config(name), seed=args.seed,
                                      robot=robot_for(name))
            timing[f"compare_{name}_s"] = time.perf_counter() - t0
            write_json(out / f"metrics_{name}.json", results[name].metrics.to_dict())
            plot_session(results[name], out / f"session_{name}.png")
        compare = compare_table(results, out / "compare.md", out / "compare.json")
        outputs["compare"] = out / "compare.md"
        outputs["compare_json"] = out / "compare.json"
    timing["total_s"] = time.perf_counter() - t_start
    doc = {**res.metrics.to_dict(), "scenario_definition": sc.as_dict(), "trial": trial.as_dict(),
           "controller_parameters": res.config.as_dict(),
           "models": {n: str(models_dir / f"{n}.json") for n in tasks},
           "environment": environment(),
           "timing_s": {k: (round(v, 3) if isinstance(v, float) else v) for k, v in timing.items()},
           "outputs": {k: str(v) for k, v in outputs.items()}}
    write_json(outputs["metrics"], doc)
    print("\n".join(session_lines(res)))
    m = res.metrics
    extra = f"; rendering {video['render_s']:.1f} s apart" if video else ""
    print(f"real-time factor {m.real_time_factor}: {m.simulated_s:.1f} s simulated in "
          f"{m.loop_wall_s:.2f} s of control loop (physics, F/T, controller, person, recording){extra}; "
          f"by CPU time {m.real_time_factor_cpu} (the wall-time figure drops when other work shares the CPU)")
    if compare is not None:
        print("comparison (same scenario and seed):")
        print(f"  {'controller':<16} {'work J':>7} {'impulse Ns':>10} {'track m/s':>9} {'dev mm':>7}  "
              "targets  task at each release")
        for row in compare["rows"]:
            dev = row["max_deviation_m"]
            dev = "n/a" if dev is None else f"{1000 * dev:.2f}"
            print(f"  {row['controller']:<16} {row['human_work_J']:>7.2f} {row['human_impulse_Ns']:>10.1f} "
                  f"{row['tracking_error_rms_mps']:>9.4f} {dev:>7}  "
                  f"{'met' if row['passed'] else 'MISSED':<7}  "
                  f"{', '.join(row['recognized_at_release'])}")
    print("outputs:")
    for k, v in outputs.items():
        print(f"  {k:<14} {v}")
    print(f"wall time {timing['total_s']:.1f} s")
    return 0
