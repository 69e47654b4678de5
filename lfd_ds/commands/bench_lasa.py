"""``lfd-ds bench lasa``: the LASA handwriting benchmark under the ds-opt protocol.

Fits the learner (``lfd_ds.SEDS`` with default settings unless told otherwise) on
demonstrations 1-4 of each shape, evaluates RMSE, e_dot, DTWD, SEA and Vrmse on train and
test, prints the summary with the anchors and the targets, and writes ``results.json``,
``results.md`` and ``grid.png`` into ``--out``. See :mod:`lfd_ds.evaluation.lasa`.
"""

from __future__ import annotations

import argparse
import ast
import sys

from lfd_ds.errors import ConfigError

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
    from lfd_ds.evaluation.lasa import default_jobs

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
    from lfd_ds.evaluation.lasa import default_jobs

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


def format_summary(result) -> str:
    """The console summary: aggregates with anchors, per-shape table, targets."""
    from lfd_ds.evaluation._lasa_report import ANCHORS, LABELS, PER_DEMO_METRICS, PER_SHAPE_METRICS, UNITS, fmt, fmt_k, fmt_t

    s = result.summary
    L, env = s["learner"], s["environment"]
    src = L["source"]
    commit = (src.get("last_commit") or "?").split(" ")[0][:12]
    out = [f"LASA benchmark: {s['n_shapes']} shape(s), learner {L['spec']} "
           f"({'default settings' if L['default_settings'] else 'NON-default settings'}"
           f"{', ' + str(L['overrides']) if L.get('overrides') else ''}), seed {s['seed']}, "
           f"{env['jobs']} job(s) on {env['cpu_count']} CPUs, wall {s['wall_time_s']:.1f} s",
           f"learner source: {src.get('file', '?')} @ {commit}"
           f"{' + uncommitted changes' if src.get('uncommitted_changes') else ''}", ""]
    seds, o3 = ANCHORS["seds_ds_opt"], ANCHORS["lpvds_o3_independent"]
    head = f"{'metric':<14}{'split':<7}{'mean':>9}{'std':>9}{'median':>9}{'SEDS*':>9}{'LPV-O3*':>9}"
    out += [head, "-" * len(head)]
    for m in PER_SHAPE_METRICS + PER_DEMO_METRICS:
        for split in ("train", "test"):
            b = s[split]
            dig = 3 if m == "edot" else 2
            out.append(f"{LABELS[m] + ' [' + UNITS[m] + ']':<14}{split:<7}{fmt(b[m + '_mean'], dig):>9}"
                       f"{fmt(b[m + '_std'], dig):>9}{fmt(b[m + '_median'], dig):>9}"
                       f"{fmt(seds[split].get(m + '_mean'), dig):>9}"
                       f"{fmt(o3[split].get(m + '_mean'), dig):>9}")
    out += [f"K: mean {fmt(s['K_mean'])} ± {fmt(s['K_std'])}, median {fmt_k(s['K_median'])}, "
            f"range {fmt_k(s['K_min'])}-{fmt_k(s['K_max'])}",
            f"fit time [s]: median {fmt_t(s['fit_time_median_s'])}, mean {fmt_t(s['fit_time_mean_s'])}, "
            f"max {fmt_t(s['fit_time_max_s'])} (process CPU median {fmt_t(s['fit_cpu_median_s'])})",
            f"  note: {env['timing_note']}",
            f"certified: {s['n_certified']}/{s['n_shapes']}"
            + (f", {s['n_not_certified']} not certified" if s["n_not_certified"] else "")
            + (f", {s['n_certificate_unknown']} without a certificate" if s["n_certificate_unknown"] else "")
            + (f", {s['n_failed']} failed to fit" if s["n_failed"] else ""),
            f"* quoted, not re-run: SEDS* = {seds['label']} (ds-opt artefact, 26 shapes x 10 reps); "
            f"LPV-O3* = {o3['label']} (26 shapes x 2 reps)", ""]
    head = (f"{'shape':<17}{'K':>4}{'fit s':>7}{'cert':>6}{'RMSE tr':>9}{'RMSE te':>9}{'edot te':>9}"
            f"{'DTWD tr':>9}{'DTWD te':>9}{'SEA te':>9}{'Vrmse te':>9}")
    out += [head, "-" * len(head)]
    for r in result.records:
        if r["status"] != "ok":
            out.append(f"{r['shape']:<17}FAILED: {r['error'][:90]}")
            continue
        tr, te = r["train"], r["test"]
        out.append(f"{r['shape']:<17}{fmt_k(r['K']):>4}{fmt_t(r['fit_time_s']):>7}{fmt(r['certified']):>6}"
                   f"{fmt(tr['rmse']):>9}{fmt(te['rmse']):>9}{fmt(te['edot'], 3):>9}{fmt(tr['dtwd']):>9}"
                   f"{fmt(te['dtwd']):>9}{fmt(te['sea']):>9}{fmt(te['vrmse']):>9}")
    not_conv = sorted(set(s["train"]["rollouts_not_converged"]) | set(s["test"]["rollouts_not_converged"]))
    if not_conv:
        out.append(f"DTWD rollouts that hit the 3000-iteration limit: {', '.join(not_conv)}")
    scope = "" if s["targets_apply"] else (f" (only {s['n_shapes']} of 26 shapes: indicative, "
                                           f"the targets are on all 26)")
    if not L["default_settings"]:
        scope += " (non-default learner settings: the targets are for lfd_ds.SEDS defaults)"
    out += ["", f"targets{scope}:"]
    for t in s["targets"].values():
        if t["op"] == "==":
            val, thr = f"{s['n_certified']}/{s['n_shapes']}", ""
        else:
            shown = fmt_t(t["value"]) if t["unit"] == "s" else fmt(t["value"])
            val, thr = f"{shown} {t['unit']}", f" {t['op']} {fmt(t['threshold'])} {t['unit']}"
        verdict = "met" if t["met"] else "NOT met" + (f" ({t['reason']})" if t.get("reason") else "")
        out.append(f"  {t['label'] + thr:<34}{val:>14}   {verdict}")
    out.append(f"  {'all targets':<34}{'':>14}   {'met' if s['targets_met'] else 'NOT met'}")
    return "\n".join(out)


def run(args: argparse.Namespace) -> int:
    from lfd_ds.evaluation.lasa import LearnerFactory, resolve_shapes, run_benchmark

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
