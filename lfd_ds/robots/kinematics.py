"""UR5 (CB3) kinematics in numpy: DH forward kinematics, Jacobian, IK, rotations, and the
pure differential-kinematics steps of the Cartesian velocity controller.

Everything here is a pure function of its arguments (no PyBullet), so the URDF can be
checked against it and the controller's pieces can be tested alone.

Conventions
-----------
* Standard Denavit-Hartenberg, ``T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, with Universal
  Robots' published parameters for the UR5 "serie 3" (CB3) [1]_. Frame 0 is UR's *Base* frame
  (the frame the UR controller reports the TCP in), frame 6 the tool flange (ROS ``tool0``).
* Quaternions are ``(x, y, z, w)`` like PyBullet; rotation matrices act on column vectors.
* Lengths in metres, angles in radians.

References
----------
.. [1] Universal Robots, "DH parameters for calculations of kinematics and dynamics",
   https://www.universal-robots.com/articles/ur/application-installation/dh-parameters-for-calculations-of-kinematics-and-dynamics/
   (UR5 CB3 row); identical to ``ur_description/config/ur5/physical_parameters.yaml``.
.. [2] Y. Nakamura and H. Hanafusa, "Inverse kinematic solutions with singularity robustness
   for robot manipulator control", J. Dyn. Sys., Meas., Control 108(3), 1986 (damped least
   squares).
.. [3] A. A. Maciejewski and C. A. Klein, "Numerical filtering for the operation of robotic
   manipulators through kinematically singular configurations", J. Robotic Systems 5(6), 1988
   (damping gated by the smallest singular value).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from lfd_ds._vec3 import quat_matrix
from lfd_ds.ds.orientation import rotation_vector
from lfd_ds.errors import ConfigError

__all__ = [
    "UR5_DH",
    "DHParameters",
    "dh_transform",
    "forward_kinematics",
    "link_frames",
    "jacobian",
    "inverse_kinematics",
    "quat_to_matrix",
    "matrix_to_quat",
    "quat_multiply",
    "quat_conjugate",
    "rotation_error",
    "quat_to_rotvec",
    "rotvec_to_quat",
    "integrate_quaternion",
    "midpoint_quaternion",
    "cross3",
    "dls_solve",
    "scale_to_limits",
    "workspace_filter",
    "clamp_norm",
    "translation",
]


class DHParameters(NamedTuple):
    """Standard DH table of a 6-joint arm: each field has shape (6,)."""

    d: np.ndarray
    a: np.ndarray
    alpha: np.ndarray


#: UR5 CB3 ("UR5 serie 3") standard DH parameters [1]_ (m, m, rad).
UR5_DH = DHParameters(
    d=np.array([0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823]),
    a=np.array([0.0, -0.42500, -0.39225, 0.0, 0.0, 0.0]),
    alpha=np.array([np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0]),
)


def translation(xyz: npt.ArrayLike) -> np.ndarray:
    """Homogeneous transform (4, 4) of a pure translation ``xyz`` (3,)."""
    T = np.eye(4)
    T[:3, 3] = np.asarray(xyz, dtype=float)
    return T


def dh_transform(theta: npt.ArrayLike, d: float, a: float, alpha: float) -> np.ndarray:
    """``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` for a batch of angles.

    Parameters
    ----------
    theta : array-like, shape (...)
        Joint angles (rad).
    d, a, alpha : float
        DH offset (m), length (m) and twist (rad).

    Returns
    -------
    T : ndarray, shape (..., 4, 4)
    """
    th = np.asarray(theta, dtype=float)
    ct, st = np.cos(th), np.sin(th)
    ca, sa = np.cos(alpha), np.sin(alpha)
    T = np.zeros(th.shape + (4, 4))
    T[..., 0, 0] = ct
    T[..., 0, 1] = -st * ca
    T[..., 0, 2] = st * sa
    T[..., 0, 3] = a * ct
    T[..., 1, 0] = st
    T[..., 1, 1] = ct * ca
    T[..., 1, 2] = -ct * sa
    T[..., 1, 3] = a * st
    T[..., 2, 1] = sa
    T[..., 2, 2] = ca
    T[..., 2, 3] = d
    T[..., 3, 3] = 1.0
    return T


def link_frames(q: npt.ArrayLike, dh: DHParameters = UR5_DH) -> np.ndarray:
    """Base-frame poses of DH frames 0..6.

    Parameters
    ----------
    q : array-like, shape (..., 6)
        Joint angles (rad).

    Returns
    -------
    frames : ndarray, shape (..., 7, 4, 4)
        ``frames[..., i]`` is DH frame i in the base frame (frame 0 is the identity).
    """
    q = np.asarray(q, dtype=float)
    if q.shape[-1] != 6:
        raise ConfigError(f"joint angles: expected shape (..., 6), found {q.shape}")
    out = np.empty(q.shape[:-1] + (7, 4, 4))
    T = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4)).copy()
    out[..., 0, :, :] = T
    for i in range(6):
        T = T @ dh_transform(q[..., i], dh.d[i], dh.a[i], dh.alpha[i])
        out[..., i + 1, :, :] = T
    return out


def forward_kinematics(q: npt.ArrayLike, tool: npt.ArrayLike | None = None,
                       dh: DHParameters = UR5_DH) -> np.ndarray:
    """Pose of the flange (or of a tool point) in the base frame.

    Parameters
    ----------
    q : array-like, shape (..., 6)
        Joint angles (rad).
    tool : array-like, shape (4, 4), optional
        Tool transform from the flange (DH frame 6) to the tool point; identity if omitted.

    Returns
    -------
    T : ndarray, shape (..., 4, 4)
    """
    T = link_frames(q, dh)[..., 6, :, :]
    if tool is not None:
        T = T @ np.asarray(tool, dtype=float)
    return T


def jacobian(q: npt.ArrayLike, tool: npt.ArrayLike | None = None,
             dh: DHParameters = UR5_DH) -> np.ndarray:
    """Geometric Jacobian of the tool point, ``[J_v; J_w]`` in the base frame.

    Parameters
    ----------
    q : array-like, shape (6,)
    tool : array-like, shape (4, 4), optional

    Returns
    -------
    J : ndarray, shape (6, 6)
        Linear (rows 0-2, m/rad) and angular (rows 3-5) velocity per joint rate.
    """
    F = link_frames(np.asarray(q, dtype=float).reshape(6), dh)
    p = F[6] @ (np.eye(4) if tool is None else np.asarray(tool, dtype=float))
    p_e = p[:3, 3]
    J = np.empty((6, 6))
    for i in range(6):
        z = F[i][:3, 2]  # joint i+1 turns about z of DH frame i
        J[:3, i] = np.cross(z, p_e - F[i][:3, 3])
        J[3:, i] = z
    return J


def inverse_kinematics(position: npt.ArrayLike, rotation: npt.ArrayLike, q0: npt.ArrayLike,
                       tool: npt.ArrayLike | None = None, tol: float = 1e-9,
                       max_iter: int = 200, dh: DHParameters = UR5_DH) -> np.ndarray:
    """Joint angles placing the tool point at a pose, by damped Newton steps from ``q0``.

    The solution is the one continuously connected to ``q0`` (same elbow/wrist branch).

    Parameters
    ----------
    position : array-like, shape (3,)
        Target position in the base frame (m).
    rotation : array-like, shape (3, 3)
        Target orientation (rotation matrix, base frame).
    q0 : array-like, shape (6,)
        Initial guess that selects the branch.
    tool : array-like, shape (4, 4), optional
    tol : float
        Convergence threshold on the pose error norm (m and rad).

    Returns
    -------
    q : ndarray, shape (6,)

    Raises
    ------
    ConfigError
        If the pose is not reached (out of reach or across a singularity from ``q0``).
    """
    x_d = np.asarray(position, dtype=float).reshape(3)
    R_d = np.asarray(rotation, dtype=float).reshape(3, 3)
    q = np.asarray(q0, dtype=float).reshape(6).copy()
    err = np.inf
    for _ in range(max_iter):
        T = forward_kinematics(q, tool, dh)
        e = np.concatenate([x_d - T[:3, 3], _rotvec(R_d @ T[:3, :3].T)])
        err = float(np.linalg.norm(e))
        if err < tol:
            return q
        J = jacobian(q, tool, dh)
        step, _ = dls_solve(J, e, sigma_threshold=0.05, max_damping=0.05)
        n = np.linalg.norm(step)
        if n > 0.5:  # keep Newton steps small so the branch is kept
            step *= 0.5 / n
        q += step
    raise ConfigError(
        f"inverse kinematics: expected a reachable pose at {x_d.round(4).tolist()} m, "
        f"found a residual pose error of {err:.3g} after {max_iter} iterations"
    )


# -- rotations -----------------------------------------------------------------------------

def quat_to_matrix(quat: npt.ArrayLike) -> np.ndarray:
    """Rotation matrices from unit quaternions ``(x, y, z, w)``.

    Parameters
    ----------
    quat : array-like, shape (..., 4)

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
    """
    q = np.asarray(quat, dtype=float)
    rows = [quat_matrix(*r) for r in q.reshape(-1, 4).tolist()]
    return np.array(rows, dtype=float).reshape(q.shape[:-1] + (3, 3))


def matrix_to_quat(R: npt.ArrayLike) -> np.ndarray:
    """Unit quaternion ``(x, y, z, w)`` with ``w >= 0`` of a rotation matrix (3, 3)."""
    m = np.asarray(R, dtype=float).reshape(3, 3)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q = np.asarray(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def quat_multiply(q1: npt.ArrayLike, q2: npt.ArrayLike) -> np.ndarray:
    """Hamilton product ``q1 * q2`` of quaternions ``(x, y, z, w)`` (rotation q2, then q1)."""
    x1, y1, z1, w1 = np.asarray(q1, dtype=float)
    x2, y2, z2, w2 = np.asarray(q2, dtype=float)
    return np.array([
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
    ])


def quat_conjugate(q: npt.ArrayLike) -> np.ndarray:
    """Inverse of a unit quaternion ``(x, y, z, w)``."""
    x, y, z, w = np.asarray(q, dtype=float)
    return np.array([-x, -y, -z, w])


def _rotvec(R: np.ndarray) -> np.ndarray:
    """Axis-angle vector (3,) of a rotation matrix, angle in [0, pi]."""
    cos = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    angle = float(np.arccos(cos))
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-7:
        return 0.5 * v
    if np.pi - angle < 1e-6:  # near pi: axis from the symmetric part
        axis = np.sqrt(np.maximum((np.diag(R) + 1.0) / 2.0, 0.0))
        k = int(np.argmax(axis))
        axis[k] = axis[k] if axis[k] > 0 else 1.0
        for j in range(3):
            if j != k:
                axis[j] = np.copysign(axis[j], R[k, j] + R[j, k])
        return angle * axis / np.linalg.norm(axis)
    return angle / (2.0 * np.sin(angle)) * v


def quat_to_rotvec(quat: npt.ArrayLike) -> np.ndarray:
    """Rotation vector (3,) of a unit quaternion ``(x, y, z, w)``: axis times angle, angle in
    [0, pi] (rad); UR's ``(rx, ry, rz)`` of a TCP pose."""
    x, y, z, w = (float(a) for a in quat)
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        k = 2.0 / max(w, 1e-300)
    else:
        k = 2.0 * math.atan2(s, w) / s
    return np.array([x * k, y * k, z * k])


def rotvec_to_quat(rotvec: npt.ArrayLike) -> np.ndarray:
    """Unit quaternion ``(x, y, z, w)`` with ``w >= 0`` of a rotation vector (3,) (rad)."""
    rx, ry, rz = (float(a) for a in rotvec)
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle < 1e-12:
        n = math.sqrt(1.0 + 0.25 * angle * angle)
        return np.array([0.5 * rx / n, 0.5 * ry / n, 0.5 * rz / n, 1.0 / n])
    k = math.sin(angle / 2) / angle
    q = np.array([rx * k, ry * k, rz * k, math.cos(angle / 2)])
    return -q if q[3] < 0 else q


def rotation_error(q_ref: npt.ArrayLike, q: npt.ArrayLike) -> np.ndarray:
    """Axis-angle vector (3,) of ``q_ref * q^-1`` in the base frame (rad).

    Rotating the current orientation ``q`` by this vector (as an angular velocity times
    one second) reaches ``q_ref``; the shortest way is taken (sign of the quaternion).
    """
    return np.array(rotation_vector(q_ref, q))       # the orientation DS's log map, one formula


def integrate_quaternion(q: npt.ArrayLike, rotvec: npt.ArrayLike) -> np.ndarray:
    """``exp(rotvec) * q``: orientation ``q`` (x, y, z, w) turned by a base-frame rotation vector (rad)."""
    q = np.asarray(q, dtype=float)
    rv = np.asarray(rotvec, dtype=float)
    angle = float(np.linalg.norm(rv))
    if angle < 1e-15:
        return q.copy()
    dq = np.concatenate([rv / angle * math.sin(angle / 2), [math.cos(angle / 2)]])
    out = quat_multiply(dq, q)
    return out / np.linalg.norm(out)


def midpoint_quaternion(q0, q1) -> list[float]:
    """Normalised mean of two nearby unit quaternions (x, y, z, w), taking ``q ~ -q`` into account.

    For a constant angular velocity this is the orientation half-way between them.
    """
    sign = 1.0 if sum(a * b for a, b in zip(q0, q1, strict=True)) >= 0 else -1.0
    mid = [a + sign * b for a, b in zip(q0, q1, strict=True)]
    norm = math.sqrt(sum(a * a for a in mid))
    return [a / norm for a in mid]


def cross3(a, b) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross costs about 20x more on such small inputs)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


# -- differential kinematics (pure steps of the velocity controller) -----------------------

def dls_solve(J: np.ndarray, xi: np.ndarray, sigma_threshold: float = 0.05,
              max_damping: float = 0.05) -> tuple[np.ndarray, float]:
    """Damped-least-squares joint rates for a twist, damping gated by the smallest singular value.

    .. math:: \\dot q = \\sum_i \\frac{\\sigma_i}{\\sigma_i^2 + \\lambda^2} v_i u_i^T \\xi, \\quad
              \\lambda^2 = \\lambda_{max}^2 (1 - (\\sigma_{min}/\\epsilon)^2) \\text{ if }
              \\sigma_{min} < \\epsilon \\text{ else } 0

    Away from singularities this is the exact inverse; near one the damping rises smoothly
    to ``max_damping`` (Nakamura & Hanafusa 1986; Maciejewski & Klein 1988).

    Parameters
    ----------
    J : ndarray, shape (m, n)
        Jacobian.
    xi : ndarray, shape (m,)
        Desired twist.
    sigma_threshold : float
        Singular value ``epsilon`` below which damping starts.
    max_damping : float
        Damping ``lambda_max`` reached at a singularity.

    Returns
    -------
    qd : ndarray, shape (n,)
        Joint rates.
    sigma_min : float
        Smallest singular value of ``J``.
    """
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    sigma_min = float(s[-1])
    lam2 = 0.0
    if sigma_min < sigma_threshold:
        lam2 = max_damping ** 2 * (1.0 - (sigma_min / sigma_threshold) ** 2)
    gain = s / (s * s + lam2) if lam2 > 0 else 1.0 / s
    return Vt.T @ (gain * (U.T @ xi)), sigma_min


def scale_to_limits(qd: np.ndarray, limits: np.ndarray) -> tuple[np.ndarray, float]:
    """Scale joint rates uniformly so that ``|qd_i| <= limits_i`` (direction kept).

    Returns
    -------
    qd : ndarray, shape (n,)
    scale : float
        The factor applied, in (0, 1].
    """
    ratio = float(np.max(np.abs(qd) / limits))
    if ratio <= 1.0:
        return qd, 1.0
    return qd / ratio, 1.0 / ratio


def workspace_filter(x: np.ndarray, v: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Zero every velocity component that pushes a point already outside a box further out.

    This is the workspace rule of the authors' UR5 admittance controller (per axis; it acts
    on velocity, positions are not clamped).

    Parameters
    ----------
    x, v : ndarray, shape (3,)
        Position (m) and commanded velocity (m/s).
    low, high : ndarray, shape (3,)
        Box corners (m).
    """
    out = v.copy()
    out[(x <= low) & (v < 0)] = 0.0
    out[(x >= high) & (v > 0)] = 0.0
    return out


def clamp_norm(v: np.ndarray, max_norm: float) -> np.ndarray:
    """``v`` scaled down to norm ``max_norm`` if longer."""
    n = math.sqrt(float(v @ v))
    return v * (max_norm / n) if n > max_norm else v
