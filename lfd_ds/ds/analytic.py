"""Analytic dynamical systems: linear with norm saturation, the null DS, the polar limit-cycle pair.

Every DS follows the package protocol (:class:`~lfd_ds.ds.base.DynamicalSystem`): ``ds(X)`` is
vectorised over ``X`` of shape (N, d) and maps a single point of shape (d,) to shape (d,);
``dim`` and ``attractor`` describe it. They also provide the fast path of
:class:`~lfd_ds.ds.base.SupportsAtPoint`, ``at_point(x) -> list`` on a sequence of d floats, the same
arithmetic in plain Python for the 1 kHz controller loop (numpy costs about a microsecond per
call on tiny arrays). ``ds(X)`` performs the identical floating-point operations in the same
order, so both agree bit for bit (tested).

References
----------
M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to
human guidance in physical human-robot interaction", Autonomous Robots 44, 2020
(eqs. 10, 44 and 45).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError, StabilityError

__all__ = ["LinearDS", "NullDS", "PolarDS"]


def _points(X, dim: int) -> tuple[np.ndarray, bool]:
    """(N, d) float array and whether the input was a single (d,) point."""
    A = np.asarray(X, dtype=float)
    if A.ndim == 1 and A.shape[0] == dim:
        return A[None, :], True
    if A.ndim == 0 and dim == 1:
        return A.reshape(1, 1), True
    if A.ndim == 2 and A.shape[1] == dim:
        return A, False
    raise DataError(f"X: expected shape ({dim},) or (N, {dim}), found {A.shape}")


def _as_point(x: Sequence[float], dim: int) -> list[float]:
    if len(x) != dim:
        raise DataError(f"x: expected {dim} coordinates, found {len(x)}")
    return [float(a) for a in x]


class LinearDS:
    """Linear DS ``x' = A (x - x*)``, optionally norm-saturated (eqs. 10 and 44).

    .. math:: \\dot x = \\mathrm{sat}_{v}\\big(A (x - x^*)\\big), \\qquad
        \\mathrm{sat}_v(u) = u \\min(1, v / \\lVert u \\rVert).

    Saturation rescales the velocity by a positive factor, so trajectories keep their shape
    and global asymptotic stability is preserved when A is Hurwitz.

    Parameters
    ----------
    A : float or array-like, shape (d, d)
        System matrix (1/s). A scalar gives a 1-D system (eq. 10: ``-k``).
    attractor : array-like, shape (d,), optional
        ``x*`` (m); default the origin.
    max_speed : float, optional
        Saturation of ``||x'||`` (m/s); None for none. In 1-D this is the interval ``[-v, v]``.
    check_stability : bool, default True
        Refuse (``StabilityError``) an A whose eigenvalues do not all have negative real part.

    Examples
    --------
    >>> ds = LinearDS(-3.0, max_speed=2.0)            # Fig. 6: x' = -3x saturated at 2
    >>> ds(np.array([0.5])), ds(np.array([1.0]))
    (array([-1.5]), array([-2.]))
    >>> ds2 = LinearDS([[-1.5, 1.5], [-2.4, -6.0]], max_speed=2.0)   # eq. 44
    """

    def __init__(self, A: npt.ArrayLike, attractor: npt.ArrayLike | None = None,
                 max_speed: float | None = None, check_stability: bool = True):
        A = np.asarray(A, dtype=float)
        if A.ndim == 0:
            A = A.reshape(1, 1)
        if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
            raise ConfigError(f"A: expected a square (d, d) matrix or a scalar, found shape {A.shape}")
        if not np.all(np.isfinite(A)):
            raise ConfigError("A: expected finite entries, found NaN or infinity")
        d = A.shape[0]
        xs = np.zeros(d) if attractor is None else np.asarray(attractor, dtype=float).reshape(-1)
        if xs.shape != (d,) or not np.all(np.isfinite(xs)):
            raise ConfigError(f"attractor: expected {d} finite coordinates, found {np.asarray(attractor)!r}")
        if max_speed is not None and not (math.isfinite(max_speed) and max_speed > 0):
            raise ConfigError(f"max_speed: expected a positive finite speed (m/s), found {max_speed!r}")
        eig = np.linalg.eigvals(A)
        if check_stability and not np.all(eig.real < 0):
            raise StabilityError(f"A: expected a Hurwitz matrix (all eigenvalues with negative real "
                                 f"part), found eigenvalues {np.round(eig, 6).tolist()}")
        self._A = A.copy()
        self._A.flags.writeable = False
        self._rows = A.tolist()
        self._xs = xs.copy()
        self._xs.flags.writeable = False
        self._xs_list = xs.tolist()
        self._max_speed = None if max_speed is None else float(max_speed)
        self._dim = d

    @property
    def dim(self) -> int:
        """State dimension d."""
        return self._dim

    @property
    def attractor(self) -> np.ndarray:
        """``x*`` (m), shape (d,) (read-only)."""
        return self._xs

    @property
    def A(self) -> np.ndarray:
        """System matrix, shape (d, d) (read-only)."""
        return self._A

    @property
    def max_speed(self) -> float | None:
        """Norm saturation (m/s), or None."""
        return self._max_speed

    def __call__(self, X: npt.ArrayLike) -> np.ndarray:
        """Velocities ``x'`` (m/s) at ``X``: shape (N, d) -> (N, d), (d,) -> (d,)."""
        P, single = _points(X, self._dim)
        d = self._dim
        E = [P[:, j] - self._xs_list[j] for j in range(d)]
        cols = []
        for row in self._rows:
            acc = row[0] * E[0]
            for j in range(1, d):
                acc = acc + row[j] * E[j]
            cols.append(acc)
        if self._max_speed is not None:
            s = cols[0] * cols[0]
            for j in range(1, d):
                s = s + cols[j] * cols[j]
            norm = np.sqrt(s)
            over = norm > self._max_speed
            scale = np.where(over, self._max_speed / np.where(over, norm, 1.0), 1.0)
            cols = [np.where(over, c * scale, c) for c in cols]
        out = np.stack(cols, axis=1)
        return out[0] if single else out

    def at_point(self, x: Sequence[float]) -> list[float]:
        """``x'`` at one point, in plain Python floats (same arithmetic as ``ds(x)``).

        Parameters
        ----------
        x : sequence of float, length d

        Returns
        -------
        list of float, length d
        """
        xs = self._xs_list
        d = self._dim
        e = [x[j] - xs[j] for j in range(d)]
        out = []
        for row in self._rows:
            acc = row[0] * e[0]
            for j in range(1, d):
                acc = acc + row[j] * e[j]
            out.append(acc)
        v = self._max_speed
        if v is not None:
            s = out[0] * out[0]
            for j in range(1, d):
                s = s + out[j] * out[j]
            norm = math.sqrt(s)
            if norm > v:
                scale = v / norm
                out = [c * scale for c in out]
        return out

    def __repr__(self) -> str:
        return (f"LinearDS(A={self._A.tolist()}, attractor={self._xs.tolist()}, "
                f"max_speed={self._max_speed})")


class NullDS:
    """The null DS ``x' = 0`` (Section 6.1): the robot holds still and only complies.

    Parameters
    ----------
    dim : int
        State dimension d.

    Notes
    -----
    ``attractor`` is None: every point is an equilibrium.
    """

    attractor = None

    def __init__(self, dim: int):
        if int(dim) != dim or dim < 1:
            raise ConfigError(f"dim: expected a positive integer, found {dim!r}")
        self._dim = int(dim)

    @property
    def dim(self) -> int:
        """State dimension d."""
        return self._dim

    def __call__(self, X: npt.ArrayLike) -> np.ndarray:
        """Zeros of the shape of ``X``: (N, d) -> (N, d), (d,) -> (d,)."""
        P, single = _points(X, self._dim)
        out = np.zeros_like(P)
        return out[0] if single else out

    def at_point(self, x: Sequence[float]) -> list[float]:
        """``[0.0] * d``."""
        if len(x) != self._dim:
            raise DataError(f"x: expected {self._dim} coordinates, found {len(x)}")
        return [0.0] * self._dim

    def __repr__(self) -> str:
        return f"NullDS(dim={self._dim})"


class PolarDS:
    """Planar limit-cycle DS of eq. 45: ``theta' = omega``, ``r' = -k (r - r0)``.

    With ``x1 - c1 = r cos(theta)`` and ``x2 - c2 = r sin(theta)``::

        x1' = -k (r - r0) (x1 - c1) / r - omega (x2 - c2)
        x2' = -k (r - r0) (x2 - c2) / r + omega (x1 - c1)

    Parameters
    ----------
    angular_velocity : float, default 10
        ``omega`` (rad/s); positive is counter-clockwise.
    radial_gain : float, default 15
        ``k`` (1/s), positive.
    radius : float, default 0.022
        ``r0`` (m), the radius of the limit cycle (0 gives a spiral sink at the centre).
    center : array-like, shape (2,), default (0, 0)
        Centre of the cycle (m).

    Notes
    -----
    The attracting set is the circle ``||x - center|| = radius``, not a point. ``attractor``
    is the centre of that circle (the reference point of the DS; it is a true attractor only
    for ``radius = 0``); ``radius`` gives the cycle. At the centre itself the direction is
    undefined and the velocity is taken as zero.

    Use :meth:`pair` for the paper's counter-clockwise ``f1`` and clockwise ``f2``.

    Examples
    --------
    >>> f1, f2 = PolarDS.pair()              # eq. 45: omega = +-10, k = 15, r0 = 0.022
    """

    def __init__(self, angular_velocity: float = 10.0, radial_gain: float = 15.0, radius: float = 0.022,
                 center: npt.ArrayLike = (0.0, 0.0)):
        c = np.asarray(center, dtype=float).reshape(-1)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ConfigError(f"center: expected 2 finite coordinates, found {np.asarray(center)!r}")
        for name, v, ok in (("angular_velocity", angular_velocity, math.isfinite(angular_velocity)),
                            ("radial_gain", radial_gain, math.isfinite(radial_gain) and radial_gain > 0),
                            ("radius", radius, math.isfinite(radius) and radius >= 0)):
            if not ok:
                raise ConfigError(f"{name}: invalid value {v!r}")
        self._omega = float(angular_velocity)
        self._k = float(radial_gain)
        self._r0 = float(radius)
        self._c = c.copy()
        self._c.flags.writeable = False
        self._c_list = c.tolist()

    @classmethod
    def pair(cls, angular_speed: float = 10.0, radial_gain: float = 15.0, radius: float = 0.022,
             center: npt.ArrayLike = (0.0, 0.0)) -> tuple[PolarDS, PolarDS]:
        """``(f1, f2)``: the counter-clockwise and the clockwise DS of eq. 45 (Fig. 8)."""
        w = abs(float(angular_speed))
        return cls(w, radial_gain, radius, center), cls(-w, radial_gain, radius, center)

    dim = 2

    @property
    def attractor(self) -> np.ndarray:
        """Centre of the limit cycle (m), shape (2,) (see Notes)."""
        return self._c

    @property
    def center(self) -> np.ndarray:
        """Centre of the limit cycle (m), shape (2,)."""
        return self._c

    @property
    def radius(self) -> float:
        """Radius ``r0`` of the limit cycle (m)."""
        return self._r0

    @property
    def angular_velocity(self) -> float:
        """``omega`` (rad/s), positive counter-clockwise."""
        return self._omega

    @property
    def radial_gain(self) -> float:
        """``k`` (1/s)."""
        return self._k

    def __call__(self, X: npt.ArrayLike) -> np.ndarray:
        """Velocities (m/s) at ``X``: shape (N, 2) -> (N, 2), (2,) -> (2,)."""
        P, single = _points(X, 2)
        dx = P[:, 0] - self._c_list[0]
        dy = P[:, 1] - self._c_list[1]
        r = np.sqrt(dx * dx + dy * dy)
        zero = r == 0.0
        rdot = -self._k * (r - self._r0)
        rs = np.where(zero, 1.0, r)
        vx = np.where(zero, 0.0, rdot * dx / rs - self._omega * dy)
        vy = np.where(zero, 0.0, rdot * dy / rs + self._omega * dx)
        out = np.stack([vx, vy], axis=1)
        return out[0] if single else out

    def at_point(self, x: Sequence[float]) -> list[float]:
        """Velocity at one point in plain Python floats (same arithmetic as ``ds(x)``)."""
        if len(x) != 2:
            raise DataError(f"x: expected 2 coordinates, found {len(x)}")
        dx = x[0] - self._c_list[0]
        dy = x[1] - self._c_list[1]
        r = math.sqrt(dx * dx + dy * dy)
        if r == 0.0:
            return [0.0, 0.0]
        rdot = -self._k * (r - self._r0)
        return [rdot * dx / r - self._omega * dy, rdot * dy / r + self._omega * dx]

    def __repr__(self) -> str:
        return (f"PolarDS(angular_velocity={self._omega}, radial_gain={self._k}, radius={self._r0}, "
                f"center={self._c.tolist()})")
