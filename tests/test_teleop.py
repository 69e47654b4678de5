"""The scripted teleoperator: minimum-jerk planning, tremor, and what it records on the robot."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_ds import load_task
from lfd_ds.actors.teleop import (
    MinimumJerkSpline,
    band_limited_noise,
    demo_rng,
    plan_demo,
    record_demo,
)
from lfd_ds.robots import kinematics as K
from lfd_ds.robots.ft_sensor import FTSensorModel
from lfd_ds.robots.ur5 import UR5Sim


def test_minimum_jerk_without_via_points_is_the_classic_quintic():
    x0, xg = np.array([0.1, -0.4, 0.3]), np.array([-0.2, -0.5, 0.2])
    s = MinimumJerkSpline([x0, xg], [0.0, 2.0])
    t = np.linspace(0, 2, 41)
    tau = t / 2
    expected = x0 + np.outer(10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5, xg - x0)
    assert s.evaluate(t) == pytest.approx(expected, abs=1e-12)
    assert np.max(np.linalg.norm(s.evaluate(t, 1), axis=1)) == pytest.approx(
        1.875 * np.linalg.norm(xg - x0) / 2, rel=1e-3)


def test_minimum_jerk_through_via_points_is_c4_and_at_rest_at_the_ends():
    P = np.array([[0.0, 0, 0], [0.1, 0.05, 0.0], [0.2, -0.02, 0.1], [0.3, 0.0, 0.0]])
    t = np.array([0.0, 0.7, 1.5, 2.4])
    s = MinimumJerkSpline(P, t)
    assert s.evaluate(t) == pytest.approx(P, abs=1e-12)
    for d in (1, 2):
        assert s.evaluate([0.0, 2.4], d) == pytest.approx(np.zeros((2, 3)), abs=1e-10)
    eps = 1e-9
    for tk in t[1:-1]:
        for d in range(5):
            scale = max(1.0, float(np.abs(s.evaluate([tk], d)).max()))
            assert s.evaluate([tk - eps], d) == pytest.approx(s.evaluate([tk + eps], d), abs=1e-5 * scale)
    # and it is the minimum: a C4 perturbation vanishing at the knots only adds jerk
    grid = np.linspace(0, 2.4, 24001)
    jerk = s.evaluate(grid, 3)
    bump = np.sin(np.pi * grid / 0.7) ** 5 * (grid < 0.7)
    perturbed = np.gradient(np.gradient(np.gradient(s.evaluate(grid)[:, 0] + 1e-3 * bump, grid), grid), grid)
    assert np.trapezoid(jerk[:, 0] ** 2, grid) < np.trapezoid(perturbed ** 2, grid)


def test_band_limited_noise_stays_in_band_with_the_stated_rms():
    rng = np.random.default_rng(0)
    x, xd = band_limited_noise(1000, 0.008, (8.0, 12.0), 3e-4, rng)
    assert np.sqrt(np.mean(x ** 2, axis=0)) == pytest.approx([3e-4] * 3, rel=1e-9)
    spec = np.abs(np.fft.rfft(x, axis=0)) ** 2
    f = np.fft.rfftfreq(1000, 0.008)
    inside = (f >= 7.0) & (f <= 13.0)   # a finite window leaks a little past the band edges
    assert spec[inside].sum() / spec.sum() > 0.95
    fd = np.gradient(x, 0.008, axis=0)
    assert np.corrcoef(fd[5:-5, 0], xd[5:-5, 0])[0, 1] > 0.99


def test_plans_are_seeded_per_demonstration_and_respect_the_task():
    task = load_task("reach-left")
    a, b = plan_demo(task, demo_rng(3, 7)), plan_demo(task, demo_rng(3, 7))
    assert np.array_equal(a.start, b.start) and np.array_equal(a.via_points, b.via_points)
    assert a.peak_speed == b.peak_speed and a.tremor_seed == b.tremor_seed
    c = plan_demo(task, demo_rng(3, 8))
    assert not np.array_equal(a.start, c.start)
    spec = task.teleop
    counts = set()
    for i in range(40):
        p = plan_demo(task, demo_rng(0, i))
        assert np.all(p.start >= task.start_low) and np.all(p.start <= task.start_high)
        assert np.linalg.norm(p.start - task.attractor) >= spec.min_distance
        assert spec.peak_speed[0] <= p.peak_speed <= spec.peak_speed[1]
        counts.add(len(p.via_points))
        path = p.path.evaluate(np.linspace(0, p.duration, 400))
        assert np.all(path >= task.workspace_low) and np.all(path <= task.workspace_high)
        assert path[-1] == pytest.approx(task.attractor)
        vmax = np.max(np.linalg.norm(p.path.evaluate(np.linspace(0, p.duration, 2001), 1), axis=1))
        assert vmax == pytest.approx(p.peak_speed, rel=0.01) or p.duration == 1.0
    assert counts == set(range(spec.via_points[0], spec.via_points[1] + 1))


@pytest.mark.sim
def test_a_demonstration_is_what_the_robot_did_and_ends_at_rest_on_the_attractor():
    task = load_task("retreat")
    with UR5Sim(workspace=task.workspace, sensor=FTSensorModel.authors()) as sim:
        demo, info = record_demo(sim, task, seed=0, index=1)
        tool = sim.tool_transform
    assert demo.times == pytest.approx(np.arange(demo.n_samples) * 0.008)
    assert np.linalg.norm(demo.end - task.attractor) < 1e-3
    assert np.linalg.norm(demo.velocities[-1]) < 1e-3
    assert np.linalg.norm(demo.start - np.array(info["start"])) < 1e-6
    # the recorded positions are the robot's: forward kinematics of the recorded joints
    fk = K.forward_kinematics(demo.extras["joint_positions"], tool)[:, :3, 3]
    assert np.abs(fk - demo.positions).max() < 1e-6
    # velocities are the robot's too (consistent with the positions)
    fd = np.gradient(demo.positions, demo.times, axis=0)
    assert np.sqrt(np.mean((fd - demo.velocities) ** 2)) < 0.01
    # tremor: velocity content in 8-12 Hz beyond what the smooth plan has
    f = np.fft.rfftfreq(demo.n_samples, 0.008)
    spec = np.abs(np.fft.rfft(demo.velocities - demo.velocities.mean(0), axis=0)) ** 2
    assert spec[(f > 8) & (f < 12)].sum() > 10 * spec[(f > 20) & (f < 24)].sum()
    # the wrench channel is the sensor chain's output: nobody touched the tool
    assert demo.wrenches.shape == (demo.n_samples, 6) and np.abs(demo.wrenches).max() < 1e-9
    assert np.allclose(np.abs(demo.orientations @ task.orientation), 1.0, atol=1e-4)  # tool held down


@pytest.mark.sim
def test_demonstration_i_depends_only_on_seed_and_i():
    task = load_task("reach-right")
    with UR5Sim(workspace=task.workspace) as sim:
        first = [record_demo(sim, task, seed=2, index=i)[0] for i in range(2)]
    with UR5Sim(workspace=task.workspace) as sim:
        alone = record_demo(sim, task, seed=2, index=1)[0]
    assert np.array_equal(first[1].positions, alone.positions)
    assert np.array_equal(first[1].extras["joint_positions"], alone.extras["joint_positions"])
    assert not np.array_equal(first[0].start, alone.start)
