"""lfd_ds: learned, certified-stable dynamical systems for physical human-robot interaction.

The data flows through the package in this order::

    tasks (data/tasks.py) -> scripted teleop (actors/teleop.py) -> demonstrations (data/demos.py)
      -> learning (ds/seds.py) -> certified models (ds/certificate.py, ds/files.py)
      -> interaction controller (interaction/) -> robot (robots/ur5.py, pushed on by actors/)
      -> experiment (experiments/session.py) -> report (experiments/report/)

Notation
--------
Symbols of Khoramshahi & Billard (2020) [1]_ and their names in the code, written once:

==================  =======================================  =============================================
paper               meaning                                  code
==================  =======================================  =============================================
F_e                 external force (wrist F/T sensor)        ``force`` (N); ``Observation.wrench[:3]``
F~_h = h F_e        estimated human force (eq. 4)            ``GuidanceDetector.human_force``
h                   human-interaction ratio (eq. 8)          ``GuidanceDetector.h`` (in [0, h_max])
h_max               cap of h (E <= max_fill E_m)             ``GuidanceDetector.h_max``, ``max_fill``
M_a, D_a            admittance mass / damping (eqs. 3, 5)    ``mass`` (kg), ``damping`` (N s/m)
x~'                 virtual admittance velocity (eq. 5)      ``GuidanceDetector.virtual_velocity``
P~_i, P~_o          input / output power (eq. 6)             ``input_power``, ``output_power`` (W)
E, E_m, E_t         tank energy, size, trigger (eqs. 7-8)    ``energy``, ``tank_size``, ``trigger`` (J)
P~_d                dissipation rate (eq. 7)                 ``dissipation`` (W)
x_t' = f(x)         task velocity of the DS (eq. 2)          ``task_velocity``; a DS is called ``ds(X)``
x_a'                admittance velocity (eq. 3)              ``admittance_velocity``
x_d'                desired velocity (eqs. 1, 12, 39)        ``desired_velocity``; ``composition``
h~ = max(h_, h)     admittance input ratio (eq. 14)          ``Admittance.ratio``
v_, v^              minimum-compliance speeds (eq. 15)       ``min_compliance=(v_low, v_high)``
G, H(x)             direction / state gains (eqs. 16-17)     ``gains``, ``state_gain``
d_a par / perp      damping along / across x_t' (41-42)      ``damping_parallel``, ``damping_orthogonal``
T_u                 detection time (eq. 21)                  ``predicted_detection_time``
T_d                 release time (eq. 22)                    ``predicted_release_time``
k                   gain of x' = -k x (eq. 10)               ``LinearDS(-k)``
omega, k, r_0       polar DS (eq. 45)                        ``PolarDS(angular_velocity, radial_gain,
                                                             radius)``
eqs. 11, 43 / 46    simulated human (PD / velocity)          ``PDHuman``, ``VelocityTrackingHuman``
b_i                 belief in task i (task adaptation)       ``TaskAdaptation.beliefs`` (null DS first)
x*                  attractor                                ``attractor``
A_k, b_k, gamma_k   linear systems, mixture weights          ``A_``, ``b_``, ``posteriors(X)``
P                   Lyapunov matrix, V = (x-x*)^T P (x-x*)   ``P_``
==================  =======================================  =============================================

References
----------
.. [1] M. Khoramshahi and A. Billard, "A dynamical system approach for detection and
   reaction to human guidance in physical human-robot interaction", Autonomous Robots
   44, 1411-1429, 2020.
.. [2] S. M. Khansari-Zadeh and A. Billard, "Learning stable nonlinear dynamical systems
   with Gaussian mixture models", IEEE Transactions on Robotics 27(5), 943-957, 2011.
.. [3] M. Khoramshahi and A. Billard, "A dynamical system approach to task-adaptation in
   physical human-robot interaction", Autonomous Robots 43, 927-946, 2019.
.. [4] N. Figueroa and A. Billard, "A physically-consistent Bayesian non-parametric mixture
   model for dynamical system learning", CoRL 2018, PMLR 87:927-946.

Public names are imported lazily, so ``import lfd_ds`` stays cheap and optional
dependencies (pybullet, the LASA data) are only needed by the parts that use them.
"""

from __future__ import annotations

import importlib

from lfd_ds._version import __version__

# name -> module that defines it, grouped by layer in the order of the data's way
# (CONTRIBUTING.md: foundation < data < ds < interaction < robots < actors < experiments < evaluation).
_EXPORTS: dict[str, str] = {
    # -- foundation: errors ---------------------------------------------------------------
    "LfdDsError": "lfd_ds.errors",
    "DataError": "lfd_ds.errors",
    "ConfigError": "lfd_ds.errors",
    "SolverError": "lfd_ds.errors",
    "StabilityError": "lfd_ds.errors",
    "ModelFileError": "lfd_ds.errors",
    "MissingExtraError": "lfd_ds.errors",
    # -- data: tasks and demonstrations ---------------------------------------------------
    "Task": "lfd_ds.data.tasks",
    "load_task": "lfd_ds.data.tasks",
    "load_tasks": "lfd_ds.data.tasks",
    "Demonstration": "lfd_ds.data.demos",
    "DemoSet": "lfd_ds.data.demos",
    "load_demos": "lfd_ds.data.demos",
    # -- ds: dynamical systems, learning, certified model files ----------------------------
    "DynamicalSystem": "lfd_ds.ds.base",
    "LinearDS": "lfd_ds.ds.analytic",
    "NullDS": "lfd_ds.ds.analytic",
    "PolarDS": "lfd_ds.ds.analytic",
    "GMMDS": "lfd_ds.ds.gmm_ds",
    "SEDS": "lfd_ds.ds.seds",
    "check_stability": "lfd_ds.ds.certificate",
    "StabilityReport": "lfd_ds.ds.certificate",
    "save_model": "lfd_ds.ds.files",
    "plot_field": "lfd_ds.ds.plots",
    "load_model": "lfd_ds.ds.files",
    "export_lasa_yaml": "lfd_ds.ds.lasa_yaml",
    # -- interaction: detection, admittance, adaptation, controllers -----------------------
    "GuidanceDetector": "lfd_ds.interaction.detector",
    "DetectorTrace": "lfd_ds.interaction.detector",
    "predicted_detection_time": "lfd_ds.interaction.tuning",
    "predicted_release_time": "lfd_ds.interaction.tuning",
    "step_detection_time": "lfd_ds.interaction.tuning",
    "tune_detector": "lfd_ds.interaction.tuning",
    "DetectorTuning": "lfd_ds.interaction.tuning",
    "Admittance": "lfd_ds.interaction.admittance",
    "TaskAdaptation": "lfd_ds.interaction.adaptation",
    "MotionComplianceController": "lfd_ds.interaction.controller",
    "FixedImpedance": "lfd_ds.interaction.impedance",
    "FixedImpedanceController": "lfd_ds.interaction.impedance",
    "LowPassFilter": "lfd_ds.interaction.baselines",
    "FixedAdmittance": "lfd_ds.interaction.baselines",
    # -- robots: the Robot protocol, the point robot, the simulated UR5 --------------------
    "Robot": "lfd_ds.robots.base",
    "SimulatedRobot": "lfd_ds.robots.base",
    "Observation": "lfd_ds.robots.base",
    "RobotStatus": "lfd_ds.robots.base",
    "check_robot": "lfd_ds.robots.check",
    "PointRobot": "lfd_ds.robots.point",
    "UR5Sim": "lfd_ds.robots.ur5",
    "URRobot": "lfd_ds.robots.ur",
    "UREmulator": "lfd_ds.robots.ur_emulator",
    "EmulatedUR": "lfd_ds.robots.ur_emulator",
    "FTSensorModel": "lfd_ds.robots.ft_sensor",
    "SensorFaults": "lfd_ds.robots.faults",
    "FaultyRobot": "lfd_ds.robots.faults",
    "check_reachable": "lfd_ds.robots.reach",
    # -- actors: what pushes on a robot -----------------------------------------------------
    "ForceSource": "lfd_ds.actors.base",
    "GaussianNoise": "lfd_ds.actors.signals",
    "ImpulseTrain": "lfd_ds.actors.signals",
    "Constant": "lfd_ds.actors.signals",
    "PDHuman": "lfd_ds.actors.signals",
    "VelocityTrackingHuman": "lfd_ds.actors.signals",
    "schedule": "lfd_ds.actors.signals",
    "SimulatedPerson": "lfd_ds.actors.person",
    "PersonParams": "lfd_ds.actors.person",
    "Impact": "lfd_ds.actors.disturbances",
    "Vibration": "lfd_ds.actors.disturbances",
    # -- experiments: rollouts, scenarios, the session and its report ----------------------
    "rollout": "lfd_ds.experiments.rollout",
    "Rollout": "lfd_ds.experiments.rollout",
    "Scenario": "lfd_ds.experiments.scenarios",
    "load_scenario": "lfd_ds.experiments.scenarios",
    "Trial": "lfd_ds.experiments.trial",
    "draw_trial": "lfd_ds.experiments.trial",
    "ControllerConfig": "lfd_ds.experiments.controllers",
    "run_session": "lfd_ds.experiments.session",
    "SessionResult": "lfd_ds.experiments.result",
    "SessionMetrics": "lfd_ds.experiments.report.metrics",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str):
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'lfd_ds' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
