"""The scenario keys of the paper's robot figures and of the 6-D wrench: ``[control]`` (ds,
composition, wrench), ``turn_deg`` / ``max_torque``, ``torque = true`` and the new ``[expect]``
keys; one clear line for every bad value; the configurations they make; earlier files unchanged."""

from __future__ import annotations

import json

import pytest

from lfd_ds import ConfigError, load_tasks
from lfd_ds.experiments.campaign import load_suite
from lfd_ds.experiments.controllers import CONTROLLERS, ROTATION, apply_control, controller_config, make_task
from lfd_ds.experiments.detection import recording_controller
from lfd_ds.experiments.scenarios import ControlSpec, Scenario, load_scenario
from lfd_ds.experiments.trial import draw_trial
from lfd_ds.interaction.fixed_task import FixedTask

TASKS = load_tasks()


def _scenario(**kw) -> Scenario:
    base = {"name": "x", "duration": 10.0, "start": "retreat", "task": "retreat"}
    return Scenario.from_dict({**base, **kw})


@pytest.mark.parametrize(
    ("kw", "needle"),
    [
        ({"control": {"ds": "fixed"}},
         "key 'ds': expected one of ['adaptive', 'task', 'null'], found 'fixed'"),
        ({"control": {"wrench": "6d"}}, "key 'wrench': expected one of ['force', 'full'], found '6d'"),
        ({"control": {"composition": "eq1"}}, "key 'composition': expected one of ['additive', 'scaled']"),
        ({"control": {"controller": "paper"}}, "key 'controller': expected one of"),
        ({"control": {"ds": "task"}, "task": "none"},
         'key \'task\': expected a task for [control] ds = "task"'),
        ({"control": {"ds": "task"}, "tasks": ["reach-left"]},
         "key 'tasks': expected the task 'retreat' among"),
        ({"guidance": [{"start": 1.0, "goal": "retreat", "turn_deg": [0, 0, 0]}]},
         "key 'turn_deg': expected a rotation vector with an angle in (0, 180) degrees, "
         "found [0.0, 0.0, 0.0]"),
        ({"guidance": [{"start": 1.0, "goal": "retreat", "turn_deg": [200, 0, 0]}]}, "key 'turn_deg'"),
        ({"guidance": [{"start": 1.0, "goal": "retreat", "max_torque": 3.0}]},
         "key 'max_torque': expected turn_deg with it"),
        ({"guidance": [{"start": 1.0, "goal": "retreat", "turn_deg": [0, 0, 20], "max_torque": -1}]},
         "key 'max_torque': expected a number > 0, found -1"),
        ({"disturbance": [{"kind": "impact", "start": 1.0, "torque": "yes"}]},
         "key 'torque': expected true (a moment, N m) or false (a force, N), found 'yes'"),
        ({"expect": {"velocity_rms_mps": 0}}, "key 'velocity_rms_mps': expected a number > 0, found 0"),
        ({"expect": {"handback_step_mps": "small"}}, "key 'handback_step_mps'"),
        ({"control": {"fit_angle": 90}}, "key 'fit_angle': expected an angle in (0, 90) degrees, found 90"),
        ({"control": {"fit_window": -0.1}}, "key 'fit_window': expected a number >= 0, found -0.1"),
        ({"control": {"fit_evidence": "long"}}, "key 'fit_evidence': expected a number >= 0, found 'long'"),
        ({"control": {"fit_oppose_window": -1}}, "key 'fit_oppose_window': expected a number >= 0, found -1"),
        ({"control": {"fit_offer_time": -0.5}}, "key 'fit_offer_time': expected a number >= 0, found -0.5"),
        ({"control": {"bias_steps": "no"}}, "key 'bias_steps': expected true or false, found 'no'"),
        ({"control": {"fit_switch": "no"}}, "key 'fit_switch': expected true or false, found 'no'"),
        ({"control": {"fit_commit_radius": -0.01}},
         "key 'fit_commit_radius': expected a number >= 0, found -0.01"),
        ({"control": {"fit_min_guidance": "short"}},
         "key 'fit_min_guidance': expected a number >= 0, found 'short'"),
    ],
)
def test_bad_values_give_one_line_naming_key_expected_and_found(kw, needle):
    with pytest.raises(ConfigError) as exc:
        _scenario(**kw)
    msg = str(exc.value)
    assert "\n" not in msg and needle in msg, msg


def test_the_new_keys_are_left_out_of_earlier_files_records():
    """fig13's definition and trial print exactly as before the keys existed."""
    sc = load_scenario("fig13")
    d = sc.as_dict()
    assert "control" not in d and sc.control == ControlSpec()
    assert all("torque" not in dist for dist in d["disturbance"])
    assert all("turn_deg" not in g and "max_torque" not in g for g in d["guidance"])
    assert not set(d["expect"]) & {"velocity_rms_mps", "handback_step_mps", "turn_error_deg",
                                   "final_orientation_error_deg"}
    trial = draw_trial(sc, 0, TASKS)
    assert "torque_disturbances" not in trial.as_dict() and not trial.has_torques
    cfg = apply_control(controller_config("proposed"), sc.control)
    assert cfg == controller_config("proposed")
    assert not {"ds", "wrench", "rotation"} & set(cfg.as_dict())


def test_the_keys_round_trip_and_draw(tmp_path):
    text = """
name = "six"
duration = 12.0
start = "reach-right"
task = "reach-right"
tasks = ["reach-right"]
[control]
ds = "task"
composition = "scaled"
wrench = "full"
[[guidance]]
start = 4.0
goal = [0.22, -0.52, 0.18]
turn_deg = [0.0, 0.0, 30.0]
max_torque = 5.0
[[disturbance]]
kind = "impact"
start = 1.0
magnitude = 10.0
torque = true
[[disturbance]]
kind = "impact"
start = 2.0
magnitude = 40.0
[expect]
turn_error_deg = 5.0
final_orientation_error_deg = 1.0
"""
    f = tmp_path / "six.toml"
    f.write_text(text)
    sc = load_scenario(f)
    assert sc.control == ControlSpec(ds="task", composition="scaled", wrench="full")
    d = sc.as_dict()
    assert d["control"] == {"ds": "task", "composition": "scaled", "wrench": "full"}
    assert d["guidance"][0]["turn_deg"] == [0.0, 0.0, 30.0] and d["disturbance"][0]["torque"] is True
    trial = draw_trial(sc, 3, TASKS)
    assert trial.has_torques and len(trial.torque_disturbances) == 1 and len(trial.disturbances) == 1
    assert trial.guidances[0].max_torque == 5.0
    assert abs(trial.guidances[0].turn[2] - 0.5235987755982988) < 1e-15
    json.dumps(trial.as_dict())
    ref = trial.without_faults()
    assert ref.torque_disturbances == () and ref.guidances == trial.guidances


def test_control_adjusts_the_detector_controllers_and_leaves_the_baselines_force_only():
    spec = ControlSpec(ds="null", composition="scaled", wrench="full")
    for name in CONTROLLERS:
        cfg = apply_control(controller_config(name), spec)
        assert cfg.ds == "null"
        if name in ("proposed", "paper", "proposed-learned"):
            assert cfg.wrench == "full" and cfg.composition == "scaled" and cfg.rotation == ROTATION
            assert cfg.as_dict()["wrench"] == "full"
        else:                       # fixed baselines: no h to scale with, no detector for the torque
            assert cfg.wrench == "force" and cfg.composition == "additive"
    with pytest.raises(ConfigError, match="'full' needs a guidance detector"):
        controller_config("impedance").replace(wrench="full")


def test_make_task_builds_one_ds_or_the_null_ds(task_models):
    _, models, _ = task_models
    cfg = controller_config("proposed")
    fixed = make_task(cfg.replace(ds="task"), {"reach-right": models["reach-right"]}, initial="reach-right")
    null = make_task(cfg.replace(ds="null"), {"reach-right": models["reach-right"]}, initial="reach-right")
    assert isinstance(fixed, FixedTask) and fixed.task_names == ("null", "reach-right")
    assert fixed.beliefs.tolist() == [0.0, 1.0]
    x = [0.0, -0.45, 0.3]
    assert fixed.at_point(x) == models["reach-right"].at_point(x)
    assert null.task_names == ("null",) and null.at_point(x) == [0.0, 0.0, 0.0]
    with pytest.raises(ConfigError, match="expected the task among"):
        make_task(cfg.replace(ds="task"), {"retreat": models["retreat"]}, initial="reach-left")


def test_the_shipped_figure_scenarios_say_what_they_reproduce():
    f11, f12, tq = load_scenario("fig11"), load_scenario("fig12"), load_scenario("torque")
    assert f11.control.ds == "null" and f11.expect.velocity_rms_mps == 0.02
    assert [g.start for g in f11.guidance] == [15.0, 30.0]
    assert f12.control == ControlSpec(ds="task", composition="scaled") and f12.task == "reach-right"
    assert f12.expect.handback_step_mps == 0.01 and f12.expect.final_error_m == 0.01
    assert f12.guidance[0].release == 17.0
    assert tq.control.wrench == "full" and any(d.torque for d in tq.disturbance)


def test_the_default_suite_has_the_torque_family():
    torque = [s for s in load_suite("default") if s.family.startswith("torque")]
    assert len(torque) >= 8 and all(s.control.wrench == "full" for s in torque)
    assert {"torque: impacts", "torque: re-orient the tool"} <= {s.family for s in torque}
    assert sum(len([s for s in torque if s.family == f]) > 1 for f in {s.family for s in torque}) >= 2
    for sc in torque:
        draw_trial(sc, 0, TASKS)


def test_commit_let_go_reaches_the_task_fit_gate_and_a_suite_can_set_it(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    from lfd_ds.experiments.controllers import LET_GO_ASSIST, OFFER_TIME
    from lfd_ds.experiments.scenarios import load_scenario as load
    from lfd_ds.interaction.task_fit import TaskFitGate

    script = Path(__file__).resolve().parents[1] / "scenarios" / "suites" / "make_suites.py"
    subprocess.run([sys.executable, str(script), "--control", "commit=let-go", "--out", str(tmp_path)],
                   check=True, capture_output=True)
    suite = load_suite(tmp_path)
    default = {s.name: s for s in load_suite("default")}
    assert len(suite) == len(default)
    for sc in suite:
        assert sc.control.commit == "let-go"
        assert sc.control.wrench == default[sc.name].control.wrench     # other keys kept
    sc = load(tmp_path / "people-offtask-5-cm-from-reach-left.toml")
    cfg = apply_control(controller_config("proposed"), sc.control)
    assert cfg.commit == "let-go" and "let-go" in cfg.description
    tasks = {n: (lambda x: -x) for n in sc.named_tasks}
    gate = make_task(cfg, tasks, initial=sc.task)
    assert isinstance(gate, TaskFitGate) and gate.assist == LET_GO_ASSIST and gate.offer_time is None
    default_gate = make_task(controller_config("proposed"), tasks, initial=sc.task)   # commit = "offer"
    assert (default_gate.assist, default_gate.offer_time) == (LET_GO_ASSIST, OFFER_TIME)
    explained = apply_control(controller_config("proposed"), ControlSpec.from_dict({"commit": "explained"}))
    assert make_task(explained, tasks, initial=sc.task).assist == 1.0          # commit at once
    assert make_task(controller_config("proposed-learned"), tasks, initial=sc.task).assist == LET_GO_ASSIST
    assert apply_control(controller_config("paper"), sc.control).commit == "explained"  # no gate there
    with pytest.raises(ConfigError, match="commit"):
        ControlSpec.from_dict({"commit": "later"})


def test_the_task_fit_keys_reach_the_gate_and_a_suite_can_set_them(tmp_path):
    import math
    import subprocess
    import sys
    from pathlib import Path

    from lfd_ds.interaction.task_fit import TaskFitGate

    script = Path(__file__).resolve().parents[1] / "scenarios" / "suites" / "make_suites.py"
    args = ["--control", "fit_angle=25", "--control", "fit_window=0.25", "--control", "fit_evidence=0.2",
            "--only", "fig13,people-conflicting", "--out", str(tmp_path)]
    out = subprocess.run([sys.executable, str(script), *args], check=True, capture_output=True, text=True)
    assert "2 scenario files" in out.stdout
    suite = {s.name: s for s in load_suite(tmp_path)}
    assert set(suite) == {"fig13", "people-conflicting"}
    sc = suite["people-conflicting"]
    assert sc.control.task_fit == {"fit_angle": 25.0, "window": 0.25, "evidence": 0.2}
    assert sc.as_dict()["control"] == {"ds": "adaptive", "composition": None, "wrench": "force",
                                       "fit_angle": 25.0, "fit_window": 0.25, "fit_evidence": 0.2}
    cfg = apply_control(controller_config("proposed"), sc.control)
    assert cfg.as_dict()["task_fit"] == {"fit_angle": 25.0, "window": 0.25, "evidence": 0.2}
    tasks = {n: (lambda x: -x) for n in sc.named_tasks}
    gate = make_task(cfg, tasks, initial=sc.task)
    assert isinstance(gate, TaskFitGate) and (gate.window, gate.evidence) == (0.25, 0.2)
    assert math.isclose(gate.cos_fit, math.cos(math.radians(25.0)))
    default = make_task(controller_config("proposed"), tasks, initial=sc.task)
    assert math.isclose(default.cos_fit, math.cos(math.radians(20.0)))
    assert (default.window, default.evidence) == (0.5, 0.3)
    ow = apply_control(controller_config("proposed-learned"),
                       ControlSpec.from_dict({"fit_angle": 22.0, "fit_oppose_window": 0.25}))
    assert ow.task_fit_params == {"commit_radius": 0.02, "fit_angle": 22.0, "oppose_window": 0.25}
    assert make_task(ow, tasks, initial=sc.task).oppose_window == 0.25
    offer = apply_control(controller_config("proposed"),
                          ControlSpec.from_dict({"commit": "let-go", "fit_offer_time": 0.5}))
    gate = make_task(offer, tasks, initial=sc.task)
    assert (gate.assist, gate.offer_time) == (0.45, 0.5) and offer.task_fit_params == {"offer_time": 0.5}
    assert make_task(controller_config("proposed"), tasks, initial=sc.task).offer_time == 0.4  # "offer"
    assert make_task(controller_config("proposed-learned"), tasks, initial=sc.task).offer_time == 0.4
    assert make_task(controller_config("proposed"), tasks, initial=sc.task).min_guidance is None  # off
    steps_off = apply_control(controller_config("proposed"), ControlSpec.from_dict({"bias_steps": False}))
    assert steps_off.bias_steps is False and controller_config("proposed").bias_steps is True
    assert apply_control(controller_config("paper"), ControlSpec.from_dict({"bias_steps": False})).bias_steps
    assert make_task(controller_config("proposed"), tasks, initial=sc.task).switch_by_fit      # on by default
    assert make_task(controller_config("proposed-learned"), tasks, initial=sc.task).switch_by_fit
    switch_off = apply_control(controller_config("proposed"), ControlSpec.from_dict({"fit_switch": False}))
    assert switch_off.fit_switch is False and not make_task(switch_off, tasks, initial=sc.task).switch_by_fit
    assert make_task(controller_config("proposed-learned"), tasks, initial=sc.task).commit_radius == 0.02
    assert make_task(controller_config("proposed"), tasks, initial=sc.task).commit_radius is None
    radius = apply_control(controller_config("proposed"), ControlSpec.from_dict({"fit_commit_radius": 0.03}))
    assert make_task(radius, tasks, initial=sc.task).commit_radius == 0.03
    paper = apply_control(controller_config("paper"), ControlSpec.from_dict({"fit_switch": True}))
    assert not paper.fit_switch                                            # the paper's method as published
    bump = apply_control(controller_config("proposed"), ControlSpec.from_dict({"fit_min_guidance": 1.0}))
    assert make_task(bump, tasks, initial=sc.task).min_guidance == 1.0
    learned = make_task(controller_config("proposed-learned"), tasks, initial=sc.task)
    assert math.isclose(learned.cos_fit, math.cos(math.radians(20.0)))      # proposed's gate, whole
    assert (learned.window, learned.evidence, learned.assist) == (0.5, 0.3, 0.45)
    pinned = make_task(recording_controller(), tasks, initial=sc.task)      # the classifier's data
    assert math.isclose(pinned.cos_fit, math.cos(math.radians(25.0))) and pinned.assist == 1.0
    assert "task_fit" not in controller_config("proposed").as_dict()          # earlier rows print as before
    assert apply_control(controller_config("paper"), sc.control).task_fit_params == {}   # no gate there
    with pytest.raises(ConfigError, match="task_fit_params"):
        controller_config("proposed").replace(task_fit_params={"angle": 3})
    bad = subprocess.run([sys.executable, str(script), "--control", "fit_angle=25", "--only", "nope",
                          "--out", str(tmp_path)], capture_output=True, text=True)
    assert bad.returncode != 0
    assert "expected names of the default suite's scenarios, found 'nope'" in bad.stderr
