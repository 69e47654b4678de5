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


def _gate(initial="a", law="matching", **kwargs):
    return TaskFitGate(TaskAdaptation(_tasks(), initial=initial, gain=100.0, law=law), **kwargs)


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


def _shove(gate, push_s, h_after_s):
    """A 40 N push off every task for ``push_s``, then nothing while h stays up for ``h_after_s``
    and drains; the beliefs and the task velocity at the end."""
    _, x = _drive(gate, [-0.1, -0.1], [-28.0, -28.0], 0.95, push_s)
    out, x = _drive(gate, [0.0, 0.0], [0.0, 0.0], 0.9, h_after_s, x)
    mid = (gate.active_task, out.copy())
    out, _ = _drive(gate, [0.0, 0.0], [0.0, 0.0], 0.0, 0.5, x)
    return mid, gate.active_task, gate.holding, out


@pytest.mark.parametrize("min_guidance, resumes", [(1.0, True), (None, False), (0.0, False)])
def test_a_short_unexplained_shove_returns_the_robot_to_its_task(min_guidance, resumes):
    g = _gate(min_guidance=min_guidance)
    (mid_task, mid_out), end_task, holding, out = _shove(g, 0.4, 2.0)
    if resumes:   # back to a's field at the shove's let-go, h still up; no hold when h drains
        assert mid_task == "a" and mid_out[0] > 0.1
        assert end_task == "a" and not holding and out[0] > 0.1
    else:         # the rule off: passive while h is up, then a hold where the shove left it
        assert mid_task == "null" and np.all(mid_out == 0.0)
        assert end_task == "null" and holding and np.all(out == 0.0)


def test_a_long_unexplained_guidance_still_holds_with_the_bump_rule():
    g = _gate(min_guidance=1.0)
    (mid_task, _), end_task, holding, out = _shove(g, 1.5, 1.0)
    assert mid_task == "null" and end_task == "null" and holding and np.all(out == 0.0)


def test_pushes_while_h_is_up_add_up_to_a_guidance():
    g = _gate(min_guidance=1.0)
    _, x = _drive(g, [-0.1, -0.1], [-28.0, -28.0], 0.95, 0.4)
    _, x = _drive(g, [0.0, 0.0], [0.0, 0.0], 0.9, 0.8, x)   # a bump: back to a
    assert g.active_task == "a"
    _, x = _drive(g, [-0.1, -0.1], [-28.0, -28.0], 0.95, 0.8, x)  # pushed again, h never drained
    assert g.active_task == "null"                          # passive again
    _, x = _drive(g, [0.0, 0.0], [0.0, 0.0], 0.9, 0.5, x)
    _, x = _drive(g, [0.0, 0.0], [0.0, 0.0], 0.0, 0.5, x)
    assert g.holding and g.active_task == "null"            # 1.2 s of pushing in all: a hold


def test_a_person_holding_the_robot_back_against_its_task_closes_the_gate():
    g = _gate(initial="b")
    # the robot moves along b while the person pulls back against b's field
    out, _ = _drive(g, [0.0, 0.1], [0.0, -6.0], 0.9, 1.0)
    assert not g.explained and np.all(out == 0.0)


def test_an_offered_task_is_committed_to_at_the_let_go():
    g = _gate(assist=0.45)
    out, x = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.5)     # rides along b
    assert g.explained and g.offering and not g.committed
    assert g.active_task == "null"                             # the largest belief: still a follower
    np.testing.assert_allclose(g.beliefs, [0.55, 0.0, 0.45])
    full = np.asarray(_tasks()["b"](x))
    np.testing.assert_allclose(out, 0.45 * full, rtol=1e-9)    # b's field, offered at 45 %
    out, x = _drive(g, [0.0, 0.15], [0.0, 0.0], 0.9, 0.5, x)   # lets go, the robot carries on
    assert g.committed and g.active_task == "b"
    np.testing.assert_allclose(out, _tasks()["b"](x - np.array([0.0, 0.15]) * DT), rtol=1e-9)


def test_a_let_go_after_holding_the_offer_back_declines_it():
    def run(**kwargs):
        g = _gate(**kwargs)
        _, x = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.5)    # rides along b ...
        _, x = _drive(g, [0.0, 0.0], [0.0, -1.2], 0.9, 0.6, x)   # ... stops short, holding it back lightly
        _, x = _drive(g, [0.0, 0.0], [0.0, 0.0], 0.9, 0.5, x)  # lets go
        out, x = _drive(g, [0.0, 0.0], [0.0, 0.0], 0.0, 0.5, x)  # h drains
        return g, out
    g, out = run(assist=0.45)
    assert g.holding and g.active_task == "null" and np.all(out == 0.0)
    g, out = run()                                             # committing as soon as b explains it
    assert not g.holding and g.active_task == "b" and out[1] > 0.05


@pytest.mark.parametrize("commit_radius", [None, 0.02])
def test_an_offer_held_back_when_h_drains_is_declined_too(commit_radius):
    g = _gate(assist=0.45, commit_radius=commit_radius)       # far from b's attractor (0, 1)
    _, x = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.5)      # offered b
    _, x = _drive(g, [0.0, 0.0], [0.0, -1.2], 0.9, 0.25, x)   # brakes lightly, not yet a let-go ...
    assert g.offering and not g.committed
    _, x = _drive(g, [0.0, 0.0], [0.0, -1.2], 0.05, DT, x)    # ... when h falls below h_guided
    out, _ = _drive(g, [0.0, 0.0], [0.0, 0.0], 0.0, 0.5, x)
    assert g.holding and g.active_task == "null" and np.all(out == 0.0)


@pytest.mark.parametrize("how", ["h ends", "let-go"])
def test_an_offer_held_back_within_commit_radius_of_its_attractor_is_committed_to(how):
    # Traced under the learned gate (similar-task switches): the person brings the robot to 1-1.5 cm
    # of the task's attractor and eases off; the gate closes on the light hand, and the stiffening
    # robot, still offering 45 % of the field, presses into the resting hand: the force along the
    # field is negative when h ends, and the task was declined (held 1-1.5 cm short, never recognised)
    def run(commit_radius, start):
        g = _gate(assist=0.45, commit_radius=commit_radius)
        _, x = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.0, x=start)   # offered b on the way ...
        assert g.offering
        if how == "h ends":
            _, x = _drive(g, [0.0, 0.0], [0.0, -1.2], 0.9, 0.26, x)    # ... rests, pressed back lightly
            _, x = _drive(g, [0.0, 0.0], [0.0, -1.2], 0.05, DT, x)     # ... when h ends
        else:
            _, x = _drive(g, [0.0, 0.0], [0.0, -1.2], 0.9, 0.4, x)     # ... and lets go while pressed
        out, _ = _drive(g, [0.0, 0.0], [0.0, 0.0], 0.0, 0.3, x)
        return g, out, x
    near = (0.0, 1.0 - 0.015 - 0.15 * 1.0)                          # it rests 15 mm before (0, 1)
    g, out, x = run(None, near)
    assert abs(np.linalg.norm(x - [0.0, 1.0]) - 0.015) < 1e-9
    assert g.holding and g.active_task == "null" and np.all(out == 0.0)   # without the radius: declined
    g, _, _ = run(0.02, near)
    assert g.committed and not g.holding and g.active_task == "b"
    g, out, _ = run(0.02, (0.0, 1.0 - 0.05 - 0.15 * 1.0))              # 5 cm before: declined as before
    assert g.holding and g.active_task == "null" and np.all(out == 0.0)


def test_commit_radius_needs_an_attractor():
    tasks = {"a": lambda x: -np.asarray(x), "b": lambda x: np.array([0.0, 0.2])}   # no attractor
    g = TaskFitGate(TaskAdaptation(tasks, initial="a", gain=100.0, law="matching"), assist=0.45,
                    commit_radius=10.0)
    _, x = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.0)
    _, x = _drive(g, [0.0, 0.0], [0.0, -1.2], 0.9, 0.4, x)
    _drive(g, [0.0, 0.0], [0.0, 0.0], 0.0, 0.3, x)
    assert g.holding and g.active_task == "null"


def test_a_task_that_stops_explaining_is_offered_anew():
    g = _gate(assist=0.45)
    _, x = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.5)
    _, x = _drive(g, [0.0, 0.15], [0.0, 0.0], 0.9, 0.5, x)    # a brief let-go with h still up: commits
    assert g.committed and g.active_task == "b"
    _, x = _drive(g, [0.0, 0.03], [0.0, -5.0], 0.9, 1.0, x)   # grabs it again and pushes b back
    assert not g.explained and g.active_task == "null"
    out, _ = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.0, x)  # then guides along b again
    assert g.offering and not g.committed and g.active_task == "null"
    np.testing.assert_allclose(out[1], 0.45 * 0.2)            # offered, not the full field


def test_an_offer_that_lasts_offer_time_commits_while_the_hand_is_on():
    def run(**kwargs):
        g = _gate(assist=0.45, **kwargs)
        t_commit = t_offer = None
        x = np.zeros(2)
        for k in range(int(round(1.5 / DT))):                  # rides along b, pushing, never lets go
            g.step(x, np.array([0.0, 0.15]), DT, h=0.9, force=np.array([0.0, 5.0]))
            x = x + np.array([0.0, 0.15]) * DT
            if g.offering and t_offer is None:
                t_offer = (k + 1) * DT
            if g.committed and t_commit is None:
                t_commit = (k + 1) * DT
        return g, t_commit, t_offer
    g, t_commit, t_offer = run(offer_time=0.4)
    assert g.committed and g.active_task == "b"
    assert t_offer is not None and abs(t_commit - t_offer - 0.4) <= 2 * DT  # offered 0.4 s, then committed
    g, t_commit, _ = run()                                      # offer_time None: only the let-go commits
    assert g.offering and t_commit is None and g.active_task == "null"


def test_an_offer_held_back_at_offer_time_is_not_committed_to():
    g = _gate(assist=0.45, offer_time=0.4)
    _, x = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 0.5)       # b explains it: offered
    assert g.offering
    _, x = _drive(g, [0.0, 0.15], [0.0, -3.0], 0.9, 0.45, x)  # ... but the hand brakes it when it is due
    assert g.offering and not g.committed and g.active_task == "null"


def test_sensor_noise_after_the_let_go_is_no_evidence_against_the_committed_task():
    # after the let-go h drains for seconds; 2 N of sensor noise per axis then passes the 1 N
    # evidence force, and the slow, noisy motion near the attractor stops fitting the task: the
    # robot became a passive follower 8-12 mm short of the attractor (two held-out 2 N noise runs)
    g = _gate(assist=0.45, offer_time=0.4)
    _, x = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.2)        # committed to b after the offer
    assert g.committed and g.active_task == "b"
    rng = np.random.default_rng(0)
    for _ in range(int(round(1.5 / DT))):                       # let go: noise only, h still 0.9
        v = np.array([0.0, 0.03]) + rng.normal(0.0, 0.02, 2)
        g.step(x, v, DT, h=0.9, force=rng.normal(0.0, 2.0, 2))
    assert g.explained and g.committed and g.active_task == "b"


def test_bad_parameters():
    with pytest.raises(ConfigError):
        TaskFitGate(TaskAdaptation({"a": LinearDS(-1.0)}), fit_angle=95.0)
    with pytest.raises(ConfigError):
        TaskFitGate(TaskAdaptation({"a": LinearDS(-1.0)}), h_guided=0.6, h_passive=0.5)
    with pytest.raises(ConfigError, match="offer_time"):
        TaskFitGate(TaskAdaptation({"a": LinearDS(-1.0)}), assist=0.45, offer_time=-1.0)
    with pytest.raises(ConfigError, match="min_guidance"):
        TaskFitGate(TaskAdaptation({"a": LinearDS(-1.0)}), min_guidance=-0.5)
    with pytest.raises(ConfigError):
        TaskFitGate(object())
    with pytest.raises(ConfigError, match="assist"):
        TaskFitGate(TaskAdaptation({"a": LinearDS(-1.0)}), assist=0.0)
    with pytest.raises(ConfigError, match="commit_radius"):
        TaskFitGate(TaskAdaptation({"a": LinearDS(-1.0)}), commit_radius=-0.01)


def _guide_off_field(gate, angle_deg, seconds, x=(0.0, 0.0)):
    """A person who moves at 0.15 m/s at ``angle_deg`` from task b's field, wherever the robot is
    (pushing 5 N along the motion); returns whether b ever explained the guidance."""
    x = np.array(x, dtype=float)
    c, s = np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))
    ever = False
    for _ in range(int(round(seconds / DT))):
        d = np.array([0.0, 1.0]) - x
        d /= np.linalg.norm(d)
        u = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
        gate.step(x, 0.15 * u, DT, h=0.9, force=5.0 * u)
        ever = ever or (gate.explained and gate.active_task == "b")
        x = x + 0.15 * u * DT
    return ever


def test_a_guidance_22_degrees_off_a_task_does_not_explain_it():
    # the default gate (20 degrees) stays a passive follower; the old 25 degrees committed to b
    assert not _guide_off_field(_gate(), 22.0, 1.5)
    assert _guide_off_field(_gate(fit_angle=25.0), 22.0, 1.5)
    assert _guide_off_field(_gate(), 10.0, 1.5)                  # 10 degrees off: b explains it


def test_a_brief_fit_is_not_evidence():
    # b wins the beliefs after about 0.16 s of guidance along it; 0.24 s more of fit (a person
    # heading for a decoy first) is short of the 0.3 s of evidence, and was enough with 0.2 s
    g = _gate()
    _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 0.4)
    assert not g.explained and g.active_task == "null"
    g = _gate(evidence=0.2)
    _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 0.4)
    assert g.explained and g.active_task == "b"


def test_a_shorter_opposition_average_notices_a_hold_back_sooner():
    def ticks_to_reject(**kwargs):
        g = _gate(**kwargs)
        _, x = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.5)          # b explains the guidance
        assert g.explained
        for k in range(1, 200):                                       # then the hand holds b back
            g.step(x, np.array([0.0, 0.1]), DT, h=0.9, force=np.array([0.0, -6.0]))
            if not g.explained:
                return k
        return None
    same, short = ticks_to_reject(), ticks_to_reject(oppose_window=0.1)
    assert same is not None and short is not None and short < same
    assert ticks_to_reject(oppose_window=0.5) == same                 # the default: the angle's window
    with pytest.raises(ConfigError, match="oppose_window"):
        _gate(oppose_window=-1.0)


def test_detected_law_moves_the_beliefs_only_once_the_guidance_is_detected():
    """``detected_law``: below ``h_passive`` the beliefs move by the adaptation's own law (the same
    beliefs as a gate without it); from the detection on by the given law (other beliefs)."""
    with pytest.raises(ConfigError, match="detected_law"):
        _gate(detected_law="fastest")
    v, f = [0.03, 0.1], [1.0, 3.0]                      # slow, 17 degrees off b, 73 off a
    plain, judged = _gate(), _gate(detected_law="direction")
    _drive(plain, v, f, 0.3, 0.2)
    _drive(judged, v, f, 0.3, 0.2)
    np.testing.assert_array_equal(plain.internal_beliefs, judged.internal_beliefs)
    assert plain.internal_beliefs[1] < 1.0              # h = 0.3 is guided: the beliefs did move
    _drive(plain, v, f, 0.6, 0.1)
    _drive(judged, v, f, 0.6, 0.1)
    assert judged.internal_beliefs[2] > plain.internal_beliefs[2]   # sooner toward b, which fits


def _slow_gate(**kwargs):
    """A gate whose beliefs move slowly (gain 5): a committed robot's beliefs take seconds to
    follow a guidance toward another task, as between two similar tasks."""
    return TaskFitGate(TaskAdaptation(_tasks(), initial="a", gain=5.0, law="matching"), **kwargs)


def test_switch_by_fit_lets_a_task_the_beliefs_have_not_reached_explain_a_detected_guidance():
    """A robot on a is guided along b: after 1 s the slow beliefs still favour a, so a gate
    without ``switch_by_fit`` keeps the robot a passive follower; with it, b's own fit (0 degrees
    for more than 0.3 s) takes the guidance over and b's beliefs are 1."""
    def run(**kwargs):
        g = _slow_gate(**kwargs)
        _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.0)
        return g
    plain, switched = run(), run(switch_by_fit=True)
    assert not plain.explained and plain.active_task == "null"     # a passive follower
    assert plain.internal_beliefs[1] > 0.5                          # the beliefs still favour a
    assert switched.explained and switched.active_task == "b" and switched.committed
    np.testing.assert_allclose(switched.internal_beliefs, [0.0, 0.0, 1.0])
    with pytest.raises(ConfigError, match="switch_by_fit"):
        _gate(switch_by_fit="yes")


def test_switch_by_fit_needs_the_detection_and_leaves_an_explaining_winner_alone():
    g = _slow_gate(switch_by_fit=True)
    _drive(g, [0.0, 0.15], [0.0, 5.0], 0.3, 1.0)               # guided, never detected (h < 0.5)
    assert g.active_task == "a" and g.internal_beliefs[2] < 0.5   # b did not take over
    g = _slow_gate(switch_by_fit=True)
    _drive(g, [0.15, 0.0], [5.0, 0.0], 0.9, 1.0)                # along a, the winner: it explains it
    assert g.explained and g.active_task == "a"


def test_a_declined_offer_clears_every_task_s_evidence():
    """The person holds an offered task back, then keeps a hand on the still robot while h is up
    and the beliefs drift to a third task: with ``switch_by_fit`` the declined task's earlier fit
    must not take the guidance over again (without the clearing it did: a wrong switch on tuning
    seed 3 of ``people-offtask-left-mid-height``)."""
    tasks = {**_tasks(), "c": LinearDS(-2.0 * np.eye(2), attractor=[-1.0, 0.0], max_speed=0.2)}
    g = TaskFitGate(TaskAdaptation(tasks, initial="a", gain=100.0, law="matching"), assist=0.45,
                    switch_by_fit=True)
    _, x = _drive(g, [0.0, 0.15], [0.0, 5.0], 0.9, 1.5)        # rides along b: offered
    assert g.offering and g.adaptation.active_task == "b"
    _, x = _drive(g, [0.0, 0.0], [0.0, -1.2], 0.9, 0.6, x)     # stops short, holding it back lightly
    assert not g.explained                                      # declined
    _, x = _drive(g, [-0.01, 0.0], [-3.0, 0.0], 0.9, 3.5, x)   # hand on, the robot (nearly) still
    assert not g.explained and g.active_task == "null"          # b did not come back ...
    assert g.adaptation.active_task == "c"                      # ... though the beliefs left it
