"""Learning certified-stable GMM dynamical systems from demonstrations (``SEDS``).

The model is the mixture of linear systems of SEDS (Khansari-Zadeh & Billard 2011 [1]_)
in the LPV-DS form of Figueroa & Billard 2018 [2]_, learned in three convex or
closed-form steps (unlike the original SEDS, which optimises the mixture and the linear
systems jointly with a non-convex solver):

1. **The mixture** (:func:`lfd_ds.ds.mixture.fit_mixture`). scikit-learn's ``GaussianMixture`` clusters the
   features ``[x, beta * s * x_dot / |x_dot|]``: positions plus the velocity *direction*,
   scaled by ``beta`` times the data's spread ``s`` (RMS distance to the mean). As in
   PC-GMM [2]_, segments of a motion that pass close to each other in different
   directions fall in different components, and each component follows one stretch of
   the motion; the speed is left out so that slow and fast parts of one stretch stay
   together. The mixing weights gamma_k(x) use the components' *position* marginals, so
   the field depends on x only. K is chosen by BIC over a bounded range on a seeded
   subsample. A covariance floor (``reg_covar``, relative to s^2) keeps the components
   wide enough for smooth blending, and the position covariances are widened by
   ``covariance_scale`` before they become mixing weights.
2. **The Lyapunov matrix** (:func:`lfd_ds.ds.lyapunov.learn_lyapunov_matrix`): ``P = I``
   (the SEDS conditions) or P fitted to the demonstrated directions (a convex program).
3. **The linear systems** (:func:`lfd_ds.ds.linear_systems.fit_linear_systems`): one convex
   program (cvxpy + Clarabel) with gamma fixed,

   .. math::

       \\min_{A_1..A_K} \\sum_n \\Bigl\\lVert \\sum_k \\gamma_k(x_n) A_k (x_n - x^*)
         - \\dot x_n \\Bigr\\rVert^2 + \\lambda \\sum_k \\lVert A_k \\rVert_F^2
       \\quad\\text{s.t.}\\quad A_k^\\top P + P A_k \\preceq -\\epsilon I,

   with ``b_k = -A_k x*`` substituted (so every linear system, and the field, has its
   equilibrium at x*). The prediction is linear in the entries of the A_k, so the
   residual is reduced to its QR factor once: the program has K d^2 variables whatever
   the number of samples, and it is compiled once per (K, d) and reused (cp.Parameter).

``V = (x - x*)^T P (x - x*)`` then decreases along every trajectory:
``dV/dt = sum_k gamma_k (x - x*)^T (A_k^T P + P A_k)(x - x*) <= -eps |x - x*|^2``, and
:func:`~lfd_ds.ds.certificate.check_stability` checks it before ``fit`` returns.

Model files: :meth:`SEDS.to_state` and :meth:`SEDS.from_state` own their content,
:meth:`SEDS.save` certifies the model and writes it (the bytes are
:mod:`lfd_ds.ds.model_io`'s), :func:`lfd_ds.ds.files.load_model` reads it back and
re-certifies it.

Design notes (LASA benchmark, ``lfd-ds bench lasa``, seed 0; mean test RMSE in mm/s /
mean test DTWD in mm, defaults 4.59 / 1491). Each line changes one default:
``features="position"`` 4.72 / 1622; ``reg_covar=1e-6`` (no floor) 4.92 / 2272 with K at
the top of the range; ``covariance_scale=1`` 4.70 / 1466; ``lyapunov="identity"`` 5.18 /
2701; ``direction_scale=1`` 4.44 / 1502 (seeds 1, 2: DTWD 1664, 1537 against 1523, 1505
for the default). All three changes to the mixture at once (positions only, no floor,
no widening) give 5.38 / 1928, close to the LPV-DS O3 anchor (5.40 / 2139). Printed by
``lfd-ds bench lasa --out DIR --set NAME=VALUE`` when these defaults were chosen; rerun
it after changing the learner. The squared error is kept over LPV-DS O1's sum of norms:
that needs one second-order cone per sample (the program grows with N) and did not
improve the benchmark in a prototype.

References
----------
.. [1] S. M. Khansari-Zadeh and A. Billard, "Learning stable nonlinear dynamical systems
   with Gaussian mixture models", IEEE T-RO 27(5), 943-957, 2011.
.. [2] N. Figueroa and A. Billard, "A physically-consistent Bayesian non-parametric
   mixture model for dynamical system learning", CoRL 2018, PMLR 87:927-946.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator
from sklearn.exceptions import NotFittedError
from threadpoolctl import threadpool_limits

from lfd_ds._io import to_jsonable
from lfd_ds.data.demos import MIN_SAMPLES as DEMO_MIN_SAMPLES
from lfd_ds.data.demos import Demonstration, DemoSet
from lfd_ds.ds import certificate
from lfd_ds.ds.certificate import StabilityReport
from lfd_ds.ds.gmm_ds import GMMDS
from lfd_ds.ds.linear_systems import fit_linear_systems
from lfd_ds.ds.lyapunov import learn_lyapunov_matrix
from lfd_ds.ds.mixture import fit_mixture, mixture_features, mixture_from_arrays
from lfd_ds.ds.model_io import write_model_file
from lfd_ds.errors import ConfigError, DataError, StabilityError

__all__ = ["SEDS", "MODEL_TYPE", "mixture_features", "fit_mixture", "fit_linear_systems"]

#: ``model_type`` of SEDS model files.
MODEL_TYPE = "SEDS"

FEATURES = ("position_direction", "position")
_LEARNED = ("gmm_", "ds_", "priors_", "means_", "covariances_", "A_", "b_", "P_", "attractor_",
            "n_components_", "training_", "fit_info_", "stability_report_")
MIN_SAMPLES = 10


# -- the estimator --------------------------------------------------------------------------------


def _validate(X, X_dot, attractor) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    def arr(name, v):
        try:
            a = np.asarray(v, dtype=float)
        except (TypeError, ValueError) as exc:
            raise DataError(f"{name}: expected a numeric array, found {type(v).__name__}") from exc
        if a.ndim == 1:
            a = a[:, None]
        if a.ndim != 2 or a.shape[1] < 1:
            raise DataError(f"{name}: expected an array of shape (N, d), found shape {np.shape(v)}")
        if not np.all(np.isfinite(a)):
            raise DataError(f"{name}: expected finite values, found "
                            f"{int(np.count_nonzero(~np.isfinite(a)))} NaN or infinite entries")
        return a

    X, X_dot = arr("X", X), arr("X_dot", X_dot)
    if X.shape != X_dot.shape:
        raise DataError(f"X_dot: expected shape {X.shape} like X, found {X_dot.shape}")
    if len(X) < MIN_SAMPLES:
        raise DataError(f"X: expected at least {MIN_SAMPLES} samples, found {len(X)}")
    if not np.any(np.linalg.norm(X_dot, axis=1) > 0):
        raise DataError("X_dot: expected non-zero velocities, found all zero")
    if attractor is None:
        att = X[-1].copy()
    else:
        att = np.asarray(attractor, dtype=float).reshape(-1)
        if att.shape != (X.shape[1],) or not np.all(np.isfinite(att)):
            raise DataError(f"attractor: expected {X.shape[1]} finite values, "
                            f"found {np.ravel(attractor).tolist()}")
    return X, X_dot, att


class SEDS(BaseEstimator):
    """Certified-stable GMM dynamical system learned from demonstrations.

    ``f(x) = sum_k gamma_k(x) A_k (x - x*)`` with a common quadratic Lyapunov function;
    see the module docstring for the three stages. A fitted model is a DS (``model(X)``).

    Parameters
    ----------
    n_components : int or "bic", default "bic"
        K, or chosen by BIC within ``n_components_range``.
    n_components_range : (int, int), default (1, 12)
        Bounds (inclusive) of the BIC sweep.
    features : {"position_direction", "position"}, default "position_direction"
        What the mixture clusters (see :func:`~lfd_ds.ds.mixture.mixture_features`).
    direction_scale : float, default 0.5
        beta, the weight of the velocity direction in the features.
    reg_covar : float, default 1e-2
        Covariance floor of the mixture relative to the total positional variance s^2
        (1e-2: a standard deviation of at least about 0.1 s in every feature).
    covariance_scale : float, default 2.0
        Factor on the position covariances used for the mixing weights.
    lyapunov : {"learned", "identity"} or array-like (d, d), default "learned"
        P: learned from the data (:mod:`lfd_ds.ds.lyapunov`), the identity (the SEDS
        conditions ``A_k + A_k^T < 0``) or given.
    lyapunov_floor : float, default 0.1
        Smallest eigenvalue of a learned P (whose trace is d).
    epsilon : float, default 1e-3
        Stability margin (1/s): ``A_k^T P + P A_k <= -epsilon I``.
    ridge : float, default 1e-6
        Relative ridge on the A_k (a tie-breaker, see
        :func:`~lfd_ds.ds.linear_systems.fit_linear_systems`).
    max_gmm_samples : int, default 1000
        EM (and BIC) run on at most this many samples; stage 3 uses every sample.
    max_speed : float, optional
        Norm saturation of the learned field (velocity units).
    solver : str, default "CLARABEL"
        cvxpy solver of both convex programs.
    solver_options : dict, optional
    random_state : int or None, default 0
        Seeds the subsamples, EM and the certificate's random points.

    Attributes
    ----------
    gmm_ : sklearn.mixture.GaussianMixture
        The mixture over the features (or None in a loaded model without it).
    ds_ : GMMDS
        The learned field.
    priors_ (K,), means_ (K, d), covariances_ (K, d, d)
        The position mixture of the weights gamma_k.
    A_ (K, d, d), b_ (K, d), P_ (d, d), attractor_ (d,)
    n_components_ : int
    training_ : dict
        Data extent, box, time scale, start points, units/frame/task of the data.
    fit_info_ : dict
        Solver, status, solve times, objective, chosen K and the BIC table, the stage
        timings (``timings_s``) and the P fit.
    stability_report_ : StabilityReport
        The certificate checked at the end of ``fit``.

    Examples
    --------
    >>> model = SEDS().fit(X, X_dot, attractor=np.zeros(2))      # doctest: +SKIP
    >>> model(X[:5]); model.save("model.json")                   # doctest: +SKIP
    """

    def __init__(self, n_components="bic", n_components_range=(1, 12), features="position_direction",
                 direction_scale=0.5, reg_covar=1e-2, covariance_scale=2.0, lyapunov="learned",
                 lyapunov_floor=0.1, epsilon=1e-3, ridge=1e-6, max_gmm_samples=1000, max_speed=None,
                 solver="CLARABEL", solver_options=None, random_state=0):
        self.n_components = n_components
        self.n_components_range = n_components_range
        self.features = features
        self.direction_scale = direction_scale
        self.reg_covar = reg_covar
        self.covariance_scale = covariance_scale
        self.lyapunov = lyapunov
        self.lyapunov_floor = lyapunov_floor
        self.epsilon = epsilon
        self.ridge = ridge
        self.max_gmm_samples = max_gmm_samples
        self.max_speed = max_speed
        self.solver = solver
        self.solver_options = solver_options
        self.random_state = random_state

    # -- checks of the hyper-parameters -----------------------------------------------------
    def _check_params(self, d: int, n: int) -> None:
        k = self.n_components
        if k != "bic" and not (isinstance(k, (int, np.integer)) and 1 <= k <= n // 5):
            raise ConfigError(f"n_components: expected 'bic' or an integer in [1, N/5 = {n // 5}], "
                              f"found {k!r}")
        lo, hi = self.n_components_range
        if not (1 <= int(lo) <= int(hi)):
            raise ConfigError(f"n_components_range: expected 1 <= low <= high, "
                              f"found {self.n_components_range}")
        if self.features not in FEATURES:
            raise ConfigError(f"features: expected one of {FEATURES}, found {self.features!r}")
        for name in ("direction_scale", "reg_covar", "covariance_scale", "epsilon"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ConfigError(f"{name}: expected a positive number, found {v!r}")
        if not (isinstance(self.ridge, (int, float)) and self.ridge >= 0):
            raise ConfigError(f"ridge: expected a number >= 0, found {self.ridge!r}")
        if isinstance(self.lyapunov, str) and self.lyapunov not in ("learned", "identity"):
            raise ConfigError(f"lyapunov: expected 'learned', 'identity' or a (d, d) matrix, "
                              f"found {self.lyapunov!r}")

    def _lyapunov_matrix(self, X, X_dot, att) -> tuple[np.ndarray, dict]:
        d = X.shape[1]
        if isinstance(self.lyapunov, str) and self.lyapunov == "identity":
            return np.eye(d), {"kind": "identity"}
        if isinstance(self.lyapunov, str):
            P, info = learn_lyapunov_matrix(X, X_dot, att, floor=self.lyapunov_floor,
                                            random_state=self.random_state, solver=self.solver,
                                            solver_options=self.solver_options)
            return P, {"kind": "learned", **info}
        P = np.asarray(self.lyapunov, dtype=float)
        if P.shape != (d, d) or not np.all(np.isfinite(P)) or not np.allclose(P, P.T):
            raise ConfigError(f"lyapunov: expected a symmetric finite ({d}, {d}) matrix, "
                              f"found shape {P.shape}")
        if np.linalg.eigvalsh(P).min() <= 0:
            raise ConfigError("lyapunov: expected a positive-definite matrix")
        return P, {"kind": "given"}

    # -- fitting ---------------------------------------------------------------------------
    def fit(self, X: npt.ArrayLike, X_dot: npt.ArrayLike, attractor: npt.ArrayLike | None = None,
            *, starts: npt.ArrayLike | None = None, metadata: dict | None = None) -> SEDS:
        """Learn the field from samples.

        Parameters
        ----------
        X, X_dot : array-like, shape (N, d)
            Positions and velocities (d >= 1; a 1-D array is one coordinate).
        attractor : array-like, shape (d,), optional
            x*; by default the last row of ``X`` (the end of the last demonstration when X
            stacks demonstrations that end at the attractor).
        starts : array-like, shape (n, d), optional
            Demonstration start points, for the certificate's rollouts; by default the
            five samples farthest from the attractor.
        metadata : dict, optional
            Recorded in ``training_`` (units, frame, task, source, ...).

        Returns
        -------
        self

        Raises
        ------
        DataError
            On NaN, wrong shapes, too few samples, all-zero velocities or a bad attractor.
        ConfigError
            On bad hyper-parameters.
        SolverError
            When a convex program is not solved (the status is in ``.status``).
        StabilityError
            If the fitted field fails its certificate; the estimator is then left unfitted
            (the failing field is in the error's ``field`` attribute, for diagnosis only).
        """
        # Every step works on small matrices: extra BLAS/OpenMP threads only contend for
        # the cores (k-means inside GaussianMixture ran 10-20x slower on 2 busy cores).
        with threadpool_limits(limits=1):
            return self._fit(X, X_dot, attractor, starts, metadata)

    def _fit(self, X, X_dot, attractor, starts, metadata) -> SEDS:
        t_start = time.perf_counter()
        X, X_dot, att = _validate(X, X_dot, attractor)
        N, d = X.shape
        self._check_params(d, N)
        rs = self.random_state
        # stage 1: the mixture
        t0 = time.perf_counter()
        Z, spread = mixture_features(X, X_dot, self.features, self.direction_scale)
        gmm, bic, n_gmm = fit_mixture(Z, self.n_components, tuple(int(v) for v in self.n_components_range),
                                      self.reg_covar * spread**2, rs, self.max_gmm_samples)
        K = gmm.n_components
        priors = np.maximum(gmm.weights_, 1e-12)
        means = gmm.means_[:, :d].copy()
        covs = gmm.covariances_[:, :d, :d] * self.covariance_scale
        covs = 0.5 * (covs + np.swapaxes(covs, 1, 2))  # exactly symmetric (EM leaves ~1e-19 asymmetry)
        weights_ds = GMMDS(priors, means, covs, np.zeros((K, d, d)), attractor=att)
        t1 = time.perf_counter()
        # stage 2: the Lyapunov matrix
        P, p_info = self._lyapunov_matrix(X, X_dot, att)
        t2 = time.perf_counter()
        # stage 3: the linear systems
        A, a_info = fit_linear_systems(weights_ds.posteriors(X), X, X_dot, att, P, epsilon=self.epsilon,
                                       ridge=self.ridge, solver=self.solver,
                                       solver_options=self.solver_options)
        t3 = time.perf_counter()
        self.gmm_ = gmm
        self.ds_ = GMMDS(priors, means, covs, A, attractor=att, P=P, max_speed=self.max_speed)
        self._set_learned()
        self.training_ = _training_summary(X, X_dot, att, starts, metadata, spread)
        pred = self.ds_.predict(X)
        rmse = float(np.mean(np.sqrt(np.mean((pred - X_dot) ** 2, axis=1))))
        self.fit_info_ = {
            "solver": self.solver, "status": a_info["status"], "solve_time_s": a_info["solve_time_s"],
            "objective": a_info["objective"], "train_rmse": rmse, "n_components": int(K),
            "bic": [[int(k), float(b)] for k, b in bic], "n_samples": int(N), "n_gmm_samples": int(n_gmm),
            "features": self.features, "max_lmi_eigenvalue": a_info["max_lmi_eigenvalue"], "lyapunov": p_info,
            "timings_s": {"mixture": t1 - t0, "lyapunov": t2 - t1, "linear_systems": t3 - t2},
        }
        # the certificate: fit never returns an uncertified model
        t4 = time.perf_counter()
        report = certificate.check_stability(self, random_state=rs)
        t5 = time.perf_counter()
        self.fit_info_["timings_s"].update(certificate=t5 - t4, total=t5 - t_start)
        self.stability_report_ = report
        if not report.certified:
            err = StabilityError(f"the learned DS failed its stability certificate: {report.failures()}",
                                 report=report)
            err.field = self.ds_  # for diagnosis only: the estimator keeps no uncertified model
            for name in _LEARNED:
                self.__dict__.pop(name, None)
            raise err
        return self

    def fit_demos(self, demos, trim_speed: float | str | None = "auto", rtol: float = 0.05) -> SEDS:
        """Fit a :class:`~lfd_ds.data.demos.DemoSet`: checked, shifted to its attractor, start trimmed.

        Each demonstration is translated to end exactly at the attractor (the set's
        ``attractor`` or the mean end point, after checking that the ends agree), then the
        standstill at its *start* is dropped. The standstill at the end is kept: it sits
        at x* with zero velocity, which the model reproduces exactly, whereas trimming it
        would cut trajectories that are still creeping towards x*.

        Parameters
        ----------
        demos : DemoSet
        trim_speed : float, "auto" or None
            Leading samples slower than this are dropped; "auto" is 1 % of the median
            peak speed; None keeps everything.
        rtol : float
            End-point tolerance relative to the motion's extent
            (:meth:`DemoSet.common_attractor`).

        Returns
        -------
        self

        Raises
        ------
        DataError
            If the demonstrations have zero velocities or do not end at a common attractor.
        """
        if not isinstance(demos, DemoSet):
            raise DataError(f"demos: expected a DemoSet, found {type(demos).__name__}")
        demos.check_velocities()
        pre = demos.preprocessed(trim_speed=None, attractor=demos.attractor, rtol=rtol)
        if trim_speed == "auto":
            peaks = [float(np.max(np.linalg.norm(d.velocities, axis=1))) for d in pre]
            trim_speed = 0.01 * float(np.median(peaks))
        kept = [_trim_start(d, trim_speed) for d in pre] if trim_speed is not None else list(pre)
        X = np.concatenate([d.positions for d in kept])
        X_dot = np.concatenate([d.velocities for d in kept])
        meta = {"units": dict(pre.units), "frame": pre.frame, "task": pre.task, "source": pre.source,
                "rate_hz": pre.rate_hz, "n_demos": len(pre), "trim_speed": trim_speed,
                "durations_s": [float(d[-1] - d[0]) for d in (k.times for k in kept)]}
        starts = np.stack([d.positions[0] for d in kept])
        return self.fit(X, X_dot, attractor=pre.attractor, starts=starts, metadata=meta)

    def _set_learned(self) -> None:
        ds = self.ds_
        self.priors_, self.means_, self.covariances_ = ds.priors, ds.means, ds.covariances
        self.A_, self.b_, self.P_, self.attractor_ = ds.A, ds.b, ds.P, ds.attractor
        self.n_components_ = ds.n_components

    # -- the DS protocol ----------------------------------------------------------------------
    def _fitted(self) -> GMMDS:
        ds = getattr(self, "ds_", None)
        if ds is None:
            raise NotFittedError("this SEDS model is not fitted yet: call fit or fit_demos first")
        return ds

    def predict(self, X: npt.ArrayLike) -> np.ndarray:
        """Velocities f(X), shape (N, d) (or (d,) for one point); see :meth:`GMMDS.predict`."""
        return self._fitted().predict(X)

    __call__ = predict

    def at_point(self, x) -> list:
        """f(x) for one point as a list (the controller's fast-path signature)."""
        return self._fitted().predict(np.asarray(x, dtype=float)).tolist()

    @property
    def dim(self) -> int:
        """State dimension d."""
        return self._fitted().dim

    @property
    def attractor(self) -> np.ndarray:
        """x*, shape (d,)."""
        return self._fitted().attractor

    def posteriors(self, X: npt.ArrayLike) -> np.ndarray:
        """Mixing weights gamma_k(X), shape (N, K)."""
        return self._fitted().posteriors(X)

    def check_stability(self, **options) -> StabilityReport:
        """Run the Lyapunov certificate on this fitted model.

        Parameters
        ----------
        **options
            Keyword arguments of :func:`~lfd_ds.ds.certificate.check_stability`
            (``random_state`` defaults to 0 there, not to the model's seed).

        Returns
        -------
        StabilityReport
            Not stored on the model (``stability_report_`` keeps the one from ``fit``).
        """
        return certificate.check_stability(self, **options)

    # -- model files ---------------------------------------------------------------------------
    def to_state(self) -> dict:
        """Everything a model file holds about this fitted model, as plain JSON types.

        Returns
        -------
        dict
            In file order: ``dim``, ``n_components``, ``ds`` (the field's arrays: attractor
            (d,), priors (K,), means (K, d), covariances (K, d, d), A (K, d, d), b (K, d),
            P (d, d), max_speed), ``hyperparameters`` (:meth:`get_params`),
            ``feature_mixture`` (features, weights, means, covariances of ``gmm_``, or None),
            ``training`` and ``fit_info``. The layout is that of
            :mod:`lfd_ds.ds.model_io`; :meth:`from_state` inverts it exactly.

        Raises
        ------
        DataError
            If the model is not fitted.
        """
        ds = getattr(self, "ds_", None)
        if ds is None:
            raise DataError("to_state: expected a fitted model (call fit or fit_demos first)")
        gmm = getattr(self, "gmm_", None)
        feature = None
        if gmm is not None:
            feature = {"features": self.features, "weights": gmm.weights_, "means": gmm.means_,
                       "covariances": gmm.covariances_}
        params = self.get_params(deep=False)
        if not isinstance(params.get("lyapunov"), str):
            params["lyapunov"] = np.asarray(params["lyapunov"], float)
        return to_jsonable({
            "dim": ds.dim, "n_components": ds.n_components,
            "ds": {"attractor": ds.attractor, "priors": ds.priors, "means": ds.means,
                   "covariances": ds.covariances, "A": ds.A, "b": ds.b, "P": ds.P, "max_speed": ds.max_speed},
            "hyperparameters": params, "feature_mixture": feature,
            "training": getattr(self, "training_", {}), "fit_info": getattr(self, "fit_info_", {}),
        })

    @classmethod
    def from_state(cls, state: Mapping) -> SEDS:
        """Rebuild a fitted estimator from :meth:`to_state`'s dict (or a whole model file's).

        The certificate is not run here (see :func:`~lfd_ds.ds.files.load_model`), so the
        result has no ``stability_report_``.

        Parameters
        ----------
        state : mapping
            The fields of :meth:`to_state`; other keys (a file's header) are ignored.
            Unknown hyper-parameters are ignored too (files of other versions).

        Returns
        -------
        SEDS
            Fitted: ``model(X)``, ``A_``, ``gmm_`` (None without a feature mixture), ...

        Raises
        ------
        DataError
            Naming the missing or malformed field (arrays of the wrong shape, covariances
            not positive definite, ``dim`` or ``n_components`` not matching the arrays).
        """
        try:
            return cls._from_state(state)
        except DataError:
            raise
        except (ValueError, TypeError, KeyError, AttributeError, np.linalg.LinAlgError) as exc:
            raise DataError(f"SEDS state: expected the fields written by to_state, found "
                            f"{type(exc).__name__}: {' '.join(str(exc).split())}") from exc

    @classmethod
    def _from_state(cls, state: Mapping) -> SEDS:
        def mapping(key):
            val = state.get(key)
            if not isinstance(val, Mapping):
                found = "none" if val is None else type(val).__name__
                raise DataError(f"expected a field {key!r} holding a mapping, found {found}")
            return val

        if not isinstance(state, Mapping):
            raise DataError(f"SEDS state: expected a mapping, found {type(state).__name__}")
        dsd = mapping("ds")
        missing = [k for k in ("attractor", "priors", "means", "covariances", "A", "b", "P")
                   if dsd.get(k) is None]
        if missing:
            raise DataError(f"ds is missing {missing}")
        ds = GMMDS(dsd["priors"], dsd["means"], dsd["covariances"], dsd["A"], dsd["b"], dsd["attractor"],
                   dsd["P"], dsd.get("max_speed"))
        if state.get("dim") != ds.dim or state.get("n_components") != ds.n_components:
            raise DataError(f"dim/n_components ({state.get('dim')}, {state.get('n_components')}) do not "
                            f"match the arrays ({ds.dim}, {ds.n_components})")
        params = mapping("hyperparameters")
        model = cls()
        known = model.get_params(deep=False)
        model.set_params(**{k: (tuple(v) if k == "n_components_range" else v)
                            for k, v in params.items() if k in known})
        feature = state.get("feature_mixture")
        model.gmm_ = (mixture_from_arrays(feature["weights"], feature["means"], feature["covariances"])
                      if feature else None)
        model.ds_ = ds
        model._set_learned()
        model.training_ = dict(state.get("training") or {})
        model.fit_info_ = dict(state.get("fit_info") or {})
        return model

    def save(self, path: str | os.PathLike) -> Path:
        """Certify the model and write its file atomically (:mod:`lfd_ds.ds.model_io`).

        The model's ``stability_report_`` is reused when it still holds for exactly this
        field and these check options (a model straight from ``fit`` or ``load_model``,
        see :func:`~lfd_ds.ds.certificate.current_report`); otherwise the certificate is
        run again (with ``random_state``) and becomes ``stability_report_``.
        :func:`lfd_ds.ds.files.save_model` is the same for any model type.

        Returns
        -------
        Path

        Raises
        ------
        DataError
            If the model is not fitted.
        StabilityError
            If the model fails its certificate (nothing is written).
        """
        if getattr(self, "ds_", None) is None:
            raise DataError("save: expected a fitted model (call fit or fit_demos first)")
        report = certificate.current_report(self, random_state=self.random_state)
        if not report.certified:
            raise StabilityError(f"refusing to save a model that fails its certificate: {report.failures()}",
                                 report=report)
        self.stability_report_ = report
        return write_model_file(path, MODEL_TYPE, {**self.to_state(), "certificate": report.to_dict()})


def _trim_start(demo, speed: float):
    """``demo`` without its leading samples slower than ``speed`` (at least 5 samples kept)."""
    moving = np.flatnonzero(np.linalg.norm(demo.velocities, axis=1) > speed)
    first = int(moving[0]) if len(moving) else demo.n_samples
    first = min(first, demo.n_samples - DEMO_MIN_SAMPLES)
    if first <= 0:
        return demo
    cut = slice(first, None)
    return Demonstration(demo.times[cut], demo.positions[cut], demo.velocities[cut],
                         None if demo.orientations is None else demo.orientations[cut],
                         None if demo.wrenches is None else demo.wrenches[cut],
                         {k: v[cut] for k, v in demo.extras.items()})


def _training_summary(X, X_dot, att, starts, metadata, spread) -> dict:
    lo, hi = X.min(axis=0), X.max(axis=0)
    extent = float(max(np.max(hi - lo), np.max(np.linalg.norm(X - att, axis=1)), 1e-300))
    speed = np.linalg.norm(X_dot, axis=1)
    moving = speed[speed > 1e-3 * speed.max()]
    if starts is None:
        far = np.argsort(-np.linalg.norm(X - att, axis=1))[:5]
        starts = X[far]
        start_kind = "farthest samples"
    else:
        starts = np.asarray(starts, float).reshape(-1, X.shape[1])
        start_kind = "demonstration starts"
    meta = dict(metadata or {})
    durations = meta.get("durations_s")
    time_scale = float(max(durations)) if durations else float(extent / np.median(moving))
    return {"n_samples": int(len(X)), "box_min": lo.tolist(), "box_max": hi.tolist(), "extent": extent,
            "spread": spread, "median_speed": float(np.median(moving)), "time_scale_s": time_scale,
            "starts": starts.tolist(), "starts_kind": start_kind, **meta}
