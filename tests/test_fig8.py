"""Fig. 8 reproduction: guidance-gated task adaptation (f2 -> f1) against fixed impedance."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from lfd_ds import cli
from lfd_ds._io import write_json
from lfd_ds.errors import ConfigError
from lfd_ds.evaluation.paper import fig8


@pytest.fixture(scope="module")
def result():
    return fig8.run()


def test_guidance_is_detected_then_the_robot_switches_to_f1(result):
    """h rises once the human has pushed for a while, and the switch follows it.

    Bounds: with F = 2 N on the virtual admittance (M_a = 0.05, D_a = 2) the input power is at
    most F^2 / D_a = 2 W, so the tank (E_t = 0.1 J, P_d = 0.2 W) cannot pass its trigger before
    0.3 + 0.1 / 1.8 = 0.356 s; the paper shows h rising between 0.4 and 0.6 s.
    """
    p = result.numbers["proposed"]
    assert 0.356 <= p["h_onset_s"] <= 0.42
    assert p["h_first_above_0.5_s"] is not None and p["h_first_above_0.5_s"] <= 0.5
    assert p["switched"] and p["final_beliefs"]["f1"] > 0.999
    assert 0.45 <= p["switch_time_s"] <= 0.6                      # the paper's window
    assert p["switch_time_s"] > p["h_onset_s"]
    b = result.arrays["beliefs"]
    t = result.arrays["t"]
    # perfect tracking and h = 0: the adaptation sees nothing before the detector lets h F_e
    # through (only the very first tick, with the robot still at rest, nudges the belief)
    before = t < p["h_onset_s"]
    assert np.all(b[before, 2] > 0.99)
    assert np.all(b[before & (t >= 0.01), 2] == 1.0)
    # after the switch the robot leads again: h back to 0, the path back on the cycle, runs f1
    assert p["h_final"] == 0.0
    assert p["radius_error_final_max_m"] < 1e-3
    assert p["tracking_error_final_mps"] < 0.01


def test_h_stalls_where_the_input_power_meets_the_dissipation(result):
    """h stops rising when P_i ~ |F|^2 / D_a falls to P_d, i.e. |F| ~ sqrt(P_d D_a) = 0.63 N."""
    a = result.arrays
    k = int(np.argmax(a["h"]))
    f_peak = float(np.linalg.norm(a["force"][k]))
    assert f_peak == pytest.approx(result.numbers["min_force_to_keep_filling_N"], rel=0.15)
    assert result.numbers["proposed"]["h_max"] < 0.9      # the paper's "h approaches 1" is not reproduced
    assert result.numbers["claims"]["h_above_0.9_in_0.4_0.6_s"] is False


def test_fixed_impedance_trade_off(result):
    prop = result.numbers["proposed"]
    imp = result.numbers["impedance"]
    low, stiff, strong = imp["D=4, 2 N"], imp["D=40, 2 N"], imp["D=40, 20 N"]
    # D = 4 switches but tracks poorly (after the switch and on the limit cycle)
    assert low["switched"]
    assert low["tracking_error_final_mps"] > 5 * strong["tracking_error_final_mps"]
    assert low["radius_error_final_max_m"] > 5 * strong["radius_error_final_max_m"]
    assert low["tracking_error_autonomous_mps"] > 1.5 * stiff["tracking_error_autonomous_mps"]
    # D = 40 with the 2-N human: rigid, no switch, the belief does not even start to move
    assert not stiff["switched"] and stiff["final_beliefs"]["f2"] > 0.999
    assert stiff["human_braking_s"] == pytest.approx(result.params["duration"] - result.params["human_start"])
    # D = 40 with 20 N: switches, later and with much more effort than the proposed controller
    assert strong["switched"]
    assert strong["switch_time_s"] > prop["switch_time_s"] + 0.2
    assert strong["human_impulse_Ns"] > 5 * prop["human_impulse_Ns"]
    assert strong["human_braking_s"] > prop["human_braking_s"]
    # every impedance case costs the human more than the proposed controller
    assert all(c["human_impulse_Ns"] > 3 * prop["human_impulse_Ns"] for c in imp.values())
    claims = result.numbers["claims"]
    for key in ("proposed_switches_to_f1", "proposed_switch_in_0.4_0.6_s", "D4_switches",
                "D4_tracks_worse_than_D40", "D40_2N_does_not_switch", "D40_20N_switches",
                "D40_20N_more_effort_than_proposed", "D40_20N_switches_later_than_proposed"):
        assert claims[key] is True, key


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_trade_off_holds_for_perturbed_humans_and_gains(seed):
    """The qualitative story must not hinge on the exact numbers: human stiffness, start time and
    the adaptation gain drawn around the defaults (seeded)."""
    rng = np.random.default_rng(seed)
    r = fig8.run(seed=seed, duration=2.0, human_gain=float(rng.uniform(15.0, 25.0)),
                 human_start=float(rng.uniform(0.25, 0.35)), adaptation_gain=float(rng.uniform(30.0, 80.0)))
    n = r.numbers
    prop, imp = n["proposed"], n["impedance"]
    assert prop["switched"] and prop["switch_time_s"] - r.params["human_start"] < 0.35
    assert imp["D=4, 2 N"]["switched"]
    assert not imp["D=40, 2 N"]["switched"]
    assert imp["D=40, 20 N"]["switched"]
    assert imp["D=40, 20 N"]["human_impulse_Ns"] > 3 * prop["human_impulse_Ns"]
    assert imp["D=4, 2 N"]["tracking_error_final_mps"] > 5 * imp["D=40, 20 N"]["tracking_error_final_mps"]


def test_the_loop_does_not_depend_on_the_control_rate():
    """1 ms (the paper) against 2 ms and 4 ms: switch times within 10 ms (detection delay and
    switch are sampled, and the detector and admittance use explicit Euler)."""
    base = fig8.run(duration=1.2).numbers
    for dt in (2e-3, 4e-3):
        n = fig8.run(duration=1.2, dt=dt).numbers
        assert abs(n["proposed"]["switch_time_s"] - base["proposed"]["switch_time_s"]) <= 0.01
        assert abs(n["proposed"]["h_onset_s"] - base["proposed"]["h_onset_s"]) <= 0.01
        assert abs(n["impedance"]["D=4, 2 N"]["switch_time_s"]
                   - base["impedance"]["D=4, 2 N"]["switch_time_s"]) <= 0.01


def test_result_protocol_json_and_plot(result, tmp_path):
    assert result.name == "fig8" and result.title == fig8.TITLE
    assert set(result.params) == set(fig8.PARAMS)
    doc = result.to_json()
    path = write_json(tmp_path / "fig8.json", doc)           # refuses NaN: the numbers are clean
    back = json.loads(path.read_text())
    assert back["numbers"]["proposed"]["switch_time_s"] == pytest.approx(
        result.numbers["proposed"]["switch_time_s"])
    assert all(isinstance(line, str) for line in result.summary) and len(result.summary) >= 5
    png = fig8.plot(result, tmp_path / "fig8.png")
    assert png.exists() and png.stat().st_size > 50_000
    with pytest.raises(ConfigError):
        fig8.run(not_a_parameter=1.0)


def test_switch_time_matches_the_time_series(result):
    t, b = result.arrays["t"], result.arrays["beliefs"]
    k = np.flatnonzero(b[:, 1] > 0.5)[0]
    assert result.numbers["proposed"]["switch_time_s"] == pytest.approx(t[k])
    assert math.isclose(b[k - 1, 1], 0.5, abs_tol=0.05)
    np.testing.assert_allclose(b.sum(axis=1), 1.0, atol=1e-12)


def test_cli_writes_png_and_json(tmp_path):
    pytest.importorskip("lfd_ds.commands.paper", reason="the 'paper' subcommand is not in this build")

    assert cli.main(["paper", "fig8", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "fig8.png").exists()
    doc = json.loads((tmp_path / "fig8.json").read_text())
    assert doc["numbers"]["claims"]["D40_2N_does_not_switch"] is True


def _eq12_checks(result):
    """The desired velocity of eq. 12 while the detector passes force (h > 0.1):
    ``x_d = x_t + x_a`` with the *full* adapted task velocity, which after the switch is f1(x)
    (the robot is a proactive follower). Under eq. 1 the task term would be ``(1 - h) x_t``."""
    a = result.arrays
    t, h = a["t"][:-1], a["h"][:-1]
    x, xt, xa = a["x"][:-1], a["task_velocity"][:-1], a["admittance_velocity"][:-1]
    xd = a["x_dot"][1:]                          # perfect tracking: the next measured velocity is x_d
    compliant = h > 0.1
    assert compliant.sum() > 50
    np.testing.assert_allclose(xd[compliant], xt[compliant] + xa[compliant], rtol=0, atol=1e-12)
    # the task term is large where h is: eq. 1 would have removed h x_t of it
    assert np.linalg.norm(h[compliant, None] * xt[compliant], axis=1).max() > 0.05
    f1, _ = fig8._tasks(result.params)
    b_f1 = a["beliefs"][:-1, 1]
    proactive = compliant & (b_f1 > 0.999) & (t > result.numbers["proposed"]["switch_time_s"])
    assert proactive.sum() > 10
    np.testing.assert_allclose(xt[proactive], f1(x[proactive]), rtol=0, atol=1e-12)
    return True


def test_while_h_is_up_the_task_velocity_is_added_in_full_as_in_eq_12(result):
    assert _eq12_checks(result)


def test_the_eq_12_check_fails_for_the_scaled_composition_of_eq_1(monkeypatch):
    """The check above can fail: the same run with eq. 1 (x_d = (1 - h) x_t + x_a) breaks it."""
    original = fig8.MotionComplianceController

    def scaled(*args, **kwargs):
        return original(*args, **{**kwargs, "composition": "scaled"})

    monkeypatch.setattr(fig8, "MotionComplianceController", scaled)
    with pytest.raises(AssertionError):
        _eq12_checks(fig8.run())


def test_the_matching_law_of_the_guarded_controller_tells_the_same_story(result):
    """lfd_ds' velocity-matching belief update (gain 100 s/m^2) also switches f2 -> f1 inside the
    paper's window, after h rises, and ends on f1."""
    m = result.numbers["proposed_matching_law"]
    assert m["switched"] and m["final_beliefs"]["f1"] > 0.999
    assert 0.45 <= m["switch_time_s"] <= 0.6
    assert m["switch_time_s"] > result.numbers["proposed"]["h_onset_s"]


def test_the_direction_law_of_the_guarded_controller_tells_the_same_story(result):
    """The direction law (opt-in in ``proposed``; here on the whole contact, gain 100 s/m^2) also
    switches f2 -> f1 inside the paper's window, after h rises, and ends on f1."""
    m = result.numbers["proposed_direction_law"]
    assert m["switched"] and m["final_beliefs"]["f1"] > 0.999
    assert 0.45 <= m["switch_time_s"] <= 0.6
    assert m["switch_time_s"] > result.numbers["proposed"]["h_onset_s"]
