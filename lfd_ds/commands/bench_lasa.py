"""``lfd-ds bench lasa``: the LASA handwriting benchmark under the ds-opt protocol.

Fits the learner (``lfd_ds.SEDS`` with default settings unless told otherwise) on
demonstrations 1-4 of each shape, evaluates RMSE, e_dot, DTWD, SEA and Vrmse on train and
test, prints the summary with the anchors and the targets, and writes ``results.json``,
``results.md`` and ``grid.png`` into ``--out``. The benchmark itself is the library's
:mod:`lfd_ds.evaluation.lasa`; this module only parses the options and prints.
"""

from __future__ import annotations

import argparse
import ast
import sys

from lfd_ds.errors import ConfigError
from lfd_ds.evaluation.lasa import LearnerFactory, default_jobs, format_summary, resolve_shapes, run_benchmark

SMALL_RUN = 6  # up to this many shapes, one process is faster than spawning workers

SUMMARY = "LASA handwriting benchmark (ds-opt protocol): RMSE, e_dot, DTWD, SEA, Vrmse, fit time"
EXAMPLES = """\
  lfd-ds bench lasa --out lasa_out                          all 26 shapes, min(2, CPUs) jobs
  lfd-ds bench lasa --out /tmp/q --shapes Angle CShape      a quick look at two shapes (one process)
  lfd-ds bench lasa --out /tmp/t --jobs 1                   clean fit timing (one process)
  lfd-ds bench lasa --out /tmp/k --set n_components=6       non-default hyper-parameters
  lfd-ds bench lasa --out /tmp/b --learner linear           one stable linear DS (a floor)
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output folder for results.json, results.md and grid.png")
    parser.add_argument("--shapes", nargs="+", metavar="NAME",
                        help="shapes to run (case-insensitive; default: all 26 single-pattern shapes)")
    parser.add_argument("--jobs", type=int, default=None, metavar="N",
                        help=f"worker processes (default: min(2, CPUs) = {default_jobs()}, or 1 for up to "
                             f"{SMALL_RUN} shapes, where starting workers costs more than it saves); "
                             f"1 for clean timing")
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="random_state of every fit (default 0)")
    parser.add_argument("--learner", default="seds", metavar="SPEC",
                        help="'seds' (default, lfd_ds.SEDS), 'linear' (one stable linear DS) or "
                             "'module:callable' building an estimator")
    parser.add_argument("--set", dest="params", action="append", default=[], metavar="KEY=VALUE",
                        help="learner hyper-parameter (repeatable; VALUE is a Python literal or a string)")
    parser.add_argument("--no-figure", action="store_true", help="skip grid.png (faster)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--strict", action="store_true", help="exit with status 3 when a target is missed")


def _jobs(requested: int | None, n_shapes: int) -> int:
    if requested is None:
        return 1 if n_shapes <= SMALL_RUN else default_jobs()
    if requested < 1:
        raise ConfigError(f"--jobs: expected an integer >= 1, found {requested}")
    return requested


def _parse_params(items) -> dict:
    params = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip().isidentifier():
            raise ConfigError(f"--set: expected KEY=VALUE with KEY a parameter name, found {item!r}")
        try:
            value = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            value = raw
        params[key.strip()] = value
    return params


def run(args: argparse.Namespace) -> int:
    shapes = resolve_shapes(args.shapes)
    jobs = _jobs(args.jobs, len(shapes))
    factory = LearnerFactory(args.learner, _parse_params(args.params))
    result = run_benchmark(shapes, make_learner=factory, seed=args.seed, jobs=jobs, progress=not args.quiet)
    paths = result.write(args.out, figure=not args.no_figure)
    print(format_summary(result))
    print("\noutputs:")
    for name, path in paths.items():
        print(f"  {name:<13}{path}")
    failed = result.summary["failed"]
    for name, err in failed.items():
        print(f"lfd-ds bench lasa: shape {name} failed: {err}", file=sys.stderr)
    if failed:
        return 1
    if args.strict and not result.summary["targets_met"]:
        return 3
    return 0
