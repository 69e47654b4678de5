"""The ``lfd-ds`` command line.

Each subcommand lives in its own module under :mod:`lfd_ds.commands` and provides

``SUMMARY``   one line for the command list;
``EXAMPLES``  example invocations shown by ``--help``;
``add_arguments(parser)``  its options;
``run(args) -> int``  the work (heavy imports happen here, not at module import).

Errors raised on purpose (:class:`~lfd_ds.errors.LfdDsError`) and other failures become
one readable line on stderr and a non-zero exit status; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from lfd_ds._version import __version__
from lfd_ds.errors import LfdDsError

# subcommand -> module, in the order of the data's way through the package
COMMANDS: dict[str, str] = {
    "record": "lfd_ds.commands.record",
    "train": "lfd_ds.commands.train",
    "check": "lfd_ds.commands.check",
    "plot": "lfd_ds.commands.plot",
    "session": "lfd_ds.commands.session",
    "campaign": "lfd_ds.commands.campaign",
    "classifier": "lfd_ds.commands.classifier",
    "tune": "lfd_ds.commands.tune",
    "paper": "lfd_ds.commands.paper",
    "bench": "lfd_ds.commands.bench",
}

EPILOG = """\
examples:
  lfd-ds session                          run the proactive-follower session (the main job)
  lfd-ds campaign --suite smoke --out c   stress the interaction over a suite of scenarios
  lfd-ds paper all --out paper_figures    reproduce the paper's figures
  lfd-ds record --task reach-left --n 25 --seed 0 --out demos
  lfd-ds train --all --out models
  lfd-ds check models/reach-left.json
  lfd-ds bench tick

run 'lfd-ds COMMAND --help' for the options of a command.
"""


def _load(module_name: str):
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name == module_name:  # the command is not part of this build
            return None
        raise


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand."""
    parser = argparse.ArgumentParser(
        prog="lfd-ds",
        description="Learned, certified-stable dynamical systems and human-guidance detection "
                    "for physical human-robot interaction.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"lfd-ds {__version__}")
    parser.add_argument("--debug", action="store_true", help="show full tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module_name in COMMANDS.items():
        module = _load(module_name)
        if module is None:
            continue
        p = sub.add_parser(
            name, help=module.SUMMARY, description=module.SUMMARY,
            epilog="examples:\n" + module.EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="show full tracebacks on errors")
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``lfd-ds``; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_help()
        return 2
    debug = getattr(args, "debug", False)
    prog = f"lfd-ds {args.command}"
    try:
        status = args._run(args)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except LfdDsError as exc:
        if debug:
            raise
        print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except OSError as exc:
        if debug:
            raise
        print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except Exception as exc:  # noqa: BLE001 - the CLI never shows a bare traceback
        if debug:
            raise
        print(f"{prog}: internal error: {type(exc).__name__}: {_one_line(exc)} "
              f"(run with --debug for the traceback)", file=sys.stderr)
        return 1
    return int(status or 0)


def _one_line(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    return " ".join(text.split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
