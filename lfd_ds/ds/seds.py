"""Learning certified-stable GMM dynamical systems from demonstrations (``SEDS``).

The model is the mixture of linear systems of SEDS (Khansari-Zadeh & Billard 2011 [1]_)
in the LPV-DS form of Figueroa & Billard 2018 [2]_, learned in three convex or
closed-form steps (unlike the original SEDS, which optimises the mixture and the linear
systems jointly with a non-convex solver):

1. **The mixture** (:func:`fit_mixture`). scikit-learn's ``GaussianMixture`` clusters the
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
3. **The linear systems** (:func:`fit_linear_systems`): one convex program (cvxpy +
   Clarabel) with gamma fixed,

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

import functools
import os
import time

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator

from lfd_ds.errors import ConfigError, DataError, SolverError, StabilityError
from lfd_ds.ds.gmm_ds import GMMDS
from lfd_ds.ds.lyapunov import learn_lyapunov_matrix, solve_checked

__all__ = ["SEDS", "mixture_features", "fit_mixture", "fit_linear_systems"]

FEATURES = ("position_direction", "position")
_LEARNED = ("gmm_", "ds_", "priors_", "means_", "covariances_", "A_", "b_", "P_", "attractor_",
            "n_components_", "training_", "fit_info_", "stability_report_")
MIN_SAMPLES = 10


# -- stage 1: the mixture -------------------------------------------------------------------------


def mixture_features(X: np.ndarray, X_dot: np.ndarray, features: str = "position_direction",
                     direction_scale: float = 0.5) -> tuple[np.ndarray, float]:
    """The vectors the Gaussian mixture clusters.

    Parameters
    ----------
    X, X_dot : ndarray, shape (N, d)
    features : {"position_direction", "position"}
    direction_scale : float
        beta: weight of the unit velocity direction relative to the positional spread.

    Returns
    -------
    Z : ndarray, shape (N, d) or (N, 2d)
        ``X`` or ``[X, beta * s * X_dot / |X_dot|]`` (zero direction where the speed is 0).
    spread : float
        s, the RMS distance of the positions to their mean (position units).
    """
    spread = float(np.sqrt(np.sum(np.var(X, axis=0))))
    spread = spread if spread > 0 else 1.0
    if features == "position":
        return X, spread
    speed = np.linalg.norm(X_dot, axis=1, keepdims=True)
    moving = speed > 1e-9 * max(float(speed.max()), 1e-300)
    U = np.where(moving, X_dot / np.where(moving, speed, 1.0), 0.0)
    return np.hstack([X, direction_scale * spread * U]), spread


def fit_mixture(Z: np.ndarray, n_components, k_range: tuple[int, int], reg_covar: float,
                random_state: int | None, max_samples: int = 1000, patience: int = 3):
    """Gaussian mixture with K fixed or chosen by BIC over ``k_range`` (inclusive).

    Parameters
    ----------
    Z : ndarray, shape (N, D)
        Features (see :func:`mixture_features`).
    n_components : int or "bic"
    k_range : (int, int)
        Smallest and largest K tried by the BIC sweep; capped at N // 10.
    reg_covar : float
        Added to the covariance diagonals (absolute, feature units squared).
    random_state : int or None
        Seeds the subsample and every EM run.
    max_samples : int
        EM runs on at most this many samples (a seeded random subset).
    patience : int
        The sweep stops once K exceeds the best K so far by this much (BIC curves of
        these data are unimodal in practice, so the rest of the range is not needed).

    Returns
    -------
    gmm : sklearn.mixture.GaussianMixture
    bic : list of (int, float)
        The BIC table (K, BIC) on the subsample; one row when K is fixed.
    n_used : int
        Samples EM saw.
    """
    from sklearn.mixture import GaussianMixture

    rng = np.random.default_rng(random_state)
    Zs = Z
    if len(Z) > max_samples:
        Zs = Z[np.sort(rng.choice(len(Z), max_samples, replace=False))]
    seed = int(rng.integers(2**31 - 1))

    def fit(k: int) -> GaussianMixture:
        return GaussianMixture(k, covariance_type="full", reg_covar=reg_covar, max_iter=200, tol=1e-3,
                               n_init=1, random_state=seed).fit(Zs)

    if n_components != "bic":
        gmm = fit(int(n_components))
        return gmm, [(int(n_components), float(gmm.bic(Zs)))], len(Zs)
    lo, hi = k_range
    hi = max(lo, min(hi, len(Zs) // 10))
    best, table = None, []
    for k in range(lo, hi + 1):
        gmm = fit(k)
        bic = float(gmm.bic(Zs))
        table.append((k, bic))
        if best is None or bic < best[0]:
            best = (bic, gmm)
        elif k - best[1].n_components >= patience:
            break
    return best[1], table, len(Zs)


# -- stage 3: the linear systems ------------------------------------------------------------------


@functools.lru_cache(maxsize=64)
def _linear_systems_program(K: int, d: int, solver: str = "CLARABEL"):
    """The compiled-once parametric program for (K, d): returns (problem, W, params)."""
    import cvxpy as cp

    n = K * d
    W = cp.Variable((n, d))                    # W[k d + j, i] = A_k[i, j]
    R = cp.Parameter((n, n), name="R")
    C = cp.Parameter((n, d), name="C")
    P = cp.Parameter((d, d), name="P", symmetric=True)
    eps = cp.Parameter(nonneg=True, name="epsilon")
    cons = []
    for k in range(K):
        A = W[k * d:(k + 1) * d, :].T
        S = A.T @ P + P @ A
        cons.append(0.5 * (S + S.T) << -eps * np.eye(d))
    problem = cp.Problem(cp.Minimize(cp.sum_squares(R @ W - C)), cons)
    # Solve a dummy instance once, so that every real solve takes the same (parametric)
    # code path: the first solve of a fresh problem canonicalises differently, which moved
    # the solution by ~1e-8 and made two fits with the same seed differ.
    R.value, C.value, P.value, eps.value = np.eye(n), np.zeros((n, d)), np.eye(d), 1e-3
    problem.solve(solver=solver)
    return problem, W, {"R": R, "C": C, "P": P, "epsilon": eps}


def fit_linear_systems(gamma: np.ndarray, X: np.ndarray, X_dot: np.ndarray, attractor: np.ndarray,
                       P: np.ndarray, epsilon: float = 1e-3, ridge: float = 1e-6,
                       solver: str = "CLARABEL",
                       solver_options: dict | None = None) -> tuple[np.ndarray, dict]:
    """Stage 2 of SEDS/LPV-DS: the stable linear systems for fixed mixing weights.

    Parameters
    ----------
    gamma : ndarray, shape (N, K)
        Mixing weights of the samples.
    X, X_dot : ndarray, shape (N, d)
        Positions and velocities.
    attractor : ndarray, shape (d,)
    P : ndarray, shape (d, d)
        Lyapunov matrix (symmetric positive definite).
    epsilon : float
        Margin: ``A_k^T P + P A_k <= -epsilon I`` (1/s when P is dimensionless).
    ridge : float
        lambda, relative to the mean squared feature: a tie-breaker for components with
        little data (keeps the program strictly convex, so the solution is unique).
    solver : str
    solver_options : dict, optional

    Returns
    -------
    A : ndarray, shape (K, d, d)
    info : dict
        ``status``, ``solve_time_s`` (compilation of a new (K, d) included),
        ``objective`` (weighted mean squared error relative to the mean squared speed),
        ``max_lmi_eigenvalue`` (largest eigenvalue of any ``A_k^T P + P A_k``).

    Raises
    ------
    SolverError
        With the solver status if the program is not solved to optimality, or if it is
        only ``optimal_inaccurate`` and a component misses half the margin.
    """
    N, K = gamma.shape
    d = X.shape[1]
    D = X - attractor
    Phi = (gamma[:, :, None] * D[:, None, :]).reshape(N, K * d)
    vscale = float(np.sqrt(np.mean(np.sum(X_dot**2, axis=1))))
    norm = 1.0 / (np.sqrt(N) * vscale)
    lam = ridge * N * float(np.mean(Phi**2))  # relative to the mean diagonal of Phi^T Phi
    Phi_a = np.vstack([Phi * norm, np.sqrt(lam) * norm * np.eye(K * d)])
    Y_a = np.vstack([X_dot * norm, np.zeros((K * d, d))])
    Q, R = np.linalg.qr(Phi_a)
    problem, W, par = _linear_systems_program(K, d, solver)
    par["R"].value = R
    par["C"].value = Q.T @ Y_a
    par["P"].value = 0.5 * (P + P.T)
    par["epsilon"].value = float(epsilon)
    status, seconds = solve_checked(problem, f"linear-systems program (K={K}, d={d})", solver, solver_options)
    Wv = np.asarray(W.value, float)
    A = np.stack([Wv[k * d:(k + 1) * d, :].T for k in range(K)])
    lmi = max(float(np.linalg.eigvalsh(a.T @ P + P @ a).max()) for a in A)
    if status != "optimal" and lmi > -0.5 * epsilon:
        raise SolverError(f"linear-systems program (K={K}, d={d}): inaccurate solution misses the "
                          f"stability margin (largest eigenvalue {lmi:.3g} > {-0.5 * epsilon:.3g})",
                          status=status, solver=solver)
    resid = float(np.sum(Y_a**2) - np.sum((Q.T @ Y_a) ** 2))
    return A, {"status": status, "solve_time_s": seconds,
               "objective": float(problem.value) + max(resid, 0.0), "max_lmi_eigenvalue": lmi}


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
        What the mixture clusters (see :func:`mixture_features`).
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
        Relative ridge on the A_k (a tie-breaker, see :func:`fit_linear_systems`).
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
        from threadpoolctl import threadpool_limits

        # Every step works on small matrices: extra BLAS/OpenMP threads only contend for
        # the cores (k-means inside GaussianMixture ran 10-20x slower on 2 busy cores).
        with threadpool_limits(limits=1):
            return self._fit(X, X_dot, attractor, starts, metadata)

    def _fit(self, X, X_dot, attractor, starts, metadata) -> SEDS:
        from lfd_ds.ds.certificate import check_stability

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
        report = check_stability(self, random_state=rs)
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
        from lfd_ds.data.demos import DemoSet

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
            from sklearn.exceptions import NotFittedError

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

    def save(self, path) -> os.PathLike:
        """Write the model file (JSON, see :mod:`lfd_ds.ds.model_io`); refuses an uncertified model."""
        from lfd_ds.ds.model_io import save_model

        return save_model(self, path)


def _trim_start(demo, speed: float):
    """``demo`` without its leading samples slower than ``speed`` (at least 5 samples kept)."""
    from lfd_ds.data.demos import MIN_SAMPLES, Demonstration

    moving = np.flatnonzero(np.linalg.norm(demo.velocities, axis=1) > speed)
    first = int(moving[0]) if len(moving) else demo.n_samples
    first = min(first, demo.n_samples - MIN_SAMPLES)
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
