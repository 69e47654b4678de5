"""The result of a session: the recorded trace, the configuration it ran with, its metrics.

:class:`SessionResult` is what :func:`~lfd_ds.experiments.session.run_session` returns. Like
python-control's response objects it is self-contained: the report
(:mod:`lfd_ds.experiments.report`) is a pure function of it, and :meth:`SessionResult.plot`
returns matplotlib axes a caller can compose.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lfd_ds._io import _json_default, atomic_path
from lfd_ds.experiments.controllers import ControllerConfig
from lfd_ds.experiments.report.figures import plot_session_axes
from lfd_ds.experiments.report.metrics import SessionMetrics
from lfd_ds.experiments.scenarios import Scenario
from lfd_ds.experiments.trial import Trial

__all__ = ["SessionResult"]


@dataclass
class SessionResult:
    """What :func:`run_session` recorded and measured.

    Row k of every array is control tick k at time ``t[k] = k dt``: the observation at ``t[k]``,
    the command computed from it, and the forces applied during ``[t[k], t[k] + dt)``.

    Attributes
    ----------
    scenario : Scenario
        The scenario as written.
    trial : Trial
        The scenario drawn for the seed: the times, people, disturbances and faults that ran.
    controller : str
        Name of the controller.
    config : ControllerConfig
        Every parameter the controller ran with.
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
    force_used : ndarray, shape (T, 3), optional
        The force the detector got after the guards (spike filter, bias estimate), N.
    bias : ndarray, shape (T, 3), optional
        The controller's sensor-offset estimate (N); NaN without the bias guard.
    stop : dict or None
        ``{"t_s", "reason"}`` when a guard stopped the robot (the trace ends there).
    phases : list of dict
        Actual phases: name, kind, task, start, end (s), and for guidance the person's events.
    metrics : SessionMetrics or None
        See :func:`~lfd_ds.experiments.report.metrics.compute_metrics`.
    reference : SessionResult or None
        The same run without disturbances (for the deviation metric).
    timing : dict
        Wall times (s).
    faults : dict
        Counts of the sensor and state faults the controller handled.
    robot_loop : dict or None
        The robot backend's loop timing (deadline misses, jitter; ``URRobot.loop_stats``), None for
        a simulator that has none.
    orientation : ndarray, shape (T, 4), optional
        TCP orientation ``(x, y, z, w)``, recorded when the controller reads the full wrench or
        something twists the tool (None otherwise, as every rotational field below).
    angular_velocity, torque_sensed : ndarray, shape (T, 3), optional
        TCP angular velocity (rad/s) and the F/T moment about the TCP the controller could read (N m).
    torque_human, torque_disturbance : ndarray, shape (T, 3), optional
        Moment of the person's hand and of the torque disturbances (N m, period mean).
    angular_velocity_desired, angular_velocity_task, angular_velocity_admittance : ndarray, optional
        Shape (T, 3): commanded ``w_d``, orientation-DS ``w_t`` and rotational-admittance ``w_a``
        (rad/s), with ``wrench = "full"``.
    """

    scenario: Scenario
    trial: Trial
    controller: str
    config: ControllerConfig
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
    force_used: np.ndarray | None = None
    bias: np.ndarray | None = None
    stop: dict | None = None
    phases: list = field(default_factory=list)
    metrics: SessionMetrics | None = None
    reference: SessionResult | None = None
    timing: dict = field(default_factory=dict)
    faults: dict = field(default_factory=dict)
    robot_loop: dict | None = None
    orientation: np.ndarray | None = None
    angular_velocity: np.ndarray | None = None
    torque_sensed: np.ndarray | None = None
    torque_human: np.ndarray | None = None
    torque_disturbance: np.ndarray | None = None
    angular_velocity_desired: np.ndarray | None = None
    angular_velocity_task: np.ndarray | None = None
    angular_velocity_admittance: np.ndarray | None = None

    #: The rotational record (present only when recorded).
    ROTATIONAL = ("orientation", "angular_velocity", "torque_sensed", "torque_human", "torque_disturbance",
                  "angular_velocity_desired", "angular_velocity_task", "angular_velocity_admittance")

    def phase_at(self, t: float) -> dict | None:
        """The phase (dict) running at time ``t``."""
        for p in self.phases:
            if p["start"] <= t < p["end"]:
                return p
        return self.phases[-1] if self.phases and t >= self.phases[-1]["start"] else None

    def plot(self, axes=None):
        """The Fig. 13-like time series (role, forces, h and E, beliefs, velocities) in five
        stacked axes, returned for the caller to compose
        (:func:`~lfd_ds.experiments.report.figures.plot_session_axes`)."""
        return plot_session_axes(self, axes)

    def save_npz(self, path: str | Path) -> Path:
        """Write the arrays (and the metrics as JSON text) to a ``.npz`` file, atomically."""
        arrays = {k: getattr(self, k) for k in (
            "t", "x", "x_dot", "joints", "x_dot_desired", "x_dot_task", "x_dot_admittance", "force_sensed",
            "force_human", "force_disturbance", "h", "energy", "beliefs", "person", "person_state")}
        for k in ("force_used", "bias", *self.ROTATIONAL):
            if getattr(self, k) is not None:
                arrays[k] = getattr(self, k)
        meta = {"scenario": self.scenario.as_dict(), "trial": self.trial.as_dict(),
                "controller": self.controller,
                "controller_config": self.config.as_dict(), "seed": self.seed, "dt": self.dt,
                "task_names": list(self.task_names), "phases": self.phases, "stop": self.stop,
                "robot_loop": self.robot_loop,
                "metrics": None if self.metrics is None else self.metrics.to_dict()}
        with atomic_path(path) as tmp:
            np.savez_compressed(tmp, meta=np.array(json.dumps(meta, default=_json_default)), **arrays)
        return Path(path)
