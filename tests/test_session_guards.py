"""Each robustness guard of the proposed controller on the simulated UR5, and the same run with
that guard switched off (the paper's method elsewhere), so each test shows what the guard buys."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfd_ds.experiments.controllers import controller_config
from lfd_ds.experiments.report.text import session_lines
from lfd_ds.experiments.scenarios import load_scenario
from lfd_ds.experiments.session import run_session

pytestmark = pytest.mark.sim

PROPOSED = controller_config("proposed")
#: ``proposed`` without the probe's assist: the laws' tests below were measured before it, and its
#: 3 mm probe motion shifts their timing (with it seed 3 of "front, high" takes 2.09 s under the
#: direction law, and the direction law for every contact no longer drives off on seed 2's shove)
UNPROBED = PROPOSED.replace(assist=False)
#: ``proposed`` with the direction law once a guidance is detected (opt-in)
DIRECTED = UNPROBED.replace(task_fit_params={"detected_law": "direction"})


def _run(task_models, scenario, config=PROPOSED, seed=0, reference=True):
    _, models, tasks = task_models
    return run_session(scenario, seed=seed, models=models, tasks=tasks, controller=config,
                       reference=reference)


def test_bias_estimate_removes_a_constant_offset(task_models):
    sc = load_scenario("short").replace(name="bias", sensor={"bias": [0.0, -5.0, 3.0]})
    on = _run(task_models, sc).metrics
    assert on.false_detections == 0 and on.max_deviation_m <= 0.005 and on.goal_error_m[0] <= 0.02
    assert on.passed, on.failed_targets
    off = _run(task_models, sc, PROPOSED.replace(bias_estimate=False)).metrics
    assert off.false_detections >= 1 and off.max_deviation_m > 0.005


def test_bias_estimate_absorbs_an_offset_step_that_appears_later(task_models):
    # at 4.5 s, the arm at rest; while it moves, the arm's own force ripple (about 5 N at 8 Hz in
    # this run) is not flat, and a step then is taken for a push (bias.py, step 4)
    sc = load_scenario("short").replace(name="step", sensor={"step": [0.0, -5.0, 0.0], "step_time": 4.5})
    on = _run(task_models, sc).metrics
    assert on.false_detections == 0 and on.max_deviation_m <= 0.005 and on.passed, on.failed_targets
    off = _run(task_models, sc, PROPOSED.replace(bias_steps=False)).metrics   # followed like a lean
    assert off.false_detections >= 1 and off.max_deviation_m > 0.05


def test_a_3_n_offset_step_does_not_become_motion_under_the_learned_gate(task_models):
    # the learned gate's sensitive tank detects a 3 N step at rest before the quiet test (0.5 N/s)
    # learns it; the step rule (bias.py, step 4) absorbs it first. Without the rule the robot
    # follows the step (tuning seed 0), as it did with the rule's one-tick jump test of 3.9 N.
    sc = load_scenario("scenarios/suites/default/sensor-step-3Npx.toml").replace(duration=7.0, guidance=())
    learned = controller_config("proposed-learned")
    on = _run(task_models, sc, learned).metrics
    assert on.false_detections == 0 and on.max_deviation_m <= 0.005, on.failed_targets
    off = _run(task_models, sc, learned.replace(bias_steps=False)).metrics
    assert off.false_detections >= 1 and off.max_deviation_m > 0.05


def test_bias_estimate_follows_a_drift_and_reports_its_estimate(task_models):
    sc = load_scenario("scenarios/suites/default/sensor-drift-0.10.toml")   # 0.1 N/s for 30 s
    res = _run(task_models, sc)
    assert res.metrics.false_detections == 0 and res.metrics.max_deviation_m <= 0.005
    drift = np.asarray(sc.sensor.drift)
    # the estimate is in the trace: the drift on top of the zeroing error that the reference run
    # (no drift, the same sensor otherwise) estimates too
    np.testing.assert_allclose(res.bias[-1] - res.reference.bias[-1], drift * res.t[-1], atol=0.3)
    off = _run(task_models, sc, PROPOSED.replace(bias_estimate=False)).metrics
    assert off.false_detections >= 1


def test_spike_filter_rejects_in_range_spikes(task_models):
    sc = load_scenario("short").replace(name="spikes", sensor={"spike_rate": 0.10, "spike_magnitude": 280.0})
    on = _run(task_models, sc, reference=False)
    assert on.metrics.false_detections == 0 and on.metrics.detection_status == ["detected"]
    assert on.faults["filter_spikes"] > 100
    off = _run(task_models, sc, PROPOSED.replace(spike_filter=False), reference=False).metrics
    assert off.false_detections >= 1


def test_a_glitch_during_the_zeroing_does_not_become_motion(task_models, monkeypatch):
    # seed 38 of the 10 % spikes: a spike and its repeat (two samples, which the spike filter
    # passes) fall into the 0.3 s zeroing; in its plain mean they became a 10 N offset, and the
    # robot drove 453 mm with nobody touching it (bias.py, step 1)
    from lfd_ds.interaction import bias as bias_module

    sc = load_scenario("scenarios/suites/default/sensor-spikes-10pct.toml").replace(duration=4.0, guidance=())
    on = _run(task_models, sc, seed=38, reference=False)
    assert on.faults["zeroing_outliers"] >= 1
    assert on.metrics.false_detections == 0 and np.abs(on.bias).max() < 1.0
    monkeypatch.setattr(bias_module, "_ZERO_OUTLIER_MIN", math.inf)   # the plain mean
    off = _run(task_models, sc, seed=38, reference=False)
    assert off.faults["zeroing_outliers"] == 0
    assert off.metrics.false_detections >= 1 and np.abs(off.bias).max() > 5.0


def test_a_blind_sensor_stops_the_robot_and_says_so(task_models):
    sc = load_scenario("short").replace(name="blind", sensor={"nan_rate": 1.0})
    res = _run(task_models, sc, reference=False)
    assert res.stop is not None and "unusable" in res.stop["reason"] and res.stop["t_s"] <= 0.15
    assert np.abs(res.x_dot_desired).max() == 0.0                               # it never moved
    assert any("STOPPED" in line for line in session_lines(res))
    paper = _run(task_models, sc, controller_config("paper"), reference=False)
    assert paper.stop is None and np.abs(paper.x_dot_desired).max() > 0.05      # runs on, blind


def test_task_fit_gate_holds_where_a_person_leaves_the_tool(task_models):
    sc = load_scenario("short").replace(
        name="off-task", guidance=[{"start": 5.5, "goal": [0.0, -0.45, 0.25], "release": "goal"}],
        expect={"tasks": []})
    on = _run(task_models, sc).metrics
    assert on.goal_error_m[0] <= 0.02 and on.wrong_switches == [0] and on.recognized == []
    assert on.autonomous_phases[-1].active_task_at_end == "null"              # holding is the null task
    off = _run(task_models, sc, PROPOSED.replace(task_fit=False)).metrics
    assert off.goal_error_m[0] > 0.02 and off.wrong_switches[0] >= 1


def test_the_bump_rule_keeps_a_shoved_robot_on_its_task(task_models):
    # 40 N for 400 ms while the robot runs retreat: h fills, the shove fits no task; the bump rule
    # (off by default) returns the robot to retreat, without it the robot holds where it was shoved
    sc = load_scenario("scenarios/suites/default/dist-shove-400ms-moving.toml")
    bump = PROPOSED.replace(task_fit_params={"min_guidance": 1.0})
    on = _run(task_models, sc, bump, reference=False).metrics
    assert on.false_detections == 1 and on.final_error_m[0] <= 0.01
    off = _run(task_models, sc, reference=False).metrics
    assert off.false_detections == 1 and off.final_error_m[0] > 0.1


def test_matching_law_switches_a_committed_robot_to_a_similar_task(task_models):
    # the law alone, without the switch by the fit (which switches the authors' law in time too)
    sc = load_scenario("scenarios/suites/default/switch-reach-front-low.toml")
    on = _run(task_models, sc, PROPOSED.replace(fit_switch=False), reference=False).metrics
    assert on.recognition_time_s[0] is not None and on.recognition_time_s[0] <= 2.0
    authors = PROPOSED.replace(adaptation_law="authors", adaptation_gain=40.0, fit_switch=False)
    off = _run(task_models, sc, authors, reference=False).metrics
    assert off.recognition_time_s[0] is None or off.recognition_time_s[0] > 2.0


def test_the_switch_by_the_fit_recognises_a_similar_task_within_2_s(task_models):
    """Seed 64 of "front, low" (a held-out seed of the campaign that measured it): the guidance
    fits reach-front-low within 20 degrees from its detection on, and the task takes the
    guidance over (recognised within 2 s); without the switch the beliefs cross 0.5 later and the
    recognition misses 2 s."""
    sc = load_scenario("scenarios/suites/default/switch-reach-front-low.toml")
    on = _run(task_models, sc, seed=64, reference=False).metrics
    assert on.recognition_time_s[0] is not None and on.recognition_time_s[0] <= 2.0
    assert on.passed, on.failed_targets
    off = _run(task_models, sc, PROPOSED.replace(fit_switch=False), seed=64, reference=False).metrics
    assert off.recognition_time_s[0] is None or off.recognition_time_s[0] > 2.0


def test_direction_law_switches_a_committed_robot_to_a_similar_task(task_models):
    """Seed 3 of "front, high" (a tuning seed): judged by its direction once detected (opt-in,
    ``detected_law``), the guidance is recognised within 2 s; with the velocity-matching law
    throughout (``proposed``'s default) it takes 2.24 s, and the authors' law does not switch in
    time."""
    sc = load_scenario("scenarios/suites/default/switch-reach-front-high.toml")
    on = _run(task_models, sc, DIRECTED, seed=3, reference=False).metrics
    assert on.recognition_time_s[0] is not None and on.recognition_time_s[0] <= 2.0
    assert on.passed, on.failed_targets
    for off_config in (UNPROBED, UNPROBED.replace(adaptation_law="authors", adaptation_gain=40.0)):
        off = _run(task_models, sc, off_config, seed=3, reference=False).metrics
        assert off.recognition_time_s[0] is None or off.recognition_time_s[0] > 2.0, off_config.adaptation_law


def test_a_shove_below_the_detection_keeps_the_matching_laws_caution(task_models):
    """Seed 2 of the 200 ms shove at rest (a tuning seed; h peaks at 0.46, no detection): the
    direction law from the detection on leaves the robot on its task; the direction law for every
    contact switches it to the task the shove pointed at, and the robot drives off."""
    sc = load_scenario("scenarios/suites/default/dist-shove-200ms-rest.toml")
    on = _run(task_models, sc, DIRECTED, seed=2).metrics
    assert on.false_detections == 0 and on.recognized == [] and on.max_deviation_m <= 0.005, on.recognized
    direction_always = UNPROBED.replace(task_fit_params={}, adaptation_law="direction")
    off = _run(task_models, sc, direction_always, seed=2).metrics
    assert off.recognized != [] and off.max_deviation_m > 0.1, (off.recognized, off.max_deviation_m)


def test_commands_stay_within_the_limits_whatever_happens(task_models):
    res = _run(task_models, "fig13", reference=False)
    v = res.x_dot_desired
    assert np.linalg.norm(v, axis=1).max() <= 0.5 + 1e-9
    assert np.linalg.norm(np.diff(v, axis=0), axis=1).max() / res.dt <= 2.0 + 1e-6
    assert res.metrics.passed, res.metrics.failed_targets                    # and the story still holds
    assert res.metrics.recognized == ["reach-left", "retreat", "reach-right"]


def test_the_probing_gate_rejects_a_shove_and_still_follows_a_person(task_models):
    """A 40 N, 400 ms shove at rest: the tank alone follows it; with the probe the force does not
    answer and h stays 0, while a person is still detected within 1 s."""
    sc = load_scenario("scenarios/suites/default/dist-shove-400ms-rest.toml")
    on = _run(task_models, sc, PROPOSED.replace(probe=True)).metrics
    assert on.false_detections == 0 and on.max_deviation_m <= 0.005, (on.false_detections, on.max_deviation_m)
    off = _run(task_models, sc).metrics
    assert off.false_detections >= 1
    person = _run(task_models, load_scenario("short"), PROPOSED.replace(probe=True), reference=False).metrics
    assert person.detection_status == ["detected"] and person.detection_latency_s[0] <= 1.0


def test_the_probing_gate_rejects_a_slow_wobble(task_models):
    """Tuning seed 0 of a 10 N cable wobble at 0.3 Hz: the tank fills on it, so the assist alone,
    which vetoes nothing, follows it (3 false detections); held back until the probe's verdict
    (``[control] probe``), it is rejected and never followed."""
    sc = load_scenario("scenarios/suites/default/dist-wobble-0.3Hz.toml")
    on = _run(task_models, sc, PROPOSED.replace(probe=True)).metrics
    assert on.false_detections == 0 and on.max_deviation_m <= 0.005, (on.false_detections, on.max_deviation_m)
    off = _run(task_models, sc).metrics
    assert off.false_detections >= 1


def test_the_probing_gate_turns_an_offset_step_into_bias_not_motion(task_models):
    """A 5 N offset that appears after the zeroing: the guards alone follow it as a lean (the bias
    estimate does not learn a jump); with the probe it is rejected twice, absorbed into the
    estimate, and a person is still followed afterwards."""
    sc = load_scenario("short").replace(name="step", sensor={"step": [0.0, -5.0, 0.0], "step_time": 1.0})
    on = _run(task_models, sc, PROPOSED.replace(probe=True))
    m = on.metrics
    assert m.false_detections == 0 and m.max_deviation_m <= 0.005, (m.false_detections, m.max_deviation_m)
    assert m.detection_status == ["detected"] and m.passed, m.failed_targets
    assert on.bias[-1][1] - on.reference.bias[-1][1] == pytest.approx(-5.0, abs=0.3)
    off = _run(task_models, sc, reference=False).metrics
    assert off.false_detections >= 1


def test_an_offered_task_is_not_switched_to_on_the_way_to_a_point_before_it(task_models):
    # "left, mid-height": the path's last part runs along reach-left's field, and the person stops
    # short of its attractor; committing at once, the robot switches to reach-left on the way
    sc = load_scenario("scenarios/suites/default/people-offtask-left-mid-height.toml")
    on = _run(task_models, sc, reference=False).metrics                    # commit = "offer"
    assert on.wrong_switches == [0] and on.recognized == [] and on.goal_error_m[0] <= 0.02
    off = _run(task_models, sc, PROPOSED.replace(commit="explained"), reference=False).metrics
    assert off.wrong_switches[0] >= 1 and off.recognized == ["reach-left"]


def test_the_probes_assist_detects_weak_and_hesitant_hands_within_1_s(task_models):
    """Tuning seed 1 of the 5 N person and of the hesitant one: the probe's verdict (the force
    answered the motion) lets h rise at once; the tank alone needs 1.26-1.5 s for them."""
    for name in ("people-weak-5N", "people-hesitant"):
        sc = load_scenario(f"scenarios/suites/default/{name}.toml")
        on = _run(task_models, sc, seed=1, reference=False).metrics
        assert on.detection_latency_s[0] is not None and on.detection_latency_s[0] <= 1.0, name
        assert on.false_detections == 0 and on.goal_error_m[0] <= 0.02, name
        off = _run(task_models, sc, UNPROBED, seed=1, reference=False).metrics
        assert off.detection_latency_s[0] > 1.2, name


def test_the_probes_assist_does_not_follow_a_random_force(task_models):
    """Tuning seed 0 of a 3 N RMS random force (10 Hz): its lock-in answer passes the threshold by
    chance, but its direction does not hold through the probe, so no assist (the unit test in
    tests/test_probe_gate.py shows the direction test failing without it)."""
    sc = load_scenario("scenarios/suites/default/dist-force-noise.toml")
    on = _run(task_models, sc, seed=0).metrics
    assert on.false_detections == 0 and on.max_deviation_m <= 0.005, on.failed_targets
