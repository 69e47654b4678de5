"""Task files: the shipped tasks, and validation errors that name the file, the key and the problem."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_ds import load_task, load_tasks
from lfd_ds.errors import ConfigError
from lfd_ds.robots.reach import check_reachable

GOOD = """\
description = "test task"
attractor = [-0.22, -0.52, 0.18]

[start]
low = [-0.05, -0.42, 0.26]
high = [0.30, -0.25, 0.40]

[workspace]
low = [-0.35, -0.60, 0.10]
high = [0.35, -0.22, 0.42]

[teleop]
peak_speed = [0.15, 0.30]
via_points = [0, 2]
"""


def write(tmp_path, text, name="my-task"):
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


SESSION_TASKS = {"retreat", "reach-left", "reach-right"}
SWITCH_TASKS = {"reach-front-low", "reach-far-left", "reach-front-high"}


def test_the_shipped_tasks_load_and_fit_the_session():
    tasks = load_tasks()
    assert set(tasks) == SESSION_TASKS | SWITCH_TASKS
    att = {n: t.attractor for n, t in tasks.items()}
    for a, b in [("retreat", "reach-left"), ("reach-left", "reach-right"), ("retreat", "reach-right")]:
        assert 0.3 <= np.linalg.norm(att[a] - att[b]) <= 0.5        # far enough apart to tell apart
    assert att["reach-left"][0] < 0 < att["reach-right"][0]          # left is -x, seen from the person
    assert att["retreat"][2] > att["reach-left"][2] + 0.1            # retreat parks the tool up
    assert att["retreat"][1] > att["reach-left"][1] + 0.1            # ... and back toward the robot
    for t in tasks.values():                                         # one shared workspace
        assert np.array_equal(t.workspace_low, tasks["retreat"].workspace_low)
        assert np.array_equal(t.workspace_high, tasks["retreat"].workspace_high)
        check_reachable(t)


def test_the_switch_tasks_are_30_to_60_degrees_from_reach_left_at_the_switch_start():
    start = np.array([0.05, -0.30, 0.38])
    tasks = load_tasks()
    d = tasks["reach-left"].attractor - start
    angles = {}
    for name in SWITCH_TASKS:
        e = tasks[name].attractor - start
        angles[name] = np.degrees(np.arccos(d @ e / np.linalg.norm(d) / np.linalg.norm(e)))
        lo, hi = tasks[name].start_region
        assert np.all(start >= lo) and np.all(start <= hi)           # demonstrations start there
    assert 28 <= min(angles.values()) and max(angles.values()) <= 62


def test_load_by_name_and_by_path_agree(tmp_path):
    a = load_task("reach-left")
    b = load_task(a.path)
    assert np.array_equal(a.attractor, b.attractor) and a.teleop == b.teleop
    t = load_task(write(tmp_path, GOOD))
    assert t.name == "my-task" and t.teleop.via_points == (0, 2)
    assert t.teleop.rest == pytest.approx(0.2)   # default


def test_unknown_task_lists_the_known_ones():
    with pytest.raises(ConfigError, match=r"reach-left.*no such task"):
        load_task("reach-up")


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="expected an existing file"):
        load_task(tmp_path / "nope.toml")


@pytest.mark.parametrize("edit, key, found", [
    (('attractor = [-0.22, -0.52, 0.18]', 'attractor = [-0.22, -0.52]'), "attractor", "[-0.22, -0.52]"),
    (('attractor = [-0.22, -0.52, 0.18]', 'attractor = [-0.22, "a", 0.18]'), "attractor", "'a'"),
    (('attractor = [-0.22, -0.52, 0.18]', 'attractor = [-0.22, -0.52, 0.9]'), "attractor",
     "inside the workspace"),
    (('attractor = [-0.22, -0.52, 0.18]', 'attractor = [0.0, -0.25, 0.11]\nattractors = 1'), "attractors",
     "one of"),
    (('low = [-0.05, -0.42, 0.26]', 'low = [0.5, -0.42, 0.26]'), "start", "low < high"),
    (('low = [-0.05, -0.42, 0.26]', 'low = [-0.5, -0.42, 0.26]'), "start", "inside the workspace"),
    (('[workspace]\nlow = [-0.35, -0.60, 0.10]\nhigh = [0.35, -0.22, 0.42]\n', ''), "workspace", "missing"),
    (('[workspace]', '[workspace_box]'), "workspace_box", "one of"),
    (('peak_speed = [0.15, 0.30]', 'peak_speed = [0.3, 0.15]'), "teleop.peak_speed", "min <= max"),
    (('peak_speed = [0.15, 0.30]', 'peak_speed = [0.0, 0.15]'), "teleop.peak_speed", "0 < min"),
    (('via_points = [0, 2]', 'via_points = [0, 1.5]'), "teleop.via_points", "two integers"),
    (('via_points = [0, 2]', 'via_fraction = [0.0, 0.5]'), "teleop.via_fraction", "strictly between"),
    (('via_points = [0, 2]', 'speed = 3'), "teleop.speed", "one of"),
    (('via_points = [0, 2]', 'min_distance = 5.0'), "teleop.min_distance", "farthest corner"),
    (('description = "test task"', 'description = "t"\nframe = "world"'), "frame", "ur5_base"),
    (('description = "test task"', 'name = "other"'), "name", "stem"),
])
def test_validation_errors_name_file_key_expectation_and_finding(tmp_path, edit, key, found):
    path = write(tmp_path, GOOD.replace(*edit))
    with pytest.raises(ConfigError) as exc:
        load_task(path)
    msg = str(exc.value)
    assert str(path) in msg and f"key {key!r}" in msg and "expected" in msg and found in msg, msg


def test_unreachable_attractor_is_refused(tmp_path):
    text = GOOD.replace("high = [0.35, -0.22, 0.42]", "high = [0.35, -0.22, 1.5]").replace(
        "attractor = [-0.22, -0.52, 0.18]", "attractor = [-0.22, -0.52, 1.2]")
    task = load_task(write(tmp_path, text))           # the schema is fine: a robot question
    with pytest.raises(ConfigError, match="reach") as exc:
        check_reachable(task)
    assert "key 'attractor'" in str(exc.value) and str(task.path) in str(exc.value)


def test_toml_syntax_error(tmp_path):
    with pytest.raises(ConfigError, match="valid TOML"):
        load_task(write(tmp_path, "attractor = [0, 0"))
