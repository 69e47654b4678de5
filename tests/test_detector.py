"""Guidance detector (eqs. 4-8): discrete-time order, tank cap, sensor faults, invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfd_ds import ConfigError, DataError, GuidanceDetector, predicted_release_time
from lfd_ds.interaction import _tank

PAPER = dict(mass=1.0, damping=8.0, tank_size=2.0, trigger=1.0, dissipation=2.0, dt=1e-3)


def _forces(seed=0, T=6000):
    """Noise, a push, a reversal and silence: input power of both signs and a full tank."""
    rng = np.random.default_rng(seed)
    F = rng.normal(0.0, 3.0, T)
    F[1000:3000] += 10.0
    F[3000:3500] -= 12.0
    F[4500:] = 0.0
    return F[:, None]


def _recursion_residual(trace, det, lag):
    """Max |E_k - clip(E_{k-1} + (P_k - h_{k-1} P_o-sample - (1 - h_{k-1}) P_d) dt)| over the trace."""
    E, h, P = trace.energy, trace.h, trace.input_power
    E_prev = np.concatenate([[0.0], E[:-1]])
    h_prev = np.concatenate([[0.0], h[:-1]])
    P_prev = np.concatenate([[0.0], P[:-1]])
    P_out = h_prev * (P_prev if lag else P)
    pred = np.clip(E_prev + (P - P_out - (1 - h_prev) * det.dissipation) * det.dt, 0.0,
                   det.max_fill * det.tank_size)
    return float(np.max(np.abs(pred - E)))


@pytest.mark.parametrize("lag", [False, True])
def test_each_order_satisfies_its_own_recursion_and_not_the_other(lag):
    det = GuidanceDetector(**PAPER, lag_output_power=lag)
    tr = det.run(_forces())
    assert tr.h.max() > 0.9  # the push is detected: both terms matter
    assert _recursion_residual(tr, det, lag) <= 1e-14
    assert _recursion_residual(tr, det, not lag) > 1e-4  # the two orders are distinguishable
    # the rest of one step: Euler virtual admittance, P_i from the fresh velocity, eq. 8, eq. 4
    v_prev = np.concatenate([[[0.0]], tr.virtual_velocity[:-1]])
    F = tr.force
    np.testing.assert_allclose(tr.virtual_velocity, v_prev + (F - 8.0 * v_prev) * 1e-3, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(tr.input_power, (tr.virtual_velocity * F).sum(axis=1))
    np.testing.assert_array_equal(tr.h, np.clip((tr.energy - 1.0) / 1.0, 0.0, 1.0))
    np.testing.assert_array_equal(tr.human_force, tr.h[:, None] * F)
    h_prev = np.concatenate([[0.0], tr.h[:-1]])
    P_prev = np.concatenate([[0.0], tr.input_power[:-1]])
    np.testing.assert_array_equal(tr.output_power, h_prev * (P_prev if lag else tr.input_power))


def test_run_equals_repeated_step_exactly():
    F = _forces(1)
    a = GuidanceDetector(**PAPER)
    tr = a.run(F)
    b = GuidanceDetector(**PAPER)
    hs, es, fh = [], [], []
    for f in F:
        hs.append(b.step(f))
        es.append(b.energy)
        fh.append(b.human_force)
    np.testing.assert_array_equal(tr.h, hs)
    np.testing.assert_array_equal(tr.energy, es)
    np.testing.assert_array_equal(tr.human_force, np.array(fh))
    assert a.h == b.h and a.energy == b.energy


def test_run_continues_from_the_current_state_and_reset_empties():
    det = GuidanceDetector(**PAPER)
    full = GuidanceDetector(**PAPER).run(_forces())
    det.run(_forces()[:2000])
    rest = det.run(_forces()[2000:])
    np.testing.assert_array_equal(rest.energy, full.energy[2000:])
    det.reset()
    assert det.h == 0.0 and det.energy == 0.0 and det.faults == 0
    np.testing.assert_array_equal(det.virtual_velocity, [0.0])


def test_noise_is_rejected_and_a_persistent_push_is_detected():
    rng = np.random.default_rng(3)
    det = GuidanceDetector(**PAPER)
    noise = det.run(rng.normal(0, 6.0, (5000, 1)))  # the paper's N(0, 36)
    assert noise.h.max() == 0.0
    det.reset()
    push = det.run(np.full((2000, 1), 10.0))
    assert 0.4 < push.first_time(0.9) < 0.5
    assert push.h[-1] == pytest.approx(det.h_max)


def test_cap_bounds_h_and_the_release_time_is_the_predicted_one():
    det = GuidanceDetector(**PAPER)
    assert det.h_max == pytest.approx(0.98)
    tr = det.run(np.concatenate([np.full((3000, 1), 10.0), np.zeros((4000, 1))]))
    assert tr.energy.max() == pytest.approx(0.99 * 2.0)
    assert tr.h.max() == pytest.approx(0.98)
    released = tr.t[np.flatnonzero((tr.h == 0) & (tr.t >= 3.0))[0]] - 3.0
    empty = tr.t[np.flatnonzero((tr.energy == 0) & (tr.t >= 3.0))[0]] - 3.0
    # Euler on 1 - h grows by (1 + P_d dt / (E_m - E_t)) per step: continuous-time error ~0.1 %
    assert released == pytest.approx(predicted_release_time(2.0, 1.0, 2.0, None), rel=2e-3, abs=2e-3)
    assert empty == pytest.approx(predicted_release_time(2.0, 1.0, 2.0, None, to_empty=True), rel=2e-3,
                                  abs=2e-3)


def test_without_the_cap_a_full_tank_never_drains():
    # a strong push overshoots E_m: E is clamped to E_m, h = 1 exactly and the dissipation (1 - h) P_d
    # vanishes, so h = 1 is absorbing in the exact equations
    det = GuidanceDetector(**PAPER, max_fill=1.0)
    tr = det.run(np.concatenate([np.full((3000, 1), 200.0), np.zeros((5000, 1))]))
    assert tr.h[2999] == 1.0
    assert np.all(tr.h[3000:] == 1.0)
    # a moderate push approaches h = 1 geometrically; the release then takes ln(1 / (1 - h)) (E_m - E_t) / P_d
    det = GuidanceDetector(**PAPER, max_fill=1.0)
    tr = det.run(np.concatenate([np.full((3000, 1), 10.0), np.zeros((5000, 1))]))
    assert tr.h[2999] > 1 - 1e-9
    assert tr.h[-1] > 0.9  # still engaged 5 s after the release; with the 0.99 cap h is 0 after 1.96 s


def test_non_finite_samples_are_faults_treated_as_zero_force():
    F = _forces(2)
    bad = F.copy()
    idx = [10, 1500, 1501, 2500, 5000]
    bad[idx[0]] = np.nan
    bad[idx[1]] = np.inf
    bad[idx[2]] = -np.inf
    bad[idx[3]] = np.nan
    bad[idx[4]] = np.inf
    zero = F.copy()
    zero[idx] = 0.0
    a = GuidanceDetector(**PAPER)
    ta = a.run(bad)
    tb = GuidanceDetector(**PAPER).run(zero)
    assert a.faults == len(idx)
    np.testing.assert_array_equal(np.flatnonzero(ta.fault), idx)
    np.testing.assert_array_equal(ta.h, tb.h)
    np.testing.assert_array_equal(ta.energy, tb.energy)
    assert np.all(np.isfinite(ta.human_force))
    a.step(np.nan)
    assert a.fault and np.all(a.force == 0.0) and np.all(a.human_force == 0.0)


def test_max_force_marks_out_of_range_samples_as_faults():
    det = GuidanceDetector(**PAPER, dim=2, max_force=50.0)
    det.step([30.0, 40.0])  # norm 50: in range
    assert det.faults == 0
    det.step([30.0, 40.1])
    assert det.faults == 1 and np.all(det.force == 0.0)


def test_huge_finite_forces_cannot_break_the_state():
    det = GuidanceDetector(mass=1e-3, damping=1e-9, tank_size=2.0, trigger=1.0, dissipation=2.0, dt=1e-3,
                           dim=2)
    for f in ([1e308, -1e308], [1e308, 1e308], [-1e308, 1e308], [1e300, 0.0], [0.0, -1e308]):
        h = det.step(f)
        assert math.isfinite(h) and 0.0 <= h <= 1.0
        assert 0.0 <= det.energy <= det.tank_size
        assert np.all(np.isfinite(det.virtual_velocity)) and np.all(np.isfinite(det.human_force))
    assert det.faults >= 1


def test_virtual_velocity_saturation_sets_a_force_floor():
    # with |v| <= 0.3 m/s the input power is at most 0.3 |F|: forces below P_d / 0.3 are never detected
    kw = dict(mass=2.0, damping=2.0, tank_size=4.0, trigger=2.0, dissipation=2.5, dt=4e-3, max_velocity=0.3,
              max_acceleration=2.0)
    assert GuidanceDetector(**kw).run(np.full((5000, 1), 8.0)).h.max() == 0.0  # 2.4 W < 2.5 W
    det = GuidanceDetector(**kw)
    tr = det.run(np.full((5000, 1), 12.0))
    assert tr.h.max() > 0.9
    assert np.abs(tr.virtual_velocity).max() <= 0.3 + 1e-12
    assert np.abs(np.diff(tr.virtual_velocity[:, 0])).max() <= 2.0 * 4e-3 + 1e-12


def test_diagonal_mass_and_damping_in_n_dimensions():
    det = GuidanceDetector(mass=[1.0, 4.0], damping=[8.0, 8.0], tank_size=2.0, trigger=1.0, dissipation=2.0,
                           dt=1e-3)
    assert det.dim == 2
    tr = det.run(np.tile([10.0, 0.0], (2000, 1)))
    det2 = GuidanceDetector(**PAPER)
    tr1 = det2.run(np.full((2000, 1), 10.0))
    np.testing.assert_array_equal(tr.h, tr1.h)  # the x axis alone: same as 1-D with M = 1
    det.reset()
    slow = det.run(np.tile([0.0, 10.0], (2000, 1)))
    assert slow.first_time(0.9) > tr.first_time(0.9)  # heavier virtual mass: slower power build-up


@pytest.mark.parametrize("kwargs, message", [
    (dict(PAPER, trigger=2.0), "trigger"),
    (dict(PAPER, tank_size=-1.0), "tank_size"),
    (dict(PAPER, dissipation=0.0), "dissipation"),
    (dict(PAPER, mass=0.0), "mass"),
    (dict(PAPER, damping=-1.0), "damping"),
    (dict(PAPER, dt=0.0), "dt"),
    (dict(PAPER, damping=3000.0), "flips sign"),
    (dict(PAPER, max_fill=0.4), "max_fill"),
    (dict(PAPER, mass=[1.0, 2.0], damping=[1.0, 2.0, 3.0]), "same dimension"),
    (dict(PAPER, mass=[[1.0, 0.5], [0.5, 1.0]]), "non-diagonal"),
])
def test_bad_parameters_are_refused(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        GuidanceDetector(**kwargs)


def test_bad_force_shapes_are_refused():
    det = GuidanceDetector(**PAPER, dim=3)
    with pytest.raises(DataError, match=r"\(3,\)"):
        det.step([1.0, 2.0])
    with pytest.raises(DataError, match=r"\(T, 3\)"):
        det.run(np.zeros((10, 2)))
    with pytest.raises(DataError):
        det.step("abc")
    with pytest.raises(DataError, match="numeric"):
        det.run([["a", "b", "c"]])


def test_params_round_trip():
    det = GuidanceDetector(**PAPER, lag_output_power=True, max_force=100.0)
    clone = GuidanceDetector(**det.params())
    F = _forces(4)
    np.testing.assert_array_equal(det.run(F).energy, clone.run(F).energy)


_samples = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-50, max_value=50),
    st.sampled_from([0.0, 1e308, -1e308, 1e-308, 20.0, -20.0]),
)


@settings(max_examples=150, deadline=None)
@given(
    mass=st.floats(0.01, 50.0), ratio=st.floats(1e-6, 0.99), tank=st.floats(0.01, 10.0),
    trig_frac=st.floats(0.0, 0.95), diss=st.floats(1e-3, 20.0), lag=st.booleans(),
    max_fill=st.floats(0.96, 1.0), dim=st.integers(1, 3),
    forces=st.lists(st.lists(_samples, min_size=3, max_size=3), min_size=1, max_size=60),
)
def test_invariants_under_any_input(mass, ratio, tank, trig_frac, diss, lag, max_fill, dim, forces):
    dt = 1e-3
    damping = ratio * mass / dt  # any damping with a stable, non-oscillating Euler step
    det = GuidanceDetector(mass, damping, tank, trig_frac * tank, diss, dt, dim=dim, max_fill=max_fill,
                           lag_output_power=lag)
    n_bad = 0
    for f in forces:
        f = f[:dim]
        n_bad += not all(math.isfinite(a) for a in f)
        h = det.step(f)
        assert 0.0 <= h <= 1.0 and h == det.h
        assert 0.0 <= det.energy <= tank
        assert math.isfinite(det.input_power) and math.isfinite(det.output_power)
        assert np.all(np.isfinite(det.human_force)) and np.all(np.isfinite(det.virtual_velocity))
        np.testing.assert_array_equal(det.human_force, det.h * det.force)
    assert det.faults >= n_bad


@settings(max_examples=100, deadline=None)
@given(E=st.floats(-1.0, 3.0), h=st.floats(0.0, 1.0), p=st.floats(-1e308, 1e308), q=st.floats(-1e308, 1e308),
       lag=st.booleans())
def test_tank_update_never_leaves_its_bounds(E, h, p, q, lag):
    e = _tank.tank_update(E, h, p, q, 2.0, 1e-3, 1.98, lag)
    assert 0.0 <= e <= 1.98


def test_numerical_guards_of_the_virtual_admittance():
    """dt D / M must be < 1 (the Euler step flips sign every step above), and a zero damping needs a
    velocity limit (else any constant bias integrates into the tank)."""
    ok = dict(mass=2.0, tank_size=4.0, trigger=2.0, dissipation=2.5, dt=0.008)
    with pytest.raises(ConfigError, match="flips sign"):
        GuidanceDetector(damping=1.5 * 2.0 / 0.008, **ok)             # dt D / M = 1.5 (accepted before)
    GuidanceDetector(damping=0.99 * 2.0 / 0.008, **ok)
    with pytest.raises(ConfigError, match="zero damping"):
        GuidanceDetector(damping=0.0, **ok)
    det = GuidanceDetector(damping=0.0, max_velocity=0.3, **ok)
    # a 1 N offset: with the limit the input power is at most 0.3 W < P_d, the tank never fills
    assert det.run(np.full((5000, 1), 1.0)).h.max() == 0.0
