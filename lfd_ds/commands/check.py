"""``lfd-ds check MODEL``: re-check a model file's stability certificate."""

from __future__ import annotations

import argparse

from lfd_ds.ds.certificate import check_stability
from lfd_ds.ds.files import load_model

SUMMARY = "re-check a model file's Lyapunov certificate (exit 0 certified, 1 not)"
EXAMPLES = """\
  lfd-ds check models/reach-left.json
  lfd-ds check models/*.json --seed 3          other random test points
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("models", nargs="+", metavar="MODEL",
                        help="model file(s) written by lfd-ds train / model.save")
    parser.add_argument("--seed", type=int, default=None,
                        help="seed of the random test points (default: the model's random_state)")


def run(args: argparse.Namespace) -> int:
    status = 0
    for path in args.models:
        model = load_model(path, check=False)  # a malformed or tampered file raises: one line, exit 1
        seed = model.random_state if args.seed is None else args.seed
        report = check_stability(model, random_state=seed)
        if len(args.models) > 1:
            print(f"{path}:")
        print(report.summary())
        status = status or (0 if report.certified else 1)
    return status
