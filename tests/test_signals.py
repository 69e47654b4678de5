"""Force signals (eqs. 11, 43, 46), the perfect-tracking point robot and the closed-loop rollout."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_ds import ConfigError, DataError, FixedAdmittance, LinearDS, NullDS, PointRobot, PolarDS
from lfd_ds.actors.signals import (
    Constant,
    GaussianNoise,
    ImpulseTrain,
    PDHuman,
    Sum,
    VelocityTrackingHuman,
    Window,
    Zero,
    schedule,
    windows_of,
)
from lfd_ds.experiments.rollout import rollout

DT = 1e-3
T = np.arange(12000) * DT


def test_gaussian_noise_is_seeded_random_access_and_has_the_right_statistics():
    a, b = GaussianNoise(6.0, seed=3), GaussianNoise(6.0, seed=3)
    forward = a.sample(T)
    backward = np.array([b(t) for t in T[::-1]])[::-1]
    np.testing.assert_array_equal(forward, backward)  # any evaluation order, same samples
    assert not np.array_equal(forward, GaussianNoise(6.0, seed=4).sample(T))
    n = forward.size
    assert abs(forward.mean()) < 4 * 6.0 / np.sqrt(n)
    assert forward.std() == pytest.approx(6.0, rel=4 / np.sqrt(2 * n))
    # held over each period: two times in the same sample give the same value
    assert np.array_equal(a(0.0105), a(0.0101))
    two = GaussianNoise(1.0, dim=2, seed=0, mean=[5.0, -5.0]).sample(T)
    assert two.shape == (T.size, 2) and two[:, 0].mean() > 4.9 and two[:, 1].mean() < -4.9


def test_impulse_train_of_eq43():
    pulses = ImpulseTrain(10.0, width=0.005, period=0.05, start=9.0, count=10)
    t = np.arange(8500, 10500) * DT
    F = pulses.sample(t)[:, 0]
    assert F.sum() == pytest.approx(10 * 5 * 10.0)  # 10 pulses of 5 samples at 10 N
    on = np.flatnonzero(F > 0)
    assert t[on[0]] == pytest.approx(9.0) and t[on[-1]] == pytest.approx(9.454)
    assert pulses.stop == pytest.approx(9.455)
    endless = ImpulseTrain([1.0, 2.0], width=0.01, period=0.05)
    assert endless.dim == 2 and endless.sample(T)[:, 1].sum() == pytest.approx(2.0 * 10 * len(T) / 50)
    with pytest.raises(ConfigError):
        ImpulseTrain(1.0, width=0.1, period=0.05)


def test_windows_are_half_open_at_floating_sample_times():
    w = Window(Constant(1.0), 3.0, 6.0)
    ts = np.arange(10000) * DT  # 3.0 and 6.0 are not exactly representable as k * 0.001
    active = w.sample(ts)[:, 0] > 0
    assert active.sum() == 3000
    assert ts[active][0] == pytest.approx(3.0) and ts[active][-1] == pytest.approx(5.999)
    with pytest.raises(ConfigError):
        Window(Constant(1.0), 2.0, 1.0)


def test_pd_human_of_eq11_saturates():
    human = PDHuman(1.0, stiffness=20.0, damping=10.0, max_force=10.0)
    assert human(0.0, [0.9], [0.1])[0] == pytest.approx(-20 * (0.9 - 1) - 10 * 0.1)
    assert human(0.0, [0.0], [0.0])[0] == 10.0  # 20 N saturated
    assert human(0.0, [3.0], [0.0])[0] == -10.0
    two = PDHuman([0.5, 0.5], max_force=5.0)
    assert np.linalg.norm(two(0.0, [-1.0, -1.0], [0.0, 0.0])) == pytest.approx(5.0)
    with pytest.raises(DataError, match="robot state"):
        human(0.0)
    with pytest.raises(DataError, match="closed loop"):
        human.sample(T)


def test_velocity_tracking_human_of_eq46():
    f1, _ = PolarDS.pair()
    human = VelocityTrackingHuman(f1, gain=20.0, max_force=2.0)
    x, v = np.array([0.022, 0.0]), np.array([0.0, 0.22])  # moving along f1: no force
    np.testing.assert_allclose(human(0.0, x, v), [0.0, 0.0], atol=1e-12)
    F = human(0.0, x, -v)  # moving against f1: braking force, saturated at 2 N
    assert np.linalg.norm(F) == pytest.approx(2.0) and F[1] > 0


def test_sums_and_schedules():
    s = schedule((0.0, 2.0, Constant(1.0)), (1.0, 3.0, Constant(2.0)), Constant(0.5))
    np.testing.assert_allclose(s.sample([0.5, 1.5, 2.5, 3.5])[:, 0], [1.5, 3.5, 2.5, 0.5])
    assert isinstance(Constant(1.0) + Zero(1), Sum)
    assert len((Constant(1.0) + Zero(1) + Constant(2.0)).signals) == 3
    assert [(a, b) for a, b, _ in windows_of(s)] == [(0.0, 2.0), (1.0, 3.0)]
    assert Constant(1.0).during(1.0, 2.0)(1.5)[0] == 1.0
    with pytest.raises(ConfigError, match="one dimension"):
        Sum(Constant(1.0), Constant([1.0, 2.0]))
    with pytest.raises(ConfigError):
        schedule((1.0, Constant(1.0)))
    assert schedule((3, 6, PDHuman(1.0))).state_dependent


def test_point_robot_tracks_perfectly_and_refuses_bad_commands():
    r = PointRobot([0.0, 1.0], DT)
    for _ in range(1000):
        r.step([1.0, -1.0])
    np.testing.assert_allclose(r.position, [1.0, 0.0], atol=1e-12)
    np.testing.assert_array_equal(r.velocity, [1.0, -1.0])
    assert r.t == pytest.approx(1.0)
    with pytest.raises(DataError, match="finite"):
        r.step([np.nan, 0.0])
    with pytest.raises(DataError, match="shape"):
        r.step([1.0])
    r.reset()
    np.testing.assert_array_equal(r.position, [0.0, 1.0])
    with pytest.raises(ConfigError):
        PointRobot([np.inf], DT)


def test_rollout_closes_the_loop_through_the_force_sensor():
    ctrl = FixedAdmittance(NullDS(1), 1.0, 10.0, DT)
    human = PDHuman(1.0, stiffness=20.0, damping=10.0, max_force=10.0)
    r = rollout(ctrl, PointRobot([0.0], DT), human, 5.0, record={"xa": lambda c: c.admittance_velocity})
    assert r.x.shape == (5000, 1) and r.extra["xa"].shape == (5000, 1)
    assert r.dt == pytest.approx(DT)
    assert r.x[-1, 0] == pytest.approx(1.0, abs=1e-2)  # the human brings the robot to its goal
    np.testing.assert_array_equal(r.x_dot[1:], r.desired_velocity[:-1])  # perfect tracking
    # the force is the human's reaction to the measured state, row by row
    np.testing.assert_allclose(r.force[:, 0], np.clip(-20 * (r.x[:, 0] - 1) - 10 * r.x_dot[:, 0], -10, 10))
    assert np.all(r.h == 1.0)
    ds = LinearDS(-3.0)
    with pytest.raises(DataError, match="force"):
        rollout(FixedAdmittance(ds, 1.0, 10.0, DT), PointRobot([0.0], DT), lambda t, x, v: [0.0, 0.0], 0.01)
