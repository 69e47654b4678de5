"""The proactive-follower session: task adaptation and guidance-gated admittance on a robot.

:func:`run_session` plays a :class:`~lfd_ds.experiments.scenarios.Scenario` (a scenario file;
Fig. 13 of Khoramshahi & Billard 2020 by default), drawn for a seed into a
:class:`~lfd_ds.experiments.trial.Trial`, on a robot of the
:class:`~lfd_ds.robots.base.SimulatedRobot` protocol (by default the PyBullet
:class:`~lfd_ds.robots.ur5.UR5Sim`, 1 kHz physics, 125 Hz control), with one of the controllers of
:mod:`lfd_ds.experiments.controllers`, and returns a
:class:`~lfd_ds.experiments.result.SessionResult`: the recorded trace, the configuration and the
metrics (:mod:`lfd_ds.experiments.report.metrics`).

Per control tick the simulated person perceives the true robot state and sets the hand force
for the next period; the disturbances act at the physics rate; the controller reads the F/T
estimate of the observation, the position and the velocity, nothing else. The scenario's
``[control]`` table adjusts the controller first
(:func:`~lfd_ds.experiments.controllers.apply_control`). With ``wrench = "full"`` the controller
also reads the torque and the orientation and commands a 6-D twist; a person who turns the tool
(:class:`~lfd_ds.actors.turning.TurningPerson`) and torque disturbances push with a wrench, and
the result then carries the rotational record (orientation, angular velocities, torques).

The same loop drives the UR backend (:class:`~lfd_ds.robots.ur.URRobot`): over its sim-backed
emulator with the simulated people (:func:`emulated_robot`), or on a real arm with the real person
as the guidance (:func:`live_trial`: no simulated people, disturbances or targets). A robot that
stops on its own (an observation whose status is not OK: a protective stop, a lost connection...)
ends the run with ``stop`` set to its reason; the backend's loop timing (deadline misses, jitter)
is the result's ``robot_loop``.

Real-time factor: simulated time divided by the wall time of the control loop (physics, sensor,
controller, person, recording), measured with ``time.perf_counter``; rendering happens afterwards
and is timed apart (:mod:`lfd_ds.experiments.report.animation`).

References
----------
M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to human
guidance in physical human-robot interaction", Autonomous Robots 44, 1411-1429, 2020.
M. Khoramshahi and A. Billard, "A dynamical system approach to task-adaptation in physical
human-robot interaction", Autonomous Robots 43, 927-946, 2019.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from lfd_ds.actors.disturbances import ForceMixer, WrenchMixer
from lfd_ds.actors.person import STATES, SimulatedPerson
from lfd_ds.actors.turning import TurningPerson, TurnParams
from lfd_ds.data.tasks import load_tasks
from lfd_ds.errors import ConfigError, DataError
from lfd_ds.experiments.controllers import (
    CONTROL_HZ,
    CONTROLLERS,
    PHYSICS_HZ,
    ControllerConfig,
    apply_control,
    controller_config,
    make_controller,
    make_task,
)
from lfd_ds.experiments.report.metrics import compute_metrics
from lfd_ds.experiments.result import SessionResult
from lfd_ds.experiments.scenarios import Expectations, RobotSpec, Scenario, load_scenario
from lfd_ds.experiments.training import MODEL_SEED, ensure_models, fit_task
from lfd_ds.experiments.trial import Trial, draw_trial
from lfd_ds.interaction.adaptation import NULL_NAME
from lfd_ds.interaction.limits import CommandLimits
from lfd_ds.robots.base import Robot, SimulatedRobot
from lfd_ds.robots.faults import FaultyRobot, SensorFaults
from lfd_ds.robots.reach import check_reachable
from lfd_ds.robots.ur5 import UR5Sim
from lfd_ds.robots.ur_emulator import EmulatedUR, UREmulator

__all__ = ["run_session", "run_trial", "fit_models", "default_robot", "emulated_robot", "robot_limits",
           "live_trial"]


def fit_models(tasks: Mapping, seed: int = MODEL_SEED) -> dict:
    """Fit and certify a SEDS model per task from the shipped demonstrations, in memory
    (:func:`lfd_ds.experiments.training.fit_task`; ``fit`` certifies or raises ``StabilityError``)."""
    return {name: fit_task(name, seed=seed)[0] for name in tasks}


def _resolve_models(models, tasks: Mapping) -> dict:
    """The session's models: fitted in memory (None), loaded from a folder (trained there first
    when missing), or given. Fitted and trained with :data:`MODEL_SEED`, not the session's seed:
    a folder filled by a session of seed 3 used to hold other models than one filled by seed 0,
    so the same seed gave another session depending on which session had filled the folder."""
    if models is None:
        return fit_models(tasks)
    if isinstance(models, (str, Path)):
        return ensure_models(models, tasks)
    if isinstance(models, Mapping):
        missing = [n for n in tasks if n not in models]
        if missing:
            raise ConfigError(f"models: expected a DS for every task {sorted(tasks)}, missing {missing}")
        return {n: models[n] for n in tasks}
    raise ConfigError(f"models: expected None, a folder or a mapping task -> DS, "
                      f"found {type(models).__name__}")


def default_robot(trial: Trial, tasks: Mapping, *, gui: bool = False, seed: int = 0) -> SimulatedRobot:
    """The simulated UR5 of a session: the trial's sensor, the tasks' joint workspace box,
    1 kHz physics and 125 Hz control."""
    lo = np.min([tasks[n].workspace_low for n in tasks], axis=0)
    hi = np.max([tasks[n].workspace_high for n in tasks], axis=0)
    return UR5Sim(gui=gui, seed=seed, sensor=trial.sensor, workspace=(lo, hi), physics_hz=PHYSICS_HZ,
                  control_hz=CONTROL_HZ)


def robot_limits(config: ControllerConfig, workspace) -> CommandLimits:
    """The limits a robot backend enforces on every command: the controller's (speed and
    acceleration; its speed limit alone when it has none) and the workspace box ``(low, high)``."""
    base = config.limits if config.limits is not None else CommandLimits(config.max_speed, None)
    return CommandLimits(base.max_speed, base.max_acceleration, workspace)


def emulated_robot(trial: Trial, tasks: Mapping, config: ControllerConfig, *, seed: int = 0,
                   clock: str = "virtual") -> EmulatedUR:
    """The session's robot through the UR backend: :class:`~lfd_ds.robots.ur.URRobot` over the
    sim-backed :class:`~lfd_ds.robots.ur_emulator.UREmulator` of :func:`default_robot`'s UR5, with
    :func:`robot_limits` of the controller and the tasks' box."""
    lo = np.min([tasks[n].workspace_low for n in tasks], axis=0)
    hi = np.max([tasks[n].workspace_high for n in tasks], axis=0)
    emulator = UREmulator(default_robot(trial, tasks, seed=seed), clock=clock)
    return EmulatedUR(emulator, limits=robot_limits(config, (lo, hi)))


def live_trial(trial: Trial) -> Trial:
    """The trial as it runs on a real arm: no simulated people, disturbances or faults (a real
    person guides), and no targets (they are about the simulated people)."""
    off = Expectations(false_detections=None, max_deviation_m=None, detection_latency_s=None,
                       goal_error_m=None, wrong_switches=None, final_error_m=None)
    return dataclasses.replace(trial, scenario=dataclasses.replace(trial.scenario, expect=off), guidances=(),
                               disturbances=(), faults=SensorFaults(seed=trial.faults.seed),
                               robot=RobotSpec())


def _with_faults(robot: Robot, trial: Trial) -> Robot:
    if not trial.has_faults:
        return robot
    return FaultyRobot(robot, trial.faults, command_delay=trial.robot.command_delay,
                       velocity_lag=trial.robot.velocity_lag)


def _simulate(trial: Trial, models: dict, tasks: Mapping, config: ControllerConfig, *,
              robot: Callable[[], Robot], seed: int,
              progress: Callable[[float], None] | None) -> SessionResult:
    order = candidate_tasks(trial, models)
    task = make_task(config, {n: models[n] for n in order}, initial=trial.initial_task or NULL_NAME)
    attractors = {n: np.asarray(tasks[n].attractor, dtype=float) for n in order}
    lo = np.min([tasks[n].workspace_low for n in order], axis=0)
    hi = np.max([tasks[n].workspace_high for n in order], axis=0)
    controller = config.name
    with _with_faults(robot(), trial) as sim:
        dt = sim.dt
        ctrl = make_controller(config, task, dt, workspace=(lo, hi))
        persons = [SimulatedPerson(g.goal, g.start, via=g.via, params=g.params, release=g.release)
                   if g.turn is None else
                   TurningPerson(g.goal, g.start, turn=g.turn, via=g.via, params=g.params,
                                 release=g.release, turn_params=TurnParams(max_torque=g.max_torque))
                   for g in trial.guidances]
        schedule = trial.disturbance_schedule()
        torques = trial.has_torques                       # something twists the tool: a 6-D wrench
        full = config.wrench == "full"
        six = full or torques                             # record the rotational half
        tschedule = trial.torque_schedule() if torques else None
        mixer = WrenchMixer(schedule, tschedule) if torques else ForceMixer(schedule)
        simulated = isinstance(sim, SimulatedRobot)       # a real arm has real people only
        if not simulated and (persons or trial.disturbances or trial.torque_disturbances):
            raise ConfigError(f"scenario {trial.name!r}: simulated people and disturbances need a simulated "
                              f"robot, found {type(sim).__name__}; run a real arm with live_trial(trial)")
        obs = sim.reset(position=trial.start_position)
        has_h = config.has_detector
        T = int(round(trial.duration / dt))
        K = len(task.task_names)
        z3 = lambda: np.zeros((T, 3))  # noqa: E731
        t_arr, X, V, Q = np.zeros(T), z3(), z3(), np.zeros((T, 6))
        XD, XT, XA, FS, FH, FD = z3(), z3(), z3(), z3(), z3(), z3()
        H, E, B = np.full(T, math.nan), np.full(T, math.nan), np.zeros((T, K))
        P, PS = np.full(T, -1, dtype=int), np.zeros(T, dtype=int)
        BIAS, FU = np.full((T, 3), math.nan), z3()
        if six:                                           # orientation, angular velocities, torques
            QO, W, TS, WD, WT, WA, TH, TD = np.zeros((T, 4)), z3(), z3(), z3(), z3(), z3(), z3(), z3()
        hand_t = [0.0, 0.0, 0.0]
        stop = None
        active = 0
        next_progress = 0.0
        limit2 = (config.max_speed * (1 + 1e-9)) ** 2
        angular2 = (config.rotation.get("max_angular_speed", 0.0) * (1 + 1e-9)) ** 2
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
                person = persons[active]
                if torques and isinstance(person, TurningPerson):
                    hand = person.update(t, xl, vl, obs.ee_orientation.tolist(),
                                         obs.ee_angular_velocity.tolist())
                    hand_t = person.torque
                else:
                    hand = person.update(t, xl, vl)
                    hand_t = [0.0, 0.0, 0.0]
                if persons[active].state != 0:
                    P[k] = active
                    PS[k] = persons[active].state
            # the hand is held over the period: a constant force unless a disturbance acts in it
            mixer.hand = (hand[0], hand[1], hand[2])
            if torques:
                mixer.hand_torque = (hand_t[0], hand_t[1], hand_t[2])
                mixing = schedule.active_between(t, t + dt) or tschedule.active_between(t, t + dt)
            else:
                mixing = schedule.active_between(t, t + dt)
            if mixing:
                sim.apply_external_force(mixer)
            elif simulated:
                if torques and (hand_t[0] or hand_t[1] or hand_t[2]):
                    sim.apply_external_force([*hand, *hand_t])
                else:
                    sim.apply_external_force(hand if (hand[0] or hand[1] or hand[2]) else None)
            # the controller sees the F/T estimate, the position and the velocity (with the full
            # wrench also the torque and the orientation), nothing else
            force = obs.wrench[:3]
            if full:
                cmd = ctrl.step(x, obs.wrench, v, obs.ee_orientation)
                c0, c1, c2, w0, w1, w2 = cmd.tolist()
                if not w0 * w0 + w1 * w1 + w2 * w2 <= angular2:
                    raise DataError(f"controller {controller!r} produced an invalid angular command "
                                    f"{cmd[3:].tolist()} at t = {t:.3f} s")
            else:
                cmd = ctrl.step(x, force, v)
                c0, c1, c2 = cmd.tolist()
            if getattr(ctrl, "stopped", False) and stop is None:
                stop = {"t_s": round(float(t), 4), "reason": ctrl.stop_reason}
            if not c0 * c0 + c1 * c1 + c2 * c2 <= limit2:              # also false for NaN
                raise DataError(f"controller {controller!r} produced an invalid command {cmd.tolist()} "
                                f"at t = {t:.3f} s")
            t_arr[k], X[k], V[k], Q[k] = t, x, v, obs.joint_positions
            FS[k], XD[k] = force, cmd[:3]
            if six:
                QO[k], W[k], TS[k], TH[k] = obs.ee_orientation, obs.ee_angular_velocity, obs.wrench[3:6], \
                    hand_t
                if full:
                    WD[k], WT[k] = cmd[3:], ctrl.angular_task_velocity
                    WA[k] = ctrl.angular_admittance_velocity
            xt = ctrl.task_velocity
            XT[k] = xt
            XA[k] = cmd[:3] - xt if config.kind == "fixed-impedance" else ctrl.admittance_velocity
            if has_h:
                H[k], E[k] = ctrl.h, ctrl.energy
            elif config.kind == "fixed-admittance":
                H[k] = 1.0
            B[k] = task.beliefs
            FU[k] = getattr(ctrl, "force_used", force)
            b = getattr(ctrl, "bias_estimate", None)
            if b is not None:
                BIAS[k] = b
            if stop is not None:                 # a guard stopped the controller: stop the robot, say so
                sim.stop()
                T = k + 1
                break
            obs = sim.step(cmd)
            FH[k] = hand
            if mixing:
                FD[k] = mixer.take_mean_disturbance()
                if torques:
                    TD[k] = mixer.take_mean_torque()
            if not obs.ok:                       # the robot stopped on its own (a safety stop): say so
                stop = {"t_s": round(float(obs.time), 4),
                        "reason": getattr(sim, "fault", None) or f"the robot reported {obs.status.value}"}
                T = k + 1
                break
            if progress is not None and t >= next_progress:
                progress(t)
                next_progress += 1.0
        loop, loop_cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        faults = dict(getattr(ctrl, "faults", {}))
        robot_loop = getattr(sim, "loop_stats", None)
    cut = slice(0, T)
    result = SessionResult(
        scenario=trial.scenario, trial=trial, controller=controller, config=config, seed=seed, dt=dt,
        task_names=tuple(task.task_names), attractors=attractors, t=t_arr[cut], x=X[cut], x_dot=V[cut],
        joints=Q[cut], x_dot_desired=XD[cut], x_dot_task=XT[cut], x_dot_admittance=XA[cut],
        force_sensed=FS[cut], force_human=FH[cut], force_disturbance=FD[cut], h=H[cut], energy=E[cut],
        beliefs=B[cut], person=P[cut], person_state=PS[cut], force_used=FU[cut], bias=BIAS[cut], stop=stop,
        faults=faults, timing={"loop_s": loop, "loop_cpu_s": loop_cpu, "simulated_s": T * dt},
        robot_loop=None if robot_loop is None else dict(robot_loop))
    if six:
        result.orientation, result.angular_velocity, result.torque_sensed = QO[cut], W[cut], TS[cut]
        result.torque_human, result.torque_disturbance = TH[cut], TD[cut]
        if full:
            result.angular_velocity_desired, result.angular_velocity_task = WD[cut], WT[cut]
            result.angular_velocity_admittance = WA[cut]
    result.phases = _segment(trial, persons, T * dt, attractors, config.ds)
    return result


def candidate_tasks(trial: Trial, models: Mapping) -> list[str]:
    """The tasks the adaptation chooses among: the scenario's ``tasks`` if it names them, else every
    model, the scenario's own tasks first."""
    if trial.scenario.tasks:
        missing = [n for n in trial.scenario.tasks if n not in models]
        if missing:
            raise ConfigError(f"scenario {trial.name!r}: expected a model for every candidate task, "
                              f"missing {missing}")
        return list(trial.scenario.tasks)
    return [n for n in trial.tasks if n in models] + [n for n in models if n not in trial.tasks]


def _segment(trial: Trial, persons: list[SimulatedPerson], t_end: float, attractors: Mapping,
             ds: str = "adaptive") -> list[dict]:
    """Actual phases: autonomous from the start (or a let-go) to the next first contact; guidance
    from the first contact to the last let-go. With one DS (``ds`` "task" or "null") the robot runs
    that DS again after every let-go, whatever the person's goal."""
    first = None if ds == "null" else trial.initial_task
    out = [{"name": f"{first or 'hold still'} (stiff leader)", "kind": "autonomous", "task": first,
            "goal": None if first is None else [float(a) for a in attractors[first]],
            "start": 0.0}]
    for g, p in zip(trial.guidances, persons, strict=True):
        c = p.first_contact
        if c is None:                              # the person never came (the run ended first)
            break
        out[-1]["end"] = c
        end = p.last_let_go if (p.last_let_go is not None and not p.in_contact) else t_end
        out.append({"name": g.name, "kind": "guidance", "task": g.task, "goal": list(g.goal), "start": c,
                    "end": end, "events": [{"t": round(t, 4), "what": w} for t, w in p.events],
                    "engagements": p.engagements, "person_succeeded": p.succeeded,
                    "person_state_at_end": STATES[p.state], "profile": g.profile})
        if getattr(p, "orientation_goal", None) is not None:
            out[-1]["orientation_goal"] = [float(a) for a in p.orientation_goal]
        if ds == "task":                           # the one DS takes the robot back to its target
            out.append({"name": f"{first} again (stiff leader)", "kind": "autonomous", "task": first,
                        "goal": [float(a) for a in attractors[first]], "start": end})
            continue
        if ds == "null":
            task, after = None, "held where the person left it (passive follower)"
        else:
            task = g.task
            after = (f"{g.task} alone (proactive follower)" if g.task is not None
                     else "held where the person left it (passive follower)")
        out.append({"name": after, "kind": "autonomous", "task": task, "goal": list(g.goal), "start": end})
    if "end" not in out[-1]:
        out[-1]["end"] = t_end
    return [p for p in out if p["end"] > p["start"]]


def run_trial(trial: Trial, models: dict, tasks: Mapping, config: ControllerConfig, *, seed: int = 0,
              gui: bool = False, reference: bool = True, robot: Callable[[], Robot] | None = None,
              progress: Callable[[float], None] | None = None) -> SessionResult:
    """Run a drawn :class:`~lfd_ds.experiments.trial.Trial` (and its reference) and measure it.

    ``models`` and ``tasks`` are mappings name -> DS / Task; see :func:`run_session`.
    """
    config = apply_control(config, trial.scenario.control)
    used = {n: tasks[n] for n in candidate_tasks(trial, models)}

    def make(with_gui: bool) -> Callable[[], Robot]:
        return robot if robot is not None else (lambda: default_robot(trial, used, gui=with_gui, seed=seed))

    result = _simulate(trial, models, tasks, config, robot=make(gui), progress=progress, seed=seed)
    if reference and (trial.disturbances or trial.torque_disturbances or trial.has_faults):
        t0 = time.perf_counter()
        result.reference = _simulate(trial.without_faults(), models, tasks, config, robot=make(False),
                                     progress=None, seed=seed)
        result.timing["reference_s"] = time.perf_counter() - t0
    result.metrics = compute_metrics(result)
    return result


def run_session(scenario: str | Path | Scenario = "fig13", seed: int = 0, models=None, gui: bool = False,
                controller: str | ControllerConfig = "proposed", *, reference: bool = True,
                tasks: Mapping | None = None, adaptation_gain: float | None = None,
                robot: Callable[[], SimulatedRobot] | None = None,
                progress: Callable[[float], None] | None = None) -> SessionResult:
    """Run a scenario on the simulated UR5 (or ``robot``) and measure it.

    Parameters
    ----------
    scenario : str, path or Scenario
        A shipped scenario (``"fig13"``, the default, ``"short"``, ...), a scenario file, or a
        :class:`~lfd_ds.experiments.scenarios.Scenario`.
    seed : int
        Draws the scenario's variations (when it has ``seed_variation``), the sensor noise and the
        faults.
    models : None, folder, or mapping task -> DS
        None: fit SEDS models from the shipped demonstrations in memory; a folder: load
        ``<task>.json`` there (re-certified), training the missing ones first; a mapping: use it.
        Fitting and training use :data:`~lfd_ds.experiments.training.MODEL_SEED`, as the command
        line does, whatever ``seed`` is.
    gui : bool
        Show the PyBullet window (paced to real time, so the real-time factor is about 1).
    controller : str or ControllerConfig
        One of :data:`~lfd_ds.experiments.controllers.CONTROLLERS`, or a configuration.
    reference : bool
        Also run the scenario without disturbances and faults (same seed) for ``max_deviation_m``.
    tasks : mapping, optional
        name -> :class:`~lfd_ds.data.tasks.Task`; default :func:`~lfd_ds.data.tasks.load_tasks`
        (checked for the UR5's reach).
    adaptation_gain : float, optional
        Continuous-time gain of the task adaptation (s/m^2); default 40.
    robot : callable, optional
        ``robot() -> Robot``, called once per run (the reference run too); default
        :func:`default_robot` (the simulated UR5). The scenario's faults wrap it. It must be a
        :class:`~lfd_ds.robots.base.SimulatedRobot` when the scenario has people or disturbances
        (:func:`emulated_robot` is one over the UR backend); a real arm runs a :func:`live_trial`.
    progress : callable, optional
        Called with the simulated time about once per simulated second.

    Returns
    -------
    SessionResult
    """
    if isinstance(controller, ControllerConfig):
        config = (controller if adaptation_gain is None
                  else controller.replace(adaptation_gain=adaptation_gain))
    elif controller in CONTROLLERS:
        config = controller_config(controller, adaptation_gain)
    else:
        raise ConfigError(f"controller: expected one of {sorted(CONTROLLERS)}, found {controller!r}")
    if isinstance(seed, bool) or int(seed) != seed:
        raise ConfigError(f"seed: expected an integer, found {seed!r}")
    seed = int(seed)
    sc = load_scenario(scenario)
    if tasks is None:
        tasks = load_tasks()
        for task in tasks.values():
            check_reachable(task)
    tasks = dict(tasks)
    trial = draw_trial(sc, seed, tasks)
    models = _resolve_models(models, tasks)
    return run_trial(trial, models, tasks, config, seed=seed, gui=gui, reference=reference, robot=robot,
                     progress=progress)
