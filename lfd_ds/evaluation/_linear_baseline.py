"""A one-component stable linear DS: the floor any learner should beat on LASA.

``x_dot = A (x - x*)``, with A fitted by least squares and then projected (in the
Frobenius norm) onto ``A + A^T <= -2 margin I``: the skew-symmetric part of A is kept and
the eigenvalues of its symmetric part are clipped at ``-margin``. The Lyapunov function
``V = |x - x*|^2`` then certifies global asymptotic stability (the condition of
Khansari-Zadeh & Billard 2011 with a single component). Used by the LASA benchmark's
tests and as ``lfd-ds bench lasa --learner linear``; it is not a public API.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import DataError

__all__ = ["StableLinearDS"]


@dataclass(frozen=True)
class LinearStabilityReport:
    """``certified`` when the largest eigenvalue of A + A^T is below zero."""

    certified: bool
    max_eig_sym: float


class StableLinearDS:
    """Least-squares linear DS projected to ``A + A^T <= -2 margin I``.

    Parameters
    ----------
    margin : float
        Required decay rate of V = |x - x*|^2 per unit |x - x*|^2, in 1/s.
    random_state : int, optional
        Unused (the fit is deterministic); accepted for the benchmark's factory protocol.
    """

    def __init__(self, margin: float = 1e-3, random_state: int | None = None):
        self.margin = margin
        self.random_state = random_state

    def get_params(self, deep: bool = True) -> dict:
        return {"margin": self.margin, "random_state": self.random_state}

    def fit(self, X: npt.ArrayLike, X_dot: npt.ArrayLike, attractor: npt.ArrayLike | None = None
            ) -> StableLinearDS:
        """Fit A on (N, d) positions and velocities; the attractor defaults to the origin."""
        X = np.asarray(X, dtype=float)
        V = np.asarray(X_dot, dtype=float)
        if X.ndim != 2 or X.shape != V.shape or len(X) <= X.shape[1]:
            raise DataError(f"fit: expected X and X_dot of the same shape (N, d) with N > d, "
                            f"found {X.shape} and {V.shape}")
        att = np.zeros(X.shape[1]) if attractor is None else np.asarray(attractor, float).reshape(-1)
        AT, *_ = np.linalg.lstsq(X - att, V, rcond=None)
        A = AT.T
        S, W = 0.5 * (A + A.T), 0.5 * (A - A.T)
        lam, Q = np.linalg.eigh(S)
        S = (Q * np.minimum(lam, -self.margin)) @ Q.T
        self.A_ = S + W
        self.attractor_ = att
        self.fit_info_ = {"n_components": 1, "projected": bool(np.any(lam > -self.margin))}
        return self

    def predict(self, X: npt.ArrayLike) -> np.ndarray:
        """Velocities (N, d) at positions (N, d)."""
        return (np.asarray(X, dtype=float) - self.attractor_) @ self.A_.T

    def check_stability(self) -> LinearStabilityReport:
        """The certificate: eig(A + A^T) < 0."""
        top = float(np.max(np.linalg.eigvalsh(self.A_ + self.A_.T)))
        return LinearStabilityReport(certified=top < 0.0, max_eig_sym=top)
