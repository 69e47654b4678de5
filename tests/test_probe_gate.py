"""The probing gate: a contact is followed only when its force answers a small motion; h_eff stays in
[0, h]; a force that ignores the motion (a cable, a shove, an offset) is rejected, a hand is not;
a rejected contact does not reopen on what the tank kept of it; the scenario key reaches it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfd_ds import ConfigError
from lfd_ds.experiments.controllers import DETECTOR, apply_control, controller_config, make_detector
from lfd_ds.experiments.scenarios import ControlSpec
from lfd_ds.interaction.admittance import Admittance
from lfd_ds.interaction.bias import BiasEstimator
from lfd_ds.interaction.controller import MotionComplianceController
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.probe_gate import PROBE_GATE, ProbeGate, lock_in_answer, probe_axis

DT = 1.0 / 125.0


def _tank():
    return GuidanceDetector(dt=DT, dim=3, **DETECTOR)


def _normal(sig, vel, dt=DT, f=3.0):
    n = len(sig)
    tau = np.arange(n) * dt
    r = np.stack([np.sin(2 * np.pi * f * tau), np.cos(2 * np.pi * f * tau), np.ones(n), tau,
                  np.zeros(n) + 1e-3 * np.arange(n) ** 0.5], axis=1)
    return r.T @ r, r.T @ sig, r.T @ vel


def test_the_lock_in_answer_is_the_damping_and_ignores_lag_springs_and_time_only_forces():
    tau = np.arange(63) * DT
    w = 2 * np.pi * 3.0
    v = 0.03 * np.sin(w * (tau - 0.03))                       # the robot tracks 30 ms late
    R, bf, bv = _normal(-40.0 * v + 5.0 + 2.0 * tau, v)       # a 40 N s/m hand on a ramp
    assert lock_in_answer(R, bf, bv, 1e-3) == pytest.approx(40.0, rel=1e-6)
    x = -0.03 / w * np.cos(w * (tau - 0.03))                  # position of that motion
    R, bf, bv = _normal(-500.0 * x, v)                        # a spring: answers in quadrature
    assert abs(lock_in_answer(R, bf, bv, 1e-3)) < 0.5
    R, bf, bv = _normal(10.0 * np.sin(2 * np.pi * 0.3 * tau), v)   # a slow wobble ignores the motion
    # (its curvature leaks a little)
    assert abs(lock_in_answer(R, bf, bv, 1e-3)) < 0.5 * PROBE_GATE["threshold"]
    R, bf, bv = _normal(5.0 + 0 * tau, 0 * tau)               # the robot did not move: no verdict
    assert lock_in_answer(R, bf, bv, 1e-3) is None


def test_the_probe_axis_is_orthogonal_to_the_push_and_horizontal_when_it_can_be():
    for push in ([1.0, 0.0, 0.0], [0.3, -0.8, 0.2], [0.0, 0.1, -1.0]):
        a = probe_axis(push)
        assert abs(np.dot(a, push)) < 1e-12 and math.isclose(np.linalg.norm(a), 1.0)
    assert probe_axis([0.3, -0.8, 0.2])[2] == 0.0


def _run(source, gate=True, seconds=4.0, inner=None, det=None, **kw):
    """A point robot that moves as commanded (the probe included), pushed by ``source(t, v)``
    (``det``: a gate built by the caller)."""
    det = det or (ProbeGate(inner or _tank(), **kw) if gate else _tank())
    adm = Admittance(6.0, 60.0, DT, dim=3)
    ctrl = MotionComplianceController(lambda x: np.zeros(3), det, adm, max_speed=0.5)
    x, v = np.zeros(3), np.zeros(3)
    hs, gs, probe = [], [], []
    for k in range(int(seconds / DT)):
        f = source(k * DT, v)
        v = ctrl.step(x, f, v)
        x = x + DT * v
        hs.append(ctrl.h)
        gs.append(det.g if gate else 1.0)
        probe.append(list(det.probe_velocity) if gate else [0.0] * 3)
    return np.array(hs), np.array(gs), np.array(probe), det


def _hand(max_force=6.0, gain=120.0):
    want = np.array([0.0, 0.15, 0.0])

    def force(t, v):
        if t < 0.5:
            return np.zeros(3)
        f = gain * (want - v)
        n = np.linalg.norm(f)
        return f * min(1.0, max_force / n) if n > 0 else f
    return force


def _cable(t, v):
    # a 10 N cable at 0.3 Hz: its force ignores the motion
    if t <= 0.2:
        return np.zeros(3)
    return np.array([0.0, 10.0, 0.0]) * max(0.0, math.sin(2 * math.pi * 0.3 * (t - 0.2)))


def test_a_weak_hand_answers_and_is_followed():
    h, g, probe, det = _run(_hand())
    assert det.answers and det.answers[0][1] >= PROBE_GATE["threshold"]
    assert h.max() > 0.5 and g[-1] > 0.99                     # detected, the gate open
    assert np.abs(probe).max() <= PROBE_GATE["amplitude"] + 1e-12


def test_a_cable_that_ignores_the_motion_is_rejected_and_without_the_gate_it_is_followed():
    h, g, _, det = _run(_cable, seconds=3.0)
    assert det.answers and all(b is None or b < PROBE_GATE["threshold"] for _, b in det.answers)
    assert h.max() < 0.05                                     # never compliant
    h_off, *_ = _run(_cable, gate=False, seconds=3.0)
    assert h_off.max() > 0.5                                  # the tank alone follows the cable


class _DoubtingGate:
    """An inner gate that never lets anything through (a learned gate whose window left its support),
    over a real tank."""

    def __init__(self):
        self._tank = _tank()
        self.dim, self.dt = 3, DT

    def reset(self):
        self._tank.reset()

    def _step_list(self, f):
        self._tank._step_list(f)
        return 0.0

    h = 0.0
    tank_h = property(lambda self: self._tank.h)
    energy = property(lambda self: self._tank.energy)
    _f = property(lambda self: self._tank._f)


def test_a_hands_answer_outranks_the_inner_gates_doubt():
    h, _, _, det = _run(_hand(), inner=_DoubtingGate())
    assert det.state == "accepted" and h.max() > 0.5                 # followed on the tank's h
    h_off, _, _, det_off = _run(_hand(), inner=_DoubtingGate(), trust_answer=False)
    assert det_off.state == "accepted" and h_off.max() == 0.0        # the inner gate's no stands


def test_a_rejected_contact_does_not_reopen_on_what_the_tank_kept():
    def shove(t, v):
        return np.array([0.0, 40.0, 0.0]) if 0.5 <= t < 0.9 else np.zeros(3)
    h, g, _, det = _run(shove, seconds=4.0)
    assert h.max() <= PROBE_GATE["rearm_h"]                   # reopened only once the tank let go
    # with the rule off (reopen whatever the tank holds) the lingering h comes through
    h_off, *_ = _run(shove, seconds=4.0, rearm_h=0.999)
    assert h_off.max() > 0.5


def _offset_step(max_probes, seconds=12.0, hand=None, steps=False):
    """A still robot with the bias guard; a 5 N offset appears at 1 s and stays; ``hand(t, v)``
    adds a person's force. ``steps``: the guard's own step rule on; off (default), the load is one
    the probe must judge, as a load that builds up over more than a tick (a cable's pull) is."""
    det = ProbeGate(_tank(), max_probes=max_probes)
    bias = BiasEstimator(3, DT) if steps else BiasEstimator(3, DT, step_time=None)
    ctrl = MotionComplianceController(lambda x: np.zeros(3), det, Admittance(6.0, 60.0, DT, dim=3),
                                      max_speed=0.5, bias=bias)
    x, v = np.zeros(3), np.zeros(3)
    path, hs = [], []
    for k in range(int(seconds / DT)):
        f = np.array([0.0, 5.0, 0.0]) if k * DT >= 1.0 else np.zeros(3)
        if hand is not None:
            f = f + hand(k * DT, v)
        v = ctrl.step(x, f, v)
        x = x + DT * v
        path.append(x.copy())
        hs.append(ctrl.h)
    return det, ctrl, np.array(path), np.array(hs)


def test_a_steady_load_is_probed_at_most_max_probes_times_then_becomes_bias():
    det, ctrl, path, h = _offset_step(PROBE_GATE["max_probes"])
    assert len(det.answers) == PROBE_GATE["max_probes"] == 2
    assert ctrl.bias_estimate[1] == pytest.approx(5.0, abs=0.2)        # absorbed into the estimate
    assert det.state == "idle" and det.g > 0.99                        # the contact is over
    assert h.max() <= PROBE_GATE["rearm_h"]                            # never compliant
    assert np.abs(path).max() < 3.3e-3 and np.abs(path[-1]).max() < 5e-4  # 3.2 mm swings, back home
    # with no limit the same offset is probed every 1.5 s for as long as it lasts, and stays
    det_off, ctrl_off, path_off, _ = _offset_step(None)
    assert len(det_off.answers) >= 5 and abs(ctrl_off.bias_estimate[1]) < 0.2
    assert np.abs(np.diff(path_off[-400:], axis=0)).max() > 0.0        # still moving at the end


def test_an_offset_step_between_two_samples_needs_no_probe():
    det, ctrl, path, h = _offset_step(PROBE_GATE["max_probes"], seconds=3.0, steps=True)
    assert ctrl.bias_estimate[1] == pytest.approx(5.0, abs=0.05)       # absorbed 0.1 s after it came
    # the probe that started before the verdict runs to its end; none after it
    assert len(det.answers) == 1 and det.state == "idle" and h.max() <= PROBE_GATE["rearm_h"]
    assert np.abs(path).max() < 3.3e-3 and np.abs(path[-1]).max() < 5e-4
    det_off, ctrl_off, _, _ = _offset_step(PROBE_GATE["max_probes"], seconds=3.0)
    assert abs(ctrl_off.bias_estimate[1]) < 0.2      # the rule off: still judged by the probes at 3 s


def test_a_person_after_an_absorbed_offset_is_probed_without_waiting_for_the_tank():
    # the offset is absorbed by about 5 s, the tank still drains until about 7.4 s
    hand = _hand(max_force=8.0)
    _, _, path, h = _offset_step(PROBE_GATE["max_probes"], seconds=7.0,
                                 hand=lambda t, v: hand(t - 5.0, v) if t >= 5.0 else np.zeros(3))
    k = int(round(5.0 / DT))
    assert h[:k].max() <= PROBE_GATE["rearm_h"]                         # the offset: no compliance
    assert h[k:].max() > 0.5 and path[-1][1] > 0.02                     # the person: followed


def test_a_probe_leaves_the_tool_where_it_found_it():
    # no task pulls the tool back (holding): every probe must return it by itself
    det, _, path, _ = _offset_step(None, seconds=8.0)
    ends = [int(round(t / DT)) for t, _ in det.answers]
    assert len(ends) >= 3 and all(np.abs(path[k]).max() < 2.5e-4 for k in ends)


def test_a_hand_that_lets_go_before_the_verdict_is_not_followed_by_a_full_tank():
    hand = _hand(max_force=15.0)

    def push(t, v):  # a firm 0.3 s push that ends before the verdict at the first whole period
        return hand(t, v) if t < 0.8 else np.zeros(3)

    def longer(t, v):  # a firm 0.6 s push that ends before the 0.67 s verdict of the whole window
        return hand(t, v) if t < 1.1 else np.zeros(3)
    for source, kw in ((push, {}), (longer, {"early_factor": None})):
        h, _, _, det = _run(source, seconds=3.0, **kw)
        assert det.answers and det.answers[0][1] >= PROBE_GATE["threshold"]   # it did answer...
        assert det.state != "accepted" and h.max() <= PROBE_GATE["rearm_h"]   # ... but is gone: no gate
    # the same push held on is followed
    h_on, _, _, det_on = _run(hand, seconds=3.0)
    assert det_on.state == "accepted" and h_on.max() > 0.5


def test_a_probe_cut_short_by_the_end_of_its_contact_still_comes_home_and_stops():
    def tap(t, v):  # an impact: 16 ms of 20 N, gone for good before any verdict
        return np.array([20.0, 0.0, 0.0]) if 0.5 <= t < 0.516 else np.zeros(3)
    h, _, probe, det = _run(tap, seconds=3.0, rearm=0.3)             # over after 0.3 s of quiet
    assert not det.answers and det.state == "idle"                   # no verdict: the contact ended
    assert np.abs(probe[-50:]).max() == 0.0                           # the probe stopped...
    # ... at the end of its period, where its displacement is zero (a point robot, no task)
    x = np.cumsum(probe, axis=0) * DT
    assert np.abs(x[-1]).max() < 1e-9 and np.abs(x).max() > 1e-3


def _noisy(source, sigma=2.0, seed=4):
    rng = np.random.default_rng(seed)
    return lambda t, v: source(t, v) + rng.normal(0.0, sigma, 3)


def test_a_noisy_sensor_starts_no_probe_on_its_noise_and_a_hand_on_it_is_still_followed():
    # 2 N of white noise per axis: the smoothed force exceeds a fixed 1.5 N onset every few
    # seconds, so probes run on nobody and, rejected twice, keep the contact open for good (the
    # smoothed noise rarely stays below 0.75 N for 0.6 s): a person who comes later is absorbed
    quiet = _noisy(lambda t, v: np.zeros(3))
    _, _, probe, det = _run(quiet, seconds=10.0)
    assert not det.answers and np.abs(probe).max() == 0.0 and det.state == "idle"
    assert 0.4 < det.noise < 0.8 and det.onset > PROBE_GATE["onset_force"]   # 2 N -> 0.57 N smoothed
    _, _, probe_off, det_off = _run(quiet, seconds=10.0, noise_onset=None, noise_off=None)
    assert len(det_off.answers) >= 1 and np.abs(probe_off).max() > 0.0
    hand = _hand(max_force=8.0)
    later = _noisy(lambda t, v: hand(t - 6.0, v) if t >= 6.0 else np.zeros(3))
    h, _, _, det = _run(later, seconds=9.0)
    assert det.state == "accepted" and h[int(6.0 / DT):].max() > 0.5
    h_off, _, _, det_off = _run(later, seconds=9.0, noise_onset=None, noise_off=None)
    assert det_off.state != "accepted" and h_off.max() <= PROBE_GATE["rearm_h"]   # the person is lost
    # a quiet sensor keeps the fixed forces (the nominal 0.5 N noise: 0.14 N smoothed)
    _, _, _, det_nominal = _run(_noisy(lambda t, v: np.zeros(3), sigma=0.5), seconds=3.0)
    assert det_nominal.onset == PROBE_GATE["onset_force"]


def _fuzz(det, seed, ticks, every, bad):
    """Fuzzed forces (0.5-50 N, a non-finite ``bad`` component every ``every`` ticks) and motions:
    yields the gate and its h after each tick."""
    rng = np.random.default_rng(seed)
    for k in range(ticks):
        f = rng.normal(0.0, rng.choice([0.5, 5.0, 50.0]), 3).tolist()
        if k % every == 0:
            f[k % 3] = bad
        det.set_motion(rng.normal(0.0, 0.05, 3).tolist())
        yield det.step(f)


def test_h_eff_stays_within_zero_and_the_inner_h_under_fuzzed_forces():
    det = ProbeGate(_tank())
    for h in _fuzz(det, 3, 3000, 97, float("nan")):
        assert 0.0 <= h <= det.tank_h + 1e-12 <= 1.0 + 1e-12
        assert all(math.isfinite(a) and abs(a) <= PROBE_GATE["amplitude"] + 1e-12 for a in det.probe_velocity)


@pytest.mark.parametrize(("kw", "needle"), [
    ({"amplitude": 0.0}, "amplitude: expected a positive number, found 0.0"),
    ({"off_force": 2.0}, "off_force: expected below onset_force"),
    ({"frequency": 40.0}, "frequency: expected below a quarter of the control rate"),
    ({"window": 0.2}, "window: expected at least one probe period"),
    ({"rearm_h": 1.0}, "rearm_h: expected a ratio in [0, 1)"),
    ({"early_factor": 0.5}, "early_factor: expected a number >= 1"),
    ({"max_probes": 0}, "max_probes: expected a whole number >= 1 or None (no limit), found 0"),
    ({"max_probes": 1.5}, "max_probes: expected a whole number >= 1 or None"),
    ({"max_probes": True}, "max_probes: expected a whole number >= 1 or None"),
    ({"noise_onset": None}, "noise_onset and noise_off: expected both None or noise_off below"),
    ({"noise_off": 5.0}, "noise_onset and noise_off: expected both None or noise_off below"),
    ({"noise_onset": -1.0}, "noise_onset: expected a positive number or None"),
    ({"noise_time": 0.0}, "noise_time: expected a positive number"),
])
def test_bad_settings_are_refused_with_what_was_expected(kw, needle):
    with pytest.raises(ConfigError, match=None) as exc:
        ProbeGate(_tank(), **kw)
    assert needle in str(exc.value)


def test_the_scenario_key_reaches_the_detector_controllers_on_force_scenarios_only():
    on = ControlSpec.from_dict({"probe": True})
    cfg = apply_control(controller_config("proposed"), on)
    gate = make_detector(cfg, DT)
    assert cfg.probe and isinstance(gate, ProbeGate) and "probes every contact" in cfg.description
    assert cfg.as_dict()["probe"] == {**PROBE_GATE, **cfg.probe_gate_args}
    assert "probe" not in controller_config("proposed").as_dict()             # earlier rows print as before
    assert gate.hold and gate.veto and gate.assist_time == 0.1 and gate.open_time == 0.1   # keeps its assist
    assert gate.max_probe_force == 18.0 and gate.settle == 0.15                # strong onsets wait
    # proposed probes for its assist only: no hold, no veto, strong contacts not probed
    plain = make_detector(controller_config("proposed"), DT)
    assert isinstance(plain, ProbeGate) and not plain.hold and not plain.veto and plain.assist_time == 0.1
    assert plain.settle is None and plain.open_time == plain.gate_time
    assert controller_config("proposed").as_dict()["assist"]["veto"] is False
    off = apply_control(controller_config("proposed"), ControlSpec.from_dict({"assist": False}))
    assert not isinstance(make_detector(off, DT), ProbeGate) and "assist" not in off.as_dict()
    assert not isinstance(make_detector(controller_config("paper"), DT), ProbeGate)
    assert not isinstance(make_detector(controller_config("proposed-learned"), DT), ProbeGate)
    assert not apply_control(controller_config("admittance-low"), on).probe    # no detector to gate
    assert not apply_control(controller_config("paper"), on).probe             # the method as published
    full = ControlSpec.from_dict({"probe": True, "wrench": "full"})
    assert not apply_control(controller_config("proposed"), full).probe       # the 6-D controller does not
    scaled = apply_control(cfg, ControlSpec.from_dict({"composition": "scaled"}))
    assert scaled.probe and not scaled.probes                                  # eq. 1 keeps the tank's h
    assert not isinstance(make_detector(scaled, DT), ProbeGate)
    with pytest.raises(ConfigError, match="key 'probe': expected true or false, found 'yes'"):
        ControlSpec.from_dict({"probe": "yes"})
    with pytest.raises(ConfigError, match="ControllerConfig.probe"):
        controller_config("proposed").replace(probe=True, wrench="full")


# -- the assist: a hand that answered is followed without waiting for the tank --------------------

def _first(h, level=0.5):
    idx = np.flatnonzero(h >= level)
    return idx[0] * DT if idx.size else math.inf


def test_an_answered_weak_hand_is_followed_at_the_verdict_with_the_assist_and_a_second_later_without():
    h_tank, *_ = _run(_hand(max_force=5.0), gate=False)
    h, g, _, det = _run(_hand(max_force=5.0), assist_time=0.1, veto=False, hold=False)
    assert det.state == "accepted" and det.answers[0][1] >= PROBE_GATE["threshold"]
    verdict = det.answers[0][0]
    assert _first(h) <= verdict + 0.15                        # within about one assist time constant
    assert _first(h_tank) >= _first(h) + 0.4                  # the tank alone: 0.4 s or more later
    h_off, *_ = _run(_hand(max_force=5.0), veto=False, hold=False)   # the same gate, no assist
    assert _first(h_off) >= _first(h) + 0.4
    assert np.all(g == 1.0)                                   # nothing was held back


def test_without_the_veto_a_rejected_contact_keeps_the_tanks_h_and_absorbs_nothing():
    h, g, _, det = _run(_cable, seconds=3.0, assist_time=0.1, veto=False, hold=False)
    h_tank, *_ = _run(_cable, gate=False, seconds=3.0)
    assert det.answers and det.state == "rejected" and not det.unanswered
    assert np.array_equal(h, h_tank) and h.max() > 0.5       # the probe only adds; the tank decides
    h_veto, *_ = _run(_cable, seconds=3.0, assist_time=0.1)
    assert h_veto.max() < 0.05                               # with the veto the cable is rejected


def test_a_contact_without_the_veto_is_probed_at_most_max_probes_times():
    # a steady 6 N pull that ignores the motion: two probes, then none while it lasts
    _, _, _, det = _run(lambda t, v: np.array([0.0, 6.0, 0.0]) if t > 0.3 else np.zeros(3),
                        seconds=8.0, veto=False, hold=False, assist_time=0.1)
    assert len(det.answers) == PROBE_GATE["max_probes"] and not det.unanswered


def test_the_assist_ends_when_the_hand_lets_go():
    hand = _hand(max_force=5.0)

    def source(t, v):
        return hand(t, v) if t < 3.0 else np.zeros(3)
    h, _, _, det = _run(source, seconds=5.0, assist_time=0.1, veto=False, hold=False)
    h_tank, *_ = _run(source, gate=False, seconds=5.0)
    k = int(3.0 / DT)
    assert h[k - 1] > 0.95 and det.assist == 0.0              # followed, then the contact ended
    assert h[k + int(0.5 / DT)] <= max(h_tank[k + int(0.5 / DT)], 0.01)   # within 0.5 s: the tank's h


def test_h_eff_stays_in_zero_one_and_at_least_the_inner_h_without_veto_under_fuzzed_forces():
    det = ProbeGate(_tank(), assist_time=0.1, veto=False, hold=False)
    for h in _fuzz(det, 5, 4000, 89, float("inf")):
        assert det.tank_h - 1e-12 <= h <= 1.0 and 0.0 <= det.assist <= 1.0


def test_a_bad_assist_time_is_refused():
    for bad in (0.0, -1.0, math.nan, True):
        with pytest.raises(ConfigError, match="assist_time: expected a positive time"):
            ProbeGate(_tank(), assist_time=bad)


def test_an_answer_without_a_steady_push_gets_no_assist():
    # a hand-like answer along the probe's axis, but the push along y turns back halfway through the
    # probe (as a random force does): accepted by its answer, yet no assist; the tank decides
    hand = _hand(max_force=5.0)

    def turning(t, v):
        f = hand(t, v)
        if 0.65 <= t < 0.8:  # inside the probe's first period (the early verdict comes at its end)
            f = f * np.array([1.0, -0.5, 1.0])
        return f
    h, _, _, det = _run(turning, seconds=2.0, assist_time=0.1, veto=False, hold=False)
    h_tank, *_ = _run(turning, seconds=2.0, veto=False, hold=False)
    assert det.state == "accepted" and det.assist == 0.0
    assert np.array_equal(h, h_tank)


def test_the_assist_does_not_come_back_after_the_let_go_on_a_blip():
    hand = _hand(max_force=5.0)

    def source(t, v):
        if t < 3.0:
            return hand(t, v)
        return np.array([0.0, 2.0, 0.0]) if 3.3 <= t < 3.35 else np.zeros(3)   # a blip 0.3 s later
    h, _, _, det = _run(source, seconds=4.0, assist_time=0.1, veto=False, hold=False)
    h_tank, *_ = _run(source, gate=False, seconds=4.0)
    k, n = int(3.3 / DT), int(0.3 / DT)
    assert det.assist == 0.0 and np.all(h[k:k + n] <= np.maximum(h_tank[k:k + n], 0.05))


def test_a_force_above_max_probe_force_cuts_the_probe_short_and_it_retraces_home():
    # a shove that rises over 40 ms to 30 N: the probe starts at the onset, is cut short when the
    # force passes the limit, and retraces its few ticks; nothing else starts while it lasts
    def shove(t, v):
        return np.array([0.0, min(30.0, 750.0 * max(0.0, t - 0.5)), 0.0]) if t < 0.7 else np.zeros(3)
    kw = {"assist_time": 0.1, "veto": False, "hold": False}
    _, _, probe, det = _run(shove, seconds=3.0, max_probe_force=18.0, **kw)
    x = np.cumsum(probe, axis=0) * DT
    assert det.answers and det.answers[0][1] is None and len(det.answers) == 1     # cut short, once
    assert np.abs(x).max() < 2e-4 and np.abs(x[-1]).max() < 1e-12                  # 0.2 mm at most; home
    _, _, probe_off, det_off = _run(shove, seconds=3.0, **kw)                      # no limit: a whole probe
    assert det_off.answers[0][1] is not None and np.abs(np.cumsum(probe_off, axis=0) * DT).max() > 2e-3


def test_a_bad_max_probe_force_is_refused():
    with pytest.raises(ConfigError, match="max_probe_force: expected a force above onset_force"):
        ProbeGate(_tank(), max_probe_force=1.0)


_HOLDING = {"hold": True, "veto": True, "assist_time": 0.1, "early_factor": 1.0}


def _knock(t, v):  # a 16 ms knock of 50 N
    return np.array([30.0, 0.0, -40.0]) if 0.5 <= t < 0.516 else np.zeros(3)


def _short_shove(t, v):  # a 100 ms shove of 25 N (Fig. 11's)
    return np.array([0.0, 20.0, 15.0]) if 0.5 <= t < 0.6 else np.zeros(3)


@pytest.mark.parametrize("source", [_knock, _short_shove])
def test_a_knock_or_a_short_shove_waits_and_draws_no_probe_with_settle(source):
    # with the hold, a strong onset waits 0.15 s; its force fades meanwhile: rejected without a
    # verdict, the tool does not move (Fig. 11 asks the null DS to keep its place within 1 mm)
    h, _, probe, det = _run(source, seconds=3.0, max_probe_force=18.0, settle=0.15, **_HOLDING)
    x = np.cumsum(probe, axis=0) * DT
    assert det.answers and det.answers[0][1] is None and h.max() == 0.0
    assert np.abs(x).max() < 1e-3 and np.abs(x[-1]).max() < 1e-12
    assert det._tries == 0                                   # a knock is no try
    # without the wait the same contact draws a probe of millimetres
    _, _, probe_off, _ = _run(source, seconds=3.0, **_HOLDING)
    assert np.abs(np.cumsum(probe_off, axis=0) * DT).max() > 2e-3


def test_a_strong_hand_waits_for_the_settle_then_is_probed_and_followed():
    hand = _hand(max_force=30.0, gain=200.0)                 # a 30 N step: a strong onset
    h, _, _, det = _run(hand, seconds=3.0, max_probe_force=18.0, settle=0.15, **_HOLDING)
    assert det.state == "accepted" and det.answers[0][1] >= PROBE_GATE["threshold"]
    k = int(0.5 / DT)
    first = k + int(np.argmax(h[k:] >= 0.5))
    h_now, *_ = _run(hand, seconds=3.0, **_HOLDING)          # the same hand, no wait
    first_now = k + int(np.argmax(h_now[k:] >= 0.5))
    assert h.max() > 0.5 and 0.1 <= (first - first_now) * DT <= 0.2


@pytest.mark.parametrize(("kw", "needle"), [
    ({"settle": -0.1}, "settle: expected a time >= 0 (s) or None"),
    ({"fade": 1.0}, "fade: expected a share of the peak in (0, 1)"),
])
def test_bad_settle_or_fade_is_refused(kw, needle):
    with pytest.raises(ConfigError) as exc:
        ProbeGate(_tank(), **kw)
    assert needle in str(exc.value)


def test_a_grip_that_tightens_is_accepted_before_the_next_whole_period_and_the_probe_still_comes_home():
    # a 3 N touch whose answering part grows over 0.4 s: 5.6 N s/m after one period, 10.5 half a
    # period later; accepted on the tick its answer suffices, the probe's motion then runs to the
    # end of its period
    hand = _hand(max_force=30.0, gain=20.0)

    def grip(t, v):
        if t < 0.5:
            return np.zeros(3)
        e = min(1.0, ((t - 0.5) / 0.4) ** 2)
        return np.array([0.0, 3.0 + (t - 0.5) ** 2, 0.0]) + e * (hand(t, v) - np.array([0.0, 3.0, 0.0]))
    _, _, probe, det = _run(grip, seconds=3.0, **_HOLDING)
    x = np.cumsum(probe, axis=0) * DT
    assert det.state == "accepted" and len(det.answers) == 1
    assert np.abs(x[-1]).max() < 1e-12 and np.abs(x).max() <= 3.3e-3          # home, 3.2 mm at most
    whole = ProbeGate(_tank(), **_HOLDING)
    whole._n_early = whole._n_period                      # early fits at whole periods only
    _, _, _, whole = _run(grip, seconds=3.0, det=whole)
    assert whole.state == "accepted" and len(whole.answers) == 1
    sooner = whole.answers[0][0] - det.answers[0][0]
    assert 0.0 < sooner < whole._n_period * DT - 1e-9                       # before the next whole period


def test_a_held_back_hand_is_handed_the_tank_gradually_with_open_time():
    # the tank fills while the probe holds h at 0; at the verdict a 20 ms gate would hand the
    # person the whole tank within a few ticks (the robot lurches); open_time spreads it over 0.1 s
    hand = _hand(max_force=15.0)
    h, _, _, det = _run(hand, seconds=2.0, open_time=0.1, **_HOLDING)
    h_fast, _, _, fast = _run(hand, seconds=2.0, **_HOLDING)
    k = int(round(det.answers[0][0] / DT))
    assert det.answers == fast.answers and det.state == fast.state == "accepted"
    assert det.tank_h > 0.5                                                  # the tank filled in the hold
    assert h_fast[k + 3] > 0.7 and h[k + 3] < 0.4                            # 24 ms after the verdict
    assert np.all(np.diff(h[k:k + 40]) >= -1e-12) and h[k + 40] > 0.9        # rising, open within 0.32 s
