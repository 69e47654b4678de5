"""Session scenarios as data: phases, the person's scripts, disturbances and the sensor, seeded.

A :class:`Scenario` is what :func:`lfd_ds.experiments.session.run_session` plays on the simulated UR5:

* ``phases``: alternating *autonomous* phases (the robot runs its task alone: the paper's stiff
  leader, and after a guidance the proactive follower finishing the task) and *guidance* phases
  (a :class:`PersonScript`: a simulated person takes the tool at ``start`` and guides it to the
  attractor of the phase's task). A guidance phase lasts from the first contact to the moment the
  person finally lets go, which the closed loop decides; the autonomous phase after it runs until
  the next guidance starts (or the end);
* ``disturbances``: impacts and vibrations (:class:`DisturbanceSpec`) at fixed times, placed where
  the robot works alone;
* ``sensor``: the wrist F/T chain (:class:`~lfd_ds.robots.ft_sensor.FTSensorModel`), which carries the
  sensor noise and bias.

Two scenarios ship (:func:`build_scenario`):

``"fig13"`` (default)
    The story of Fig. 13 of Khoramshahi & Billard (2020), Sec. 6.3, in 38 s: retreat under
    impacts, vibration and sensor noise; guidance to reach-left, recognised, finished alone; a
    partial demonstration toward reach-right that first looks like retreat (the person lifts the
    tool toward the middle and lets go too early), recognised wrongly, corrected by a second,
    direct push, then finished alone; disturbances between the guidances.
``"short"``
    For tests: retreat with disturbances, then one guidance to reach-left, 14 s.

A seed draws the variations (a numpy Generator): disturbance times (+-0.3 s), sizes (+-20 %),
directions and vibration frequencies; guidance start times (+-0.5 s); the person's force limit,
preferred speed, gain and ramps; the robot's start inside the retreat task's start region;
the sensor noise stream (through the simulator's seed). ``seed=None`` gives the nominal values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from lfd_ds.actors.disturbances import DisturbanceSchedule, Impact, Vibration
from lfd_ds.actors.person import PersonParams
from lfd_ds.errors import ConfigError
from lfd_ds.robots.ft_sensor import FTSensorModel

__all__ = [
    "DisturbanceSpec",
    "PersonScript",
    "Phase",
    "Scenario",
    "build_scenario",
    "SCENARIOS",
    "DEFAULT_SENSOR",
]

KINDS = ("autonomous", "guidance")

#: F/T chain of the sessions: white noise 0.5 N / 0.02 N m per sample (five times the FT 300's
#: figure: a noisy shop floor) and an imperfect zeroing (bias of 0.3 N / 0.01 N m standard
#: deviation, drawn per run). No dead-zone and no low-pass, unlike the authors' chain
#: (``FTSensorModel.authors()``: 5 N dead-zone): here the guidance detector alone has to reject
#: the disturbances, which is the claim under test.
DEFAULT_SENSOR = FTSensorModel(force_noise=0.5, torque_noise=0.02, force_bias=0.3, torque_bias=0.01)


@dataclass(frozen=True)
class DisturbanceSpec:
    """One disturbance of a scenario.

    Attributes
    ----------
    kind : {"impact", "vibration"}
    start, duration : float
        Window (s). An impact's duration is its first lobe (5-20 ms).
    amplitude : float
        Peak force of an impact, or the norm of a vibration's per-axis amplitudes (N).
    direction : (float, float, float)
        Impact direction, or the relative per-axis amplitudes of a vibration.
    frequency : float
        Vibration frequency (Hz); unused for impacts.
    rebound : float
        Relative size of an impact's rebound lobe.
    phase : (float, float, float)
        Vibration phase per axis (rad).
    """

    kind: str
    start: float
    duration: float
    amplitude: float
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    frequency: float = 0.0
    rebound: float = 0.0
    phase: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if self.kind not in ("impact", "vibration"):
            raise ConfigError(f"DisturbanceSpec.kind: expected 'impact' or 'vibration', found {self.kind!r}")
        self.build()  # validates

    def build(self) -> Impact | Vibration:
        """The force generator (an :class:`~lfd_ds.actors.disturbances.Impact` or a
        :class:`~lfd_ds.actors.disturbances.Vibration`)."""
        if self.kind == "impact":
            return Impact(self.start, self.duration, self.amplitude, self.direction, rebound=self.rebound)
        d = np.asarray(self.direction, dtype=float)
        n = float(np.linalg.norm(d))
        if not n > 0:
            raise ConfigError(f"DisturbanceSpec.direction: expected a non-zero vector, "
                              f"found {self.direction}")
        amp = tuple(float(a) for a in np.abs(d) / n * self.amplitude)
        return Vibration(self.start, self.duration, amp, self.frequency, phase=self.phase,
                         fade=min(0.1, self.duration / 2))

    @property
    def end(self) -> float:
        return self.build().end

    def as_dict(self) -> dict:
        return {"kind": self.kind, "start": self.start, "end": self.end, "duration": self.duration,
                "amplitude_N": self.amplitude, "direction": list(self.direction),
                "frequency_Hz": self.frequency, "rebound": self.rebound}


@dataclass(frozen=True)
class PersonScript:
    """What the simulated person does in a guidance phase.

    Attributes
    ----------
    via : tuple of (float, float, float)
        Waypoints (m, base frame) on the way to the goal, first engagement only.
    impatient : bool
        Let go as soon as the robot heads toward the current waypoint on its own (partial
        demonstration); the person re-engages when the robot then goes the wrong way.
    params : PersonParams
    """

    via: tuple[tuple[float, float, float], ...] = ()
    impatient: bool = False
    params: PersonParams = field(default_factory=PersonParams)

    def as_dict(self) -> dict:
        return {"via": [list(v) for v in self.via], "impatient": self.impatient,
                "params": self.params.as_dict()}


@dataclass(frozen=True)
class Phase:
    """One phase of a scenario.

    Attributes
    ----------
    name : str
    kind : {"autonomous", "guidance"}
    task : str
        The intended task: the one the robot should run (autonomous) or the one the person shows
        (guidance; the person's goal is its attractor).
    start : float
        Planned start (s): when the person takes the tool (guidance). An autonomous phase starts
        when the previous guidance ends (the first one at 0); its ``start`` is informative.
    person : PersonScript or None
        Guidance phases only.
    """

    name: str
    kind: str
    task: str
    start: float
    person: PersonScript | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ConfigError(f"phase {self.name!r}: kind: expected one of {KINDS}, found {self.kind!r}")
        if (self.kind == "guidance") != (self.person is not None):
            raise ConfigError(f"phase {self.name!r}: expected a PersonScript exactly for guidance phases")
        if not (math.isfinite(self.start) and self.start >= 0):
            raise ConfigError(f"phase {self.name!r}: start: expected a time >= 0 (s), found {self.start!r}")


@dataclass(frozen=True)
class Scenario:
    """A scripted session (see the module docstring).

    Attributes
    ----------
    name, description : str
    duration : float
        Simulated time (s).
    initial_task : str
        The task the robot starts in (its belief is 1 on it).
    start_position : (float, float, float)
        TCP start (m, base frame), at rest.
    phases : tuple of Phase
    disturbances : tuple of DisturbanceSpec
    sensor : FTSensorModel
    seed : int or None
        The seed the variations were drawn with (also seeds the sensor noise).
    """

    name: str
    description: str
    duration: float
    initial_task: str
    start_position: tuple[float, float, float]
    phases: tuple[Phase, ...]
    disturbances: tuple[DisturbanceSpec, ...] = ()
    sensor: FTSensorModel = DEFAULT_SENSOR
    seed: int | None = None

    def __post_init__(self):
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ConfigError(f"scenario {self.name!r}: duration: expected > 0 (s), found {self.duration!r}")
        if not self.phases or self.phases[0].kind != "autonomous" or self.phases[0].task != self.initial_task:
            raise ConfigError(f"scenario {self.name!r}: expected the first phase to be autonomous on the "
                              f"initial task {self.initial_task!r}")
        for a, b in zip(self.phases, self.phases[1:], strict=False):
            if a.kind == b.kind:
                raise ConfigError(f"scenario {self.name!r}: expected autonomous and guidance phases to "
                                  f"alternate, found {a.name!r} and {b.name!r} both {a.kind}")
            if a.kind == "guidance" and b.task != a.task:
                raise ConfigError(f"scenario {self.name!r}: the phase after guidance {a.name!r} should run "
                                  f"its task {a.task!r}, found {b.task!r}")
        starts = [p.start for p in self.guidance_phases]
        if starts != sorted(starts) or any(s >= self.duration for s in starts):
            raise ConfigError(f"scenario {self.name!r}: expected increasing guidance starts inside the "
                              f"duration, found {starts}")
        for d in self.disturbances:
            if d.end > self.duration:
                raise ConfigError(f"scenario {self.name!r}: disturbance at {d.start} s ends after the "
                                  f"duration {self.duration} s")
            for g in self.guidance_phases:
                if d.end > g.start - 1.0 and d.start < g.start + 1.0:
                    raise ConfigError(f"scenario {self.name!r}: disturbance {d.kind} at {d.start:.2f} s is "
                                      f"within 1 s of the guidance starting at {g.start:.2f} s")

    @property
    def guidance_phases(self) -> tuple[Phase, ...]:
        return tuple(p for p in self.phases if p.kind == "guidance")

    @property
    def tasks(self) -> tuple[str, ...]:
        """Every task the scenario names, in order of appearance."""
        seen: list[str] = []
        for name in (self.initial_task, *(p.task for p in self.phases)):
            if name not in seen:
                seen.append(name)
        return tuple(seen)

    def check_tasks(self, known) -> None:
        """Raise ConfigError if a task of the scenario is not in ``known`` (names)."""
        missing = [t for t in self.tasks if t not in known]
        if missing:
            raise ConfigError(f"scenario {self.name!r}: expected tasks among {sorted(known)}, found "
                              f"unknown {missing}")

    def disturbance_schedule(self) -> DisturbanceSchedule:
        return DisturbanceSchedule([d.build() for d in self.disturbances])

    def without_disturbances(self) -> Scenario:
        """The same scenario with no impacts or vibrations (sensor noise kept): the reference."""
        return replace(self, disturbances=())

    def as_dict(self) -> dict:
        return {
            "name": self.name, "description": self.description, "duration_s": self.duration,
            "seed": self.seed, "initial_task": self.initial_task, "start_position": list(self.start_position),
            "phases": [{"name": p.name, "kind": p.kind, "task": p.task, "planned_start_s": p.start,
                        **({"person": p.person.as_dict()} if p.person else {})} for p in self.phases],
            "disturbances": [d.as_dict() for d in self.disturbances],
            "sensor": {k: getattr(self.sensor, k) for k in (
                "force_noise", "torque_noise", "force_bias", "torque_bias", "force_deadzone",
                "torque_deadzone", "lowpass_time_constant")},
        }


# ------------------------------------------------------------------------------------------
# the shipped scenarios
# ------------------------------------------------------------------------------------------

class _Draw:
    """Seeded variations; with ``rng=None`` every draw returns its nominal value."""

    def __init__(self, seed: int | None):
        self.rng = None if seed is None else np.random.default_rng([seed, 5])

    def jitter(self, nominal: float, half_width: float) -> float:
        return nominal if self.rng is None else float(nominal + self.rng.uniform(-half_width, half_width))

    def scale(self, nominal: float, rel: float = 0.2) -> float:
        return nominal if self.rng is None else float(nominal * self.rng.uniform(1 - rel, 1 + rel))

    def uniform(self, nominal: float, low: float, high: float) -> float:
        return nominal if self.rng is None else float(self.rng.uniform(low, high))

    def direction(self, nominal: tuple[float, float, float]) -> tuple[float, float, float]:
        if self.rng is None:
            return nominal
        v = self.rng.standard_normal(3)
        return tuple(float(a) for a in v / np.linalg.norm(v))

    def phases3(self) -> tuple[float, float, float]:
        if self.rng is None:
            return (0.0, 2.1, 4.2)
        return tuple(float(a) for a in self.rng.uniform(0, 2 * math.pi, 3))

    def point(self, nominal, half_widths) -> tuple[float, float, float]:
        return tuple(self.jitter(c, h) for c, h in zip(nominal, half_widths, strict=True))

    def person(self, **overrides) -> PersonParams:
        p = PersonParams(
            max_force=self.uniform(18.0, 15.0, 20.0),
            gain=self.uniform(120.0, 100.0, 140.0),
            preferred_speed=self.uniform(0.18, 0.15, 0.21),
            ramp_up=self.uniform(0.25, 0.2, 0.35),
            ramp_down=self.uniform(0.2, 0.15, 0.3),
        )
        return replace(p, **overrides)


def _impact(d: _Draw, t: float, peak: float, duration: float = 0.015, rebound: float = 0.3,
            direction=(0.6, 0.0, -0.8)) -> DisturbanceSpec:
    return DisturbanceSpec("impact", d.jitter(t, 0.3), duration, d.scale(peak), d.direction(direction),
                           rebound=rebound)


def _vibration(d: _Draw, t: float, duration: float, amplitude: float, frequency: float) -> DisturbanceSpec:
    return DisturbanceSpec("vibration", d.jitter(t, 0.3), duration, d.scale(amplitude),
                           d.direction((0.7, 0.5, 0.5)), frequency=d.uniform(frequency, 10.0, 25.0),
                           phase=d.phases3())


def _start(d: _Draw) -> tuple[float, float, float]:
    # inside the retreat task's start region (x -0.30..0.30, y -0.58..-0.42, z 0.12..0.26)
    return d.point((0.10, -0.50, 0.18), (0.08, 0.03, 0.03))


def _fig13(seed: int | None) -> Scenario:
    d = _Draw(seed)
    start = _start(d)
    g1, g2 = d.jitter(10.0, 0.5), d.jitter(22.0, 0.5)
    # the partial demonstration: the person first lifts the tool toward the middle, which looks
    # like retreat (its attractor is (0, -0.28, 0.38)), and lets go too early
    via = d.point((-0.03, -0.40, 0.33), (0.015, 0.015, 0.015))
    phases = (
        Phase("retreat (stiff leader, disturbances)", "autonomous", "retreat", 0.0),
        Phase("guidance to reach-left", "guidance", "reach-left", g1, PersonScript(params=d.person())),
        Phase("reach-left alone (proactive follower)", "autonomous", "reach-left", g1),
        Phase("partial guidance to reach-right", "guidance", "reach-right", g2,
              PersonScript(via=(via,), impatient=True, params=d.person())),
        Phase("reach-right alone (proactive follower)", "autonomous", "reach-right", g2),
    )
    dist = (
        _impact(d, 1.2, 40.0),                                  # while the robot retreats
        _impact(d, 2.8, 55.0, duration=0.010),
        _vibration(d, 4.0, 2.5, 6.0, 15.0),
        _impact(d, 7.6, 35.0, duration=0.012, rebound=0.5),      # a double knock
        _impact(d, 7.75, 35.0, duration=0.012, rebound=0.5),
        _impact(d, 17.0, 50.0),                                  # parked on reach-left
        _vibration(d, 18.0, 2.0, 6.0, 20.0),
        _impact(d, 32.0, 45.0),                                  # parked on reach-right
        _vibration(d, 33.5, 2.0, 6.0, 12.0),
    )
    return Scenario("fig13", "Fig. 13 of Khoramshahi & Billard (2020): retreat under disturbances, "
                    "guidance to reach-left, a partial guidance to reach-right first recognised wrongly",
                    38.0, "retreat", start, phases, dist, DEFAULT_SENSOR, seed)


def _short(seed: int | None) -> Scenario:
    d = _Draw(seed)
    g1 = d.jitter(5.5, 0.3)
    phases = (
        Phase("retreat (stiff leader, disturbances)", "autonomous", "retreat", 0.0),
        Phase("guidance to reach-left", "guidance", "reach-left", g1, PersonScript(params=d.person())),
        Phase("reach-left alone (proactive follower)", "autonomous", "reach-left", g1),
    )
    dist = (
        _impact(d, 1.0, 45.0),
        _vibration(d, 2.0, 1.5, 6.0, 15.0),
        _impact(d, 3.7, 50.0, duration=0.010),
    )
    return Scenario("short", "retreat under disturbances, then one guidance to reach-left (for tests)",
                    14.0, "retreat", _start(d), phases, dist, DEFAULT_SENSOR, seed)


#: name -> builder(seed) of the shipped scenarios.
SCENARIOS = {"fig13": _fig13, "short": _short}


def build_scenario(name: str | Scenario = "fig13", seed: int | None = 0) -> Scenario:
    """The scenario ``name`` with the variations drawn from ``seed`` (None: nominal values).

    Parameters
    ----------
    name : str or Scenario
        One of :data:`SCENARIOS` (``"fig13"``, ``"short"``); a Scenario is returned as it is.
    seed : int or None

    Raises
    ------
    ConfigError
        For an unknown name.
    """
    if isinstance(name, Scenario):
        return name
    try:
        builder = SCENARIOS[name]
    except (KeyError, TypeError):
        raise ConfigError(f"scenario: expected one of {sorted(SCENARIOS)}, found {name!r}") from None
    if seed is not None and (isinstance(seed, bool) or int(seed) != seed):
        raise ConfigError(f"seed: expected an integer or None, found {seed!r}")
    return builder(None if seed is None else int(seed))
