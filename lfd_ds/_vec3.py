"""Small helpers on 3-vectors (plain floats) for the simulated person and the disturbances, and the
rotation matrix of a quaternion (one formula for the orientation DS and the kinematics)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from lfd_ds.errors import ConfigError

__all__ = ["unit3", "clamp3", "point3", "quat_matrix"]


def unit3(v: Sequence[float]) -> tuple[list[float], float]:
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if n < 1e-12:
        return [0.0, 0.0, 0.0], 0.0
    return [v[0] / n, v[1] / n, v[2] / n], n


def clamp3(v: list[float], limit: float) -> list[float]:
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if n > limit:
        s = limit / n
        return [v[0] * s, v[1] * s, v[2] * s]
    return v


def point3(name: str, value) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name}: expected 3 finite coordinates (m), found {np.asarray(value).tolist()}")
    return float(arr[0]), float(arr[1]), float(arr[2])


def quat_matrix(x: float, y: float, z: float, w: float) -> list[list[float]]:
    """The 3x3 rotation matrix (nested lists) of the unit quaternion ``(x, y, z, w)`` (not normalised
    here: callers check or normalise)."""
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
