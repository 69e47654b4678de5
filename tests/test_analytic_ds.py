"""Analytic DS (eqs. 10, 44, 45): values, the DS protocol, stability, and the fast path."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfd_ds import ConfigError, DataError, LinearDS, NullDS, PolarDS, StabilityError
from lfd_ds.ds import GMMDS, SEDS, DynamicalSystem, SupportsAtPoint

A44 = [[-1.5, 1.5], [-2.4, -6.0]]


def test_fig6_ds_is_minus_3x_saturated_at_2():
    ds = LinearDS(-3.0, max_speed=2.0)
    assert ds.dim == 1
    X = np.array([[-2.0], [-0.5], [0.0], [0.5], [2.0 / 3.0], [1.0]])
    np.testing.assert_allclose(ds(X)[:, 0], [2.0, 1.5, 0.0, -1.5, -2.0, -2.0])
    assert ds(np.array([1.0])).shape == (1,)
    assert ds(0.5).shape == (1,)


def test_eq44_is_stable_and_saturated_trajectories_converge():
    ds = LinearDS(A44, max_speed=2.0)
    assert np.all(np.linalg.eigvals(ds.A).real < 0)
    rng = np.random.default_rng(0)
    X = rng.uniform(-5, 5, (20, 2))
    for _ in range(20000):  # 20 s of Euler at 1 ms
        V = ds(X)
        assert np.all(np.linalg.norm(V, axis=1) <= 2.0 + 1e-12)
        X = X + V * 1e-3
    assert np.max(np.linalg.norm(X, axis=1)) < 1e-6


def test_attractor_shift_and_protocol():
    ds = LinearDS(-np.eye(3), attractor=[1.0, 2.0, 3.0])
    np.testing.assert_array_equal(ds(np.array([1.0, 2.0, 3.0])), np.zeros(3))
    np.testing.assert_array_equal(ds.attractor, [1.0, 2.0, 3.0])
    assert ds(np.zeros((7, 3))).shape == (7, 3)
    with pytest.raises(ValueError):
        ds.attractor[0] = 5.0  # read-only
    with pytest.raises(DataError, match=r"\(3,\) or \(N, 3\)"):
        ds(np.zeros((4, 2)))


@settings(max_examples=200, deadline=None)
@given(x=st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3), vmax=st.sampled_from([None, 0.1, 2.0]))
def test_fast_path_is_bitwise_equal_to_the_vectorised_call(x, vmax):
    A = [[-1.0, 0.3, 0.2], [-0.7, -2.0, 0.1], [0.0, 0.4, -0.5]]
    ds = LinearDS(A, attractor=[0.1, -0.2, 0.3], max_speed=vmax)
    fast = ds.at_point(x)
    assert fast == ds(np.array(x)).tolist()
    assert fast == ds(np.array([x, x]))[1].tolist()


def test_non_hurwitz_matrices_are_refused_unless_asked():
    with pytest.raises(StabilityError, match="Hurwitz"):
        LinearDS([[0.0, 1.0], [-1.0, 0.0]])  # a centre: eigenvalues on the imaginary axis
    LinearDS([[1.0]], check_stability=False)
    with pytest.raises(ConfigError):
        LinearDS(np.zeros((2, 3)))
    with pytest.raises(ConfigError):
        LinearDS(-1.0, max_speed=0.0)
    with pytest.raises(ConfigError):
        LinearDS(-np.eye(2), attractor=[0.0])


def test_null_ds():
    ds = NullDS(3)
    assert ds.attractor is None and ds.dim == 3
    np.testing.assert_array_equal(ds(np.ones((4, 3))), np.zeros((4, 3)))
    assert ds.at_point([1.0, 2.0, 3.0]) == [0.0, 0.0, 0.0]
    with pytest.raises(ConfigError):
        NullDS(0)


def test_polar_pair_rotates_both_ways_around_a_limit_cycle():
    f1, f2 = PolarDS.pair()
    assert f1.angular_velocity == 10.0 and f2.angular_velocity == -10.0
    x = np.array([0.03, 0.01])
    v1, v2 = f1(x), f2(x)
    assert x[0] * v1[1] - x[1] * v1[0] > 0  # counter-clockwise
    assert x[0] * v2[1] - x[1] * v2[0] < 0  # clockwise
    # on the cycle: purely tangential at omega r0
    on = np.array([0.022, 0.0])
    np.testing.assert_allclose(f1(on), [0.0, 10.0 * 0.022], atol=1e-15)
    for start in ([0.001, 0.0], [0.1, -0.05]):
        X = np.array(start)
        for _ in range(2000):  # 2 s, radial time constant 1/15 s
            X = X + f1(X) * 1e-3
        assert np.linalg.norm(X) == pytest.approx(0.022, abs=1e-4)
    np.testing.assert_array_equal(f1.attractor, [0.0, 0.0])  # the centre of the cycle
    assert f1.radius == 0.022
    np.testing.assert_array_equal(f1(np.zeros(2)), [0.0, 0.0])


@settings(max_examples=100, deadline=None)
@given(x=st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=2))
def test_polar_fast_path_is_bitwise_equal(x):
    ds = PolarDS(-4.0, 7.0, 0.1, center=[0.2, -0.1])
    assert ds.at_point(x) == ds(np.array(x)).tolist()
    assert ds(np.array([x] * 3)).shape == (3, 2)


def test_polar_center_shift_and_spiral_sink():
    ds = PolarDS(2.0, 5.0, 0.0, center=[1.0, 1.0])
    X = np.array([1.5, 0.5])
    for _ in range(5000):
        X = X + ds(X) * 1e-3
    np.testing.assert_allclose(X, [1.0, 1.0], atol=1e-6)
    with pytest.raises(ConfigError):
        PolarDS(radial_gain=0.0)
    with pytest.raises(DataError):
        ds.at_point([1.0])


def test_every_ds_follows_the_protocols():
    field = GMMDS([1.0], [[0.0, 0.0]], [np.eye(2)], [-np.eye(2)], attractor=np.zeros(2), P=np.eye(2))
    for ds in (LinearDS(A44), NullDS(3), PolarDS(), field):
        assert isinstance(ds, DynamicalSystem) and isinstance(ds, SupportsAtPoint), ds
    assert not isinstance(SEDS(), DynamicalSystem)       # unfitted: no dim, no attractor yet
    assert not isinstance(np.zeros(2), DynamicalSystem)
