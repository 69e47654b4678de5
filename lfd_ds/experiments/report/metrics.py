"""The metrics of a session, defined once: small pure functions of a
:class:`~lfd_ds.experiments.result.SessionResult`.

They return typed dataclasses (:class:`SessionMetrics`, one :class:`GuidanceMetrics` per guidance,
one :class:`AutonomousMetrics` per autonomous phase); :meth:`SessionMetrics.to_dict` is the JSON of
``metrics.json`` and of a campaign row. Times in s, distances in m, forces in N.

Definitions
-----------
*Contact* is every tick on which a simulated person touches the tool (engaging, pushing or
releasing); a *let-go* ends a run of contact. A *detection* is ``h >= 0.5`` (:data:`DETECTED`).

``false_detections``
    Detection episodes (maximal runs of ``h >= 0.5``) that no person explains. An episode is
    explained while it lies in the union of the windows ``[contact, let-go + T_d + margin)``, where
    ``T_d`` is :func:`~lfd_ds.interaction.tuning.predicted_release_time` for the h at the let-go
    (the time the tank needs to drain with no input power, eq. 22; the slower tank's when two
    drive h, :attr:`~lfd_ds.experiments.controllers.ControllerConfig.release_detector`) and the margin is
    :data:`RELEASE_MARGIN`. An episode that starts without contact is false as a whole; one that
    starts with a person but outlasts its window (a detector kept up by a sensor offset) is false
    from where its window ends. Each is listed with its start and the false time it lasts.
    None for controllers without a detector.
``detection_latency_s`` (per guidance)
    From the first contact to the first ``h >= 0.5``. When h is already >= 0.5 at the contact the
    latency is None and ``detection_status`` says ``"already compliant"`` (never 0.0 s); a guidance
    never detected (before the next one) is ``"missed"``.
``max_deviation_m``
    The largest distance between the run and its reference run: the same scenario and seed with
    the disturbances and the sensor and robot faults removed (the sensor's nominal noise and
    zeroing kept). It is taken over every tick on which no person touches the tool in either run,
    no window skipped, as ``min |x(t) - x_ref(s)|`` over ``|s - t| <=`` :data:`TIME_TOLERANCE`: a
    run that is on the reference's path a few ticks early or late (a let-go a tick later) does not
    count as deviating; a robot pushed or dragged off it does. ``max_deviation_same_time_m`` is the
    plain ``max |x(t) - x_ref(t)|`` over the same ticks. A run without disturbances and faults is
    its own reference (0).
``goal_error_m`` (per guidance)
    The distance from the person's goal (a task's attractor, or the point given) to where the
    robot is just before the next guidance's contact, or at the end; ``rest_speed_mps`` says
    whether it has come to rest there.
``wrong_switches`` (per guidance)
    Switches of the active task (largest belief), from this guidance's contact to the next one's,
    to a task other than the person's goal (for a goal that is no task: to any task; the null
    and hold tasks count as right then).
``recognition_time_s`` (per guidance)
    From the first contact to the first belief > 0.5 in the goal's task (None for a point goal).
``recognized``, ``switches``
    The tasks switched to, in order, and when.
``final_error_m`` (per autonomous phase with a task)
    ``|x - x*|`` of the phase's task at its end.
``human_work_J`` / ``human_impulse_Ns`` (per guidance)
    ``int F_h . x' dt`` and ``int |F_h| dt`` from the first contact to the last let-go.
``tracking_error_rms_mps``
    RMS of ``|x' - x_t'|`` over the autonomous phases.
``real_time_factor``
    Simulated time / wall time of the control loop (``real_time_factor_cpu``: process CPU time).
``robot_loop``
    The robot backend's own loop timing, for a backend that measures it (the UR backend,
    :attr:`~lfd_ds.robots.ur.URRobot.loop_stats`): the periods, the deadline misses and the
    longest streak of them, and the jitter (RMS and largest ``|period - dt|``); None otherwise.

The paper-figure targets, measured only when the scenario's ``[expect]`` asks for them (their
values are in the target checks):

``velocity_rms_mps`` (Fig. 11's "RMS error between desired and real")
    ``sqrt(mean_k |x_d'(t_k) - x'(t_{k+1})|^2)`` over the whole run: the command of tick k against
    the TCP velocity measured at the end of the period it was commanded for (the robot's one-tick
    response), the norm of the 3-D difference, m/s.
``handback_step_mps`` (per let-go; Fig. 12's smooth hand-back)
    The largest tick-to-tick change ``|x_d'(t_{k+1}) - x_d'(t_k)|`` of the command from the
    moment the hand starts letting go (its ramp-down) until 1 s after h is back at 0
    (:data:`HANDBACK_TAIL`), or until the next contact: a hard switch from the admittance to the
    DS would show as one step of ``|x_t'|``.
``turn_error_deg`` (per guidance by a person who turns the tool)
    The angle between the orientation the person wanted and the tool's at the let-go.
``final_orientation_error_deg`` (per autonomous phase)
    The angle between the tool's orientation at the phase's end and its nominal one (at t = 0).

Targets come from the scenario's ``[expect]`` table (:class:`~lfd_ds.experiments.scenarios.Expectations`;
defaults: 0 false detections, deviation <= 5 mm, latency <= 1 s, goal error <= 2 cm, 0 wrong
switches, final error <= 1 cm); ``passed`` is whether every behaviour target holds. The real-time
factor target (>= 10) is reported apart: it measures the machine, not the behaviour.
"""

from __future__ import annotations

import math

import numpy as np

from lfd_ds.actors.person import ENGAGING, PUSHING, RELEASING
from lfd_ds.experiments.report.records import (
    HOLD_TASKS,
    AutonomousMetrics,
    FalseDetection,
    GuidanceMetrics,
    SessionMetrics,
    Switch,
    TargetCheck,
)
from lfd_ds.experiments.report.records import rounded as _r
from lfd_ds.experiments.scenarios import Expectations
from lfd_ds.interaction.tuning import predicted_release_time

__all__ = [
    "SessionMetrics",
    "GuidanceMetrics",
    "AutonomousMetrics",
    "FalseDetection",
    "Switch",
    "TargetCheck",
    "compute_metrics",
    "contact_mask",
    "detection_episodes",
    "false_detections",
    "max_deviation",
    "task_switches",
    "check_targets",
    "DETECTED",
    "RELEASE_MARGIN",
    "TIME_TOLERANCE",
    "REAL_TIME_TARGET",
    "HOLD_TASKS",
    "velocity_tracking_rms",
    "handback_steps",
    "turn_errors",
    "final_orientation_errors",
    "HANDBACK_TAIL",
]

DETECTED = 0.5  # h counted as a detection
RELEASE_MARGIN = 0.5  # s beyond let-go + T_d in which a detection still counts as the person's
TIME_TOLERANCE = 0.25  # s: time shift allowed when comparing with the reference run
REAL_TIME_TARGET = 10.0  # the real-time factor the simulated session must reach
AT_REST = 0.005  # m/s: below this the robot is at rest
HANDBACK_TAIL = 1.0  # s after h is back at 0 that the hand-back window still covers


def _first(mask: np.ndarray, t: np.ndarray) -> float | None:
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs of True as index pairs ``[a, b)``."""
    m = np.asarray(mask, dtype=bool)
    d = np.diff(np.r_[0, m.astype(np.int8), 0])
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


# ------------------------------------------------------------------------------------------
# the pure functions
# ------------------------------------------------------------------------------------------


def contact_mask(person: np.ndarray, person_state: np.ndarray) -> np.ndarray:
    """True on the ticks a person touches the tool (engaging, pushing or releasing)."""
    return (np.asarray(person) >= 0) & np.isin(person_state, (ENGAGING, PUSHING, RELEASING))


def detection_episodes(h: np.ndarray, level: float = DETECTED) -> list[tuple[int, int]]:
    """Maximal runs of ``h >= level`` as tick ranges ``[a, b)`` (NaN is below)."""
    return _runs(np.nan_to_num(h, nan=-1.0) >= level)


def explained_mask(
    t: np.ndarray, h: np.ndarray, touch: np.ndarray, detector: dict, margin: float = RELEASE_MARGIN
) -> np.ndarray:
    """Ticks on which a detection is explained by a person: contact, and after each let-go the
    tank's predicted release time (from the h at the let-go) plus ``margin``."""
    out = touch.copy()
    T = len(t)
    for _, b in _runs(touch):
        h_go = float(np.clip(h[b - 1], 0.0, 1.0))
        tail = (
            predicted_release_time(detector["tank_size"], detector["trigger"], detector["dissipation"], h_go)
            + margin
        )
        stop = T if not math.isfinite(tail) else int(np.searchsorted(t, t[b - 1] + tail, side="right"))
        out[b:stop] = True
    return out


def false_detections(t: np.ndarray, h: np.ndarray, touch: np.ndarray, detector: dict) -> list[FalseDetection]:
    """The :class:`FalseDetection` records of a run (see the module docstring)."""
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    ok = explained_mask(t, h, touch, detector)
    out = []
    for a, b in detection_episodes(h):
        with_contact = bool(touch[a])
        bad = ~ok[a:b] if with_contact else np.ones(b - a, dtype=bool)
        if bad.any():
            first = a + int(np.argmax(bad))
            out.append(
                FalseDetection(
                    _r(float(t[first]), 3),
                    _r(float(bad.sum()) * dt, 3),
                    _r(float(np.max(h[a:b])), 4),
                    _r(float(t[a]), 3),
                    with_contact,
                )
            )
    return out


def max_deviation(
    x: np.ndarray, x_ref: np.ndarray, free: np.ndarray, shift: int
) -> tuple[float | None, float | None, int | None]:
    """``(time-tolerant, same-time, tick of the max)`` deviation of ``x`` from ``x_ref`` over the
    ``free`` ticks, allowing the reference to be up to ``shift`` ticks early or late."""
    if not np.any(free):
        return None, None, None
    T = len(x)
    best = np.full(T, np.inf)
    for s in range(-shift, shift + 1):
        lo, hi = max(0, -s), min(T, T - s)
        d = np.linalg.norm(x[lo:hi] - x_ref[lo + s : hi + s], axis=1)
        best[lo:hi] = np.minimum(best[lo:hi], d)
    same = np.linalg.norm(x - x_ref, axis=1)
    k = int(np.argmax(np.where(free, best, -1.0)))
    return float(best[k]), float(np.max(same[free])), k


def task_switches(t: np.ndarray, beliefs: np.ndarray, names) -> tuple[str, list[Switch]]:
    """The initial task and every change of the task with the largest belief."""
    winner = np.argmax(beliefs, axis=1)
    sw = np.flatnonzero(winner[1:] != winner[:-1]) + 1
    switches = [Switch(_r(float(t[i]), 3), names[int(winner[i - 1])], names[int(winner[i])]) for i in sw]
    return names[int(winner[0])], switches


def _is_wrong(to_task: str, goal_task: str | None) -> bool:
    if to_task in HOLD_TASKS:                 # holding (a passive follower) is never a wrong task
        return False
    return goal_task is None or to_task != goal_task


def guidance_metrics(
    res, p: dict, next_contact: float, switches: list[Switch], winner: np.ndarray
) -> GuidanceMetrics:
    """:class:`GuidanceMetrics` of guidance phase ``p`` (the next guidance's contact at ``next_contact``)."""
    t, dt, v, x = res.t, res.dt, res.x_dot, res.x
    names = list(res.task_names)
    c, e = p["start"], p["end"]
    kc = min(int(np.searchsorted(t, c)), len(t) - 1)
    window = (t >= c) & (t < next_contact)
    status, latency = "n/a", None
    if res.config.has_detector:
        if res.h[kc] >= DETECTED:
            status = "already compliant"
        else:
            hit = _first(window & (res.h >= DETECTED), t)
            status, latency = ("missed", None) if hit is None else ("detected", hit - c)
    goal_task = p.get("task")
    rec = None
    if goal_task is not None and goal_task in names:
        hit = _first(window & (res.beliefs[:, names.index(goal_task)] > 0.5), t)
        rec = None if hit is None else hit - c
    wrong = [s for s in switches if c <= s.t_s < next_contact and _is_wrong(s.to_task, goal_task)]
    k_rest = max(0, min(int(np.searchsorted(t, next_contact)) - 1, len(t) - 1))
    goal = np.asarray(p["goal"], dtype=float)
    sel = (t >= c) & (t < e)
    F = res.force_human[sel]
    vm = 0.5 * (v[sel] + v[np.minimum(np.flatnonzero(sel) + 1, len(t) - 1)])  # mean over each tick
    fn = np.linalg.norm(F, axis=1)
    ke = min(int(np.searchsorted(t, e)), len(t) - 1)
    return GuidanceMetrics(
        name=p["name"],
        goal_task=goal_task,
        goal=[float(a) for a in goal],
        profile=p.get("profile", "nominal"),
        start_s=_r(c, 3),
        end_s=_r(e, 3),
        duration_s=_r(e - c, 3),
        detection_status=status,
        detection_latency_s=_r(latency, 3),
        recognition_time_s=_r(rec, 3),
        recognized_at_release=names[int(winner[ke])],
        wrong_switches=len(wrong),
        wrong_switch_tasks=[s.to_task for s in wrong],
        goal_error_m=_r(float(np.linalg.norm(x[k_rest] - goal)), 6),
        rest_speed_mps=_r(float(np.linalg.norm(v[k_rest])), 5),
        human_work_J=_r(float(np.sum(np.einsum("ij,ij->i", F, vm)) * dt), 3),
        human_impulse_Ns=_r(float(np.sum(fn) * dt), 3),
        human_peak_force_N=_r(float(np.max(fn, initial=0.0)), 2),
        contact_time_s=_r(float(np.sum(fn > 0) * dt), 3),
        engagements=p.get("engagements"),
        person_succeeded=p.get("person_succeeded"),
        events=p.get("events", []),
    )


def autonomous_metrics(res, p: dict, winner: np.ndarray) -> tuple[AutonomousMetrics, np.ndarray]:
    """:class:`AutonomousMetrics` of autonomous phase ``p``, and its per-tick tracking errors."""
    t, x, v = res.t, res.x, res.x_dot
    names = list(res.task_names)
    ke = max(0, min(int(np.searchsorted(t, p["end"])) - 1, len(t) - 1))
    sel = (t >= p["start"]) & (t < p["end"])
    te = np.linalg.norm(v[sel] - res.x_dot_task[sel], axis=1)
    task = p.get("task")
    err = None if task is None else _r(float(np.linalg.norm(x[ke] - res.attractors[task])), 9)
    return AutonomousMetrics(
        name=p["name"],
        task=task,
        start_s=_r(p["start"], 3),
        end_s=_r(p["end"], 3),
        final_error_m=err,
        active_task_at_end=names[int(winner[ke])],
        tracking_error_rms_mps=_r(float(np.sqrt(np.mean(te**2))) if te.size else None, 5),
    ), te


def _check(value, op: str, bound, note: str = "") -> TargetCheck:
    if bound is None:
        return TargetCheck(value, "not checked", None)
    vals = value if isinstance(value, list) else [value]
    if isinstance(value, list) and not value:
        return TargetCheck(value, f"{op} {bound}", None, "nothing to check")
    if any(a is None for a in vals):
        return TargetCheck(value, f"{op} {bound}", False, note or "not measured")
    ok = (
        all(a <= bound for a in vals)
        if op == "<="
        else (all(a >= bound for a in vals) if op == ">=" else all(a == bound for a in vals))
    )
    return TargetCheck(value, f"{op} {bound}", ok)


def check_targets(m: SessionMetrics, expect: Expectations) -> dict[str, TargetCheck]:
    """The scenario's targets (``[expect]``) checked on ``m``, plus the real-time factor."""
    out: dict[str, TargetCheck] = {}
    if m.false_detections is None:
        out["false_detections"] = TargetCheck(None, "n/a", None, "no detector")
    else:
        out["false_detections"] = _check(m.false_detections, "<=", expect.false_detections)
    out["max_deviation_m"] = (
        _check(m.max_deviation_m, "<=", expect.max_deviation_m)
        if m.max_deviation_m is not None or expect.max_deviation_m is None
        else TargetCheck(None, f"<= {expect.max_deviation_m}", None, "no reference run")
    )
    statuses = m.detection_status
    if statuses and all(s == "n/a" for s in statuses):
        out["detection_latency_s"] = TargetCheck(None, "n/a", None, "no detector")
    else:
        note = "; ".join(f"guidance {i + 1}: {s}" for i, s in enumerate(statuses) if s not in ("detected",))
        out["detection_latency_s"] = _check(m.detection_latency_s, "<=", expect.detection_latency_s, note)
    out["goal_error_m"] = _check(m.goal_error_m, "<=", expect.goal_error_m)
    out["wrong_switches"] = _check(m.wrong_switches, "<=", expect.wrong_switches)
    out["final_error_m"] = _check(m.final_error_m, "<=", expect.final_error_m)
    if expect.recognition_time_s is not None:
        times = [g.recognition_time_s for g in m.guidance_phases if g.goal_task is not None]
        out["recognition_time_s"] = _check(times, "<=", expect.recognition_time_s, "never recognised")
    if expect.tasks is not None:
        out["recognized"] = TargetCheck(
            m.recognized, f"== {list(expect.tasks)}", m.recognized == list(expect.tasks)
        )
    out["real_time_factor"] = _check(m.real_time_factor, ">=", REAL_TIME_TARGET)
    return out


def velocity_tracking_rms(res) -> float | None:
    """RMS of ``|x_d'(t_k) - x'(t_{k+1})|`` over the run (m/s); see the module docstring."""
    if len(res.t) < 2:
        return None
    d = res.x_dot_desired[:-1] - res.x_dot[1:]
    return float(np.sqrt(np.mean(np.einsum("ij,ij->i", d, d))))


def handback_steps(res) -> list[float]:
    """Per let-go (a guidance phase that ends before the run does), the largest tick-to-tick change
    of the command in the hand-back window (m/s); see the module docstring."""
    t, xd = res.t, res.x_dot_desired
    out = []
    starts = [p["start"] for p in res.phases if p["kind"] == "guidance"]
    for i, p in enumerate(p for p in res.phases if p["kind"] == "guidance"):
        a = int(np.searchsorted(t, p["end"]))
        if a >= len(t) - 1:                          # still in contact at the end: no hand-back
            continue
        released = [e["t"] for e in p.get("events", []) if e["what"] == "release" and e["t"] <= p["end"]]
        first = int(np.searchsorted(t, released[-1])) if released else a   # the hand starts letting go
        stop = int(np.searchsorted(t, starts[i + 1])) if i + 1 < len(starts) else len(t)
        h = np.nan_to_num(res.h[a:stop], nan=0.0)
        zero = np.flatnonzero(h <= 0.0)
        back = a + (int(zero[0]) if zero.size else stop - a)
        b = min(stop, int(np.searchsorted(t, t[min(back, len(t) - 1)] + HANDBACK_TAIL)) + 1)
        seg = xd[max(first - 1, 0):b]
        out.append(_r(float(np.max(np.linalg.norm(np.diff(seg, axis=0), axis=1), initial=0.0)), 5))
    return out


def _angle_deg(q1, q2) -> float:
    d = abs(float(np.dot(q1, q2)) / (np.linalg.norm(q1) * np.linalg.norm(q2)))
    return math.degrees(2.0 * math.acos(min(1.0, d)))


def turn_errors(res) -> list[float]:
    """Per guidance by a person who turns the tool: the angle (deg) between the wanted orientation
    and the tool's at the let-go (or at the end)."""
    if res.orientation is None:
        return []
    out = []
    for p in res.phases:
        if p["kind"] == "guidance" and p.get("orientation_goal") is not None:
            k = max(0, min(int(np.searchsorted(res.t, p["end"])) - 1, len(res.t) - 1))
            out.append(_r(_angle_deg(np.asarray(p["orientation_goal"]), res.orientation[k]), 3))
    return out


def final_orientation_errors(res) -> list[float] | None:
    """Per autonomous phase: the angle (deg) between the tool's orientation at its end and at t = 0;
    None without an orientation record."""
    if res.orientation is None:
        return None
    out = []
    for p in res.phases:
        if p["kind"] == "autonomous":
            k = max(0, min(int(np.searchsorted(res.t, p["end"])) - 1, len(res.t) - 1))
            out.append(_r(_angle_deg(res.orientation[0], res.orientation[k]), 3))
    return out


def paper_targets(res, expect: Expectations) -> dict[str, TargetCheck]:
    """The targets of the paper's figures that ``expect`` asks for (module docstring), measured on
    ``res``; the others are left out."""
    out: dict[str, TargetCheck] = {}
    if expect.velocity_rms_mps is not None:
        out["velocity_rms_mps"] = _check(_r(velocity_tracking_rms(res), 5), "<=", expect.velocity_rms_mps)
    if expect.handback_step_mps is not None:
        out["handback_step_mps"] = _check(handback_steps(res), "<=", expect.handback_step_mps)
    if expect.turn_error_deg is not None:
        out["turn_error_deg"] = _check(turn_errors(res), "<=", expect.turn_error_deg)
    if expect.final_orientation_error_deg is not None:
        errs = final_orientation_errors(res)
        out["final_orientation_error_deg"] = (
            TargetCheck(None, f"<= {expect.final_orientation_error_deg}", False, "no orientation record")
            if errs is None else _check(errs, "<=", expect.final_orientation_error_deg))
    return out


def compute_metrics(res) -> SessionMetrics:
    """The :class:`SessionMetrics` of a :class:`~lfd_ds.experiments.result.SessionResult` (pure)."""
    t, dt, names = res.t, res.dt, list(res.task_names)
    touch = contact_mask(res.person, res.person_state)
    has_h = res.config.has_detector
    false = false_detections(t, res.h, touch, res.config.release_detector) if has_h else []
    # deviation from the reference run
    ref = res.reference
    if ref is not None:
        n = min(len(t), len(ref.t))           # a stopped run ends early
        free = ~touch[:n] & ~contact_mask(ref.person[:n], ref.person_state[:n])
        dev, same, k = max_deviation(res.x[:n], ref.x[:n], free, int(round(TIME_TOLERANCE / dt)))
        at = None if k is None else _r(float(t[k]), 3)
    elif not (res.trial.disturbances or res.trial.torque_disturbances or res.trial.has_faults):
        dev = same = 0.0  # the run is its own reference
        at = None
    else:
        dev = same = at = None
    initial, switches = task_switches(t, res.beliefs, names)
    winner = np.argmax(res.beliefs, axis=1)
    guid = [p for p in res.phases if p["kind"] == "guidance"]
    nexts = [p["start"] for p in guid[1:]] + ([math.inf] if guid else [])
    gm = [guidance_metrics(res, p, n, switches, winner) for p, n in zip(guid, nexts, strict=True)]
    am, sq, n_sq = [], 0.0, 0
    for p in res.phases:
        if p["kind"] == "autonomous":
            a, te = autonomous_metrics(res, p, winner)
            am.append(a)
            sq += float(np.sum(te**2))
            n_sq += te.size
    timing = res.timing
    loop, cpu, sim = (timing.get(k, math.nan) for k in ("loop_s", "loop_cpu_s", "simulated_s"))
    sc = res.scenario
    m = SessionMetrics(
        scenario=sc.name,
        family=sc.family,
        level=sc.level,
        seed=res.seed,
        controller=res.controller,
        false_detections=len(false) if has_h else None,
        false_detection_list=false,
        max_deviation_m=_r(dev, 9),
        max_deviation_same_time_m=_r(same, 9),
        max_deviation_at_s=at,
        initial_task=initial,
        switches=switches,
        guidance_phases=gm,
        autonomous_phases=am,
        tracking_error_rms_mps=_r(math.sqrt(sq / n_sq) if n_sq else None, 5),
        real_time_factor=_r(sim / loop if loop > 0 else None, 2),
        real_time_factor_cpu=_r(sim / cpu if cpu > 0 else None, 2),
        simulated_s=_r(timing.get("simulated_s"), 3),
        loop_wall_s=_r(loop, 3),
        controller_faults={k: int(v) for k, v in res.faults.items()},
        stop=getattr(res, "stop", None),
        robot_loop=getattr(res, "robot_loop", None),
    )
    targets = check_targets(m, sc.expect)
    extra = paper_targets(res, sc.expect)
    if extra:                                  # before the real-time factor, which stays last
        rtf = targets.pop("real_time_factor")
        targets = {**targets, **extra, "real_time_factor": rtf}
    return SessionMetrics(**{**m.__dict__, "targets": targets})
