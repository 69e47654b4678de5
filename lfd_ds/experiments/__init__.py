"""Experiments: the application on top of everything. They compose tasks, learned models,
controllers, robots and actors, run them and report.

Training task models (:mod:`~lfd_ds.experiments.training`), closed-loop rollouts of the paper's
simulations (:mod:`~lfd_ds.experiments.rollout`), scenarios, controller configurations, the
proactive-follower session and its result, and the report (:mod:`~lfd_ds.experiments.report`).
"""

from lfd_ds.experiments.controllers import CONTROLLERS, ControllerConfig, controller_config, make_controller
from lfd_ds.experiments.result import SessionResult
from lfd_ds.experiments.rollout import Rollout, rollout
from lfd_ds.experiments.scenarios import Scenario, load_scenario
from lfd_ds.experiments.session import run_session
from lfd_ds.experiments.training import ensure_models, fit_task, train_task

__all__ = ["CONTROLLERS", "ControllerConfig", "controller_config", "make_controller", "SessionResult",
           "Rollout", "rollout", "Scenario", "load_scenario", "run_session", "ensure_models", "fit_task",
           "train_task"]
