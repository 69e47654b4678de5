"""Kinesthetic demonstrations: guided by hand through the guidance-gated admittance over the null DS,
cued by the grip; in simulation, on the emulated UR backend, and as ``lfd-ds record --kinesthetic``."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from lfd_ds import load_demos
from lfd_ds.actors.teleop import demo_rng, plan_demo
from lfd_ds.cli import main
from lfd_ds.commands import record as record_cmd
from lfd_ds.data.tasks import load_task
from lfd_ds.ds import load_model
from lfd_ds.errors import DataError
from lfd_ds.experiments.kinesthetic import record_guided, record_kinesthetic_demo, session_sensor
from lfd_ds.experiments.training import train_task
from lfd_ds.robots.ur import URRobot
from lfd_ds.robots.ur5 import UR5Sim
from lfd_ds.robots.ur_emulator import UREmulator

pytestmark = pytest.mark.sim


def test_kinesthetic_recordings_train_a_certified_model(tmp_path, capsys):
    """``lfd-ds record --kinesthetic`` then ``lfd-ds train``'s path: the demonstrations end on the
    attractor and the learned DS passes its certificate (a full run records 25 per task)."""
    out = tmp_path / "kdemos"
    assert main(["record", "--kinesthetic", "--task", "reach-left", "--n", "4", "--seed", "0",
                 "--out", str(out), "--quiet"]) == 0
    assert "wrote 4 demonstrations" in capsys.readouterr().out
    demos = load_demos(out / "reach-left.npz")
    task = load_task("reach-left")
    assert demos.source == f"lfd-ds record --kinesthetic --task reach-left --n 4 --seed 0 --out {out}"
    assert demos.extra["method"].startswith("kinesthetic") and demos.rate_hz == 125.0
    assert demos.extra["sensor"]["force_deadzone"] == 0.0 and demos.extra["sensor"]["force_noise"] == 0.5
    for d in demos:
        assert np.linalg.norm(d.end - task.attractor) < 0.01
        assert np.all(d.start >= task.start_low - 0.005) and np.all(d.start <= task.start_high + 0.005)
        assert np.linalg.norm(d.velocities[0]) < 0.005 and np.linalg.norm(d.velocities[-1]) < 0.005
        assert np.max(np.linalg.norm(d.velocities, axis=1)) > 0.08          # it was guided, not teleported
    r = train_task("reach-left", tmp_path / "models", demos_path=out / "reach-left.npz", plot=False)
    assert r.n_demos == 4
    assert load_model(r.model_path).stability_report_.certified              # re-certified on load


def test_the_same_seed_gives_the_same_kinesthetic_demonstration():
    task = load_task("retreat")
    runs = []
    for _ in range(2):
        with UR5Sim(seed=0, workspace=task.workspace, sensor=session_sensor()) as sim:
            runs.append(record_kinesthetic_demo(sim, task, 7, 3)[0])
    assert np.array_equal(runs[0].positions, runs[1].positions)
    assert np.array_equal(runs[0].wrenches, runs[1].wrenches)


class _NumbSensor:
    """A simulated UR5 whose F/T sensor reads nothing (the person still pushes on the tool)."""

    def __init__(self, sim):
        self.sim = sim
        self.dt, self.dim = sim.dt, sim.dim

    def _numb(self, obs):
        return replace(obs, wrench=np.zeros(6))

    def reset(self, **kw):
        return self._numb(self.sim.reset(**kw))

    def step(self, twist):
        return self._numb(self.sim.step(twist))

    def stop(self):
        return self._numb(self.sim.stop())

    def apply_external_force(self, force):
        self.sim.apply_external_force(force)

    def close(self):
        self.sim.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def test_the_persons_force_reaches_the_controller_only_through_the_sensor():
    task = load_task("retreat")
    with UR5Sim(seed=0, workspace=task.workspace, sensor=session_sensor()) as sim:
        robot = _NumbSensor(sim)
        with pytest.raises(DataError, match="no grip detected within 4 s"):
            record_kinesthetic_demo(robot, task, 0, 0, max_time=4.0)
        assert np.linalg.norm(sim.last_applied_force) == 0.0            # the hand was taken off


class _Hand:
    """A hand on the emulated arm: waits until the arm has rested at the start (moved there and zeroed),
    then pushes the tool to the goal with up to 15 N and lets go 4 mm from it."""

    def __init__(self, emulator, start, goal):
        self.e, self.start, self.goal = emulator, np.asarray(start), np.asarray(goal)
        self.rest = None
        self.done = False

    def __call__(self, t):
        x, v = self.e.state.ee_position, self.e.state.ee_velocity
        if self.done:
            return (0.0, 0.0, 0.0)
        if self.rest is None or t - self.rest < 0.8:
            at_rest = np.linalg.norm(x - self.start) < 1e-3 and np.linalg.norm(v) < 1e-3
            self.rest = (self.rest if self.rest is not None else t) if at_rest else None
            return (0.0, 0.0, 0.0)
        e = self.goal - x
        if np.linalg.norm(e) < 4e-3:
            self.done = True
            return (0.0, 0.0, 0.0)
        f = 300.0 * e
        n = float(np.linalg.norm(f))
        return tuple(f * (15.0 / n) if n > 15.0 else f)


def test_kinesthetic_recording_on_an_arm_moves_to_the_start_zeroes_and_follows_the_hand(tmp_path, monkeypatch,
                                                                                      capsys):
    task = load_task("retreat")
    emu = UREmulator(seed=0, sensor=session_sensor(), workspace=task.workspace)
    emu.apply_external_force(_Hand(emu, plan_demo(task, demo_rng(0, 0)).start, task.attractor))
    made = []

    def connect(choice, frequency, limits):
        made.append(URRobot(choice.host, frequency=frequency, control=emu.control, receive=emu.receive,
                            limits=limits))
        return made[-1]

    monkeypatch.setattr(record_cmd, "connect_arm", connect)
    monkeypatch.setattr("builtins.input", lambda prompt="": "yes")
    try:
        assert main(["record", "--kinesthetic", "--robot", "ur:10.0.0.2", "--task", "retreat", "--n", "1",
                     "--out", str(tmp_path), "--quiet"]) == 0
    finally:
        emu.close()
    out = capsys.readouterr().out
    assert "speed         <= 0.25 m/s" in out and "the emergency stop is at hand" in out   # before motion
    d = load_demos(tmp_path / "retreat.npz")
    assert len(d) == 1 and "a person on the real arm" in d.extra["method"]
    assert d.extra["limits"]["max_speed_mps"] == 0.25 and made[0].closed
    info = d.extra["demonstrations"][0]
    assert info["robot_loop"]["deadline_misses"] == 0 and info["grip_s"] > info["start_s"]
    assert np.linalg.norm(d[0].end - task.attractor) < 0.01
    assert np.max(np.linalg.norm(d[0].velocities, axis=1)) <= 0.25 + 1e-6


def test_an_arm_episode_without_a_grip_ends_with_a_clear_error():
    task = load_task("retreat")
    with UREmulator(seed=0, sensor=session_sensor(), workspace=task.workspace) as emu:
        robot = URRobot("arm", frequency=emu.frequency, control=emu.control, receive=emu.receive)
        with pytest.raises(DataError, match="no grip detected within 2 s"):
            record_guided(robot, task, max_time=2.0)
        robot.close()
