"""Stage 3 of :class:`~lfd_ds.ds.seds.SEDS`: the stable linear systems for fixed mixing weights.

One convex program (cvxpy + Clarabel), compiled once per (K, d) and reused through
``cp.Parameter`` (:func:`fit_linear_systems`; the program is in the SEDS module docstring).
cvxpy is imported when a program is built, not with this module: only fitting needs it,
and loading, checking or driving a model stays free of its import time.
"""

from __future__ import annotations

import functools

import numpy as np

from lfd_ds.ds.lyapunov import solve_checked
from lfd_ds.errors import SolverError

__all__ = ["fit_linear_systems"]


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

