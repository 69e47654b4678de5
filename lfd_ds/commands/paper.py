"""``lfd-ds paper``: reproduce the paper's simulations (one PNG and one JSON per figure)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from lfd_ds._io import atomic_path, write_json
from lfd_ds.evaluation.paper import FIGURES, available, load

SUMMARY = ("reproduce the paper's simulations (Figs. 5, 6, 7, 8, 14, 15) and its trained DS (Fig. 10): "
           "a PNG and a JSON of numbers each")
EXAMPLES = """\
  lfd-ds paper all --out paper_figures          every figure of this build
  lfd-ds paper fig6 --out paper_figures --seed 3
  lfd-ds paper fig5 fig15 --out /tmp/figs --save-arrays
  lfd-ds paper fig10 --models session_out/models  the session's task models (trained there if missing)
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("figures", nargs="+", metavar="FIGURE", choices=[*FIGURES, "all"],
                        help=f"which figures: {', '.join(FIGURES)} or all")
    parser.add_argument("--out", default="paper_figures", metavar="DIR",
                        help="output folder (default: paper_figures)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random disturbances (default: 0)")
    parser.add_argument("--models", metavar="DIR",
                        help="folder of the <task>.json models for fig10 (default OUT/models; missing "
                             "ones are trained there from the shipped demonstrations)")
    parser.add_argument("--save-arrays", action="store_true",
                        help="also write NAME.npz with the figure's time series")


def run(args: argparse.Namespace) -> int:
    names = list(available()) if "all" in args.figures else list(dict.fromkeys(args.figures))
    modules = {name: load(name) for name in names}  # fail early on a figure missing from this build
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    skipped = [n for n in FIGURES if n not in names and "all" in args.figures]
    for name, module in modules.items():
        params = {}
        if "models" in module.PARAMS:
            params["models"] = str(Path(args.models) if args.models else out / "models")
        t0 = time.perf_counter()
        result = module.run(seed=args.seed, **params)
        elapsed = time.perf_counter() - t0
        png = module.plot(result, out / f"{name}.png")
        js = write_json(out / f"{name}.json", result.to_json())
        if args.save_arrays:

            with atomic_path(out / f"{name}.npz") as tmp:
                np.savez_compressed(tmp, **result.arrays)
        print(f"{name}: {result.title} ({elapsed:.1f} s)")
        for line in result.summary:
            print(f"  {line}")
        print(f"  -> {png}, {js}")
    if skipped:
        print(f"(not in this build: {', '.join(skipped)})")
    return 0
