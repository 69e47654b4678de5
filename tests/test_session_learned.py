"""The learned guidance gate in the closed loop of the simulated UR5, beside the tank alone."""

from __future__ import annotations

import pytest

from lfd_ds.errors import ConfigError
from lfd_ds.experiments.controllers import DEFAULT_DETECTOR, controller_config, with_detector
from lfd_ds.experiments.scenarios import load_scenario
from lfd_ds.experiments.session import run_session


def test_the_detector_choice_maps_onto_the_controllers():
    assert with_detector("proposed", "learned") == "proposed-learned"
    assert with_detector("proposed-learned", "tank") == "proposed"
    default = "proposed-learned" if DEFAULT_DETECTOR == "learned" else "proposed"
    assert with_detector("proposed", None) == default
    assert with_detector("paper", None) == "paper" and with_detector("paper", "tank") == "paper"
    with pytest.raises(ConfigError, match="proposed controller"):
        with_detector("paper", "learned")
    with pytest.raises(ConfigError):
        with_detector("proposed", "magic")


@pytest.mark.sim
def test_a_400_ms_shove_moves_the_tank_robot_and_not_the_gated_one(task_models):
    """The shove of the campaign's 'shoves' family (40 N for 400 ms at rest): the tank alone lets it
    through, the learned gate rejects it; the same scenario's guidance is still detected."""
    _, models, tasks = task_models
    sc = load_scenario("scenarios/suites/default/dist-shove-400ms-rest.toml")
    out = {}
    for name in ("proposed", "proposed-learned"):
        res = run_session(sc, seed=0, models=models, tasks=tasks, controller=controller_config(name))
        assert 0.0 <= float(res.h.min()) and float(res.h.max()) <= 1.0
        out[name] = res.metrics
    assert out["proposed"].false_detections >= 1 and out["proposed"].max_deviation_m > 0.005
    assert out["proposed-learned"].false_detections == 0 and out["proposed-learned"].max_deviation_m <= 0.005


@pytest.mark.sim
def test_the_learned_controller_leaves_a_place_that_is_no_task_alone(task_models):
    """A person guides the tool to a point that is no task (left, mid-height). With proposed's
    task-fit gate and its offer, proposed-learned makes no wrong switch and leaves the tool where it
    was put; with the gate's earlier values (25 degrees, 0.25 s, 0.2 s) committing at once, as it
    had them before, it switched to reach-left on the way (every tuning and held-out seed)."""
    _, models, tasks = task_models
    sc = load_scenario("scenarios/suites/default/people-offtask-left-mid-height.toml")
    learned = controller_config("proposed-learned")
    now = run_session(sc, seed=0, models=models, tasks=tasks, controller=learned, reference=False).metrics
    assert sum(now.wrong_switches) == 0, now.wrong_switches
    assert now.goal_error_m[0] <= 0.02, now.goal_error_m
    before = learned.replace(task_fit_params={"fit_angle": 25.0, "window": 0.25, "evidence": 0.2},
                             commit="explained")
    old = run_session(sc, seed=0, models=models, tasks=tasks, controller=before, reference=False).metrics
    assert sum(old.wrong_switches) >= 1
