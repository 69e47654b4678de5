"""``lfd-ds plot MODEL``: streamlines of a learned field with its demonstrations."""

from __future__ import annotations

import argparse
from pathlib import Path

from lfd_ds.data.demos import load_demos
from lfd_ds.ds.files import load_model
from lfd_ds.ds.plots import plot_field
from lfd_ds.plotting import save_figure

SUMMARY = "plot a model's field (streamlines, mixture ellipses, demonstrations) to a PNG"
EXAMPLES = """\
  lfd-ds plot models/reach-left.json                          -> models/reach-left.png
  lfd-ds plot models/reach-left.json --demos demos/reach-left.npz --out field.png
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="MODEL", help="model file (JSON)")
    parser.add_argument("--demos", help="demonstration file (.npz) to draw over the field")
    parser.add_argument("--out", help="output image (default: MODEL with the suffix .png)")


def run(args: argparse.Namespace) -> int:
    model = load_model(args.model)
    demos = load_demos(args.demos) if args.demos else None
    out = Path(args.out) if args.out else Path(args.model).with_suffix(".png")
    task = (model.training_ or {}).get("task")
    title = f"{task or Path(args.model).stem}: K={model.n_components_}, certified"
    fig = plot_field(model, demos=demos, title=title)
    save_figure(fig, out)
    print(f"wrote {out}")
    return 0
