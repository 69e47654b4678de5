"""What the classifier evaluation reports (``lfd-ds classifier eval``): window accuracy per family,
the confusion tables, ROC curves against the tank alone, the detection delays, the false detections,
the trade-off curve of both detectors, and the probing study (``lfd-ds classifier probe``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lfd_ds._io import atomic_write_text, to_jsonable, write_json
from lfd_ds.plotting import pyplot, save_figure

__all__ = ["write_evaluation", "evaluation_markdown", "plot_evaluation", "probe_markdown"]

_NAMES = {
    "learned": "learned (h_eff >= 0.5)",
    "classifier": "classifier alone (p >= 0.5)",
    "tank": "tank alone (h >= 0.5)",
}


def _pct(v) -> str:
    return "n/a" if v is None else f"{100 * v:.1f} %"


def _s(v) -> str:
    return "never" if v is None else f"{v:.2f} s"


def _false(op: dict) -> str:
    return ", ".join(
        f"{f.split(': ')[-1]} {n}/{op['sessions'][f]}" for f, n in op["false_detection_sessions"].items()
    )


def _recording_note(ev: dict) -> str:
    """How the evaluation's sessions were recorded (nothing for evaluations that do not say)."""
    if "bias_steps" not in ev:
        return ""
    how = "on, as the guarded controllers run" if ev["bias_steps"] else "off, as the training data were"
    return f" Recorded with the bias estimate's offset-step rule {how}."


def evaluation_markdown(ev: dict, title: str = "Guidance classifier") -> str:
    acc, held = ev["accuracy"], ev["held_out_accuracy"]
    lines = [
        f"# {title}",
        "",
        f"{ev['sessions']} sessions (seeds {ev.get('seeds', '?')}); held-out families: "
        f"{', '.join(ev['held_out_families']) or 'none'}. Learned detector: tank "
        f"E_m {ev['tank']['tank_size']:g} J, E_t {ev['tank']['trigger']:g} J, "
        f"P_d {ev['tank']['dissipation']:g} W "
        f"under the gate {ev['gate']}; tank alone: the proposed controller's "
        f"(E_m {ev['reference_tank']['tank_size']:g} J, E_t {ev['reference_tank']['trigger']:g} J, "
        f"P_d {ev['reference_tank']['dissipation']:g} W).{_recording_note(ev)}",
        "",
        "| window accuracy (every tick) | all families | held-out families |",
        "|---|---|---|",
    ]
    for k in ("learned", "classifier", "tank"):
        lines.append(f"| {_NAMES[k]} | {_pct(acc[k])} | {_pct(held[k] if held else None)} |")
    c = ev["confusion"]["learned"]
    t = ev["confusion"]["tank"]
    lines += [
        "",
        "| confusion (ticks) | learned: detected | learned: not | tank: detected | tank: not |",
        "|---|---|---|---|---|",
        f"| a person in contact | {c['tp']} | {c['fn']} | {t['tp']} | {t['fn']} |",
        f"| nobody | {c['fp']} | {c['tn']} | {t['fp']} | {t['tn']} |",
        "",
        "| family | held out | sessions | learned | classifier alone | tank alone | false-detection sessions "
        "(learned / tank) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, f in sorted(ev["per_family"].items()):
        lines.append(
            f"| {name} | {'yes' if f['held_out'] else ''} | {f['sessions']} | "
            f"{_pct(f['learned_accuracy'])} | "
            f"{_pct(f['classifier_accuracy'])} | {_pct(f['tank_accuracy'])} | "
            f"{f['learned_false_sessions']} / {f['tank_false_sessions']} |"
        )
    for key in ("learned", "tank"):
        d = ev["detection_delays_s"][key]
        v = [x["delay_s"] for x in d if x["delay_s"] is not None]
        weak = [x["delay_s"] for x in d if x["family"] == "people: weak"]
        if v:
            lines.append(
                f"\nDetection delay, {_NAMES[key]}: median {np.median(v):.2f} s, 90th percentile "
                f"{np.percentile(v, 90):.2f} s, worst {max(v):.2f} s over {len(d)} guidances "
                f"({len(d) - len(v)} never detected); weak people (5-8 N): "
                f"{', '.join(_s(x) for x in weak)}."
            )
    op = ev["operating_point"]
    lines += [
        "",
        f"No-person sessions with a false detection: learned {_false(op['learned'])}; "
        f"tank {_false(op['tank'])}.",
    ]
    if ev.get("trade_off"):
        lines += [
            "",
            "## Trade-off: weak-person delay against false detections",
            "",
            "| detector | operating point | weak: worst delay | weak: median | missed guidances | "
            "false-detection sessions |",
            "|---|---|---|---|---|---|",
        ]
        for r in ev["trade_off"]["learned"]:
            lines.append(
                f"| learned | confirm {r['confirm_time_s']:g} s | {_s(r['weak_worst_delay_s'])} | "
                f"{_s(r['weak_median_delay_s'])} | {r['missed_guidances']}/{r['guidances']} | {_false(r)} |"
            )
        for r in ev["trade_off"]["tank"]:
            lines.append(
                f"| tank | E_t {r['trigger_J']:g} J | {_s(r['weak_worst_delay_s'])} | "
                f"{_s(r['weak_median_delay_s'])} | {r['missed_guidances']}/{r['guidances']} | {_false(r)} |"
            )
    return "\n".join(lines) + "\n"


def _n_false(r: dict, families=("slow wobble", "shoves")) -> int:
    return sum(n for f, n in r["false_detection_sessions"].items() if any(w in f for w in families))


def plot_evaluation(ev: dict, path: str | Path, dpi: int = 110) -> Path:
    """ROC curves, the delay distributions and the trade-off curve."""
    plt = pyplot()
    fig, (ax_r, ax_d, ax_t) = plt.subplots(1, 3, figsize=(16, 4.6))
    for key, col, lab in (
        ("classifier", "tab:green", "classifier p(guidance)"),
        ("tank", "tab:blue", "tank h"),
    ):
        pts = np.array([(fp, tp) for _, fp, tp in ev["roc"][key]])
        order = np.argsort(pts[:, 0])
        ax_r.plot(pts[order, 0], pts[order, 1], color=col, label=lab)
    ax_r.plot([0, 1], [0, 1], color="0.7", ls=":")
    ax_r.set_xlabel("false-positive rate (ticks without a person)")
    ax_r.set_ylabel("true-positive rate (ticks with a person)")
    ax_r.set_title("ROC, every tick of the evaluation sessions")
    ax_r.legend()
    data = [
        [x["delay_s"] for x in ev["detection_delays_s"][k] if x["delay_s"] is not None]
        for k in ("learned", "tank")
    ]
    if all(data):
        ax_d.hist(
            data,
            bins=20,
            label=[_NAMES["learned"], _NAMES["tank"]],
            color=["tab:green", "tab:blue"],
            alpha=0.8,
        )
    ax_d.axvline(1.0, color="k", ls=":")
    ax_d.set_xlabel("detection delay from the first contact (s)")
    ax_d.set_ylabel("guidances")
    ax_d.legend()
    if ev.get("trade_off"):
        for key, col, lab, par in (
            ("learned", "tab:green", "learned: confirm time", "confirm_time_s"),
            ("tank", "tab:blue", "tank alone: E_t", "trigger_J"),
        ):
            rows = [r for r in ev["trade_off"][key] if r["weak_worst_delay_s"] is not None]
            x = [r["weak_worst_delay_s"] for r in rows]
            y = [_n_false(r) for r in rows]
            ax_t.plot(x, y, "o-", color=col, label=lab)
            for r, xi, yi in zip(rows, x, y, strict=True):
                ax_t.annotate(f"{r[par]:g}", (xi, yi), textcoords="offset points", xytext=(3, 3), fontsize=7)
        gate = ev["gate"].get("confirm_time", 0.0)
        op = ev["operating_point"]["learned"]
        if op["weak_worst_delay_s"] is not None:
            ax_t.plot(
                [op["weak_worst_delay_s"]],
                [_n_false(op)],
                "*",
                ms=14,
                color="tab:red",
                label=f"default (confirm {gate:g} s)",
            )
        ax_t.axvline(1.0, color="k", ls=":")
        ax_t.set_xlabel("worst detection delay of a weak person (5-8 N), s")
        ax_t.set_ylabel("sessions with a false detection (slow wobble + shoves)")
        ax_t.set_title("Trade-off over the operating points")
        ax_t.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path, dpi=dpi)


def write_evaluation(ev: dict, out: str | Path, title: str = "Guidance classifier") -> dict:
    """``evaluation.json``, ``evaluation.md`` and ``evaluation.png`` in ``out``."""
    out = Path(out)
    write_json(out / "evaluation.json", to_jsonable(ev))
    atomic_write_text(out / "evaluation.md", evaluation_markdown(ev, title))
    plot_evaluation(ev, out / "evaluation.png")
    return {"json": out / "evaluation.json", "md": out / "evaluation.md", "png": out / "evaluation.png"}


def probe_markdown(res: dict) -> str:
    """The probing study as a table: per case, the force's answer to the probe (N s/m)."""
    pr = res["probe"]
    lines = [
        "# Probing: does the force answer a small motion?",
        "",
        f"Probe: {pr['amplitude']:g} m/s at {pr['frequency']:g} Hz for {pr['window']:g} s, orthogonal to the "
        f"force ({res['displacement_mm']:g} mm), sensor noise {pr['noise']:g} N; seeds {res['seeds'][0]}-"
        f"{res['seeds'][-1]}.",
        "",
        "| case | a hand? | answer min | median | max (N s/m) |",
        "|---|---|---|---|---|",
    ]
    for name, c in res["per_case"].items():
        lines.append(
            f"| {name} | {'yes' if c['hand'] else 'no'} | {c['min']:.1f} | {c['median']:.1f} | "
            f"{c['max']:.1f} |"
        )
    verdict = (
        f"separated: every hand answers with at least {res['weakest_hand_answer']:.1f} N s/m, "
        f"nothing else with more than {res['strongest_other_answer']:.1f}"
        if res["separated"]
        else f"NOT separated: weakest hand {res['weakest_hand_answer']:.1f} N s/m, strongest other "
        f"{res['strongest_other_answer']:.1f}"
    )
    lines += ["", verdict + "."]
    return "\n".join(lines) + "\n"
