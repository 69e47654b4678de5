"""A trial: a scenario with its variations drawn for one seed, ready to run.

:func:`draw_trial` (also :meth:`Scenario.draw <lfd_ds.experiments.scenarios.Scenario.draw>`)
resolves task names into points with the task files, draws what ``[variation]`` varies with a
``numpy`` Generator made from the seed, and builds the actors: the simulated people's
parameters and the disturbances (:mod:`lfd_ds.actors`), and the sensor and robot faults
(:mod:`lfd_ds.robots.faults`). The same scenario, seed and tasks give the same trial.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from lfd_ds.actors.disturbances import (
    DisturbanceSchedule,
    ForceNoise,
    Impact,
    Shove,
    Vibration,
    Wobble,
)
from lfd_ds.actors.person import PersonParams, person_params
from lfd_ds.actors.turning import TurnParams
from lfd_ds.errors import ConfigError
from lfd_ds.experiments.scenarios import DisturbanceSpec, GuidanceSpec, RobotSpec, Scenario
from lfd_ds.robots.faults import SensorFaults
from lfd_ds.robots.ft_sensor import FTSensorModel

__all__ = ["Trial", "GuidanceTrial", "draw_trial"]

_NOMINAL_PHASES = (0.0, 2.1, 4.2)
#: The twisting hand's saturation when ``max_torque`` is not given (N m).
DEFAULT_MAX_TORQUE = TurnParams().max_torque


@dataclass(frozen=True)
class GuidanceTrial:
    """One guidance of a trial.

    Attributes
    ----------
    name : str
    start : float
        When the hand takes the tool (s).
    goal : (float, float, float)
        Where the person wants the tool (m, base frame).
    task : str or None
        The goal's task, None for a point that is no task.
    via : tuple of (float, float, float)
    params : PersonParams
    profile : str
    release : str or float
    turn : (float, float, float) or None
        The rotation (rad, base frame) the person also gives the tool; None: no twisting.
    max_torque : float or None
        The twisting hand's saturation (N m).
    """

    name: str
    start: float
    goal: tuple[float, float, float]
    task: str | None
    via: tuple
    params: PersonParams
    profile: str
    release: str | float
    turn: tuple[float, float, float] | None = None
    max_torque: float | None = None

    def as_dict(self) -> dict:
        out = {
            "name": self.name,
            "start_s": self.start,
            "goal": list(self.goal),
            "task": self.task,
            "via": [list(v) for v in self.via],
            "profile": self.profile,
            "release": self.release,
            "params": self.params.as_dict(),
        }
        if self.turn is not None:
            out.update(turn_rad=list(self.turn), max_torque=self.max_torque)
        return out


@dataclass(frozen=True)
class Trial:
    """A scenario with its variations drawn (see the module docstring).

    Attributes
    ----------
    scenario : Scenario
    seed : int or None
        None: the nominal values.
    start_position : (float, float, float)
        TCP start (m), at rest.
    initial_task : str or None
        The task the robot runs first (None: the null DS, holding still).
    guidances : tuple of GuidanceTrial
    disturbances : tuple
        :mod:`lfd_ds.actors.disturbances` items, sorted by start.
    sensor : FTSensorModel
        Nominal noise and zeroing of the F/T chain.
    faults : SensorFaults
    robot : RobotSpec
    torque_disturbances : tuple
        Disturbance items read as moments about the TCP (N m): ``torque = true`` in the file.
    """

    scenario: Scenario
    seed: int | None
    start_position: tuple[float, float, float]
    initial_task: str | None
    guidances: tuple[GuidanceTrial, ...]
    disturbances: tuple
    sensor: FTSensorModel
    faults: SensorFaults
    robot: RobotSpec
    torque_disturbances: tuple = ()

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def duration(self) -> float:
        return self.scenario.duration

    @property
    def tasks(self) -> tuple[str, ...]:
        """Every task the scenario names."""
        return self.scenario.named_tasks

    @property
    def has_faults(self) -> bool:
        return self.faults.any or self.robot.has_faults

    @property
    def has_torques(self) -> bool:
        """Whether anything applies a moment to the tool (a twisting person, torque disturbances)."""
        return bool(self.torque_disturbances) or any(g.turn is not None for g in self.guidances)

    def disturbance_schedule(self) -> DisturbanceSchedule:
        return DisturbanceSchedule(self.disturbances)

    def torque_schedule(self) -> DisturbanceSchedule:
        """The torque disturbances (N m) as a schedule."""
        return DisturbanceSchedule(self.torque_disturbances)

    def without_faults(self) -> Trial:
        """The reference: no disturbances, no sensor or robot faults (noise and zeroing kept)."""
        return dataclasses.replace(
            self, disturbances=(), torque_disturbances=(), faults=SensorFaults(seed=self.faults.seed),
            robot=RobotSpec()
        )

    def as_dict(self) -> dict:
        def dist(d) -> dict:
            out = {"kind": d.kind, "start_s": d.start, "end_s": d.end}
            for k in ("peak", "duration", "rebound", "frequency", "rms", "bandwidth"):
                if hasattr(d, k):
                    out[k] = getattr(d, k)
            for k in ("direction", "amplitude", "phase"):
                if hasattr(d, k):
                    out[k] = list(getattr(d, k))
            return out

        out = {
            "scenario": self.scenario.as_dict(),
            "seed": self.seed,
            "start_position": list(self.start_position),
            "initial_task": self.initial_task,
            "guidances": [g.as_dict() for g in self.guidances],
            "disturbances": [dist(d) for d in self.disturbances],
            "sensor": dataclasses.asdict(self.sensor),
            "faults": dataclasses.asdict(self.faults),
            "robot": dataclasses.asdict(self.robot),
        }
        if self.torque_disturbances:
            out["torque_disturbances"] = [dist(d) for d in self.torque_disturbances]
        return out


class _Draw:
    """Seeded variations; with ``rng=None`` every draw returns its nominal value."""

    def __init__(self, rng):
        self.rng = rng

    def jitter(self, nominal: float, half_width: float) -> float:
        return nominal if self.rng is None else float(nominal + self.rng.uniform(-half_width, half_width))

    def scale(self, nominal: float, rel: float) -> float:
        return nominal if self.rng is None else float(nominal * self.rng.uniform(1 - rel, 1 + rel))

    def uniform(self, nominal: float, low: float, high: float) -> float:
        return nominal if self.rng is None else float(self.rng.uniform(low, high))

    def unit(self, nominal):
        if self.rng is None:
            return nominal
        v = self.rng.standard_normal(3)
        return tuple(float(a) for a in v / np.linalg.norm(v))

    def phases3(self, nominal):
        if self.rng is None:
            return nominal
        return tuple(float(a) for a in self.rng.uniform(0, 2 * math.pi, 3))


def _point(value, tasks: Mapping, what: str) -> tuple[tuple[float, float, float], str | None]:
    if isinstance(value, str):
        try:
            return tuple(float(a) for a in tasks[value].attractor), value
        except KeyError:
            raise ConfigError(f"{what}: expected a task among {sorted(tasks)}, found {value!r}") from None
    return tuple(value), None


def _disturbances(spec: DisturbanceSpec, d: _Draw, fixed_rng, var, index: int, seed) -> list:
    """The actor items of one disturbance spec (several for a train)."""
    start = d.jitter(spec.start, var.disturbance_start) if var else spec.start
    shift = start - spec.start
    mag = d.scale(spec.magnitude, var.disturbance_magnitude) if var else spec.magnitude

    def direction():
        if spec.direction == "random":
            v = (d.rng or fixed_rng).standard_normal(3)
            return tuple(float(a) for a in v / np.linalg.norm(v))
        return d.unit(spec.direction) if (var and var.disturbance_direction) else spec.direction

    kind = spec.kind
    if kind in ("impact", "shove"):
        if spec.rate is None:
            times = [start]
        else:
            n = max(1, int(math.floor((spec.end - spec.start) * spec.rate + 1e-9)))
            times = [start + k / spec.rate for k in range(n)]
        out = []
        for t in times:
            u = direction()
            out.append(
                Impact(t, spec.duration, mag, u, rebound=spec.rebound)
                if kind == "impact"
                else Shove(t, spec.duration, mag, u)
            )
        return out
    end = spec.end + shift
    length = end - start
    if kind == "noise":
        noise_seed = [0 if seed is None else int(seed), index]
        return [
            ForceNoise(
                start,
                length,
                mag,
                spec.frequency,
                seed=int(np.random.SeedSequence(noise_seed).generate_state(1)[0]),
            )
        ]
    u = np.asarray(direction(), dtype=float)
    u = u / np.linalg.norm(u)
    if kind == "wobble":
        freq = spec.frequency
        return [
            Wobble(
                start,
                length,
                tuple(float(a) for a in mag * u),
                freq,
                phase=(0.0, 0.0, 0.0),
                fade=min(0.25 / freq, length / 2),
            )
        ]
    amp = tuple(float(a) for a in np.abs(u) * mag)
    lo_hi = var.vibration_frequency if var else None
    freq = d.uniform(spec.frequency, *lo_hi) if lo_hi else spec.frequency
    phase = d.phases3(spec.phase or _NOMINAL_PHASES) if var else (spec.phase or _NOMINAL_PHASES)
    return [Vibration(start, length, amp, freq, phase=phase, fade=min(0.1, length / 2))]


def draw_trial(scenario: Scenario, seed: int | None, tasks: Mapping) -> Trial:
    """The :class:`Trial` of ``scenario`` for ``seed`` (None: nominal values), with ``tasks``
    (name -> :class:`~lfd_ds.data.tasks.Task`) resolving task names.

    Draw order (a Generator from ``[seed, 5]``): the start, every guidance start, every via point,
    every person's five parameters, then every disturbance in file order (start, magnitude,
    direction, and for a vibration its frequency and phases).
    """
    if seed is not None and (isinstance(seed, bool) or int(seed) != seed):
        raise ConfigError(f"seed: expected an integer or None, found {seed!r}")
    scenario.check_tasks(tasks)
    vary = scenario.seed_variation and seed is not None
    rng = np.random.default_rng([int(seed), 5]) if vary else None
    fixed_rng = np.random.default_rng([0 if seed is None else int(seed), 6])  # for "random" directions
    d = _Draw(rng)
    var = scenario.variation if vary else None
    # the start
    if isinstance(scenario.start, str):
        lo, hi = tasks[scenario.start].start_region
        centre = (np.asarray(lo) + np.asarray(hi)) / 2
        start = tuple(float(d.uniform(c, a, b)) for c, a, b in zip(centre, lo, hi, strict=True))
    else:
        hw = scenario.variation.start
        start = tuple(d.jitter(c, h) for c, h in zip(scenario.start, hw, strict=True))
    # the people
    specs: tuple[GuidanceSpec, ...] = scenario.guidance
    g_starts = [d.jitter(g.start, scenario.variation.guidance_start) for g in specs]
    vias = [tuple(tuple(d.jitter(c, scenario.variation.via) for c in p) for p in g.via) for g in specs]
    person_rng = rng if (rng is not None and scenario.variation.person) else None
    params = [
        person_params(g.profile, person_rng, **({"max_force": g.max_force} if g.max_force else {}))
        for g in specs
    ]
    guidances = []
    for g, t0, via, prm in zip(specs, g_starts, vias, params, strict=True):
        goal, task = _point(g.goal, tasks, "guidance goal")
        turn = None if g.turn_deg is None else tuple(math.radians(a) for a in g.turn_deg)
        torque = None if turn is None else (g.max_torque if g.max_torque is not None else DEFAULT_MAX_TORQUE)
        guidances.append(GuidanceTrial(g.label(), max(0.0, t0), goal, task, via, prm, g.profile, g.release,
                                       turn, torque))
    # the disturbances (moments, ``torque = true``, drawn in the same order, kept apart)
    items, moments = [], []
    for i, spec in enumerate(scenario.disturbance):
        (moments if spec.torque else items).extend(_disturbances(spec, d, fixed_rng, var, i, seed))
    items = [it for it in items if it.start < scenario.duration]
    items.sort(key=lambda it: it.start)
    moments = sorted((it for it in moments if it.start < scenario.duration), key=lambda it: it.start)
    s = scenario.sensor
    sensor = FTSensorModel(
        force_noise=s.noise, torque_noise=s.torque_noise, force_bias=s.zeroing, torque_bias=s.torque_zeroing
    )
    faults = s.faults(seed=0 if seed is None else int(seed))
    return Trial(
        scenario=scenario,
        seed=None if seed is None else int(seed),
        start_position=start,
        initial_task=scenario.initial_task,
        guidances=tuple(guidances),
        disturbances=tuple(items),
        sensor=sensor,
        faults=faults,
        robot=scenario.robot,
        torque_disturbances=tuple(moments),
    )
