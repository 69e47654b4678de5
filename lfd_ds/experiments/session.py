"""The proactive-follower session: task adaptation and guidance-gated admittance on the simulated UR5.

:func:`run_session` plays a :class:`~lfd_ds.experiments.scenarios.Scenario` (Fig. 13 of Khoramshahi &
Billard 2020 by default) on :class:`~lfd_ds.robots.ur5.UR5Sim` (1 kHz physics, 125 Hz control) and
returns a :class:`SessionResult`: the recorded trace and the metrics of the issue.

The controller (``controller="proposed"``), per control tick of 8 ms (Sec. 6.3, eq. 12)::

    obs = sim.step(x_d')                       F_e = obs.wrench[:3]  (wrist F/T estimate only)
    h, F~_h = detector(F_e)                    eqs. 4-8 (virtual admittance + energy tank)
    x_t' = TaskAdaptation.step(x, x_r', dt)    beliefs over the task DS + null DS [2019 paper]
    x_a' = admittance(h F_e)                   eq. 3, M_a = 6 kg, D_a = 60 N s/m (A.6)
    x_d' = x_t' + x_a'                         eq. 12, speed limit 1.5 m/s (authors' arm limit)

Parameters and why
------------------
* **Arm admittance** (:data:`ADMITTANCE`): A.6's translational ``M_a = 6``, ``D_a = 60`` at the
  UR5's 125 Hz, with the authors' arm limits (1 m/s^2, 1.5 m/s; ``lasa-code-notes`` Sec. 1.3).
  Lighter admittances (time constants of a few ms) ring at 8 ms steps.
* **Detector** (:data:`DETECTOR`): A.6's virtual admittance ``M = 2``, ``D = 2`` and tank
  ``E_m = 4 J``, ``E_t = 2 J``, ``P_d = 2.5 W``, at the control rate. The authors' code also limits
  the norm of the virtual acceleration and velocity (2 m/s^2, 0.3 m/s; not in the paper); we keep
  both limits and raise them to 10 m/s^2 and 2 m/s. With the authors' values the input power of a
  15 N push is at most 4.5 W: this detector (8 ms steps) reaches h = 0.9 after 3.4 s for a 15 N
  step, 2.0 s for 20 N and never for 10 N (2 m/s^2 alone: 0.73 s for 15 N, 0.92 s for 10 N, plus the
  hand's ramp), which misses the 1 s target. With 10 m/s^2 and 2 m/s it takes 0.38 s for 15 N,
  0.62 s for 10 N and 0.82 s for 8 N, within 8 ms of the unlimited detector
  (:func:`~lfd_ds.interaction.tuning.step_detection_time`: 0.39, 0.63, 0.83 s). The limits still
  bound what a sample can do: 10 m/s^2 = 20 N / M leaves any guidance force up to 20 N untouched,
  but a single in-range 250 N glitch (8 ms) from rest puts 0.14 J into the tank instead of 1.98 J
  (= E_t); 2 m/s bounds the power that sensor bias (or a bump) feeds the tank through the virtual
  velocity left over after a long push (F / D = 7.5 m/s for 15 N), so h returns to 0 after the
  let-go closer to the predicted time, and a glitch in that tail re-triggers it less easily. The tank
  rejects every persistent force below ``sqrt(P_d D)`` = 2.2 N (sensor bias, drift) and the
  scenario's disturbances: an isolated 0.5 N s bump puts at most about ``J^2 / M`` = 0.13 J in
  the tank (explicit Euler; half of it in continuous time), which drains at 2.5 W; a 6 N
  vibration at 10-25 Hz puts in a mean power of ``A^2 D / 2 (D^2 + M^2 w^2)`` <= 2.3 mW; 0.5 N of
  white noise per sample puts in ``3 dt sigma^2 / M`` = 3 mW. For comparison,
  ``tune_detector(0.5, guidance_force=12, disturbance_force=1.6, noise_std=0.5, mass=2, damping=2,
  dt=0.008)`` proposes E_m = 3.90 J, E_t = 1.95 J, P_d = 2.56 W: A.6's values are the same tank to
  within 3 %, so we keep the paper's.
  After a sustained push h sits at ``h_max`` = 0.98 (0.99 cap) and returns to 0 in
  :func:`~lfd_ds.interaction.tuning.predicted_release_time` = 3.1 s (tank empty 0.8 s later).
  Samples with a norm above 300 N (the FT 300's range) or a NaN are sensor faults: zero force.
* **Task adaptation**: the default continuous-time gain (40 s/m^2) of
  :class:`~lfd_ds.interaction.adaptation.TaskAdaptation`, beliefs starting on the scenario's first
  task, with the authors' null-DS rules.

Comparison controllers (``--compare``), the same task adaptation and limits, no detection:
``"admittance-low"`` / ``"admittance-high"`` (fixed admittance ``M = 6``, ``D = 20`` / ``200``,
h = 1) and ``"impedance"`` (fixed impedance ``M = 6``, ``D = 60``,
:class:`~lfd_ds.interaction.impedance.FixedImpedanceController`).

Real-time factor: simulated time divided by the wall time of the control loop (physics, sensor,
controller, person, recording), measured with ``time.perf_counter``; rendering happens afterwards
and is timed apart (``session_report``).

Metric definitions: :func:`~lfd_ds.experiments.session_report.compute_metrics` (re-exported here).

References
----------
M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to human
guidance in physical human-robot interaction", Autonomous Robots 44, 1411-1429, 2020.
M. Khoramshahi and A. Billard, "A dynamical system approach to task-adaptation in physical
human-robot interaction", Autonomous Robots 43, 927-946, 2019.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lfd_ds.errors import ConfigError, DataError
from lfd_ds.actors.disturbances import ForceMixer
from lfd_ds.actors.person import STATES, SimulatedPerson
from lfd_ds.experiments.scenarios import Scenario, build_scenario
from lfd_ds.experiments.session_report import TARGETS, compute_metrics

__all__ = [
    "run_session",
    "SessionResult",
    "WrenchFaults",
    "CONTROLLERS",
    "DETECTOR",
    "ADMITTANCE",
    "TARGETS",
    "make_controller",
    "fit_models",
    "compute_metrics",
]

CONTROL_HZ = 125.0
PHYSICS_HZ = 1000.0
MAX_SPEED = 1.5
#: Guidance detector of the proposed controller (A.6 of the paper; see the module docstring).
DETECTOR = {"mass": 2.0, "damping": 2.0, "tank_size": 4.0, "trigger": 2.0, "dissipation": 2.5,
            "max_acceleration": 10.0, "max_velocity": 2.0, "max_force": 300.0}
#: Arm admittance (A.6 translational part, the authors' arm limits).
ADMITTANCE = {"mass": 6.0, "damping": 60.0, "max_acceleration": 1.0, "max_velocity": MAX_SPEED}
#: Controllers :func:`run_session` knows: name -> description.
CONTROLLERS = {
    "proposed": "guidance detection + admittance (M 6, D 60) + task adaptation, x_d = x_t + x_a (eq. 12)",
    "admittance-low": "fixed admittance M 6, D 20 (h = 1, no detection) + task adaptation",
    "admittance-high": "fixed admittance M 6, D 200 (h = 1, no detection) + task adaptation",
    "impedance": "fixed impedance M 6, D 60 (no detection) + task adaptation",
}


# ------------------------------------------------------------------------------------------
# models
# ------------------------------------------------------------------------------------------

def fit_models(tasks: Mapping, seed: int = 0) -> dict:
    """Fit and certify a SEDS model per task from the shipped demonstrations, in memory
    (:func:`lfd_ds.experiments.training.fit_task`; ``fit`` certifies or raises ``StabilityError``)."""
    from lfd_ds.experiments.training import fit_task

    return {name: fit_task(name, seed=seed)[0] for name in tasks}


def _resolve_models(models, tasks: Mapping, seed: int) -> dict:
    if models is None:
        return fit_models(tasks, seed)
    if isinstance(models, (str, Path)):
        from lfd_ds.experiments.training import ensure_models

        return ensure_models(models, tasks, seed)
    if isinstance(models, Mapping):
        missing = [n for n in tasks if n not in models]
        if missing:
            raise ConfigError(f"models: expected a DS for every task {sorted(tasks)}, missing {missing}")
        return {n: models[n] for n in tasks}
    raise ConfigError(f"models: expected None, a folder or a mapping task -> DS, "
                      f"found {type(models).__name__}")


# ------------------------------------------------------------------------------------------
# controllers and sensor faults
# ------------------------------------------------------------------------------------------

def make_controller(kind: str, task, dt: float):
    """The controller ``kind`` (one of :data:`CONTROLLERS`) around ``task`` (an adaptive task or DS)."""
    from lfd_ds.interaction.admittance import Admittance
    from lfd_ds.interaction.baselines import FixedAdmittance
    from lfd_ds.interaction.controller import MotionComplianceController
    from lfd_ds.interaction.detector import GuidanceDetector
    from lfd_ds.interaction.impedance import FixedImpedance, FixedImpedanceController

    limits = {"max_acceleration": ADMITTANCE["max_acceleration"], "max_velocity": ADMITTANCE["max_velocity"]}
    if kind == "proposed":
        det = GuidanceDetector(dt=dt, dim=3, **DETECTOR)
        adm = Admittance(ADMITTANCE["mass"], ADMITTANCE["damping"], dt, dim=3, **limits)
        return MotionComplianceController(task, det, adm, composition="additive", max_speed=MAX_SPEED)
    if kind in ("admittance-low", "admittance-high"):
        damping = 20.0 if kind == "admittance-low" else 200.0
        return FixedAdmittance(task, ADMITTANCE["mass"], damping, dt, dim=3, max_speed=MAX_SPEED,
                               max_force=DETECTOR["max_force"], **limits)
    if kind == "impedance":
        return FixedImpedanceController(task, FixedImpedance(ADMITTANCE["mass"], 60.0, dt, dim=3,
                                                             max_velocity=MAX_SPEED))
    raise ConfigError(f"controller: expected one of {sorted(CONTROLLERS)}, found {kind!r}")


@dataclass(frozen=True)
class WrenchFaults:
    """Faults injected into the wrench the controller reads (not into the physics).

    Per control tick, independently: with probability ``nan_rate`` one force component becomes NaN;
    with ``spike_rate`` one force component gets ``+-spike`` N (a single-sample glitch; half of
    them within the sensor's 300 N range, half beyond); with ``dropout_rate`` the sensor freezes
    (holds its last value) or reads zeros for 2-12 ticks.

    Parameters
    ----------
    nan_rate, spike_rate, dropout_rate : float
        Probabilities per tick, in [0, 1].
    spike : float
        Spike size (N); the in-range half uses ``spike / 4``.
    seed : int
    """

    nan_rate: float = 0.01
    spike_rate: float = 0.01
    dropout_rate: float = 0.005
    spike: float = 1000.0
    seed: int = 0

    def __post_init__(self):
        for name in ("nan_rate", "spike_rate", "dropout_rate"):
            v = getattr(self, name)
            if not (0.0 <= v <= 1.0):
                raise ConfigError(f"WrenchFaults.{name}: expected a probability in [0, 1], found {v!r}")

    def injector(self) -> Callable[[np.ndarray], np.ndarray]:
        rng = np.random.default_rng([self.seed, 77])
        state = {"left": 0, "held": None, "zeros": False}

        def inject(w: np.ndarray) -> np.ndarray:
            w = w.copy()
            if state["left"] > 0:
                state["left"] -= 1
                return np.zeros(6) if state["zeros"] else state["held"].copy()
            if rng.random() < self.dropout_rate:
                state["left"] = int(rng.integers(2, 13))
                state["zeros"] = bool(rng.random() < 0.5)
                state["held"] = w.copy()
            if rng.random() < self.nan_rate:
                w[int(rng.integers(0, 3))] = math.nan
            if rng.random() < self.spike_rate:
                size = self.spike if rng.random() < 0.5 else self.spike / 4
                w[int(rng.integers(0, 3))] += size * (1 if rng.random() < 0.5 else -1)
            return w

        return inject


# ------------------------------------------------------------------------------------------
# the run
# ------------------------------------------------------------------------------------------

@dataclass
class SessionResult:
    """What :func:`run_session` recorded and measured.

    Row k of every array is control tick k at time ``t[k] = k dt``: the observation at ``t[k]``,
    the command computed from it, and the forces applied during ``[t[k], t[k] + dt)``.

    Attributes
    ----------
    scenario : Scenario
    controller : str
    seed : int
    dt : float
        Control period (s).
    task_names : tuple of str
        Belief columns: ``("null", task, ...)``.
    attractors : dict
        task -> (3,) attractor (m).
    t : ndarray, shape (T,)
    x, x_dot : ndarray, shape (T, 3)
        TCP position (m) and velocity (m/s).
    joints : ndarray, shape (T, 6)
        Joint angles (rad), for the animation.
    x_dot_desired, x_dot_task, x_dot_admittance : ndarray, shape (T, 3)
        Command ``x_d'``, task velocity ``x_t'`` and admittance velocity ``x_a'`` (m/s).
    force_sensed : ndarray, shape (T, 3)
        The F/T force the controller read (N; with injected faults if any).
    force_human, force_disturbance : ndarray, shape (T, 3)
        Force of the person and of the disturbances on the TCP over the tick (N, period mean).
    h, energy : ndarray, shape (T,)
        Human-interaction ratio and tank energy (J); NaN for controllers without a detector.
    beliefs : ndarray, shape (T, K)
    person : ndarray of int, shape (T,)
        Index of the guidance phase whose person is active, -1 if none.
    person_state : ndarray of int, shape (T,)
        Index into :data:`~lfd_ds.actors.person.STATES` of that person's state (0 if none).
    phases : list of dict
        Actual phases: name, kind, task, start, end (s), and for guidance the person's events.
    metrics : dict
        See :func:`compute_metrics`.
    reference : SessionResult or None
        The same run without disturbances (for the deviation metric).
    timing : dict
        Wall times (s).
    """

    scenario: Scenario
    controller: str
    seed: int
    dt: float
    task_names: tuple
    attractors: dict
    t: np.ndarray
    x: np.ndarray
    x_dot: np.ndarray
    joints: np.ndarray
    x_dot_desired: np.ndarray
    x_dot_task: np.ndarray
    x_dot_admittance: np.ndarray
    force_sensed: np.ndarray
    force_human: np.ndarray
    force_disturbance: np.ndarray
    h: np.ndarray
    energy: np.ndarray
    beliefs: np.ndarray
    person: np.ndarray
    person_state: np.ndarray
    phases: list = field(default_factory=list)
    metrics: dict = field(default_factory=dict)
    reference: SessionResult | None = None
    timing: dict = field(default_factory=dict)
    faults: dict = field(default_factory=dict)

    def phase_at(self, t: float) -> dict | None:
        """The phase (dict) running at time ``t``."""
        for p in self.phases:
            if p["start"] <= t < p["end"]:
                return p
        return self.phases[-1] if self.phases and t >= self.phases[-1]["start"] else None

    def save_npz(self, path: str | Path) -> Path:
        """Write the arrays (and the metrics as JSON text) to a ``.npz`` file, atomically."""
        import json

        from lfd_ds._io import _json_default, atomic_path

        arrays = {k: getattr(self, k) for k in (
            "t", "x", "x_dot", "joints", "x_dot_desired", "x_dot_task", "x_dot_admittance", "force_sensed",
            "force_human", "force_disturbance", "h", "energy", "beliefs", "person", "person_state")}
        meta = {"scenario": self.scenario.as_dict(), "controller": self.controller, "seed": self.seed,
                "dt": self.dt, "task_names": list(self.task_names), "phases": self.phases,
                "metrics": self.metrics}
        with atomic_path(path) as tmp:
            np.savez_compressed(tmp, meta=np.array(json.dumps(meta, default=_json_default)), **arrays)
        return Path(path)


def _simulate(sc: Scenario, models: dict, tasks: Mapping, controller: str, *, gui: bool, seed: int,
              adaptation_gain: float | None, wrench_faults: WrenchFaults | None,
              progress: Callable[[float], None] | None) -> SessionResult:
    from lfd_ds.interaction.adaptation import DEFAULT_GAIN, TaskAdaptation
    from lfd_ds.robots.ur5 import UR5Sim

    order = [n for n in sc.tasks if n in models] + [n for n in models if n not in sc.tasks]
    adaptation = TaskAdaptation({n: models[n] for n in order}, initial=sc.initial_task,
                                gain=DEFAULT_GAIN if adaptation_gain is None else adaptation_gain)
    lo = np.min([tasks[n].workspace_low for n in order], axis=0)
    hi = np.max([tasks[n].workspace_high for n in order], axis=0)
    attractors = {n: np.asarray(tasks[n].attractor, dtype=float) for n in order}
    with UR5Sim(gui=gui, seed=seed, sensor=sc.sensor, workspace=(lo, hi), physics_hz=PHYSICS_HZ,
                control_hz=CONTROL_HZ) as sim:
        dt = sim.control_dt
        ctrl = make_controller(controller, adaptation, dt)
        guid = sc.guidance_phases
        persons = [SimulatedPerson(attractors[g.task], g.start, via=g.person.via,
                                   impatient=g.person.impatient, params=g.person.params) for g in guid]
        schedule = sc.disturbance_schedule()
        mixer = ForceMixer(schedule)
        obs = sim.reset(sim.inverse_kinematics(sc.start_position))
        inject = wrench_faults.injector() if wrench_faults is not None else None
        has_h = hasattr(ctrl, "h") and controller == "proposed"
        T = int(round(sc.duration / dt))
        K = len(adaptation.task_names)
        z3 = lambda: np.zeros((T, 3))  # noqa: E731
        t_arr, X, V, Q = np.zeros(T), z3(), z3(), np.zeros((T, 6))
        XD, XT, XA, FS, FH, FD = z3(), z3(), z3(), z3(), z3(), z3()
        H, E, B = np.full(T, math.nan), np.full(T, math.nan), np.zeros((T, K))
        P, PS = np.full(T, -1, dtype=int), np.zeros(T, dtype=int)
        active = 0
        next_progress = 0.0
        limit2 = (MAX_SPEED * (1 + 1e-9)) ** 2
        wall0, cpu0 = time.perf_counter(), time.process_time()
        for k in range(T):
            t = obs.time
            x, v = obs.ee_position, obs.ee_velocity
            xl, vl = x.tolist(), v.tolist()
            # the person perceives the true state and sets the hand force for the next period
            hand = [0.0, 0.0, 0.0]
            while active < len(persons) and persons[active].done:
                active += 1
                if active < len(persons):     # a late person starts after the previous one is done
                    persons[active].start_time = max(persons[active].start_time, t + 1.0)
            if active < len(persons):
                hand = persons[active].update(t, xl, vl)
                if persons[active].state != 0:
                    P[k] = active
                    PS[k] = persons[active].state
            # the hand is held over the period: a constant force unless a disturbance acts in it
            mixer.hand = (hand[0], hand[1], hand[2])
            mixing = schedule.active_between(t, t + dt)
            if mixing:
                sim.apply_external_force(mixer)
            else:
                sim.apply_external_force(hand if (hand[0] or hand[1] or hand[2]) else None)
            # the controller sees the F/T estimate, the position and the velocity, nothing else
            wrench = obs.wrench if inject is None else inject(obs.wrench)
            force = wrench[:3]
            cmd = ctrl.step(x, force, v)
            c0, c1, c2 = cmd.tolist()
            if not c0 * c0 + c1 * c1 + c2 * c2 <= limit2:              # also false for NaN
                raise DataError(f"controller {controller!r} produced an invalid command {cmd.tolist()} "
                                f"at t = {t:.3f} s")
            t_arr[k], X[k], V[k], Q[k] = t, x, v, obs.joint_positions
            FS[k], XD[k] = force, cmd
            xt = ctrl.task_velocity
            XT[k] = xt
            XA[k] = cmd - xt if controller == "impedance" else ctrl.admittance_velocity
            if has_h:
                H[k], E[k] = ctrl.h, ctrl.energy
            elif controller.startswith("admittance"):
                H[k] = 1.0
            B[k] = adaptation.beliefs
            obs = sim.step(cmd)
            FH[k] = hand
            if mixing:
                FD[k] = mixer.take_mean_disturbance()
            if progress is not None and t >= next_progress:
                progress(t)
                next_progress += 1.0
        loop, loop_cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        faults = dict(getattr(ctrl, "faults", {}))
    result = SessionResult(
        scenario=sc, controller=controller, seed=seed, dt=dt, task_names=tuple(adaptation.task_names),
        attractors=attractors, t=t_arr, x=X, x_dot=V, joints=Q, x_dot_desired=XD, x_dot_task=XT,
        x_dot_admittance=XA, force_sensed=FS, force_human=FH, force_disturbance=FD, h=H, energy=E,
        beliefs=B, person=P, person_state=PS, faults=faults,
        timing={"loop_s": loop, "loop_cpu_s": loop_cpu, "simulated_s": T * dt})
    result.phases = _segment(sc, persons, T * dt)
    return result


def _segment(sc: Scenario, persons: list[SimulatedPerson], t_end: float) -> list[dict]:
    """Actual phases: guidance from the first contact to the last let-go."""
    out = []
    start = 0.0
    gi = 0
    skip = False
    for ph in sc.phases:
        if ph.kind == "autonomous":
            if not skip:
                out.append({"name": ph.name, "kind": ph.kind, "task": ph.task, "start": start})
            continue
        p = persons[gi]
        gi += 1
        c = p.first_contact
        if c is None:                              # the person never came (the run ended first)
            skip = True
            continue
        out[-1]["end"] = c
        end = p.last_let_go if (p.last_let_go is not None and not p.in_contact) else t_end
        out.append({"name": ph.name, "kind": ph.kind, "task": ph.task, "start": c, "end": end,
                    "events": [{"t": round(t, 4), "what": w} for t, w in p.events],
                    "engagements": p.engagements, "person_succeeded": p.succeeded,
                    "person_state_at_end": STATES[p.state]})
        start = end
    if "end" not in out[-1]:
        out[-1]["end"] = t_end
    return [p for p in out if p["end"] > p["start"]]


def run_session(scenario: str | Scenario = "fig13", seed: int = 0, models=None, gui: bool = False,
                controller: str = "proposed", *, reference: bool = True, tasks: Mapping | None = None,
                adaptation_gain: float | None = None, wrench_faults: WrenchFaults | None = None,
                progress: Callable[[float], None] | None = None) -> SessionResult:
    """Run a scripted interaction on the simulated UR5 and measure it.

    Parameters
    ----------
    scenario : str or Scenario
        ``"fig13"`` (default), ``"short"``, or a :class:`~lfd_ds.experiments.scenarios.Scenario`.
    seed : int
        Draws the scenario's variations (when given by name) and the sensor noise.
    models : None, folder, or mapping task -> DS
        None: fit SEDS models from the shipped demonstrations in memory; a folder: load
        ``<task>.json`` there (re-certified), training the missing ones first; a mapping: use it.
    gui : bool
        Show the PyBullet window (paced to real time, so the real-time factor is about 1).
    controller : str
        One of :data:`CONTROLLERS`.
    reference : bool
        Also run the scenario without disturbances (same seed) for the deviation metric.
    tasks : mapping, optional
        name -> :class:`~lfd_ds.data.tasks.Task`; default :func:`~lfd_ds.data.tasks.load_tasks`.
    adaptation_gain : float, optional
        Continuous-time gain of the task adaptation (s/m^2); default 40.
    wrench_faults : WrenchFaults, optional
        Faults injected into the wrench the controller reads.
    progress : callable, optional
        Called with the simulated time about once per simulated second.

    Returns
    -------
    SessionResult
    """
    from lfd_ds.data.tasks import load_tasks

    if controller not in CONTROLLERS:
        raise ConfigError(f"controller: expected one of {sorted(CONTROLLERS)}, found {controller!r}")
    if isinstance(seed, bool) or int(seed) != seed:
        raise ConfigError(f"seed: expected an integer, found {seed!r}")
    seed = int(seed)
    sc = build_scenario(scenario, seed)
    tasks = load_tasks() if tasks is None else dict(tasks)
    sc.check_tasks(tasks)
    models = _resolve_models(models, tasks, seed)
    kw = {"gui": gui, "seed": seed, "adaptation_gain": adaptation_gain, "wrench_faults": wrench_faults}
    result = _simulate(sc, models, tasks, controller, progress=progress, **kw)
    if reference and sc.disturbances:
        t0 = time.perf_counter()
        result.reference = _simulate(sc.without_disturbances(), models, tasks, controller, progress=None,
                                     **{**kw, "gui": False})
        result.timing["reference_s"] = time.perf_counter() - t0
    result.metrics = compute_metrics(result)
    return result
