"""``lfd-ds classifier``: train, evaluate and probe the learned guidance classifier."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from lfd_ds._io import to_jsonable, write_json
from lfd_ds.data.tasks import load_tasks
from lfd_ds.errors import ConfigError
from lfd_ds.experiments.campaign import load_suite
from lfd_ds.experiments.controllers import DETECTOR, LEARNED_GATE, LEARNED_TANK, default_classifier_path
from lfd_ds.experiments.detection import (
    EVAL_SEEDS,
    HELD_OUT_FAMILIES,
    NOISE_AUGMENT,
    TRAIN_SEEDS,
    evaluate_classifier,
    feature_set,
    force_scenarios,
    generate_traces,
    load_logs,
    noise_range,
    recording_controller,
    recording_record,
    save_logs,
    train_classifier,
)
from lfd_ds.experiments.probing import probe_study
from lfd_ds.experiments.report.detection import probe_markdown, write_evaluation
from lfd_ds.experiments.training import ensure_models
from lfd_ds.interaction.classifier import FORCE_SHAPE_FEATURES, load_classifier
from lfd_ds.robots.reach import check_reachable

SUMMARY = "train, evaluate or probe the learned guidance classifier (two-class: a person guides, or not)"
EXAMPLES = """\
  lfd-ds classifier train --out classifier                 generate data, fit, write classifier/guidance.json
  lfd-ds classifier train --out clf --logs clf/logs         also keep the training sessions as wrench logs
  lfd-ds classifier eval --out classifier_eval             held-out seeds and families, against the tank
  lfd-ds classifier eval --classifier my/guidance.json --seeds 300 301 --out ev
  lfd-ds classifier probe --out probe                      what would separate a weak hand from a cable
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--suite", default="default", help="suite whose families make the data (default default)"
    )
    common.add_argument(
        "--held-out",
        nargs="*",
        default=list(HELD_OUT_FAMILIES),
        help=f"families kept out of training (default: {', '.join(HELD_OUT_FAMILIES)})",
    )
    common.add_argument("--models", help="folder of the task models (default OUT/models; trained if missing)")
    common.add_argument("--jobs", type=int, help="worker processes (default: one per core)")
    common.add_argument("--out", required=True, help="output folder")
    t = sub.add_parser("train", parents=[common], help="generate training data and fit the classifier")
    t.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=list(TRAIN_SEEDS),
        help=f"training seeds (default {' '.join(map(str, TRAIN_SEEDS))}; no campaign reports them)",
    )
    t.add_argument("--hidden", type=int, default=16, help="hidden units (0: logistic regression)")
    t.add_argument("--logs", help="also write the training sessions as wrench logs here (for lfd-ds tune)")
    t.add_argument(
        "--noise",
        type=float,
        nargs=2,
        metavar=("LOW", "HIGH"),
        help="also show every second training session through a noisier sensor: white noise of a "
        "standard deviation drawn from LOW..HIGH N per axis added to its force (e.g. "
        f"{NOISE_AUGMENT[0]:g} {NOISE_AUGMENT[1]:g}; default off, as for the shipped classifier: "
        "docs/learned-detection.md, 'A noisier sensor in training')",
    )
    t.add_argument(
        "--features",
        default="force-shape",
        metavar="SET",
        help="the classifier's features: force-shape (default, as the shipped classifier), "
        "noise-robust (the slew of the 50 ms low-passed force instead of the raw samples': "
        "docs/learned-detection.md, 'The sensor's noise in the features'), or names from "
        "lfd_ds.interaction.features separated by commas",
    )
    t.add_argument(
        "--from-logs",
        metavar="DIR",
        help="fit on labelled wrench logs (npz with t, force, contact) instead of simulating",
    )
    e = sub.add_parser("eval", parents=[common], help="evaluate on held-out seeds and families")
    e.add_argument("--classifier", help=f"classifier file (default {default_classifier_path()})")
    e.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=list(EVAL_SEEDS),
        help=f"evaluation seeds (default {' '.join(map(str, EVAL_SEEDS))})",
    )
    e.add_argument(
        "--bias-steps",
        choices=("on", "off"),
        default="on",
        help="the bias estimate's offset-step rule while the sessions are recorded: on (default), as "
        "the guarded controllers run; off, as the training sessions were recorded",
    )
    p = sub.add_parser("probe", help="probe hands and cables with a small motion: does the force answer?")
    p.add_argument("--seeds", type=int, default=10, help="seeds per case (default 10)")
    p.add_argument("--out", required=True, help="output folder")


def _models(args) -> str:
    folder = Path(args.models) if args.models else Path(args.out) / "models"
    ensure_models(folder, {n: check_reachable(t) for n, t in load_tasks().items()})
    return str(folder)


def run(args: argparse.Namespace) -> int:
    if getattr(args, "jobs", None) is not None and args.jobs < 1:
        raise ConfigError(f"--jobs: expected at least 1, found {args.jobs}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.action == "probe":
        if args.seeds < 1:
            raise ConfigError(f"--seeds: expected at least 1, found {args.seeds}")
        res = probe_study(range(args.seeds))
        write_json(out / "probe.json", to_jsonable(res))
        print(probe_markdown(res).strip())
        print(f"outputs: {out / 'probe.json'}")
        return 0
    if args.action == "train":
        noise = None if args.noise is None else noise_range(args.noise)   # refused before simulating
        features = feature_set(args.features)                             # so is an unknown feature
        t0 = time.perf_counter()
        given = load_logs(args.from_logs) if args.from_logs else None
        models = "" if given is not None else _models(args)
        clf, report, traces = train_classifier(
            args.suite,
            models,
            held_out=args.held_out,
            seeds=args.seeds,
            tank=LEARNED_TANK,
            jobs=args.jobs,
            hidden=args.hidden,
            traces=given,
            noise=noise,
            # the default as None: such a file names no features, as every file before the option did
            features=None if features == FORCE_SHAPE_FEATURES else features,
        )
        path = clf.save(out / "guidance.json")
        if given is None:  # what recorded the sessions (logs from elsewhere carry no such record)
            write_json(out / "recorded_with.json", to_jsonable(recording_record()))
        total = time.perf_counter() - t0
        print(
            f"trained on {report['sessions']} sessions ({report['scenarios']} scenarios x seeds "
            f"{report['seeds']}), {report['samples']} windows, held out: "
            f"{', '.join(report['held_out_families'])}"
            + ("" if report["converged"] else "; the optimiser stopped at max_iter")
        )
        print(
            f"data {report['data_s']:.1f} s, fit {report['fit_s']:.1f} s, total {total:.1f} s; "
            "training accuracy "
            f"{100 * report['train_accuracy']:.1f} %"
        )
        if args.logs:
            n = save_logs(traces, args.logs)
            print(
                f"wrote {n['guidance']} guidance and {n['disturbances']} disturbance logs under {args.logs}"
            )
        print(f"wrote {path}")
        return 0
    clf = load_classifier(args.classifier or default_classifier_path())
    scenarios = force_scenarios(load_suite(args.suite))
    recorder = recording_controller().replace(bias_steps=args.bias_steps == "on")
    traces = generate_traces(scenarios, args.seeds, _models(args), jobs=args.jobs, controller=recorder)
    ev = evaluate_classifier(
        clf, traces, tank=LEARNED_TANK, gate=LEARNED_GATE, reference_tank=DETECTOR, held_out=args.held_out
    )
    ev["seeds"] = list(args.seeds)
    ev["bias_steps"] = recorder.bias_steps
    files = write_evaluation(ev, out)
    print(open(files["md"], encoding="utf-8").read().strip())
    print(f"outputs: {', '.join(str(v) for v in files.values())}")
    return 0
