"""The 6-D wrench option: the detector on force and torque, the orientation DS, the rotational half
of the controller, the twisting person, and a session on the simulated UR5.

The invariants of the issue: h stays in [0, 1], nothing becomes NaN, the orientation returns to
its nominal one after the person lets go; torque impacts are rejected while a twist is detected;
with zero torque the 6-D detector is the force detector bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfd_ds.actors.turning import TurningPerson, TurnParams
from lfd_ds.ds.orientation import OrientationDS, rotation_angle, rotation_vector
from lfd_ds.errors import ConfigError, DataError
from lfd_ds.experiments.controllers import (
    DETECTOR,
    LEARNED_GATE,
    LEARNED_TANK,
    ROTATION,
    apply_control,
    cached_classifier,
    controller_config,
    default_classifier_path,
    make_controller,
)
from lfd_ds.experiments.scenarios import ControlSpec, load_scenario
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.fixed_task import FixedTask
from lfd_ds.interaction.learned_detector import LearnedDetector
from lfd_ds.interaction.learned_wrench import LearnedWrenchDetector
from lfd_ds.interaction.wrench_controller import WrenchComplianceController
from lfd_ds.interaction.wrench_detector import WrenchDetector
from lfd_ds.robots.kinematics import integrate_quaternion

DT = 0.008
TOOL_DOWN = (0.0, 1.0, 0.0, 0.0)


def detector(**kw) -> WrenchDetector:
    d, r = DETECTOR, ROTATION
    return WrenchDetector(d["mass"], d["damping"], r["detector_mass"], r["detector_damping"],
                          tank_size=d["tank_size"], trigger=d["trigger"], dissipation=d["dissipation"], dt=DT,
                          max_force=d["max_force"], max_torque=r["max_torque"],
                          max_acceleration=d["max_acceleration"], max_velocity=d["max_velocity"],
                          max_angular_acceleration=r["detector_max_acceleration"],
                          max_angular_velocity=r["detector_max_velocity"], **kw)


def impact(T: int, period: int, width: int, size: float) -> np.ndarray:
    """A train of rectangular knocks of ``width`` ticks every ``period`` ticks."""
    return np.where((np.arange(T) % period) < width, size, 0.0)


# -- the detector --------------------------------------------------------------------------
def test_zero_torque_is_the_force_detector_bit_for_bit():
    rng = np.random.default_rng(0)
    F = np.concatenate([rng.normal(0, 2, (300, 3)), np.tile([12.0, -5.0, 3.0], (400, 1)),
                        rng.normal(0, 1, (300, 3))])
    ref = GuidanceDetector(dt=DT, dim=3, **DETECTOR).run(F)
    six = detector().run(np.hstack([F, np.zeros_like(F)]))
    assert np.array_equal(six["h"], ref.h) and np.array_equal(six["energy"], ref.energy)


def test_a_twist_is_detected_and_torque_impacts_are_rejected():
    T = 500
    twist = np.zeros((T, 6))
    twist[:, 5] = 6.0                                            # a persistent 6 N m twist
    h = detector().run(twist)["h"]
    assert 0.5 <= 0.008 * np.argmax(h >= 0.5) <= 0.7 and h[-1] == pytest.approx(0.98)
    knocks = np.zeros((T, 6))
    for axis in (3, 4, 5):                                       # 25 N m knocks of 16 ms, 2 per s
        knocks[:, axis] = impact(T, 62, 2, 25.0) * (1 if axis != 4 else -1)
    out = detector().run(knocks)
    assert out["h"].max() == 0.0 and out["energy"].max() < 0.5


@given(st.lists(st.lists(st.one_of(st.floats(-1e6, 1e6), st.just(math.nan), st.just(math.inf)),
                         min_size=6, max_size=6), min_size=1, max_size=60))
def test_h_stays_in_0_1_and_finite_under_any_wrench(rows):
    det = detector()
    for row in rows:
        h = det.step_wrench(row)
        assert 0.0 <= h <= 1.0 and math.isfinite(det.energy) and 0.0 <= det.energy <= 4.0
        assert np.all(np.isfinite(det.torque)) and np.all(np.isfinite(det.virtual_angular_velocity))


def test_detector_refuses_bad_parameters_in_one_line():
    with pytest.raises(ConfigError, match="angular_mass: expected positive values"):
        WrenchDetector(2.0, 2.0, 0.0, 2.0, tank_size=4.0, trigger=2.0, dissipation=2.5, dt=DT)
    with pytest.raises(DataError, match=r"wrench: expected shape \(6,\)"):
        detector().step_wrench([1.0, 2.0, 3.0])


# -- the orientation DS ------------------------------------------------------------------------
@settings(max_examples=30)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3), st.floats(0.05, 3.0))
def test_the_orientation_ds_returns_from_any_orientation(axis, angle):
    """Perfect tracking of w = sat(k log(q* q^-1)): the error angle falls monotonically to 0."""
    a = np.asarray(axis)
    if np.linalg.norm(a) < 1e-3:
        a = np.array([0.0, 0.0, 1.0])
    q = integrate_quaternion(TOOL_DOWN, a / np.linalg.norm(a) * angle)
    ds = OrientationDS(TOOL_DOWN, gain=ROTATION["ds_gain"], max_speed=ROTATION["ds_max_speed"])
    prev = rotation_angle(TOOL_DOWN, q)
    for _ in range(int(15.0 / DT)):             # 3 rad: 4 s at the 0.5 rad/s limit, then e^(-2t/3)
        w = np.array(ds.at_point(q.tolist()))
        assert np.all(np.isfinite(w)) and np.linalg.norm(w) <= ROTATION["ds_max_speed"] + 1e-12
        q = integrate_quaternion(q, w * DT)
        now = rotation_angle(TOOL_DOWN, q)
        assert now <= prev + 1e-12
        prev = now
    assert prev < math.radians(0.5)


def test_rotation_vector_turns_one_orientation_into_the_other():
    q = integrate_quaternion(TOOL_DOWN, [0.1, -0.2, 0.3])
    e = rotation_vector(TOOL_DOWN, q)
    np.testing.assert_allclose(integrate_quaternion(q, e), TOOL_DOWN, atol=1e-12)
    assert rotation_angle(TOOL_DOWN, q) == pytest.approx(np.linalg.norm([0.1, -0.2, 0.3]))


# -- the controller, on a perfectly tracking rotation ---------------------------------------------
def _controller(composition="additive") -> WrenchComplianceController:
    cfg = controller_config("paper").replace(wrench="full", composition=composition)
    return make_controller(cfg, FixedTask(None, None), DT)


def test_the_person_turns_the_tool_and_it_comes_back():
    ctrl = _controller()
    q, x = np.array(TOOL_DOWN), np.array([0.0, -0.4, 0.3])
    angles, hs = [], []
    for k in range(int(16.0 / DT)):
        tau = [0.0, 0.0, 6.0] if k * DT < 3.0 else [0.0, 0.0, 0.0]     # a 6 N m twist for 3 s
        cmd = ctrl.step(x, [0.0, 0.0, 0.0, *tau], np.zeros(3), q)
        assert cmd.shape == (6,) and np.all(np.isfinite(cmd))
        assert np.linalg.norm(cmd[3:]) <= ROTATION["max_angular_speed"] + 1e-12
        q = integrate_quaternion(q, cmd[3:] * DT)
        angles.append(math.degrees(rotation_angle(TOOL_DOWN, q)))
        hs.append(ctrl.h)
    hs, angles = np.array(hs), np.array(angles)
    assert hs.min() >= 0.0 and hs.max() <= 1.0 and hs.max() > 0.9
    assert angles[int(3.0 / DT)] > 25.0                  # turned while h > 0
    assert angles[-1] < 0.5 and hs[-1] == 0.0            # and back along the orientation DS once h is 0
    np.testing.assert_allclose(ctrl.orientation_ds.target, TOOL_DOWN)


def test_a_missing_orientation_holds_the_rotation_and_is_counted():
    ctrl = _controller()
    cmd = ctrl.step([0.0, -0.4, 0.3], np.zeros(6), np.zeros(3), [math.nan, 0.0, 0.0, 1.0])
    assert np.all(cmd == 0.0) and ctrl.faults["orientation"] == 1


# -- the twisting person ------------------------------------------------------------------------
def test_a_turning_person_lets_go_only_once_the_tool_is_turned():
    goal = [0.0, -0.4, 0.3]
    p = TurningPerson(goal, 0.0, turn=[0.0, 0.0, 0.5], release="goal")
    q = np.array(TOOL_DOWN)
    for k in range(int(4.0 / DT)):                       # the robot does not turn: the person keeps on
        p.update(k * DT, goal, [0.0, 0.0, 0.0], q.tolist(), [0.0, 0.0, 0.0])
    assert p.in_contact and np.linalg.norm(p.torque) == pytest.approx(TurnParams().max_torque)
    for k in range(int(4.0 / DT), int(12.0 / DT)):       # now it follows the hand's moment
        p.update(k * DT, goal, [0.0, 0.0, 0.0], q.tolist(), [0.0, 0.0, 0.0])
        q = integrate_quaternion(q, np.asarray(p.torque) / 15.0 * DT)
    assert not p.in_contact and ("on-goal" in [w for _, w in p.events])
    assert math.degrees(p.orientation_error(q)) < TurnParams().tolerance_deg


def test_a_person_told_when_to_let_go_holds_on_past_give_up_after():
    from lfd_ds.actors.person import PersonParams, SimulatedPerson

    p = SimulatedPerson([1.0, 0.0, 0.0], 0.0, params=PersonParams(give_up_after=2.0), release=5.0)
    for k in range(int(6.0 / DT)):
        p.update(k * DT, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert "tired" not in [w for _, w in p.events] and "abrupt" in [w for _, w in p.events]
    assert p.events[[w for _, w in p.events].index("abrupt")][0] == pytest.approx(5.0, abs=DT)


# -- on the simulated UR5 ---------------------------------------------------------------------------
@pytest.mark.sim
def test_the_sim_applies_and_measures_a_moment():
    from lfd_ds.robots.ur5 import UR5Sim

    with UR5Sim(seed=0) as sim:
        sim.reset(position=[0.2, -0.5, 0.2])
        sim.apply_external_force([0.0, 0.0, 0.0, 1.0, -2.0, 3.0])
        for _ in range(60):
            obs = sim.step(np.zeros(3))
    np.testing.assert_allclose(obs.wrench[3:], [1.0, -2.0, 3.0], atol=0.01)
    np.testing.assert_allclose(obs.wrench[:3], 0.0, atol=0.05)        # a pure moment, no force


@pytest.mark.sim
def test_torque_session_meets_its_targets_and_force_mode_ignores_the_twist(task_models):
    from lfd_ds.experiments.session import run_session

    _, models, tasks = task_models
    res = run_session("torque", seed=0, models=models, tasks=tasks)
    m = res.metrics
    assert m.passed, m.failed_targets
    assert m.false_detections == 0 and m.detection_latency_s[0] <= 1.0
    assert res.config.wrench == "full"
    assert np.all((res.h >= 0) & (res.h <= 1))
    for name in res.ROTATIONAL:
        assert np.all(np.isfinite(getattr(res, name))), name
    turned = np.degrees(2 * np.arccos(np.minimum(1.0, np.abs(res.orientation @ res.orientation[0]))))
    assert turned.max() > 30.0 and turned[-1] < 1.0       # turned by the person, then back
    assert m.targets["turn_error_deg"].value[0] <= 5.0
    # the same person, with the controller on the force alone: the twist is ignored
    force = load_scenario("torque").replace(duration=16.0, disturbance=(),
                                            control=ControlSpec(ds="task", wrench="force"))
    f = run_session(force, seed=0, models=models, tasks=tasks, reference=False)
    assert f.config.wrench == "force" and f.angular_velocity_desired is None
    assert f.metrics.detection_status == ["missed"]
    angle = np.degrees(2 * np.arccos(np.minimum(1.0, np.abs(f.orientation @ f.orientation[0]))))
    assert angle.max() < 0.5


def test_the_bias_guard_keeps_the_offset_in_the_sensor_frame_when_the_tool_turns():
    """An F/T offset is fixed in the sensor: after the tool turns 40 degrees, a base-frame
    estimate is off by 2 |b| sin(20 deg); the sensor-frame estimate removes it exactly."""
    from lfd_ds.ds.orientation import rotation_matrix
    from lfd_ds.interaction.admittance import Admittance
    from lfd_ds.interaction.bias import BiasEstimator
    from lfd_ds.interaction.controller import MotionComplianceController
    from lfd_ds.interaction.detector import GuidanceDetector

    dt = 0.008
    b_s = np.array([0.6, -0.2, 0.4])                      # the sensor's offset (N, sensor frame)
    half = math.radians(40.0) / 2.0
    turned = [0.0, 0.0, math.sin(half), math.cos(half)]  # 40 degrees about z

    def used_after_turn(sensor_frame: bool) -> np.ndarray:
        ctl = MotionComplianceController(lambda x: np.zeros(3), GuidanceDetector(dt=dt, dim=3, **DETECTOR),
                                         Admittance(6.0, 60.0, dt, dim=3),
                                         bias=BiasEstimator(3, dt))
        for _ in range(200):                                # zeroing at the nominal orientation
            if sensor_frame:
                ctl.set_sensor_rotation(rotation_matrix([0.0, 0.0, 0.0, 1.0]))
            ctl.step(np.zeros(3), b_s)
        R = np.array(rotation_matrix(turned))
        if sensor_frame:
            ctl.set_sensor_rotation(R)
        ctl.step(np.zeros(3), R @ b_s)                    # the same offset, seen from the turned sensor
        return ctl.force_used

    np.testing.assert_allclose(used_after_turn(True), 0.0, atol=1e-9)
    off = np.linalg.norm(used_after_turn(False))
    assert off > 0.4      # 2 |b_s| sin(20 deg) = 0.51 N on the force, without the sensor frame
    with pytest.raises(DataError, match="3x3"):
        MotionComplianceController(lambda x: np.zeros(3), GuidanceDetector(dt=dt, dim=3, **DETECTOR),
                                   Admittance(6.0, 60.0, dt, dim=3)).set_sensor_rotation([[1.0, 0.0]])


# -- the learned gate on the full wrench ----------------------------------------------------
def learned_wrench():
    def gate():
        clf = cached_classifier(str(default_classifier_path()))
        return LearnedDetector(GuidanceDetector(dt=DT, dim=3, **LEARNED_TANK), clf, **LEARNED_GATE)
    return LearnedWrenchDetector(gate(), detector()), gate()


def test_the_learned_gate_on_the_wrench_sees_a_twist_and_keeps_the_force_gate_bit_for_bit():
    six, alone = learned_wrench()
    twist = np.zeros(6)
    twist[5] = 6.0                                               # a persistent 6 N m twist, no force
    h = []
    for _ in range(250):
        six.set_torque(twist[3:])
        h.append(six.step(twist[:3]))
    assert 0.5 <= DT * np.argmax(np.array(h) >= 0.5) <= 0.7     # the torque tank's delay (above)
    # the force-only gate, as proposed-learned had it before: the twist is never seen
    assert max(alone.step([0.0, 0.0, 0.0]) for _ in range(250)) == 0.0
    # with no torque, h is the force gate's, tick for tick
    six.reset()
    alone.reset()
    rng = np.random.default_rng(1)
    F = np.concatenate([rng.normal(0, 1, (200, 3)), np.tile([0.0, 9.0, 0.0], (300, 1)),
                        rng.normal(0, 1, (200, 3))])
    V = np.concatenate([np.zeros((200, 3)), np.tile([0.0, 0.08, 0.0], (300, 1)), np.zeros((200, 3))])
    got, ref = [], []
    for f, v in zip(F.tolist(), V.tolist(), strict=True):
        six.set_torque([0.0, 0.0, 0.0])
        six.set_motion(v)
        alone.set_motion(v)
        got.append(six.step(f))
        ref.append(alone.step(f))
    assert got == ref and max(ref) > 0.5


@settings(max_examples=30, deadline=None)
@given(st.lists(st.lists(st.one_of(st.floats(-1e6, 1e6), st.just(math.nan), st.just(math.inf)),
                         min_size=6, max_size=6), min_size=1, max_size=40))
def test_the_learned_wrench_gate_keeps_h_in_0_1(rows):
    six, _ = learned_wrench()
    for row in rows:
        six.set_torque(row[3:])
        h = six.step(row[:3])
        assert 0.0 <= h <= 1.0 and h == max(six.force_h, six.torque_h)


def test_proposed_learned_runs_the_full_wrench_and_its_tail_is_the_slower_tank():
    cfg = apply_control(controller_config("proposed-learned"), ControlSpec(ds="task", wrench="full"))
    assert cfg.wrench == "full" and cfg.detector == LEARNED_TANK
    assert cfg.release_detector == DETECTOR           # the torque tank drains slower than the gate's
    assert controller_config("proposed-learned").release_detector == LEARNED_TANK
    ctl = make_controller(cfg, FixedTask(None, None), DT)
    assert isinstance(ctl, WrenchComplianceController)
    assert isinstance(ctl.translation.detector, LearnedWrenchDetector)


def test_the_learned_wrench_gate_refuses_a_malformed_force_in_one_line():
    six, _ = learned_wrench()
    for bad in ([1.0, 2.0], "abc", [[1.0, 2.0, 3.0, 4.0]]):
        with pytest.raises(DataError, match="force: expected"):
            six.step(bad)
    assert six.h == 0.0                                  # nothing was processed
