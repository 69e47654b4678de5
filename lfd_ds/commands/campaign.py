"""``lfd-ds campaign``: every scenario of a suite, times seeds, times controllers; resumable."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tqdm import tqdm

from lfd_ds.errors import ConfigError
from lfd_ds.experiments.campaign import (
    ALL_CONTROLLERS,
    campaign_runs,
    load_suite,
    read_rows,
    run_campaign,
    shipped_suites,
)
from lfd_ds.experiments.controllers import CONTROLLERS, DEFAULT_DETECTOR, DETECTOR_KINDS, with_detector
from lfd_ds.experiments.report.campaign import environment_note, plot_campaign, write_summary

SUMMARY = "stress campaign: a suite of scenarios x seeds x controllers, locally or on a Dask cluster"
EXAMPLES = """\
  lfd-ds campaign --suite smoke --out camp_smoke                 about 20 s on 2 cores
  lfd-ds campaign --suite default --seeds 3 --controller all --out camp
  lfd-ds campaign --suite my_scenarios/ --seeds 5 --jobs 4 --out camp2
  lfd-ds campaign --suite default --scheduler tcp://10.0.0.5:8786 --out camp   runs on a Dask cluster
  (re-running the same command skips the runs already in OUT/runs.jsonl)
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--suite",
        default="smoke",
        help=f"a shipped suite ({', '.join(shipped_suites())}) or a folder of scenario files (default smoke)",
    )
    parser.add_argument("--seeds", type=int, default=1, help="seeds 0..N-1 per scenario (default 1)")
    parser.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument(
        "--controller",
        default="proposed",
        help=f"one of {', '.join(CONTROLLERS)}, a comma-separated list, or 'all' (default proposed)",
    )
    parser.add_argument(
        "--detector",
        choices=list(DETECTOR_KINDS),
        help=f"guidance detector of the proposed controller in the list (default {DEFAULT_DETECTOR}; "
        "--controller all runs both)",
    )
    parser.add_argument("--jobs", type=int, help="local worker processes (default: one per core)")
    parser.add_argument("--scheduler", help="address of a Dask distributed scheduler (extra 'dist')")
    parser.add_argument("--models", help="folder of the task models (default OUT/models; trained if missing)")
    parser.add_argument(
        "--out", required=True, help="output folder: runs.jsonl, summary.json/.md, campaign.png"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _controllers(text: str) -> list[str]:
    if text == "all":
        return list(ALL_CONTROLLERS)
    names = [c.strip() for c in text.split(",") if c.strip()]
    bad = [c for c in names if c not in CONTROLLERS]
    if not names or bad:
        raise ConfigError(
            f"--controller: expected one of {list(CONTROLLERS)}, a comma-separated list or 'all', "
            f"found {text!r}"
        )
    return names


def run(args: argparse.Namespace) -> int:
    if args.seeds < 1:
        raise ConfigError(f"--seeds: expected at least 1, found {args.seeds}")
    if args.jobs is not None and args.jobs < 1:
        raise ConfigError(f"--jobs: expected at least 1, found {args.jobs}")
    if args.first_seed < 0:
        raise ConfigError(f"--first-seed: expected a non-negative integer, found {args.first_seed}")
    controllers = _controllers(args.controller)
    if args.controller != "all":
        controllers = list(dict.fromkeys(with_detector(c, args.detector) for c in controllers))
    scenarios = load_suite(args.suite)
    runs = campaign_runs(scenarios, range(args.first_seed, args.first_seed + args.seeds), controllers)
    out = Path(args.out)
    print(
        f"campaign: {len(scenarios)} scenarios x {args.seeds} seeds x {len(controllers)} controllers = "
        f"{len(runs)} runs -> {out}"
    )
    bar = tqdm(total=len(runs), desc="campaign", unit="run", disable=args.quiet, file=sys.stderr)
    interrupted = False

    def progress(done: int, total: int, row: dict) -> None:
        if bar.n == 0 and total < len(runs):
            bar.update(len(runs) - total)  # already in runs.jsonl
        bar.set_postfix_str(
            f"{row['scenario']} s{row['seed']} {row['controller']}: "
            f"{'ok' if row.get('passed') else 'MISSED'}",
            refresh=False,
        )
        bar.update(1)

    try:
        res = run_campaign(
            runs, out, models_dir=args.models, jobs=args.jobs, scheduler=args.scheduler, progress=progress
        )
    except KeyboardInterrupt:
        interrupted = True
        res = None
    finally:
        bar.close()
    keys = {s.key for s in runs}                   # once: a key hashes its scenario
    rows = [r for r in read_rows(out / "runs.jsonl") if r.get("key") in keys]
    if not rows:
        print("campaign: nothing finished yet", file=sys.stderr)
        return 130 if interrupted else 1
    summary = write_summary(rows, out, title=f"Campaign '{Path(str(args.suite)).name}'")
    plot_campaign(rows, out / "campaign.png")
    if res is not None:
        print(
            f"ran {res.ran} runs ({res.skipped} already done) in {res.wall_s:.0f} s on {res.backend} "
            f"({res.jobs} jobs)"
        )
    for c in summary["controllers"]:
        pc = summary["per_controller"][c]
        print(f"  {c:<16} {pc['passed']}/{pc['runs']} runs met every target")
    if summary["errors"]:
        print(f"  {len(summary['errors'])} runs crashed (see summary.md)")
    note = environment_note(summary)
    if note:
        print(f"  note: {note}")
    print(
        f"outputs: {out / 'runs.jsonl'}, {out / 'summary.md'}, {out / 'summary.json'}, {out / 'campaign.png'}"
    )
    if interrupted:
        print(
            "lfd-ds campaign: interrupted; the finished runs are kept (re-run the command to go on)",
            file=sys.stderr,
        )
        return 130
    return 0
