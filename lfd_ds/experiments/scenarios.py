"""Scenarios as data that users write: TOML files, or the same names as keyword arguments.

A scenario says what happens in a session: where the robot starts and which task it runs, when
simulated people take the tool and where they want it, what disturbs the robot, how its F/T
sensor and its velocity loop fail, what a seed varies, and what the run is expected to achieve.
``lfd-ds session --scenario FILE.toml`` runs one; ``fig13`` and ``short`` ship as files of this
format (``scenarios/``), and the campaign's suites are folders of them (``scenarios/suites/``).

File format (every key optional unless marked; unknown keys and bad values are refused with
one line naming the file, the key, what was expected and what was found)::

    name = "example"                 # default: the file's stem
    description = "..."
    family = "sensor"                # for the campaign's tables (default "custom")
    level = "bias 5 N"               # idem (default: the name)
    duration = 30.0                  # s, required
    start = "retreat"                # a task (its start box) or [x, y, z] (m, base frame)
    task = "retreat"                 # the task the robot runs first; "none": hold still (null DS)
    tasks = ["retreat", "reach-left", "reach-right"]   # the candidates of the task adaptation
                                     # (default: every task of the library)
    seed_variation = true            # whether --seed draws the variations of [variation]

    [[guidance]]                     # a simulated person takes the tool
    name = "guidance to reach-left"  # for the report (default from the goal)
    start = 10.0                     # s, required
    goal = "reach-left"              # a task (its attractor) or [x, y, z] (m), required
    max_force = 15.0                 # N (default: the profile's; a given value is not varied)
    profile = "nominal"              # nominal | hesitant | oscillatory | conflicting | weak | strong
    release = "recognised"           # recognised | impatient | goal | seconds after the contact
    via = [[0.0, -0.45, 0.30]]       # via points, in order (first engagement only)
    turn_deg = [0.0, 0.0, 30.0]      # the person also turns the tool by this rotation vector
                                     # (degrees, base frame) from its orientation at the contact
    max_torque = 4.0                 # N m, the twisting hand's saturation (default 4; only with turn_deg)

    [[disturbance]]
    kind = "impact"                  # impact | shove | vibration | wobble | noise
    start = 4.0                      # s, required
    end = 6.5                        # s: the window of vibration, wobble, noise, or of a train
    magnitude = 40.0                 # N: peak (impact, shove), amplitude (vibration, wobble), RMS (noise)
    direction = "random"             # or [x, y, z]
    frequency = 12.0                 # Hz: vibration and wobble; corner frequency of noise
    duration = 0.02                  # s, one impact or shove
    rate = 2.0                       # impacts or shoves per s within [start, end] (a train)
    rebound = 0.3                    # impact: relative size of the rebound lobe
    phase = [0.0, 2.1, 4.2]          # vibration: phase per axis (rad)
    torque = false                   # true: a moment about the TCP (magnitude in N m), not a force:
                                     # a knock on a lever, a cable twisting the tool

    [control]                        # how the controller runs this scenario (every key optional)
    ds = "adaptive"                  # the motion generator: "adaptive" (task adaptation over
                                     # `tasks`, starting on `task`; Sec. 6.3), "task" (`task`'s DS
                                     # alone, no adaptation; Sec. 6.2, Fig. 12) or "null" (x_t' = 0:
                                     # the robot holds and only follows guidance; Sec. 6.1, Fig. 11;
                                     # `task` then only names the workspace and the start box)
    composition = "scaled"           # "additive" x_d' = x_t' + x_a' (eq. 12) or "scaled"
                                     # x_d' = (1 - h) x_t' + x_a' (eq. 1); default: the controller's
    wrench = "force"                 # "force" (default): detection and admittance on the force, the
                                     # orientation held; "full": on force and torque (6-D), a
                                     # rotational admittance and an orientation DS
    commit = "explained"             # the task-fit gate (guarded controllers) commits to a task
                                     # that explains the guidance at once ("explained", default) or
                                     # only at the let-go, offering 45 % of its field until then
                                     # ("let-go")

    [sensor]                         # the wrist F/T reading the controller sees
    noise = 0.5                      # N RMS per axis (torque_noise: N m)
    zeroing = 0.3                    # N: std of the offset an imperfect zeroing leaves, per run
    bias = [0.0, 0.0, 0.0]           # N, constant offset (a fault)
    drift = [0.0, 0.0, 0.0]          # N/s (a fault)
    spike_rate = 0.0                 # fraction of ticks with a spike of spike_magnitude (N)
    spike_magnitude = 100.0
    nan_rate = 0.0                   # fraction of ticks with a non-finite sample
    dropout_rate = 0.0               # fraction of ticks where the previous sample repeats

    [robot]
    command_delay = 0.0              # s, transport delay of velocity commands
    velocity_lag = 0.0               # s, time constant of a first-order lag of the velocity loop

    [variation]                      # what a seed draws (when seed_variation = true)
    start = [0.0, 0.0, 0.0]          # m: half-widths of a point start (a task start: its whole box)
    guidance_start = 0.5             # s
    via = 0.015                      # m
    person = true                    # the person's force, gain, speed and ramps in its profile's ranges
    disturbance_start = 0.3          # s
    disturbance_magnitude = 0.2      # relative
    disturbance_direction = true     # given directions become random ones
    vibration_frequency = [10.0, 25.0]   # Hz (default: not varied)

    [expect]                         # targets; false disables one
    tasks = ["reach-left"]           # the recognised sequence (default: not checked)
    false_detections = 0
    max_deviation_m = 0.005
    detection_latency_s = 1.0
    goal_error_m = 0.02
    wrong_switches = 0               # per guidance
    final_error_m = 0.01             # per autonomous phase with a task
    recognition_time_s = 2.0         # per guidance to a task (default: not checked)
    velocity_rms_mps = 0.02          # RMS of |x_d' - x'| over the run (default: not checked)
    handback_step_mps = 0.01         # per let-go: the largest tick-to-tick change of x_d' while
                                     # the robot takes back over (default: not checked)
    turn_error_deg = 5.0             # per turning guidance: tool vs the person's wanted
                                     # orientation at the let-go (default: not checked)
    final_orientation_error_deg = 1.0    # per autonomous phase: tool vs its nominal orientation
                                         # at the phase's end (default: not checked)

The keys ``turn_deg``, ``max_torque``, ``torque``, ``[control]`` and the last four ``[expect]``
keys appear in :meth:`Scenario.as_dict` only when they are set, so earlier files print as before.
With ``[control] wrench = "full"`` only the guidance detector's tank runs on the torque: the fixed
baselines and the learned gate keep to the force (the orientation held).

The sensor's noise and zeroing are its nominal imperfections (kept in the reference run); its
bias, drift, spikes, NaN and dropouts and the robot's delay and lag are faults (removed from the
reference run, together with the disturbances). :meth:`Scenario.draw` turns a scenario and a
seed into a :class:`~lfd_ds.experiments.trial.Trial`, the concrete run.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from lfd_ds._io import data_dir
from lfd_ds.actors.person import PROFILES, RELEASES
from lfd_ds.errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "Scenario",
    "GuidanceSpec",
    "DisturbanceSpec",
    "SensorSpec",
    "RobotSpec",
    "Variation",
    "Expectations",
    "load_scenario",
    "scenarios_dir",
    "shipped_scenarios",
    "ControlSpec",
    "DISTURBANCE_KINDS",
    "NO_TASK",
    "DS_MODES",
    "COMPOSITIONS",
    "WRENCHES",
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
COMMITS = ("explained", "let-go")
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
        w = _Where(where)
        d = w.keys(data, cls.KEYS)
        for req in ("start", "goal"):
            if req not in d:
                raise w.fail(req, "a value (required)", None)
        return cls(**d)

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
        w = _Where(where)
        d = w.keys(data, cls.KEYS)
        for req in ("kind", "start"):
            if req not in d:
                raise w.fail(req, "a value (required)", None)
        return cls(**d)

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


@dataclass(frozen=True)
class SensorSpec:
    """The wrist F/T reading (``[sensor]``): nominal noise and zeroing, and faults."""

    noise: float = 0.5
    torque_noise: float = 0.02
    zeroing: float = 0.3
    torque_zeroing: float = 0.01
    bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    drift: tuple[float, float, float] = (0.0, 0.0, 0.0)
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
        for name in ("noise", "torque_noise", "zeroing", "torque_zeroing", "spike_magnitude"):
            set_(self, name, w.number(name, getattr(self, name), low=0.0))
        for name in ("spike_rate", "nan_rate", "dropout_rate"):
            set_(self, name, w.fraction(name, getattr(self, name)))
        set_(self, "bias", w.point("bias", self.bias))
        set_(self, "drift", w.point("drift", self.drift))

    @property
    def has_faults(self) -> bool:
        return (
            any(self.bias)
            or any(self.drift)
            or self.spike_rate > 0
            or self.nan_rate > 0
            or self.dropout_rate > 0
        )

    def without_faults(self) -> SensorSpec:
        return dataclasses.replace(
            self, bias=(0.0, 0.0, 0.0), drift=(0.0, 0.0, 0.0), spike_rate=0.0, nan_rate=0.0, dropout_rate=0.0
        )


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
    commit : {"explained", "let-go"} or None
        When the task-fit gate commits; None: the controller's own ("explained").
    """

    ds: str = "adaptive"
    composition: str | None = None
    wrench: str = "force"
    commit: str | None = None

    #: keys left out of :meth:`Scenario.as_dict` at their default (None)
    OPTIONAL = ("commit",)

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


@dataclass(frozen=True)
class Scenario:
    """A session scenario: the file format of the module docstring, as a Python object.

    Built from a file (:func:`load_scenario`, :meth:`from_file`), a mapping (:meth:`from_dict`)
    or keyword arguments with the same names (nested tables as dicts or spec objects)::

        Scenario(name="bias", duration=12.0, start="retreat", task="retreat",
                 sensor={"bias": [5.0, 0.0, 0.0]}, expect={"tasks": []})
    """

    name: str
    duration: float
    start: str | tuple[float, float, float] = "retreat"
    task: str = "retreat"
    tasks: tuple[str, ...] | None = None
    seed_variation: bool = True
    description: str = ""
    family: str = "custom"
    level: str = ""
    guidance: tuple[GuidanceSpec, ...] = ()
    disturbance: tuple[DisturbanceSpec, ...] = ()
    sensor: SensorSpec = field(default_factory=SensorSpec)
    robot: RobotSpec = field(default_factory=RobotSpec)
    variation: Variation = field(default_factory=Variation)
    expect: Expectations = field(default_factory=Expectations)
    control: ControlSpec = field(default_factory=ControlSpec)
    path: Path | None = field(default=None, compare=False)

    TOP_KEYS = (
        "name",
        "description",
        "family",
        "level",
        "duration",
        "start",
        "task",
        "tasks",
        "seed_variation",
        "guidance",
        "disturbance",
        "sensor",
        "robot",
        "variation",
        "expect",
        "control",
    )

    def __post_init__(self):
        where = f"scenario file {str(self.path)!r}" if self.path is not None else f"scenario {self.name!r}"
        w = _Where(where)
        set_ = object.__setattr__
        if not (isinstance(self.name, str) and self.name):
            raise w.fail("name", "a non-empty string", self.name)
        set_(self, "duration", w.number("duration", self.duration, positive=True))
        set_(self, "start", _task_or_point(w, "start", self.start))
        if not (isinstance(self.task, str) and self.task):
            raise w.fail("task", 'a task name or "none"', self.task)
        if self.tasks is not None:
            if not (isinstance(self.tasks, (list, tuple)) and self.tasks
                    and all(isinstance(t, str) and t for t in self.tasks)):
                raise w.fail("tasks", "a non-empty list of task names", self.tasks)
            set_(self, "tasks", tuple(self.tasks))
        for name in ("seed_variation",):
            if not isinstance(getattr(self, name), bool):
                raise w.fail(name, "true or false", getattr(self, name))
        for name in ("description", "family", "level"):
            if not isinstance(getattr(self, name), str):
                raise w.fail(name, "a string", getattr(self, name))
        if not self.level:
            set_(self, "level", self.name)
        if not isinstance(self.guidance, (list, tuple)):
            raise w.fail("guidance", "an array of tables [[guidance]]", self.guidance)
        if not isinstance(self.disturbance, (list, tuple)):
            raise w.fail("disturbance", "an array of tables [[disturbance]]", self.disturbance)
        set_(
            self,
            "guidance",
            tuple(_coerce(GuidanceSpec, g, f"{where}: guidance[{i}]") for i, g in enumerate(self.guidance)),
        )
        set_(
            self,
            "disturbance",
            tuple(
                _coerce(DisturbanceSpec, d, f"{where}: disturbance[{i}]")
                for i, d in enumerate(self.disturbance)
            ),
        )
        for name, cls in (
            ("sensor", SensorSpec),
            ("robot", RobotSpec),
            ("variation", Variation),
            ("expect", Expectations),
            ("control", ControlSpec),
        ):
            set_(self, name, _coerce(cls, getattr(self, name), f"{where}: {name}"))
        if self.control.ds == "task":
            if self.task == NO_TASK:
                raise w.fail("task", 'a task for [control] ds = "task" (its DS runs alone)', self.task)
            if self.tasks is not None and self.task not in self.tasks:
                raise w.fail("tasks", f'the task {self.task!r} among them for [control] ds = "task"',
                             list(self.tasks))
        starts = [g.start for g in self.guidance]
        if starts != sorted(starts) or any(s >= self.duration for s in starts):
            raise w.fail(
                "guidance", f"increasing start times inside the duration ({self.duration:g} s)", starts
            )
        for i, d in enumerate(self.disturbance):
            if d.start >= self.duration or (d.end is not None and d.end > self.duration):
                raise w.fail(
                    f"disturbance[{i}]",
                    f"a window inside the duration ({self.duration:g} s)",
                    [d.start, d.end],
                )

    # -- construction ----------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping, *, path: Path | None = None, name: str | None = None) -> Scenario:
        """A scenario from a mapping with the file's keys (``name`` defaults to ``name``)."""
        where = f"scenario file {str(path)!r}" if path is not None else "scenario"
        d = _Where(where).keys(data, cls.TOP_KEYS)
        if "duration" not in d:
            raise _Where(where).fail("duration", "a number > 0 (s, required)", None)
        d.setdefault("name", name or (path.stem if path is not None else "scenario"))
        return cls(**d, path=path)

    @classmethod
    def from_file(cls, path: str | os.PathLike) -> Scenario:
        """Read and validate a scenario file (``.toml``)."""
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"scenario file {str(p)!r}: expected an existing file, found nothing there")
        try:
            with open(p, "rb") as fh:
                data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(
                f"scenario file {str(p)!r}: expected valid TOML, found a syntax error ({exc})"
            ) from exc
        return cls.from_dict(data, path=p)

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed (nested tables as dicts or specs)."""
        return dataclasses.replace(self, **changes)

    # -- questions ---------------------------------------------------------------------------------
    @property
    def initial_task(self) -> str | None:
        """The task the robot runs first; None for ``task = "none"``."""
        return None if self.task == NO_TASK else self.task

    @property
    def named_tasks(self) -> tuple[str, ...]:
        """Every task the scenario names (candidates, start, first task, goals, expected), in order."""
        names = []
        for n in (
            list(self.tasks or ())
            + ([self.start] if isinstance(self.start, str) else [])
            + [self.initial_task]
            + [g.goal_task for g in self.guidance]
            + list(self.expect.tasks or ())
        ):
            if n is not None and n not in names:
                names.append(n)
        return tuple(names)

    def check_tasks(self, known) -> None:
        """Raise ConfigError if a task of the scenario is not in ``known`` (names)."""
        missing = [t for t in self.named_tasks if t not in known]
        if missing:
            where = (
                f"scenario file {str(self.path)!r}" if self.path is not None else f"scenario {self.name!r}"
            )
            raise ConfigError(f"{where}: expected tasks among {sorted(known)}, found unknown {missing}")

    @property
    def has_faults(self) -> bool:
        """Whether the sensor or the robot has faults."""
        return self.sensor.has_faults or self.robot.has_faults

    def as_dict(self) -> dict:
        """The scenario as a JSON-ready mapping with the file's keys (None for unset values)."""

        def plain(obj):
            if dataclasses.is_dataclass(obj):
                optional = getattr(obj, "OPTIONAL", ())
                return {f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                        if not (f.name in optional and getattr(obj, f.name) == f.default)}
            if isinstance(obj, tuple):
                return [plain(a) for a in obj]
            return obj

        out = {k: plain(getattr(self, k)) for k in self.TOP_KEYS
               if not (k == "control" and self.control.is_default)}
        out["file"] = None if self.path is None else str(self.path)
        return out


def scenarios_dir() -> Path:
    """The folder of the shipped scenario files (``scenarios/``; suites in ``scenarios/suites/``)."""
    return data_dir("scenarios")


def shipped_scenarios() -> list[str]:
    """Names of the shipped scenario files."""
    return sorted(p.stem for p in scenarios_dir().glob("*.toml"))


def load_scenario(name_or_path: str | os.PathLike | Scenario) -> Scenario:
    """A shipped scenario by name (``"fig13"``, ``"short"``, ...) or a scenario file by path."""
    if isinstance(name_or_path, Scenario):
        return name_or_path
    text = str(name_or_path)
    if text.endswith(".toml") or os.sep in text or "/" in text:
        return Scenario.from_file(text)
    path = scenarios_dir() / f"{text}.toml"
    if not path.is_file():
        raise ConfigError(
            f"scenario: expected one of {shipped_scenarios()} or a path to a .toml file, found {text!r}"
        )
    return Scenario.from_file(path)
