"""Appendix A.1 as tools: detection / release times against the simulated detector, and tuning."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfd_ds import (
    ConfigError,
    GuidanceDetector,
    predicted_detection_time,
    predicted_release_time,
    tune_detector,
)
from lfd_ds.interaction.tuning import step_detection_time, step_input_power

TANK = (2.0, 1.0, 2.0)  # E_m, E_t, P_d of the paper's simulations
DT = 1e-3


def _close_to_continuous(sim, exact):
    """Discrete detection comes 0-4 samples before the continuous-time solution: a trace row is labelled
    with its sample time t_k while the state it holds is that of t_k + dt, and the Euler input power
    (end-of-sample velocity) leads the continuous integral by about half a sample."""
    return -4 * DT - 1e-9 <= sim - exact <= 1e-9


def _first(trace, level, after=0.0):
    idx = np.flatnonzero((trace.h >= level) & (trace.t >= after - 1e-12))
    return trace.t[idx[0]] - after if idx.size else math.inf


def test_eq21_as_printed_and_its_exact_form():
    P = 12.5
    assert predicted_detection_time(P, *TANK) == pytest.approx(math.log(10) * 1.0 / 10.5 + 1.0 / 12.5)
    assert predicted_detection_time(P, *TANK, formula="exact") == pytest.approx((1 + math.log(10)) / 10.5)
    # 2.32 in the paper is ln(10) rounded
    assert predicted_detection_time(P, *TANK) == pytest.approx(2.32 / 10.5 + 1 / 12.5, rel=1e-2)
    assert predicted_detection_time(2.0, *TANK) == math.inf      # P_i <= P_d: never
    assert predicted_detection_time(50.0, *TANK, level=0.985) == math.inf  # above h_max = 0.98
    assert math.isfinite(predicted_detection_time(50.0, *TANK, level=0.985, max_fill=None))
    with pytest.raises(ConfigError, match="formula"):
        predicted_detection_time(P, *TANK, formula="nope")


def test_exact_constant_power_formula_matches_a_detector_with_a_fast_virtual_admittance():
    # M / D = 1.25 ms: the input power reaches F^2 / D almost at once, so eq. 21's assumption holds
    F, M, D = 10.0, 0.01, 8.0
    det = GuidanceDetector(M, D, *TANK, DT)
    tr = det.run(np.full((3000, 1), F))
    exact = predicted_detection_time(F * F / D, *TANK, formula="exact")
    assert _first(tr, 0.9) == pytest.approx(exact, abs=3 * DT + M / D * 1.2)
    # the printed eq. 21 neglects the dissipation below the trigger: it is optimistic
    assert predicted_detection_time(F * F / D, *TANK) < _first(tr, 0.9)


@pytest.mark.parametrize("F, M, D", [(5.0, 1.0, 8.0), (10.0, 1.0, 8.0), (20.0, 1.0, 8.0), (6.0, 2.0, 4.0),
                                     (3.0, 0.5, 2.0), (2.0, 1.0, 0.0)])
@pytest.mark.parametrize("level", [0.0, 0.5, 0.9])
def test_step_detection_time_matches_the_simulation(F, M, D, level):
    # D = 0 (a pure virtual mass) needs a velocity limit since lfd_ds 0.2; one out of reach keeps
    # the closed-form case
    det = GuidanceDetector(M, D, *TANK, DT, max_velocity=1e9 if D == 0 else None)
    tr = det.run(np.full((8000, 1), F))
    sim = _first(tr, level) if level > 0 else tr.t[np.flatnonzero(tr.energy > 1.0)[0]]
    assert _close_to_continuous(sim, step_detection_time(F, M, D, *TANK, level=level))


def test_step_detection_time_limits():
    assert step_detection_time(4.0, 1.0, 8.0, *TANK) == math.inf  # F^2 / D = P_d: never
    assert step_detection_time(0.0, 1.0, 0.0, *TANK) == math.inf
    assert step_input_power(10.0, 1.0, 8.0, 1e9) == pytest.approx(12.5)
    # the transient costs at most tau P / (P - P_d) over the constant-power prediction
    P, tau = 12.5, 1 / 8
    exact_const = predicted_detection_time(P, *TANK, formula="exact")
    t = step_detection_time(10.0, 1.0, 8.0, *TANK)
    assert exact_const < t <= exact_const + tau * P / (P - 2.0)


@pytest.mark.parametrize("h0", [0.3, 0.7, 0.9])
def test_release_time_from_any_ratio_matches_the_simulation(h0):
    det = GuidanceDetector(1.0, 8.0, *TANK, DT)
    F = np.full((4000, 1), 10.0)
    tr = det.run(F)
    k = int(np.flatnonzero(tr.h >= h0)[0])  # stop pushing right after h reaches h0
    det.reset()
    tr = det.run(np.concatenate([F[: k + 1], np.zeros((4000, 1))]))
    h_start = tr.h[k]
    zero = tr.t[np.flatnonzero((tr.h == 0) & (tr.t > tr.t[k]))[0]] - tr.t[k]
    empty = tr.t[np.flatnonzero((tr.energy == 0) & (tr.t > tr.t[k]))[0]] - tr.t[k]
    assert zero == pytest.approx(predicted_release_time(*TANK, h_start), rel=2e-3, abs=2 * DT)
    assert empty == pytest.approx(predicted_release_time(*TANK, h_start, to_empty=True), rel=2e-3, abs=2 * DT)


def test_release_time_formula():
    assert predicted_release_time(*TANK) == pytest.approx(math.log(10) * 0.5)
    assert predicted_release_time(*TANK, None) == pytest.approx(math.log(1 / 0.02) * 0.5)  # from h_max
    assert predicted_release_time(4.0, 2.0, 2.5, None) == pytest.approx(math.log(50) * 2 / 2.5)  # robot
    assert predicted_release_time(*TANK, 0.0, to_empty=True) == pytest.approx(0.5)
    assert predicted_release_time(*TANK, 1.0) == math.inf
    with pytest.raises(ConfigError):
        predicted_release_time(*TANK, 1.5)
    with pytest.raises(ConfigError, match="trigger"):
        predicted_release_time(1.0, 1.0, 2.0)


@pytest.mark.parametrize("wanted, guidance, disturbance, release", [
    (0.5, 10.0, 4.0, None), (0.3, 15.0, 5.0, None), (1.0, 8.0, 3.0, 1.5), (0.6, 10.0, 2.0, None)])
def test_tuned_detector_meets_its_promises(wanted, guidance, disturbance, release):
    noise = 6.0 if disturbance == 2.0 else 0.0
    tuning = tune_detector(wanted, guidance, disturbance, noise_std=noise, release_time=release)
    assert tuning.detection_time == pytest.approx(wanted, rel=1e-9)
    if release is not None:
        assert tuning.release_time == pytest.approx(release, rel=1e-9)
    det = tuning.detector()
    tr = det.run(np.full((5000, 1), guidance))
    assert _close_to_continuous(_first(tr, 0.9), wanted)
    # the disturbance level, held for 20 s, never fills the tank
    det.reset()
    assert det.run(np.full((20000, 1), disturbance)).energy.max() == 0.0
    assert tuning.rejected_force == pytest.approx(math.sqrt(2.0) * disturbance)
    if noise:  # white noise of the given level, several seeds
        for seed in range(3):
            det.reset()
            assert det.run(np.random.default_rng(seed).normal(0, noise, (20000, 1))).h.max() == 0.0
    # release: from h = 0.9 to 0 in the promised time
    det.reset()
    k = int(np.flatnonzero(tr.h >= 0.9)[0])
    tr = det.run(np.concatenate([np.full((k + 1, 1), guidance), np.zeros((10000, 1))]))
    zero = tr.t[np.flatnonzero((tr.h == 0) & (tr.t > tr.t[k]))[0]] - tr.t[k]
    assert zero == pytest.approx(predicted_release_time(tuning.tank_size, tuning.trigger, tuning.dissipation,
                                                        tr.h[k]), rel=3e-3, abs=2 * DT)


def test_tuning_defaults_follow_the_paper_proportion_and_serialise():
    t = tune_detector(0.5, 10.0, 4.0)
    assert t.tank_size == pytest.approx(2 * t.trigger)
    assert t.kwargs()["dim"] == 1 and t.as_dict()["guidance_force"] == 10.0
    assert GuidanceDetector(**t.kwargs()).tank_size == t.tank_size


@pytest.mark.parametrize("kwargs, message", [
    (dict(detection_time=0.5, guidance_force=5.0, disturbance_force=4.0), "guidance_force"),
    (dict(detection_time=0.01, guidance_force=10.0, disturbance_force=4.0), "too short"),
    (dict(detection_time=0.5, guidance_force=10.0), "disturbance"),
    (dict(detection_time=0.5, guidance_force=10.0, disturbance_force=4.0, release_time=10.0), "release_time"),
    (dict(detection_time=0.5, guidance_force=10.0, disturbance_force=4.0, margin=1.0), "margin"),
    (dict(detection_time=-1.0, guidance_force=10.0, disturbance_force=4.0), "detection_time"),
    (dict(detection_time=0.6, guidance_force=10.0, noise_std=6.0, release_time=1.0), "max_fill >="),
])
def test_impossible_wishes_are_refused_with_the_reason(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        tune_detector(**kwargs)
