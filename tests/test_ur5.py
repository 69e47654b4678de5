"""The simulated UR5: force sensing, twist tracking, stiffness, limits, determinism, lifecycle."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from lfd_ds.cli import main
from lfd_ds.commands import bench_sim as bench
from lfd_ds.errors import ConfigError, DataError, LfdDsError
from lfd_ds.robots import ur5
from lfd_ds.robots.ft_sensor import FTSensorModel
from lfd_ds.robots.kinematics import rotation_error
from lfd_ds.robots.ur5 import UR5Sim

pytestmark = pytest.mark.sim


@pytest.fixture
def sim():
    s = UR5Sim(seed=0)
    yield s
    s.close()


def smooth_twist(t: float) -> np.ndarray:
    """Human-like hand motion: sums of slow sinusoids, |v| up to about 0.2 m/s, zero mean."""
    return np.array([0.15 * np.sin(2 * np.pi * 0.5 * t) + 0.03 * np.sin(2 * np.pi * 1.3 * t),
                     0.10 * np.sin(2 * np.pi * 0.3 * t),
                     0.08 * np.sin(2 * np.pi * 0.7 * t + 0.5)])


def test_known_force_is_recovered_within_0_1_n_holding_still(sim):
    rng = np.random.default_rng(1)
    for _ in range(3):
        sim.reset()
        F = rng.uniform(-25, 25, 3)
        sim.apply_external_force(F)
        errors = []
        for _ in range(40):
            obs = sim.step([0.0, 0.0, 0.0])
            errors.append(np.abs(obs.force - F).max())
        assert max(errors) < 0.1, max(errors)
        assert np.abs(obs.torque).max() < 0.01          # the force acts at the TCP: no moment there


def test_known_force_is_recovered_within_1_n_while_moving(sim):
    sim.reset()
    F0 = np.array([12.0, -8.0, 15.0])
    sim.apply_external_force(lambda t: F0 * np.cos(1.7 * t) + np.array([0.0, 5.0, 0.0]))
    errors = []
    for k in range(500):  # 4 s
        obs = sim.step(smooth_twist(k * sim.control_dt))
        errors.append(np.abs(obs.force - sim.last_applied_force).max())
    assert np.linalg.norm(obs.ee_velocity) > 0.01       # it really moved
    assert max(errors) < 1.0, max(errors)


def test_without_the_tool_compensation_the_weight_would_show(sim):
    """Guards the test above: the raw reading is off by the tool's weight."""
    import pybullet as p

    obs = sim.reset()
    for _ in range(5):
        obs = sim.step([0.0, 0.0, 0.0])
    raw = np.array(p.getJointState(sim._rid, sim._ft_joint, physicsClientId=sim._cid)[2][:3])
    assert np.linalg.norm(raw) == pytest.approx(sim.tool_mass * 9.81, rel=1e-3)
    assert np.abs(obs.force).max() < 1e-3


def test_a_5_ms_pulse_inside_a_control_period_is_averaged_correctly(sim):
    sim.reset()
    t_on = 10 * sim.control_dt + 0.002                  # 2 ms into the 11th period, lasting 5 ms
    pulse = np.array([40.0, 0.0, -20.0])
    sim.apply_external_force(lambda t: pulse if t_on - 1e-9 <= t < t_on + 0.005 - 1e-9 else (0.0, 0.0, 0.0))
    forces = [sim.step([0.0, 0.0, 0.0]).force for _ in range(14)]
    assert forces[10] == pytest.approx(pulse * 5 / 8, abs=0.1)   # 5 of the 8 physics steps
    assert np.abs(forces[9]).max() < 0.1 and np.abs(forces[12]).max() < 0.1


def test_commanded_twists_are_tracked(sim):
    """Stated accuracy: RMS < 1 mm/s and max < 2 mm/s against the held command, orientation held
    within 1 mrad, for human-like twists at 125 Hz control / 1 kHz physics."""
    obs0 = sim.reset()
    errors, angle = [], []
    for k in range(625):  # 5 s
        v = smooth_twist(k * sim.control_dt)
        obs = sim.step(v)
        errors.append(np.linalg.norm(obs.ee_velocity - v))
        angle.append(np.linalg.norm(rotation_error(obs0.ee_orientation, obs.ee_orientation)))
    e = np.array(errors[2:])
    assert np.sqrt(np.mean(e ** 2)) < 1e-3 and e.max() < 2e-3, (np.sqrt(np.mean(e ** 2)), e.max())
    assert max(angle) < 1e-3


def test_position_feedback_holds_the_pose_against_impacts():
    devs = {}
    for fb in (True, False):
        with UR5Sim(position_feedback=fb) as s:
            x0 = s.reset().ee_position
            s.apply_external_force(lambda t: np.array([60.0, 0.0, -40.0]) if 0.2 <= t < 0.22 else np.zeros(3))
            dev = []
            for _ in range(250):
                obs = s.step([0.0, 0.0, 0.0])
                dev.append(np.linalg.norm(obs.ee_position - x0))
            devs[fb] = (max(dev), dev[-1])
    assert devs[True][0] < 1e-3          # stiff: under 1 mm during a 72 N, 20 ms impact
    assert devs[True][1] < 1e-5          # and back on the reference
    assert devs[False][1] > devs[True][1]


def test_reference_tracking_removes_drift_over_a_long_motion():
    final = {}
    for fb in (True, False):
        with UR5Sim(position_feedback=fb) as s:
            x = s.reset().ee_position.copy()
            for k in range(750):
                v = smooth_twist(k * s.control_dt)
                x += v * s.control_dt           # where the commands say the TCP should be
                obs = s.step(v)
            final[fb] = np.linalg.norm(obs.ee_position - x)
    assert final[True] < 1e-3
    assert final[True] < final[False]


def test_same_seed_same_rollout_and_other_seeds_differ():
    def rollout(seed):
        with UR5Sim(seed=seed, sensor=FTSensorModel(force_noise=0.2, torque_noise=0.01, force_bias=0.3)) as s:
            s.reset()
            s.apply_external_force([4.0, -2.0, 1.0])
            out = [np.concatenate([o.joint_positions, o.ee_velocity, o.wrench])
                   for o in (s.step(smooth_twist(k * s.control_dt)) for k in range(100))]
        return np.array(out)

    a, b, c = rollout(3), rollout(3), rollout(4)
    assert np.array_equal(a, b)
    assert not np.array_equal(a[:, -6:], c[:, -6:])
    assert np.array_equal(a[:, :6], c[:, :6])   # noise does not touch the physics


def test_reset_restarts_the_same_rollout(sim):
    def run():
        sim.reset()
        sim.apply_external_force([0.0, 3.0, 0.0])
        return np.array([sim.step(smooth_twist(k * sim.control_dt)).joint_positions for k in range(60)])

    a = run()
    for _ in range(100):
        sim.step([0.1, 0.0, 0.05])
    assert np.array_equal(a, run())


def test_close_twice_is_fine_and_a_closed_sim_refuses_to_step():
    with UR5Sim() as s:
        s.step([0.0, 0.0, 0.0])
    assert s.closed
    s.close()
    s.close()
    with pytest.raises(LfdDsError, match="closed"):
        s.step([0.0, 0.0, 0.0])


@pytest.mark.parametrize("bad", [[np.nan, 0.0, 0.0], [0.0, np.inf, 0.0], [1.0, 2.0], "fast"])
def test_bad_twist_raises_and_nothing_moves(sim, bad):
    sim.reset()
    sim.step([0.05, 0.0, 0.0])
    t, q = sim.time, sim._q_list
    with pytest.raises(DataError, match="twist"):
        sim.step(bad)
    assert sim.time == t and sim._q_list == q


def test_bad_force_raises(sim):
    with pytest.raises(DataError, match="force"):
        sim.apply_external_force([np.nan, 0.0, 0.0])
    sim.apply_external_force(lambda t: (np.inf, 0.0, 0.0))
    with pytest.raises(DataError, match="finite"):
        sim.step([0.0, 0.0, 0.0])


def test_workspace_box_stops_outward_motion():
    lo, hi = np.array([-0.5, -0.8, 0.1]), np.array([0.05, -0.2, 0.6])
    with UR5Sim(workspace=(lo, hi)) as s:
        s.reset()                                   # TCP at x = 0
        for _ in range(250):
            obs = s.step([0.1, 0.0, 0.0])
        assert hi[0] - 0.001 <= obs.ee_position[0] <= hi[0] + 0.002   # stopped at the wall
        for _ in range(50):
            obs = s.step([-0.1, 0.0, 0.0])            # inward is allowed
        assert obs.ee_position[0] < hi[0] - 0.03


def test_joint_velocity_limits_scale_the_whole_command():
    with UR5Sim(max_linear_speed=10.0, position_feedback=False) as s:
        s.reset()
        v = np.array([0.0, -3.0, 0.0])
        obs = s.step([0.0, 0.0, 0.0])
        for _ in range(3):
            J = s._jacobian(list(obs.joint_positions))     # the controller's Jacobian for this tick
            obs = s.step(v)
            qd = s.last_joint_velocity_command
            assert np.max(np.abs(qd) / s.joint_velocity_limits) == pytest.approx(1.0)   # at the limit
            assert np.max(np.abs(obs.joint_velocities) / s.joint_velocity_limits) <= 1.0 + 1e-3
            twist = J @ qd
            assert np.linalg.norm(twist[:3]) < 3.0
            assert twist[:3] / np.linalg.norm(twist[:3]) == pytest.approx(v / 3.0, abs=0.01)


def test_sensor_deadzone_hides_small_forces():
    with UR5Sim(sensor=FTSensorModel(force_deadzone=5.0, torque_deadzone=0.5)) as s:
        s.reset()
        s.apply_external_force([0.0, 0.0, 3.0])
        assert np.all(s.step([0.0, 0.0, 0.0]).force == 0.0)
        s.apply_external_force([0.0, 0.0, 8.0])
        assert s.step([0.0, 0.0, 0.0]).force == pytest.approx([0.0, 0.0, 8.0], abs=0.01)


def test_observation_contents(sim):
    obs = sim.reset()
    assert obs.time == 0.0
    assert obs.ee_position == pytest.approx([0.0, -0.45, 0.35], abs=1e-5)
    assert sim.ee_position() == pytest.approx(obs.ee_position)
    assert abs(abs(obs.ee_orientation @ np.array([0.0, 1.0, 0.0, 0.0])) - 1.0) < 1e-6   # tool down
    assert obs.wrench.shape == (6,) and obs.joint_positions.shape == (6,)
    obs = sim.step([0.0, 0.0, 0.0])
    assert obs.time == pytest.approx(sim.control_dt)
    assert obs.min_singular_value > 0.1


def test_set_joint_positions_and_inverse_kinematics(sim):
    q = sim.inverse_kinematics([0.2, -0.5, 0.25])
    obs = sim.set_joint_positions(q)
    assert obs.ee_position == pytest.approx([0.2, -0.5, 0.25], abs=1e-6)
    for _ in range(20):
        obs = sim.step([0.0, 0.0, 0.0])
    assert obs.ee_position == pytest.approx([0.2, -0.5, 0.25], abs=1e-4)


def test_render_gives_an_rgb_picture_headless(sim):
    sim.reset()
    sim.add_marker([0.2, -0.5, 0.25])
    img = sim.render(width=160, height=120)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 10     # robot, floor and background


def test_gui_without_display_falls_back_to_headless(monkeypatch):
    monkeypatch.setattr(ur5, "_has_display", lambda: False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with ur5.UR5Sim(gui=True) as s:
            assert not s.gui and not s.realtime
    assert any("headless" in str(w.message) for w in caught)


@pytest.mark.parametrize("kw", [dict(physics_hz=1000.0, control_hz=300.0), dict(control_hz=0.0),
                                dict(position_gain=-1.0), dict(workspace=([0, 0, 0], [0, 1, 1])),
                                dict(sensor="noisy"), dict(urdf="/no/such.urdf")])
def test_bad_parameters_are_config_errors(kw):
    with pytest.raises(ConfigError):
        UR5Sim(**kw)


def test_bench_sim_prints_its_figures(capsys):
    assert main(["bench", "sim", "--seconds", "0.2", "--repeat", "1", "--no-accuracy"]) == 0
    out = capsys.readouterr().out
    assert "real-time factor (wall clock): median" in out and "controller per tick (us): median" in out
    assert "FK of the URDF" not in out


def test_bench_accuracy_figures_meet_the_targets():
    pos, rot = bench.fk_error(n=20)
    assert pos < 1e-6 and rot < 1e-5
    tr = bench.tracking_errors()
    assert tr["rms"] < 1e-3 and tr["max"] < 2e-3 and tr["angle_max"] < 1e-3
