"""GMM-weighted mixture of linear dynamical systems (the model SEDS and LPV-DS learn).

.. math::

    f(x) = \\sum_{k=1}^{K} \\gamma_k(x) \\, (A_k x + b_k), \\qquad
    \\gamma_k(x) = \\frac{\\pi_k \\, \\mathcal N(x \\mid \\mu_k, \\Sigma_k)}
                        {\\sum_j \\pi_j \\, \\mathcal N(x \\mid \\mu_j, \\Sigma_j)}

(eq. 7-9 of Khansari-Zadeh & Billard 2011 [1]_ written as in Figueroa & Billard 2018 [2]_:
the mixing weights are the posteriors of a Gaussian mixture over positions only).

Numerics
--------
The posteriors are computed from log-likelihoods with the log-sum-exp shift, so they are
exact (a convex combination: non-negative, summing to one) at any finite distance from
the data, where the plain formula of the LASA C++ evaluators underflows to 0/0 = NaN
(lasa-code-notes §3.1). The Mahalanobis terms use one stacked matrix product
``X @ M.T - c`` with ``M`` the stacked inverse Cholesky factors, which also makes the
single-point path cheap (about 10-20 microseconds for K <= 15, d = 3).

Far from the data
-----------------
For ``x = x* + s u`` with ``s -> infinity`` the log-likelihood of component k is
``-s^2 u^T Sigma_k^{-1} u / 2 + O(s)``, so the posterior concentrates on the component(s)
whose Gaussian decays slowest along ``u`` (smallest ``u^T Sigma_k^{-1} u``): the field
becomes that component's linear system, and the speed grows linearly with the distance
unless ``max_speed`` caps it. Whatever the weights, ``f`` is a convex combination of the
K linear systems, so when every ``A_k^T P + P A_k <= -eps I`` and ``b_k = -A_k x*`` the
Lyapunov function ``V = (x - x*)^T P (x - x*)`` decreases everywhere, near the data and far
from it (see :mod:`lfd_ds.ds.certificate`). The norm saturation multiplies ``f`` by a
positive scalar, which keeps the sign of ``dV/dt`` and hence the certificate.

References
----------
.. [1] S. M. Khansari-Zadeh and A. Billard, "Learning stable nonlinear dynamical systems
   with Gaussian mixture models", IEEE T-RO 27(5), 943-957, 2011.
.. [2] N. Figueroa and A. Billard, "A physically-consistent Bayesian non-parametric
   mixture model for dynamical system learning", CoRL 2018, PMLR 87:927-946.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import DataError

__all__ = ["GMMDS", "saturate"]

_HUGE = 1e100  # beyond this coordinate size the single-point path takes the s -> inf limit


def _array(name: str, value, shape: tuple) -> np.ndarray:
    arr = np.array(value, dtype=float)  # a private copy
    if arr.shape != shape:
        raise DataError(f"{name}: expected shape {shape}, found {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DataError(f"{name}: expected finite values, found NaN or infinite entries")
    arr.setflags(write=False)
    return arr


def saturate(V: np.ndarray, max_speed: float | None) -> np.ndarray:
    """Scale the rows of ``V`` (N, d) down to norm ``max_speed`` where they exceed it.

    A positive rescaling keeps each velocity's direction, so ``dV/dt`` keeps its sign.
    """
    if max_speed is None:
        return V
    speed = np.linalg.norm(V, axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(speed > max_speed, max_speed / speed, 1.0)
    return V * scale


class GMMDS:
    """A fitted mixture of linear DS, ``f(x) = sum_k gamma_k(x) (A_k x + b_k)``.

    A dynamical system in the package's sense (:class:`~lfd_ds.ds.base.DynamicalSystem`):
    ``ds(X) -> X_dot`` vectorised over (N, d), a single point (d,) giving (d,), with ``dim``
    and ``attractor``; ``at_point`` is its fast path.

    Parameters
    ----------
    priors : array-like, shape (K,)
        Mixture weights pi_k (positive; normalised here).
    means : array-like, shape (K, d)
        Component means mu_k (position units).
    covariances : array-like, shape (K, d, d)
        Symmetric positive-definite component covariances Sigma_k (position units squared).
    A : array-like, shape (K, d, d)
        System matrices (1/s).
    b : array-like, shape (K, d), optional
        Offsets (velocity units); default ``-A_k x*`` (requires ``attractor``).
    attractor : array-like, shape (d,), optional
        The equilibrium x*.
    P : array-like, shape (d, d), optional
        Lyapunov matrix of ``V = (x - x*)^T P (x - x*)`` used by the certificate.
    max_speed : float, optional
        Norm saturation of the output (velocity units); None for none.

    Raises
    ------
    DataError
        On wrong shapes, non-finite values, non-positive priors or covariances that are
        not symmetric positive definite.
    """

    def __init__(self, priors: npt.ArrayLike, means: npt.ArrayLike, covariances: npt.ArrayLike,
                 A: npt.ArrayLike, b: npt.ArrayLike | None = None, attractor: npt.ArrayLike | None = None,
                 P: npt.ArrayLike | None = None, max_speed: float | None = None):
        means_arr = np.asarray(means, dtype=float)
        if means_arr.ndim != 2 or means_arr.shape[0] < 1 or means_arr.shape[1] < 1:
            raise DataError(f"means: expected shape (K, d) with K, d >= 1, found {means_arr.shape}")
        K, d = means_arr.shape
        self.means = _array("means", means_arr, (K, d))
        pri = _array("priors", priors, (K,))
        if np.any(pri <= 0):
            raise DataError(f"priors: expected positive weights, found {pri.tolist()}")
        self.priors = _array("priors", pri / pri.sum(), (K,))
        self.covariances = _array("covariances", covariances, (K, d, d))
        self.A = _array("A", A, (K, d, d))
        self.attractor = None if attractor is None else _array("attractor", attractor, (d,))
        if b is None:
            if self.attractor is None:
                raise DataError("b: expected offsets b_k or an attractor to derive b_k = -A_k x*, "
                                "found neither")
            b = -np.einsum("kij,j->ki", self.A, self.attractor)
        self.b = _array("b", b, (K, d))
        self.P = None if P is None else _array("P", P, (d, d))
        if max_speed is not None:
            max_speed = float(max_speed)
            if not (np.isfinite(max_speed) and max_speed > 0):
                raise DataError(f"max_speed: expected a positive finite speed or None, found {max_speed}")
        self.max_speed = max_speed
        if not np.allclose(self.covariances, np.swapaxes(self.covariances, 1, 2),
                           rtol=1e-10, atol=1e-12 * float(np.max(np.abs(self.covariances)))):
            raise DataError("covariances: expected symmetric matrices")
        try:
            chol = np.linalg.cholesky(self.covariances)
        except np.linalg.LinAlgError:
            raise DataError("covariances: expected positive-definite matrices") from None
        linv = np.linalg.inv(chol)                       # Sigma_k^{-1} = Linv^T Linv
        self._M = linv.reshape(K * d, d)                 # stacked inverse factors
        self._c = np.einsum("kij,kj->ki", linv, self.means).reshape(K * d)
        self._logc = (np.log(self.priors) - np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)
                      - 0.5 * d * np.log(2.0 * np.pi))
        self._Astack = self.A.reshape(K * d, d)
        self._bflat = self.b.reshape(K * d)
        self._K, self._d = K, d

    # -- the DS protocol -----------------------------------------------------------------
    @property
    def dim(self) -> int:
        """State dimension d."""
        return self._d

    @property
    def n_components(self) -> int:
        """Number of linear systems K."""
        return self._K

    def _check(self, X) -> tuple[np.ndarray, bool]:
        X = np.asarray(X, dtype=float)
        single = X.ndim == 1
        if single:
            X = X[None, :]
        if X.ndim != 2 or X.shape[1] != self._d:
            raise DataError(f"X: expected shape (N, {self._d}) or ({self._d},), found {np.shape(X)}")
        if not np.all(np.isfinite(X)):
            raise DataError("X: expected finite positions, found NaN or infinite entries")
        return X, single

    def _log_weights(self, X: np.ndarray) -> np.ndarray:
        """log(pi_k N(x | mu_k, Sigma_k)), shape (N, K); -inf only on overflow."""
        Z = X @ self._M.T - self._c
        q = np.einsum("nkd,nkd->nk", Z.reshape(len(X), self._K, self._d), Z.reshape(len(X), self._K, self._d))
        return self._logc - 0.5 * q

    def _posteriors(self, X: np.ndarray) -> np.ndarray:
        with np.errstate(over="ignore", invalid="ignore"):
            lw = self._log_weights(X)
            top = np.max(lw, axis=1, keepdims=True)
            w = np.exp(lw - top)
            w /= np.sum(w, axis=1, keepdims=True)
        bad = ~np.all(np.isfinite(w), axis=1)
        if np.any(bad):  # |x| so large that the quadratic forms overflow: take the limit
            w[bad] = self._limit_posteriors(X[bad])
        return w

    def _limit_posteriors(self, X: np.ndarray) -> np.ndarray:
        """The s -> infinity limit along X's direction: the slowest-decaying component(s)."""
        D = X[:, None, :] - self.means[None]
        s = np.max(np.abs(D), axis=(1, 2), keepdims=True)
        Z = np.einsum("kij,nkj->nki", self._M.reshape(self._K, self._d, self._d), D / s)
        q = np.sum(Z * Z, axis=2)
        win = q <= q.min(axis=1, keepdims=True) * (1 + 1e-12)
        return win / win.sum(axis=1, keepdims=True)

    def posteriors(self, X: npt.ArrayLike) -> np.ndarray:
        """Mixing weights gamma_k(x).

        Parameters
        ----------
        X : array-like, shape (N, d) or (d,)

        Returns
        -------
        gamma : ndarray, shape (N, K) or (K,)
            Non-negative, each row summing to one.
        """
        X, single = self._check(X)
        g = self._posteriors(X)
        return g[0] if single else g

    def predict(self, X: npt.ArrayLike) -> np.ndarray:
        """Velocities f(X).

        Parameters
        ----------
        X : array-like, shape (N, d) or (d,)
            Positions (finite).

        Returns
        -------
        X_dot : ndarray, shape (N, d) or (d,)
            Velocities, saturated to ``max_speed`` if set.

        Raises
        ------
        DataError
            On a wrong shape or a non-finite position: a NaN never becomes a velocity.
        """
        X = np.asarray(X, dtype=float)
        if X.ndim == 1 and X.shape == (self._d,):
            return self._predict_one(X)
        X, single = self._check(X)
        g = self._posteriors(X)
        AX = (X @ self._Astack.T + self._bflat).reshape(len(X), self._K, self._d)
        V = np.einsum("nk,nkd->nd", g, AX)
        V = saturate(V, self.max_speed)
        return V[0] if single else V

    __call__ = predict

    def at_point(self, x) -> list:
        """f(x) for one point given as a sequence of d floats, as a list (controller fast path)."""
        return self.predict(np.asarray(x, dtype=float).reshape(self._d)).tolist()

    def _predict_one(self, x: np.ndarray) -> np.ndarray:
        """Single-point fast path (the 125 Hz control loop)."""
        if not np.isfinite(x).all():
            raise DataError("x: expected finite positions, found NaN or infinite entries")
        if np.abs(x).max() < _HUGE:
            z = self._M @ x - self._c
            q = (z * z).reshape(self._K, self._d).sum(axis=1)
            lw = self._logc - 0.5 * q
            w = np.exp(lw - lw.max())
            w /= w.sum()
        else:  # so far away that the quadratic forms could overflow
            w = self._limit_posteriors(x[None])[0]
        v = w @ (self._Astack @ x + self._bflat).reshape(self._K, self._d)
        if self.max_speed is not None:
            n = float(np.sqrt(v @ v))
            if n > self.max_speed:
                v = v * (self.max_speed / n)
        return v

    # -- Lyapunov function -------------------------------------------------------------
    def lyapunov(self, X: npt.ArrayLike) -> np.ndarray:
        """``V(x) = (x - x*)^T P (x - x*)``, shape (N,) (needs ``P`` and ``attractor``)."""
        X, single = self._check(X)
        if self.P is None or self.attractor is None:
            raise DataError("lyapunov: expected a model with P and an attractor")
        D = X - self.attractor
        V = np.einsum("ni,ij,nj->n", D, self.P, D)
        return V[0] if single else V

    def lyapunov_derivative(self, X: npt.ArrayLike) -> np.ndarray:
        """``dV/dt = 2 (x - x*)^T P f(x)`` along the field, shape (N,)."""
        X, single = self._check(X)
        if self.P is None or self.attractor is None:
            raise DataError("lyapunov_derivative: expected a model with P and an attractor")
        D = X - self.attractor
        Vd = 2.0 * np.einsum("ni,ij,nj->n", D, self.P, self.predict(X))
        return Vd[0] if single else Vd

    def with_max_speed(self, max_speed: float | None) -> GMMDS:
        """A copy with another norm saturation."""
        return GMMDS(self.priors, self.means, self.covariances, self.A, self.b, self.attractor,
                     self.P, max_speed)

    def __repr__(self) -> str:
        return f"GMMDS(K={self._K}, d={self._d}, max_speed={self.max_speed})"

    def __getstate__(self):
        return {k: getattr(self, k) for k in ("priors", "means", "covariances", "A", "b", "attractor",
                                              "P", "max_speed")}

    def __setstate__(self, state):
        self.__init__(**state)
