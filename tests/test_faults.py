"""Sensor and robot faults: seeded, applied to what the controller sees, and removable."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfd_ds.errors import ConfigError, DataError
from lfd_ds.robots import FaultyRobot, PointRobot, SensorFaults, check_robot


def _readings(faults: SensorFaults, n: int = 2000, dt: float = 0.008) -> np.ndarray:
    inject = faults.injector()
    return np.array([inject(np.zeros(6), k * dt) for k in range(n)])


def test_bias_and_drift_add_to_the_force_only():
    w = _readings(SensorFaults(bias=(1.0, -2.0, 3.0), drift=(0.1, 0.0, 0.0)), n=126)
    np.testing.assert_allclose(w[0, :3], [1.0, -2.0, 3.0])
    np.testing.assert_allclose(w[125, 0], 1.0 + 0.1 * 125 * 0.008)
    assert np.all(w[:, 3:] == 0.0)


def test_an_offset_step_appears_at_its_time_and_bad_times_are_refused():
    w = _readings(SensorFaults(step=(0.0, -5.0, 0.0), step_time=0.4), n=100)
    assert np.all(w[:50, :3] == 0.0)                                  # t < 0.4 s
    np.testing.assert_allclose(w[50:, :3], np.tile([0.0, -5.0, 0.0], (50, 1)))
    assert SensorFaults(step=(1.0, 0.0, 0.0)).any and not SensorFaults(step_time=3.0).any
    for bad in (-1.0, math.inf, True, "2"):
        with pytest.raises(ConfigError, match="SensorFaults.step_time: expected a time >= 0"):
            SensorFaults(step=(1.0, 0.0, 0.0), step_time=bad)


def test_rates_of_spikes_nan_and_dropouts_are_what_was_asked():
    w = _readings(SensorFaults(spike_rate=0.05, spike_magnitude=280.0, nan_rate=0.02, seed=3), n=20000)
    spikes = np.nanmax(np.abs(w[:, :3]), axis=1) > 0
    assert 0.04 < spikes.mean() < 0.06
    sizes = np.nanmax(np.abs(w[spikes, :3]), axis=1)
    assert sizes.min() >= 70.0 - 1e-9 and sizes.max() <= 280.0
    assert 0.015 < np.isnan(w[:, :3]).any(axis=1).mean() < 0.025
    drop = SensorFaults(dropout_rate=0.5, bias=(0, 0, 0), drift=(1.0, 0, 0), seed=1)
    d = _readings(drop, n=2000)
    assert 0.45 < np.mean(d[1:, 0] == d[:-1, 0]) < 0.55  # the previous sample repeats


def test_the_same_seed_gives_the_same_faults():
    f = SensorFaults(spike_rate=0.1, nan_rate=0.1, dropout_rate=0.1, seed=7)
    np.testing.assert_array_equal(_readings(f), _readings(f))
    assert not np.array_equal(
        _readings(f),
        _readings(SensorFaults(spike_rate=0.1, nan_rate=0.1, dropout_rate=0.1, seed=8)),
        equal_nan=True,
    )


def test_faulty_robot_delays_and_lags_the_commands():
    dt = 0.008
    robot = FaultyRobot(PointRobot([0.0], dt), command_delay=3 * dt)
    robot.reset()
    v = [robot.step([1.0]).ee_velocity[0] for _ in range(6)]
    assert v == [0.0, 0.0, 0.0, 1.0, 1.0, 1.0]
    lag = FaultyRobot(PointRobot([0.0], dt), velocity_lag=0.05)
    lag.reset()
    v = np.array([lag.step([1.0]).ee_velocity[0] for _ in range(200)])
    k = int(round(0.05 / dt))
    assert v[k - 1] == pytest.approx(1 - math.exp(-1.0), abs=0.03)  # one time constant: 63 %
    assert v[-1] == pytest.approx(1.0, abs=1e-6)
    with pytest.raises(DataError):
        lag.step([math.nan])  # refused at once, not after the delay


def test_faulty_robot_keeps_the_contract_and_corrupts_the_wrench():
    check_robot(lambda: FaultyRobot(PointRobot([0.0, 0.0, 0.0], 0.008), SensorFaults(seed=1)))
    robot = FaultyRobot(PointRobot([0.0, 0.0, 0.0], 0.008), SensorFaults(bias=(5.0, 0.0, 0.0)))
    robot.reset()
    robot.apply_external_force([1.0, 0.0, 0.0])
    assert robot.step([0.0, 0.0, 0.0]).wrench[0] == pytest.approx(6.0)


@pytest.mark.parametrize("kw", [{"nan_rate": 2.0}, {"bias": (1.0, 2.0)}, {"spike_magnitude": -1.0}])
def test_bad_faults_are_refused(kw):
    with pytest.raises(ConfigError):
        SensorFaults(**kw)
    with pytest.raises(ConfigError):
        FaultyRobot(PointRobot([0.0], 0.01), command_delay=-1.0)
