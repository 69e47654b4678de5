"""Limits on every command: speed, acceleration and a workspace box, whatever the task or the
person asks for.

:func:`limit_command` is applied to the desired velocity last, after the composition of the task
and the admittance (eqs. 1/12 of Khoramshahi & Billard 2020), so no mode of the controller (a
proactive task, a strong push, a wrong belief) can exceed them:

1. the norm is clamped to ``max_speed``;
2. the change from the previous command is clamped to ``max_acceleration * dt`` (norm);
3. near a face of the workspace box, the velocity component toward it is limited to what can still
   be stopped in the distance left at ``max_acceleration``, in discrete time (a speed that falls by
   ``a dt`` per tick covers ``v^2 / 2a + v dt / 2``, so ``v <= a dt (sqrt(1/4 + 2 d / (a dt^2)) - 1/2)``,
   about ``sqrt(2 a d)``), and to zero outside the box: the robot slows down before the boundary
   instead of hitting it. Applied last, it wins where it and the acceleration limit disagree (by a
   fraction of ``a dt``, near a face).

The limits shape the command only; they do not feed back into the detector or the admittance
states, so h stays in [0, 1] and the admittance law is unchanged. Slowing a passive admittance
only removes kinetic energy from the human-robot port (it cannot inject any).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lfd_ds.errors import ConfigError

__all__ = ["CommandLimits", "limit_command"]


@dataclass(frozen=True)
class CommandLimits:
    """Bounds on the commanded TCP velocity.

    Attributes
    ----------
    max_speed : float
        m/s.
    max_acceleration : float
        m/s^2 (None: no acceleration limit).
    workspace : ((3,), (3,)) or None
        Low and high corners of the box (m, base frame).
    """

    max_speed: float = 0.5
    max_acceleration: float | None = 2.0
    workspace: tuple | None = None

    def __post_init__(self):
        if not (math.isfinite(self.max_speed) and self.max_speed > 0):
            raise ConfigError(
                f"CommandLimits.max_speed: expected a positive speed (m/s), found {self.max_speed!r}"
            )
        if self.max_acceleration is not None and not (
            math.isfinite(self.max_acceleration) and self.max_acceleration > 0
        ):
            raise ConfigError(
                f"CommandLimits.max_acceleration: expected a positive acceleration (m/s^2) or None, "
                f"found {self.max_acceleration!r}"
            )
        if self.workspace is not None:
            lo, hi = (tuple(float(a) for a in np.asarray(c, dtype=float).reshape(-1)) for c in self.workspace)
            if len(lo) != len(hi) or any(a >= b for a, b in zip(lo, hi, strict=True)):
                raise ConfigError(f"CommandLimits.workspace: expected low < high, found {lo}, {hi}")
            object.__setattr__(self, "workspace", (lo, hi))

    def as_dict(self) -> dict:
        return {
            "max_speed_mps": self.max_speed,
            "max_acceleration_mps2": self.max_acceleration,
            "workspace_m": None
            if self.workspace is None
            else [list(self.workspace[0]), list(self.workspace[1])],
        }


#: The workspace cap's pre-check counts a speed as stoppable without the square root only when it
#: is below the cap by this relative margin (the rest goes through :func:`_stoppable`).
_SAFE = 1.0 - 1e-9


def _stoppable(room: float, step: float, dt: float) -> float:
    """Largest speed that can be brought to zero within ``room`` (m), losing ``step`` (m/s) per tick."""
    if room <= 0.0:
        return 0.0
    return min(room / dt, step * (math.sqrt(0.25 + 2.0 * room / (step * dt)) - 0.5))


def limit_command(
    cmd: Sequence[float], prev: Sequence[float], x: Sequence[float] | None, limits: CommandLimits, dt: float
) -> list[float]:
    """The command after the limits (pure; see the module docstring).

    Parameters
    ----------
    cmd : sequence of float, length d
        Desired velocity (m/s).
    prev : sequence of float, length d
        The previous command (m/s).
    x : sequence of float or None
        Current position (m); None skips the workspace limit.
    limits : CommandLimits
    dt : float
        Control period (s).
    """
    n = len(cmd)
    vmax = limits.max_speed
    a_max = limits.max_acceleration
    if n == 3:
        v = _speed_and_acceleration3(cmd, prev, vmax, a_max, dt)
    else:
        v = _speed_and_acceleration(cmd, prev, vmax, a_max, dt)
    box = limits.workspace
    if box is not None and x is not None:
        lo, hi = box
        step = (a_max if a_max is not None else 2.0) * dt
        # vi > _stoppable(room) iff vi^2 + vi step > 2 a room or vi dt > room: the square root is
        # skipped only where the speed is below the cap by a relative margin far above rounding
        two_a = 2.0 * step / dt * _SAFE
        for i in range(min(n, len(lo))):
            vi = v[i]
            if vi > 0.0:
                room = hi[i] - x[i]
                if room <= 0.0 or vi * (vi + step) >= two_a * room or vi * dt >= room * _SAFE:
                    cap = _stoppable(room, step, dt)
                    if vi > cap:
                        v[i] = cap
            elif vi < 0.0:
                room = x[i] - lo[i]
                if room <= 0.0 or vi * (vi - step) >= two_a * room or -vi * dt >= room * _SAFE:
                    cap = _stoppable(room, step, dt)
                    if vi < -cap:
                        v[i] = -cap
    return v


def _speed_and_acceleration(cmd: Sequence[float], prev: Sequence[float], vmax: float, a_max: float | None,
                            dt: float) -> list[float]:
    """The speed limit, then the acceleration limit (a new list)."""
    v = list(cmd)
    n = len(v)
    s = 0.0
    for a in v:
        s += a * a
    if s > vmax * vmax:
        k = vmax / math.sqrt(s)
        v = [a * k for a in v]
    if a_max is not None:
        step = a_max * dt
        d = [v[i] - prev[i] for i in range(n)]
        s = 0.0
        for a in d:
            s += a * a
        if s > step * step:
            k = step / math.sqrt(s)
            v = [prev[i] + d[i] * k for i in range(n)]
    return v


def _speed_and_acceleration3(cmd: Sequence[float], prev: Sequence[float], vmax: float, a_max: float | None,
                             dt: float) -> list[float]:
    """:func:`_speed_and_acceleration` for n = 3, unrolled for the 1 kHz loop: the same operations
    in the same order, so the same floats bit for bit (tested on fuzzed inputs)."""
    v0, v1, v2 = cmd
    s = v0 * v0 + v1 * v1 + v2 * v2
    if s > vmax * vmax:
        k = vmax / math.sqrt(s)
        v0, v1, v2 = v0 * k, v1 * k, v2 * k
    if a_max is not None:
        step = a_max * dt
        p0, p1, p2 = prev
        d0, d1, d2 = v0 - p0, v1 - p1, v2 - p2
        s = d0 * d0 + d1 * d1 + d2 * d2
        if s > step * step:
            k = step / math.sqrt(s)
            v0, v1, v2 = p0 + d0 * k, p1 + d1 * k, p2 + d2 * k
    return [v0, v1, v2]
