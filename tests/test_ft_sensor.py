"""Wrist F/T sensing: Newton-Euler compensation, the sensor chain, and PyBullet's reading convention."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfd_ds.errors import ConfigError
from lfd_ds.robots.assets.make_urdf import generate
from lfd_ds.robots.ft_sensor import (
    GRAVITY,
    FTSensorModel,
    SensorChain,
    deadzone,
    external_wrench,
    lowpass_weight,
    period_wrench,
)
from lfd_ds.robots.kinematics import quat_to_matrix
from lfd_ds.robots.ur5 import UR5Sim


def _random_rotation(rng):
    q = rng.standard_normal(4)
    return quat_to_matrix(q / np.linalg.norm(q))


def test_external_wrench_inverts_newton_euler():
    rng = np.random.default_rng(0)
    for _ in range(50):
        m = rng.uniform(0.2, 2.0)
        R = _random_rotation(rng)
        I = R @ np.diag(rng.uniform(1e-4, 1e-2, 3)) @ R.T
        r = rng.uniform(-0.1, 0.1, 3)                    # CoM -> TCP
        F, M = rng.uniform(-30, 30, 3), rng.uniform(-2, 2, 3)   # external wrench at the TCP
        a, w, dw = rng.uniform(-3, 3, 3), rng.uniform(-1, 1, 3), rng.uniform(-5, 5, 3)
        # what the parent must apply for this motion (forward Newton-Euler)
        Fp = m * a - m * GRAVITY - F
        Mp = I @ dw + np.cross(w, I @ w) - np.cross(r, F) - M
        out = external_wrench(Fp, Mp, m, I, r, a, w, dw)
        assert out[:3] == pytest.approx(F, abs=1e-10)
        assert out[3:] == pytest.approx(M, abs=1e-10)


def test_tool_at_rest_compensates_to_zero():
    Fp = np.array([0.0, 0.0, 0.8 * 9.81])       # the flange holds the 0.8 kg tool up
    out = external_wrench(Fp, np.zeros(3), 0.8, np.eye(3) * 1e-3, np.array([0, 0, 0.07]),
                          np.zeros(3), np.zeros(3), np.zeros(3))
    assert out == pytest.approx(np.zeros(6), abs=1e-12)


def test_deadzone_zeroes_below_threshold_and_passes_the_rest_unchanged():
    w = np.array([4.9, -5.1, 12.0, 0.49, -0.51, 0.0])
    assert deadzone(w, 5.0, 0.5) == pytest.approx([0.0, -5.1, 12.0, 0.0, -0.51, 0.0])
    assert deadzone(w, 0.0, 0.0) == pytest.approx(w)


def test_lowpass_weight_reproduces_the_authors_filter():
    tau = FTSensorModel.authors().lowpass_time_constant
    assert lowpass_weight(tau, 0.01) == pytest.approx(0.1)    # beta = 0.1 at the FT 300's 100 Hz
    assert lowpass_weight(0.0, 0.008) == 1.0
    assert 0.0 < lowpass_weight(tau, 0.008) < 0.1


@pytest.mark.parametrize("field", ["force_noise", "torque_deadzone", "lowpass_time_constant"])
@pytest.mark.parametrize("bad", [-1.0, float("nan"), "x"])
def test_sensor_model_validation(field, bad):
    with pytest.raises(ConfigError, match=field):
        FTSensorModel(**{field: bad})


def test_sensor_chain_is_seeded_and_has_the_stated_noise():
    model = FTSensorModel(force_noise=0.1, torque_noise=0.005, force_bias=0.5)
    a = SensorChain(model, 0.008, np.random.default_rng(7))
    b = SensorChain(model, 0.008, np.random.default_rng(7))
    a.reset()
    b.reset()
    xa = np.array([a.corrupt(np.zeros(6)) for _ in range(4000)])
    xb = np.array([b.corrupt(np.zeros(6)) for _ in range(4000)])
    assert np.array_equal(xa, xb)
    assert np.std(xa[:, :3], axis=0) == pytest.approx([0.1] * 3, rel=0.06)
    assert np.std(xa[:, 3:], axis=0) == pytest.approx([0.005] * 3, rel=0.06)
    assert np.mean(xa[:, :3], axis=0) == pytest.approx(a.bias[:3], abs=0.01)
    assert np.any(np.abs(a.bias[:3]) > 0) and np.all(a.bias[3:] == 0)


def test_sensor_chain_lowpass_step_response():
    model = FTSensorModel(lowpass_time_constant=0.1)
    chain = SensorChain(model, 0.01, np.random.default_rng(0))
    chain.reset()
    chain.finish(np.zeros(6), np.eye(3))
    step = np.array([10.0, 0, 0, 0, 0, 0])
    out = [chain.finish(step, np.eye(3))[0] for _ in range(10)]   # 0.1 s = one time constant
    assert out[-1] == pytest.approx(10.0 * (1 - math.exp(-1.0)), rel=1e-9)


def test_deadzone_acts_in_the_sensor_frame():
    chain = SensorChain(FTSensorModel(force_deadzone=5.0), 0.008, np.random.default_rng(0))
    chain.reset()
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])     # sensor frame turned 45 deg about z
    w = np.array([6.0, 0.0, 0.0, 0, 0, 0])              # 4.24 N on each sensor axis
    assert chain.finish(w, R) == pytest.approx(np.zeros(6), abs=1e-12)
    assert chain.finish(w, np.eye(3)) == pytest.approx(w)


@pytest.mark.sim
def test_pybullet_reading_is_parent_on_child_in_com_frame_about_com(tmp_path):
    """On a model whose sensor joint, tool inertial frame and TCP are all rotated and offset,
    the compensation recovers a hand force only under that convention."""

    urdf = tmp_path / "ur5_skew.urdf"
    urdf.write_text(generate(skew=True))
    rng = np.random.default_rng(4)
    with UR5Sim(urdf=urdf) as sim:
        assert not np.allclose(sim._R_tcp_com, np.eye(3))   # the frames really differ
        for _ in range(4):
            sim.reset(np.array([1.33, -1.68, 1.53, -1.42, -1.57, -0.24]) + rng.uniform(-0.4, 0.4, 6))
            F = rng.uniform(-20, 20, 3)
            sim.apply_external_force(F)
            for _ in range(20):
                obs = sim.step([0.0, 0.0, 0.0])
            assert obs.force == pytest.approx(F, abs=0.01)
            assert obs.torque == pytest.approx(np.zeros(3), abs=0.005)   # a pure force at the TCP


def test_period_wrench_uses_the_velocity_change_and_the_mid_orientation():
    rng = np.random.default_rng(5)
    m, I_local = 0.8, np.diag([1.5e-3, 1.5e-3, 3e-4])
    R_mid, R_end = _random_rotation(rng), _random_rotation(rng)
    r = rng.uniform(-0.1, 0.1, 3)
    v0, v1, w0, w1 = (rng.uniform(-0.3, 0.3, 3) for _ in range(4))
    T = 0.008
    reading = rng.uniform(-10, 10, 6)
    got = period_wrench(reading, R_mid, R_end, m, I_local, r, v0, v1, w0, w1, T)
    want = external_wrench(R_mid @ reading[:3], R_mid @ reading[3:], m, R_end @ I_local @ R_end.T, r,
                           (v1 - v0) / T, w1, (w1 - w0) / T)
    assert got == pytest.approx(want, abs=1e-12)
