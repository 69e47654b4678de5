"""Disturbances of a UR5 session: bumps, shoves, vibration, wobble and random forces on the tool.

:class:`Impact` (a half-sine pulse with an optional rebound, a bump of an object against the
tool), :class:`Shove` (a longer, smooth push: someone or something leaning into the robot for
a fraction of a second), :class:`Vibration` (a sinusoid per axis with smooth fades, a machine or
a tool running nearby), :class:`Wobble` (a slow back-and-forth along one direction, a cable or a
hose pulling on the tool), :class:`ForceNoise` (band-limited random force) and
:class:`DisturbanceSchedule` (their sum, fast to evaluate at 1 kHz). Sensor noise and bias are
part of the F/T sensor model (:class:`~lfd_ds.robots.ft_sensor.FTSensorModel`) and its faults
(:class:`~lfd_ds.robots.faults.SensorFaults`).

They act on the simulated UR5 only through :meth:`~lfd_ds.robots.ur5.UR5Sim.apply_external_force`
(a callable evaluated every physics step, so a 10 ms impact is simulated exactly); the controller
feels them through the wrist F/T sensor and nothing else. The same items can also be read as
moments about the TCP (N m instead of N: a knock on a lever, a cable twisting the tool), summed
by a second schedule; :class:`WrenchMixer` then gives the simulator the whole wrench.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from lfd_ds._vec3 import point3, unit3
from lfd_ds.errors import ConfigError

__all__ = ["Impact", "Shove", "Vibration", "Wobble", "ForceNoise", "DisturbanceSchedule", "ForceMixer",
           "WrenchMixer"]


def _direction(name: str, value) -> tuple[float, float, float]:
    d = point3(name, value)
    u, n = unit3(d)
    if n == 0.0:
        raise ConfigError(f"{name}: expected a non-zero direction, found {list(d)}")
    return u[0], u[1], u[2]


@dataclass(frozen=True)
class Impact:
    """A bump against the tool: a half-sine force pulse, optionally followed by a rebound.

    ``F(t) = peak sin(pi (t - start) / duration) u`` for ``start <= t < start + duration``; with
    ``rebound = r > 0`` a second half-sine of ``-r peak u`` over the next ``duration`` (the object
    bouncing off the compliant contact). Impulse ``2 peak duration / pi`` (N s) for the first lobe.

    Parameters
    ----------
    start, duration : float
        Onset and length of the pulse (s), duration > 0 (5-20 ms for a bump).
    peak : float
        Peak force (N).
    direction : array-like, shape (3,)
        Direction (normalised here).
    rebound : float, default 0
        Relative size of the rebound lobe, in [0, 1].
    """

    start: float
    duration: float
    peak: float
    direction: tuple[float, float, float]
    rebound: float = 0.0
    kind: str = field(default="impact", init=False)
    dim: ClassVar[int] = 3
    state_dependent: ClassVar[bool] = False

    def __post_init__(self):
        if not (math.isfinite(self.start) and self.start >= 0 and math.isfinite(self.duration)
                and self.duration > 0):
            raise ConfigError(f"Impact: expected start >= 0 and duration > 0 (s), found {self.start!r}, "
                              f"{self.duration!r}")
        if not (math.isfinite(self.peak) and self.peak > 0):
            raise ConfigError(f"Impact.peak: expected a positive force (N), found {self.peak!r}")
        if not (0.0 <= self.rebound <= 1.0):
            raise ConfigError(f"Impact.rebound: expected 0 <= rebound <= 1, found {self.rebound!r}")
        object.__setattr__(self, "direction", _direction("Impact.direction", self.direction))

    @property
    def end(self) -> float:
        """End of the last lobe (s)."""
        return self.start + self.duration * (2 if self.rebound > 0 else 1)

    @property
    def impulse(self) -> float:
        """Impulse of the first lobe (N s)."""
        return 2.0 * self.peak * self.duration / math.pi

    def __call__(self, t: float, x=None, x_dot=None) -> tuple[float, float, float]:
        """The force (N, base frame) at time ``t`` (a :class:`~lfd_ds.actors.base.ForceSource`)."""
        m = self.value(t)
        u = self.direction
        return m * u[0], m * u[1], m * u[2]

    def value(self, t: float) -> float:
        """Signed magnitude along ``direction`` at time ``t`` (N)."""
        s = t - self.start
        if s < 0.0 or t >= self.end:
            return 0.0
        if s < self.duration:
            return self.peak * math.sin(math.pi * s / self.duration)
        return -self.rebound * self.peak * math.sin(math.pi * (s - self.duration) / self.duration)


@dataclass(frozen=True)
class Vibration:
    """A vibration of the tool: ``F_i(t) = a(t) A_i sin(2 pi f (t - start) + phi_i)`` per axis.

    The envelope ``a(t)`` rises and falls with raised-cosine fades of ``fade`` seconds so the
    vibration starts and stops smoothly.

    Parameters
    ----------
    start, duration : float
        Window (s).
    amplitude : array-like, shape (3,)
        Amplitude per axis ``A_i`` (N).
    frequency : float
        Frequency f (Hz).
    phase : array-like, shape (3,), default zeros
        Phase per axis (rad).
    fade : float, default 0.1
        Fade-in and fade-out time (s).
    """

    start: float
    duration: float
    amplitude: tuple[float, float, float]
    frequency: float
    phase: tuple[float, float, float] = (0.0, 0.0, 0.0)
    fade: float = 0.1
    kind: str = field(default="vibration", init=False)
    dim: ClassVar[int] = 3
    state_dependent: ClassVar[bool] = False

    def __post_init__(self):
        if not (math.isfinite(self.start) and self.start >= 0 and math.isfinite(self.duration)
                and self.duration > 0):
            raise ConfigError(f"Vibration: expected start >= 0 and duration > 0 (s), found {self.start!r}, "
                              f"{self.duration!r}")
        if not (math.isfinite(self.frequency) and self.frequency > 0):
            raise ConfigError(f"Vibration.frequency: expected a positive frequency (Hz), "
                              f"found {self.frequency!r}")
        if not (0.0 <= self.fade <= self.duration / 2):
            raise ConfigError(f"Vibration.fade: expected 0 <= fade <= duration / 2, found {self.fade!r}")
        object.__setattr__(self, "amplitude", point3("Vibration.amplitude", self.amplitude))
        object.__setattr__(self, "phase", point3("Vibration.phase", self.phase))

    @property
    def end(self) -> float:
        return self.start + self.duration

    @property
    def peak(self) -> float:
        """Largest force norm the vibration can reach (N)."""
        return math.sqrt(sum(a * a for a in self.amplitude))

    def __call__(self, t: float, x=None, x_dot=None) -> tuple[float, float, float]:
        """The force (N, base frame) at time ``t`` (a :class:`~lfd_ds.actors.base.ForceSource`)."""
        a = self.envelope(t)
        if a == 0.0:
            return 0.0, 0.0, 0.0
        w = 2.0 * math.pi * self.frequency * (t - self.start)
        A, ph = self.amplitude, self.phase
        return a * A[0] * math.sin(w + ph[0]), a * A[1] * math.sin(w + ph[1]), a * A[2] * math.sin(w + ph[2])

    def envelope(self, t: float) -> float:
        s = t - self.start
        if s < 0.0 or t >= self.end:
            return 0.0
        r = min(s, self.end - t)
        if self.fade > 0 and r < self.fade:
            return 0.5 - 0.5 * math.cos(math.pi * r / self.fade)
        return 1.0


@dataclass(frozen=True)
class Shove:
    """A smooth push of some length: ``F(t) = peak sin^2(pi (t - start) / duration) u``.

    Impulse ``peak duration / 2`` (N s). Longer than an impact (0.1-0.5 s), it is what a person
    bumping into the robot, or a part sliding against the tool, does.

    Parameters
    ----------
    start, duration : float
        Onset and length (s).
    peak : float
        Peak force (N).
    direction : array-like, shape (3,)
    """

    start: float
    duration: float
    peak: float
    direction: tuple[float, float, float]
    kind: str = field(default="shove", init=False)
    dim: ClassVar[int] = 3
    state_dependent: ClassVar[bool] = False

    def __post_init__(self):
        if not (math.isfinite(self.start) and self.start >= 0 and math.isfinite(self.duration)
                and self.duration > 0):
            raise ConfigError(f"Shove: expected start >= 0 and duration > 0 (s), found {self.start!r}, "
                              f"{self.duration!r}")
        if not (math.isfinite(self.peak) and self.peak > 0):
            raise ConfigError(f"Shove.peak: expected a positive force (N), found {self.peak!r}")
        object.__setattr__(self, "direction", _direction("Shove.direction", self.direction))

    @property
    def end(self) -> float:
        return self.start + self.duration

    @property
    def impulse(self) -> float:
        """Impulse (N s)."""
        return 0.5 * self.peak * self.duration

    def __call__(self, t: float, x=None, x_dot=None) -> tuple[float, float, float]:
        s = t - self.start
        if s < 0.0 or t >= self.end:
            return 0.0, 0.0, 0.0
        m = self.peak * math.sin(math.pi * s / self.duration) ** 2
        u = self.direction
        return m * u[0], m * u[1], m * u[2]


@dataclass(frozen=True)
class Wobble(Vibration):
    """A slow back-and-forth along one direction (0.1-2 Hz): ``F = a(t) A sin(2 pi f (t - start)) u``.

    A :class:`Vibration` whose per-axis amplitudes are ``A u`` (signed) in phase: a cable or hose
    that pulls on the tool and lets go. Slow forces are what the energy tank finds hardest to
    reject (the virtual admittance passes them).
    """

    kind: str = field(default="wobble", init=False)


@dataclass(frozen=True)
class ForceNoise:
    """Band-limited random force over a window: white noise at 1 kHz through a first-order
    low-pass of ``bandwidth`` Hz, scaled to ``rms`` N per axis (seeded), linearly interpolated.

    Parameters
    ----------
    start, duration : float
        Window (s).
    rms : float
        RMS force per axis (N).
    bandwidth : float
        Corner frequency (Hz).
    seed : int
    """

    start: float
    duration: float
    rms: float
    bandwidth: float = 10.0
    seed: int = 0
    kind: str = field(default="noise", init=False)
    dim: ClassVar[int] = 3
    state_dependent: ClassVar[bool] = False
    rate: ClassVar[float] = 1000.0

    def __post_init__(self):
        if not (math.isfinite(self.start) and self.start >= 0 and math.isfinite(self.duration)
                and self.duration > 0):
            raise ConfigError(f"ForceNoise: expected start >= 0 and duration > 0 (s), found {self.start!r}, "
                              f"{self.duration!r}")
        if not (math.isfinite(self.rms) and self.rms > 0 and math.isfinite(self.bandwidth)
                and self.bandwidth > 0):
            raise ConfigError(f"ForceNoise: expected rms > 0 (N) and bandwidth > 0 (Hz), found "
                              f"{self.rms!r}, {self.bandwidth!r}")
        n = int(math.ceil(self.duration * self.rate)) + 2
        rng = np.random.default_rng([int(self.seed), 31])
        w = rng.standard_normal((n + 200, 3))
        a = -math.expm1(-2.0 * math.pi * self.bandwidth / self.rate)
        y = np.zeros_like(w)
        for k in range(1, w.shape[0]):
            y[k] = y[k - 1] + a * (w[k] - y[k - 1])
        y = y[200:]                                          # past the filter's start-up
        y *= self.rms / np.sqrt(np.mean(y ** 2, axis=0))
        object.__setattr__(self, "_samples", y)

    @property
    def end(self) -> float:
        return self.start + self.duration

    def __call__(self, t: float, x=None, x_dot=None) -> tuple[float, float, float]:
        s = (t - self.start) * self.rate
        if s < 0.0 or t >= self.end:
            return 0.0, 0.0, 0.0
        k = int(s)
        f = s - k
        y = self._samples
        a, b = y[k], y[k + 1]
        return (float(a[0] + f * (b[0] - a[0])), float(a[1] + f * (b[1] - a[1])),
                float(a[2] + f * (b[2] - a[2])))


class DisturbanceSchedule:
    """The sum of disturbances (:class:`Impact`, :class:`Shove`, :class:`Vibration`, :class:`Wobble`,
    :class:`ForceNoise`), as a force of time (a :class:`~lfd_ds.actors.base.ForceSource` with
    ``state_dependent = False``).

    Parameters
    ----------
    items : sequence of Impact or Vibration

    Examples
    --------
    >>> sched = DisturbanceSchedule([Impact(1.0, 0.01, 40.0, (1, 0, 0))])
    >>> sched(1.005)
    (40.0, 0.0, 0.0)
    """

    dim = 3
    state_dependent = False

    def __init__(self, items: Sequence[Impact | Vibration] = ()):
        for it in items:
            if not isinstance(it, _KINDS):
                raise ConfigError(f"DisturbanceSchedule: expected Impact, Shove, Vibration, Wobble or "
                                  f"ForceNoise items, found {type(it).__name__}")
        self.items = tuple(sorted(items, key=lambda it: it.start))
        self._starts = [it.start for it in self.items]
        # latest end among the items that start before item i (so items[:i] are all over by then)
        ends, m = [], -math.inf
        for it in self.items:
            m = max(m, it.end)
            ends.append(m)
        self._ends_before = ends

    @property
    def windows(self) -> list[tuple[float, float, str]]:
        """``(start, end, kind)`` of every item (s)."""
        return [(it.start, it.end, it.kind) for it in self.items]

    def __len__(self) -> int:
        return len(self.items)

    def active_between(self, start: float, stop: float) -> bool:
        """Whether any item acts somewhere in ``[start, stop)`` (s)."""
        i = bisect.bisect_left(self._starts, stop)       # items[:i] start before ``stop``
        return i > 0 and self._ends_before[i - 1] > start

    def __call__(self, t: float, x=None, x_dot=None) -> tuple[float, float, float]:
        """Total disturbance force at time ``t`` (N, base frame); ``x`` and ``x_dot`` are unused."""
        fx = fy = fz = 0.0
        i = bisect.bisect_right(self._starts, t)          # items[i:] have not started
        if i == 0 or self._ends_before[i - 1] <= t:      # nothing running: the common case
            return fx, fy, fz
        for it in self.items[:i]:
            if t < it.start:
                break                                   # sorted: nothing later is active
            if t >= it.end:
                continue
            f = it(t)
            fx += f[0]
            fy += f[1]
            fz += f[2]
        return fx, fy, fz


_KINDS = (Impact, Shove, Vibration, ForceNoise)


class ForceMixer:
    """The external force on the TCP: the hand (held over a control period) plus disturbances.

    Pass it to :meth:`~lfd_ds.robots.ur5.UR5Sim.apply_external_force`; it is evaluated every physics
    step. :meth:`take_mean_disturbance` returns the mean disturbance force since the last call
    (the period's average, for the record).

    Parameters
    ----------
    disturbances : DisturbanceSchedule
    """

    def __init__(self, disturbances: DisturbanceSchedule):
        self.disturbances = disturbances
        self.hand = (0.0, 0.0, 0.0)
        self._sum = [0.0, 0.0, 0.0]
        self._n = 0

    def __call__(self, t: float) -> tuple[float, float, float]:
        h = self.hand
        if self.disturbances.items:
            d = self.disturbances(t)
            s = self._sum
            s[0] += d[0]
            s[1] += d[1]
            s[2] += d[2]
            self._n += 1
            return h[0] + d[0], h[1] + d[1], h[2] + d[2]
        self._n += 1
        return h

    def take_mean_disturbance(self) -> tuple[float, float, float]:
        n = self._n or 1
        out = (self._sum[0] / n, self._sum[1] / n, self._sum[2] / n)
        self._sum = [0.0, 0.0, 0.0]
        self._n = 0
        return out


class WrenchMixer(ForceMixer):
    """The external wrench on the TCP: the hand's force and moment (held over a control period)
    plus the force and the torque disturbances.

    A 6-value :class:`ForceMixer` for :meth:`~lfd_ds.robots.ur5.UR5Sim.apply_external_force`:
    force (N), then moment about the TCP (N m), base frame. :meth:`take_mean_torque` returns the
    mean torque disturbance since the last call.

    Parameters
    ----------
    disturbances : DisturbanceSchedule
        Forces (N).
    torques : DisturbanceSchedule
        The same kinds of items read as moments (N m).
    """

    def __init__(self, disturbances: DisturbanceSchedule, torques: DisturbanceSchedule):
        super().__init__(disturbances)
        self.torques = torques
        self.hand_torque = (0.0, 0.0, 0.0)
        self._tsum = [0.0, 0.0, 0.0]
        self._tn = 0

    def __call__(self, t: float) -> tuple[float, ...]:
        f = ForceMixer.__call__(self, t)
        h = self.hand_torque
        self._tn += 1
        if self.torques.items:
            d = self.torques(t)
            s = self._tsum
            s[0] += d[0]
            s[1] += d[1]
            s[2] += d[2]
            return f[0], f[1], f[2], h[0] + d[0], h[1] + d[1], h[2] + d[2]
        return f[0], f[1], f[2], h[0], h[1], h[2]

    def take_mean_torque(self) -> tuple[float, float, float]:
        n = self._tn or 1
        out = (self._tsum[0] / n, self._tsum[1] / n, self._tsum[2] / n)
        self._tsum = [0.0, 0.0, 0.0]
        self._tn = 0
        return out
