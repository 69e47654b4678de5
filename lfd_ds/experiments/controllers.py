"""The controllers a session can run, and the parameters each one runs with.

A :class:`ControllerConfig` is data: the detector, the admittance, the composition, the task
adaptation and the limits. :func:`make_controller` builds the controller it describes around a
task (an adaptive task or a DS). A :class:`~lfd_ds.experiments.result.SessionResult` carries the
configuration it ran with, so its report never reads module constants.

The proposed controller (``"proposed"``), per control tick of 8 ms (Khoramshahi & Billard 2020,
Sec. 6.3, eq. 12)::

    obs = robot.step(x_d')                     F_e = obs.wrench[:3]  (wrist F/T estimate only)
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

The guards of the proposed controller (each can be switched off in its :class:`ControllerConfig`;
``"paper"`` is the paper's method with none of them):

* ``spike_filter``: robust pre-filter of the F/T force, and a stop when the sensor is unusable
  for 0.1 s (:mod:`lfd_ds.interaction.wrench_filter`);
* ``bias_estimate``: zeroing at start-up (0.3 s, the robot holds still) and a rate-limited online
  offset estimate; with ``bias_steps`` an offset step between two samples, while nothing pushes,
  is absorbed at once (:mod:`lfd_ds.interaction.bias`);
* ``task_fit``: proactive only when a task explains the guidance, otherwise a passive follower
  that holds where the person left it; beliefs move only while someone guides; an explained task
  is offered (45 % of its field) for :data:`OFFER_TIME` or until the let-go before the robot
  commits to it (``commit = "offer"``) (:mod:`lfd_ds.interaction.task_fit`; ``[control]
  fit_min_guidance`` turns on its bump rule, off by default);
* ``adaptation_law = "matching"``: the velocity-matching belief update, which lets a committed
  robot switch to a similar task (:mod:`lfd_ds.interaction.adaptation`; opt-in, ``[control]
  fit_detected_law = "direction"``: the direction law once a guidance is detected, which switches
  sooner but also commits sooner near a point that is no task, docs/guards.md, "Judging a detected
  guidance by its direction");
* ``limits``: speed 0.5 m/s, acceleration 2 m/s^2 and the tasks' workspace box on every command
  (:mod:`lfd_ds.interaction.limits`);
* ``assist`` (and the opt-in ``probe``): every contact on the force below 18 N is probed with a
  3 cm/s sine across it (at most 3.2 mm out and back); a force that answers the motion as a
  hand's does (>= 10 N s/m) is followed at once; with ``probe`` h is held at 0 until the verdict
  and a force that does not answer is never followed and, rejected twice, becomes bias
  (:mod:`lfd_ds.interaction.probe_gate`).

A scenario's ``[control]`` table (:class:`~lfd_ds.experiments.scenarios.ControlSpec`) adjusts a
configuration with :func:`apply_control`: the motion generator (``ds``: task adaptation, one
task's DS alone, or the null DS), the composition, and the wrench:

* ``wrench = "full"`` (6-D, the authors' robot code; :data:`ROTATION`): the detector runs on force
  and torque (:class:`~lfd_ds.interaction.wrench_detector.WrenchDetector`, A.6's virtual mass
  ``diag(2, 2, 2, 1, 1, 1)`` and damping ``2 I``; the authors' angular limits of 0.2 rad/s^2 and
  0.2 rad/s cap the torque power at 0.2 |tau|, so a 4 N m twist could never fill the tank against
  ``P_d`` = 2.5 W: raised to 10 rad/s^2 and 2 rad/s, the linear limits' numbers, which leave any
  twist up to 10 N m untouched; torque samples above the FT 300's 30 N m are faults); a rotational
  admittance (A.6's rotational ``M_a = diag(1, 1, 0.5)``, ``D_a = 15``, at most 1 rad/s) lets a
  detected person turn the tool; the orientation DS (:mod:`lfd_ds.ds.orientation`, gain
  10 / 15 = 2/3 1/s, the authors' rotational coupling spring over its damping, at most 0.5 rad/s)
  brings the tool back to the orientation of the start when h returns to 0 (eq. 1 for the
  rotation; :mod:`lfd_ds.interaction.wrench_controller`). The guards (spike filter, bias
  estimate) act on the force, the bias estimate in the sensor's frame (the tool turns, and an F/T
  offset turns with it); the torque has the range check. With the learned gate
  (``proposed-learned``) the gate judges the force as on 3-D sessions and a tank with the
  tank-only controller's values judges the torque alone, ``h = max(h_f, h_tau)``
  (:mod:`lfd_ds.interaction.learned_wrench`). Default ``"force"``: the orientation is held and
  torques are ignored, as before.

Comparison controllers (``--compare``), the same task adaptation and limits, no detection:
``"admittance-low"`` / ``"admittance-high"`` (fixed admittance ``M = 6``, ``D = 20`` / ``200``,
h = 1) and ``"impedance"`` (fixed impedance ``M = 6``, ``D = 60``,
:class:`~lfd_ds.interaction.impedance.FixedImpedanceController`).

References
----------
M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to human
guidance in physical human-robot interaction", Autonomous Robots 44, 1411-1429, 2020.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from lfd_ds._io import data_dir
from lfd_ds.ds.orientation import OrientationDS
from lfd_ds.errors import ConfigError
from lfd_ds.experiments.scenario_tables import COMMITS, DS_MODES, WRENCHES
from lfd_ds.interaction.adaptation import DEFAULT_GAIN, LAWS, TaskAdaptation
from lfd_ds.interaction.admittance import Admittance
from lfd_ds.interaction.baselines import FixedAdmittance
from lfd_ds.interaction.bias import BiasEstimator
from lfd_ds.interaction.classifier import GuidanceClassifier, load_classifier
from lfd_ds.interaction.controller import MotionComplianceController
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.fixed_task import FixedTask
from lfd_ds.interaction.impedance import FixedImpedance, FixedImpedanceController
from lfd_ds.interaction.learned_detector import LearnedDetector
from lfd_ds.interaction.learned_wrench import LearnedWrenchDetector
from lfd_ds.interaction.limits import CommandLimits
from lfd_ds.interaction.probe_gate import PROBE_GATE, ProbeGate
from lfd_ds.interaction.task_fit import TaskFitGate
from lfd_ds.interaction.wrench_controller import WrenchComplianceController
from lfd_ds.interaction.wrench_detector import WrenchDetector
from lfd_ds.interaction.wrench_filter import SpikeFilter

__all__ = [
    "ControllerConfig",
    "CONTROLLERS",
    "DETECTOR",
    "ADMITTANCE",
    "CONTROL_HZ",
    "PHYSICS_HZ",
    "MAX_SPEED",
    "controller_config",
    "make_controller",
    "make_task",
    "make_detector",
    "default_classifier_path",
    "LEARNED_TANK",
    "ASSIST_TIME",
    "ASSIST_MAX_FORCE",
    "LEARNED_GATE",
    "DEFAULT_DETECTOR",
    "with_detector",
    "ROTATION",
    "apply_control",
]

CONTROL_HZ = 125.0
PHYSICS_HZ = 1000.0
MAX_SPEED = 1.5
#: Guidance detector of the proposed controller (A.6 of the paper; see the module docstring).
DETECTOR = {"mass": 2.0, "damping": 2.0, "tank_size": 4.0, "trigger": 2.0, "dissipation": 2.5,
            "max_acceleration": 10.0, "max_velocity": 2.0, "max_force": 300.0}
#: Arm admittance (A.6 translational part, the authors' arm limits).
ADMITTANCE = {"mass": 6.0, "damping": 60.0, "max_acceleration": 1.0, "max_velocity": MAX_SPEED}
#: Controllers :func:`make_controller` knows: name -> description.
CONTROLLERS = {
    "proposed": "the paper's method (detector + admittance M 6, D 60 + task adaptation, eq. 12) with the "
                "robustness guards: spike filter, bias estimate, task-fit gate (a task is offered 0.4 s "
                "before it is committed to; a task that fits a detected guidance takes it over), matching "
                "law, command limits, a probe that follows a hand whose force answers it at once",
    "proposed-learned": "the proposed controller with the learned guidance gate on a more sensitive tank "
                        "(h_eff = h p(guidance), lfd_ds.interaction.learned_detector); the same task-fit "
                        "gate and offer",
    "paper": "the paper's method as published: detector + admittance (M 6, D 60) + task adaptation, "
             "x_d = x_t + x_a (eq. 12), no guards",
    "admittance-low": "fixed admittance M 6, D 20 (h = 1, no detection) + task adaptation",
    "admittance-high": "fixed admittance M 6, D 200 (h = 1, no detection) + task adaptation",
    "impedance": "fixed impedance M 6, D 60 (no detection) + task adaptation",
}
KINDS = ("detector", "fixed-admittance", "fixed-impedance")
#: Share of an explained task's field the gate offers before the let-go with ``commit = "let-go"``
#: (below 0.5, so the largest belief stays the null DS until the robot commits).
LET_GO_ASSIST = 0.45
#: Longest offer with ``commit = "offer"`` (s): the task is committed to after it even if the hand is
#: still on, unless the hand holds it back (chosen on seeds 0-4; docs/guards.md, "Offering a task before
#: committing to it").
OFFER_TIME = 0.4
#: The rotational half of ``wrench = "full"`` (see the module docstring): the detector's virtual
#: inertia (kg m^2) and damping (N m s/rad) of A.6 eq. 48 with their limits (rad/s^2, rad/s) and the
#: torque range (N m); the arm admittance's rotational part of eq. 47 (kg m^2, N m s/rad, rad/s);
#: the orientation DS's gain (1/s) and speed limit (rad/s); the command's angular speed limit.
ROTATION = {"detector_mass": 1.0, "detector_damping": 2.0, "detector_max_acceleration": 10.0,
            "detector_max_velocity": 2.0, "max_torque": 30.0, "mass": [1.0, 1.0, 0.5], "damping": 15.0,
            "max_velocity": 1.0, "ds_gain": 10.0 / 15.0, "ds_max_speed": 0.5, "max_angular_speed": 1.0}
DETECTOR_KINDS = ("tank", "learned")
#: The task-fit gate's arguments a configuration (or a scenario's ``[control]``) may set.
TASK_FIT_PARAMS = ("fit_angle", "window", "evidence", "oppose_window", "offer_time", "min_guidance",
                   "detected_law", "commit_radius")
#: The tank under the learned gate: more sensitive than A.6's (the gate rejects what it lets through);
#: chosen by ``lfd-ds tune`` on training logs (see the README).
LEARNED_TANK = {**DETECTOR, "tank_size": 1.0, "trigger": 0.5, "dissipation": 1.5}
#: The gate: thresholds of p(guidance), its time constants, the confirmation, re-arming, latch and
#: close times (s). Tank and gate as chosen by ``lfd-ds tune --delay 0.9 --classifier ...`` on the
#: training logs (seeds 100-101, no slow wobble; README, "Learned guidance detection"). A close time
#: of 0.1 s helps hesitant people and similar-task switches but doubles what a slow wobble drags the
#: robot (docs/learned-detection.md, "The close time"), so it is off.
LEARNED_GATE = {"p_on": 0.7, "p_off": 0.3, "rise_time": 0.1, "fall_time": 0.1, "confirm_time": 0.3,
                "rearm_time": 0.6, "latch_time": 0.1, "close_time": 0.0}
#: ``proposed-learned``'s task-fit gate commits to an offer that a light force holds back at the end
#: of its guidance if the robot is this close to the task's attractor (m; the goal-error target).
COMMIT_RADIUS = 0.02
#: Time constant (s) of the probing gate's assist (``ControllerConfig.assist``): once a probe has
#: found that the force answers the motion as a hand's does, h rises to 1 with it, whatever the
#: tank holds (docs/guards.md, "A hand that answers is followed at once").
ASSIST_TIME = 0.1
#: A strong contact's force (N): above the 5-14 N of weak and hesitant hands, below the 20-60 N of the
#: campaign's impacts and shoves. With the probe's hold and veto (``probe``) a contact that is this
#: strong at its onset waits :data:`SETTLE_TIME` before its probe moves, and a knock or a short shove
#: fades meanwhile and is rejected without moving the tool; with the assist alone such contacts are
#: not probed (the tank judges them, as it does strong hands, within 0.3-0.4 s).
ASSIST_MAX_FORCE = 18.0
#: How long a strong onset's probe waits (s) with ``probe``: a 100 ms shove's smoothed force has
#: fallen to 37 % of its peak 50 ms after it ends (the probing gate's 50 ms low-pass), so it is
#: rejected before the probe moves; a hand's onset is a rising force of a few N and never waits.
SETTLE_TIME = 0.15
#: Continuous-time gain of the proposed controller's (matching-law) task adaptation (s/m^2).
PROPOSED_GAIN = 100.0
#: ``proposed-learned`` takes ``proposed``'s task-fit gate whole: its values (20 degrees, a 0.5 s
#: average, 0.3 s of evidence) and its offer (``commit = "offer"``). It used to keep the gate's
#: earlier values (25 degrees, 0.25 s, 0.2 s) and commit at once, because with the stricter values
#: alone, committing at once, the learned gate dropped h while a person held back a robot that had
#: committed to a task near their goal, and the robot drove 208 mm off in 4 of 5 tuning runs. The
#: offer removes that case (a task held back is declined, not committed to). Chosen on seeds 0-4
#: of the people, switch, fig13 and delay scenarios (100 runs each): 77 runs met every target with
#: the earlier values, 80 with them and the offer, 83 with 20 degrees, 0.25 s, 0.2 s and the offer,
#: 85 with the whole gate; on the held-out seeds 10-14, 291 of 320 against 274
#: (docs/learned-detection.md, "The learned controller offers a task too").


@dataclass(frozen=True)
class ControllerConfig:
    """Everything a session controller runs with (SI units).

    Attributes
    ----------
    name : str
        Key in :data:`CONTROLLERS`.
    description : str
    kind : {"detector", "fixed-admittance", "fixed-impedance"}
        Guidance detection gating an admittance (the paper's method), an admittance with h = 1,
        or a fixed impedance.
    detector : dict
        :class:`~lfd_ds.interaction.detector.GuidanceDetector` arguments (``kind == "detector"``),
        empty otherwise.
    admittance : dict
        Mass (kg), damping (N s/m) and the limits (m/s^2, m/s) of the arm's admittance or impedance.
    composition : {"additive", "scaled"}
        ``x_d = x_t + x_a`` (eq. 12) or ``x_d = (1 - h) x_t + x_a`` (eq. 1).
    adaptation_gain : float
        Continuous-time gain of the task adaptation (s/m^2).
    max_speed : float
        Norm limit of the command (m/s).
    max_force : float
        Force readings above this norm (N) are sensor faults.
    control_hz : float
    spike_filter, bias_estimate, task_fit : bool
        The guards (module docstring).
    adaptation_law : {"authors", "matching", "direction"}
    commit : {"explained", "offer", "let-go"}
        When the task-fit gate commits to a task that explains the guidance: at once
        ("explained", the default of the class), after offering :data:`LET_GO_ASSIST` of its
        field for :data:`OFFER_TIME` or at the let-go, whichever comes first ("offer", the
        ``proposed`` controller's), or only at the let-go ("let-go")
        (:mod:`lfd_ds.interaction.task_fit`).
    probe : bool
        Probe every contact and follow it only when the force answers the motion
        (:class:`~lfd_ds.interaction.probe_gate.ProbeGate` with :data:`PROBE_GATE`, holding h
        back while it probes and closing on a rejection; a contact that is strong at its onset
        waits :data:`SETTLE_TIME` first; the force controllers with the additive composition,
        :attr:`probes`). Off by default: a probe is a small motion, at most 3.2 mm out and back,
        that no one asked for, people wait 0.67 s for its verdict, and with an early verdict the
        arm's own settling answered like a hand (docs/guards.md, "Holding back until the force
        answers: measured, not shipped").
    assist : bool
        Probe every contact on the force, and follow a hand whose force answers at once (the
        probing gate's assist, :data:`ASSIST_TIME`). With ``probe`` off it vetoes nothing: the
        gate neither holds h back while probing nor closes on a rejection, so h is never below
        the detector's own and the probe can only make a hand's detection sooner (on in
        ``proposed``; ignored with ``wrench = "full"``, whose 6-D detector does not probe, and with
        ``composition = "scaled"``: :attr:`assists`).
    task_fit_params : dict
        Arguments of the task-fit gate other than its defaults (:data:`TASK_FIT_PARAMS`:
        ``fit_angle``, ``window``, ``evidence``, ``oppose_window``, ``offer_time``,
        ``min_guidance``, ``detected_law``, ``commit_radius``; a scenario's ``[control]
        fit_angle``, ``fit_window``, ``fit_evidence``, ``fit_oppose_window``, ``fit_offer_time``,
        ``fit_min_guidance``, ``fit_detected_law``, ``fit_commit_radius``), for example
        ``{"fit_angle": 25.0}``; ``proposed-learned`` sets ``commit_radius`` (:data:`COMMIT_RADIUS`).
    limits : CommandLimits or None
        Speed and acceleration limits on every command (the workspace box comes from the tasks).
    bias_steps : bool
        With ``bias_estimate``: whether an offset step between two samples, while nothing pushes,
        is absorbed into the estimate at once (:class:`~lfd_ds.interaction.bias.BiasEstimator`
        ``step_time``; step 4 of :mod:`lfd_ds.interaction.bias`).
    fit_switch : bool
        With ``task_fit``: whether a task other than the beliefs' winner that explains a detected
        guidance takes it over (:class:`~lfd_ds.interaction.task_fit.TaskFitGate`
        ``switch_by_fit``; on in the proposed controllers; a scenario's ``[control] fit_switch``
        sets it).
    """

    name: str
    description: str
    kind: str
    detector: Mapping = field(default_factory=dict)
    admittance: Mapping = field(default_factory=dict)
    composition: str = "additive"
    adaptation_gain: float = DEFAULT_GAIN
    max_speed: float = MAX_SPEED
    max_force: float = DETECTOR["max_force"]
    control_hz: float = CONTROL_HZ
    spike_filter: bool = False
    bias_estimate: bool = False
    task_fit: bool = False
    adaptation_law: str = "authors"
    limits: CommandLimits | None = None
    detector_kind: str = "tank"
    classifier: str | None = None
    gate: Mapping = field(default_factory=dict)
    ds: str = "adaptive"
    wrench: str = "force"
    rotation: Mapping = field(default_factory=dict)
    commit: str = "explained"
    task_fit_params: Mapping = field(default_factory=dict)
    probe: bool = False
    assist: bool = False
    bias_steps: bool = True
    fit_switch: bool = False

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ConfigError(f"ControllerConfig.kind: expected one of {KINDS}, found {self.kind!r}")
        if self.adaptation_law not in LAWS:
            raise ConfigError(f"ControllerConfig.adaptation_law: expected one of {LAWS}, found "
                              f"{self.adaptation_law!r}")
        if self.probe and (self.kind != "detector" or self.wrench != "force"):
            raise ConfigError(f"ControllerConfig.probe: expected a detector controller on the force "
                              f"(wrench 'force'), found kind {self.kind!r}, wrench {self.wrench!r}")
        if self.commit not in COMMITS:
            raise ConfigError(f"ControllerConfig.commit: expected one of {COMMITS}, found {self.commit!r}")
        if self.ds not in DS_MODES:
            raise ConfigError(f"ControllerConfig.ds: expected one of {DS_MODES}, found {self.ds!r}")
        if self.wrench not in WRENCHES:
            raise ConfigError(f"ControllerConfig.wrench: expected one of {WRENCHES}, found {self.wrench!r}")
        if self.wrench == "full" and self.kind != "detector":
            raise ConfigError(f"ControllerConfig.wrench: 'full' needs a guidance detector (kind 'detector'), "
                              f"found kind {self.kind!r}")
        object.__setattr__(self, "rotation", dict(ROTATION if self.wrench == "full" and not self.rotation
                                                  else self.rotation))
        if self.detector_kind not in DETECTOR_KINDS:
            raise ConfigError(f"ControllerConfig.detector_kind: expected one of {DETECTOR_KINDS}, found "
                              f"{self.detector_kind!r}")
        object.__setattr__(self, "gate", dict(self.gate))
        if (self.spike_filter or self.bias_estimate) and self.kind != "detector":
            raise ConfigError("ControllerConfig: the spike filter and the bias estimate guard the detector; "
                              f"expected kind 'detector', found {self.kind!r}")
        object.__setattr__(self, "detector", dict(self.detector))
        object.__setattr__(self, "task_fit_params", dict(self.task_fit_params))
        unknown = sorted(set(self.task_fit_params) - set(TASK_FIT_PARAMS))
        if unknown:
            raise ConfigError(f"ControllerConfig.task_fit_params: expected keys among "
                              f"{list(TASK_FIT_PARAMS)}, found {unknown[0]!r}")
        if self.task_fit_params and not self.task_fit:
            raise ConfigError("ControllerConfig.task_fit_params: expected task_fit = True (the gate they "
                              "set), found task_fit = False")
        object.__setattr__(self, "admittance", dict(self.admittance))

    @property
    def has_detector(self) -> bool:
        """Whether the controller detects guidance (its h is meaningful)."""
        return self.kind == "detector"

    @property
    def dt(self) -> float:
        """Control period (s)."""
        return 1.0 / self.control_hz

    @property
    def release_detector(self) -> dict:
        """The tank whose drain bounds h after a let-go (the metrics' window that explains a
        detection after the contact): :attr:`detector`, or, with the learned gate on the full wrench,
        the slower to drain (larger ``(E_m - E_t) / P_d``, eq. 22) of it and the torque's tank
        (:data:`DETECTOR`), since either may hold h up."""
        if self.wrench == "full" and self.detector_kind == "learned":
            return max((self.detector, DETECTOR),
                       key=lambda d: (d["tank_size"] - d["trigger"]) / d["dissipation"])
        return self.detector

    def replace(self, **changes) -> ControllerConfig:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        """JSON-ready parameters (``detector`` with ``dt`` and ``max_fill`` when it has one)."""
        out = {"name": self.name, "description": self.description, "kind": self.kind}
        if self.has_detector:
            out["detector"] = {**self.detector, "dt": self.dt, "max_fill": 0.99}
        out["admittance"] = dict(self.admittance)
        out["composition"] = {"additive": "x_d = x_t + x_a (eq. 12)",
                              "scaled": "x_d = (1 - h) x_t + x_a (eq. 1)"}[self.composition]
        out["adaptation_gain_s_per_m2"] = self.adaptation_gain
        out["adaptation_law"] = self.adaptation_law
        out["max_speed_mps"] = self.max_speed
        out["control_hz"] = self.control_hz
        if self.has_detector:
            out["detector_kind"] = self.detector_kind
            if self.detector_kind == "learned":
                out["classifier"] = self.classifier
                out["gate"] = dict(self.gate)
        if self.commit != "explained":       # only when set: earlier files print as before
            out["commit"] = self.commit
        if self.task_fit_params:             # only when set: earlier files print as before
            out["task_fit"] = dict(self.task_fit_params)
        if self.probes:                      # only when on: earlier files print as before
            out["probe"] = {**PROBE_GATE, **self.probe_gate_args}
        if self.assists:                     # only when on: earlier files print as before
            out["assist"] = {**PROBE_GATE, **self.probe_gate_args}
        if self.ds != "adaptive":            # only when set: earlier files print as before
            out["ds"] = self.ds
        if self.wrench == "full":
            out["wrench"] = self.wrench
            out["rotation"] = dict(self.rotation)
        out["guards"] = {"spike_filter": self.spike_filter, "bias_estimate": self.bias_estimate,
                         "task_fit": self.task_fit,
                         "limits": None if self.limits is None else self.limits.as_dict()}
        if self.bias_estimate and not self.bias_steps:   # only when off: earlier files print as before
            out["guards"]["bias_steps"] = False
        if self.task_fit and self.fit_switch:            # only when on: earlier files print as before
            out["guards"]["fit_switch"] = True
        return out

    @property
    def assists(self) -> bool:
        """Whether the probe's assist runs: ``assist`` on the force (``wrench = "force"``; the 6-D
        detector does not probe) with the additive composition (eq. 12), whose storage function
        has no ``dh/dt`` term, so that an h that rises faster than the tank's keeps Appendix A's
        argument; eq. 1 (``composition = "scaled"``) has one (eq. 35's ``-dh/dt x_t^T M_a x'``,
        which a fast rise of h would feed), and keeps the tank's h."""
        return self.assist and self.wrench == "force" and self.composition == "additive"

    @property
    def probe_gate_args(self) -> dict | None:
        """The :class:`~lfd_ds.interaction.probe_gate.ProbeGate` arguments besides :data:`PROBE_GATE`
        (None: no probing gate): ``probe`` holds h back while probing and vetoes a rejection; the
        assist alone does neither and probes only forces below :data:`ASSIST_MAX_FORCE`."""
        if not (self.probes or self.assists):
            return None
        p = self.probes
        return {"assist_time": ASSIST_TIME if self.assists else None, "hold": p, "veto": p,
                "max_probe_force": ASSIST_MAX_FORCE, "settle": SETTLE_TIME if p else None,
                "open_time": ASSIST_TIME if p and self.assists else None}

    @property
    def probes(self) -> bool:
        """Whether the probe's hold and veto run: ``probe`` with the additive composition (eq. 12).
        An accepted contact's h rises from 0 to the tank's within the gate's 20 ms, which eq. 1's
        storage function (eq. 35's ``-dh/dt x_t^T M_a x'``) would feed on, as it would the assist's
        (:attr:`assists`); ``composition = "scaled"`` keeps the tank's h."""
        return self.probe and self.wrench == "force" and self.composition == "additive"

    @property
    def guarded(self) -> bool:
        """Whether any guard is on."""
        return (self.spike_filter or self.bias_estimate or self.task_fit or self.adaptation_law != "authors"
                or self.limits is not None)


def controller_config(name: str, adaptation_gain: float | None = None) -> ControllerConfig:
    """The configuration of the session controller ``name`` (one of :data:`CONTROLLERS`)."""
    if name not in CONTROLLERS:
        raise ConfigError(f"controller: expected one of {sorted(CONTROLLERS)}, found {name!r}")
    gain = DEFAULT_GAIN if adaptation_gain is None else float(adaptation_gain)
    common = {"name": name, "description": CONTROLLERS[name], "adaptation_gain": gain}
    if name in ("proposed", "proposed-learned"):
        learned = name == "proposed-learned"
        if learned:
            common.update(detector_kind="learned", classifier=str(default_classifier_path()),
                          gate=LEARNED_GATE, task_fit_params={"commit_radius": COMMIT_RADIUS})
        # the matching law's raw updates scale with the squared speed of the fields, which are slow
        # (0.05-0.1 m/s) near the starts of the learned tasks: a larger gain than the authors' law
        # needs lets a similar task win within 1-1.6 s of guidance (tuned on seeds 0-2)
        common["adaptation_gain"] = PROPOSED_GAIN if adaptation_gain is None else float(adaptation_gain)
        return ControllerConfig(kind="detector", detector=LEARNED_TANK if learned else DETECTOR,
                                admittance=ADMITTANCE, max_speed=0.5, spike_filter=True, bias_estimate=True,
                                task_fit=True, commit="offer", fit_switch=True, assist=not learned,
                                adaptation_law="matching",
                                limits=CommandLimits(max_speed=0.5, max_acceleration=2.0), **common)
    if name == "paper":
        return ControllerConfig(kind="detector", detector=DETECTOR, admittance=ADMITTANCE, **common)
    if name in ("admittance-low", "admittance-high"):
        damping = 20.0 if name == "admittance-low" else 200.0
        return ControllerConfig(kind="fixed-admittance", admittance={**ADMITTANCE, "damping": damping},
                                **common)
    return ControllerConfig(kind="fixed-impedance", admittance={"mass": ADMITTANCE["mass"], "damping": 60.0,
                                                                "max_velocity": MAX_SPEED}, **common)


#: The guidance detector of ``--controller proposed`` when ``--detector`` is not given.
DEFAULT_DETECTOR = "tank"


def with_detector(name: str, detector: str | None) -> str:
    """The controller ``name`` with the guidance detector ``detector`` (``"tank"`` or ``"learned"``;
    None: :data:`DEFAULT_DETECTOR` for the proposed controller, ``name`` unchanged otherwise)."""
    if name not in CONTROLLERS:
        raise ConfigError(f"controller: expected one of {sorted(CONTROLLERS)}, found {name!r}")
    if detector is not None and detector not in DETECTOR_KINDS:
        raise ConfigError(f"detector: expected one of {list(DETECTOR_KINDS)}, found {detector!r}")
    if name not in ("proposed", "proposed-learned"):
        if detector is not None and detector != "tank":
            raise ConfigError(f"--detector {detector}: applies to the proposed controller, not to {name!r} "
                              "(the paper's method keeps its tank)")
        return name
    if detector is None:
        return name if name == "proposed-learned" else ("proposed-learned" if DEFAULT_DETECTOR == "learned"
                                                        else "proposed")
    return "proposed-learned" if detector == "learned" else "proposed"


def default_classifier_path() -> Path:
    """The shipped guidance classifier (``classifier/guidance.json``; ``lfd-ds classifier train``)."""
    return data_dir("classifier") / "guidance.json"


_CLASSIFIERS: dict = {}


def cached_classifier(path: str | os.PathLike) -> GuidanceClassifier:
    """A classifier file, loaded (and checked) once per process and file version."""
    p = Path(path)
    try:
        key = (str(p.resolve()), p.stat().st_mtime_ns)
    except FileNotFoundError:
        raise ConfigError(f"classifier file {str(p)!r}: not found; train one with "
                          f"'lfd-ds classifier train --out DIR'") from None
    if key not in _CLASSIFIERS:
        _CLASSIFIERS.clear()
        _CLASSIFIERS[key] = load_classifier(p)
    return _CLASSIFIERS[key]


def make_detector(config: ControllerConfig, dt: float):
    """The guidance detector of a configuration: the tank, or the tank under the learned gate;
    behind the probing gate when ``config.probe`` (holding h back while it probes, closing on a
    rejection) or ``config.assist`` (following an answered hand at once; with ``probe`` off it
    vetoes nothing) on the force (``wrench = "force"``)."""
    tank = GuidanceDetector(dt=dt, dim=3, **config.detector)
    if config.detector_kind == "tank":
        det = tank
    else:
        clf = cached_classifier(config.classifier or default_classifier_path())
        det = LearnedDetector(tank, clf, **config.gate)
    args = config.probe_gate_args
    return det if args is None else ProbeGate(det, **args)


def apply_control(config: ControllerConfig, control) -> ControllerConfig:
    """``config`` adjusted by a scenario's ``[control]`` table (a
    :class:`~lfd_ds.experiments.scenarios.ControlSpec`).

    ``ds`` applies to every controller; ``composition`` to the detector controllers (the fixed
    baselines have no h to scale with); ``wrench = "full"`` to the detector controllers (tank or
    learned gate): the fixed baselines run such a scenario on the force, holding the orientation;
    ``commit`` and the gate's ``fit_angle``, ``fit_window``, ``fit_evidence``,
    ``fit_oppose_window``, ``fit_offer_time``, ``fit_min_guidance``, ``fit_detected_law`` and
    ``fit_commit_radius`` to the controllers with the task-fit gate, when they run the task
    adaptation (the file's values over the controller's own ``task_fit_params``); ``probe`` to
    the guarded detector controllers (``proposed``, ``proposed-learned``; not ``paper``, the
    method as published) on force scenarios (``wrench = "force"``); ``bias_steps`` to the controllers
    with the bias guard; ``fit_switch`` to the controllers with the task-fit gate. Nothing set:
    ``config`` itself.
    """
    changes = {}
    if control.ds != config.ds:
        changes["ds"] = control.ds
    composition = control.composition
    if composition is not None and config.kind == "detector" and composition != config.composition:
        changes["composition"] = control.composition
    if control.wrench == "full" and config.kind == "detector":
        changes["wrench"] = "full"
        if config.probe:  # the 6-D detector does not probe
            changes["probe"] = False
    if (control.commit is not None and config.task_fit and control.ds == "adaptive"
            and control.commit != config.commit):
        changes["commit"] = control.commit
        if control.commit == "let-go":
            changes["description"] = f"{config.description}; commits to a task at the let-go"
        elif control.commit == "offer":
            changes["description"] = (f"{config.description}; commits to a task after a {OFFER_TIME:g} s "
                                      f"offer or at the let-go")
        else:
            changes["description"] = (f"{config.description}; commits to a task as soon as it explains "
                                      f"the guidance")
    # like the task-fit keys, only for the guarded controllers: --controller paper stays as published
    if (control.probe is not None and config.kind == "detector" and config.spike_filter
            and control.wrench == "force" and control.probe != config.probe):
        changes["probe"] = control.probe
        changes["description"] = (f"{changes.get('description', config.description)}; "
                                  + ("probes every contact" if control.probe else "no probe"))
    if (control.assist is not None and config.kind == "detector" and config.spike_filter
            and control.assist != config.assist):
        changes["assist"] = control.assist
        changes["description"] = (f"{changes.get('description', config.description)}; "
                                  + ("follows a hand that answers a probe at once" if control.assist
                                     else "no probe's assist"))
    if (control.bias_steps is not None and config.bias_estimate
            and control.bias_steps != config.bias_steps):
        changes["bias_steps"] = control.bias_steps
        changes["description"] = (f"{changes.get('description', config.description)}; "
                                  + ("absorbs offset steps" if control.bias_steps else "no offset-step rule"))
    if (control.fit_switch is not None and config.task_fit and control.ds == "adaptive"
            and control.fit_switch != config.fit_switch):
        changes["fit_switch"] = control.fit_switch
        changes["description"] = (f"{changes.get('description', config.description)}; "
                                  + ("switches by the fit" if control.fit_switch else "no switch by the fit"))
    fit = control.task_fit
    if fit and config.task_fit and control.ds == "adaptive" and {**config.task_fit_params, **fit} != dict(
            config.task_fit_params):
        params = changes["task_fit_params"] = {**config.task_fit_params, **fit}
        changes["description"] = (f"{changes.get('description', config.description)}; task-fit gate "
                                  + ", ".join(f"{k} {v:g}" if isinstance(v, (int, float)) else f"{k} {v}"
                                              for k, v in params.items()))
    return config.replace(**changes) if changes else config


def make_task(config: ControllerConfig, tasks, *, initial: str) -> TaskAdaptation | TaskFitGate | FixedTask:
    """The task of a controller: for ``ds = "adaptive"`` a
    :class:`~lfd_ds.interaction.adaptation.TaskAdaptation` over ``tasks`` (name -> DS) with the
    configured law, behind a :class:`~lfd_ds.interaction.task_fit.TaskFitGate` when ``task_fit``
    is on; for ``"task"`` the DS of ``initial`` alone, for ``"null"`` the null DS
    (:class:`~lfd_ds.interaction.fixed_task.FixedTask`)."""
    if config.ds == "null":
        return FixedTask(None, None)
    if config.ds == "task":
        if initial not in tasks:
            raise ConfigError(f"ds 'task': expected the task among {sorted(tasks)}, found {initial!r}")
        return FixedTask(tasks[initial], initial)
    adaptation = TaskAdaptation(tasks, initial=initial, gain=config.adaptation_gain,
                                law=config.adaptation_law)
    if not config.task_fit:
        return adaptation
    params = dict(config.task_fit_params)
    if config.commit == "offer":
        params.setdefault("offer_time", OFFER_TIME)
    return TaskFitGate(adaptation, assist=1.0 if config.commit == "explained" else LET_GO_ASSIST,
                       switch_by_fit=config.fit_switch, **params)


def make_controller(config: ControllerConfig | str, task, dt: float, *, workspace=None):
    """The controller described by ``config`` (or the session controller of that name) around
    ``task`` (an adaptive task or a DS), at period ``dt`` (s); ``workspace`` (low, high) bounds the
    commands when the configuration has limits."""
    cfg = controller_config(config) if isinstance(config, str) else config
    adm = cfg.admittance
    if cfg.kind == "detector":
        det = make_detector(cfg, dt)
        arm = Admittance(adm["mass"], adm["damping"], dt, dim=3, max_acceleration=adm["max_acceleration"],
                         max_velocity=adm["max_velocity"])
        limits = cfg.limits
        if limits is not None and workspace is not None:
            limits = CommandLimits(limits.max_speed, limits.max_acceleration, workspace)
        if cfg.wrench == "full":
            return _wrench_controller(cfg, task, dt, arm, limits)
        return MotionComplianceController(
            task, det, arm, composition=cfg.composition, max_speed=cfg.max_speed,
            wrench_filter=SpikeFilter(3, dt, max_force=cfg.max_force) if cfg.spike_filter else None,
            bias=_bias(cfg, dt), limits=limits)
    if cfg.kind == "fixed-admittance":
        return FixedAdmittance(task, adm["mass"], adm["damping"], dt, dim=3, max_speed=cfg.max_speed,
                               max_force=cfg.max_force, max_acceleration=adm["max_acceleration"],
                               max_velocity=adm["max_velocity"])
    return FixedImpedanceController(task, FixedImpedance(adm["mass"], adm["damping"], dt, dim=3,
                                                         max_velocity=adm["max_velocity"]))


def _bias(cfg: ControllerConfig, dt: float) -> BiasEstimator | None:
    """The bias guard of ``cfg`` (None when it is off)."""
    if not cfg.bias_estimate:
        return None
    return BiasEstimator(3, dt) if cfg.bias_steps else BiasEstimator(3, dt, step_time=None)


def _wrench_controller(cfg: ControllerConfig, task, dt: float, arm: Admittance,
                       limits) -> WrenchComplianceController:
    """The 6-D controller of ``wrench = "full"`` (module docstring)."""
    r = cfg.rotation
    # the learned gate judges the force; the torque gets the tank-only controller's tank
    d = DETECTOR if cfg.detector_kind == "learned" else cfg.detector
    det = WrenchDetector(d["mass"], d["damping"], r["detector_mass"], r["detector_damping"],
                         tank_size=d["tank_size"], trigger=d["trigger"], dissipation=d["dissipation"], dt=dt,
                         max_force=d.get("max_force"), max_torque=r["max_torque"],
                         max_acceleration=d.get("max_acceleration"), max_velocity=d.get("max_velocity"),
                         max_angular_acceleration=r["detector_max_acceleration"],
                         max_angular_velocity=r["detector_max_velocity"])
    if cfg.detector_kind == "learned":
        det = LearnedWrenchDetector(make_detector(cfg, dt), det)
    translation = MotionComplianceController(
        task, det, arm, composition=cfg.composition, max_speed=cfg.max_speed,
        wrench_filter=SpikeFilter(3, dt, max_force=cfg.max_force) if cfg.spike_filter else None,
        bias=_bias(cfg, dt), limits=limits)
    rotation = Admittance(r["mass"], r["damping"], dt, max_velocity=r["max_velocity"])
    orientation = OrientationDS(gain=r["ds_gain"], max_speed=r["ds_max_speed"])
    return WrenchComplianceController(translation, rotation, orientation,
                                      max_angular_speed=r["max_angular_speed"])
