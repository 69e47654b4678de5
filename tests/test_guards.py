"""The robustness guards, each shown working, and each shown failing when it is switched off."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfd_ds.errors import ConfigError
from lfd_ds.interaction.bias import BiasEstimator
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.limits import CommandLimits, limit_command
from lfd_ds.interaction.wrench_filter import SpikeFilter, spike_filter_step

DT = 0.008


# -- spike filter -------------------------------------------------------------------------------


def _hand(T=400):
    """A hand force: 0.25 s ramp to 15 N through a 50 ms lag, held, released."""
    t = np.arange(T) * DT
    env = np.clip(t / 0.25, 0, 1) * (t < 2.0)
    f = np.zeros(T)
    a = -math.expm1(-DT / 0.05)
    for k in range(1, T):
        f[k] = f[k - 1] + a * (15.0 * env[k] - f[k - 1])
    return np.stack([f, 0.5 * f, np.zeros(T)], axis=1)


def test_a_hand_force_passes_the_spike_filter_without_delay():
    F = _hand()
    sf = SpikeFilter(3, DT)
    out = np.array([sf.step(f) for f in F])
    np.testing.assert_array_equal(out, F)  # not a single tick late
    assert sf.counts["held"] == 0


def test_a_real_step_is_one_tick_late_and_spikes_are_dropped():
    sf = SpikeFilter(1, DT)
    seq = [0.0, 0.0, 40.0, 40.0, 40.0, 200.0, 40.0, 40.0, math.nan, 40.0]
    out = [sf.step([a])[0] for a in seq]
    assert out == [0.0, 0.0, 0.0, 40.0, 40.0, 40.0, 40.0, 40.0, 40.0, 40.0]
    assert sf.counts["confirmed"] == 1 and sf.counts["spike"] == 1 and sf.counts["invalid"] == 1


def test_the_sensor_becomes_unusable_after_a_stated_time_of_no_valid_sample():
    sf = SpikeFilter(3, DT, unusable_after=0.1)
    for _ in range(12):
        sf.step([math.nan] * 3)
    assert not sf.unusable  # 96 ms
    sf.step([math.nan] * 3)
    assert sf.unusable and sf.dark_time == pytest.approx(13 * DT)
    sf.step([0.0, 0.0, 0.0])
    assert not sf.unusable


def test_spikes_keep_the_tank_up_without_the_filter_and_do_not_with_it():
    """A 15 N push of 2 s, released, then 10 % in-range spikes: without the filter they keep h up
    (or bring it back) long after the let-go; with it h falls as if there were none."""
    rng = np.random.default_rng(0)
    T = 1500
    F = rng.normal(0, 0.5, (T, 3))
    F[: int(2.0 / DT), 0] += 15.0
    clean = F.copy()
    hits = rng.random(T) < 0.10
    F[hits, rng.integers(0, 3, hits.sum())] += rng.choice([-1, 1], hits.sum()) * rng.uniform(
        70, 280, hits.sum()
    )
    params = dict(
        mass=2.0,
        damping=2.0,
        tank_size=4.0,
        trigger=2.0,
        dissipation=2.5,
        dt=DT,
        dim=3,
        max_acceleration=10.0,
        max_velocity=2.0,
        max_force=300.0,
    )

    def time_up(samples, filt):
        det, sf = GuidanceDetector(**params), SpikeFilter(3, DT)
        h = np.array([det.step(np.array(sf.step(f)) if filt else f) for f in samples])
        return float(np.sum(h[int(2.0 / DT) :] >= 0.5) * DT)

    reference = time_up(clean, False)
    assert time_up(F, False) > reference + 2.0  # the paper's detector is held up
    assert time_up(F, True) == pytest.approx(reference, abs=0.1)


def test_pure_step_contract():
    out, acc, pend, status = spike_filter_step([100.0], [0.0], None, 25.0, 300.0)
    assert (out, acc, pend, status) == ([0.0], [0.0], [100.0], "held")
    with pytest.raises(ConfigError):
        SpikeFilter(3, DT, jump=0.0)


# -- bias ---------------------------------------------------------------------------------------


def _run_bias(F, h=None, **kw):
    be = BiasEstimator(3, DT, **kw)
    h = np.zeros(len(F)) if h is None else h
    out = np.array([be.step(f, hk) for f, hk in zip(F, h, strict=True)])
    return be, out


def test_zeroing_at_start_up_removes_a_constant_offset():
    F = np.tile([5.0, -3.0, 8.0], (500, 1)) + np.random.default_rng(1).normal(0, 0.5, (500, 3))
    be, out = _run_bias(F)
    np.testing.assert_allclose(be.bias, [5.0, -3.0, 8.0], atol=0.2)
    assert np.all(out[: be.startup_ticks] == 0.0)  # nothing to detect while zeroing
    assert np.abs(out[be.startup_ticks :].mean(axis=0)).max() < 0.2


def test_the_zeroing_leaves_out_a_glitch_of_two_samples(monkeypatch):
    """A spike the sensor chain repeats passes the spike filter (one tick cannot tell it from a
    step); the zeroing's mean must not take it in, or it stays on as an offset that the quiet
    tests never learn away. Without the outlier test (limits set to infinity: the plain mean)
    two 159 N samples of 37 leave about 8 N."""
    from lfd_ds.interaction import bias as bias_module

    rng = np.random.default_rng(3)
    F = np.tile([1.0, -2.0, 0.5], (200, 1)) + rng.normal(0, 0.5, (200, 3))
    F[11:13, 1] -= 159.0                                 # inside the 0.3 s zeroing window
    be, out = _run_bias(F)
    assert be.zero_outliers == 2
    np.testing.assert_allclose(be.bias, [1.0, -2.0, 0.5], atol=0.3)
    assert be.noise < 1.5                                # the glitch's jumps are left out too
    assert np.abs(out[be.startup_ticks:].mean(axis=0)).max() < 0.3
    clean, _ = _run_bias(np.delete(F, [11, 12], axis=0))
    assert clean.zero_outliers == 0                      # no outliers: the plain mean, as before
    monkeypatch.setattr(bias_module, "_ZERO_OUTLIER_MIN", math.inf)
    plain, _ = _run_bias(F)
    assert plain.zero_outliers == 0 and plain.bias[1] < -2.0 - 7.0


def test_a_drift_is_followed_at_the_rate_limit_and_a_push_barely_moves_it():
    t = np.arange(4000) * DT
    drift = np.stack([0.1 * t, np.zeros_like(t), np.zeros_like(t)], axis=1)
    be, out = _run_bias(drift)
    assert abs(out[-1, 0]) < 0.3  # 3.2 N of drift followed
    # a 15 N push (built up over 0.25 s), detected after 0.5 s (h rises), moves the estimate by at
    # most 0.5 s x rate
    F = np.zeros((1000, 3))
    F[200:700, 0] = 15.0
    F[200:231, 0] = np.linspace(0.0, 15.0, 31)
    h = np.zeros(1000)
    h[262:760] = 0.9
    be, _ = _run_bias(F, h)
    assert be.bias[0] <= 0.5 * 0.5 + 1e-9


def test_a_person_leaning_for_long_does_not_become_bias():
    F = np.zeros((4000, 3))
    F[100:3500, 1] = 8.0  # 27 s of an 8 N lean, which a hand takes 0.25 s to build up
    F[100:131, 1] = np.linspace(0.0, 8.0, 31)
    h = np.zeros(4000)
    h[160:3800] = 0.98  # detected as guidance
    be, _ = _run_bias(F, h)
    assert abs(be.bias[1]) < 0.5 * 0.5  # only what leaked before detection
    # the same lean with the freeze disabled (h and the residual test ignored) is absorbed
    off, _ = _run_bias(F[:3500], np.zeros(3500), quiet=100.0)
    assert off.bias[1] > 7.5


def test_the_estimate_is_clamped_and_big_jumps_are_not_learned():
    F = np.tile([30.0, 0.0, 0.0], (200, 1))
    be, _ = _run_bias(F)
    assert be.bias[0] == 10.0  # clamp
    F = np.zeros((2000, 3))
    F[500:531, 2] = np.linspace(0.0, 5.0, 31)  # a 5 N force later on that builds up over 0.25 s
    F[531:, 2] = 5.0
    be, _ = _run_bias(F)
    assert abs(be.bias[2]) < 0.2 and be.steps == 0  # above quiet: looks like a push (learned below it)


def _noisy(n, sigma=0.5, seed=3):
    return np.random.default_rng(seed).normal(0.0, sigma, (n, 3))


@pytest.mark.parametrize("step_time, absorbed", [(0.1, True), (None, False)])
def test_an_offset_step_between_two_samples_is_absorbed_at_once(step_time, absorbed):
    F = _noisy(2000) + [1.0, -2.0, 0.5]          # the zeroing removes this
    F[500:] += [0.0, -5.0, 0.0]                  # a 5 N offset appears between two samples
    be, out = _run_bias(F, step_time=step_time)
    if absorbed:
        assert be.steps == 1 and abs(be.bias[1] - (-7.0)) < 0.4
        assert np.abs(out[600:].mean(axis=0)).max() < 0.2   # the residual is zero again
    else:
        assert be.steps == 0 and abs(be.bias[1] - (-2.0)) < 0.4
        assert out[600:, 1].mean() < -4.5                    # the step stays in the force


def _steps_absorbed(size, jump_ticks, seeds=20):
    """How many of ``seeds`` noisy sessions absorb a ``size`` N offset step at rest (random
    direction, the session's 0.5 N of noise per axis)."""
    n = 0
    for seed in range(seeds):
        F = np.random.default_rng(seed).normal(0.0, 0.5, (700, 3))
        d = np.random.default_rng(100 + seed).normal(size=3)
        F[400:] += size * d / np.linalg.norm(d)
        be, out = _run_bias(F, jump_ticks=jump_ticks)
        n += be.steps
        if be.steps:   # absorbed in full: the level before the jump is measured from before it
            assert np.linalg.norm(out[500:].mean(axis=0)) < 0.25, (size, seed)
    return n


def test_a_3_n_offset_step_is_absorbed_by_the_mean_over_3_samples_not_by_one_sample():
    """The jump test compares the mean of the newest ``jump_ticks`` samples with the low-passed
    residual: 3 (the default) catch a 3 N step at rest in every one of 20 noise seeds, one sample
    (``jump_ticks=1``: its noise is the sensor's, so the threshold is 3.2 N) in fewer (module
    docstring, step 4; the rule's first one-tick test, 3.9 N, caught at most a third)."""
    assert _steps_absorbed(3.0, 3) == 20 and _steps_absorbed(3.5, 3) == 20
    assert _steps_absorbed(3.0, 1) <= 17
    quiet = _noisy(20000, sigma=0.5)             # 160 s of the session's noise alone: no step
    assert _run_bias(quiet, jump_ticks=3)[0].steps == 0
    for bad in (0, 1.5, True, "3"):
        with pytest.raises(ConfigError, match="jump_ticks: expected a whole number"):
            BiasEstimator(3, DT, jump_ticks=bad)


def test_a_jump_seen_late_is_measured_from_the_level_before_it():
    """The jump test fires up to ``jump_ticks - 1`` ticks after the step; the level before it is the
    mean of the samples before the newer ``jump_ticks``, so the whole step is absorbed."""
    F = _noisy(600, sigma=0.1)
    F[400:] += [3.0, 0.0, 0.0]
    be = BiasEstimator(3, DT)
    for k, f in enumerate(F):
        be.step(f.tolist(), 0.0)
        if k == 418:
            err = abs(be.bias[0] - 3.0)
    assert be.steps == 1 and err < 0.08


def _lagged_bursts(seed):
    """A hesitant hand's force at rest: bursts (period 0.8 s, 60 % on, 10-30 % between) of 3-16 N
    through a 30-80 ms lag, after a 0.3 s ramp, in a random direction, with 0.5 N of noise."""
    t = np.arange(1500) * DT
    rng = np.random.default_rng(200 + seed)
    hi = rng.uniform(3.0, 16.0)
    lo = rng.uniform(0.1, 0.3) * hi
    d = rng.normal(size=3)
    cmd = np.where(t < 4.0, 0.0, np.where(((t - 4.0) % 0.8) < 0.48, hi, lo)) * np.clip((t - 4.0) / 0.3, 0, 1)
    a, v, y = -np.expm1(-DT / rng.uniform(0.03, 0.08)), 0.0, np.zeros_like(t)
    for k, c in enumerate(cmd):
        v += a * (c - v)
        y[k] = v
    return _noisy(len(t), seed=seed) + y[:, None] * d / np.linalg.norm(d)


@pytest.mark.parametrize("shape_test", [True, False])
def test_a_hands_burst_through_its_lag_is_no_offset_step(shape_test):
    """A burst that rises from a pause through the hand's lag can pass the jump test, the flat
    level before it and a flat 0.1 s after it in 0.5 N of noise (the 3-sample rule of 2026-12-21
    took five of them for steps in one held-out session). The shape test (a one-tick step must fit
    better than any lag of 25 ms or more) absorbs none, here even with the tank's and h's quiet
    tests left out (h = 0, no energy); without it some are absorbed."""
    absorbed = sum(_run_bias(_lagged_bursts(seed), shape_test=shape_test)[0].steps for seed in range(60))
    assert (absorbed == 0) if shape_test else (absorbed >= 1)


@pytest.mark.parametrize("rest_check", [True, False])
def test_the_fall_of_a_weak_hands_burst_is_no_offset_step(monkeypatch, rest_check):
    """A weak hesitant hand (bursts of 3.6-3.9 N, down to 0.4-0.5 N between, through its 50 ms lag)
    whose burst falls while the quiet tests hold: the jump, both flat levels and the shape test can
    pass, but the level before the fall is no rest, so it is no offset step. Without that check the
    fall is absorbed, and after the let-go the estimate's error would push like a force."""
    if not rest_check:
        monkeypatch.setattr(BiasEstimator, "_at_rest", lambda self, base: True)
    t = np.arange(1500) * DT
    absorbed = 0
    for seed in (380, 469):
        rng = np.random.default_rng(200 + seed)
        hi = rng.uniform(3, 16)
        lo = rng.uniform(0.1, 0.3) * hi
        d = rng.normal(size=3)
        a = -np.expm1(-DT / rng.uniform(0.045, 0.055))
        bursts = np.where(((t - 4.0) % 0.8) < 0.48, hi, lo)
        cmd = np.where(t < 4.0, 0.0, bursts) * np.clip((t - 4.0) / 0.3, 0, 1)
        v, y = 0.0, np.zeros_like(t)
        for k, c in enumerate(cmd):
            v += a * (c - v)
            y[k] = v
        F = np.random.default_rng(seed).normal(0, 0.5, (len(t), 3)) + y[:, None] * d / np.linalg.norm(d)
        absorbed += _run_bias(F)[0].steps
    assert (absorbed == 0) if rest_check else (absorbed >= 1)


@pytest.mark.parametrize("flat_before", [True, False])
def test_a_slow_swing_near_its_peak_is_no_offset_step(monkeypatch, flat_before):
    """Near its peak a 1-2 Hz swing of 10 N looks flat for 0.1 s, and the noise lifts its 3-sample
    change over the jump test now and then; the swing was not flat before it, so no window opens.
    Without that check (and the shape test, which a swing's peak may pass) some seeds absorb part
    of the swing."""
    if not flat_before:
        def open_without_check(self, residual):
            k = len(self._hist) - self.jump_ticks
            self._window = [residual]
            self._base = [sum(f[i] for f in self._hist[:k]) / k - self.bias[i] for i in range(3)]
            self._jump_hist = [[f[i] - self.bias[i] for i in range(3)] for f in self._hist]
        monkeypatch.setattr(BiasEstimator, "_open_window", open_without_check)
    t = np.arange(2000) * DT
    absorbed = 0
    for hz in (1.0, 2.0):
        for seed in range(20):
            F = _noisy(2000, seed=seed)
            d = np.random.default_rng(100 + seed).normal(size=3)
            F[500:] += 10.0 * np.sin(2 * np.pi * hz * (t[500:] - t[500]))[:, None] * d / np.linalg.norm(d)
            absorbed += _run_bias(F, shape_test=flat_before)[0].steps
    assert (absorbed == 0) if flat_before else (absorbed >= 1)


def test_a_ramp_a_pulse_and_a_vibration_are_no_offset_step():
    t = np.arange(2000) * DT
    cases = {"strong hand": np.clip((t - 4.0) / 0.1, 0.0, 1.0) * 40.0,            # 3.2 N per tick
             "impact": np.where((t >= 4.0) & (t < 4.02), 40.0, 0.0),
             "vibration": np.where(t >= 4.0, 6.0 * np.sin(2 * np.pi * 12.0 * (t - 4.0)), 0.0)}
    for name, f in cases.items():
        F = _noisy(2000)
        F[:, 0] += f
        be, _ = _run_bias(F)
        assert be.steps == 0 and abs(be.bias[0]) < 0.3, name


def test_a_non_finite_sample_after_a_jump_is_never_absorbed():
    # without the spike filter in front, a NaN can reach the estimator while it judges a jump
    F = _noisy(1000)
    F[500:] += [0.0, -5.0, 0.0]
    F[503, 1] = np.nan
    be, _ = _run_bias(F)
    assert all(np.isfinite(be.bias)) and be.steps == 0


def test_the_jump_threshold_scales_with_the_sensor_noise():
    F = _noisy(2000, sigma=2.0)
    F[500:, 1] += 5.0                            # a 5 N step inside 2 N of noise per axis
    be, _ = _run_bias(F)
    assert be.steps == 0                         # below 5.5 noise units: not told from noise
    assert be.noise == pytest.approx(np.sqrt(2) * 2.0, rel=0.1)   # the change's std per axis
    quiet = _noisy(20000, sigma=0.5)             # 160 s of the session's noise alone
    assert _run_bias(quiet)[0].steps == 0


def test_a_load_that_does_not_answer_is_absorbed_at_the_absorb_rate_whatever_the_tank_says():
    be = BiasEstimator(3, DT, startup_time=0.0)
    F = [0.0, 5.0, 0.0]
    for _ in range(125):  # 1 s of a 5 N step with a full tank: the quiet tests do not learn it
        be.step(F, 0.0, 3.0)
    assert abs(be.bias[1]) < 1e-9
    for _ in range(250):  # 2 s judged "no hand" by a probing gate
        be.step(F, 0.0, 3.0, absorb=True)
    assert be.bias[1] == pytest.approx(5.0, abs=0.05)
    for _ in range(250):  # never faster than absorb_rate, never beyond the clamp
        prev = list(be.bias)
        be.step([0.0, 40.0, 0.0], 1.0, 3.0, absorb=True)
        assert abs(be.bias[1] - prev[1]) <= be.absorb_rate * DT + 1e-12
    assert be.bias[1] == be.max_bias
    with pytest.raises(ConfigError, match="absorb_rate: expected a positive number"):
        BiasEstimator(3, DT, absorb_rate=0.0)


# -- limits -------------------------------------------------------------------------------------


def test_limits_bound_speed_acceleration_and_workspace():
    lim = CommandLimits(max_speed=0.5, max_acceleration=2.0, workspace=([-1, -1, -1], [1, 1, 1]))
    v = limit_command([3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], lim, DT)
    assert v == pytest.approx([2.0 * DT, 0.0, 0.0])  # acceleration first bites
    v = [0.0, 0.0, 0.0]
    x = np.zeros(3)
    path = []
    for _ in range(2000):  # drive at the wall
        v = limit_command([0.5, 0.0, 0.0], v, x, lim, DT)
        x = x + np.array(v) * DT
        path.append((x[0], np.linalg.norm(v)))
    xs, speeds = zip(*path, strict=True)
    assert max(speeds) <= 0.5 + 1e-12 and max(xs) <= 1.0 + 1e-9 and xs[-1] > 0.95
    dv = np.diff([0.0, *speeds])
    assert np.abs(dv).max() <= 1.5 * 2.0 * DT  # a fraction over a dt, at the face only
    assert np.abs(dv[np.array(xs) < 0.9]).max() <= 2.0 * DT + 1e-12
    with pytest.raises(ConfigError):
        CommandLimits(max_speed=-1.0)


def test_the_inlined_bias_step_equals_the_pure_update():
    from lfd_ds.interaction.bias import bias_update

    rng = np.random.default_rng(5)
    be = BiasEstimator(3, DT, startup_time=0.0)
    bias, lp = [0.0] * 3, [0.0] * 3
    a = -math.expm1(-DT / 0.2)
    for k in range(3000):
        f = list(rng.normal(0, 1.5, 3) + [0.02 * k * DT, 0.0, 1.0])
        h = 0.0 if k % 700 < 500 else 0.6
        e = 0.0 if k % 900 < 800 else 0.5
        out = be.step(f, h, e)
        lp = [lp[i] + a * (f[i] - bias[i] - lp[i]) for i in range(3)]
        bias = bias_update(bias, lp, h, DT, rate=0.5, quiet=3.0, h_quiet=0.05, max_bias=10.0, energy=e,
                           energy_quiet=0.2)
        np.testing.assert_allclose(out, [f[i] - bias[i] for i in range(3)], rtol=0, atol=1e-12)
