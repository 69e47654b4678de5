"""The 3-D paths unrolled for the 1 kHz loop give the same floats, bit for bit, as the n-D code.

Each unrolled path claims "the same operations in the same order"; these tests hold it to that
on fuzzed inputs that reach every branch (limits active and not, non-finite and out-of-range
samples, offset jumps), comparing with the general code (or, where the general code is the same
function, with the loop it replaced). A difference in the last bit would show here before it
shifted a campaign row.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfd_ds.interaction import _tank
from lfd_ds.interaction.admittance import admittance_step
from lfd_ds.interaction.bias import BiasEstimator
from lfd_ds.interaction.limits import (
    CommandLimits,
    _speed_and_acceleration,
    _speed_and_acceleration3,
    limit_command,
)
from lfd_ds.interaction.wrench_filter import SpikeFilter, spike_filter_step


def _same(a, b) -> bool:
    """Equal as floats bit for bit (NaN equals NaN, 0.0 differs from -0.0)."""
    return len(a) == len(b) and all(
        (math.isnan(x) and math.isnan(y)) or (x == y and math.copysign(1, x) == math.copysign(1, y))
        for x, y in zip(a, b, strict=True))


def _vectors(rng, n: int, scale: float) -> list[list[float]]:
    out = (rng.normal(0.0, scale, size=(n, 3)) * rng.choice([0.01, 1.0, 30.0], size=(n, 1))).tolist()
    for k in range(0, n, 97):   # a few non-finite and huge samples
        out[k][k % 3] = [math.nan, math.inf, -math.inf, 1e200][k % 4]
    return out


def _norm_loop(v):
    s = 0.0
    for a in v:
        s += a * a
    return s


def test_mass_damper_step3_equals_the_n_d_step():
    rng = np.random.default_rng(0)
    vel, force = _vectors(rng, 3000, 2.0), _vectors(rng, 3000, 10.0)
    for k in range(3000):
        inv_mass = rng.uniform(0.1, 2.0, 3).tolist()
        damping = rng.uniform(0.0, 60.0, 3).tolist()
        acc_max = [None, 0.5, 50.0][k % 3]
        vel_max = [None, 0.2, 5.0][(k // 3) % 3]
        a = _tank._mass_damper_step3(vel[k], force[k], inv_mass, damping, 1e-3, acc_max, vel_max)
        b = _tank._mass_damper_step_n(vel[k], force[k], inv_mass, damping, 1e-3, acc_max, vel_max)
        assert _same(a, b), (k, a, b)
        assert _same(_tank.mass_damper_step(vel[k], force[k], inv_mass, damping, 1e-3, acc_max, vel_max), b)


def test_clamp_norm_and_sanitize_force_3_d_paths_equal_the_loops():
    rng = np.random.default_rng(1)
    for v in _vectors(rng, 3000, 1.0):
        for limit in (0.05, 1.0, 100.0):
            out = _tank.clamp_norm(list(v), limit)
            s = _norm_loop(v)
            if s <= limit * limit:
                assert out == v or _same(out, v)
            else:
                ref = _tank.clamp_norm(list(v) + [0.0], limit)[:3]   # the 4-D loop: same sum, + 0.0
                assert _same(out, ref)
        for max_force in (None, 5.0, 300.0, 1e200):   # 1e200: the squared range overflows
            f, fault = _tank.sanitize_force(v, max_force)
            finite = all(math.isfinite(a) for a in v)
            bad = not finite or (max_force is not None and _norm_loop(v) > max_force * max_force)
            assert fault == bad
            assert _same(f, [0.0, 0.0, 0.0] if bad else v)


def test_admittance_input_3_d_path_equals_the_n_d_one():
    rng = np.random.default_rng(2)
    vel, force = _vectors(rng, 500, 0.5), _vectors(rng, 500, 10.0)
    for k in range(500):
        ratio = float(rng.uniform(0, 1))
        a = admittance_step(vel[k], force[k], ratio, [1 / 6] * 3, [60.0] * 3, 1e-3)
        b = _tank._mass_damper_step_n(vel[k], [ratio * f for f in force[k]], [1 / 6] * 3, [60.0] * 3, 1e-3,
                                      None, None)
        assert _same(a, b)


def test_speed_and_acceleration3_equals_the_n_d_limits():
    rng = np.random.default_rng(3)
    cmd, prev = _vectors(rng, 4000, 0.5), _vectors(rng, 4000, 0.5)
    for k in range(4000):
        vmax = [0.05, 0.5, 5.0][k % 3]
        a_max = [None, 2.0, 1e4][(k // 3) % 3]
        a = _speed_and_acceleration3(cmd[k], prev[k], vmax, a_max, 1e-3)
        b = _speed_and_acceleration(cmd[k], prev[k], vmax, a_max, 1e-3)
        assert _same(a, b), (k, a, b)
    limits = CommandLimits(0.5, 2.0, ([-0.1, -0.1, -0.1], [0.1, 0.1, 0.1]))
    x = rng.uniform(-0.12, 0.12, size=(4000, 3)).tolist()
    for k in range(4000):
        assert _same(limit_command(cmd[k], prev[k], x[k], limits, 1e-3),
                     limit_command(cmd[k] + [0.0], prev[k] + [0.0], x[k] + [0.0], limits, 1e-3)[:3])


def test_spike_filter_fast_tick_equals_spike_filter_step():
    rng = np.random.default_rng(4)
    samples = rng.normal(0.0, 3.0, size=(6000, 3))
    samples[::37] += rng.choice([-200.0, 200.0], size=(len(samples[::37]), 3))   # spikes
    samples[5::53] += 40.0                                                          # confirmed steps
    samples[3000:3400] = np.linspace(0.0, 210.0, 400)[:, None] * [1.0, 0.3, 1.0]    # out of range slowly
    samples = samples.tolist()
    for k in range(11, 6000, 89):
        samples[k][k % 3] = math.nan
    for jump, max_force in ((25.0, 300.0), (1e200, 1e200)):   # the second: squares that overflow
        filt = SpikeFilter(3, 1e-3, jump=jump, max_force=max_force)
        accepted, pending = [0.0] * 3, None
        for s in samples + [[math.inf, 0.0, 0.0], [1e200, 0.0, 0.0], [0.0, -math.inf, 0.0]]:
            out = filt.step(s)
            ref, accepted, pending, status = spike_filter_step(s, accepted, pending, jump, max_force)
            assert _same(out, ref) and filt.status == status, (s, filt.status, status)
            assert _same(filt._accepted, accepted)


def test_the_jump_tests_change_has_one_float_for_every_path():
    """``_lead2``: the straight-line 3-D path for 3 samples gives the float of the general loop
    (each axis's mean added left to right, the squares axis by axis)."""
    from lfd_ds.interaction.bias import _lead2

    def general(hist, m, n, bias, lp):
        j2 = 0.0
        for i in range(n):
            new = 0.0
            for k in range(m):
                new += hist[len(hist) - m + k][i]
            d = new / m - bias[i] - lp[i]
            j2 += d * d
        return j2

    rng = np.random.default_rng(11)
    for _ in range(3000):
        m = int(rng.integers(1, 6))
        scale = 10.0 ** rng.uniform(-3, 3)
        hist = [tuple(v) for v in rng.normal(0.0, scale, size=(m + int(rng.integers(0, 12)), 3)).tolist()]
        bias, lp = rng.normal(0.0, scale, 3).tolist(), rng.normal(0.0, scale, 3).tolist()
        assert _lead2(hist, m, 3, bias, lp) == general(hist, m, 3, bias, lp)
        wide = [(*h, h[0]) for h in hist]
        b4, l4 = bias + bias[:1], lp + lp[:1]
        assert _lead2(wide, m, 4, b4, l4) == general(wide, m, 4, b4, l4)


@pytest.mark.parametrize("jump_ticks", [1, 3, 4])
@pytest.mark.parametrize("step_time", [0.1, None])
def test_bias_estimator_3_d_tick_equals_the_n_d_tick(step_time, jump_ticks):
    rng = np.random.default_rng(5)
    n = 8000
    force = rng.normal(0.0, 0.5, size=(n, 3)) + [1.0, -2.0, 0.5]
    force[2000:] += [8.0, 0.0, 0.0]          # an offset step (judged, then absorbed)
    force[4000:4600] += [6.0, 3.0, 0.0]      # a push
    force[6000:] += np.linspace(0.0, 2.0, n - 6000)[:, None]   # drift
    h = np.clip(rng.normal(0.0, 0.03, n), 0.0, 1.0)
    energy = np.abs(rng.normal(0.0, 0.1, n))
    fast, slow = (BiasEstimator(3, 1e-3, step_time=step_time, jump_ticks=jump_ticks) for _ in range(2))
    for k in range(n):
        f = force[k].tolist()
        a = fast.step(f, float(h[k]), float(energy[k]))
        if slow.zeroing:
            b = slow.step(f, float(h[k]), float(energy[k]))
        else:
            b = slow._step_n(f, float(h[k]), float(energy[k]), False)
        assert _same(a, b), k
        assert _same(fast.bias, slow.bias) and _same(fast._lp, slow._lp)
    assert fast.steps == slow.steps
    if step_time is not None:
        assert fast.steps >= 1   # the step rule was exercised
