"""Learning the Lyapunov matrix P of ``V(x) = (x - x*)^T P (x - x*)`` from demonstrations.

A mixture of linear systems certified with ``A_k^T P + P A_k <= -eps I`` can only follow a
demonstrated velocity ``x_dot`` at ``x`` if ``(x - x*)^T P x_dot < 0``: V has to decrease
along the data. With ``P = I`` (the SEDS conditions) this forbids every sample moving away
from the attractor; a ``P`` learned from the data lets the field bend where ``P = I``
cannot (Figueroa & Billard 2018 [1]_, O3; Khansari-Zadeh & Billard 2014 [2]_ for the
idea of fitting the Lyapunov function to the data first).

The program here is convex (a small SDP):

.. math::

    \\min_{P}\\; \\frac{1}{N}\\sum_n \\max\\bigl(0,\\; \\hat u_n^\\top P \\hat w_n\\bigr)
      + \\mu \\, \\lVert P - I \\rVert_F^2
    \\quad\\text{s.t.}\\quad P \\succeq \\delta I, \\quad \\operatorname{tr} P = d

with ``u_n = (x_n - x*)/|x_n - x*|`` and ``w_n = x_dot_n/|x_dot_n|``: the hinge counts
how strongly each sample disagrees with V (normalised, so it weighs directions, not
speeds); the trace fixes the scale (P = I is feasible and ``delta`` bounds the condition
number by ``(d - (d-1) delta) / delta``); the small ``mu`` term picks, among the P that
explain the data equally well, the one closest to the identity, which makes the solution
unique. This replaces the non-convex CLF-DM cost that ds-opt fits with ``fmincon``
(stable-ds-and-lasa.md, A.2) by a convex surrogate in the spirit of the hinge loss of
SunannnSun/dsopt, here over samples rather than cluster means.

cvxpy is imported when a program is solved, not with this module: :mod:`lfd_ds.ds` exports
:func:`learn_lyapunov_matrix` and stays cheap to import (about 0.1 s instead of 0.85 s).

References
----------
.. [1] N. Figueroa and A. Billard, "A physically-consistent Bayesian non-parametric
   mixture model for dynamical system learning", CoRL 2018, PMLR 87:927-946.
.. [2] S. M. Khansari-Zadeh and A. Billard, "Learning control Lyapunov function to ensure
   stability of dynamical system-based robot reaching motions", Robotics and Autonomous
   Systems 62(6), 752-765, 2014.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import DataError, SolverError

__all__ = ["learn_lyapunov_matrix", "lyapunov_violations", "solve_checked"]


def _unit_rows(X: np.ndarray, X_dot: np.ndarray, attractor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    D = X - attractor
    nd, nv = np.linalg.norm(D, axis=1), np.linalg.norm(X_dot, axis=1)
    keep = (nd > 1e-9 * max(float(nd.max()), 1e-300)) & (nv > 1e-9 * max(float(nv.max()), 1e-300))
    return D[keep] / nd[keep, None], X_dot[keep] / nv[keep, None]


def lyapunov_violations(P: npt.ArrayLike, X: npt.ArrayLike, X_dot: npt.ArrayLike,
                        attractor: npt.ArrayLike) -> float:
    """Fraction of samples along which ``V = (x - x*)^T P (x - x*)`` would increase.

    Parameters
    ----------
    P : array-like, shape (d, d)
    X, X_dot : array-like, shape (N, d)
        Positions and velocities.
    attractor : array-like, shape (d,)

    Returns
    -------
    float
        In [0, 1]: samples with ``(x - x*)^T P x_dot > 0`` (these no certified model with
        this P can follow).
    """
    U, W = _unit_rows(np.asarray(X, float), np.asarray(X_dot, float), np.asarray(attractor, float))
    if len(U) == 0:
        return 0.0
    return float(np.mean(np.einsum("ni,ij,nj->n", U, np.asarray(P, float), W) > 0))


def solve_checked(problem, what: str, solver: str, solver_options: dict | None = None):
    """Solve a cvxpy problem and raise :class:`SolverError` unless it is optimal.

    ``optimal_inaccurate`` is returned to the caller (``status`` tells), which decides:
    the learners accept it only when the certificate then passes with its margin.

    Returns
    -------
    status : str
    seconds : float
        Wall-clock time of the solve call (compilation included).
    """
    import cvxpy as cp

    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():  # the status is checked below and reported by the caller
            warnings.filterwarnings("ignore", message="Solution may be inaccurate", category=UserWarning)
            problem.solve(solver=solver, **(solver_options or {}))
    except cp.error.SolverError as exc:
        raise SolverError(f"{what}: the solver failed ({' '.join(str(exc).split())[:200]})",
                          status="solver_error", solver=solver) from exc
    seconds = time.perf_counter() - t0
    status = str(problem.status)
    if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise SolverError(what, status=status, solver=solver)
    return status, seconds


def learn_lyapunov_matrix(X: npt.ArrayLike, X_dot: npt.ArrayLike, attractor: npt.ArrayLike,
                          floor: float = 0.1, identity_weight: float = 1e-3, max_samples: int = 2000,
                          random_state: int | None = 0, solver: str = "CLARABEL",
                          solver_options: dict | None = None) -> tuple[np.ndarray, dict]:
    """Fit P of the quadratic Lyapunov function to the demonstrated directions.

    Parameters
    ----------
    X, X_dot : array-like, shape (N, d)
        Positions and velocities (any consistent units).
    attractor : array-like, shape (d,)
    floor : float
        delta: smallest eigenvalue of P (the trace is d), in (0, 1].
    identity_weight : float
        mu: weight of ``|P - I|_F^2`` (a tie-breaker towards P = I).
    max_samples : int
        At most this many samples enter the program (a seeded random subset).
    random_state : int, optional
        Seed of the subset.
    solver : str
        cvxpy solver name.
    solver_options : dict, optional
        Passed to ``problem.solve``.

    Returns
    -------
    P : ndarray, shape (d, d)
        Symmetric, eigenvalues >= ``floor`` (to solver accuracy, then projected), trace d.
        An ``optimal_inaccurate`` solve is accepted: after the projection P is positive
        definite whatever the accuracy, which is all the certificate needs (only the fit
        to the data may be slightly worse); ``info["status"]`` says so.
    info : dict
        ``status``, ``solve_time_s``, ``objective``, ``violations`` (fraction of samples
        with ``(x - x*)^T P x_dot > 0``), ``violations_identity`` (the same for P = I),
        ``n_samples``.

    Raises
    ------
    DataError
        On bad shapes or an unusable floor.
    SolverError
        If the program is not solved to optimality.
    """
    import cvxpy as cp

    X, X_dot = np.asarray(X, float), np.asarray(X_dot, float)
    att = np.asarray(attractor, float).reshape(-1)
    if X.ndim != 2 or X.shape != X_dot.shape or att.shape != (X.shape[1],):
        raise DataError(f"learn_lyapunov_matrix: expected X, X_dot (N, d) and attractor (d,), found "
                        f"{X.shape}, {X_dot.shape}, {att.shape}")
    if not 0 < floor <= 1:
        raise DataError(f"floor: expected a value in (0, 1], found {floor}")
    d = X.shape[1]
    U, W = _unit_rows(X, X_dot, att)
    if len(U) > max_samples:
        idx = np.sort(np.random.default_rng(random_state).choice(len(U), max_samples, replace=False))
        U, W = U[idx], W[idx]
    eye = np.eye(d)
    if d == 1 or len(U) == 0:
        return eye, {"status": "trivial", "solve_time_s": 0.0, "objective": 0.0, "n_samples": len(U),
                     "violations": lyapunov_violations(eye, X, X_dot, att),
                     "violations_identity": lyapunov_violations(eye, X, X_dot, att)}
    # psi_n = u_n^T P w_n = <u_n w_n^T, P>: linear in the entries of P
    Mn = np.einsum("ni,nj->nij", U, W).reshape(len(U), d * d)
    P = cp.Variable((d, d), symmetric=True)
    psi = Mn @ cp.vec(P, order="C")
    objective = cp.sum(cp.pos(psi)) / len(U) + identity_weight * cp.sum_squares(P - eye)
    problem = cp.Problem(cp.Minimize(objective), [P >> floor * eye, cp.trace(P) == d])
    status, seconds = solve_checked(problem, "Lyapunov matrix program", solver, solver_options)
    Pv = np.asarray(P.value, float)
    Pv = 0.5 * (Pv + Pv.T)
    w, V = np.linalg.eigh(Pv)  # remove solver round-off below the floor
    Pv = (V * np.maximum(w, floor)) @ V.T
    Pv = 0.5 * (Pv + Pv.T) * (d / np.trace(Pv))
    return Pv, {"status": status, "solve_time_s": seconds, "objective": float(problem.value),
                "n_samples": int(len(U)), "violations": lyapunov_violations(Pv, X, X_dot, att),
                "violations_identity": lyapunov_violations(eye, X, X_dot, att)}
