"""What a campaign reports, from its ``runs.jsonl`` rows alone.

* :func:`summarize`: pass rate per family and level (and per family) for each controller, the
  worst case of each metric with its scenario and seed, the failing targets and the runs that
  crashed;
* :func:`write_summary`: ``summary.json`` and ``summary.md``;
* :func:`plot_campaign`: ``campaign.png``: pass rate per family, the detection-latency
  distributions, and false detections against latency.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from lfd_ds._environment import environment_key
from lfd_ds._io import atomic_write_text, write_json
from lfd_ds.experiments.report.figures import task_color
from lfd_ds.plotting import pyplot, save_figure

__all__ = ["summarize", "write_summary", "plot_campaign", "WORST"]

#: Metrics whose worst case the summary reports: name -> (row path, "max" or "min", unit).
WORST = {
    "false_detections": ("false_detections", "max", ""),
    "max_deviation_m": ("max_deviation_m", "max", "m"),
    "detection_latency_s": ("detection_latency_s", "max", "s"),
    "goal_error_m": ("goal_error_m", "max", "m"),
    "wrong_switches": ("wrong_switches", "max", ""),
    "final_error_m": ("final_error_m", "max", "m"),
    "human_impulse_total_Ns": ("human_impulse_total_Ns", "max", "N s"),
}
_CONTROLLER_COLORS = {
    "proposed": "tab:green",
    "paper": "tab:blue",
    "admittance-low": "tab:orange",
    "admittance-high": "tab:red",
    "impedance": "tab:purple",
}


def _values(row: dict, key: str) -> list[float]:
    m = row.get("metrics") or {}
    v = m.get(key)
    vals = v if isinstance(v, list) else [v]
    return [float(a) for a in vals if isinstance(a, (int, float)) and math.isfinite(a)]


def _controllers(rows) -> list[str]:
    seen = []
    for r in rows:
        if r["controller"] not in seen:
            seen.append(r["controller"])
    return seen


def summarize(rows: list[dict]) -> dict:
    """The campaign summary (see the module docstring) as a JSON-ready dict."""
    controllers = _controllers(rows)
    levels: dict = defaultdict(lambda: defaultdict(lambda: {"runs": 0, "passed": 0, "failed_targets": {}}))
    families: dict = defaultdict(lambda: defaultdict(lambda: {"runs": 0, "passed": 0}))
    for r in rows:
        cell = levels[(r["family"], r["level"])][r["controller"]]
        cell["runs"] += 1
        cell["passed"] += bool(r.get("passed"))
        for k in r.get("failed_targets") or []:
            cell["failed_targets"][k] = cell["failed_targets"].get(k, 0) + 1
        fam = families[r["family"]][r["controller"]]
        fam["runs"] += 1
        fam["passed"] += bool(r.get("passed"))
    worst: dict = {c: {} for c in controllers}
    for c in controllers:
        mine = [r for r in rows if r["controller"] == c and r.get("metrics")]
        for name, (key, how, unit) in WORST.items():
            best = None
            for r in mine:
                for v in _values(r, key):
                    if best is None or (v > best[0] if how == "max" else v < best[0]):
                        best = (v, r)
            worst[c][name] = (
                None
                if best is None
                else {
                    "value": best[0],
                    "unit": unit,
                    "scenario": best[1]["scenario"],
                    "seed": best[1]["seed"],
                    "family": best[1]["family"],
                    "level": best[1]["level"],
                }
            )
        statuses = [s for r in mine for s in (r["metrics"].get("detection_status") or [])]
        worst[c]["already_compliant_guidances"] = statuses.count("already compliant")
        worst[c]["missed_guidances"] = statuses.count("missed")

    def rate(cell):
        return None if not cell["runs"] else round(cell["passed"] / cell["runs"], 4)

    return {
        "controllers": controllers,
        "runs": len(rows),
        "passed": sum(bool(r.get("passed")) for r in rows),
        "per_controller": {
            c: {
                "runs": sum(r["controller"] == c for r in rows),
                "passed": sum(bool(r.get("passed")) for r in rows if r["controller"] == c),
            }
            for c in controllers
        },
        "per_level": [
            {
                "family": f,
                "level": lv,
                **{
                    c: {**levels[(f, lv)][c], "pass_rate": rate(levels[(f, lv)][c])}
                    for c in controllers
                    if levels[(f, lv)][c]["runs"]
                },
            }
            for (f, lv) in sorted(levels)
        ],
        "per_family": [
            {
                "family": f,
                **{
                    c: {**families[f][c], "pass_rate": rate(families[f][c])}
                    for c in controllers
                    if families[f][c]["runs"]
                },
            }
            for f in sorted(families)
        ],
        "worst": worst,
        "errors": [
            {"scenario": r["scenario"], "seed": r["seed"], "controller": r["controller"], "error": r["error"]}
            for r in rows
            if r.get("error")
        ],
        "wall_s_total": round(sum(float(r.get("wall_s") or 0) for r in rows), 2),
        "environments": environments(rows),
    }


def environments(rows: list[dict]) -> list[dict]:
    """The software environments the rows were computed in (``lfd_ds._environment``), most rows
    first: ``[{"environment": dict or None, "runs": n}, ...]``. More than one means the rows of
    one table were not all computed with the same package versions (a campaign resumed on
    another machine), so a seed need not give the same row in both."""
    envs, counts = {}, Counter()
    for r in rows:
        key = environment_key(r.get("environment"))
        envs.setdefault(key, r.get("environment") or None)
        counts[key] += 1
    return [{"environment": envs[key], "runs": n} for key, n in counts.most_common()]


def environment_note(summary: dict) -> str | None:
    """One line when the rows come from more than one software environment, else None."""
    envs = summary.get("environments") or []
    if len(envs) < 2:
        return None
    recorded = [e["environment"] for e in envs if e["environment"] is not None]
    keys = sorted({k for env in recorded for k in env})
    differ = [k for k in keys if len({str(env.get(k)) for env in recorded}) > 1]   # what tells them apart
    parts = [f"{e['runs']} runs: " + ("no environment recorded" if e["environment"] is None else
                                     ", ".join(f"{k} {e['environment'].get(k)}" for k in differ))
             for e in envs]
    return (f"rows from {len(envs)} software environments (a seed's row may differ between them): "
            + "; ".join(parts))


def _cell(d: dict | None) -> str:
    if not d:
        return ""
    return f"{d['passed']}/{d['runs']}"


def _fmt_worst(w: dict | None) -> str:
    if w is None:
        return "n/a"
    v, unit = w["value"], w["unit"]
    shown = f"{1000 * v:.3g} mm" if unit == "m" else (f"{v:.3g} {unit}".strip() if unit else f"{v:g}")
    return f"{shown} ({w['scenario']}, seed {w['seed']})"


def to_markdown(summary: dict, title: str = "Campaign") -> str:
    """The summary as markdown tables: pass counts per family and level, worst cases, errors."""
    cs = summary["controllers"]
    lines = [
        f"# {title}",
        "",
        f"{summary['passed']} of {summary['runs']} runs met every behaviour target "
        f"(sum of run wall times {summary['wall_s_total']:.0f} s).",
        "",
        *([f"**Note:** {note}.", ""] if (note := environment_note(summary)) else []),
        "## Pass rate per family",
        "",
        "| family | " + " | ".join(cs) + " |",
        "|---|" + "---|" * len(cs),
    ]
    for row in summary["per_family"]:
        lines.append(
            f"| {row['family']} | "
            + " | ".join(
                (f"{100 * row[c]['pass_rate']:.0f} % ({_cell(row[c])})" if c in row else "") for c in cs
            )
            + " |"
        )
    lines += [
        "",
        "## Runs that met every target, per family and level",
        "",
        "| family | level | " + " | ".join(cs) + " |",
        "|---|---|" + "---|" * len(cs),
    ]
    for row in summary["per_level"]:
        cells = []
        for c in cs:
            if c not in row:
                cells.append("")
                continue
            cell = row[c]
            why = ", ".join(f"{k} {n}" for k, n in sorted(cell["failed_targets"].items()))
            cells.append(_cell(cell) + (f" ({why})" if why else ""))
        lines.append(f"| {row['family']} | {row['level']} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Worst case of each metric",
        "",
        "| metric | " + " | ".join(cs) + " |",
        "|---|" + "---|" * len(cs),
    ]
    for name in WORST:
        lines.append(
            f"| {name} | " + " | ".join(_fmt_worst(summary["worst"][c].get(name)) for c in cs) + " |"
        )
    for name in ("already_compliant_guidances", "missed_guidances"):
        lines.append(
            f"| {name.replace('_', ' ')} | " + " | ".join(str(summary["worst"][c][name]) for c in cs) + " |"
        )
    if summary["errors"]:
        lines += ["", "## Runs that crashed", ""]
        lines += [
            f"* {e['scenario']} seed {e['seed']} {e['controller']}: {e['error']}" for e in summary["errors"]
        ]
    return "\n".join(lines) + "\n"


def write_summary(rows: list[dict], out: str | Path, title: str = "Campaign") -> dict:
    """Write ``summary.json`` and ``summary.md`` into ``out``; returns the summary."""
    out = Path(out)
    summary = summarize(rows)
    write_json(out / "summary.json", summary)
    atomic_write_text(out / "summary.md", to_markdown(summary, title))
    return summary


def plot_campaign(rows: list[dict], path: str | Path, dpi: int = 110) -> Path:
    """``campaign.png``: pass rate per family and controller, latency distributions, false
    detections against latency."""
    plt = pyplot()
    summary = summarize(rows)
    cs = summary["controllers"]
    fams = [r["family"] for r in summary["per_family"]]
    fig, (ax_p, ax_l, ax_s) = plt.subplots(1, 3, figsize=(16, 5.2), gridspec_kw={"width_ratios": [2.2, 1, 1]})
    width = 0.8 / max(1, len(cs))
    x = np.arange(len(fams))
    for i, c in enumerate(cs):
        rates = [
            100 * (row[c]["pass_rate"] if c in row and row[c]["pass_rate"] is not None else np.nan)
            for row in summary["per_family"]
        ]
        ax_p.bar(
            x + (i - (len(cs) - 1) / 2) * width,
            rates,
            width,
            label=c,
            color=_CONTROLLER_COLORS.get(c, task_color(c, i)),
        )
    ax_p.set_xticks(x, fams, rotation=35, ha="right", fontsize=8)
    ax_p.set_ylabel("runs meeting every target (%)")
    ax_p.set_ylim(0, 105)
    ax_p.legend(fontsize=8, ncol=min(5, len(cs)), loc="lower left")
    ax_p.set_title("pass rate per family")
    data, labels = [], []
    for c in cs:
        lat = [v for r in rows if r["controller"] == c for v in _values(r, "detection_latency_s")]
        if lat:
            data.append(lat)
            labels.append(c)
    if data:
        ax_l.boxplot(data, showfliers=True)
        ax_l.set_xticks(range(1, len(labels) + 1), labels, rotation=30, ha="right", fontsize=8)
    else:
        ax_l.text(0.5, 0.5, "no detector", transform=ax_l.transAxes, ha="center")
    ax_l.axhline(1.0, color="k", ls=":", lw=0.8)
    ax_l.set_ylabel("detection latency (s), first contact to h >= 0.5")
    ax_l.set_title("latency per guidance")
    for i, c in enumerate(cs):
        pts = [
            (max(_values(r, "detection_latency_s"), default=np.nan), r["metrics"].get("false_detections"))
            for r in rows
            if r["controller"] == c and r.get("metrics")
        ]
        pts = [(a, b) for a, b in pts if b is not None]
        if pts:
            a = np.array(pts, dtype=float)
            jitter = np.random.default_rng(i).uniform(-0.15, 0.15, len(a))
            ax_s.scatter(
                a[:, 0],
                a[:, 1] + jitter,
                s=14,
                alpha=0.6,
                label=c,
                color=_CONTROLLER_COLORS.get(c, task_color(c, i)),
            )
    ax_s.set_xlabel("worst detection latency of the run (s)")
    ax_s.set_ylabel("false detections in the run")
    ax_s.set_title("false detections vs latency")
    ax_s.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path, dpi=dpi)
