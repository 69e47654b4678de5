"""Tables of sessions: the side-by-side comparison of controllers (``lfd-ds session --compare``)."""

from __future__ import annotations

from pathlib import Path

from lfd_ds._io import atomic_write_text, write_json

__all__ = ["compare_table"]


def _mm(v):
    if v is None:
        return None
    if isinstance(v, list):
        return [_mm(a) for a in v]
    return round(1000.0 * v, 3)


def _fmt(v, nd: int = 3) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    if isinstance(v, list):
        return ", ".join(_fmt(a, nd) for a in v)
    return str(v)


def compare_table(results: dict, md_path: str | Path, json_path: str | Path) -> dict:
    """Write the side-by-side comparison of several controllers on the same scenario and seed.

    Parameters
    ----------
    results : dict
        controller name -> SessionResult.
    md_path, json_path : path

    Returns
    -------
    dict
        The table as written to JSON (``rows``: one dict per controller).
    """
    rows = []
    for name, res in results.items():
        m = res.metrics
        rows.append({
            "controller": name,
            "description": res.config.description,
            "human_work_J": m.human_work_total_J,
            "human_impulse_Ns": m.human_impulse_total_Ns,
            "guidance_duration_s": [g.duration_s for g in m.guidance_phases],
            "recognition_time_s": m.recognition_time_s,
            "recognized": m.recognized,
            "recognized_at_release": m.recognized_at_release,
            "tracking_error_rms_mps": m.tracking_error_rms_mps,
            "max_deviation_m": m.max_deviation_m,
            "final_error_m": m.final_error_m,
            "goal_error_m": m.goal_error_m,
            "wrong_switches": m.wrong_switches,
            "false_detections": m.false_detections,
            "passed": m.passed,
            "detection_latency_s": m.detection_latency_s if res.config.has_detector else None,
        })
    sc = next(iter(results.values())).scenario
    seed = next(iter(results.values())).seed
    table = {"scenario": sc.name, "seed": seed, "rows": rows,
             "notes": {"human_work_J": "sum over guidance phases of int F_h . x' dt (person's force, true "
                                       "velocity)",
                       "human_impulse_Ns": "sum over guidance phases of int |F_h| dt",
                       "tracking_error_rms_mps": "RMS of |x' - x_t'| over the autonomous phases",
                       "max_deviation_m": "largest distance to the reference run (no disturbances, no "
                                          "faults) while no one touches the tool, within 0.25 s of time "
                                          "shift (lfd_ds.experiments.report.metrics)"}}
    write_json(json_path, table)
    cols = [("controller", "controller"), ("human work (J)", "human_work_J"),
            ("human impulse (N s)", "human_impulse_Ns"), ("guidance durations (s)", "guidance_duration_s"),
            ("recognition times (s)", "recognition_time_s"),
            ("task at each release", "recognized_at_release"),
            ("tracking error RMS (mm/s)", "tracking_error_rms_mps"),
            ("max deviation (mm)", "max_deviation_m"), ("final errors (mm)", "final_error_m"),
            ("goal errors (mm)", "goal_error_m"), ("wrong switches", "wrong_switches"),
            ("false detections", "false_detections"), ("targets met", "passed")]
    in_mm = {"tracking_error_rms_mps", "max_deviation_m", "final_error_m", "goal_error_m"}
    lines = [f"# Comparison on scenario '{sc.name}' (seed {seed})", "",
             "| " + " | ".join(c for c, _ in cols) + " |", "|" + "---|" * len(cols)]
    for row in rows:
        lines.append("| " + " | ".join(_fmt(_mm(row[k]) if k in in_mm else row[k]) for _, k in cols) + " |")
    lines += ["", *(f"* `{r['controller']}`: {r['description']}" for r in rows), "",
              *(f"* {k}: {v}" for k, v in table["notes"].items()), ""]
    atomic_write_text(md_path, "\n".join(lines))
    return table
