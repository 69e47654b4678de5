"""The session's metric definitions on synthetic traces (no simulator): each metric catches the
failure it is there for."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from lfd_ds import load_tasks
from lfd_ds.actors.person import PUSHING
from lfd_ds.experiments.controllers import controller_config
from lfd_ds.experiments.report.metrics import (
    RELEASE_MARGIN,
    compute_metrics,
    false_detections,
    max_deviation,
)
from lfd_ds.experiments.result import SessionResult
from lfd_ds.experiments.scenarios import load_scenario
from lfd_ds.experiments.trial import draw_trial
from lfd_ds.interaction.tuning import predicted_release_time

DT = 0.008
RETREAT = np.array([0.0, -0.28, 0.38])
LEFT = np.array([-0.22, -0.52, 0.18])
DETECTOR = controller_config("paper").detector


def _trace(goal=LEFT, task="reach-left"):
    """short (nominal): contact 5.5-7.0 s, detected 0.4 s after the contact, robot moved to ``goal``."""
    sc = load_scenario("short")
    trial = draw_trial(sc, None, load_tasks())
    T = int(round(sc.duration / DT))
    t = np.arange(T) * DT
    x = np.tile(RETREAT, (T, 1))
    move = (t >= 5.5) & (t < 8.0)
    x[move] = RETREAT + (goal - RETREAT) * ((t[move] - 5.5) / 2.5)[:, None]
    x[t >= 8.0] = goal
    v = np.gradient(x, DT, axis=0)
    h = np.zeros(T)
    h[(t >= 5.9) & (t < 7.0)] = 0.98  # detected 0.4 s after contact
    h[(t >= 7.0) & (t < 8.5)] = 0.6  # decaying after the let-go
    beliefs = np.zeros((T, 4))
    beliefs[:, 1] = 1.0
    beliefs[t >= 6.5] = [0.0, 0.0, 1.0, 0.0]  # reach-left, 1.0 s after contact
    touching = (t >= 5.5) & (t < 7.0)
    FH = np.zeros((T, 3))
    FH[touching, 0] = 10.0
    z = np.zeros((T, 3))
    phases = [
        {
            "name": "retreat",
            "kind": "autonomous",
            "task": "retreat",
            "goal": list(RETREAT),
            "start": 0.0,
            "end": 5.5,
        },
        {
            "name": "guide",
            "kind": "guidance",
            "task": task,
            "goal": list(goal),
            "start": 5.5,
            "end": 7.0,
            "engagements": 1,
            "person_succeeded": True,
            "events": [],
        },
        {
            "name": "after",
            "kind": "autonomous",
            "task": task,
            "goal": list(goal),
            "start": 7.0,
            "end": sc.duration,
        },
    ]
    res = SessionResult(
        scenario=sc,
        trial=trial,
        controller="paper",
        config=controller_config("paper"),
        seed=0,
        dt=DT,
        task_names=("null", "retreat", "reach-left", "reach-right"),
        attractors={"retreat": RETREAT, "reach-left": LEFT, "reach-right": LEFT * [-1, 1, 1]},
        t=t,
        x=x,
        x_dot=v,
        joints=np.zeros((T, 6)),
        x_dot_desired=v,
        x_dot_task=v,
        x_dot_admittance=z,
        force_sensed=FH.copy(),
        force_human=FH,
        force_disturbance=z,
        h=h,
        energy=np.zeros(T),
        beliefs=beliefs,
        person=np.where(touching, 0, -1),
        person_state=np.where(touching, PUSHING, 0),
        phases=phases,
        timing={"loop_s": 1.4, "simulated_s": sc.duration},
    )
    ref = copy.copy(res)
    ref.x = x.copy()
    ref.reference = None
    res.reference = ref
    return res


def test_a_clean_trace_meets_every_target():
    m = compute_metrics(_trace())
    assert m.false_detections == 0
    assert m.detection_status == ["detected"] and m.detection_latency_s == [pytest.approx(0.4, abs=DT)]
    assert m.recognition_time_s == [pytest.approx(1.0, abs=DT)] and m.recognized == ["reach-left"]
    assert m.goal_error_m == [0.0] and m.wrong_switches == [0]
    assert m.max_deviation_m == 0.0 and m.human_impulse_Ns == [pytest.approx(15.0, rel=0.01)]
    assert m.passed and m.targets["recognized"].ok


def test_a_return_to_the_task_the_robot_had_is_no_recognition():
    res = _trace()
    limp = (res.t >= 5.9) & (res.t < 6.5)
    res.beliefs[limp] = [1.0, 0.0, 0.0, 0.0]     # passive (the null DS) under the hand ...
    res.beliefs[res.t >= 6.5] = [0.0, 1.0, 0.0, 0.0]   # ... then on with retreat, the task it had
    m = compute_metrics(res)
    assert [s.to_task for s in m.switches] == ["null", "retreat"]   # every change is kept
    assert m.recognized == []
    res.beliefs[res.t >= 7.5] = [0.0, 0.0, 1.0, 0.0]   # a switch after it still counts
    assert compute_metrics(res).recognized == ["reach-left"]


def test_an_episode_that_outlasts_the_let_go_is_a_false_detection():
    """A sensor offset keeps h up after the let-go: the episode started with the person, so the old
    count (episodes starting outside contact) said 0; its unexplained tail counts now."""
    res = _trace()
    t = res.t
    res.h[(t >= 7.0) & (t < 15.0)] = 0.9  # h never comes down
    m = compute_metrics(res)
    allowed = (
        7.0
        + predicted_release_time(DETECTOR["tank_size"], DETECTOR["trigger"], DETECTOR["dissipation"], 0.98)
        + RELEASE_MARGIN
    )
    assert m.false_detections == 1
    f = m.false_detection_list[0]
    assert f.started_with_contact and f.episode_start_s == pytest.approx(5.9, abs=DT)
    assert f.start_s == pytest.approx(allowed, abs=2 * DT)
    assert f.duration_s == pytest.approx(t[-1] + DT - allowed, abs=2 * DT)
    assert m.targets["false_detections"].ok is False and not m.passed


def test_h_up_at_the_contact_is_already_compliant_never_a_latency_of_zero():
    res = _trace()
    res.h[(res.t >= 3.0) & (res.t < 7.0)] = 0.9  # a false detection that the person meets
    m = compute_metrics(res)
    assert m.detection_status == ["already compliant"] and m.detection_latency_s == [None]
    assert m.targets["detection_latency_s"].ok is False
    assert "already compliant" in m.targets["detection_latency_s"].note
    assert m.false_detections == 1 and not m.false_detection_list[0].started_with_contact


def test_the_deviation_skips_no_window_and_tolerates_only_small_time_shifts():
    res = _trace()
    t = res.t
    res.x = res.x.copy()
    res.x[(t >= 9.0) & (t < 9.1)] += [0.0, 0.0, 0.012]  # a bump after the let-go, in h's tail: counted
    m = compute_metrics(res)
    assert m.max_deviation_m == pytest.approx(0.012, abs=1e-9) and m.max_deviation_at_s >= 9.0
    assert m.targets["max_deviation_m"].ok is False
    # the same path a tick late is no deviation; a robot stuck at the start while the reference moves is
    late = _trace()
    late.reference.x = np.roll(late.x, 3, axis=0)
    assert compute_metrics(late).max_deviation_m < 1e-4 < compute_metrics(late).max_deviation_same_time_m
    free = np.ones(len(t), dtype=bool)
    dev, same, _ = max_deviation(np.tile(RETREAT, (len(t), 1)), late.x, free, 31)
    assert dev > 0.2 and same > 0.2


def test_a_goal_that_is_no_task_scores_the_rest_position_and_any_task_switch():
    point = np.array([0.0, -0.45, 0.25])
    res = _trace(goal=point, task=None)  # the robot drove to reach-left instead
    res.x[res.t >= 8.0] = LEFT
    m = compute_metrics(res)
    g = m.guidance_phases[0]
    assert g.goal_task is None and g.recognition_time_s is None
    assert g.goal_error_m == pytest.approx(float(np.linalg.norm(LEFT - point)), abs=1e-6)
    assert g.wrong_switches == 1 and g.wrong_switch_tasks == ["reach-left"]
    assert m.targets["goal_error_m"].ok is False and m.targets["wrong_switches"].ok is False


def test_false_detections_of_the_pure_function():
    t = np.arange(1000) * DT
    h = np.zeros(1000)
    touch = np.zeros(1000, dtype=bool)
    h[100:200] = 0.7  # nobody there
    touch[400:500] = True
    h[420:560] = 0.98  # the person's, closed in time
    out = false_detections(t, h, touch, DETECTOR)
    assert len(out) == 1 and out[0].start_s == pytest.approx(t[100]) and not out[0].started_with_contact


def test_controllers_without_a_detector_have_no_false_detection_count():
    res = _trace()
    res.controller = "impedance"
    res.config = controller_config("impedance")
    res.h[:] = np.nan
    m = compute_metrics(res)
    assert m.false_detections is None and m.detection_status == ["n/a"]
    assert m.targets["false_detections"].ok is None and m.targets["detection_latency_s"].ok is None
