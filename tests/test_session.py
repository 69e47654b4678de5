"""The proactive-follower session on the simulated UR5: the issue's claims on the short scenario
over several seeds, the controller under sensor faults, the comparison and the command line."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

import lfd_ds
from lfd_ds.cli import main
from lfd_ds.ds import load_model
from lfd_ds.experiments.controllers import MAX_SPEED
from lfd_ds.experiments.report.metrics import compute_metrics
from lfd_ds.experiments.report.tables import compare_table
from lfd_ds.experiments.scenarios import load_scenario
from lfd_ds.experiments.session import run_session

pytestmark = pytest.mark.sim

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def trained(task_models):
    """SEDS models trained from the shipped demonstrations (as ``lfd-ds session`` does)."""
    folder, models, tasks = task_models
    return SimpleNamespace(dir=folder, models=models, tasks=tasks)


@pytest.fixture(scope="module")
def short_runs(trained):
    return {s: run_session("short", seed=s, models=trained.models, tasks=trained.tasks) for s in SEEDS}


def _command_ok(res):
    cmd = res.x_dot_desired
    assert np.all(np.isfinite(cmd))
    assert np.linalg.norm(cmd, axis=1).max() <= min(MAX_SPEED, res.config.max_speed) + 1e-9


@pytest.mark.parametrize("seed", SEEDS)
def test_short_session_meets_the_issue_targets(short_runs, seed):
    res = short_runs[seed]
    m = res.metrics
    assert m.false_detections == 0 and m.false_detection_list == []
    assert m.max_deviation_m is not None
    assert m.max_deviation_m <= 0.005
    assert m.detection_status == ["detected"]
    assert len(m.detection_latency_s) == 1
    assert all(lat is not None and lat <= 1.0 for lat in m.detection_latency_s)
    assert m.recognized_at_release == ["reach-left"]
    assert m.recognition_time_s[0] is not None and m.recognition_time_s[0] <= 3.0
    assert all(e is not None and e <= 0.01 for e in m.final_error_m)
    assert len(m.final_error_m) == 2
    assert m.goal_error_m[0] <= 0.02 and m.wrong_switches == [0]
    assert m.passed, m.failed_targets
    _command_ok(res)


@pytest.mark.parametrize("seed", SEEDS)
def test_the_robot_is_a_stiff_leader_under_disturbances_and_follows_the_person(short_runs, seed):
    res = short_runs[seed]
    auto, guide = res.phases[0], res.phases[1]
    before = res.t < guide["start"]
    assert np.all(res.h[before] == 0.0)                          # h stays 0: bumps and vibration rejected
    k = res.task_names.index("retreat")
    assert np.all(np.argmax(res.beliefs[before], axis=1) == k) and res.beliefs[before, k].min() > 0.99
    # the disturbances really hit the sensor (peaks well above the guidance force) ...
    hit = np.zeros_like(before)
    for d in res.trial.disturbances:
        hit |= (res.t >= d.start) & (res.t < d.end + 0.02)
    assert np.abs(res.force_sensed[hit]).max() > 15.0
    # ... and the person's push does too: the F/T reading of the next tick is the applied force,
    # compared where a force is applied (over every tick, a reading with its sign flipped would
    # pass too, since most ticks carry almost no force)
    applied = res.force_human[:-1] + res.force_disturbance[:-1]
    loaded = np.linalg.norm(applied, axis=1) > 3.0
    assert loaded.sum() > 100
    err = np.linalg.norm(res.force_sensed[1:][loaded] - applied[loaded], axis=1)
    assert np.median(err) < 1.5                                  # sensor noise 0.5 N and bias only
    flipped = np.linalg.norm(-res.force_sensed[1:][loaded] - applied[loaded], axis=1)
    assert np.median(flipped) > 3.0                              # the check tells a flipped sign apart
    # during the guidance the robot becomes compliant and moves with the person
    g = (res.t >= guide["start"]) & (res.t < guide["end"])
    assert res.h[g].max() > 0.9
    moved = res.x[g][-1] - res.x[g][0]
    push = res.force_human[g].sum(axis=0)
    assert moved @ push > 0
    assert auto["task"] == "retreat"


def test_the_same_seed_gives_the_same_session(trained, short_runs):
    again = run_session("short", seed=1, models=trained.models, tasks=trained.tasks, reference=False)
    np.testing.assert_array_equal(again.x, short_runs[1].x)
    np.testing.assert_array_equal(again.h, short_runs[1].h)


@pytest.mark.parametrize("controller, counter", [("paper", "force"), ("proposed", "filter_invalid")])
def test_controller_under_sensor_faults_stays_finite_and_within_limits(trained, controller, counter):
    faulty = load_scenario("short").replace(sensor={"nan_rate": 0.03, "spike_rate": 0.03,
                                                    "dropout_rate": 0.01,
                                                    "spike_magnitude": 1000.0})
    res = run_session(faulty, seed=4, models=trained.models, tasks=trained.tasks, reference=False,
                      controller=controller)
    _command_ok(res)
    assert not np.all(np.isfinite(res.force_sensed))             # NaN did reach the controller's input
    assert np.abs(np.nan_to_num(res.force_sensed)).max() > 300.0  # and out-of-range spikes
    assert res.metrics.controller_faults[counter] > 10  # caught by the detector or the filter
    assert np.all(np.isfinite(res.h)) and res.h.min() >= 0.0 and res.h.max() <= 1.0
    before = res.t < res.phases[1]["start"]
    assert res.h[before].max() < 0.1                             # faults alone do not make it compliant
    assert res.metrics.false_detections == 0
    assert res.metrics.recognized_at_release == ["reach-left"]  # the guidance still works


def test_without_a_force_reading_the_person_cannot_guide(trained):
    """The paper's method keeps running its task blind (the proposed one stops:
    tests/test_session_guards.py), and the person's intent never gets through."""
    blind = load_scenario("short").replace(sensor={"nan_rate": 1.0})
    res = run_session(blind, seed=0, models=trained.models, tasks=trained.tasks, reference=False,
                      controller="paper")
    _command_ok(res)
    assert np.all(res.h == 0.0)
    assert res.metrics.recognized == []                        # the intent never reaches the controller
    assert res.metrics.detection_latency_s == [None] and res.metrics.detection_status == ["missed"]


def test_comparison_shows_the_trade_off(trained, short_runs, tmp_path):
    results = {"proposed": short_runs[0]}
    for name in ("admittance-low", "admittance-high", "impedance"):
        results[name] = run_session("short", seed=0, models=trained.models, tasks=trained.tasks,
                                    controller=name, reference=False)
        _command_ok(results[name])
        assert results[name].metrics.false_detections is None
    table = compare_table(results, tmp_path / "compare.md", tmp_path / "compare.json")
    rows = {r["controller"]: r for r in table["rows"]}
    assert set(rows) == set(results)
    assert json.loads((tmp_path / "compare.json").read_text())["rows"][0]["controller"] == "proposed"
    md = (tmp_path / "compare.md").read_text()
    assert all(f"| {name} |" in md for name in results)
    # stiff without detection: the person works much harder (or does not get the task across);
    # 1.67 times on this seed (2.2 times before the task-fit gate waited for a closer fit, which
    # costs the person of this scenario 11.3 -> 15.1 N s: docs/guards.md, "The task-fit gate's angle")
    high = results["admittance-high"].metrics
    assert (high.human_impulse_total_Ns > 1.5 * results["proposed"].metrics.human_impulse_total_Ns
            or high.recognized_at_release != ["reach-left"])
    # soft without detection: the sensor bias and noise drag the robot off its task
    low = results["admittance-low"].metrics
    assert low.tracking_error_rms_mps > results["proposed"].metrics.tracking_error_rms_mps


def test_metrics_recompute_identically(short_runs):
    res = short_runs[2]
    again = compute_metrics(res)
    assert again == res.metrics


def test_cli_session_writes_metrics_figures_and_animation(trained, tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["session", "--scenario", "short", "--seed", "1", "--out", str(out),
               "--models", str(trained.dir)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "targets:" in text and "real-time factor" in text and "recognized" in text
    for name in ("metrics.json", "session.png", "path3d.png", "session.gif", "session.npz"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    m = json.loads((out / "metrics.json").read_text())
    for key in ("false_detections", "max_deviation_m", "detection_latency_s", "goal_error_m",
                "wrong_switches",
                "recognition_time_s", "recognized", "final_error_m", "human_work_J", "human_impulse_Ns",
                "real_time_factor", "targets", "controller_parameters", "timing_s", "outputs", "environment"):
        assert key in m, key
    assert m["false_detections"] == 0 and m["recognized_at_release"] == ["reach-left"]
    assert m["controller_parameters"]["detector"]["tank_size"] == 4.0     # the result's own configuration
    assert m["environment"]["numpy"] == np.__version__ and m["environment"]["lfd_ds"] == lfd_ds.__version__
    from PIL import Image

    with Image.open(out / "session.gif") as gif:
        assert gif.size == (320, 240)
        assert gif.n_frames == pytest.approx(140, abs=2)         # 14 s at 10 fps
    with np.load(out / "session.npz") as npz:
        assert npz["x"].shape == (1750, 3)


def test_cli_session_refuses_a_negative_seed(tmp_path, capsys):
    rc = main(["session", "--seed", "-1", "--out", str(tmp_path / "o"), "--no-video"])
    assert rc == 1
    assert "--seed" in capsys.readouterr().err


# -- the honest metrics catch the failures the scripted story hid (paper's method, no guards) ------

def test_a_drifting_bias_gives_a_false_detection_and_a_deviation(trained):
    drift = load_scenario("short").replace(name="drift", sensor={"drift": [0.3, 0.0, 0.0]})
    m = run_session(drift, seed=0, models=trained.models, tasks=trained.tasks, controller="paper").metrics
    assert m.false_detections >= 1
    f = m.false_detection_list[0]
    assert f.started_with_contact and f.duration_s > 1.0          # the guidance's episode never closed
    assert m.max_deviation_m > 0.005
    assert not m.passed and "false_detections" in m.failed_targets


def test_an_off_task_goal_gives_a_goal_error_and_a_wrong_switch(trained):
    off = load_scenario("short").replace(name="off-task", guidance=[{"start": 5.5, "goal": [0.0, -0.45, 0.25],
                                                                   "release": "goal"}],
                                         expect={"tasks": []})
    m = run_session(off, seed=0, models=trained.models, tasks=trained.tasks, controller="paper").metrics
    g = m.guidance_phases[0]
    assert g.goal_task is None and g.goal_error_m > 0.02
    assert g.wrong_switches >= 1 and m.targets["goal_error_m"].ok is False


def test_a_models_folder_holds_the_same_models_whichever_session_filled_it(trained, tmp_path):
    """``run_session(models=FOLDER)`` trains missing models with ``MODEL_SEED``, as the command line
    and the campaign do, not with the session's seed (which once made a folder first filled by a
    session of seed 3 hold other models, 5 Gaussians instead of 6 for reach-left)."""
    folder = tmp_path / "models"
    run_session("short", seed=3, models=folder, tasks=trained.tasks, reference=False)
    for name, want in trained.models.items():
        got = load_model(folder / f"{name}.json").to_state()["ds"]
        for key, value in want.to_state()["ds"].items():
            if value is not None:
                np.testing.assert_array_equal(np.asarray(got[key]), np.asarray(value),
                                              err_msg=f"{name} {key}")
