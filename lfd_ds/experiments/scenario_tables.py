"""The tables of a scenario file, one frozen dataclass each: ``[[guidance]]``
(:class:`GuidanceSpec`), ``[[disturbance]]`` (:class:`DisturbanceSpec`), ``[sensor]``
(:class:`SensorSpec`), ``[robot]`` (:class:`RobotSpec`), ``[variation]`` (:class:`Variation`),
``[expect]`` (:class:`Expectations`) and ``[control]`` (:class:`ControlSpec`), with the one-line
errors that name the key (``<where>: key 'k': expected ..., found ...``).

The file format, key by key, is the docstring of :mod:`lfd_ds.experiments.scenarios`, whose
:class:`~lfd_ds.experiments.scenarios.Scenario` holds these tables (and re-exports them).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from lfd_ds.actors.person import PROFILES, RELEASES
from lfd_ds.errors import ConfigError
from lfd_ds.interaction.adaptation_law import LAWS
from lfd_ds.robots.faults import SensorFaults

__all__ = [
    "GuidanceSpec",
    "DisturbanceSpec",
    "SensorSpec",
    "RobotSpec",
    "Variation",
    "Expectations",
    "ControlSpec",
    "DISTURBANCE_KINDS",
    "NO_TASK",
    "DS_MODES",
    "COMPOSITIONS",
    "WRENCHES",
    "COMMITS",
]

DISTURBANCE_KINDS = ("impact", "shove", "vibration", "wobble", "noise")
#: ``task = "none"``: the robot holds still (the null DS) until someone guides it.
NO_TASK = "none"
#: ``[control] ds``: task adaptation, one task's DS alone, or the null DS (x_t' = 0).
DS_MODES = ("adaptive", "task", "null")
#: ``[control] composition``: eq. 12 or eq. 1.
COMPOSITIONS = ("additive", "scaled")
#: ``[control] wrench``: the force alone, or force and torque.
WRENCHES = ("force", "full")
#: ``[control] commit``: when the task-fit gate commits to an explained task.
COMMITS = ("explained", "offer", "let-go")
_DEFAULT_DURATION = {"impact": 0.015, "shove": 0.3}
_DEFAULT_FREQUENCY = {"vibration": 15.0, "wobble": 0.5, "noise": 10.0}


class _Where:
    """Builds the one-line errors: ``<where>: key 'k': expected ..., found ...``."""

    def __init__(self, where: str):
        self.where = where

    def fail(self, key: str, expected: str, found) -> ConfigError:
        return ConfigError(f"{self.where}: key {key!r}: expected {expected}, found {found!r}")

    def keys(self, data, allowed: Sequence[str], prefix: str = "") -> dict:
        if not isinstance(data, Mapping):
            raise self.fail(prefix.rstrip(".") or "(top)", "a table", data)
        unknown = sorted(set(data) - set(allowed))
        if unknown:
            raise self.fail(prefix + unknown[0], f"one of {sorted(allowed)}", unknown[0])
        return dict(data)

    def required(self, data, allowed: Sequence[str], needed: Sequence[str]) -> dict:
        """:meth:`keys`, and each of ``needed`` must be there."""
        d = self.keys(data, allowed)
        for req in needed:
            if req not in d:
                raise self.fail(req, "a value (required)", None)
        return d

    def number(
        self, key: str, v, *, low: float | None = None, positive: bool = False, integer: bool = False
    ) -> float:
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        if ok and integer:
            ok = float(v).is_integer()
        if ok and positive:
            ok = v > 0
        if ok and low is not None:
            ok = v >= low
        if not ok:
            kind = "an integer" if integer else "a number"
            cond = " > 0" if positive else (f" >= {low:g}" if low is not None else "")
            raise self.fail(key, f"{kind}{cond}", v)
        return int(v) if integer else float(v)

    def point(self, key: str, v) -> tuple[float, float, float]:
        if not (isinstance(v, (list, tuple)) and len(v) == 3):
            raise self.fail(key, "3 numbers [x, y, z]", v)
        return tuple(self.number(key, a) for a in v)

    def choice(self, key: str, v, options: Sequence[str]) -> str:
        if v not in options:
            raise self.fail(key, f"one of {list(options)}", v)
        return v

    def fraction(self, key: str, v) -> float:
        x = self.number(key, v, low=0.0)
        if x > 1.0:
            raise self.fail(key, "a fraction in [0, 1]", v)
        return x


def _task_or_point(w: _Where, key: str, v):
    if isinstance(v, str):
        if not v:
            raise w.fail(key, "a task name or [x, y, z]", v)
        return v
    return w.point(key, v)


@dataclass(frozen=True)
class GuidanceSpec:
    """A simulated person taking the tool (``[[guidance]]``); see the module docstring."""

    start: float
    goal: str | tuple[float, float, float]
    max_force: float | None = None
    profile: str = "nominal"
    release: str | float = "recognised"
    via: tuple[tuple[float, float, float], ...] = ()
    name: str = ""
    turn_deg: tuple[float, float, float] | None = None
    max_torque: float | None = None

    KEYS = ("start", "goal", "max_force", "profile", "release", "via", "name", "turn_deg", "max_torque")
    #: keys left out of :meth:`Scenario.as_dict` at their default
    OPTIONAL = ("turn_deg", "max_torque")

    @classmethod
    def from_dict(cls, data, where: str = "guidance") -> GuidanceSpec:
        return cls(**_Where(where).required(data, cls.KEYS, ("start", "goal")))

    def __post_init__(self):
        w = _Where("guidance")
        set_ = object.__setattr__
        set_(self, "start", w.number("start", self.start, low=0.0))
        set_(self, "goal", _task_or_point(w, "goal", self.goal))
        if self.max_force is not None:
            set_(self, "max_force", w.number("max_force", self.max_force, positive=True))
        w.choice("profile", self.profile, sorted(PROFILES))
        if isinstance(self.release, str):
            w.choice("release", self.release, RELEASES)
        else:
            set_(self, "release", w.number("release", self.release, positive=True))
        if not isinstance(self.via, (list, tuple)):
            raise w.fail("via", "a list of [x, y, z] points", self.via)
        set_(self, "via", tuple(w.point("via", p) for p in self.via))
        if not isinstance(self.name, str):
            raise w.fail("name", "a string", self.name)
        if self.turn_deg is not None:
            turn = w.point("turn_deg", self.turn_deg)
            if not 0.0 < math.hypot(*turn) < 180.0:
                raise w.fail("turn_deg", "a rotation vector with an angle in (0, 180) degrees", list(turn))
            set_(self, "turn_deg", turn)
        if self.max_torque is not None:
            if self.turn_deg is None:
                raise w.fail("max_torque", "turn_deg with it (a torque for a person who turns the tool)",
                             self.max_torque)
            set_(self, "max_torque", w.number("max_torque", self.max_torque, positive=True))

    @property
    def goal_task(self) -> str | None:
        """The goal's task name, or None for a point goal."""
        return self.goal if isinstance(self.goal, str) else None

    def label(self) -> str:
        if self.name:
            return self.name
        g = self.goal if isinstance(self.goal, str) else "[" + ", ".join(f"{a:.2f}" for a in self.goal) + "]"
        return f"guidance to {g}"


@dataclass(frozen=True)
class DisturbanceSpec:
    """A disturbance (``[[disturbance]]``); see the module docstring for the meaning of each key."""

    kind: str
    start: float
    end: float | None = None
    magnitude: float = 40.0
    direction: str | tuple[float, float, float] = "random"
    frequency: float | None = None
    duration: float | None = None
    rate: float | None = None
    rebound: float | None = None
    phase: tuple[float, float, float] | None = None
    torque: bool = False

    #: keys left out of :meth:`Scenario.as_dict` at their default
    OPTIONAL = ("torque",)
    KEYS = (
        "kind",
        "start",
        "end",
        "magnitude",
        "direction",
        "frequency",
        "duration",
        "rate",
        "rebound",
        "phase",
        "torque",
    )

    @classmethod
    def from_dict(cls, data, where: str = "disturbance") -> DisturbanceSpec:
        return cls(**_Where(where).required(data, cls.KEYS, ("kind", "start")))

    def __post_init__(self):
        w = _Where(f"disturbance ({self.kind})")
        set_ = object.__setattr__
        w.choice("kind", self.kind, DISTURBANCE_KINDS)
        set_(self, "start", w.number("start", self.start, low=0.0))
        set_(self, "magnitude", w.number("magnitude", self.magnitude, positive=True))
        if not isinstance(self.torque, bool):
            raise w.fail("torque", "true (a moment, N m) or false (a force, N)", self.torque)
        if self.direction != "random":
            d = w.point("direction", self.direction)
            if math.hypot(*d) == 0.0:
                raise w.fail("direction", 'a non-zero vector or "random"', list(d))
            set_(self, "direction", d)
        if self.duration is None:
            set_(self, "duration", _DEFAULT_DURATION.get(self.kind))
        if self.duration is not None:
            set_(self, "duration", w.number("duration", self.duration, positive=True))
        if self.frequency is None:
            set_(self, "frequency", _DEFAULT_FREQUENCY.get(self.kind))
        if self.frequency is not None:
            set_(self, "frequency", w.number("frequency", self.frequency, positive=True))
        if self.rebound is None:
            set_(self, "rebound", 0.3 if self.kind == "impact" else 0.0)
        set_(self, "rebound", w.fraction("rebound", self.rebound))
        if self.phase is not None:
            set_(self, "phase", w.point("phase", self.phase))
        windowed = self.kind in ("vibration", "wobble", "noise")
        if self.rate is not None:
            if windowed:
                raise w.fail("rate", "no rate for a vibration, wobble or noise (use end)", self.rate)
            set_(self, "rate", w.number("rate", self.rate, positive=True))
        if self.end is None:
            if windowed or self.rate is not None:
                raise w.fail("end", "the end of the window (s)", None)
        else:
            set_(self, "end", w.number("end", self.end))
            if self.end <= self.start:
                raise w.fail("end", f"a time after start = {self.start:g} s", self.end)

    @property
    def last_end(self) -> float:
        """The latest time this disturbance can act until (s), before any variation."""
        if self.end is not None:
            return self.end + (self.duration or 0.0) * 2
        return self.start + (self.duration or 0.0) * 2


#: The ``[sensor]`` keys that are faults: every field of the robot's ``SensorFaults`` but its seed
#: (the trial's seed drives them). :class:`SensorSpec` has one field for each; the rest of its
#: keys are the sensor's nominal noise and zeroing.
_FAULT_FIELDS = {f.name: f for f in dataclasses.fields(SensorFaults) if f.name != "seed"}
SENSOR_FAULT_KEYS = tuple(_FAULT_FIELDS)


@dataclass(frozen=True)
class SensorSpec:
    """The wrist F/T reading (``[sensor]``): nominal noise and zeroing, and faults."""

    noise: float = 0.5
    torque_noise: float = 0.02
    zeroing: float = 0.3
    torque_zeroing: float = 0.01
    bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    drift: tuple[float, float, float] = (0.0, 0.0, 0.0)
    step: tuple[float, float, float] = (0.0, 0.0, 0.0)
    step_time: float = 0.0
    spike_rate: float = 0.0
    spike_magnitude: float = 100.0
    nan_rate: float = 0.0
    dropout_rate: float = 0.0

    @classmethod
    def from_dict(cls, data, where: str = "sensor") -> SensorSpec:
        return cls(**_Where(where).keys(data, [f.name for f in dataclasses.fields(cls)]))

    def __post_init__(self):
        w = _Where("sensor")
        set_ = object.__setattr__
        for name in ("noise", "torque_noise", "zeroing", "torque_zeroing", "spike_magnitude", "step_time"):
            set_(self, name, w.number(name, getattr(self, name), low=0.0))
        for name in ("spike_rate", "nan_rate", "dropout_rate"):
            set_(self, name, w.fraction(name, getattr(self, name)))
        set_(self, "bias", w.point("bias", self.bias))
        set_(self, "drift", w.point("drift", self.drift))
        set_(self, "step", w.point("step", self.step))

    def faults(self, seed: int = 0) -> SensorFaults:
        """The fault keys as the robot's :class:`~lfd_ds.robots.faults.SensorFaults` (``seed`` drives
        the random faults)."""
        return SensorFaults(**{k: getattr(self, k) for k in SENSOR_FAULT_KEYS}, seed=seed)

    @property
    def has_faults(self) -> bool:
        return self.faults().any

    def without_faults(self) -> SensorSpec:
        """Noise and zeroing kept, every fault key at its default (off)."""
        return dataclasses.replace(self, **{k: f.default for k, f in _FAULT_FIELDS.items()})


@dataclass(frozen=True)
class RobotSpec:
    """Faults of the robot's velocity loop (``[robot]``)."""

    command_delay: float = 0.0
    velocity_lag: float = 0.0

    @classmethod
    def from_dict(cls, data, where: str = "robot") -> RobotSpec:
        return cls(**_Where(where).keys(data, ("command_delay", "velocity_lag")))

    def __post_init__(self):
        w = _Where("robot")
        for name in ("command_delay", "velocity_lag"):
            object.__setattr__(self, name, w.number(name, getattr(self, name), low=0.0))

    @property
    def has_faults(self) -> bool:
        return self.command_delay > 0 or self.velocity_lag > 0


@dataclass(frozen=True)
class Variation:
    """What a seed draws (``[variation]``), in this order: the start, every guidance's start, every
    via point, every person's parameters, then each disturbance (start, magnitude, direction,
    vibration frequency and phases)."""

    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    guidance_start: float = 0.5
    via: float = 0.015
    person: bool = True
    disturbance_start: float = 0.3
    disturbance_magnitude: float = 0.2
    disturbance_direction: bool = True
    vibration_frequency: tuple[float, float] | None = None

    @classmethod
    def from_dict(cls, data, where: str = "variation") -> Variation:
        return cls(**_Where(where).keys(data, [f.name for f in dataclasses.fields(cls)]))

    def __post_init__(self):
        w = _Where("variation")
        set_ = object.__setattr__
        set_(self, "start", tuple(w.number("start", a, low=0.0) for a in w.point("start", self.start)))
        for name in ("guidance_start", "via", "disturbance_start"):
            set_(self, name, w.number(name, getattr(self, name), low=0.0))
        set_(self, "disturbance_magnitude", w.fraction("disturbance_magnitude", self.disturbance_magnitude))
        for name in ("person", "disturbance_direction"):
            if not isinstance(getattr(self, name), bool):
                raise w.fail(name, "true or false", getattr(self, name))
        if self.vibration_frequency is not None:
            v = self.vibration_frequency
            if not (isinstance(v, (list, tuple)) and len(v) == 2):
                raise w.fail("vibration_frequency", "[low, high] (Hz)", v)
            lo, hi = (w.number("vibration_frequency", a, positive=True) for a in v)
            if lo > hi:
                raise w.fail("vibration_frequency", "low <= high", list(v))
            set_(self, "vibration_frequency", (lo, hi))


@dataclass(frozen=True)
class Expectations:
    """The targets of a run (``[expect]``); None (``false`` in a file) turns one off."""

    tasks: tuple[str, ...] | None = None
    false_detections: int | None = 0
    max_deviation_m: float | None = 0.005
    detection_latency_s: float | None = 1.0
    goal_error_m: float | None = 0.02
    wrong_switches: int | None = 0
    final_error_m: float | None = 0.01
    recognition_time_s: float | None = None
    velocity_rms_mps: float | None = None
    handback_step_mps: float | None = None
    turn_error_deg: float | None = None
    final_orientation_error_deg: float | None = None

    #: keys left out of :meth:`Scenario.as_dict` at their default (None)
    OPTIONAL = ("velocity_rms_mps", "handback_step_mps", "turn_error_deg", "final_orientation_error_deg")

    @classmethod
    def from_dict(cls, data, where: str = "expect") -> Expectations:
        d = _Where(where).keys(data, [f.name for f in dataclasses.fields(cls)])
        return cls(**{k: (None if v is False else v) for k, v in d.items()})

    def __post_init__(self):
        w = _Where("expect")
        if self.tasks is not None:
            if not (isinstance(self.tasks, (list, tuple)) and all(isinstance(t, str) for t in self.tasks)):
                raise w.fail("tasks", "a list of task names", self.tasks)
            object.__setattr__(self, "tasks", tuple(self.tasks))
        for name in ("false_detections", "wrong_switches"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, w.number(name, v, low=0.0, integer=True))
        for name in ("max_deviation_m", "detection_latency_s", "goal_error_m", "final_error_m",
                     "recognition_time_s", *self.OPTIONAL):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, w.number(name, v, positive=True))


@dataclass(frozen=True)
class ControlSpec:
    """How the controller runs the scenario (``[control]``); see the module docstring.

    Attributes
    ----------
    ds : {"adaptive", "task", "null"}
        The motion generator: task adaptation (default), the scenario's task alone, or the null DS.
    composition : {"additive", "scaled"} or None
        Eq. 12 or eq. 1; None: the controller's own.
    wrench : {"force", "full"}
        Detection and admittance on the force (default) or on force and torque.
    commit : {"explained", "offer", "let-go"} or None
        When the task-fit gate commits; None: the controller's own (``proposed``: "offer").
    fit_angle, fit_window, fit_evidence : float or None
        The task-fit gate's largest angle between the guided motion and the task's field
        (degrees, in (0, 90)), the time constant of its average (s, >= 0) and the least evidence
        (s, >= 0) (:class:`~lfd_ds.interaction.task_fit.TaskFitGate` ``fit_angle``, ``window``,
        ``evidence``); None: the gate's own (20, 0.5, 0.3).
    fit_oppose_window : float or None
        The time constant of the gate's average of the opposing force (s, >= 0; ``oppose_window``);
        None: the gate's own (``fit_window``).
    fit_offer_time : float or None
        With ``commit = "offer"`` or ``"let-go"``: the longest offer (s, >= 0) before the gate
        commits while the hand is still on (``offer_time``); None: the commit mode's own (0.4 s
        for "offer"; none for "let-go", where only the let-go commits).
    fit_min_guidance : float or None
        The shortest hand-on time (s, >= 0) of a detected contact that no task explained for it to
        end in a hold; a shorter one is a bump, and the robot returns to the task it had
        (``min_guidance``); None or 0: every such contact holds (the default). Off by default
        because it cannot tell a 0.4 s shove from a 0.6 s push or a turn of the tool
        (docs/guards.md, "A bump is no guidance").
    probe : bool or None
        Whether the guarded controllers (``proposed``, ``proposed-learned``; not ``paper``) probe
        every contact and follow it only when the force answers
        (:class:`~lfd_ds.interaction.probe_gate.ProbeGate`); None: the controller's own (off).
        Force scenarios only: with ``wrench = "full"`` it is ignored.
    assist : bool or None
        Whether the guarded controllers probe every contact only to follow a hand that answers
        at once, without vetoing anything (``ControllerConfig.assist``; the probing gate with
        ``veto=False, hold=False`` and :data:`~lfd_ds.experiments.controllers.ASSIST_TIME`);
        None: the controller's own (on in ``proposed``). Force scenarios only.
    bias_steps : bool or None
        Whether the guarded controllers' bias estimate absorbs an offset step between two samples
        (``ControllerConfig.bias_steps``); None: the controller's own (on). Off for a cell where
        people slap the tool and then hold it still (docs/guards.md, "An offset step is no push").
    fit_detected_law : {"authors", "matching", "direction"} or None
        The belief-update law of the task-fit gate's adaptation once a guidance is detected
        (``detected_law``, :data:`~lfd_ds.interaction.adaptation_law.LAWS`); None: the
        controller's own (the adaptation's law throughout; ``proposed``: the matching law).
        ``"direction"`` switches to a similar task sooner and commits sooner near a point that is
        no task (docs/guards.md, "Judging a detected guidance by its direction").
    fit_switch : bool or None
        Whether, once a guidance is detected, a task other than the beliefs' winner that explains
        it takes over (``ControllerConfig.fit_switch``, the task-fit gate's ``switch_by_fit``);
        None: the controller's own (on in both proposed controllers).
    fit_commit_radius : float or None
        An offer that a light force holds back at the end of its guidance is still committed to
        when the robot is within this distance (m, >= 0) of the task's attractor (the task-fit
        gate's ``commit_radius``); None: the controller's own (0.02 m in ``proposed-learned``,
        none in ``proposed``).
    """

    ds: str = "adaptive"
    composition: str | None = None
    wrench: str = "force"
    commit: str | None = None
    fit_angle: float | None = None
    fit_window: float | None = None
    fit_evidence: float | None = None
    fit_oppose_window: float | None = None
    fit_offer_time: float | None = None
    fit_min_guidance: float | None = None
    probe: bool | None = None
    assist: bool | None = None
    bias_steps: bool | None = None
    fit_detected_law: str | None = None
    fit_switch: bool | None = None
    fit_commit_radius: float | None = None

    #: keys left out of :meth:`Scenario.as_dict` at their default (None)
    OPTIONAL = ("commit", "fit_angle", "fit_window", "fit_evidence", "fit_oppose_window", "fit_offer_time",
                "fit_min_guidance", "probe", "bias_steps", "fit_detected_law", "fit_switch",
                "fit_commit_radius", "assist")

    @classmethod
    def from_dict(cls, data, where: str = "control") -> ControlSpec:
        return cls(**_Where(where).keys(data, [f.name for f in dataclasses.fields(cls)]))

    def __post_init__(self):
        w = _Where("control")
        w.choice("ds", self.ds, DS_MODES)
        if self.composition is not None:
            w.choice("composition", self.composition, COMPOSITIONS)
        w.choice("wrench", self.wrench, WRENCHES)
        if self.commit is not None:
            w.choice("commit", self.commit, COMMITS)
        if self.fit_angle is not None:
            angle = w.number("fit_angle", self.fit_angle, positive=True)
            if angle >= 90.0:
                raise w.fail("fit_angle", "an angle in (0, 90) degrees", self.fit_angle)
            object.__setattr__(self, "fit_angle", angle)
        for key in ("fit_window", "fit_evidence", "fit_oppose_window", "fit_offer_time", "fit_min_guidance",
                    "fit_commit_radius"):
            if getattr(self, key) is not None:
                object.__setattr__(self, key, w.number(key, getattr(self, key), low=0.0))
        if self.probe is not None and not isinstance(self.probe, bool):
            raise w.fail("probe", "true or false", self.probe)
        if self.assist is not None and not isinstance(self.assist, bool):
            raise w.fail("assist", "true or false", self.assist)
        if self.bias_steps is not None and not isinstance(self.bias_steps, bool):
            raise w.fail("bias_steps", "true or false", self.bias_steps)
        if self.fit_detected_law is not None:
            w.choice("fit_detected_law", self.fit_detected_law, LAWS)
        if self.fit_switch is not None and not isinstance(self.fit_switch, bool):
            raise w.fail("fit_switch", "true or false", self.fit_switch)

    @property
    def task_fit(self) -> dict:
        """The :class:`~lfd_ds.interaction.task_fit.TaskFitGate` arguments the file sets
        (``fit_switch`` is the controller's :attr:`ControllerConfig.fit_switch` instead)."""
        names = (("fit_angle", "fit_angle"), ("fit_window", "window"), ("fit_evidence", "evidence"),
                 ("fit_oppose_window", "oppose_window"), ("fit_offer_time", "offer_time"),
                 ("fit_min_guidance", "min_guidance"), ("fit_detected_law", "detected_law"),
                 ("fit_commit_radius", "commit_radius"))
        return {arg: getattr(self, key) for key, arg in names if getattr(self, key) is not None}

    @property
    def is_default(self) -> bool:
        """Whether every key is at its default (the controller runs as it is)."""
        return self == ControlSpec()


def _coerce(cls, value, where: str):
    """``value`` as a ``cls`` spec (from a mapping); errors name ``where``."""
    if isinstance(value, cls):
        return value
    try:
        return cls.from_dict(value, where)
    except ConfigError as exc:
        msg = str(exc)
        raise ConfigError(msg if msg.startswith(where) else f"{where}: {msg.split(': ', 1)[-1]}") from None
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from None
