"""The typed records of a session's metrics: what :func:`~lfd_ds.experiments.report.metrics.compute_metrics`
returns (:class:`SessionMetrics`, one :class:`GuidanceMetrics` per guidance, one
:class:`AutonomousMetrics` per autonomous phase, the :class:`TargetCheck` of each target).

The definitions of the metrics are in :mod:`lfd_ds.experiments.report.metrics`;
:meth:`SessionMetrics.to_dict` is the JSON of ``metrics.json`` and of a campaign row.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

__all__ = ["SessionMetrics", "GuidanceMetrics", "AutonomousMetrics", "FalseDetection", "Switch",
           "TargetCheck", "HOLD_TASKS", "RTF_METHOD", "rounded"]

HOLD_TASKS = ("null", "hold")
RTF_METHOD = (
    "simulated time / wall time of the control loop (physics, F/T, controller, person, "
    "recording; time.perf_counter); rendering excluded"
)


def rounded(v, nd: int = 4):
    """``v`` rounded to ``nd`` digits, or None when it is None or not finite (JSON has no NaN)."""
    return None if v is None or not math.isfinite(v) else round(float(v), nd)


@dataclass(frozen=True)
class FalseDetection:
    """A detection episode (or its tail) that no person explains."""

    start_s: float
    duration_s: float
    max_h: float
    episode_start_s: float
    started_with_contact: bool

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Switch:
    """A change of the task with the largest belief, at ``t_s`` (s)."""

    t_s: float
    from_task: str
    to_task: str

    def to_dict(self) -> dict:
        return {"t_s": self.t_s, "from": self.from_task, "to": self.to_task}


@dataclass(frozen=True)
class GuidanceMetrics:
    """What one guidance measured (see the module docstring for each definition)."""

    name: str
    goal_task: str | None
    goal: list
    profile: str
    start_s: float
    end_s: float
    duration_s: float
    detection_status: str
    detection_latency_s: float | None
    recognition_time_s: float | None
    recognized_at_release: str
    wrong_switches: int
    wrong_switch_tasks: list
    goal_error_m: float
    rest_speed_mps: float
    human_work_J: float
    human_impulse_Ns: float
    human_peak_force_N: float
    contact_time_s: float
    engagements: int | None = None
    person_succeeded: bool | None = None
    events: list = field(default_factory=list)

    @property
    def task(self) -> str | None:
        return self.goal_task

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class AutonomousMetrics:
    """What one autonomous phase measured (``final_error_m`` None for a phase without a task)."""

    name: str
    task: str | None
    start_s: float
    end_s: float
    final_error_m: float | None
    active_task_at_end: str
    tracking_error_rms_mps: float | None

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class TargetCheck:
    """One target: the measured value, the target as text (``"<= 0.005"``), whether it holds
    (None: not applicable), and why not."""

    value: object
    target: str
    ok: bool | None
    note: str = ""

    def to_dict(self) -> dict:
        return {"value": self.value, "target": self.target, "ok": self.ok, "note": self.note}


@dataclass(frozen=True)
class SessionMetrics:
    """The metrics of a session (:func:`compute_metrics`)."""

    scenario: str
    family: str
    level: str
    seed: int
    controller: str
    false_detections: int | None
    false_detection_list: list
    max_deviation_m: float | None
    max_deviation_same_time_m: float | None
    max_deviation_at_s: float | None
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
    stop: dict | None = None
    robot_loop: dict | None = None
    targets: dict = field(default_factory=dict)

    @property
    def recognized(self) -> list[str]:
        """The tasks switched to, in order: holds and passive spans (the null DS) left out, and a
        return to the task the robot had before one (from the start, :attr:`initial_task`) merged
        with it. A robot that goes limp under a shove and then runs on with its task has switched
        to no task; :attr:`switches` keeps every change of the winner."""
        out: list[str] = []
        last = self.initial_task
        for s in self.switches:
            if s.to_task in HOLD_TASKS:
                continue
            if s.to_task != last:
                out.append(s.to_task)
            last = s.to_task
        return out

    @property
    def detection_latency_s(self) -> list:
        return [g.detection_latency_s for g in self.guidance_phases]

    @property
    def detection_status(self) -> list:
        return [g.detection_status for g in self.guidance_phases]

    @property
    def recognition_time_s(self) -> list:
        return [g.recognition_time_s for g in self.guidance_phases]

    @property
    def recognized_at_release(self) -> list:
        return [g.recognized_at_release for g in self.guidance_phases]

    @property
    def goal_error_m(self) -> list:
        return [g.goal_error_m for g in self.guidance_phases]

    @property
    def wrong_switches(self) -> list:
        return [g.wrong_switches for g in self.guidance_phases]

    @property
    def human_work_J(self) -> list:
        return [g.human_work_J for g in self.guidance_phases]

    @property
    def human_impulse_Ns(self) -> list:
        return [g.human_impulse_Ns for g in self.guidance_phases]

    @property
    def human_work_total_J(self) -> float:
        return rounded(float(sum(a for a in self.human_work_J if a is not None)), 3)

    @property
    def human_impulse_total_Ns(self) -> float:
        return rounded(float(sum(a for a in self.human_impulse_Ns if a is not None)), 3)

    @property
    def final_error_m(self) -> list:
        return [a.final_error_m for a in self.autonomous_phases if a.task is not None]

    @property
    def passed(self) -> bool:
        """Every behaviour target holds (the real-time factor is not one)."""
        return all(e.ok is not False for k, e in self.targets.items() if k != "real_time_factor")

    @property
    def failed_targets(self) -> list[str]:
        return [k for k, e in self.targets.items() if e.ok is False and k != "real_time_factor"]

    def to_dict(self) -> dict:
        """JSON-ready metrics (the content of ``metrics.json``)."""
        return {
            "scenario": self.scenario,
            "family": self.family,
            "level": self.level,
            "seed": self.seed,
            "controller": self.controller,
            "passed": self.passed,
            "failed_targets": self.failed_targets,
            "false_detections": self.false_detections,
            "false_detection_list": [f.to_dict() for f in self.false_detection_list],
            "max_deviation_m": self.max_deviation_m,
            "max_deviation_same_time_m": self.max_deviation_same_time_m,
            "max_deviation_at_s": self.max_deviation_at_s,
            "detection_latency_s": self.detection_latency_s,
            "detection_status": self.detection_status,
            "goal_error_m": self.goal_error_m,
            "wrong_switches": self.wrong_switches,
            "initial_task": self.initial_task,
            "switches": [s.to_dict() for s in self.switches],
            "recognized": self.recognized,
            "recognition_time_s": self.recognition_time_s,
            "recognized_at_release": self.recognized_at_release,
            "final_error_m": self.final_error_m,
            "human_work_J": self.human_work_J,
            "human_impulse_Ns": self.human_impulse_Ns,
            "human_work_total_J": self.human_work_total_J,
            "human_impulse_total_Ns": self.human_impulse_total_Ns,
            "tracking_error_rms_mps": self.tracking_error_rms_mps,
            "real_time_factor": self.real_time_factor,
            "real_time_factor_method": RTF_METHOD,
            "real_time_factor_cpu": self.real_time_factor_cpu,
            "simulated_s": self.simulated_s,
            "loop_wall_s": self.loop_wall_s,
            "guidance_phases": [g.to_dict() for g in self.guidance_phases],
            "autonomous_phases": [a.to_dict() for a in self.autonomous_phases],
            "controller_faults": dict(self.controller_faults),
            "stop": self.stop,
            "robot_loop": self.robot_loop,
            "targets": {k: v.to_dict() for k, v in self.targets.items()},
        }
