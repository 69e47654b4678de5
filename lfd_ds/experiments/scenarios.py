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
    commit = "offer"                 # the task-fit gate (guarded controllers) commits to a task
                                     # that explains the guidance after offering 45 % of its field
                                     # for 0.4 s or at the let-go ("offer", the default of both
                                     # proposed controllers), at once ("explained") or only at the let-go
                                     # ("let-go")
    fit_angle = 20.0                 # the task-fit gate: a task explains a guidance when the motion
    fit_window = 0.5                 # stays within fit_angle degrees of its field, averaged with
    fit_evidence = 0.3               # this time constant (s), over at least this much pushing (s);
                                     # default: the gate's own (these values)
    fit_oppose_window = 0.5          # ... and the opposing force's average (s; default fit_window)
    fit_offer_time = 0.4             # with "offer" or "let-go": commit after offering this long (s)
                                     # while the hand is on, unless it holds the offer back
                                     # (default: 0.4 s with "offer", none with "let-go")
    fit_min_guidance = 1.0           # an unexplained contact ends in a hold only if the hand was on
                                     # this long (s); a shorter one is a bump and the robot returns
                                     # to its task (default: off, every one holds)
    bias_steps = true                # the guarded controllers' bias estimate absorbs an offset step
                                     # between two samples (false: off)
    fit_detected_law = "direction"   # the task-fit gate's belief law once a guidance is detected
                                     # (default: the adaptation's own, the matching law of both
                                     # proposed controllers)
    fit_switch = true                # a task other than the beliefs' winner that explains a detected
                                     # guidance takes it over (false: only the winner can)
    fit_commit_radius = 0.02         # an offer a light force holds back at its end is committed to
                                     # within this distance (m) of the task's attractor
                                     # (default: 0.02 in proposed-learned, none in proposed)
    probe = false                    # true: the guarded controllers probe every contact with a
                                     # 3.2 mm out-and-back motion, follow it only if the force answers
                                     # (interaction/probe_gate.py; force scenarios only)
    assist = true                    # the guarded controllers probe every contact the same way and
                                     # follow a hand whose force answers at once, vetoing nothing
                                     # (default: on in proposed; false: off)

    [sensor]                         # the wrist F/T reading the controller sees
    noise = 0.5                      # N RMS per axis (torque_noise: N m)
    zeroing = 0.3                    # N: std of the offset an imperfect zeroing leaves, per run
    bias = [0.0, 0.0, 0.0]           # N, constant offset (a fault)
    drift = [0.0, 0.0, 0.0]          # N/s (a fault)
    step = [0.0, 0.0, 0.0]           # N, an offset that appears at step_time (a fault)
    step_time = 0.0                  # s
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
bias, drift, offset step, spikes, NaN and dropouts and the robot's delay and lag are faults (removed from the
reference run, together with the disturbances). :meth:`Scenario.draw` turns a scenario and a
seed into a :class:`~lfd_ds.experiments.trial.Trial`, the concrete run.
"""

from __future__ import annotations

import dataclasses
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from lfd_ds._io import data_dir
from lfd_ds.errors import ConfigError
from lfd_ds.experiments.scenario_tables import (
    COMMITS,
    COMPOSITIONS,
    DISTURBANCE_KINDS,
    DS_MODES,
    NO_TASK,
    WRENCHES,
    ControlSpec,
    DisturbanceSpec,
    Expectations,
    GuidanceSpec,
    RobotSpec,
    SensorSpec,
    Variation,
    _coerce,
    _task_or_point,
    _Where,
)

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
    "COMMITS",
]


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
