"""``lfd-ds bench``: benchmarks that print their figures.

Each benchmark lives in its own module with the same protocol as a subcommand
(``SUMMARY``, ``EXAMPLES``, ``add_arguments``, ``run``).
"""

from __future__ import annotations

import argparse
import importlib

SUMMARY = "run a benchmark and print its figures (tick, sim, lasa, campaign)"
EXAMPLES = """\
  lfd-ds bench tick                       controller step timing (median, p99)
  lfd-ds bench sim                        UR5 simulation real-time factor
  lfd-ds bench lasa --out lasa_out        LASA handwriting benchmark
  lfd-ds bench lasa --out lasa_out --shapes Angle CShape
  lfd-ds bench campaign                   campaign throughput (sessions per minute per core)
"""

BENCHMARKS: dict[str, str] = {
    "tick": "lfd_ds.commands.bench_tick",
    "sim": "lfd_ds.commands.bench_sim",
    "lasa": "lfd_ds.commands.bench_lasa",
    "campaign": "lfd_ds.commands.bench_campaign",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="benchmark", metavar="BENCHMARK", required=True)
    for name, module_name in BENCHMARKS.items():
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name == module_name:
                continue
            raise
        p = sub.add_parser(name, help=module.SUMMARY, description=module.SUMMARY,
                           epilog="examples:\n" + module.EXAMPLES,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(p)
        p.set_defaults(_bench_run=module.run)


def run(args: argparse.Namespace) -> int:
    return args._bench_run(args)
