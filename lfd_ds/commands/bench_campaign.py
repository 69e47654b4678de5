"""``lfd-ds bench campaign``: campaign throughput in sessions per minute per core.

Runs the scenarios of a suite one after the other in this process (one core, no rendering), each
session with its reference run as a campaign does, and prints sessions per minute per core and
simulated seconds per wall second. A campaign on N cores (``lfd-ds campaign --jobs N``) runs at
most N times as many; worker start-up and model loading come on top. Timings depend on the
machine and its load.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from lfd_ds._io import write_json
from lfd_ds.data.tasks import load_tasks
from lfd_ds.errors import ConfigError
from lfd_ds.experiments.campaign import load_suite, shipped_suites
from lfd_ds.experiments.controllers import CONTROLLERS, controller_config
from lfd_ds.experiments.session import run_trial
from lfd_ds.experiments.training import ensure_models
from lfd_ds.experiments.trial import draw_trial
from lfd_ds.robots.reach import check_reachable

SUMMARY = "campaign throughput: sessions per minute per core (rendering excluded)"
EXAMPLES = """\
  lfd-ds bench campaign                          the smoke suite, seed 0, proposed controller
  lfd-ds bench campaign --suite default --runs 12 --models models
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--suite", default="smoke", help=f"suite ({', '.join(shipped_suites())} or a folder)")
    parser.add_argument(
        "--runs", type=int, help="number of sessions (default: every scenario of the suite once)"
    )
    parser.add_argument("--controller", default="proposed", choices=list(CONTROLLERS))
    parser.add_argument(
        "--models", help="folder of the task models (default: a temporary one, trained first)"
    )
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")


def run(args: argparse.Namespace) -> int:
    scenarios = load_suite(args.suite)
    n = len(scenarios) if args.runs is None else args.runs
    if n < 1:
        raise ConfigError(f"--runs: expected at least 1, found {n}")
    tasks = {k: check_reachable(t) for k, t in load_tasks().items()}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        models = ensure_models(Path(args.models) if args.models else Path(tmp), tasks)
    load_s = time.perf_counter() - t0
    config = controller_config(args.controller)
    picks = [scenarios[i % len(scenarios)] for i in range(n)]
    simulated = loops = 0.0
    cpu0, wall0 = time.process_time(), time.perf_counter()
    for k, sc in enumerate(picks):
        res = run_trial(
            draw_trial(sc, k // len(scenarios), tasks), models, tasks, config, seed=k // len(scenarios)
        )
        runs_here = 2 if res.reference is not None else 1
        simulated += res.timing["simulated_s"] * runs_here
        loops += res.timing["loop_s"] + res.timing.get("reference_s", 0.0)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    fig = {
        "suite": str(args.suite),
        "sessions": n,
        "controller": args.controller,
        "wall_s": round(wall, 3),
        "cpu_s": round(cpu, 3),
        "sessions_per_minute_per_core": round(60.0 * n / cpu, 2),
        "sessions_per_minute_wall": round(60.0 * n / wall, 2),
        "simulated_s_per_wall_s": round(simulated / wall, 2),
        "model_loading_s": round(load_s, 3),
        "note": "each session includes its reference run when it has disturbances or faults",
    }
    print(
        f"{n} sessions of suite {args.suite!r} ({args.controller}) in {wall:.1f} s wall, {cpu:.1f} s CPU "
        f"(one core, no rendering; models loaded in {load_s:.1f} s, not counted)"
    )
    print(
        f"  {fig['sessions_per_minute_per_core']} sessions per minute per core (CPU time); "
        f"{fig['sessions_per_minute_wall']} per minute of wall time"
    )
    print(f"  {fig['simulated_s_per_wall_s']} simulated seconds per wall second, reference runs included")
    if args.json:
        write_json(args.json, fig)
    return 0
