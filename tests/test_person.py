"""The simulated person (closed loop on a point robot) and the disturbance generators."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfd_ds import ConfigError
from lfd_ds.actors.disturbances import DisturbanceSchedule, ForceMixer, Impact, Vibration
from lfd_ds.actors.person import PersonParams, SimulatedPerson

DT = 0.008
GOAL = np.array([0.2, 0.0, 0.0])


def _run(person, task, T=8.0, damping=60.0, x0=(0.0, 0.0, 0.0)):
    """A point robot ``x' = task(x, t) + F / D`` (an admittance with no lag) guided by ``person``."""
    x = np.array(x0, dtype=float)
    v = np.zeros(3)
    F_log, x_log, t_log, states = [], [], [], []
    for k in range(int(T / DT)):
        t = k * DT
        F = np.array(person.update(t, x.tolist(), v.tolist()))
        v = task(x, t) + F / damping
        x = x + v * DT
        F_log.append(F)
        x_log.append(x.copy())
        t_log.append(t)
        states.append(person.state_name)
    return np.array(t_log), np.array(x_log), np.array(F_log), states


def _toward(goal, speed=0.15, gain=2.0):
    def f(x, t):
        e = goal - x
        v = gain * e
        n = np.linalg.norm(v)
        return v * min(1.0, speed / n) if n > 0 else v
    return f


def _passive(x, t):
    return np.zeros(3)


def _events(person):
    return [w for _, w in person.events]


def test_idle_until_start_then_ramps_up_and_saturates():
    p = SimulatedPerson(GOAL, start_time=1.0, params=PersonParams(max_force=15.0, ramp_up=0.25))
    t, x, F, states = _run(p, _passive, T=3.0, damping=1e4)   # a very stiff robot: the person pushes hard
    norm = np.linalg.norm(F, axis=1)
    assert np.all(norm[t < 1.0 - 1e-9] == 0.0)
    assert p.first_contact == pytest.approx(1.0)
    on = (t >= 1.0) & (t < 1.25)
    assert np.all(np.diff(norm[on]) >= -1e-9)                # the ramp only rises
    assert norm[(t > 1.6)].max() == pytest.approx(15.0, rel=1e-6)
    assert norm.max() <= 15.0 + 1e-9
    # pushes toward the goal
    d = F[t > 1.6] / norm[t > 1.6, None]
    assert np.all(d @ (GOAL / np.linalg.norm(GOAL)) > 0.99)


def test_lets_go_when_the_robot_takes_over_and_is_done_on_the_goal():
    p = SimulatedPerson(GOAL, start_time=0.5)

    def task(x, t):                                          # the robot joins in after 1.5 s
        return _toward(GOAL)(x, t) if t > 1.5 else np.zeros(3)

    t, x, F, states = _run(p, task)
    ev = _events(p)
    assert ev[:4] == ["contact", "takeover", "release", "let-go"]
    t_release = next(tt for tt, w in p.events if w == "release")
    assert 1.5 < t_release < 2.5
    assert "done" in ev and p.succeeded
    assert np.all(np.linalg.norm(F[t > p.last_let_go], axis=1) == 0.0)


def test_a_merely_dragged_robot_is_pushed_all_the_way():
    p = SimulatedPerson(GOAL, start_time=0.0)
    t, x, F, states = _run(p, _passive, T=6.0)
    ev = _events(p)
    assert "takeover" not in ev
    assert "on-goal" in ev                                   # the person did the job itself
    assert np.linalg.norm(x[-1] - GOAL) < 0.03


def test_re_engages_when_the_robot_goes_the_wrong_way():
    elsewhere = np.array([0.0, 0.3, 0.0])
    goal = np.array([0.6, 0.0, 0.0])
    p = SimulatedPerson(goal, start_time=0.0)

    def task(x, t):                       # helps for a while, then heads elsewhere, then to the goal
        if t < 1.5:
            return np.zeros(3)
        if t < 3.0:
            return _toward(goal)(x, t)
        if t < 5.0:
            return _toward(elsewhere)(x, t)
        return _toward(goal)(x, t)

    t, x, F, states = _run(p, task, T=12.0)
    ev = _events(p)
    assert "re-engage" in ev
    t_re = next(tt for tt, w in p.events if w == "re-engage")
    assert 3.0 < t_re < 4.5
    assert p.engagements >= 2
    assert p.succeeded and np.linalg.norm(x[-1] - goal) < 0.03


def test_impatient_person_lets_go_toward_its_via_point():
    via = (0.0, 0.4, 0.0)
    p = SimulatedPerson(GOAL, 0.0, via=[via], impatient=True)
    t, x, F, states = _run(p, _toward(np.array(via)), T=3.0)
    assert "impatient" in _events(p)
    patient = SimulatedPerson(GOAL, 0.0, via=[via], impatient=False)
    _run(patient, _toward(np.array(via)), T=3.0)
    assert "impatient" not in _events(patient) and "takeover" not in _events(patient)


def test_gives_up_after_its_patience():
    p = SimulatedPerson(GOAL, 0.0, params=PersonParams(give_up_after=2.0))
    t, x, F, states = _run(p, lambda x, t: -_toward(GOAL)(x, t), T=4.0, damping=1e4)
    ev = _events(p)
    assert "tired" in ev and "gave-up" in ev and not p.succeeded
    assert np.all(np.linalg.norm(F[t > 2.6], axis=1) == 0.0)


def test_person_is_deterministic_and_resettable():
    p = SimulatedPerson(GOAL, 0.2)
    a = _run(p, _toward(GOAL))[2]
    p.reset()
    b = _run(p, _toward(GOAL))[2]
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("bad", [{"max_force": 0.0}, {"gain": -1.0}, {"takeover_cos": 1.5},
                                 {"max_engagements": 0}, {"ramp_up": math.nan}])
def test_person_parameters_are_checked(bad):
    with pytest.raises(ConfigError):
        PersonParams(**bad)


def test_person_goal_is_checked():
    with pytest.raises(ConfigError, match="goal"):
        SimulatedPerson([0.0, math.nan, 0.0], 0.0)
    with pytest.raises(ConfigError, match="start_time"):
        SimulatedPerson(GOAL, -1.0)


def test_impact_shape_and_impulse():
    imp = Impact(1.0, 0.012, 40.0, (0.0, 3.0, 4.0), rebound=0.5)
    assert imp.direction == pytest.approx((0.0, 0.6, 0.8))
    assert imp.end == pytest.approx(1.024)
    ts = np.arange(0.99, 1.03, 1e-6)
    vals = np.array([imp.value(t) for t in ts])
    assert vals.max() == pytest.approx(40.0, rel=1e-4)
    assert vals.min() == pytest.approx(-20.0, rel=1e-4)
    first = vals[(ts >= 1.0) & (ts < 1.012)].sum() * 1e-6
    assert first == pytest.approx(imp.impulse, rel=1e-3)
    assert imp.impulse == pytest.approx(2 * 40.0 * 0.012 / math.pi)
    assert imp.value(0.999) == 0.0 and imp.value(1.024) == 0.0


def test_vibration_fades_and_amplitude():
    vib = Vibration(2.0, 1.0, (3.0, 0.0, 4.0), 15.0, fade=0.1)
    assert vib.peak == pytest.approx(5.0)
    assert vib.envelope(1.99) == 0.0 and vib.envelope(3.0) == 0.0
    assert vib.envelope(2.05) == pytest.approx(0.5)
    assert vib.envelope(2.5) == 1.0
    sched = DisturbanceSchedule([vib])
    ts = np.arange(2.1, 2.9, 1e-4)
    F = np.array([sched(t) for t in ts])
    assert np.abs(F[:, 0]).max() == pytest.approx(3.0, rel=1e-3)
    assert np.abs(F[:, 1]).max() == 0.0
    assert abs(F[:, 2].mean()) < 0.05                         # zero mean


def test_schedule_sums_items_and_mixer_averages_the_period():
    a = Impact(0.0, 0.01, 10.0, (1, 0, 0))
    b = Impact(0.005, 0.01, 10.0, (0, 1, 0))
    sched = DisturbanceSchedule([b, a])                       # any order
    assert [w[0] for w in sched.windows] == [0.0, 0.005]
    f = sched(0.007)
    assert f[0] == pytest.approx(a.value(0.007)) and f[1] == pytest.approx(b.value(0.007))
    mix = ForceMixer(sched)
    mix.hand = (1.0, 2.0, 3.0)
    ts = [k * 1e-3 for k in range(8)]
    total = [mix(t) for t in ts]
    mean = mix.take_mean_disturbance()
    expect = np.mean([sched(t) for t in ts], axis=0)
    np.testing.assert_allclose(mean, expect)
    np.testing.assert_allclose(np.array(total) - [1.0, 2.0, 3.0], [sched(t) for t in ts])
    assert mix.take_mean_disturbance() == (0.0, 0.0, 0.0)


def test_schedule_equals_the_plain_sum_of_overlapping_items():
    rng = np.random.default_rng(0)
    items = [Vibration(0.5, 3.0, (2.0, 1.0, 0.5), 12.0)]
    items += [Impact(float(s), 0.01, 30.0, tuple(rng.standard_normal(3)), rebound=0.4)
              for s in rng.uniform(0.0, 4.0, 12)]
    sched = DisturbanceSchedule(items)
    for t in np.arange(0.0, 4.5, 7e-4):
        brute = np.zeros(3)
        for it in items:
            if isinstance(it, Impact):
                brute += it.value(t) * np.array(it.direction)
            elif it.start <= t < it.end:
                brute += it.envelope(t) * np.array(it.amplitude) * np.sin(
                    2 * np.pi * it.frequency * (t - it.start) + np.array(it.phase))
        np.testing.assert_allclose(sched(t), brute, atol=1e-12)


@pytest.mark.parametrize("make", [
    lambda: Impact(0.0, 0.0, 10.0, (1, 0, 0)),
    lambda: Impact(0.0, 0.01, -1.0, (1, 0, 0)),
    lambda: Impact(0.0, 0.01, 10.0, (0, 0, 0)),
    lambda: Impact(0.0, 0.01, 10.0, (1, 0, 0), rebound=2.0),
    lambda: Vibration(0.0, 1.0, (1, 1, 1), 0.0),
    lambda: Vibration(0.0, 1.0, (1, 1, 1), 10.0, fade=0.8),
    lambda: DisturbanceSchedule([object()]),
])
def test_disturbances_are_checked(make):
    with pytest.raises(ConfigError):
        make()


# -- profiles and release modes of the scenario files ---------------------------------------------

from lfd_ds.actors.disturbances import ForceNoise, Shove, Wobble  # noqa: E402
from lfd_ds.actors.person import PROFILES, person_params  # noqa: E402


def test_profiles_draw_in_their_ranges_and_fixed_values_stay():
    rng = np.random.default_rng(0)
    for name, spec in PROFILES.items():
        p = person_params(name, rng)
        for field, (_, lo, hi) in spec["ranges"].items():
            assert lo <= getattr(p, field) <= hi, (name, field)
        for field, value in spec["traits"].items():
            assert getattr(p, field) == value
    assert person_params("weak").max_force == 6.0
    assert person_params("weak", np.random.default_rng(1), max_force=5.0).max_force == 5.0
    with pytest.raises(ConfigError, match="profile"):
        person_params("sleepy")


def test_release_modes():
    # "goal": the person never hands over, even to a robot that does the job
    p = SimulatedPerson(GOAL, 0.5, release="goal")
    _run(p, _toward(GOAL), T=6.0)
    assert "takeover" not in _events(p) and "on-goal" in _events(p)
    # a number: an abrupt let-go after that many seconds, for good
    p = SimulatedPerson(GOAL, 0.5, release=0.8)
    t, x, F, _ = _run(p, _passive, T=4.0)
    assert "abrupt" in _events(p) and p.engagements == p.params.max_engagements
    let_go = p.last_let_go
    assert let_go == pytest.approx(0.5 + 0.8 + 0.05, abs=2 * DT)
    assert np.all(np.linalg.norm(F[t > let_go + DT], axis=1) == 0.0)
    with pytest.raises(ConfigError, match="release"):
        SimulatedPerson(GOAL, 0.5, release="whenever")


def test_hesitant_oscillatory_and_conflicting_hands():
    stiff = 1e4
    hes = SimulatedPerson(GOAL, 0.0, params=person_params("hesitant"))
    t, _, F, _ = _run(hes, _passive, T=4.0, damping=stiff)
    n = np.linalg.norm(F, axis=1)
    late = t > 1.0
    assert n[late].min() < 0.4 * n[late].max()                       # it eases off in bursts
    osc = SimulatedPerson(GOAL, 0.0, params=person_params("oscillatory"))
    t, _, F, _ = _run(osc, _passive, T=3.0, damping=stiff)
    spec = np.abs(np.fft.rfft(F[t > 1.0, 0] - F[t > 1.0, 0].mean()))
    freqs = np.fft.rfftfreq(int((t > 1.0).sum()), DT)
    assert freqs[np.argmax(spec)] == pytest.approx(2.5, abs=0.3)     # its push-pull
    con = SimulatedPerson(GOAL, 0.0, params=person_params("conflicting"))
    t, x, F, _ = _run(con, _passive, T=3.0)
    early = (t > 0.3) & (t < 0.7)
    heading = F[early].mean(axis=0)
    assert abs(heading[1]) > abs(heading[0])                         # first 90 degrees off (toward +y)
    assert F[(t > 1.5) & (t < 2.0)].mean(axis=0)[0] > 0              # then toward the goal


def test_shove_wobble_and_noise_forces():
    s = Shove(1.0, 0.2, 40.0, (0.0, 0.0, 1.0))
    assert s(1.1) == pytest.approx((0.0, 0.0, 40.0))
    assert s(0.99) == (0.0, 0.0, 0.0) and s(1.2) == (0.0, 0.0, 0.0)
    ts = np.arange(1.0, 1.2, 1e-4)
    assert sum(s(a)[2] for a in ts) * 1e-4 == pytest.approx(s.impulse, rel=1e-3)
    w = Wobble(0.0, 10.0, (0.0, 8.0, 0.0), 0.5, phase=(0.0, 0.0, 0.0), fade=0.5)
    assert w.kind == "wobble" and w(0.5)[1] == pytest.approx(8.0)
    n = ForceNoise(2.0, 5.0, 3.0, 10.0, seed=4)
    vals = np.array([n(2.0 + k * 1e-3) for k in range(5000)])
    np.testing.assert_allclose(vals.std(axis=0), 3.0, rtol=0.15)
    assert n(1.9) == (0.0, 0.0, 0.0) and n(7.0) == (0.0, 0.0, 0.0)
    again = ForceNoise(2.0, 5.0, 3.0, 10.0, seed=4)
    assert again(3.3) == n(3.3)
    assert DisturbanceSchedule([s, w, n]).windows[0][2] == "wobble"
