"""Gated admittance: eq. 3 / 9, minimum compliance (13-15), gains (16-17), directional damping (41-42)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfd_ds import Admittance, ConfigError, DataError
from lfd_ds.interaction.admittance import admittance_step, min_compliance

DT = 1e-3


def _settle(adm, force, steps=5000, **kw):
    for _ in range(steps):
        v = adm.step(force, **kw)
    return v


def test_step_response_is_the_mass_damper_of_eq3():
    adm = Admittance(1.0, 10.0, DT)
    F = 5.0
    vs = np.array([adm.step([F])[0] for _ in range(1000)])
    t = (np.arange(1000) + 1) * DT
    exact = F / 10.0 * (1 - np.exp(-10.0 * t))
    assert np.max(np.abs(vs - exact)) < 0.5 * F / 10.0 * 10.0 * DT  # first-order Euler error
    assert vs[-1] == pytest.approx(F / 10.0, rel=1e-4)


@pytest.mark.parametrize("h", [0.0, 0.25, 0.5, 1.0])
def test_h_scales_the_input_like_the_variable_admittance_of_eq9(h):
    # eq. 9: (M / h) x'' = -(D / h) x' + F_e, same time constant, steady state h F / D
    adm = Admittance(2.0, 4.0, DT)
    v = _settle(adm, [3.0], h=h, steps=20000)  # time constant M / D = 0.5 s
    assert v[0] == pytest.approx(h * 3.0 / 4.0, abs=1e-9)
    assert adm.ratio == h


def test_h_is_clipped_and_nan_means_no_compliance():
    adm = Admittance(1.0, 10.0, DT)
    assert adm.step([1.0], h=2.0)[0] == pytest.approx(Admittance(1.0, 10.0, DT).step([1.0], h=1.0)[0])
    adm.reset()
    assert adm.step([1.0], h=math.nan)[0] == 0.0


def test_min_compliance_of_eq15():
    assert min_compliance(0.05, 0.1, 0.3) == 0.0
    assert min_compliance(0.2, 0.1, 0.3) == pytest.approx(0.5)
    assert min_compliance(0.5, 0.1, 0.3) == 1.0
    adm = Admittance(1.0, 10.0, DT, min_compliance=(0.1, 0.3))
    adm.step([2.0], h=0.0, speed=0.2)
    assert adm.ratio == pytest.approx(0.5)  # eq. 14: max(h_(v), h)
    adm.step([2.0], h=0.8, speed=0.2)
    assert adm.ratio == pytest.approx(0.8)
    adm.step([2.0], h=0.0, speed=1.0)
    assert adm.ratio == 1.0
    with pytest.raises(ConfigError):
        Admittance(1.0, 10.0, DT, min_compliance=(0.3, 0.1))
    # the robot's speed is required: the admittance's own velocity is zero at rest, where eq. 15
    # would then never switch the minimum compliance on
    with pytest.raises(DataError, match="speed"):
        adm.step([2.0], h=0.0)


def test_direction_gains_of_eq16():
    adm = Admittance(1.0, 10.0, DT, dim=3, gains=[1.0, 0.5, 0.0])
    v = _settle(adm, [2.0, 2.0, 2.0])
    np.testing.assert_allclose(v, [0.2, 0.1, 0.0], atol=1e-9)


def test_state_dependent_gain_of_eq17():
    # compliant only inside the unit disc (Fig. 14's idea)
    H = lambda x: 1.0 if np.linalg.norm(x) < 1.0 else 0.0
    adm = Admittance(1.0, 10.0, DT, dim=2, state_gain=H)
    inside = _settle(adm, [1.0, 0.0], x=np.zeros(2))
    adm.reset()
    outside = _settle(adm, [1.0, 0.0], x=np.array([2.0, 0.0]))
    np.testing.assert_allclose(inside, [0.1, 0.0], atol=1e-9)
    np.testing.assert_array_equal(outside, [0.0, 0.0])
    adm.reset()
    np.testing.assert_array_equal(adm.step([1.0, 0.0]), [0.0, 0.0])  # no position: no compliance
    per_axis = Admittance(1.0, 10.0, DT, dim=2, state_gain=lambda x: np.array([1.0, 0.0]))
    np.testing.assert_allclose(_settle(per_axis, [1.0, 1.0], x=np.zeros(2)), [0.1, 0.0], atol=1e-9)


@pytest.mark.parametrize("direction", [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.3, -0.4, 0.8]])
def test_parallel_and_orthogonal_damping_of_eqs41_42(direction):
    dpar, dperp = 2.0, 20.0
    adm = Admittance(1.0, 10.0, DT, dim=3, damping_parallel=dpar, damping_orthogonal=dperp)
    xt = np.array(direction)
    F = np.array([1.0, 2.0, -1.0])
    v = _settle(adm, F, task_velocity=xt, steps=20000)
    e = xt / np.linalg.norm(xt)
    Q = np.linalg.qr(np.column_stack([e, np.eye(3)]))[0][:, :3]
    Q[:, 0] = e
    D = dperp * np.eye(3) + (dpar - dperp) * np.outer(e, e)  # = Q diag(dpar, dperp, dperp) Q^T
    np.testing.assert_allclose(v, np.linalg.solve(D, F), atol=1e-8)
    # without a task direction the damping is d_perp everywhere
    adm.reset()
    np.testing.assert_allclose(_settle(adm, F, task_velocity=np.zeros(3), steps=20000), F / dperp, atol=1e-8)


def test_velocity_and_acceleration_limits():
    adm = Admittance(1.0, 1.0, DT, dim=2, max_velocity=0.5, max_acceleration=2.0)
    prev = np.zeros(2)
    for _ in range(3000):
        v = adm.step([30.0, 40.0])
        assert np.linalg.norm(v) <= 0.5 + 1e-12
        assert np.linalg.norm(v - prev) <= 2.0 * DT + 1e-12
        prev = v
    assert np.linalg.norm(v) == pytest.approx(0.5)


def test_the_pure_law_matches_the_class():
    adm = Admittance([1.0, 2.0], [10.0, 5.0], DT, gains=[1.0, 0.5])
    v = [0.0, 0.0]
    for k in range(100):
        f = [math.sin(k), math.cos(k)]
        v = admittance_step(v, f, 0.7, [1.0, 0.5], [10.0, 5.0], DT, gains=[1.0, 0.5])
        assert adm.step(f, h=0.7).tolist() == v


def test_non_finite_and_overflowing_inputs_stay_finite():
    adm = Admittance(1e-3, 0.0, DT, dim=2)
    assert np.all(adm.step([np.nan, 1.0]) == 0.0)  # non-finite force: zero input
    for f in ([1e308, 1e308], [-1e308, 1e308]):
        for _ in range(5):
            assert np.all(np.isfinite(adm.step(f)))
    assert adm.faults >= 1


@pytest.mark.parametrize("kwargs, message", [
    (dict(mass=1.0, damping=3000.0, dt=DT), "flips sign"),
    (dict(mass=1.0, damping=10.0, dt=DT, damping_parallel=-1.0), "damping_parallel"),
    (dict(mass=1.0, damping=10.0, dt=DT, state_gain=3.0), "callable"),
    (dict(mass=[1.0, 1.0], damping=[1.0, 2.0], dt=DT, damping_parallel=1.0), "both"),
    (dict(mass=1.0, damping=10.0, dt=DT, dim=2, gains=[1.0]), "gains"),
])
def test_bad_configuration_is_refused(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        Admittance(**kwargs)


@settings(max_examples=100, deadline=None)
@given(forces=st.lists(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=2, max_size=2),
                       min_size=1, max_size=30),
       h=st.floats(allow_nan=True, allow_infinity=True),
       speed=st.floats(allow_nan=True, allow_infinity=True))
def test_output_is_always_finite(forces, h, speed):
    adm = Admittance(0.5, 1.0, DT, dim=2, min_compliance=(0.1, 0.2), damping_parallel=1.0,
                     damping_orthogonal=5.0, max_velocity=2.0)
    for f in forces:
        v = adm.step(f, h=h, task_velocity=np.array(f) if np.all(np.isfinite(f)) else None, speed=speed)
        assert np.all(np.isfinite(v)) and np.linalg.norm(v) <= 2.0 + 1e-12
