"""The session's metric definitions on a synthetic trace (no simulator)."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from lfd_ds.experiments.controllers import controller_config
from lfd_ds.experiments.report.metrics import compute_metrics
from lfd_ds.experiments.result import SessionResult
from lfd_ds.experiments.scenarios import build_scenario

DT = 0.008
RETREAT = np.array([0.0, -0.28, 0.38])
LEFT = np.array([-0.22, -0.52, 0.18])


def _trace():
    sc = build_scenario("short", None)          # nominal: guidance at 5.5 s; impacts at 1.0 s, 3.7 s
    T = int(round(sc.duration / DT))
    t = np.arange(T) * DT
    x = np.tile(RETREAT, (T, 1))
    move = (t >= 5.5) & (t < 8.0)
    x[move] = RETREAT + (LEFT - RETREAT) * ((t[move] - 5.5) / 2.5)[:, None]
    x[t >= 8.0] = LEFT
    v = np.gradient(x, DT, axis=0)
    h = np.zeros(T)
    h[(t >= 2.5) & (t < 2.6)] = 0.2                             # a false detection
    h[(t >= 5.9) & (t < 7.5)] = 0.98                            # detected 0.4 s after contact (h_max)
    h[(t >= 7.5) & (t < 9.0)] = 0.5                             # decaying after the let-go
    h[(t >= 12.0) & (t < 12.2)] = 0.3                           # a second false detection
    beliefs = np.zeros((T, 4))
    beliefs[:, 1] = 1.0
    beliefs[t >= 6.5] = [0.0, 0.0, 1.0, 0.0]                    # recognised 1.0 s after contact
    FH = np.zeros((T, 3))
    FH[(t >= 5.5) & (t < 7.0), 0] = 10.0
    VH = np.zeros((T, 3))
    v_work = v.copy()
    v_work[(t >= 5.5) & (t < 7.1)] = [0.1, 0.0, 0.0]           # so that F . v = 1 W
    z = np.zeros((T, 3))
    phases = [{"name": "retreat", "kind": "autonomous", "task": "retreat", "start": 0.0, "end": 5.5},
              {"name": "guide", "kind": "guidance", "task": "reach-left", "start": 5.5, "end": 7.0,
               "engagements": 1, "person_succeeded": True, "events": []},
              {"name": "left", "kind": "autonomous", "task": "reach-left", "start": 7.0, "end": sc.duration}]
    res = SessionResult(
        scenario=sc, controller="proposed", config=controller_config("proposed"), seed=0, dt=DT,
        task_names=("null", "retreat", "reach-left", "reach-right"),
        attractors={"retreat": RETREAT, "reach-left": LEFT, "reach-right": -LEFT}, t=t, x=x, x_dot=v_work,
        joints=np.zeros((T, 6)), x_dot_desired=v, x_dot_task=v, x_dot_admittance=z, force_sensed=FH + VH,
        force_human=FH, force_disturbance=z, h=h, energy=np.zeros(T), beliefs=beliefs,
        person=np.where((t >= 5.5) & (t < 7.0), 0, -1), person_state=np.zeros(T, dtype=int), phases=phases,
        timing={"loop_s": 1.4, "simulated_s": sc.duration})
    ref = copy.copy(res)
    ref.x = x.copy()
    bump = (t >= 1.02) & (t < 1.1)
    ref.x[bump] += [0.003, 0.0, 0.0]                           # 3 mm off during the first impact
    ref.x[t >= 3.0] += [0.0, 0.0, 0.01]                        # a 1 cm offset that predates the 2nd impact
    res.reference = ref
    return res


def test_false_detections_count_rising_crossings_outside_guidance_windows():
    m = compute_metrics(_trace())
    assert m.false_detections == 2
    assert m.false_detection_times_s == [2.504, 12.0]
    assert m.max_h_in_false_detections == 0.3
    assert m.time_in_false_detections_s == pytest.approx(0.3, abs=2 * DT)
    # the guidance's own episode (5.9-9.0 s) outlasts the let-go at 7.0 s and is not counted
    g = m.guidance_phases[0]
    assert g.release_time_s == pytest.approx(2.0, abs=DT)
    assert g.predicted_release_time_s > 0.0
    assert m.targets["false_detections"].ok is False


def test_latency_recognition_work_and_impulse_per_guidance():
    m = compute_metrics(_trace())
    assert m.detection_latency_s == [pytest.approx(0.4, abs=DT)]
    assert m.detection_onset_s == [pytest.approx(0.4, abs=DT)]
    assert m.recognition_time_s == [pytest.approx(1.0, abs=DT)]
    assert m.recognized == ["reach-left"]
    assert m.recognized_at_release == ["reach-left"]
    assert m.human_work_J == [pytest.approx(1.5, rel=0.01)]
    assert m.human_impulse_Ns == [pytest.approx(15.0, rel=0.01)]
    assert m.targets["detection_latency_s"].ok is True


def test_final_errors_deviation_and_real_time_factor():
    m = compute_metrics(_trace())
    assert m.final_error_m == [0.0, 0.0]
    devs = [d.deviation_m for d in m.deviation_per_disturbance]
    # impact at 1.0 s: 3 mm; vibration 2.0-3.5 s overlaps the 1 cm step of the reference at 3.0 s;
    # impact at 3.7 s: the offset that predates it is removed -> 0
    assert devs[0] == pytest.approx(0.003, abs=1e-9)
    assert devs[1] == pytest.approx(0.01, abs=1e-9)
    assert devs[2] == pytest.approx(0.0, abs=1e-12)
    assert m.max_deviation_under_disturbance_m == pytest.approx(0.01)
    assert m.real_time_factor == 10.0
    assert m.targets["real_time_factor"].ok is True
    assert m.targets["max_deviation_under_disturbance_m"].ok is False


def test_an_undetected_guidance_misses_the_target_and_no_reference_gives_no_deviation():
    res = _trace()
    res.h[:] = 0.0
    res.reference = None
    m = compute_metrics(res)
    assert m.detection_latency_s == [None]
    assert m.targets["detection_latency_s"].ok is False
    assert m.false_detections == 0
    assert m.max_deviation_under_disturbance_m is None
    assert all(d.skipped == "no reference run" for d in m.deviation_per_disturbance)
    assert m.all_targets_met is False


def test_controllers_without_a_detector_have_no_false_detection_count():
    res = _trace()
    res.controller = "impedance"
    res.config = controller_config("impedance")
    res.h[:] = np.nan
    m = compute_metrics(res)
    assert m.false_detections is None
    assert m.detection_latency_s == [None]
    assert m.targets["false_detections"].ok is None
