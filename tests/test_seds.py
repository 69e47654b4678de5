"""SEDS: recovery of known fields, certification, determinism, input validation, solver errors."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from lfd_ds import SEDS
from lfd_ds.data.demos import Demonstration, DemoSet
from lfd_ds.ds import linear_systems
from lfd_ds.ds.certificate import StabilityReport, check_stability, rollout_to_attractor
from lfd_ds.ds.gmm_ds import GMMDS
from lfd_ds.errors import ConfigError, DataError, SolverError, StabilityError
from lfd_ds.testing import ATTRACTOR_2D, demos_2d, demos_3d, rollout_demo, true_field_2d, true_field_3d


@pytest.fixture(scope="module")
def fitted_2d():
    demos = demos_2d()
    return SEDS().fit_demos(demos), demos


# -- the synthetic ground truth (lfd_ds.testing) -------------------------------------------------


def test_true_fields_are_certified():
    for field in (true_field_2d(), true_field_3d()):
        report = check_stability(field)
        assert report.certified, report.summary()


def test_demonstrations_end_at_the_attractor():
    for demos, att in ((demos_2d(), ATTRACTOR_2D), (demos_3d(n=3), true_field_3d().attractor)):
        ends = demos.end_points()
        extent = np.ptp(np.concatenate([d.positions for d in demos]), axis=0).max()
        assert np.max(np.linalg.norm(ends - att, axis=1)) < 0.02 * extent


# -- recovery -------------------------------------------------------------------------------------


def test_recovers_a_known_stable_linear_system():
    A = np.array([[-1.0, 1.5], [-1.5, -2.0]])           # A + A^T = diag(-2, -4)
    att = np.array([1.0, 2.0])
    field = GMMDS([1.0], [att], [np.eye(2)], [A], attractor=att, P=np.eye(2))
    starts = att + np.array([[3.0, 0.0], [0.0, 3.0], [-2.0, 2.0], [2.0, -3.0]])
    demos = [rollout_demo(field, s, 0.01, 4.0) for s in starts]
    X = np.concatenate([d.positions for d in demos])
    V = np.concatenate([d.velocities for d in demos])
    model = SEDS(n_components=1).fit(X, V, attractor=att)
    np.testing.assert_allclose(model.A_[0], A, atol=1e-4)
    np.testing.assert_allclose(model.b_[0], -A @ att, atol=1e-3)
    np.testing.assert_allclose(model.P_, np.eye(2), atol=1e-6)  # the data needs nothing but P = I
    assert model.stability_report_.certified


def test_recovers_a_known_mixture_field_on_held_out_starts(fitted_2d):
    model, demos = fitted_2d
    truth = true_field_2d()
    rng = np.random.default_rng(11)
    starts = np.array([-2.5, 1.5]) + 0.3 * rng.normal(size=(4, 2))
    held_out = [rollout_demo(truth, s, 0.02, 6.0) for s in starts]
    X = np.concatenate([d.positions for d in held_out])
    err = np.linalg.norm(model(X) - truth(X), axis=1)
    speed = np.linalg.norm(truth(X), axis=1)
    assert np.mean(err) < 0.05 * np.mean(speed), (np.mean(err), np.mean(speed))
    # and reproduces the motion: rollouts end at the attractor, close to the true ones
    for d in held_out[:2]:
        sim = rollout_demo(model, d.positions[0], 0.02, 6.0)
        gap = np.linalg.norm(sim.positions - d.positions, axis=1)
        assert gap.max() < 0.1 * np.ptp(d.positions, axis=0).max()
        assert np.linalg.norm(sim.positions[-1] - ATTRACTOR_2D) < 0.02


def test_three_d_robot_like_data():
    demos = demos_3d()
    X, _ = demos.stacked()
    assert X.shape[0] > 9000
    model = SEDS().fit_demos(demos)
    truth = true_field_3d()
    assert model.dim == 3 and model.A_.shape[1:] == (3, 3)
    assert model.stability_report_.certified
    Xs = X[::7]
    rel = np.mean(np.linalg.norm(model(Xs) - truth(Xs), axis=1)) / np.mean(np.linalg.norm(truth(Xs), axis=1))
    assert rel < 0.1  # the fitted mixture differs from the true one; K = 1 gives about 0.3
    assert model.fit_info_["n_gmm_samples"] <= 1000 < model.fit_info_["n_samples"]
    assert model.training_["frame"] == "base" and model.training_["n_demos"] == 25


def test_one_dimensional_data():
    t = np.linspace(0, 5, 300)
    x = 2.0 * np.exp(-1.5 * t)
    model = SEDS().fit(x, -1.5 * x, attractor=[0.0])
    assert model.dim == 1
    np.testing.assert_allclose(model(np.array([[1.0]])), [[-1.5]], rtol=1e-3)


# -- the estimator contract ---------------------------------------------------------------------


def test_sklearn_contract_and_fit_info(fitted_2d):
    model, _ = fitted_2d
    params = model.get_params()
    assert params["n_components"] == "bic" and params["lyapunov"] == "learned"
    twin = clone(model)
    assert not hasattr(twin, "A_")
    with pytest.raises(NotFittedError):
        twin.predict(np.zeros((1, 2)))
    info = model.fit_info_
    lo, hi = model.n_components_range
    assert lo <= info["n_components"] == model.n_components_ <= hi
    assert [k for k, _ in info["bic"]] == list(range(lo, lo + len(info["bic"])))
    assert info["status"] == "optimal" and info["solver"] == "CLARABEL"
    assert set(info["timings_s"]) >= {"mixture", "lyapunov", "linear_systems", "certificate", "total"}
    assert model.A_.shape == (model.n_components_, 2, 2) and model.b_.shape == (model.n_components_, 2)
    assert model.attractor_.shape == (2,) and model.P_.shape == (2, 2)
    x = np.array([-1.0, 0.5])
    assert model(x).shape == (2,) and model.at_point(list(x)) == pytest.approx(list(model(x)))


def test_fixed_k_identity_and_given_lyapunov_matrix():
    X, V = demos_2d(n=4).stacked()
    m = SEDS(n_components=3, lyapunov="identity").fit(X, V, attractor=ATTRACTOR_2D)
    assert m.n_components_ == 3 and np.array_equal(m.P_, np.eye(2))
    assert np.all(np.linalg.eigvalsh(m.A_ + np.swapaxes(m.A_, 1, 2)).max(axis=1) <= -0.5e-3)
    P = np.array([[1.5, 0.2], [0.2, 0.5]])
    m = SEDS(n_components=2, lyapunov=P).fit(X, V, attractor=ATTRACTOR_2D)
    np.testing.assert_array_equal(m.P_, P)
    assert m.stability_report_.certified


def test_max_speed_is_applied_and_certified():
    X, V = demos_2d(n=4).stacked()
    m = SEDS(max_speed=0.8).fit(X, V, attractor=ATTRACTOR_2D)
    assert np.linalg.norm(m(X), axis=1).max() <= 0.8 + 1e-12
    assert m.stability_report_.certified


def test_same_seed_same_model():
    X, V = demos_2d(n=5, noise=0.05).stacked()
    linear_systems._linear_systems_program.cache_clear()   # a freshly compiled program ...
    a = SEDS(random_state=3, max_gmm_samples=500).fit(X, V, attractor=ATTRACTOR_2D)
    b = SEDS(random_state=3, max_gmm_samples=500).fit(X, V, attractor=ATTRACTOR_2D)  # ... and a reused one
    for name in ("A_", "b_", "P_", "means_", "covariances_", "priors_"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-12)
    np.testing.assert_allclose(a(X), b(X), rtol=0, atol=1e-12)


def test_default_attractor_is_the_last_sample():
    X, V = demos_2d(n=3).preprocessed().stacked()
    m = SEDS(n_components=2).fit(X, V)
    np.testing.assert_array_equal(m.attractor_, X[-1])


# -- bad data -------------------------------------------------------------------------------------


def _xv(n=50):
    X = np.linspace([1.0, 1.0], [0.0, 0.0], n)
    return X, -X


@pytest.mark.parametrize("mutate, match", [
    (lambda X, V: (np.where(np.arange(len(X))[:, None] == 3, np.nan, X), V), "X: expected finite values"),
    (lambda X, V: (X, np.hstack([V, V])), "X_dot: expected shape"),
    (lambda X, V: (X[:, :, None], V), "X: expected an array of shape"),
    (lambda X, V: (X[:5], V[:5]), "at least 10 samples, found 5"),
    (lambda X, V: (X, 0 * V), "non-zero velocities"),
    (lambda X, V: (X, np.where(np.arange(len(X))[:, None] == 7, np.inf, V)), "X_dot: expected finite"),
])
def test_bad_arrays_are_refused_with_a_clear_message(mutate, match):
    X, V = mutate(*_xv())
    with pytest.raises(DataError, match=match):
        SEDS().fit(X, V, attractor=[0.0, 0.0])


def test_bad_attractor_and_hyper_parameters():
    X, V = _xv()
    with pytest.raises(DataError, match="attractor: expected 2 finite values"):
        SEDS().fit(X, V, attractor=[0.0, 0.0, 0.0])
    with pytest.raises(ConfigError, match="features"):
        SEDS(features="velocity").fit(X, V, attractor=[0.0, 0.0])
    with pytest.raises(ConfigError, match="n_components"):
        SEDS(n_components=0).fit(X, V, attractor=[0.0, 0.0])
    with pytest.raises(ConfigError, match="epsilon"):
        SEDS(epsilon=-1.0).fit(X, V, attractor=[0.0, 0.0])
    with pytest.raises(ConfigError, match="positive-definite"):
        SEDS(lyapunov=-np.eye(2)).fit(X, V, attractor=[0.0, 0.0])


def test_demonstrations_without_a_common_attractor_are_refused():
    demos = list(demos_2d(n=3))
    far = demos[0].shifted([1.0, 0.0])
    with pytest.raises(DataError, match="do not end at a common attractor"):
        SEDS().fit_demos(DemoSet(demos + [far]))


def test_demonstrations_with_zero_velocities_are_refused():
    t = np.linspace(0, 1, 20)
    still = Demonstration(t, np.ones((20, 2)), np.zeros((20, 2)))
    with pytest.raises(DataError, match="non-zero velocities"):
        SEDS().fit_demos(DemoSet([still]))
    with pytest.raises(DataError, match="expected a DemoSet"):
        SEDS().fit_demos([still])


def test_nan_and_short_demonstrations_are_refused_by_demoset():
    t = np.linspace(0, 1, 20)
    x = np.ones((20, 2))
    x[4, 1] = np.nan
    with pytest.raises(DataError, match="positions: expected finite values"):
        Demonstration(t, x)
    with pytest.raises(DataError, match="at least 5 samples"):
        Demonstration(t[:3], np.ones((3, 2)))


# -- solver and certificate failures --------------------------------------------------------------


def _fake_status(monkeypatch, status: str, break_lmi: bool = False):
    original = cp.Problem.solve

    def fake(self, *args, **kwargs):
        out = original(self, *args, **kwargs)
        if break_lmi:
            for v in self.variables():
                if v.value is not None and v.value.ndim == 2 and v.value.shape[1] != v.value.shape[0]:
                    v.value = np.abs(v.value) + 1.0   # positive-definite A_k: the LMI fails
        self._status = status
        return out

    monkeypatch.setattr(cp.Problem, "solve", fake)


@pytest.mark.parametrize("status", ["infeasible", "unbounded", "infeasible_inaccurate", "solver_error"])
def test_solver_error_carries_the_status(monkeypatch, status):
    X, V = _xv()
    _fake_status(monkeypatch, status)
    with pytest.raises(SolverError) as err:
        SEDS(n_components=1).fit(X, V, attractor=[0.0, 0.0])
    assert err.value.status == status and err.value.solver == "CLARABEL"
    assert status in str(err.value)


def test_optimal_inaccurate_is_kept_only_with_the_margin(monkeypatch):
    X, V = demos_2d(n=3).stacked()
    _fake_status(monkeypatch, "optimal_inaccurate")
    m = SEDS(n_components=2).fit(X, V, attractor=ATTRACTOR_2D)
    assert m.fit_info_["status"] == "optimal_inaccurate" and m.stability_report_.certified
    monkeypatch.undo()
    _fake_status(monkeypatch, "optimal_inaccurate", break_lmi=True)
    with pytest.raises(SolverError) as err:
        SEDS(n_components=2, lyapunov="identity").fit(X, V, attractor=ATTRACTOR_2D)
    assert err.value.status == "optimal_inaccurate" and "margin" in str(err.value)


def test_solver_failure_inside_cvxpy_becomes_solver_error(monkeypatch):
    def boom(self, *args, **kwargs):
        raise cp.error.SolverError("numerical trouble")

    monkeypatch.setattr(cp.Problem, "solve", boom)
    X, V = _xv()
    with pytest.raises(SolverError) as err:
        SEDS(n_components=1).fit(X, V, attractor=[0.0, 0.0])
    assert err.value.status == "solver_error"


def test_a_failed_certificate_raises_and_leaves_the_estimator_unfitted(monkeypatch):
    import lfd_ds.ds.certificate as certificate

    def failing(model, **kwargs):
        return StabilityReport(False, [certificate.CheckResult("forced", False, "for the test")], 1, 2)

    monkeypatch.setattr(certificate, "check_stability", failing)
    X, V = _xv()
    model = SEDS(n_components=1)
    with pytest.raises(StabilityError, match="forced: for the test") as err:
        model.fit(X, V, attractor=[0.0, 0.0])
    assert not err.value.report.certified and isinstance(err.value.field, GMMDS)
    assert not hasattr(model, "ds_") and not hasattr(model, "A_")
    with pytest.raises(NotFittedError):
        model.predict(X)


def test_compiled_program_is_reused():
    linear_systems._linear_systems_program.cache_clear()
    X, V = demos_2d(n=3).stacked()
    SEDS(n_components=2).fit(X, V, attractor=ATTRACTOR_2D)
    SEDS(n_components=2, random_state=1).fit(X, V, attractor=ATTRACTOR_2D)
    info = linear_systems._linear_systems_program.cache_info()
    assert info.misses == 1 and info.hits == 1


# -- property: whatever the data, a returned model is certified and converges ---------------------


@st.composite
def demonstrations(draw):
    d = draw(st.integers(1, 3))
    n = draw(st.integers(1, 4))
    seed = draw(st.integers(0, 2**16))
    rng = np.random.default_rng(seed)
    att = rng.normal(size=d)
    out = []
    for _ in range(n):
        T = int(rng.integers(30, 120))
        s = np.linspace(0, 1, T)
        x0 = att + rng.normal(scale=2.0, size=d)
        bend = rng.normal(scale=1.5, size=d)            # may move away from x* first
        X = att + (x0 - att) * (1 - s)[:, None] ** 2 + bend * (np.sin(np.pi * s) * (1 - s))[:, None]
        out.append(Demonstration(s * T * 0.01, X))
    return DemoSet(out)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(demos=demonstrations())
def test_any_returned_model_is_certified_and_converges(demos):
    try:
        model = SEDS(n_components_range=(1, 4), max_gmm_samples=300).fit_demos(demos)
    except (DataError, SolverError, StabilityError):
        return  # refused with a typed error: allowed
    assert model.stability_report_.certified
    starts = demos.start_points()
    extent = model.training_["extent"]
    ro = rollout_to_attractor(model.predict, starts, model.attractor_, 0.02 * extent,
                              horizon=200 * model.training_["time_scale_s"])
    assert ro["converged"].all(), ro["final_distance"]


def test_fitted_model_far_field_and_pickling(fitted_2d):
    import pickle

    model, _ = fitted_2d
    rng = np.random.default_rng(9)
    U = rng.normal(size=(500, 2))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    for r in (1e3, 1e6):
        X = model.attractor_ + r * U
        V = model(X)
        assert np.all(np.isfinite(V))
        D = X - model.attractor_
        assert np.all(np.einsum("ni,ij,nj->n", D / r, model.P_, V / r) < 0)   # V decreases
    clone_ = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(clone_(U), model(U))
