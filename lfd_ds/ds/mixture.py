"""Stage 1 of :class:`~lfd_ds.ds.seds.SEDS`: the Gaussian mixture over positions and directions.

scikit-learn's ``GaussianMixture`` clusters the features ``[x, beta * s * x_dot / |x_dot|]``
(:func:`mixture_features`); K is fixed or chosen by BIC (:func:`fit_mixture`). A fitted
mixture is stored in model files as its weights, means and covariances and rebuilt from
them by :func:`mixture_from_arrays` (see the SEDS module docstring for the design).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from sklearn.mixture import GaussianMixture

from lfd_ds.errors import DataError

__all__ = ["mixture_features", "fit_mixture", "mixture_from_arrays"]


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



def mixture_from_arrays(weights: npt.ArrayLike, means: npt.ArrayLike,
                        covariances: npt.ArrayLike) -> GaussianMixture:
    """A fitted full-covariance ``GaussianMixture`` from its parameters (no EM is run).

    Parameters
    ----------
    weights : array-like, shape (K,)
    means : array-like, shape (K, D)
    covariances : array-like, shape (K, D, D)
        Symmetric positive definite.

    Returns
    -------
    sklearn.mixture.GaussianMixture
        ``predict_proba``, ``score_samples``, ... give what the original mixture gave.

    Raises
    ------
    DataError
        If the covariances are not positive definite.
    """
    w, m, c = (np.asarray(v, float) for v in (weights, means, covariances))
    gmm = GaussianMixture(n_components=len(w), covariance_type="full")
    gmm.weights_, gmm.means_, gmm.covariances_ = w, m, c
    try:
        chol = np.linalg.cholesky(c)
    except np.linalg.LinAlgError:
        raise DataError("feature mixture: expected positive-definite covariances") from None
    gmm.precisions_cholesky_ = np.swapaxes(np.linalg.inv(chol), 1, 2)
    gmm.precisions_ = gmm.precisions_cholesky_ @ np.swapaxes(gmm.precisions_cholesky_, 1, 2)
    gmm.converged_, gmm.n_iter_, gmm.n_features_in_ = True, 0, m.shape[1]
    return gmm
