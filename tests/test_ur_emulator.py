"""The sim-backed ur_rtde emulator: the wheel's signatures, what it emulates (the stalled-client trap,
the watchdog, the safety stops), and the same URRobot code driving the arm and a whole session."""

from __future__ import annotations

import ast
import importlib
import importlib.util
import inspect
from pathlib import Path

import numpy as np
import pytest

from lfd_ds.errors import RobotError
from lfd_ds.experiments.controllers import controller_config
from lfd_ds.experiments.scenarios import load_scenario
from lfd_ds.experiments.session import candidate_tasks, emulated_robot, run_trial
from lfd_ds.experiments.trial import draw_trial
from lfd_ds.interaction.limits import CommandLimits
from lfd_ds.robots import ur
from lfd_ds.robots.base import RobotStatus
from lfd_ds.robots.check import check_robot
from lfd_ds.robots.rtde_spec import signature_mismatches
from lfd_ds.robots.ur import CONTROL_CALLS, RECEIVE_CALLS, URRobot
from lfd_ds.robots.ur_emulator import EMULATOR_EXTRAS, EmulatedUR, UREmulator

pytestmark = pytest.mark.sim

HAS_RTDE = importlib.util.find_spec("rtde_control") is not None
BOX = ((-0.35, -0.60, 0.10), (0.35, -0.22, 0.42))
LIMITS = CommandLimits(max_speed=0.5, max_acceleration=2.0, workspace=BOX)


def _public(obj) -> set[str]:
    return {n for n in dir(obj) if not n.startswith("_") and callable(getattr(obj, n))}


@pytest.mark.skipif(not HAS_RTDE, reason="ur_rtde is not installed (pip install 'lfd-ds[ur]')")
def test_the_emulator_has_the_wheels_methods_and_signatures():
    control = importlib.import_module("rtde_control").RTDEControlInterface
    receive = importlib.import_module("rtde_receive").RTDEReceiveInterface
    with UREmulator() as emu:
        assert signature_mismatches(emu.control, control) == []
        assert signature_mismatches(emu.receive, receive) == []
        assert _public(emu.control) == set(CONTROL_CALLS) | set(EMULATOR_EXTRAS["control"])
        assert _public(emu.receive) == set(RECEIVE_CALLS) | set(EMULATOR_EXTRAS["receive"])
    assert set(CONTROL_CALLS) <= _public(control) and set(RECEIVE_CALLS) <= _public(receive)


def test_the_signature_check_catches_a_drifted_stand_in():
    class Control:
        def speedL(self, xd, acceleration=0.5, time=0.0):      # the wheel's default is 0.25
            return True

        def speedl(self, xd):                                   # no such method
            return True

    class Real:
        def speedL(self):
            """speedL(self: Real, xd: list[float], acceleration: float = 0.25, time: float = 0.0) -> bool"""

    problems = signature_mismatches(Control(), Real)
    assert len(problems) == 2 and "expected (xd" in problems[0] and "no such method" in problems[1]


def test_urrobot_calls_only_the_declared_interface_methods():
    """Every method URRobot calls on its interfaces is in CONTROL_CALLS / RECEIVE_CALLS (which the
    emulator offers and the wheel has): read from the source."""
    used = {"control": set(), "receive": set()}
    names = {"_c": "control", "c": "control", "control": "control", "_r": "receive", "r": "receive",
             "receive": "receive"}
    for module in (ur, importlib.import_module("lfd_ds.robots.ur_connect")):
        tree = ast.parse(Path(inspect.getfile(module)).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute):
                owner = node.value
                key = owner.attr if isinstance(owner, ast.Attribute) else getattr(owner, "id", None)
                if key in names:
                    used[names[key]].add(node.attr)
    assert used["control"] - {"RTDEControlInterface"} == set(CONTROL_CALLS)
    assert used["receive"] - {"RTDEReceiveInterface"} == set(RECEIVE_CALLS)


def test_the_emulated_ur_keeps_the_robot_contract():
    passed = check_robot(lambda: EmulatedUR(seed=3), steps=5)
    assert passed[-1] == "context manager" and "same seed, same rollout" in passed


def _moved_during_a_stall(watchdog: bool) -> tuple[float, bool]:
    with UREmulator(seed=0) as emu:
        c, r = emu.control, emu.receive
        if watchdog:
            c.setWatchdog(25.0)
        for _ in range(30):                                    # a loop at 125 Hz, 5 cm/s along +x
            t0 = c.initPeriod()
            c.kickWatchdog()
            c.speedL([0.05, 0.0, 0.0, 0.0, 0.0, 0.0], 1.0, 0.0)
            c.waitPeriod(t0)
        x0 = r.getActualTCPPose()[0]
        emu.stall(0.5)                                         # the Python side stalls for 0.5 s
        return r.getActualTCPPose()[0] - x0, c.isProgramRunning()


def test_a_stalled_client_leaves_the_arm_moving_unless_the_watchdog_is_armed():
    moved, running = _moved_during_a_stall(watchdog=False)
    assert moved == pytest.approx(0.025, abs=0.002) and running       # the trap: 0.5 s at 5 cm/s
    moved, running = _moved_during_a_stall(watchdog=True)
    assert moved < 0.003 and not running                             # stopped after 40 ms


def _emulated(**kw) -> EmulatedUR:
    cell = EmulatedUR(seed=0, limits=LIMITS, **kw)
    cell.reset(position=[0.05, -0.45, 0.25])
    return cell


def _protective(cell):
    cell.emulator.control.triggerProtectiveStop()


def _emergency(cell):
    cell.emulator.emergency_stop()


def _network(cell):
    cell.emulator.drop_connection()


def _stall(cell):
    cell.emulator.stall(0.3)


def _wrench(cell):
    cell.emulator.wrench_fault(lambda t, w: np.full(6, np.nan))


#: fault -> (injection, status, whether the arm is at rest when step() returns: speedStop blocks
#: until it is; without a connection or with a stalled client only the robot's watchdog can stop it)
STOPS = {"protective stop": (_protective, RobotStatus.PROTECTIVE_STOP, True),
         "emergency stop": (_emergency, RobotStatus.EMERGENCY_STOP, True),
         "lost connection": (_network, RobotStatus.DISCONNECTED, False),
         "stalled client (watchdog)": (_stall, RobotStatus.FAULT, True),
         "broken F/T sensor": (_wrench, RobotStatus.FAULT, True)}


@pytest.mark.parametrize("name", list(STOPS))
def test_the_emulated_arm_comes_to_rest_on_every_fault(name):
    inject, status, at_once = STOPS[name]
    with _emulated() as cell:
        for _ in range(60):
            obs = cell.step([0.1, 0.0, 0.0])
        assert obs.ok and np.linalg.norm(obs.ee_velocity) > 0.09
        inject(cell)
        for _ in range(20):
            obs = cell.step([0.1, 0.0, 0.0])
            if not obs.ok:
                break
        assert obs.status is status, cell.fault
        emu = cell.emulator
        assert bool(np.linalg.norm(emu.commanded_twist) == 0.0) == at_once
        emu.stall(0.5)                                         # let the robot's time run on
        emu.receive.getTimestamp()
        assert np.linalg.norm(emu.commanded_twist) == 0.0
        assert emu.halt_reason in ("watchdog", "protective stop", "emergency stop", None)
        assert np.linalg.norm(emu.sim.step(np.zeros(3)).ee_velocity) < 0.01
        with pytest.raises(RobotError, match="safety stop"):
            cell.step([0.0, 0.0, 0.0])


def test_a_protective_stop_is_cleared_on_the_pendant_then_reset_uploads_the_script():
    with _emulated() as cell:
        cell.emulator.control.triggerProtectiveStop()
        assert not cell.step([0.0, 0.0, 0.0]).ok
        with pytest.raises(RobotError, match="protective stopped"):
            cell.robot.reset()
        cell.emulator.clear_stops()
        assert cell.robot.reset().ok and cell.emulator.control.isProgramRunning()
        assert cell.step([0.01, 0.0, 0.0]).ok


def test_a_cb3_offset_is_zeroed_and_a_push_reads_true():
    offset = [6.0, -4.0, 3.0, 0.3, -0.2, 0.1]
    emu = UREmulator(seed=0, force_offset=offset)
    with EmulatedUR(emu, limits=LIMITS) as cell:
        obs = cell.reset(position=[0.05, -0.45, 0.25])
        np.testing.assert_allclose(cell.robot.offset, offset, atol=0.05)
        assert np.abs(obs.wrench).max() < 0.05
        cell.apply_external_force([10.0, 0.0, 0.0])
        for _ in range(3):
            obs = cell.step([0.0, 0.0, 0.0])
        np.testing.assert_allclose(obs.force, [10.0, 0.0, 0.0], atol=0.5)


def test_an_e_series_emulator_zeroes_with_zerofsensor():
    emu = UREmulator(seed=0, series="e-series", force_offset=[5.0, 0, 0, 0, 0, 0])
    with EmulatedUR(emu, limits=LIMITS) as cell:
        assert cell.robot.series == "e-series"
        cell.reset()
        raw = emu.receive.getActualTCPForce()
        assert abs(raw[0]) < 0.05                              # the controller's zero, not ours
        assert np.abs(cell.robot.offset).max() < 0.05


def test_reset_moves_slowly_to_a_start_through_the_bounded_loop():
    with UREmulator(seed=0) as emu:
        robot = URRobot("emulator", frequency=emu.frequency, control=emu.control, receive=emu.receive,
                        limits=LIMITS, approach_speed=0.05)
        start = np.array([0.05, -0.45, 0.30])                  # home is (0, -0.45, 0.35)
        speeds = []
        real = emu.sim.step
        emu.sim.step = lambda v: speeds.append(np.linalg.norm(np.asarray(v)[:3])) or real(v)
        obs = robot.reset(position=start)
        emu.sim.step = real
        assert np.linalg.norm(obs.ee_position - start) < 1e-3 and obs.time == 0.0
        assert max(speeds) <= 0.05 + 1e-9
        with pytest.raises(Exception, match="inside the workspace box"):
            robot.reset(position=[0.0, -0.10, 0.30])
        robot.close()


def test_an_emulated_session_meets_the_simulated_sessions_targets(task_models):
    _, models, tasks = task_models
    trial = draw_trial(load_scenario("short"), 0, tasks)
    config = controller_config("proposed")
    used = {n: tasks[n] for n in candidate_tasks(trial, models)}
    res = run_trial(trial, models, tasks, config, seed=0,
                    robot=lambda: emulated_robot(trial, used, config, seed=0))
    m = res.metrics
    assert m.passed, m.failed_targets                          # the same targets as lfd-ds session
    assert m.false_detections == 0 and m.max_deviation_m <= 0.005
    assert m.detection_status == ["detected"] and m.detection_latency_s[0] <= 1.0
    assert m.recognized_at_release == ["reach-left"] and m.goal_error_m[0] <= 0.02
    loop = m.robot_loop
    assert loop["periods"] == len(res.t) and loop["deadline_misses"] == 0
    assert m.to_dict()["robot_loop"] == loop and res.reference.robot_loop is not None


def test_a_session_ends_with_the_robots_reason_when_the_arm_stops_on_its_own(task_models):
    _, models, tasks = task_models
    trial = draw_trial(load_scenario("short"), 0, tasks)
    config = controller_config("proposed")
    used = {n: tasks[n] for n in candidate_tasks(trial, models)}
    cells = []

    def robot():
        cells.append(emulated_robot(trial, used, config, seed=0))
        return cells[-1]

    def progress(t):
        if t >= 2.0:
            cells[-1].emulator.control.triggerProtectiveStop()   # a collision, seen by the controller box

    res = run_trial(trial, models, tasks, config, seed=0, reference=False, robot=robot, progress=progress)
    assert res.stop is not None and "protective stopped" in res.stop["reason"]
    assert 2.0 <= res.stop["t_s"] <= 2.02 and len(res.t) == int(round(res.stop["t_s"] / res.dt))
    assert res.metrics.stop == res.stop and cells[0].robot.closed
