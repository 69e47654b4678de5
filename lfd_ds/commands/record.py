"""``lfd-ds record``: record demonstrations of a task with the scripted teleoperator on the simulated UR5."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tqdm import tqdm

from lfd_ds._version import __version__
from lfd_ds.actors import teleop
from lfd_ds.data.demos import DemoSet
from lfd_ds.data.tasks import FRAME, load_task
from lfd_ds.errors import ConfigError
from lfd_ds.robots.ft_sensor import FTSensorModel
from lfd_ds.robots.ur5 import UR5Sim

SUMMARY = "record demonstrations of a task on the simulated UR5 (scripted 6-D mouse teleoperator)"
EXAMPLES = """\
  lfd-ds record --task reach-left --n 25 --seed 0 --out demos
  lfd-ds record --task retreat --n 5 --seed 1 --out /tmp/demos --gui     watch it in the PyBullet window
  lfd-ds record --task path/to/my-task.toml --n 10 --seed 0 --out out
"""

#: The sensor chain the recordings are measured with (the authors' FT 300 chain).
RECORDING_SENSOR = "authors"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", required=True, help="task name (see tasks/) or path to a task .toml")
    parser.add_argument("--n", type=int, default=25, help="number of demonstrations (default 25)")
    parser.add_argument("--seed", type=int, default=0, help="seed; demonstration i depends on (seed, i) only")
    parser.add_argument("--out", required=True, help="output folder; the file is OUT/<task>.npz")
    parser.add_argument("--gui", action="store_true", help="show the PyBullet window (needs a display)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def command_line(args: argparse.Namespace) -> str:
    """The canonical command that makes this recording (stored as the file's ``source``)."""
    return f"lfd-ds record --task {args.task} --n {args.n} --seed {args.seed} --out {args.out}"


def run(args: argparse.Namespace) -> int:
    if args.n < 1:
        raise ConfigError(f"--n: expected at least 1 demonstration, found {args.n}")
    task = load_task(args.task)
    out = Path(args.out) / f"{task.name}.npz"
    sensor = FTSensorModel.authors()
    demos, infos = [], []
    interrupted = False
    with UR5Sim(gui=args.gui, seed=args.seed, workspace=task.workspace, sensor=sensor) as sim:
        if sim.gui:
            sim.add_marker(task.attractor, radius=0.02, rgba=(0.1, 0.7, 0.2, 1.0))
        bar = tqdm(total=args.n, desc=f"record {task.name}", unit="demo", disable=args.quiet,
                   file=sys.stderr)
        try:
            for i in range(len(demos), args.n):
                demo, info = teleop.record_demo(sim, task, args.seed, i)
                demos.append(demo)
                infos.append(info)
                bar.update(1)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            bar.close()
        rates = {"physics_hz": 1.0 / sim.physics_dt, "control_hz": 1.0 / sim.control_dt}
    if not demos:
        print("lfd-ds record: interrupted before the first demonstration finished; nothing written",
              file=sys.stderr)
        return 130
    if interrupted and out.exists():
        out = out.with_name(f"{task.name}.partial.npz")  # never replace a full recording by a partial one
    demo_set = DemoSet(
        demos, units={"time": "s", "position": "m", "velocity": "m/s", "force": "N", "torque": "N m",
                      "orientation": "quaternion (x, y, z, w)", "joint_positions": "rad"},
        frame=FRAME, rate_hz=rates["control_hz"], source=command_line(args), task=task.name,
        attractor=task.attractor,
        extra={
            "lfd_ds_version": __version__, "seed": args.seed, "n_requested": args.n,
            "n_recorded": len(demos), "interrupted": interrupted, **rates,
            "robot": "UR5 (CB3) + FT 300-like sensor and handle, lfd_ds/robots/assets/ur5.urdf",
            "wrench": "external wrench at the TCP in the base frame from the wrist F/T sensor, tool gravity "
                      "and inertia compensated, through the authors' sensor chain (FTSensorModel.authors())",
            "sensor": sensor.__dict__, "task_definition": task.as_dict(), "demonstrations": infos,
        },
    )
    demo_set.save(out)
    if interrupted:
        print(f"lfd-ds record: interrupted; saved the {len(demos)} finished of {args.n} demonstrations "
              f"to {out}", file=sys.stderr)
        return 130
    print(f"wrote {len(demos)} demonstrations of {task.name!r} to {out}")
    return 0
