"""check_stability: each check passes on a stable field and fails on its own kind of defect."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lfd_ds import SEDS, check_stability
from lfd_ds.ds.certificate import rollout_to_attractor
from lfd_ds.ds.gmm_ds import GMMDS
from lfd_ds.errors import DataError
from lfd_ds.testing import true_field_2d


def _field(A, b=None, P=None, **kw):
    A = np.asarray(A, float)
    K = len(A)
    return GMMDS(np.ones(K), np.zeros((K, 2)) + np.arange(K)[:, None], np.stack([np.eye(2)] * K), A, b,
                 attractor=np.zeros(2), P=np.eye(2) if P is None else P, **kw)


def _check(report, name):
    return next(c for c in report.checks if c.name.startswith(name))


def test_stable_field_passes_every_check():
    report = check_stability(true_field_2d())
    assert report.certified and report.ok and bool(report)
    assert all(c.passed for c in report.checks)
    assert len(report.lmi_max_eigenvalues) == 2 and max(report.lmi_max_eigenvalues) < 0
    assert report.lmi_margins == [-v for v in report.lmi_max_eigenvalues]
    assert max(report.equilibrium_residuals) <= report.equilibrium_tolerance
    assert report.sampled["worst_rate_near"] < 0 and report.sampled["worst_rate_far"] < 0
    assert report.rollouts["n_random_converged"] == report.rollouts["n_random"] == 16
    text = report.summary()
    assert text.startswith("stability certificate: CERTIFIED") and "[FAIL]" not in text
    assert str(report) == text
    json.dumps(report.to_dict())


def test_positive_lmi_eigenvalue_fails():
    # Hurwitz but A + A^T indefinite: stable, yet not certified by P = I
    report = check_stability(_field([[[-1.0, 6.0], [0.0, -1.0]]]))
    assert not report.certified
    assert not _check(report, "A_k^T P").passed
    assert report.lmi_max_eigenvalues[0] > 0
    assert "NOT CERTIFIED" in report.summary() and "[FAIL] A_k^T P" in report.summary()


def test_margin_is_half_of_epsilon_for_a_fitted_model():
    X = np.linspace([2.0, 1.0], [0.0, 0.0], 100)
    model = SEDS(n_components=1, epsilon=0.3).fit(X, -X, attractor=[0.0, 0.0])
    report = check_stability(model)
    assert report.required_margin == pytest.approx(0.15)
    assert report.certified
    assert not check_stability(model, min_margin=10.0).certified


def test_wrong_offset_fails_the_equilibrium_check():
    report = check_stability(_field([-np.eye(2)], b=[[0.1, 0.0]]))
    assert not _check(report, "b_k = -A_k x*").passed and not report.certified


def test_indefinite_p_fails():
    report = check_stability(_field([-np.eye(2)], P=np.diag([1.0, -1.0])))
    assert not _check(report, "Lyapunov matrix P").passed and not report.certified


def test_missing_p_is_reported_not_raised():
    field = GMMDS([1.0], [[0.0, 0.0]], [np.eye(2)], [-np.eye(2)], attractor=np.zeros(2))
    report = check_stability(field)
    assert not report.certified and "expected a Lyapunov matrix" in report.summary()
    with pytest.raises(DataError, match="expected a fitted SEDS model"):
        check_stability(object())


class _BrokenFarAway(GMMDS):
    """Certified parameters, but an evaluation that goes wrong far from the data."""

    def predict(self, X):
        V = super().predict(X)
        X2 = np.atleast_2d(X)
        bad = np.linalg.norm(X2, axis=1) > 1e3
        V2 = np.atleast_2d(V).copy()
        V2[bad] = np.nan
        return V2 if np.ndim(X) == 2 else V2[0]


def test_the_sampled_check_tests_the_implementation_far_away():
    f = true_field_2d()
    broken = _BrokenFarAway(f.priors, f.means, f.covariances, f.A, f.b, f.attractor, f.P)
    report = check_stability(broken)
    assert _check(report, "A_k^T P").passed          # the parameters are fine ...
    assert not _check(report, "dV/dt").passed         # ... the evaluation is not
    assert report.sampled["n_nonfinite"] > 0 and not report.certified


def test_too_slow_a_model_fails_the_practical_rollouts():
    X = np.linspace([2.0, 1.0], [0.0, 0.0], 100)
    model = SEDS(n_components=1).fit(X, -X, attractor=[0.0, 0.0])
    model.training_ = dict(model.training_, time_scale_s=0.01)  # claim the demos took 10 ms
    report = check_stability(model)
    assert not _check(report, "rollouts from the demonstration starts").passed
    assert _check(report, "rollouts from random points").passed  # within the guaranteed horizon
    assert not report.certified


def test_reports_are_seeded():
    f = true_field_2d()
    a, b = check_stability(f, random_state=5), check_stability(f, random_state=5)
    c = check_stability(f, random_state=6)
    assert a.to_dict() == b.to_dict()
    assert a.rollouts["max_time_random_s"] != c.rollouts["max_time_random_s"]


def test_rollout_matches_the_analytic_convergence_time():
    field = _field([-2.0 * np.eye(2)])
    ro = rollout_to_attractor(field.predict, np.array([[1.0, 0.0], [0.0, -3.0]]), np.zeros(2), 1e-2, 100.0)
    assert ro["converged"].all() and not ro["diverged"].any()
    expected = np.log(np.array([1.0, 3.0]) / 1e-2) / 2.0
    np.testing.assert_allclose(ro["time_s"], expected, rtol=0.06)


def test_rollout_flags_divergence():
    field = GMMDS([1.0], [[0.0, 0.0]], [np.eye(2)], [np.eye(2)], attractor=np.zeros(2), P=np.eye(2))
    ro = rollout_to_attractor(field.predict, np.array([[1.0, 0.0]]), np.zeros(2), 1e-2, 1e3)
    assert not ro["converged"].any() and ro["diverged"].all()


def test_lyapunov_step_control_stalls_where_v_cannot_decrease():
    field = GMMDS([1.0], [[0.0, 0.0]], [np.eye(2)], [np.eye(2)], attractor=np.zeros(2), P=np.eye(2))
    ro = rollout_to_attractor(field.predict, np.array([[1.0, 0.0]]), np.zeros(2), 1e-2, 1e3, P=np.eye(2))
    assert ro["stalled"].all() and not ro["converged"].any() and not ro["diverged"].any()
    stable = _field([-2.0 * np.eye(2)])
    ro = rollout_to_attractor(stable.predict, np.array([[1.0, 0.0]]), np.zeros(2), 1e-2, 100.0, P=np.eye(2))
    assert ro["converged"].all() and ro["time_s"][0] == pytest.approx(np.log(100) / 2, rel=0.06)
