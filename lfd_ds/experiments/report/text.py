"""The printed report of a session: phases, targets and the real-time factor, as lines of text."""

from __future__ import annotations

__all__ = ["session_lines", "target_line", "robot_loop_line", "LABELS"]

#: Printed names of the targets.
LABELS = {
    "false_detections": "false detections",
    "max_deviation_m": "max deviation from the reference run",
    "detection_latency_s": "detection latency per guidance",
    "goal_error_m": "goal error per guidance",
    "wrong_switches": "wrong switches per guidance",
    "final_error_m": "final error per autonomous phase",
    "recognized": "recognised sequence",
    "recognition_time_s": "recognition time per guidance",
    "velocity_rms_mps": "RMS |desired - real velocity| (m/s)",
    "handback_step_mps": "largest command step per tick at each let-go (m/s)",
    "turn_error_deg": "turn error at the let-go per turning guidance (deg)",
    "final_orientation_error_deg": "orientation error per autonomous phase (deg)",
    "real_time_factor": "real-time factor",
}


def _mm(v) -> str:
    return "n/a" if v is None else f"{1000 * v:.3g} mm"


def _s(v) -> str:
    return "never" if v is None else f"{v:.2f} s"


def target_line(key: str, e) -> str:
    """One target as ``[met   ] name: value (target ...)``."""
    tag = {True: "met   ", False: "MISSED", None: "n/a   "}[e.ok]
    val = e.value
    if key.endswith("_m"):
        shown = ", ".join(_mm(v) for v in val) if isinstance(val, list) else _mm(val)
        parts = e.target.split()
        numeric = len(parts) == 2 and parts[0] in ("<=", ">=", "==")      # not "not checked"
        target = f"{parts[0]} {1000 * float(parts[1]):g} mm" if numeric else e.target
    elif key.endswith(("_mps", "_deg")):
        vals = val if isinstance(val, list) else [val]
        shown = ", ".join("n/a" if v is None else f"{v:.4g}" for v in vals) or "none"
        target = e.target
    else:
        if isinstance(val, list):
            shown = (
                ", ".join(
                    "n/a" if v is None else (f"{v:.3f}" if isinstance(v, float) else str(v)) for v in val
                )
                or "none"
            )
        else:
            shown = "n/a" if val is None else str(val)
        target = e.target
    note = f"; {e.note}" if e.note else ""
    return f"  [{tag}] {LABELS.get(key, key)}: {shown} (target {target}{note})"


def robot_loop_line(loop: dict) -> str:
    """The robot backend's loop timing (``URRobot.loop_stats``) as one line."""
    ms = lambda v: "n/a" if v is None else f"{1000 * v:.3f} ms"  # noqa: E731
    return (f"robot loop: {loop['periods']} periods of {ms(loop['period_s'])}, {loop['deadline_misses']} "
            f"deadline misses (longest streak {loop['longest_miss_streak']}, tolerance "
            f"{ms(loop['deadline_tolerance_s'])}), jitter rms {ms(loop['jitter_rms_s'])}, "
            f"max {ms(loop['jitter_max_s'])}")


def session_lines(res) -> list[str]:
    """The printed report of a :class:`~lfd_ds.experiments.result.SessionResult`."""
    m = res.metrics
    lines = ["phases:"]
    gi = ai = 0
    for p in res.phases:
        head = f"  {p['start']:6.2f}-{p['end']:6.2f} s  {p['kind']:<10}  {p['name']}"
        if p["kind"] == "guidance":
            g = m.guidance_phases[gi]
            gi += 1
            det = (
                f"detected in {_s(g.detection_latency_s)}"
                if g.detection_status == "detected"
                else g.detection_status
            )
            rec = (
                f", {g.goal_task} recognised in {_s(g.recognition_time_s)}"
                if g.goal_task is not None
                else ", goal is no task"
            )
            wrong = f"; wrong switches to {', '.join(g.wrong_switch_tasks)}" if g.wrong_switches else ""
            lines.append(
                f"{head}: {det}{rec}{wrong}; goal error {_mm(g.goal_error_m)}; person "
                f"{g.human_work_J:.2f} J, {g.human_impulse_Ns:.1f} N s, {g.engagements} engagement(s)"
            )
        else:
            a = m.autonomous_phases[ai]
            ai += 1
            err = f"final error {_mm(a.final_error_m)}" if a.task is not None else "no task"
            lines.append(f"{head}: {err} (active: {a.active_task_at_end})")
    lines.append(f"recognized (task switches in order): {' -> '.join(m.recognized) or 'none'}")
    if m.stop:
        lines.append(f"STOPPED at {m.stop['t_s']:.2f} s: {m.stop['reason']}")
    if m.robot_loop:
        lines.append(robot_loop_line(m.robot_loop))
    if m.false_detection_list:
        lines.append(
            "false detections: "
            + ", ".join(
                f"{f.start_s:.2f} s for {f.duration_s:.2f} s (h up to {f.max_h:.2f})"
                for f in m.false_detection_list
            )
        )
    lines.append("targets:")
    lines += [target_line(k, e) for k, e in m.targets.items()]
    lines.append(
        f"result: {'all behaviour targets met' if m.passed else 'MISSED ' + ', '.join(m.failed_targets)}"
    )
    return lines
