"""Learning the Lyapunov matrix P: it must make data compatible that P = I cannot explain."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from lfd_ds import SEDS
from lfd_ds.ds.gmm_ds import GMMDS
from lfd_ds.ds.lyapunov import learn_lyapunov_matrix, lyapunov_violations, solve_checked
from lfd_ds.errors import DataError, SolverError
from lfd_ds.testing import rollout_demo

# Hurwitz (eigenvalues -1, -1) but A + A^T = [[-2, 4], [4, -2]] is indefinite: trajectories
# move away from x* in the Euclidean sense before they converge.
A_SHEAR = np.array([[-1.0, 4.0], [0.0, -1.0]])


def _shear_data():
    field = GMMDS([1.0], [[0.0, 0.0]], [np.eye(2)], [A_SHEAR], attractor=np.zeros(2))
    starts = np.array([[0.0, 1.0], [0.5, 1.0], [-1.0, 0.6], [1.0, -0.8], [0.0, -1.0]])
    demos = [rollout_demo(field, s, 0.01, 8.0) for s in starts]
    return np.concatenate([d.positions for d in demos]), np.concatenate([d.velocities for d in demos])


def test_learned_p_explains_data_that_the_identity_cannot():
    X, V = _shear_data()
    P, info = learn_lyapunov_matrix(X, V, np.zeros(2))
    assert info["violations_identity"] > 0.1
    assert info["violations"] < 0.02
    assert lyapunov_violations(P, X, V, np.zeros(2)) == info["violations"]
    assert np.trace(P) == pytest.approx(2.0) and np.allclose(P, P.T)
    assert np.linalg.eigvalsh(P).min() >= 0.1 - 1e-9


def test_learned_p_lets_seds_fit_what_the_seds_conditions_cannot():
    X, V = _shear_data()
    learned = SEDS(n_components=1).fit(X, V, attractor=[0.0, 0.0])
    identity = SEDS(n_components=1, lyapunov="identity").fit(X, V, attractor=[0.0, 0.0])
    err_l = np.mean(np.linalg.norm(learned(X) - V, axis=1))
    err_i = np.mean(np.linalg.norm(identity(X) - V, axis=1))
    assert err_l < 0.25 * err_i, (err_l, err_i)
    assert learned.stability_report_.certified and identity.stability_report_.certified


def test_floor_bounds_the_condition_number():
    X, V = _shear_data()
    for floor in (0.3, 0.05):
        P, _ = learn_lyapunov_matrix(X, V, np.zeros(2), floor=floor)
        assert np.linalg.eigvalsh(P).min() >= floor - 1e-9


def test_radial_data_keeps_the_identity():
    X = np.random.default_rng(0).normal(size=(200, 3))
    P, info = learn_lyapunov_matrix(X, -2.0 * X, np.zeros(3))
    np.testing.assert_allclose(P, np.eye(3), atol=1e-6)
    assert info["violations"] == 0.0


def test_one_dimension_and_bad_input():
    P, info = learn_lyapunov_matrix(np.ones((10, 1)), -np.ones((10, 1)), [0.0])
    assert P.shape == (1, 1) and P[0, 0] == 1.0 and info["status"] == "trivial"
    with pytest.raises(DataError, match="floor"):
        learn_lyapunov_matrix(np.ones((10, 2)), np.ones((10, 2)), [0.0, 0.0], floor=2.0)
    with pytest.raises(DataError, match="expected X, X_dot"):
        learn_lyapunov_matrix(np.ones((10, 2)), np.ones((10, 3)), [0.0, 0.0])


def test_solve_checked_raises_with_the_status():
    x = cp.Variable()
    problem = cp.Problem(cp.Minimize(x), [x >= 1, x <= 0])
    with pytest.raises(SolverError) as err:
        solve_checked(problem, "toy program", "CLARABEL")
    assert err.value.status == "infeasible" and "toy program" in str(err.value)
    problem = cp.Problem(cp.Minimize(x), [x >= 1])
    status, seconds = solve_checked(problem, "toy", "CLARABEL")
    assert status == "optimal" and seconds >= 0 and x.value == pytest.approx(1.0)
