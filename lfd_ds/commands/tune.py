"""``lfd-ds tune``: choose the detector's tank (and the classifier threshold) from recorded logs."""

from __future__ import annotations

import argparse
import glob
import math

from lfd_ds._io import to_jsonable, write_json
from lfd_ds.data.wrench_logs import load_wrench_log
from lfd_ds.errors import ConfigError
from lfd_ds.experiments.controllers import CONTROL_HZ, DETECTOR, LEARNED_GATE
from lfd_ds.interaction.classifier import load_classifier
from lfd_ds.interaction.log_tuning import tune_from_logs

SUMMARY = "tune the guidance detector (E_m, E_t, P_d, classifier threshold) from recorded wrench logs"
EXAMPLES = """\
  lfd-ds tune --guidance logs/guide_*.npz --disturbances logs/bump_*.npz logs/cable.csv --delay 0.8
  lfd-ds tune --guidance run1/session.npz --disturbances run2/session.npz \\
              --classifier classifier/guidance.json
  (logs: session traces from lfd-ds session, npz with t and wrench/force, or CSV with t, fx, fy, fz)
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--guidance", nargs="+", required=True, help="logs of people guiding (files or globs)"
    )
    parser.add_argument(
        "--disturbances",
        nargs="*",
        default=[],
        help="logs of what must not count as guidance (files or globs)",
    )
    parser.add_argument("--delay", type=float, default=1.0, help="wanted detection delay (s, default 1.0)")
    parser.add_argument("--ratio", type=float, default=2.0, help="E_m / E_t of the candidates (default 2)")
    parser.add_argument("--classifier", help="also choose this classifier's threshold p_on")
    parser.add_argument(
        "--close-time",
        type=float,
        default=LEARNED_GATE["close_time"],
        help="how long p(guidance) must stay low before the gate closes (s, kept fixed; default "
        f"{LEARNED_GATE['close_time']:g}, the shipped gate's)",
    )
    leaky = "on" if LEARNED_GATE.get("leaky_confirm") else "off"
    parser.add_argument(
        "--leaky-confirm",
        choices=("on", "off"),
        default=leaky,
        help="whether the gate's confirmation counts up and down instead of restarting at a doubtful "
        f"window (default {leaky}, the shipped gate's)",
    )
    parser.add_argument("--json", metavar="PATH", help="also write the result as JSON")


def _expand(patterns: list[str]) -> list[str]:
    out: list[str] = []
    for p in patterns:
        hits = sorted(glob.glob(p))
        out += hits if hits else [p]
    return out


def _fmt(v) -> str:
    return "never" if v is None or not math.isfinite(v) else f"{v:.3f} s"


def _worst(values, logs, n: int = 5, largest: bool = False) -> list:
    """The ``n`` worst (value, log) pairs; the rest are in ``--json``."""
    pairs = list(zip(values, logs, strict=True))
    pairs.sort(key=lambda x: (-x[0] if largest else x[0]) if math.isfinite(x[0]) else -math.inf)
    return pairs[:n]


def run(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.delay) and args.delay > 0):
        raise ConfigError(f"--delay: expected a positive time (s), found {args.delay}")
    if not (math.isfinite(args.close_time) and args.close_time >= 0):
        raise ConfigError(f"--close-time: expected a time >= 0 (s), found {args.close_time}")
    dt = 1.0 / CONTROL_HZ
    guidance = [load_wrench_log(p) for p in _expand(args.guidance)]
    disturbances = [load_wrench_log(p) for p in _expand(args.disturbances)]
    clf = load_classifier(args.classifier) if args.classifier else None
    fixed = {k: DETECTOR[k] for k in ("mass", "damping", "max_velocity", "max_acceleration", "max_force")}
    res = tune_from_logs(
        [g.resampled(dt) for g in guidance],
        [d.resampled(dt) for d in disturbances],
        dt,
        delay=args.delay,
        ratio=args.ratio,
        classifier=clf,
        contacts=[g.resampled_contact(dt) for g in guidance],
        close_time=args.close_time,
        leaky_confirm=args.leaky_confirm == "on",
        **fixed,
    )
    print(
        f"{len(guidance)} guidance and {len(disturbances)} disturbance logs, "
        f"{res.candidates} candidate tanks "
        f"(virtual admittance M {fixed['mass']:g}, D {fixed['damping']:g} kept)"
    )
    print(
        f"chosen: E_m = {res.tank_size:g} J, E_t = {res.trigger:g} J, P_d = {res.dissipation:g} W "
        f"({'meets' if res.met else 'MISSES'} the wanted delay {args.delay:g} s)"
    )
    print(
        f"  detection delay: worst simulated {_fmt(res.worst_delay_s)}, "
        f"predicted {_fmt(res.predicted_delay_s)} "
        f"(step force of {res.guidance_force_N:.2f} N, the weakest log's early level)"
    )
    for d, g in _worst(res.delays_s, guidance, largest=True):
        print(f"    {g.source}: {_fmt(d)}")
    print(f"  margin against the disturbances (1 - max E / E_t): worst {res.margin:.3f}")
    for m, d in _worst(res.margins, disturbances):
        print(f"    {d.source}: {m:.3f}")
    if res.p_on is not None:
        gt = res.gated_tank
        print(
            f"with the classifier: E_m = {gt['tank_size']:g} J, E_t = {gt['trigger']:g} J, "
            f"P_d = {gt['dissipation']:g} W, p_on = {res.p_on:g}, confirm {res.confirm_time:g} s "
            f"({'meets' if res.gated_met else 'MISSES'} the wanted delay)"
        )
        print(
            f"  detection delay (h_eff >= 0.5): worst simulated {_fmt(max(res.gated_delays_s))}; "
            f"margin (1 - max h_eff / 0.5): worst {min(res.gated_margins):.3f}, "
            f"{sum(m <= 0 for m in res.gated_margins)} of {len(res.gated_margins)} disturbance logs detected"
        )
        for d, g in _worst(res.gated_delays_s, guidance, largest=True):
            print(f"    {g.source}: {_fmt(d)}")
        for m, d in _worst(res.gated_margins, disturbances):
            print(f"    {d.source}: {m:.3f}")
    if args.json:
        write_json(args.json, to_jsonable(res.as_dict()))
    return 0
