"""The metrics of a session: small pure functions of a :class:`~lfd_ds.experiments.result.SessionResult`.

Every metric is defined once, here, and returned in a typed dataclass (:class:`SessionMetrics`,
with one :class:`GuidanceMetrics` per guidance phase and one :class:`AutonomousMetrics` per
autonomous phase). :meth:`SessionMetrics.to_dict` gives the JSON of ``metrics.json``. All times
in s, distances in m, forces in N.

Definitions
-----------
* ``false_detections``: detection episodes (maximal runs of ``h > 0.1``) that start while no
  person guides, i.e. outside every ``[first contact, last let-go + 0.5 s]``; the episode of a
  guidance may outlast the let-go (h decays for some seconds) and is not counted. None without
  a detector. ``false_detection_times_s``, ``time_in_false_detections_s``,
  ``max_h_in_false_detections`` describe them.
* ``release_time_s`` (per guidance phase): from the last let-go to ``h <= 0.1``, with
  ``predicted_release_time_s`` from eq. 19 for the h at the let-go and no input power (the
  lingering virtual velocity times the sensor bias makes it longer or shorter).
* ``max_deviation_under_disturbance_m``: over every disturbance window (from its onset to 1 s
  after its end) that does not overlap a guidance (from 0.5 s before the first contact to the
  end of its detection episode, or to 0.5 s after the let-go without a detector), the largest
  ``|(x - x_ref)(t) - (x - x_ref)(t0)|``, ``x_ref`` the same run without disturbances (same seed,
  same sensor noise) and ``t0`` the onset (the offset removes differences carried over from
  earlier events). ``deviation_per_disturbance_m`` lists them.
* ``detection_latency_s`` (per guidance phase): first ``h >= 0.9`` after the first contact,
  minus the first contact; ``detection_onset_s``: the same for ``h > 0.1``.
* ``recognition_time_s`` (per guidance phase): first time the intended task's belief exceeds
  0.5 after the first contact (until the next guidance), minus the first contact.
* ``recognized``: the tasks the adaptation switched to (largest belief), in order; ``switches``:
  when; ``recognized_at_release``: the active task when each guidance ended.
* ``final_error_m`` (per autonomous phase): ``|x - x*|`` of the phase's task at its end.
* ``human_work_J`` / ``human_impulse_Ns`` (per guidance phase): ``int F_h . x' dt`` and
  ``int |F_h| dt`` over the phase; ``human_peak_force_N``; ``contact_time_s``.
* ``tracking_error_rms_mps``: RMS of ``|x' - x_t'|`` over the autonomous phases.
* ``real_time_factor``: simulated time / wall time of the control loop;
  ``real_time_factor_cpu``: the same with the process's CPU time (insensitive to other load on a
  shared machine, for reference; the target uses the wall time).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

__all__ = [
    "SessionMetrics",
    "GuidanceMetrics",
    "AutonomousMetrics",
    "Deviation",
    "Episode",
    "Switch",
    "TargetCheck",
    "TARGETS",
    "compute_metrics",
    "detection_episodes",
    "task_switches",
    "check_targets",
    "DETECTED",
    "ONSET",
]

#: The session's targets: metric -> (comparison, bound).
TARGETS = {
    "false_detections": ("==", 0),
    "max_deviation_under_disturbance_m": ("<=", 0.005),
    "detection_latency_s": ("<=", 1.0),
    "final_error_m": ("<=", 0.01),
    "real_time_factor": (">=", 10.0),
}
DETECTED = 0.9          # h counted as "detected" (the paper's T_u level, A.1)
ONSET = 0.1             # h counted as a detection episode (false detections)
LET_GO_GRACE = 0.5      # s after the let-go in which an episode still counts as the person's
SETTLE = 1.0            # s after a disturbance still attributed to it
RTF_METHOD = ("simulated time / wall time of the control loop (physics, F/T, controller, person, "
              "recording; time.perf_counter); rendering excluded")


def _r(v, nd: int = 4):
    return None if v is None or not math.isfinite(v) else round(float(v), nd)


def _first(mask: np.ndarray, t: np.ndarray) -> float | None:
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


# ------------------------------------------------------------------------------------------
# typed results
# ------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Episode:
    """A maximal run of ``h`` above a level: ``[start, end)`` (s) and the largest h in it."""

    start: float
    end: float
    max_h: float


@dataclass(frozen=True)
class Switch:
    """A change of the task with the largest belief, at ``t_s`` (s)."""

    t_s: float
    from_task: str
    to_task: str

    def to_dict(self) -> dict:
        return {"t_s": self.t_s, "from": self.from_task, "to": self.to_task}


@dataclass(frozen=True)
class Deviation:
    """The deviation under one disturbance, or why it was not measured (``skipped``)."""

    kind: str
    start_s: float
    amplitude_N: float
    deviation_m: float | None = None
    skipped: str | None = None

    def to_dict(self) -> dict:
        out = {"kind": self.kind, "start_s": self.start_s, "amplitude_N": self.amplitude_N}
        if self.skipped is not None:
            out["skipped"] = self.skipped
        else:
            out["deviation_m"] = self.deviation_m
        return out


@dataclass(frozen=True)
class GuidanceMetrics:
    """What one guidance phase measured (see the module docstring for each definition)."""

    name: str
    task: str
    start_s: float
    end_s: float
    duration_s: float
    detection_latency_s: float | None
    detection_onset_s: float | None
    recognition_time_s: float | None
    recognized_at_release: str
    wrong_recognitions: list
    human_work_J: float
    human_impulse_Ns: float
    human_peak_force_N: float
    contact_time_s: float
    release_time_s: float | None
    predicted_release_time_s: float | None
    engagements: int | None = None
    person_succeeded: bool | None = None
    events: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class AutonomousMetrics:
    """What one autonomous phase measured."""

    name: str
    task: str
    start_s: float
    end_s: float
    final_error_m: float
    active_task_at_end: str
    last_time_off_target_s: float | None
    tracking_error_rms_mps: float | None

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class TargetCheck:
    """One target: the measured value, the target as text (``"<= 0.005"``) and whether it is met
    (None: not applicable)."""

    value: object
    target: str
    ok: bool | None

    def to_dict(self) -> dict:
        return {"value": self.value, "target": self.target, "ok": self.ok}


@dataclass(frozen=True)
class SessionMetrics:
    """The metrics of a session (:func:`compute_metrics`); per-phase details in
    :attr:`guidance_phases` and :attr:`autonomous_phases`."""

    scenario: str
    seed: int
    controller: str
    false_detections: int | None
    false_detection_times_s: list | None
    time_in_false_detections_s: float | None
    max_h_in_false_detections: float | None
    max_deviation_under_disturbance_m: float | None
    deviation_per_disturbance: list
    initial_task: str
    switches: list
    guidance_phases: list
    autonomous_phases: list
    tracking_error_rms_mps: float | None
    real_time_factor: float | None
    real_time_factor_cpu: float | None
    simulated_s: float | None
    loop_wall_s: float | None
    controller_faults: dict
    targets: dict

    # -- per-guidance and per-phase views ------------------------------------------------------
    @property
    def recognized(self) -> list[str]:
        """Tasks switched to, in order."""
        return [s.to_task for s in self.switches]

    @property
    def detection_latency_s(self) -> list:
        return [g.detection_latency_s for g in self.guidance_phases]

    @property
    def detection_onset_s(self) -> list:
        return [g.detection_onset_s for g in self.guidance_phases]

    @property
    def recognition_time_s(self) -> list:
        return [g.recognition_time_s for g in self.guidance_phases]

    @property
    def recognized_at_release(self) -> list:
        return [g.recognized_at_release for g in self.guidance_phases]

    @property
    def human_work_J(self) -> list:
        return [g.human_work_J for g in self.guidance_phases]

    @property
    def human_impulse_Ns(self) -> list:
        return [g.human_impulse_Ns for g in self.guidance_phases]

    @property
    def human_work_total_J(self) -> float:
        return _r(float(np.nansum([a for a in self.human_work_J if a is not None])), 3)

    @property
    def human_impulse_total_Ns(self) -> float:
        return _r(float(np.nansum([a for a in self.human_impulse_Ns if a is not None])), 3)

    @property
    def final_error_m(self) -> list:
        return [a.final_error_m for a in self.autonomous_phases]

    @property
    def all_targets_met(self) -> bool:
        return all(e.ok for e in self.targets.values() if e.ok is not None)

    def value(self, name: str):
        """A metric by name (attribute or per-guidance view)."""
        return getattr(self, name)

    def to_dict(self) -> dict:
        """JSON-ready metrics (the content of ``metrics.json``)."""
        out = {"scenario": self.scenario, "seed": self.seed, "controller": self.controller,
               "false_detections": self.false_detections}
        if self.false_detections is not None:
            out.update(false_detection_times_s=self.false_detection_times_s,
                       time_in_false_detections_s=self.time_in_false_detections_s,
                       max_h_in_false_detections=self.max_h_in_false_detections)
        out.update({
            "max_deviation_under_disturbance_m": self.max_deviation_under_disturbance_m,
            "deviation_per_disturbance_m": [d.to_dict() for d in self.deviation_per_disturbance],
            "initial_task": self.initial_task,
            "switches": [s.to_dict() for s in self.switches],
            "recognized": self.recognized,
            "detection_latency_s": self.detection_latency_s,
            "detection_onset_s": self.detection_onset_s,
            "recognition_time_s": self.recognition_time_s,
            "recognized_at_release": self.recognized_at_release,
            "human_work_J": self.human_work_J,
            "human_impulse_Ns": self.human_impulse_Ns,
            "final_error_m": self.final_error_m,
            "tracking_error_rms_mps": self.tracking_error_rms_mps,
            "human_work_total_J": self.human_work_total_J,
            "human_impulse_total_Ns": self.human_impulse_total_Ns,
            "real_time_factor": self.real_time_factor,
            "real_time_factor_method": RTF_METHOD,
            "real_time_factor_cpu": self.real_time_factor_cpu,
            "simulated_s": self.simulated_s,
            "loop_wall_s": self.loop_wall_s,
            "guidance_phases": [g.to_dict() for g in self.guidance_phases],
            "autonomous_phases": [a.to_dict() for a in self.autonomous_phases],
            "controller_faults": dict(self.controller_faults),
            "targets": {k: v.to_dict() for k, v in self.targets.items()},
            "all_targets_met": self.all_targets_met,
        })
        return out


# ------------------------------------------------------------------------------------------
# the pure functions
# ------------------------------------------------------------------------------------------

def detection_episodes(t: np.ndarray, h: np.ndarray, dt: float, level: float = ONSET) -> list[Episode]:
    """Maximal runs of ``h > level`` as :class:`Episode` (end = last tick above + dt)."""
    above = h > level
    first = np.flatnonzero(above & ~np.r_[False, above[:-1]])
    last = np.flatnonzero(above & ~np.r_[above[1:], False])
    return [Episode(float(t[a]), float(t[b]) + dt, float(h[a:b + 1].max()))
            for a, b in zip(first, last, strict=True)]


def task_switches(t: np.ndarray, beliefs: np.ndarray, names) -> tuple[str, list[Switch]]:
    """The initial task and every change of the task with the largest belief."""
    winner = np.argmax(beliefs, axis=1)
    sw = np.flatnonzero(winner[1:] != winner[:-1]) + 1
    switches = [Switch(_r(float(t[i]), 3), names[int(winner[i - 1])], names[int(winner[i])]) for i in sw]
    return names[int(winner[0])], switches


def _in_windows(tt: float, wins) -> bool:
    return any(a <= tt < b for a, b in wins)


def _guidance_windows(res, episodes: list[Episode]) -> tuple[list, list]:
    """``(guided, spans)``: each guidance with its let-go grace, and the span that the deviation
    metric leaves out (0.5 s before the contact to the end of the guidance's own episode)."""
    guid = [p for p in res.phases if p["kind"] == "guidance"]
    guided = [(p["start"], p["end"] + LET_GO_GRACE) for p in guid]
    spans = []
    for p, (a, b) in zip(guid, guided, strict=True):
        own = [e for e in episodes if a <= e.start < b]
        spans.append((p["start"] - 0.5, max([b] + [e.end for e in own])))
    return guided, spans


def disturbance_deviations(res, spans) -> list[Deviation]:
    """:class:`Deviation` of the run from its reference over each disturbance window."""
    t, x, ref = res.t, res.x, res.reference
    out = []
    for d in res.scenario.disturbances:
        a, b = d.start, d.end + SETTLE
        common = {"kind": d.kind, "start_s": _r(d.start, 3), "amplitude_N": _r(d.amplitude, 2)}
        if any(a < e and b > s for s, e in spans):
            out.append(Deviation(**common, skipped="overlaps a guidance"))
        elif ref is None:
            out.append(Deviation(**common, skipped="no reference run"))
        else:
            sel = (t >= a) & (t < b)
            i0 = int(np.flatnonzero(sel)[0])
            diff = (x - ref.x)[sel] - (x[i0] - ref.x[i0])
            out.append(Deviation(**common, deviation_m=_r(float(np.max(np.linalg.norm(diff, axis=1))), 9)))
    return out


def _release(res, e: float) -> tuple[float | None, float | None]:
    """Measured and predicted (eq. 19, no input power) time from the let-go to h <= ONSET."""
    t, h = res.t, res.h
    k_go = min(int(np.searchsorted(t, e)), len(t) - 1)
    h_go = float(h[k_go])
    back = _first((t >= e) & (h <= ONSET), t)
    det = res.config.detector
    if h_go >= 1.0:
        pred = math.inf                        # a full, uncapped tank never drains
    elif h_go > ONSET:        # eq. 19 with no input: 1 - h grows as exp(P_d t / (E_m - E_t))
        pred = math.log((1 - ONSET) / (1 - h_go)) * (det["tank_size"] - det["trigger"]) / det["dissipation"]
    else:
        pred = 0.0
    return (None if back is None else back - e), pred


def guidance_metrics(res, p: dict, next_start: float, switches: list[Switch], winner: np.ndarray
                     ) -> GuidanceMetrics:
    """:class:`GuidanceMetrics` of guidance phase ``p`` (the next guidance starts at ``next_start``)."""
    t, dt, v = res.t, res.dt, res.x_dot
    names = list(res.task_names)
    c, e = p["start"], p["end"]
    after = t >= c
    d_lat = d_on = t_rel = t_pred = None
    if res.config.has_detector:
        hit = _first(after & (res.h >= DETECTED), t)
        d_lat = None if hit is None else hit - c
        hit = _first(after & (res.h > ONSET), t)
        d_on = None if hit is None else hit - c
        t_rel, t_pred = _release(res, e)
    hit = _first(after & (t < next_start) & (res.beliefs[:, names.index(p["task"])] > 0.5), t)
    sel = (t >= c) & (t < e)
    F = res.force_human[sel]
    vm = 0.5 * (v[sel] + v[np.minimum(np.flatnonzero(sel) + 1, len(t) - 1)])    # mean over each tick
    fn = np.linalg.norm(F, axis=1)
    ke = min(int(np.searchsorted(t, e)), len(t) - 1)
    return GuidanceMetrics(
        name=p["name"], task=p["task"], start_s=_r(c, 3), end_s=_r(e, 3), duration_s=_r(e - c, 3),
        detection_latency_s=_r(d_lat, 3), detection_onset_s=_r(d_on, 3),
        recognition_time_s=_r(None if hit is None else hit - c, 3),
        recognized_at_release=names[int(winner[ke])],
        wrong_recognitions=sorted({s.to_task for s in switches if c <= s.t_s < e and s.to_task != p["task"]}),
        human_work_J=_r(float(np.sum(np.einsum("ij,ij->i", F, vm)) * dt), 3),
        human_impulse_Ns=_r(float(np.sum(fn) * dt), 3),
        human_peak_force_N=_r(float(np.max(fn, initial=0.0)), 2),
        contact_time_s=_r(float(np.sum(fn > 0) * dt), 3),
        release_time_s=_r(t_rel, 3), predicted_release_time_s=_r(t_pred, 3),
        engagements=p.get("engagements"), person_succeeded=p.get("person_succeeded"),
        events=p.get("events", []))


def autonomous_metrics(res, p: dict, winner: np.ndarray) -> tuple[AutonomousMetrics, np.ndarray]:
    """:class:`AutonomousMetrics` of autonomous phase ``p``, and its per-tick tracking errors."""
    t, x, v = res.t, res.x, res.x_dot
    names = list(res.task_names)
    att = res.attractors[p["task"]]
    ke = min(int(np.searchsorted(t, p["end"])) - 1, len(t) - 1)
    sel = (t >= p["start"]) & (t < p["end"])
    te = np.linalg.norm(v[sel] - res.x_dot_task[sel], axis=1)
    off = np.flatnonzero(sel & (np.linalg.norm(x - att, axis=1) > 0.01))
    return AutonomousMetrics(
        name=p["name"], task=p["task"], start_s=_r(p["start"], 3), end_s=_r(p["end"], 3),
        final_error_m=_r(float(np.linalg.norm(x[ke] - att)), 9), active_task_at_end=names[int(winner[ke])],
        last_time_off_target_s=_r(float(t[off[-1]]), 3) if off.size else None,
        tracking_error_rms_mps=_r(float(np.sqrt(np.mean(te ** 2))) if te.size else None, 5)), te


def check_targets(values: dict, targets: dict = TARGETS) -> dict[str, TargetCheck]:
    """:class:`TargetCheck` per target of ``targets`` (metric -> (op, bound)) for ``values``
    (metric -> value or list of values; a None in a list fails, an empty list is n/a)."""
    out = {}
    for key, (op, bound) in targets.items():
        val = values.get(key)
        vals = val if isinstance(val, list) else [val]
        if val is None or (isinstance(val, list) and not val):
            ok = None
        elif any(a is None for a in vals):
            ok = False                               # e.g. a guidance never detected
        elif op == "==":
            ok = all(a == bound for a in vals)
        elif op == "<=":
            ok = all(a <= bound for a in vals)
        else:
            ok = all(a >= bound for a in vals)
        out[key] = TargetCheck(val, f"{op} {bound}", ok)
    return out


def compute_metrics(res) -> SessionMetrics:
    """The :class:`SessionMetrics` of a :class:`~lfd_ds.experiments.result.SessionResult` (pure)."""
    t, dt = res.t, res.dt
    names = list(res.task_names)
    has_h = res.config.has_detector
    episodes = detection_episodes(t, res.h, dt) if has_h else []
    guided, spans = _guidance_windows(res, episodes)
    false = [e for e in episodes if not _in_windows(e.start, guided)]
    devs = disturbance_deviations(res, spans)
    measured = [d.deviation_m for d in devs if d.skipped is None]
    initial, switches = task_switches(t, res.beliefs, names)
    winner = np.argmax(res.beliefs, axis=1)
    guid = [p for p in res.phases if p["kind"] == "guidance"]
    starts = [p["start"] for p in guid] + [math.inf]
    gm = [guidance_metrics(res, p, starts[j + 1], switches, winner) for j, p in enumerate(guid)]
    am, sq, n_sq = [], 0.0, 0
    for p in res.phases:
        if p["kind"] == "autonomous":
            a, te = autonomous_metrics(res, p, winner)
            am.append(a)
            sq += float(np.sum(te ** 2))
            n_sq += te.size
    timing = res.timing
    loop, cpu, sim = (timing.get(k, math.nan) for k in ("loop_s", "loop_cpu_s", "simulated_s"))
    fields = dict(
        scenario=res.scenario.name, seed=res.seed, controller=res.controller,
        false_detections=len(false) if has_h else None,
        false_detection_times_s=[_r(e.start, 3) for e in false] if has_h else None,
        time_in_false_detections_s=_r(sum(e.end - e.start for e in false), 3) if has_h else None,
        max_h_in_false_detections=_r(max((e.max_h for e in false), default=0.0), 4) if has_h else None,
        max_deviation_under_disturbance_m=max(measured) if measured else None,
        deviation_per_disturbance=devs, initial_task=initial, switches=switches,
        guidance_phases=gm, autonomous_phases=am,
        tracking_error_rms_mps=_r(math.sqrt(sq / n_sq) if n_sq else None, 5),
        real_time_factor=_r(sim / loop if loop > 0 else None, 2),
        real_time_factor_cpu=_r(sim / cpu if cpu > 0 else None, 2),
        simulated_s=_r(timing.get("simulated_s"), 3), loop_wall_s=_r(loop, 3),
        controller_faults={k: int(v) for k, v in res.faults.items()}, targets={})
    partial = SessionMetrics(**fields)
    values = {k: partial.value(k) for k in TARGETS}
    return SessionMetrics(**{**fields, "targets": check_targets(values)})
