"""A stable dynamical system on orientations: back to a nominal orientation along the shortest way.

.. math:: \\omega_t = \\mathrm{sat}_{\\omega_{max}}\\big(k \\, \\log(q^* \\otimes q^{-1})\\big)

``log`` maps a unit quaternion to its rotation vector (axis times angle, base frame, angle in
``[0, pi]``, the shorter of ``q`` and ``-q``). This is the first-order orientation system of the
Cartesian-space movement primitives of Ude et al. (2014), without their forcing term: the linear
DS ``x' = -k (x - x*)`` of positions, written on SO(3). With perfect tracking the angular velocity
lies along the rotation axis of the error, so the error angle obeys ``theta' = -min(k theta,
omega_max)``: ``V = theta^2 / 2`` decreases strictly away from ``q*``, and every orientation except
the set at exactly ``pi`` (where the axis is undefined; any choice then turns toward ``q*``) returns
to ``q*``. Saturation rescales the velocity by a positive factor, so it keeps the direction.

In a 6-D session (``wrench = "full"``) this is the rotational half of the motion generator: the
robot's nominal orientation (held by the authors' UR5 code with a rotational spring of
10 N m/rad against 15 N m s/rad of damping, a first-order return at ``k = 10 / 15 = 2/3`` 1/s).

References
----------
A. Ude, B. Nemec, T. Petric and J. Morimoto, "Orientation in Cartesian space dynamic movement
primitives", IEEE ICRA 2014, pp. 2997-3004.
M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to human
guidance in physical human-robot interaction", Autonomous Robots 44, 1411-1429, 2020 (App. A.6).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from lfd_ds._vec3 import quat_matrix
from lfd_ds.errors import ConfigError, DataError

__all__ = ["OrientationDS", "rotation_vector", "rotation_angle", "rotation_matrix"]


def rotation_vector(q_to: Sequence[float], q: Sequence[float]) -> list[float]:
    """``log(q_to * q^-1)``: the rotation vector (rad, base frame) that turns ``q`` into ``q_to``.

    Parameters
    ----------
    q_to, q : sequence of 4 floats
        Unit quaternions ``(x, y, z, w)``.

    Returns
    -------
    list of 3 floats
        Axis times angle, angle in ``[0, pi]`` (the shorter way).
    """
    x1, y1, z1, w1 = (float(a) for a in q_to)
    x2, y2, z2, w2 = -float(q[0]), -float(q[1]), -float(q[2]), float(q[3])
    ex = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
    ey = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2
    ez = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    ew = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    if ew < 0.0:
        ex, ey, ez, ew = -ex, -ey, -ez, -ew
    s = math.sqrt(ex * ex + ey * ey + ez * ez)
    k = 2.0 if s < 1e-12 else 2.0 * math.atan2(s, ew) / s
    return [k * ex, k * ey, k * ez]


def rotation_matrix(q: Sequence[float]) -> list[list[float]]:
    """The 3x3 rotation matrix (nested lists) of a quaternion ``(x, y, z, w)``, normalised first."""
    return quat_matrix(*_unit_quaternion("q", q))


def rotation_angle(q_to: Sequence[float], q: Sequence[float]) -> float:
    """Angle (rad, in ``[0, pi]``) between two orientations ``(x, y, z, w)`` (the norm of
    :func:`rotation_vector`, accurate near 0 where ``acos`` of the dot product is not)."""
    e = rotation_vector(q_to, q)
    return math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])


def _unit_quaternion(name: str, q) -> list[float]:
    try:
        v = [float(a) for a in q]
    except (TypeError, ValueError):
        raise DataError(f"{name}: expected 4 numbers (x, y, z, w), found {q!r}") from None
    n = math.sqrt(sum(a * a for a in v)) if len(v) == 4 else math.nan
    if not (math.isfinite(n) and abs(n - 1.0) < 1e-3):
        raise DataError(f"{name}: expected a unit quaternion (x, y, z, w), found {v}")
    return [a / n for a in v]


class OrientationDS:
    """``omega = sat(k log(q* q^-1))``: a globally stable return to the orientation ``q*``.

    Parameters
    ----------
    target : array-like, shape (4,), optional
        ``q*`` ``(x, y, z, w)``; can be set later (:meth:`set_target`, e.g. to the orientation at
        the start of a run). Until then the DS returns zero.
    gain : float
        ``k`` (1/s), > 0.
    max_speed : float, optional
        Saturation of ``|omega|`` (rad/s).

    Examples
    --------
    >>> ds = OrientationDS([0.0, 0.0, 0.0, 1.0], gain=2.0, max_speed=1.0)
    >>> q = [0.0, 0.0, math.sin(0.1), math.cos(0.1)]        # turned 0.2 rad about z
    >>> [round(a, 6) for a in ds.at_point(q)]               # back about -z at 2 x 0.2 rad/s
    [0.0, 0.0, -0.4]
    """

    dim = 3

    def __init__(self, target: npt.ArrayLike | None = None, gain: float = 2.0 / 3.0,
                 max_speed: float | None = None):
        if not (isinstance(gain, (int, float)) and math.isfinite(gain) and gain > 0):
            raise ConfigError(f"OrientationDS.gain: expected a positive rate (1/s), found {gain!r}")
        if max_speed is not None and not (math.isfinite(max_speed) and max_speed > 0):
            raise ConfigError(f"OrientationDS.max_speed: expected a positive speed (rad/s), "
                              f"found {max_speed!r}")
        self._gain = float(gain)
        self._max = None if max_speed is None else float(max_speed)
        self._target: list[float] | None = None
        if target is not None:
            self.set_target(target)

    def set_target(self, target: npt.ArrayLike) -> None:
        """Set ``q*`` (a unit quaternion ``(x, y, z, w)``)."""
        self._target = _unit_quaternion("OrientationDS.target", np.asarray(target, dtype=float).reshape(-1))

    @property
    def target(self) -> np.ndarray | None:
        """``q*`` (4,), or None before it is set."""
        return None if self._target is None else np.array(self._target)

    @property
    def gain(self) -> float:
        return self._gain

    @property
    def max_speed(self) -> float | None:
        return self._max

    def at_point(self, q: Sequence[float]) -> list[float]:
        """The angular velocity (rad/s, base frame) at orientation ``q`` (4 floats)."""
        if self._target is None:
            return [0.0, 0.0, 0.0]
        e = rotation_vector(self._target, q)
        k = self._gain
        w = [k * e[0], k * e[1], k * e[2]]
        if self._max is not None:
            n = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
            if n > self._max:
                s = self._max / n
                w = [a * s for a in w]
        return w

    def __call__(self, Q: npt.ArrayLike) -> np.ndarray:
        """Vectorised :meth:`at_point`: ``Q`` of shape (4,) or (N, 4) -> (3,) or (N, 3)."""
        A = np.asarray(Q, dtype=float)
        if A.shape == (4,):
            return np.array(self.at_point(A.tolist()))
        if A.ndim != 2 or A.shape[1] != 4:
            raise DataError(f"Q: expected shape (4,) or (N, 4), found {A.shape}")
        return np.array([self.at_point(row) for row in A.tolist()]).reshape(-1, 3)

    def __repr__(self) -> str:
        return f"OrientationDS(gain={self._gain:g}, max_speed={self._max})"
