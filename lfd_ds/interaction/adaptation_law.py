"""The task-adaptation law as pure functions: one belief update of Khoramshahi & Billard (2019).

The update order, the parameters and the laws (``"authors"``, ``"matching"``, ``"direction"``) are
described in :mod:`lfd_ds.interaction.adaptation`, whose
:class:`~lfd_ds.interaction.adaptation.TaskAdaptation` is the stateful shell around these
functions. Here: the raw update ``r`` (eq. 10 of [1], the velocity-matching law or the direction
law), the winner-take-all projection of the beliefs, one full step, and the switching margin
between two tasks.

References
----------
.. [1] M. Khoramshahi and A. Billard, "A dynamical system approach to task-adaptation in physical
   human-robot interaction", Autonomous Robots 43, 927-946, 2019.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError

__all__ = [
    "raw_update",
    "winner_take_all",
    "adaptation_step",
    "switch_margin",
    "DEFAULT_GAIN",
    "NULL_NAME",
    "LAWS",
    "DIRECTION_SPEED",
    "DIRECTION_MIN_SPEED",
    "DIRECTION_FULL_SPEED",
]

#: The raw-update laws (``law=``). ``"authors"``: the authors' law, ``r_i = -||x_r' - f_i||^2 -
#: 2 f_i^T (x_d' - b_i f_i)`` (step 1 of the docstring of :mod:`lfd_ds.interaction.adaptation`).
#: ``"matching"``: the velocity-matching law ``r_i = -||x_r' - f_i||^2`` for every candidate (the
#: null DS too, whose field is zero; no null margin): the beliefs flow to the field nearest to the
#: measured velocity. ``"direction"``: the matching law on directions, ``r_i = -s^2 w(|x_r'|)
#: ||x_r'/|x_r'| - f_i/|f_i| ||^2`` with ``s`` = :data:`DIRECTION_SPEED`, a weight ``w`` that is 0
#: below :data:`DIRECTION_MIN_SPEED` and 1 from :data:`DIRECTION_FULL_SPEED`, and ``r_0 = -s^2 w``
#: for the null DS (a task more than 60 degrees off the motion loses to it); see
#: :mod:`lfd_ds.interaction.adaptation`.
LAWS = ("authors", "matching", "direction")

#: The direction law's reference speed ``s`` (m/s): its raw updates are those of the matching law
#: for unit directions scaled to this speed, whatever the speeds of the person and of the fields.
DIRECTION_SPEED = 0.2
#: Below this speed of the robot (m/s) the direction law does not move the beliefs: the direction
#: of a robot settling at an attractor while h drains is noise.
DIRECTION_MIN_SPEED = 0.02
#: From this speed (m/s) its updates have their full weight; between the two they grow as the
#: square of ``(v - DIRECTION_MIN_SPEED) / (DIRECTION_FULL_SPEED - DIRECTION_MIN_SPEED)``.
DIRECTION_FULL_SPEED = 0.05


def _law(law: str) -> str:
    if law not in LAWS:
        raise ConfigError(f"law: expected one of {LAWS}, found {law!r}")
    return law


#: Default continuous-time gain :math:`\epsilon_{cont}` in 1/s per (m/s)^2, for task speeds of
#: 0.1-0.3 m/s (the LASA DS nodes trim their outputs to 0.2-0.3 m/s). In Fig. 8 (two opposite
#: 0.22 m/s tasks) the belief moved by the guidance passes 0.5 about 0.13 s after it starts to move
#: and 0.99 after 0.3 s, just after the detector's h peaks: the robot follows passively first, then
#: proactively (``lfd-ds paper fig8``). The time scale goes as 1 / (gain * speed^2).
DEFAULT_GAIN = 40.0

#: Name of the null DS in :attr:`~lfd_ds.interaction.adaptation.TaskAdaptation.task_names` (always index 0).
NULL_NAME = "null"


# --------------------------------------------------------------------------------------------
# functional core (plain Python floats: a handful of tasks in 2-3 dimensions is an order of
# magnitude faster this way than with numpy's per-call overhead in a 1 kHz loop)
# --------------------------------------------------------------------------------------------

def _raw_update(b: list[float], F: list[list[float]], v: list[float], null_margin: bool,
                law: str = "authors") -> list[float]:
    K, d = len(b), len(v)
    if law == "matching":
        return _raw_update_matching(F, v)
    if law == "direction":
        return _raw_update_direction(F, v)
    xd = [0.0] * d
    for i in range(K):
        bi, Fi = b[i], F[i]
        for j in range(d):
            xd[j] += bi * Fi[j]
    r = [0.0] * K
    cross = [0.0] * K
    for i in range(K):
        Fi = F[i]
        ff = fx = err = 0.0
        for j in range(d):
            fij = Fi[j]
            ff += fij * fij
            fx += fij * xd[j]
            e = v[j] - fij
            err += e * e
        cross[i] = 2.0 * (fx - b[i] * ff)
        r[i] = -err - cross[i]
    if null_margin and K > 1:
        vv = 0.0
        for j in range(d):
            vv += v[j] * v[j]
        r[0] = -vv - max(0.0, max(cross[1:]))
    return r


def _raw_update_matching(F: list[list[float]], v: list[float]) -> list[float]:
    """``r_i = -||x_r' - f_i||^2`` for every candidate, the null DS included (its field is zero)."""
    r = []
    for Fi in F:
        err = 0.0
        for fij, vj in zip(Fi, v, strict=True):
            e = vj - fij
            err += e * e
        r.append(-err)
    return r


def _raw_update_direction(F: list[list[float]], v: list[float]) -> list[float]:
    """``r_i = -s^2 w ||v/|v| - f_i/|f_i| ||^2 = -2 s^2 w (1 - cos theta_i)``; ``-s^2 w`` for the null DS
    and any field that is zero (no direction); all zero below :data:`DIRECTION_MIN_SPEED`."""
    vv = 0.0
    for a in v:
        vv += a * a
    speed = math.sqrt(vv)
    if speed == math.inf:            # the squared speed overflowed: no direction to trust
        return [math.nan] * len(F)   # (the caller keeps the beliefs and counts a fault)
    if not speed >= DIRECTION_MIN_SPEED:
        return [0.0] * len(F)
    fade = (speed - DIRECTION_MIN_SPEED) / (DIRECTION_FULL_SPEED - DIRECTION_MIN_SPEED)
    w = DIRECTION_SPEED * DIRECTION_SPEED * min(1.0, fade ** 2)
    u = [a / speed for a in v]
    r = []
    for Fi in F:
        ff = fu = 0.0
        for fij, uj in zip(Fi, u, strict=True):
            ff += fij * fij
            fu += uj * fij
        if ff == math.inf:
            r.append(math.nan)
        elif ff > 0.0:
            r.append(-2.0 * w * (1.0 - fu / math.sqrt(ff)))
        else:
            r.append(-w)
    return r


def _winner_take_all(b: list[float], r: list[float]) -> tuple[list[float], int]:
    K = len(r)
    w = 0
    for i in range(1, K):
        if r[i] > r[w]:             # strict: ties go to the lowest index
            w = i
    if K < 2 or b[w] == 1.0:
        return [0.0] * K, w
    u = -1
    for i in range(K):
        if i != w and (u < 0 or r[i] > r[u]):
            u = i
    c = 0.5 * (r[w] + r[u])
    delta = [ri - c for ri in r]
    S = 0.0
    for i in range(K):
        if b[i] != 0.0 or delta[i] > 0.0:
            S += delta[i]
    delta[w] -= S
    return delta, w


def _adaptation_step(b: list[float], F: list[list[float]], v: list[float], rate: float,
                     null_margin: bool, null_lockout: float | None,
                     law: str = "authors") -> tuple[list[float], int] | None:
    r = _raw_update(b, F, v, null_margin, law)
    if not all(math.isfinite(a) for a in r):
        return None
    locked = null_lockout is not None and b[0] < null_lockout
    if locked:
        # The null DS is out: winner-take-all over the tasks alone. In the authors' code the
        # -1000 penalty makes the null's share of S dominate the winner's update, which saturates
        # (b_w -> 1, b_0 -> 0) within the same event; that is what happens below.
        sub, w = _winner_take_all(b[1:], r[1:])
        delta, w = [0.0, *sub], w + 1
    else:
        delta, w = _winner_take_all(b, r)
    new = [0.0] * len(b)
    for i, (bi, di) in enumerate(zip(b, delta, strict=True)):
        y = bi + rate * di
        if not math.isfinite(y):
            return None
        new[i] = 0.0 if y < 0.0 else (1.0 if y > 1.0 else y)
    if locked and b[0] > 0.0:
        new[0] = 0.0
        new[w] = 1.0
    total = math.fsum(new)
    if not total > 0.0:
        return None
    return [a / total for a in new], w


def raw_update(beliefs: npt.ArrayLike, velocities: npt.ArrayLike, x_dot_real: npt.ArrayLike, *,
               null_margin: bool = True, law: str = "authors") -> np.ndarray:
    """Raw belief updates :math:`r_i` of the task-adaptation law (step 1 above).

    Parameters
    ----------
    beliefs : array_like, shape (K,)
        Current beliefs; index 0 is the null DS.
    velocities : array_like, shape (K, d)
        Task velocities :math:`f_i(x)` in m/s; row 0 (the null DS) zero.
    x_dot_real : array_like, shape (d,)
        Measured velocity :math:`\\dot x_r` in m/s.
    null_margin : bool
        Apply the authors' margin that makes the null DS harder to win.
    law : {"authors", "matching", "direction"}
        See :data:`LAWS`.

    Returns
    -------
    ndarray, shape (K,)
        :math:`r_i` in (m/s)^2; may hold ``inf``/``nan`` if the inputs overflow.
    """
    b, F, v = _lists(beliefs, velocities, x_dot_real)
    return np.array(_raw_update(b, F, v, null_margin, _law(law)))


def winner_take_all(beliefs: npt.ArrayLike, r: npt.ArrayLike) -> tuple[np.ndarray, int]:
    """Winner-take-all shaping of the raw updates (step 2 above).

    Parameters
    ----------
    beliefs : array_like, shape (K,)
        Current beliefs.
    r : array_like, shape (K,)
        Raw updates from :func:`raw_update` (finite).

    Returns
    -------
    delta : ndarray, shape (K,)
        Direction of the belief change :math:`\\Delta` in (m/s)^2: all zero when the winner's
        belief is exactly 1 or K < 2; otherwise the entries of the active set sum to zero, the
        winner's is >= 0 and every other one is <= 0.
    winner : int
        Index of the winner :math:`w` (the task the data favours now).
    """
    delta, w = _winner_take_all([float(a) for a in np.ravel(beliefs)], [float(a) for a in np.ravel(r)])
    return np.array(delta), w


def adaptation_step(beliefs: npt.ArrayLike, velocities: npt.ArrayLike, x_dot_real: npt.ArrayLike,
                    rate: float, *, null_margin: bool = True, null_lockout: float | None = 0.2
                    ) -> tuple[np.ndarray, int] | None:
    """One belief update: raw update, winner-take-all, clipped Euler step, renormalisation.

    Parameters
    ----------
    beliefs : array_like, shape (K,)
        Current beliefs (in [0, 1], summing to 1), index 0 the null DS.
    velocities : array_like, shape (K, d)
        Task velocities in m/s, row 0 zero.
    x_dot_real : array_like, shape (d,)
        Measured velocity in m/s.
    rate : float
        ``gain * dt``: the continuous-time gain (s m^-2) times the step (s), in (m/s)^-2.
    null_margin, null_lockout
        See :class:`~lfd_ds.interaction.adaptation.TaskAdaptation`.

    Returns
    -------
    (beliefs, winner) or None
        The new beliefs, shape (K,), and the winner index; ``None`` when the update is not finite
        (overflowing inputs), in which case the caller keeps its beliefs.
    """
    b, F, v = _lists(beliefs, velocities, x_dot_real)
    out = _adaptation_step(b, F, v, float(rate), null_margin, null_lockout)
    return None if out is None else (np.array(out[0]), out[1])


def _lists(beliefs, velocities, x_dot_real) -> tuple[list[float], list[list[float]], list[float]]:
    b = np.asarray(beliefs, dtype=float).reshape(-1)
    F = np.asarray(velocities, dtype=float)
    v = np.asarray(x_dot_real, dtype=float).reshape(-1)
    if F.shape != (b.shape[0], v.shape[0]):
        raise DataError(f"velocities must have shape (K, d) = ({b.shape[0]}, {v.shape[0]}), got {F.shape}")
    return b.tolist(), F.tolist(), v.tolist()


def switch_margin(x_dot_real: npt.ArrayLike, f_new: npt.ArrayLike, f_old: npt.ArrayLike) -> float:
    """How far task ``f_new`` is from winning against a pure belief in ``f_old``.

    Returns :math:`2 \\dot x_r^T (f_k - f_m) - \\|f_k\\|^2 + \\|f_m\\|^2 - 2 f_k^T f_m = r_k - r_m`
    at :math:`b = e_m` (in (m/s)^2): the switch toward ``f_new`` starts when it is positive.

    Parameters
    ----------
    x_dot_real, f_new, f_old : array_like, shape (d,)
        Measured velocity, velocity of the candidate task and of the current task, in m/s.
    """
    v, fk, fm = (np.asarray(a, dtype=float) for a in (x_dot_real, f_new, f_old))
    return float(2.0 * v @ (fk - fm) - fk @ fk + fm @ fm - 2.0 * fk @ fm)
