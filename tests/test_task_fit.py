"""The task-fit gate: beliefs move only under guidance, proactive only when a task explains the
guidance, and a hold after an unexplained one."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_ds.ds.analytic import LinearDS
from lfd_ds.errors import ConfigError
from lfd_ds.interaction.adaptation import TaskAdaptation
from lfd_ds.interaction.task_fit import TaskFitGate

DT = 0.008


def _tasks():
    return {"a": LinearDS(-2.0 * np.eye(2), attractor=[1.0, 0.0], max_speed=0.2),
            "b": LinearDS(-2.0 * np.eye(2), attractor=[0.0, 1.0], max_speed=0.2)}


def _gate(initial="a", law="matching"):
    return TaskFitGate(TaskAdaptation(_tasks(), initial=initial, gain=100.0, law=law))


def _drive(gate, velocity, force, h, seconds, x=(0.0, 0.0)):
    x = np.array(x, dtype=float)
    out = None
    for _ in range(int(round(seconds / DT))):
        out = gate.step(x, np.asarray(velocity, float), DT, h=h, force=np.asarray(force, float))
        x = x + np.asarray(velocity, float) * DT
    return out, x


def test_beliefs_do_not_move_without_guidance():
    g = _gate()
    _drive(g, [0.0, 0.15], [0.0, 0.0], 0.0, 2.0)           # moving along b, nobody guiding
    assert g.active_task == "a" and g.internal_beliefs[1] == 1.0
    ungated = TaskAdaptation(_tasks(), initial="a", gain=100.0, law="matching")
    x = np.zeros(2)
    for _ in range(250):
        ungated.step(x, np.array([0.0, 0.15]), DT)
        x = x + np.array([0.0, 0.15]) * DT
    assert ungated.active_task == "b"                       # without the gate it would have switched


def test_a_guidance_along_a_task_makes_it_proactive():
    g = _gate()
    out, _ = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.5)
    assert g.explained and g.gate_open and g.active_task == "b"
    assert out[1] > 0.1                                     # b's velocity, added in full


def test_an_unexplained_guidance_is_passive_and_then_holds():
    g = _gate()
    v = [-0.1, -0.1]                                        # away from both attractors
    out, x = _drive(g, v, [-5.0, -5.0], 0.9, 1.5)
    assert not g.explained and not g.gate_open and np.all(out == 0.0)
    assert g.active_task == "null"                          # the effective beliefs: passive follower
    out, x = _drive(g, [0.0, 0.0], [0.0, 0.0], 0.0, 1.0, x)  # let go
    assert g.holding and g.active_task == "null" and np.all(out == 0.0)
    out, _ = _drive(g, [0.0, 0.0], [0.0, 0.0], 0.0, 3.0, x)  # and it stays there
    assert g.holding and np.all(out == 0.0)
    out, _ = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.5, x)  # until a new guidance shows a task
    assert not g.holding and g.active_task == "b" and out[1] > 0.1


def test_a_bump_that_only_nudges_h_does_not_make_the_robot_hold():
    g = _gate()
    _drive(g, [-0.1, -0.1], [-20.0, -20.0], 0.3, 0.1)      # h never reaches 0.5
    _drive(g, [0.0, 0.0], [0.0, 0.0], 0.0, 0.5)
    assert not g.holding and g.active_task == "a"


def test_a_person_holding_the_robot_back_against_its_task_closes_the_gate():
    g = _gate(initial="b")
    # the robot moves along b while the person pulls back against b's field
    out, _ = _drive(g, [0.0, 0.1], [0.0, -6.0], 0.9, 1.0)
    assert not g.explained and np.all(out == 0.0)


def test_bad_parameters():
    with pytest.raises(ConfigError):
        TaskFitGate(TaskAdaptation({"a": LinearDS(-1.0)}), fit_angle=95.0)
    with pytest.raises(ConfigError):
        TaskFitGate(TaskAdaptation({"a": LinearDS(-1.0)}), h_guided=0.6, h_passive=0.5)
    with pytest.raises(ConfigError):
        TaskFitGate(object())
