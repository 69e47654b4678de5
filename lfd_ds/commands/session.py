"""``lfd-ds session``: the proactive-follower session on the simulated UR5 (the main job)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from lfd_ds._io import data_dir, write_json
from lfd_ds.data.demos import load_demos
from lfd_ds.data.tasks import load_tasks
from lfd_ds.errors import ConfigError, DataError
from lfd_ds.experiments.controllers import CONTROLLERS, controller_config
from lfd_ds.experiments.report.animation import write_animation
from lfd_ds.experiments.report.figures import plot_path3d, plot_session
from lfd_ds.experiments.report.tables import compare_table
from lfd_ds.experiments.report.text import session_lines
from lfd_ds.experiments.scenarios import load_scenario, shipped_scenarios
from lfd_ds.experiments.session import run_trial
from lfd_ds.experiments.training import ensure_models
from lfd_ds.experiments.trial import draw_trial
from lfd_ds.robots.reach import check_reachable

SUMMARY = ("run the proactive-follower session on the simulated UR5 (paper's Fig. 13): metrics, "
           "time-series figure, 3-D path, animation")
EXAMPLES = """\
  lfd-ds session                                   Fig. 13 scenario -> session_out/
  lfd-ds session --out run1 --seed 3               another draw of the scenario's variations
  lfd-ds session --compare                         also the paper's method and the fixed baselines
  lfd-ds session --scenario short --no-video       the short test scenario, no animation
  lfd-ds session --scenario my_cell.toml           a scenario file of your own (format: README)
  lfd-ds session --controller paper                the paper's method as published
  lfd-ds session --models models                   use (or train into) models/<task>.json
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
    parser.add_argument("--compare", action="store_true",
                        help="also run every other controller; write compare.md/.json")
    parser.add_argument("--models", help="folder of <task>.json models (default OUT/models; missing ones are "
                                         "trained there from the shipped demonstrations)")
    parser.add_argument("--no-video", action="store_true", help="skip the animation")


def run(args: argparse.Namespace) -> int:
    t_start = time.perf_counter()
    if args.seed < 0:
        raise ConfigError(f"--seed: expected a non-negative integer, found {args.seed}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = {name: check_reachable(task) for name, task in load_tasks().items()}
    sc = load_scenario(args.scenario)
    trial = draw_trial(sc, args.seed, tasks)
    models_dir = Path(args.models) if args.models else out / "models"
    t0 = time.perf_counter()
    models = ensure_models(models_dir, tasks, seed=0, log=lambda s: print(f"models: {s}"))
    t_models = time.perf_counter() - t0
    print(f"models: {', '.join(tasks)} from {models_dir} (re-certified on load, {t_models:.2f} s)")
    print(f"scenario {sc.name!r} (seed {args.seed}): {sc.duration:.0f} s simulated at 125 Hz control / 1 kHz "
          f"physics; {sc.description}")
    print(f"controller {args.controller!r}: {CONTROLLERS[args.controller]}")
    res = run_trial(trial, models, tasks, controller_config(args.controller), seed=args.seed, gui=args.gui)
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
            results[name] = run_trial(trial, models, tasks, controller_config(name), seed=args.seed)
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
