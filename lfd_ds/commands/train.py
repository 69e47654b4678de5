"""``lfd-ds train``: learn a certified-stable DS per task from its demonstrations."""

from __future__ import annotations

import argparse

from lfd_ds.data.tasks import load_task, load_tasks
from lfd_ds.errors import ConfigError
from lfd_ds.experiments.training import train_task

SUMMARY = "learn a certified-stable DS (SEDS) for a task from its demonstrations; save model + field plot"
EXAMPLES = """\
  lfd-ds train --all --out models                      every task, from the shipped demos/
  lfd-ds train --task reach-left --out models
  lfd-ds train --task reach-left --demos my_demos/reach-left.npz --out models
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--task", help="task name (see tasks/)")
    which.add_argument("--all", action="store_true", help="train every task in tasks/")
    parser.add_argument("--demos", help="demonstration file (default: demos/<task>.npz); only with --task")
    parser.add_argument("--out", required=True,
                        help="output folder: <task>.json (model) and <task>.png (plot)")
    parser.add_argument("--seed", type=int, default=0, help="random_state of the learner (default 0)")
    parser.add_argument("--no-plot", action="store_true", help="skip the field plots")


def run(args: argparse.Namespace) -> int:
    if args.all and args.demos:
        raise ConfigError("--demos: expected together with --task (one file for one task), found with --all")
    names = list(load_tasks()) if args.all else [load_task(args.task).name]
    results = []
    for name in names:
        r = train_task(name, args.out, demos_path=args.demos, seed=args.seed, plot=not args.no_plot)
        results.append(r)
        plot = f", plot {r.plot_s:.2f} s -> {r.plot_path}" if r.plot_path else ""
        print(f"{name}: {r.n_demos} demonstrations, trained in {r.train_s:.2f} s (fit and certify "
              f"{r.fit_s:.2f} s, save {r.save_s:.2f} s) -> {r.model_path}{plot}")
    if len(results) > 1:
        total = sum(r.train_s for r in results)
        print(f"total training time for {len(results)} tasks: {total:.2f} s (target <= 5 s); "
              f"with plots {total + sum(r.plot_s for r in results):.2f} s")
    return 0
