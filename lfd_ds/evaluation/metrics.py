"""Accuracy metrics of learned dynamical systems and the rollouts they are computed on.

Pure, vectorised functions over arrays; none of them knows about a model. A dynamical
system enters only the rollout helpers, as a callable ``f(X) -> X_dot`` over (n, d) arrays
(an estimator's ``predict``).

The definitions follow the evaluation code of LPV-DS (Figueroa & Billard 2018 [1]_,
``ds-opt``) for the prediction RMSE, the direction error and DTWD, SEDS' simulator
(Khansari-Zadeh & Billard 2011 [2]_) for the rollout used by DTWD, and CLF-DM
(Khansari-Zadeh & Billard 2014 [3]_, eq. 14) for the swept error area. Units below are
those of the LASA handwriting data (positions in mm, velocities in mm/s); the functions
themselves are unit-agnostic.

=================  ==========================================================  ========
metric             definition                                                   units
=================  ==========================================================  ========
RMSE               mean_n sqrt( mean_i (f_i(x_n) - v_n,i)^2 )                  mm/s
e_dot              mean_n | 1 - f(x_n).v_n / (|f(x_n)| |v_n|) |, 0/0 -> 0       (none)
DTWD               DTW distance, sum of |s_i - t_j| along the optimal path     mm
SEA                sum_t area(x^_t, x^_t+1, x_t+1, x_t), time-aligned          mm^2
Vrmse              sqrt( mean_t |v^_t - v_t|^2 ), time-aligned                 mm/s
=================  ==========================================================  ========

References
----------
.. [1] N. Figueroa and A. Billard, "A physically-consistent Bayesian non-parametric mixture
   model for dynamical system learning", CoRL 2018, PMLR 87:927-946.
.. [2] S. M. Khansari-Zadeh and A. Billard, "Learning stable nonlinear dynamical systems
   with Gaussian mixture models", IEEE T-RO 27(5):943-957, 2011.
.. [3] S. M. Khansari-Zadeh and A. Billard, "Learning control Lyapunov function to ensure
   stability of dynamical system-based robot reaching motions", Robotics and Autonomous
   Systems 62(6):752-765, 2014.
.. [4] M. A. Rana, A. Li, D. Fox, B. Boots, F. Ramos and N. Ratliff, "Euclideanizing flows:
   diffeomorphic reduction for learning stable dynamical systems", L4DC 2020.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import DataError

__all__ = [
    "pointwise_rmse",
    "prediction_rmse",
    "pointwise_direction_error",
    "direction_error",
    "dtw_distance",
    "swept_error_area",
    "velocity_rmse",
    "Rollout",
    "euler_rollout",
    "time_aligned_rollout",
]

VectorField = Callable[[np.ndarray], np.ndarray]


def _pair(name_a: str, a: npt.ArrayLike, name_b: str, b: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Two (N, d) float arrays of the same shape; a 1-D array counts as d = 1."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if b.ndim == 1:
        b = b[:, None]
    if a.ndim != 2 or b.ndim != 2:
        raise DataError(f"{name_a}, {name_b}: expected arrays of shape (N, d), found {a.shape} and {b.shape}")
    if a.shape != b.shape:
        raise DataError(f"{name_a}, {name_b}: expected the same shape, found {a.shape} and {b.shape}")
    if len(a) == 0:
        raise DataError(f"{name_a}, {name_b}: expected at least one sample, found none")
    return a, b


# -- prediction metrics (on the demonstrated states, no rollout) -----------------------------


def pointwise_rmse(X_dot_pred: npt.ArrayLike, X_dot_ref: npt.ArrayLike) -> np.ndarray:
    """Root-mean-square over dimensions of the velocity error at every point.

    Parameters
    ----------
    X_dot_pred, X_dot_ref : array-like, shape (N, d)
        Predicted and demonstrated velocities (mm/s for LASA).

    Returns
    -------
    ndarray, shape (N,)
        ``sqrt(mean_i (pred_ni - ref_ni)^2)`` in the velocities' units (mm/s).
    """
    p, r = _pair("X_dot_pred", X_dot_pred, "X_dot_ref", X_dot_ref)
    return np.sqrt(np.mean((p - r) ** 2, axis=1))


def prediction_rmse(X_dot_pred: npt.ArrayLike, X_dot_ref: npt.ArrayLike) -> float:
    """Prediction RMSE as ds-opt computes it: the mean over points of the per-point RMS.

    .. math:: \\mathrm{RMSE} = \\frac{1}{N}\\sum_n \\sqrt{\\frac{1}{d}\\sum_i
              (f_i(x_n) - \\dot x_{n,i})^2}

    This is not the RMS over all samples: the square root is taken per point
    (``rmse_error.m`` of ds-opt, Figueroa & Billard 2018).

    Parameters
    ----------
    X_dot_pred, X_dot_ref : array-like, shape (N, d)
        Predicted velocities f(x_n) and demonstrated velocities (mm/s for LASA).

    Returns
    -------
    float
        In the velocities' units (mm/s).
    """
    return float(np.mean(pointwise_rmse(X_dot_pred, X_dot_ref)))


def pointwise_direction_error(X_dot_pred: npt.ArrayLike, X_dot_ref: npt.ArrayLike) -> np.ndarray:
    """``|1 - cos(angle)|`` between predicted and demonstrated velocity at every point.

    Where either velocity is zero the cosine is 0/0; ds-opt's ``edot_error.m`` sets those
    points to 0, and so does this function.

    Parameters
    ----------
    X_dot_pred, X_dot_ref : array-like, shape (N, d)

    Returns
    -------
    ndarray, shape (N,)
        Values in [0, 2], dimensionless.
    """
    p, r = _pair("X_dot_pred", X_dot_pred, "X_dot_ref", X_dot_ref)
    dot = np.einsum("ij,ij->i", p, r)
    den = np.linalg.norm(p, axis=1) * np.linalg.norm(r, axis=1)
    out = np.zeros(len(p))
    ok = den > 0
    out[ok] = np.abs(1.0 - dot[ok] / den[ok])
    return out


def direction_error(X_dot_pred: npt.ArrayLike, X_dot_ref: npt.ArrayLike) -> float:
    """Direction error e_dot: the mean of :func:`pointwise_direction_error`.

    .. math:: \\dot e = \\frac{1}{N}\\sum_n \\left| 1 - \\frac{f(x_n)^T \\dot x_n}
              {\\|f(x_n)\\| \\|\\dot x_n\\|} \\right|, \\quad 0/0 \\to 0

    Parameters
    ----------
    X_dot_pred, X_dot_ref : array-like, shape (N, d)

    Returns
    -------
    float
        Dimensionless, in [0, 2].
    """
    return float(np.mean(pointwise_direction_error(X_dot_pred, X_dot_ref)))


# -- trajectory metrics ---------------------------------------------------------------------


def dtw_distance(s: npt.ArrayLike, t: npt.ArrayLike, block_rows: int = 256) -> float:
    """Dynamic-time-warping distance: the sum of Euclidean distances along the best path.

    The recursion of Quan Wang's ``dtw.m`` used by ds-opt, with no window and no
    normalisation (so the value grows with the trajectories' length):

    .. math:: D(i, j) = \\|s_i - t_j\\| + \\min(D(i-1, j),\\; D(i, j-1),\\; D(i-1, j-1)),
              \\quad D(0, 0) = 0,\\; D(i, 0) = D(0, j) = \\infty

    and the result is D(n_s, n_t).

    Implementation: the loop runs over the shorter sequence; within a row the
    dependency on D(i, j-1) is solved in closed form,
    ``D(i, j) = C_j + min_{k<=j}(m_k - C_{k-1})`` with ``C`` the cumulative cost of the row
    and ``m_k = min(D(i-1, k), D(i-1, k-1))``, i.e. one ``np.minimum.accumulate`` per row.
    The cost matrix is built in blocks of ``block_rows`` rows (memory O(block_rows n_t)).
    A few tens of milliseconds for 1000 x 3000 points (one core).

    Parameters
    ----------
    s : array-like, shape (n_s, d) or (n_s,)
        First trajectory (mm for LASA).
    t : array-like, shape (n_t, d) or (n_t,)
        Second trajectory, same d.
    block_rows : int
        Rows of the cost matrix computed at once.

    Returns
    -------
    float
        In the positions' units (mm); ``inf`` or ``nan`` if an input is not finite.
    """
    from scipy.spatial.distance import cdist

    a = np.asarray(s, dtype=float)
    b = np.asarray(t, dtype=float)
    a = a[:, None] if a.ndim == 1 else a
    b = b[:, None] if b.ndim == 1 else b
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1]:
        raise DataError(f"dtw_distance: expected arrays (n_s, d) and (n_t, d), found {a.shape} and {b.shape}")
    if len(a) == 0 or len(b) == 0:
        raise DataError("dtw_distance: expected non-empty trajectories")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        return float("nan")
    if len(a) > len(b):  # the recursion is symmetric in s and t: loop over the shorter one
        a, b = b, a
    nt = len(b)
    prev = np.full(nt + 1, np.inf)  # row i-1 of D, with D(i-1, 0) in front
    prev[0] = 0.0
    m = np.empty(nt)
    for start in range(0, len(a), block_rows):
        cost = cdist(a[start:start + block_rows], b)
        for ci in cost:
            np.minimum(prev[1:], prev[:-1], out=m)  # m_k = min(D(i-1,k), D(i-1,k-1))
            c = np.cumsum(ci)
            m -= c
            m += ci  # m_k - C_{k-1}
            np.minimum.accumulate(m, out=m)
            prev[1:] = m + c
            prev[0] = np.inf
    return float(prev[-1])


def swept_error_area(X_rep: npt.ArrayLike, X_ref: npt.ArrayLike) -> float:
    """Swept error area between a time-aligned reproduction and a demonstration.

    CLF-DM (Khansari-Zadeh & Billard 2014, eq. 14): the sum over consecutive time steps
    of the area of the quadrilateral (x^_t, x^_t+1, x_t+1, x_t), each computed with the
    shoelace formula on the ordered vertices (in 3-D: the norm of the polygon's vector
    area, which equals the shoelace area for a planar quadrilateral). A quadrilateral
    whose sides cross (the curves intersect within the step) counts the difference of its
    two lobes, as the shoelace formula does.

    Parameters
    ----------
    X_rep : array-like, shape (T, d), d in {2, 3}
        Reproduction sampled at the demonstration's time stamps (mm for LASA).
    X_ref : array-like, shape (T, d)
        Demonstration.

    Returns
    -------
    float
        In squared position units (mm^2).
    """
    p, r = _pair("X_rep", X_rep, "X_ref", X_ref)
    d = p.shape[1]
    if d not in (2, 3):
        raise DataError(f"swept_error_area: expected 2-D or 3-D trajectories, found d = {d}")
    if len(p) < 2:
        return 0.0
    quad = (p[:-1], p[1:], r[1:], r[:-1])  # each (T-1, d)
    if d == 2:
        twice = sum(quad[k][:, 0] * quad[(k + 1) % 4][:, 1] - quad[(k + 1) % 4][:, 0] * quad[k][:, 1]
                    for k in range(4))
        areas = 0.5 * np.abs(twice)
    else:
        vec = sum(np.cross(quad[k], quad[(k + 1) % 4]) for k in range(4))
        areas = 0.5 * np.linalg.norm(vec, axis=1)
    return float(np.sum(areas))


def velocity_rmse(V_rep: npt.ArrayLike, V_ref: npt.ArrayLike) -> float:
    """Time-aligned velocity RMSE: ``sqrt(mean_t |v^_t - v_t|^2)``.

    The operational definition of the Vrmse of Rana et al. (L4DC 2020): v^_t is the
    reproduction's velocity at the demonstration's time stamp t (see
    :func:`time_aligned_rollout`); note the Euclidean norm over dimensions, unlike
    :func:`prediction_rmse`.

    Parameters
    ----------
    V_rep, V_ref : array-like, shape (T, d)
        Velocities of the reproduction and of the demonstration (mm/s for LASA).

    Returns
    -------
    float
        In velocity units (mm/s).
    """
    p, r = _pair("V_rep", V_rep, "V_ref", V_ref)
    return float(np.sqrt(np.mean(np.sum((p - r) ** 2, axis=1))))


# -- rollouts -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Rollout:
    """Trajectories integrated from a dynamical system.

    Attributes
    ----------
    positions : list of ndarray, each (T_i, d)
        States at which the field was evaluated, starting with the initial state.
    velocities : list of ndarray, each (T_i, d)
        ``f`` evaluated at those states.
    converged : ndarray of bool, shape (n,)
        True where the trajectory stopped on the speed tolerance (False: iteration limit
        or a non-finite state).
    """

    positions: list[np.ndarray]
    velocities: list[np.ndarray]
    converged: np.ndarray


def _starts(x0: npt.ArrayLike) -> np.ndarray:
    x = np.asarray(x0, dtype=float)
    x = x[None, :] if x.ndim == 1 else x
    if x.ndim != 2 or len(x) == 0:
        raise DataError(f"rollout: expected initial states of shape (n, d), found {np.shape(x0)}")
    if not np.all(np.isfinite(x)):
        raise DataError("rollout: expected finite initial states")
    return x


def _field(f: VectorField, X: np.ndarray) -> np.ndarray:
    V = np.asarray(f(X), dtype=float)
    if V.shape != X.shape:
        raise DataError(f"rollout: the vector field returned shape {V.shape} for states of shape {X.shape}")
    return V


def euler_rollout(f: VectorField, x0: npt.ArrayLike, dt: float = 0.01, tol: float = 0.1,
                  n_still: int = 4, max_iter: int = 3000, joint: bool = True) -> Rollout:
    """Forward-Euler rollouts with the stopping rule of SEDS' ``Simulation.m``.

    From x_1 = x0: v_i = f(x_i), x_{i+1} = x_i + v_i dt. The rollout stops at the first
    iteration i > 3 at which every component of the last ``n_still`` velocities is below
    ``tol`` in magnitude (the test is per component, ``abs(xd) < tol``, not on the norm),
    or when i > max_iter - 2. The states x_1 .. x_i are returned (the last integrated
    x_{i+1} is dropped, as ``Simulation.m`` does), so a rollout holds at most
    ``max_iter - 1`` points. ds-opt's evaluation uses dt = 0.01 s, tol = 0.1 mm/s and
    max_iter = 3000.

    Parameters
    ----------
    f : callable
        Vector field, (n, d) states -> (n, d) velocities (e.g. ``model.predict``).
    x0 : array-like, shape (n, d) or (d,)
        Initial states (mm for LASA).
    dt : float
        Time step in seconds.
    tol : float
        Speed tolerance per component (mm/s for LASA).
    n_still : int
        Number of consecutive slow velocities that end a rollout.
    max_iter : int
        Iteration limit (``options.i_max``).
    joint : bool
        True (ds-opt): all trajectories are simulated together and stop together, when all
        of them are slow, so they have the same length. False: each stops on its own.

    Returns
    -------
    Rollout
    """
    X = _starts(x0)
    n, d = X.shape
    if not (dt > 0 and tol > 0 and n_still >= 1 and max_iter >= 3):
        raise DataError(f"euler_rollout: invalid settings dt={dt}, tol={tol}, n_still={n_still}, "
                        f"max_iter={max_iter}")
    pos = np.empty((max_iter, n, d))
    vel = np.empty((max_iter, n, d))
    still = np.zeros(n, dtype=int)
    length = np.zeros(n, dtype=int)  # 0 while running
    converged = np.zeros(n, dtype=bool)
    x = X.copy()
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(1, max_iter):  # i is the 1-based iteration of Simulation.m
            active = length == 0
            idx = np.flatnonzero(active)
            v = _field(f, x[idx])
            pos[i - 1, idx] = x[idx]
            vel[i - 1, idx] = v
            slow = np.all(np.abs(v) < tol, axis=1)
            still[idx] = np.where(slow, still[idx] + 1, 0)
            bad = ~(np.all(np.isfinite(v), axis=1) & np.all(np.isfinite(x[idx]), axis=1))
            if joint:
                done_all = bool(np.all(still >= n_still)) and i > 3
                if done_all or i > max_iter - 2 or np.any(bad):
                    length[:] = i
                    converged[:] = done_all
                    break
            else:
                stop = ((still[idx] >= n_still) & (i > 3)) | bad | (i > max_iter - 2)
                length[idx[stop]] = i
                converged[idx[stop]] = (still[idx[stop]] >= n_still) & ~bad[stop]
                if np.all(length > 0):
                    break
            x[idx] = x[idx] + v * dt
    return Rollout(positions=[pos[:length[k], k].copy() for k in range(n)],
                   velocities=[vel[:length[k], k].copy() for k in range(n)],
                   converged=converged)


def time_aligned_rollout(f: VectorField, x0: npt.ArrayLike, times: npt.ArrayLike
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Forward-Euler reproductions sampled at given time stamps (for SEA and Vrmse).

    x^_0 = x0, v^_k = f(x^_k), x^_{k+1} = x^_k + v^_k (t_{k+1} - t_k): one Euler step per
    interval of the demonstration's own (possibly non-uniform) time stamps, so that
    x^_k and the demonstration's x_k share the time t_k.

    Parameters
    ----------
    f : callable
        Vector field, (n, d) -> (n, d).
    x0 : array-like, shape (n, d) or (d,)
        Initial states, usually the demonstrations' first points (mm for LASA).
    times : array-like, shape (n, T) or (T,)
        Increasing time stamps in seconds, one row per trajectory (a single row is shared).

    Returns
    -------
    positions : ndarray, shape (n, T, d)
    velocities : ndarray, shape (n, T, d)
        ``f`` at the positions (mm/s for LASA).
    """
    X = _starts(x0)
    t = np.asarray(times, dtype=float)
    t = np.broadcast_to(t, (len(X), t.shape[-1])) if t.ndim == 1 else t
    if t.ndim != 2 or len(t) != len(X) or t.shape[1] < 1:
        raise DataError(f"time_aligned_rollout: expected times of shape ({len(X)}, T), "
                        f"found {np.shape(times)}")
    dts = np.diff(t, axis=1)
    if np.any(dts <= 0) or not np.all(np.isfinite(dts)):
        raise DataError("time_aligned_rollout: expected strictly increasing, finite time stamps")
    n, T = t.shape
    pos = np.empty((n, T, X.shape[1]))
    vel = np.empty_like(pos)
    x = X.copy()
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(T):
            v = _field(f, x)
            pos[:, k] = x
            vel[:, k] = v
            if k < T - 1:
                x = x + v * dts[:, k:k + 1]
    return pos, vel
