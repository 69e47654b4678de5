"""GMMDS: the mixture-of-linear-systems field, its posteriors, far field and fast path."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from lfd_ds.ds.gmm_ds import GMMDS
from lfd_ds.errors import DataError
from lfd_ds.testing import true_field_2d, true_field_3d


def _reference(field: GMMDS, X: np.ndarray) -> np.ndarray:
    """The textbook formula, written independently (fine near the data only)."""
    dens = np.stack([p * multivariate_normal(m, c).pdf(X)
                     for p, m, c in zip(field.priors, field.means, field.covariances, strict=True)], axis=1)
    gamma = dens / dens.sum(axis=1, keepdims=True)
    return np.einsum("nk,kij,nj->ni", gamma, field.A, X) + gamma @ field.b


@pytest.mark.parametrize("make", [true_field_2d, true_field_3d])
def test_matches_the_textbook_formula_near_the_data(make):
    field = make()
    rng = np.random.default_rng(1)
    X = field.means[rng.integers(field.n_components, size=200)] + 0.3 * rng.normal(size=(200, field.dim))
    np.testing.assert_allclose(field(X), _reference(field, X), rtol=1e-10, atol=1e-12)
    g = field.posteriors(X)
    assert g.shape == (200, field.n_components)
    np.testing.assert_allclose(g.sum(axis=1), 1.0, rtol=1e-12)
    assert np.all(g >= 0)


def test_single_point_fast_path_agrees_with_the_batch():
    field = true_field_3d()
    X = np.random.default_rng(2).normal(size=(50, 3))
    batch = field(X)
    single = np.stack([field(x) for x in X])
    np.testing.assert_allclose(single, batch, rtol=1e-12, atol=1e-14)
    assert field(X[0]).shape == (3,)
    assert field.at_point(list(X[0])) == pytest.approx(list(batch[0]), rel=1e-12)


def test_equilibrium_is_the_attractor():
    field = true_field_2d()
    np.testing.assert_allclose(field(field.attractor), 0.0, atol=1e-15)


@pytest.mark.parametrize("scale", [1e3, 1e6, 1e200])
def test_far_field_is_finite_and_decreases_v(scale):
    field = true_field_2d()
    rng = np.random.default_rng(3)
    U = rng.normal(size=(100, 2))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    X = field.attractor + scale * U
    V = field(X)
    assert np.all(np.isfinite(V))
    g = field.posteriors(X)
    assert np.all(np.isfinite(g)) and np.allclose(g.sum(axis=1), 1.0)
    # dV/dt = 2 (x - x*)^T P f(x) < 0, normalised to avoid overflow at 1e200
    D = (X - field.attractor) / scale
    assert np.all(np.einsum("ni,ni->n", D, V / scale) < 0)
    for x in X[:5]:  # the fast path too
        v = field(x)
        assert np.all(np.isfinite(v)) and ((x - field.attractor) / scale) @ (v / scale) < 0


def test_far_field_follows_the_slowest_decaying_component():
    # component 0 is wide along x, component 1 wide along y
    A = np.array([-np.eye(2), -2 * np.eye(2)])
    field = GMMDS([0.5, 0.5], [[0.0, 0.0], [0.0, 0.0]], [np.diag([4.0, 0.1]), np.diag([0.1, 4.0])], A,
                  attractor=np.zeros(2))
    assert field.posteriors(np.array([1e4, 1.0]))[0] == pytest.approx(1.0)
    assert field.posteriors(np.array([1.0, 1e4]))[1] == pytest.approx(1.0)
    np.testing.assert_allclose(field(np.array([1e4, 0.0])), [-1e4, 0.0])
    np.testing.assert_allclose(field(np.array([[0.0, 1e250]])), [[0.0, -2e250]])


def test_max_speed_saturates_the_norm_and_keeps_the_direction():
    free = true_field_2d()
    sat = free.with_max_speed(0.5)
    X = np.random.default_rng(4).normal(scale=3.0, size=(300, 2))
    Vf, Vs = free(X), sat(X)
    speed = np.linalg.norm(Vs, axis=1)
    assert speed.max() <= 0.5 + 1e-12
    fast = np.linalg.norm(Vf, axis=1) > 0.5
    assert fast.any() and (~fast).any()
    np.testing.assert_allclose(Vs[~fast], Vf[~fast])
    cos = np.einsum("ni,ni->n", Vs[fast], Vf[fast]) / (speed[fast] * np.linalg.norm(Vf[fast], axis=1))
    np.testing.assert_allclose(cos, 1.0, rtol=1e-12)
    assert np.linalg.norm(sat(X[0])) <= 0.5 + 1e-12


def test_lyapunov_function_and_its_derivative():
    field = true_field_2d()
    X = np.random.default_rng(5).normal(size=(100, 2))
    D = X - field.attractor
    np.testing.assert_allclose(field.lyapunov(X), np.sum(D * D, axis=1))
    assert np.all(field.lyapunov_derivative(X) < 0)


@pytest.mark.parametrize("bad", [np.array([np.nan, 0.0]), np.array([[0.0, np.inf]]), np.zeros(3),
                                 np.zeros((4, 3))])
def test_bad_positions_are_refused(bad):
    with pytest.raises(DataError, match="X|x"):
        true_field_2d()(bad)


def test_invalid_parameters_are_refused():
    ok = dict(priors=[1.0], means=[[0.0, 0.0]], covariances=[np.eye(2)], A=[-np.eye(2)], attractor=[0.0, 0.0])
    GMMDS(**ok)
    with pytest.raises(DataError, match="positive-definite"):
        GMMDS(**{**ok, "covariances": [np.diag([1.0, -1.0])]})
    with pytest.raises(DataError, match="symmetric"):
        GMMDS(**{**ok, "covariances": [[[1.0, 0.5], [0.0, 1.0]]]})
    with pytest.raises(DataError, match="priors"):
        GMMDS(**{**ok, "priors": [0.0]})
    with pytest.raises(DataError, match="A"):
        GMMDS(**{**ok, "A": [np.eye(3)]})
    with pytest.raises(DataError, match="finite"):
        GMMDS(**{**ok, "A": [[[np.nan, 0], [0, -1]]]})
    with pytest.raises(DataError, match="neither"):
        GMMDS(**{k: v for k, v in ok.items() if k != "attractor"})
    with pytest.raises(DataError, match="max_speed"):
        GMMDS(**ok, max_speed=-1.0)


def test_parameters_are_read_only_and_the_field_pickles():
    field = true_field_3d()
    with pytest.raises(ValueError):
        field.A[0, 0, 0] = 1.0
    clone = pickle.loads(pickle.dumps(field))
    X = np.random.default_rng(6).normal(size=(20, 3))
    np.testing.assert_array_equal(clone(X), field(X))
