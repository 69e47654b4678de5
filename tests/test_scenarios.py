"""Scenario files: the shipped ones, seeded variations, the Python API, and one clear line for
every bad file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lfd_ds import ConfigError, load_tasks
from lfd_ds.cli import main
from lfd_ds.experiments.campaign import load_suite, shipped_suites
from lfd_ds.experiments.scenarios import Scenario, load_scenario, shipped_scenarios
from lfd_ds.experiments.trial import draw_trial

TASKS = load_tasks()


@pytest.mark.parametrize("name", shipped_scenarios())
def test_shipped_scenarios_are_valid_and_use_known_tasks(name):
    sc = load_scenario(name)
    sc.check_tasks(TASKS)
    for seed in (None, 0, 1, 17):
        trial = draw_trial(sc, seed, TASKS)
        json.dumps(trial.as_dict())  # serialisable as metadata
        lo, hi = TASKS[sc.initial_task].workspace
        assert np.all(np.asarray(trial.start_position) >= lo) and np.all(
            np.asarray(trial.start_position) <= hi
        )


@pytest.mark.parametrize("suite", shipped_suites())
def test_shipped_suites_load_and_draw(suite):
    scenarios = load_suite(suite)
    assert len({s.name for s in scenarios}) == len(scenarios)
    for sc in scenarios:
        draw_trial(sc, 0, TASKS)


def test_the_default_suite_covers_the_families():
    families = {s.family for s in load_suite("default")}
    for needed in (
        "fig13",
        "people: weak",
        "people: strong",
        "people: hesitant",
        "people: oscillatory",
        "people: conflicting",
        "people: goal is no task",
        "people: abrupt let-go",
        "people: never hands over",
        "disturbance: impacts",
        "disturbance: shoves",
        "disturbance: vibration",
        "disturbance: slow wobble",
        "sensor: noise",
        "sensor: constant bias",
        "sensor: drifting bias",
        "sensor: offset step",
        "sensor: spikes",
        "sensor: NaN and dropouts",
        "robot: command delay",
        "robot: velocity lag",
    ):
        assert needed in families, needed
    per_family: dict = {}
    for s in load_suite("default"):
        per_family.setdefault(s.family, set()).add(s.level)
    assert sum(len(v) > 1 for v in per_family.values()) >= 12  # several levels per family


def test_fig13_tells_the_papers_story_and_keeps_the_builders_draws():
    trial = draw_trial(load_scenario("fig13"), 0, TASKS)
    assert [g.task for g in trial.guidances] == ["reach-left", "reach-right"]
    assert trial.guidances[1].release == "impatient" and len(trial.guidances[1].via) == 1
    kinds = sorted({d.kind for d in trial.disturbances})
    assert kinds == ["impact", "vibration"]
    # the variations of the Python builder this file replaced (lfd_ds 0.1.0, seed 0)
    np.testing.assert_allclose(trial.disturbances[0].start, 1.429721305935021, rtol=1e-12)
    np.testing.assert_allclose(trial.disturbances[0].peak, 33.52045984185982, rtol=1e-12)
    nominal = draw_trial(load_scenario("fig13"), None, TASKS)
    assert nominal.guidances[0].start == 10.0 and nominal.start_position == (0.10, -0.50, 0.18)


def test_seeds_vary_the_scenario_deterministically():
    sc = load_scenario("fig13")
    a, b, c = draw_trial(sc, 3, TASKS), draw_trial(sc, 3, TASKS), draw_trial(sc, 4, TASKS)
    assert a == b and a != c
    assert [d.start for d in a.disturbances] != [d.start for d in c.disturbances]
    assert a.guidances[0].params != c.guidances[0].params
    fixed = sc.replace(seed_variation=False)
    assert draw_trial(fixed, 3, TASKS).guidances == draw_trial(fixed, 4, TASKS).guidances


def test_the_python_api_takes_the_file_names(tmp_path):
    text = """
name = "api"
duration = 12.0
start = "retreat"
task = "none"
[[guidance]]
start = 4.0
goal = [0.0, -0.45, 0.25]
profile = "weak"
max_force = 6.0
release = 1.5
[[disturbance]]
kind = "shove"
start = 1.0
magnitude = 30.0
duration = 0.2
[sensor]
bias = [3.0, 0.0, 0.0]
[robot]
command_delay = 0.016
[expect]
goal_error_m = false
"""
    f = tmp_path / "api.toml"
    f.write_text(text)
    from_file = load_scenario(f)
    from_kwargs = Scenario(
        name="api",
        duration=12.0,
        start="retreat",
        task="none",
        guidance=[
            {"start": 4.0, "goal": [0.0, -0.45, 0.25], "profile": "weak", "max_force": 6.0, "release": 1.5}
        ],
        disturbance=[{"kind": "shove", "start": 1.0, "magnitude": 30.0, "duration": 0.2}],
        sensor={"bias": [3.0, 0.0, 0.0]},
        robot={"command_delay": 0.016},
        expect={"goal_error_m": None},
    )
    assert from_file == from_kwargs
    assert from_file.initial_task is None and from_file.has_faults and from_file.expect.goal_error_m is None
    trial = draw_trial(from_file, 0, TASKS)
    assert trial.guidances[0].params.max_force == 6.0 and trial.guidances[0].task is None
    ref = trial.without_faults()
    assert ref.disturbances == () and not ref.has_faults and ref.sensor == trial.sensor


def test_an_offset_step_reaches_the_trials_faults_and_its_reference_has_none():
    sc = load_scenario("scenarios/suites/default/sensor-step-5Nmy.toml")
    assert sc.sensor.step == (0.0, -5.0, 0.0) and sc.sensor.step_time == 2.5 and sc.has_faults
    trial = draw_trial(sc, 0, TASKS)
    assert trial.faults.step == (0.0, -5.0, 0.0) and trial.faults.step_time == 2.5
    assert not trial.without_faults().has_faults and not sc.sensor.without_faults().has_faults


def test_every_sensor_fault_of_the_robot_is_a_scenario_key_with_its_default():
    """The ``[sensor]`` table and the robot's ``SensorFaults`` cannot drift apart: a fault added
    to one is a key of the other, with the same default, and it reaches the trial."""
    import dataclasses

    from lfd_ds.experiments.scenario_tables import SENSOR_FAULT_KEYS, SensorSpec
    from lfd_ds.robots.faults import SensorFaults

    spec = {f.name: f.default for f in dataclasses.fields(SensorSpec)}
    robot = {f.name: f.default for f in dataclasses.fields(SensorFaults) if f.name != "seed"}
    assert set(SENSOR_FAULT_KEYS) == set(robot) and all(spec[k] == robot[k] for k in robot)
    assert SensorSpec().faults(seed=3) == SensorFaults(seed=3) and not SensorSpec().has_faults
    # shaping a fault that is off is no fault (it was one for SensorFaults.any)
    assert not SensorSpec(spike_magnitude=50.0, step_time=1.0).has_faults
    assert not SensorFaults(spike_magnitude=50.0).any and SensorFaults(nan_rate=0.01).any
    on = SensorSpec(noise=1.0, bias=(1.0, 0.0, 0.0), spike_rate=0.1, spike_magnitude=50.0)
    assert on.has_faults and on.faults(seed=2).spike_magnitude == 50.0
    off = on.without_faults()
    assert not off.has_faults and off.noise == 1.0 and off.faults() == SensorFaults()


def test_a_train_of_impacts_and_each_kind_builds_its_actors():
    sc = Scenario(
        name="kinds",
        duration=20.0,
        seed_variation=False,
        disturbance=[
            {"kind": "impact", "start": 1.0, "end": 3.0, "rate": 2.0, "direction": [1, 0, 0]},
            {"kind": "shove", "start": 4.0, "duration": 0.3},
            {"kind": "vibration", "start": 5.0, "end": 7.0, "magnitude": 6.0},
            {
                "kind": "wobble",
                "start": 8.0,
                "end": 14.0,
                "magnitude": 8.0,
                "frequency": 0.3,
                "direction": [0, 1, 0],
            },
            {"kind": "noise", "start": 15.0, "end": 18.0, "magnitude": 2.0},
        ],
    )
    trial = draw_trial(sc, 0, TASKS)
    kinds = [d.kind for d in trial.disturbances]
    assert kinds == ["impact"] * 4 + ["shove", "vibration", "wobble", "noise"]
    assert [d.start for d in trial.disturbances[:4]] == [1.0, 1.5, 2.0, 2.5]
    sched = trial.disturbance_schedule()
    assert np.linalg.norm(sched(4.15)) == pytest.approx(40.0)  # shove peak at its middle
    assert sched(8.0 + 1 / 1.2)[1] == pytest.approx(8.0, rel=1e-3)  # wobble crest


@pytest.mark.parametrize(
    "text, match",
    [
        ("duration = 10.0\nspeed = 2.0\n", "key 'speed': expected one of"),
        ("name = 'x'\n", "key 'duration'"),
        ("duration = -3.0\n", "key 'duration': expected a number > 0"),
        (
            "duration = 10.0\n[[guidance]]\nstart = 3.0\ngoal = 'reach-left'\nprofile = 'sleepy'\n",
            r"guidance\[0\].*key 'profile'",
        ),
        ("duration = 10.0\n[[guidance]]\nstart = 3.0\ngoal = [0.0, 1.0]\n", r"guidance\[0\].*key 'goal'"),
        ("duration = 10.0\n[[guidance]]\ngoal = 'reach-left'\n", r"guidance\[0\].*key 'start'"),
        (
            "duration = 10.0\n[[disturbance]]\nkind = 'earthquake'\nstart = 1.0\n",
            r"disturbance\[0\].*key 'kind'",
        ),
        (
            "duration = 10.0\n[[disturbance]]\nkind = 'vibration'\nstart = 1.0\n",
            r"disturbance\[0\].*key 'end'",
        ),
        ("duration = 10.0\n[[disturbance]]\nkind = 'impact'\nstart = 12.0\n", "inside the duration"),
        ("duration = 10.0\n[sensor]\nbias = [1.0, 2.0]\n", r"sensor.*key 'bias'"),
        ("duration = 10.0\n[sensor]\nnoize = 1.0\n", r"sensor.*key 'noize'"),
        ("duration = 10.0\n[sensor]\nspike_rate = 1.5\n", "fraction"),
        ("duration = 10.0\n[sensor]\nstep_time = -1.0\n", r"sensor.*key 'step_time'"),
        ("duration = 10.0\n[expect]\ngoal_error_m = -1.0\n", r"expect.*goal_error_m"),
        ("duration = 10.0\n[robot]\ncommand_delay = 'soon'\n", r"robot.*command_delay"),
        ("duration = [10.0\n", "valid TOML"),
    ],
)
def test_bad_files_get_one_clear_line(tmp_path, text, match):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=match) as exc:
        load_scenario(f)
    msg = str(exc.value)
    assert "\n" not in msg and str(f) in msg


def test_the_cli_refuses_a_bad_file_with_one_line_and_unknown_tasks(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text("duration = 10.0\n[[guidance]]\nstart = 3.0\ngoal = 'reach-up'\n")
    rc = main(["session", "--scenario", str(f), "--out", str(tmp_path / "o"), "--no-video"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1 and "reach-up" in err[0] and "Traceback" not in err[0]
    with pytest.raises(ConfigError, match="expected one of"):
        load_scenario("no-such-scenario")
