"""Kinesthetic demonstrations: a person guides the arm by hand, and the recording starts and stops
on the grip.

The arm runs the **guidance-gated admittance over the null DS**: the session's proposed
controller (:func:`~lfd_ds.experiments.controllers.make_controller`, with its detector, admittance,
spike filter, start-up zeroing and online bias estimate (without its step rule), and command
limits with the task's workspace box) whose only task is the null DS, so the arm holds still
unless a person guides it, and then follows the hand as a passive admittance. Recording is cued
by the grip
(:class:`GripCues`), read from what the controller sees:

* **grip detected**: the detector reports guidance (``h >= grip_h``); the demonstration begins at
  the last tick before that at which the arm was at rest, so the start of the motion is kept;
* **grip released**: the force the controller uses (after its guards), low-passed over
  ``filter_time``, stays below ``release_force`` with the arm at rest for ``release_time``; the
  demonstration ends there, at rest.

:func:`record_guided` is that loop on any :class:`~lfd_ds.robots.base.Robot` (a real arm: the
person is real). :func:`record_kinesthetic_demo` is the third way to make demonstrations in
simulation, next to the scripted teleoperator (:mod:`lfd_ds.actors.teleop`): a
:class:`~lfd_ds.actors.person.SimulatedPerson` takes the tool at the start that the
teleoperator's plan draws (:func:`~lfd_ds.actors.teleop.plan_demo`, seeded by ``(seed, index)``)
and pushes it through the plan's via points to the task's attractor, where it lets go. The person
acts on the simulated arm only through ``apply_external_force``: its force reaches the controller
through the simulated wrist F/T sensor and nothing else, never its intent. The demonstrations are
:class:`~lfd_ds.data.demos.Demonstration` objects like the teleoperator's (same file format).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from lfd_ds.actors.person import SimulatedPerson, person_params
from lfd_ds.actors.teleop import demo_rng, plan_demo
from lfd_ds.data.demos import Demonstration
from lfd_ds.data.tasks import Task
from lfd_ds.ds.analytic import NullDS
from lfd_ds.errors import ConfigError, DataError, RobotError
from lfd_ds.experiments.controllers import ControllerConfig, controller_config, make_controller
from lfd_ds.experiments.scenarios import SensorSpec
from lfd_ds.robots.base import Robot, SimulatedRobot
from lfd_ds.robots.ft_sensor import FTSensorModel

__all__ = ["GripCues", "session_sensor", "kinesthetic_config", "guidance_controller", "record_guided",
           "record_kinesthetic_demo", "DEMONSTRATOR", "PERSON_START", "END_TOLERANCE"]

#: What makes a simulated person a careful demonstrator: it puts the tool on the target (within
#: 5 mm) before it lets go, and does not give up for 30 s.
DEMONSTRATOR = {"goal_radius": 0.005, "give_up_after": 30.0}
#: When the simulated person takes the tool (s after the reset): after the controller's zeroing.
PERSON_START = 0.6
#: A simulated demonstration must end this close to the attractor (m).
END_TOLERANCE = 0.02


@dataclass(frozen=True)
class GripCues:
    """When a kinesthetic recording starts and stops (see the module docstring).

    Attributes
    ----------
    grip_h : float
        The detector's h at which the grip counts as detected.
    release_force : float
        N: below this (low-passed norm of the force the controller uses) the hand has let go.
    rest_speed : float
        m/s: below this the arm is at rest.
    release_time : float
        s: let go and at rest for this long ends the demonstration.
    filter_time : float
        s: time constant of the force's low-pass.
    """

    grip_h: float = 0.5
    release_force: float = 3.0
    rest_speed: float = 0.005
    release_time: float = 0.3
    filter_time: float = 0.1

    def __post_init__(self):
        if not 0.0 < self.grip_h < 1.0:
            raise ConfigError(f"GripCues.grip_h: expected a level in (0, 1), found {self.grip_h!r}")
        for name in ("release_force", "rest_speed", "release_time", "filter_time"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"GripCues.{name}: expected a positive number, found {v!r}")


def session_sensor() -> FTSensorModel:
    """The simulated F/T chain of kinesthetic recordings: the session's nominal one (a scenario's default
    ``[sensor]``: 0.5 N noise, a 0.3 N zeroing error, no dead-zone). The teleoperator's recordings use the
    authors' chain, whose 5 N dead-zone would leave a passive admittance stuck a few cm short of the goal
    (the hand's last push is below it)."""
    s = SensorSpec()
    return FTSensorModel(force_noise=s.noise, torque_noise=s.torque_noise, force_bias=s.zeroing,
                         torque_bias=s.torque_zeroing)


def kinesthetic_config() -> ControllerConfig:
    """The session's ``"proposed"`` controller without the bias guard's step rule and the probe's
    hold and veto.

    A grip is what kinesthetic recording waits for: a hand that grabs the tool and pushes within
    one tick, then holds still, looks like an offset step, and if it were absorbed the let-go would
    leave the estimate's error pushing the arm. And the person who records is known to guide: the
    robot need not hold still for a verdict (the probe's assist still follows an answering hand at
    once)."""
    return controller_config("proposed").replace(bias_steps=False, probe=False)


def guidance_controller(dt: float, task: Task, config: ControllerConfig | None = None):
    """The guidance-gated admittance over the null DS: ``config`` (default
    :func:`kinesthetic_config`) with the null DS as its task and ``task``'s workspace box in its
    limits."""
    cfg = kinesthetic_config() if config is None else config
    return make_controller(cfg, NullDS(3), dt, workspace=task.workspace)


def record_guided(robot: Robot, task: Task, *, start=None, person: SimulatedPerson | None = None,
                  config: ControllerConfig | None = None, cues: GripCues | None = None,
                  seed: int | None = None, max_time: float = 60.0,
                  on_tick=None) -> tuple[Demonstration, dict]:
    """Record one demonstration guided by hand, from the grip to the release.

    Parameters
    ----------
    robot : Robot
        Reset here (to ``start`` with the task's orientation, if given), stopped at the end.
    task : Task
        Its workspace box bounds the commands.
    start : array-like, shape (3,), optional
        Where the episode starts (m); None: where the arm is.
    person : SimulatedPerson, optional
        A simulated hand on a :class:`~lfd_ds.robots.base.SimulatedRobot`; None for a real arm.
    config : ControllerConfig, optional
        The controller (default ``"proposed"``), run over the null DS.
    cues : GripCues, optional
    seed : int, optional
        Passed to ``robot.reset`` (a simulator's sensor noise).
    max_time : float
        Longest episode (s), waiting for the grip included.
    on_tick : callable, optional
        Called with every observation.

    Returns
    -------
    demo : Demonstration
        From the last rest before the grip to the release, times from 0, at the control rate.
    info : dict
        Cue times (s, episode time), duration, peak force and speed, the robot's loop timing.

    Raises
    ------
    DataError
        If no grip is detected, or the hand does not let go, within ``max_time``.
    RobotError
        If the robot or the controller's sensor guard stops the arm.
    """
    cues = GripCues() if cues is None else cues
    if person is not None and not isinstance(robot, SimulatedRobot):
        raise ConfigError(f"a simulated person needs a simulated robot, found {type(robot).__name__}")
    dt = robot.dt
    ctrl = guidance_controller(dt, task, config)
    orientation = None if start is None else task.orientation
    obs = robot.reset(position=start, orientation=orientation, seed=seed)
    alpha = -math.expm1(-dt / cues.filter_time)
    log, f_lp, calm = [], 0.0, 0.0
    begin = end = t_grip = None
    last_rest = 0
    try:
        for k in range(int(math.ceil(max_time / dt))):
            x, v = obs.ee_position, obs.ee_velocity
            if person is not None:
                hand = person.update(obs.time, x.tolist(), v.tolist())
                robot.apply_external_force(hand if any(hand) else None)
            cmd = ctrl.step(x, obs.wrench[:3], v)
            if ctrl.stopped:
                raise RobotError(f"kinesthetic recording: the controller stopped the arm: {ctrl.stop_reason}")
            log.append(obs)
            if on_tick is not None:
                on_tick(obs)
            speed = float(np.linalg.norm(v))
            f_lp += alpha * (float(np.linalg.norm(ctrl.force_used)) - f_lp)
            if begin is None:
                if speed < cues.rest_speed:
                    last_rest = k
                if ctrl.h >= cues.grip_h:
                    begin, t_grip = last_rest, obs.time
            else:
                calm = calm + dt if (f_lp < cues.release_force and speed < cues.rest_speed) else 0.0
                if calm >= cues.release_time:
                    end = k
                    break
            obs = robot.step(cmd)
            if not obs.ok:
                why = (getattr(robot, "fault", None)
                       or f"kinesthetic recording: the robot reported {obs.status.value}")
                raise RobotError(why, obs.status.value)
    finally:
        if person is not None:
            robot.apply_external_force(None)
        if obs.ok:
            robot.stop()
    if begin is None:
        raise DataError(f"kinesthetic recording: no grip detected within {max_time:g} s (expected the "
                        f"detector's h >= {cues.grip_h}; found at most {ctrl.h:.2f} at the end)")
    if end is None:
        raise DataError(f"kinesthetic recording: the hand did not let go within {max_time:g} s (expected "
                        f"|F| < {cues.release_force} N at rest for {cues.release_time} s)")
    part = log[begin:end + 1]
    t = np.array([o.time for o in part])
    F = np.array([o.wrench[:3] for o in part])
    V = np.array([o.ee_velocity for o in part])
    demo = Demonstration(times=t - t[0], positions=np.array([o.ee_position for o in part]), velocities=V,
                         orientations=np.array([o.ee_orientation for o in part]),
                         wrenches=np.array([o.wrench for o in part]),
                         extras={"joint_positions": np.array([o.joint_positions for o in part])})
    info = {"start_s": round(float(t[0]), 4), "grip_s": round(float(t_grip), 4),
            "release_s": round(float(t[-1]), 4), "duration_s": round(float(t[-1] - t[0]), 4),
            "peak_force_N": round(float(np.max(np.linalg.norm(F, axis=1))), 3),
            "peak_speed_mps": round(float(np.max(np.linalg.norm(V, axis=1))), 4), "cues": asdict(cues)}
    loop = getattr(robot, "loop_stats", None)
    if loop is not None:
        info["robot_loop"] = dict(loop)
    return demo, info


def record_kinesthetic_demo(robot: SimulatedRobot, task: Task, seed: int, index: int, *,
                            config: ControllerConfig | None = None, cues: GripCues | None = None,
                            max_time: float = 40.0, on_tick=None) -> tuple[Demonstration, dict]:
    """Demonstration ``index`` of a recording seeded with ``seed``, guided by a simulated person.

    The start and the via points are the teleoperator's plan (:func:`~lfd_ds.actors.teleop.plan_demo`
    with :func:`~lfd_ds.actors.teleop.demo_rng`); the person is a nominal one drawn from the same
    generator, a careful :data:`DEMONSTRATOR` that lets go on the attractor.

    Returns
    -------
    demo : Demonstration
    info : dict
        The index, the start and via points, the person's parameters and events, and
        :func:`record_guided`'s information.
    """
    rng = demo_rng(seed, index)
    plan = plan_demo(task, rng)
    params = person_params("nominal", rng, **DEMONSTRATOR)
    person = SimulatedPerson(task.attractor, PERSON_START, via=plan.via_points, params=params, release="goal")
    demo, info = record_guided(robot, task, start=plan.start, person=person, config=config, cues=cues,
                               seed=plan.sensor_seed, max_time=max_time, on_tick=on_tick)
    miss = float(np.linalg.norm(demo.end - task.attractor))
    if miss > END_TOLERANCE:
        raise DataError(f"kinesthetic demonstration {index}: expected it to end within {END_TOLERANCE} m of "
                        f"the attractor {task.attractor.tolist()}, found {miss:.3f} m (person: "
                        f"{person.events[-3:]})")
    return demo, {"index": int(index), "start": plan.start.round(6).tolist(),
                  "via_points": plan.via_points.round(6).tolist(), "person": params.as_dict(),
                  "person_events": [[round(t, 4), w] for t, w in person.events], **info}
