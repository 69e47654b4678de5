"""External-force signals: disturbances and simulated people (Khoramshahi & Billard 2020, Section 5).

A :class:`Signal` is a callable ``signal(t, x=None, x_dot=None) -> (dim,) force`` in newtons.
Disturbances depend on time only; simulated people react to the robot's position and
velocity. Signals add (``a + b``) and can be gated to a time window
(``signal.during(start, stop)``, :func:`schedule`).

=======================================  ==============================================
paper                                    here
=======================================  ==============================================
Gaussian noise N(0, sigma^2) (eq. 43)    :class:`GaussianNoise` (seeded, random access)
persistent push / step                   :class:`Constant` ``.during(start, stop)``
impulse train (eq. 43, Fig. 5)           :class:`ImpulseTrain`
human going to a goal (eqs. 11, 43)      :class:`PDHuman`
human demonstrating a DS (eq. 46)        :class:`VelocityTrackingHuman`
=======================================  ==============================================

Windows are half-open, ``start <= t < stop``, with a 1e-9 s tolerance so that sample times
``k dt`` computed in floating point land on the intended side of a boundary.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError

__all__ = [
    "Signal",
    "Zero",
    "Constant",
    "GaussianNoise",
    "ImpulseTrain",
    "PDHuman",
    "VelocityTrackingHuman",
    "Window",
    "Sum",
    "schedule",
]

TIME_TOL = 1e-9
"""Tolerance (s) on window boundaries."""


def _clamp_norm(v: list[float], limit: float | None) -> list[float]:
    if limit is None:
        return v
    s = math.sqrt(sum(a * a for a in v))
    if s > limit:
        return [a * (limit / s) for a in v]
    return v


def _vector(name: str, value, dim: int | None = None) -> list[float]:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if dim is not None and arr.shape[0] != dim:
        raise ConfigError(f"{name}: expected {dim} values, found {arr.shape[0]}")
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name}: expected finite values, found {np.asarray(value).tolist()}")
    return arr.tolist()


def _state(name: str, value, dim: int) -> list[float]:
    if value is None:
        raise DataError(f"{name}: this signal depends on the robot state; expected {name} of shape "
                        f"({dim},), found None")
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (dim,):
        raise DataError(f"{name}: expected shape ({dim},), found {np.shape(value)}")
    return arr.tolist()


class Signal:
    """Base class: a force (N) as a function of time and, optionally, the robot state.

    Subclasses implement :meth:`value` (plain Python floats) and set ``dim`` and
    ``state_dependent``.
    """

    dim: int = 1
    state_dependent: bool = False

    def value(self, t: float, x: npt.ArrayLike | None = None,
              x_dot: npt.ArrayLike | None = None) -> list[float]:
        """The force at time ``t`` (s) as a list of ``dim`` floats."""
        raise NotImplementedError

    def __call__(self, t: float, x: npt.ArrayLike | None = None,
                 x_dot: npt.ArrayLike | None = None) -> np.ndarray:
        """The force at time ``t`` (s), shape (dim,)."""
        return np.array(self.value(float(t), x, x_dot))

    def sample(self, t: npt.ArrayLike) -> np.ndarray:
        """A state-independent signal at times ``t``: shape (T,) -> (T, dim)."""
        if self.state_dependent:
            raise DataError(f"{type(self).__name__} depends on the robot state; simulate it in a "
                            f"closed loop (lfd_ds.experiments.rollout.rollout)")
        ts = np.asarray(t, dtype=float).reshape(-1)
        return np.array([self.value(float(tk)) for tk in ts]).reshape(ts.shape[0], self.dim)

    def during(self, start: float, stop: float = math.inf) -> Window:
        """This signal inside ``[start, stop)`` and zero elsewhere."""
        return Window(self, start, stop)

    def __add__(self, other: Signal) -> Sum:
        return Sum(self, other)


class Zero(Signal):
    """No force."""

    def __init__(self, dim: int = 1):
        self.dim = int(dim)

    def value(self, t, x=None, x_dot=None):
        return [0.0] * self.dim


class Constant(Signal):
    """A constant force (N); with :meth:`during`, a persistent push (the step of Fig. 5).

    Parameters
    ----------
    value : float or array-like, shape (dim,)
    """

    def __init__(self, value: npt.ArrayLike):
        self._v = _vector("value", value)
        self.dim = len(self._v)

    def value(self, t, x=None, x_dot=None):
        return list(self._v)


class GaussianNoise(Signal):
    """White Gaussian force noise ``N(mean, std^2)`` per axis, held over each period ``dt``.

    Sample k (time ``[k dt, (k+1) dt)``) is drawn from a generator seeded with ``(seed, block)``
    for blocks of 4096 samples, so any time can be evaluated in any order with the same result.

    Parameters
    ----------
    std : float
        Standard deviation (N); the paper's N(0, 36) is ``std=6``.
    dim : int, default 1
    dt : float, default 1e-3
        Sample period (s).
    seed : int, default 0
    mean : float or array-like, default 0
    """

    _BLOCK = 4096

    def __init__(self, std: float, dim: int = 1, dt: float = 1e-3, seed: int = 0, mean: npt.ArrayLike = 0.0):
        if not (math.isfinite(std) and std >= 0):
            raise ConfigError(f"std: expected a non-negative standard deviation (N), found {std!r}")
        if not (math.isfinite(dt) and dt > 0):
            raise ConfigError(f"dt: expected a positive period (s), found {dt!r}")
        self.dim = int(dim)
        self._std = float(std)
        self._dt = float(dt)
        self._seed = int(seed)
        m = np.broadcast_to(np.asarray(mean, dtype=float), (self.dim,))
        self._mean = m.tolist()
        self._block_id = -1
        self._block: list[list[float]] = []

    def value(self, t, x=None, x_dot=None):
        k = max(0, int(math.floor(t / self._dt + 1e-6)))
        b, i = divmod(k, self._BLOCK)
        if b != self._block_id:
            rng = np.random.default_rng([self._seed, b])
            self._block = (rng.standard_normal((self._BLOCK, self.dim)) * self._std
                           + np.asarray(self._mean)).tolist()
            self._block_id = b
        return list(self._block[i])


class ImpulseTrain(Signal):
    """Rectangular pulses: ``amplitude`` for ``width`` seconds every ``period`` (shocks).

    Parameters
    ----------
    amplitude : float or array-like, shape (dim,)
        Force during a pulse (N).
    width, period : float
        Pulse length and repetition period (s), ``0 < width <= period``.
    start : float, default 0
        Onset of the first pulse (s).
    count : int, optional
        Number of pulses (default: unlimited).

    Examples
    --------
    >>> pulses = ImpulseTrain(10.0, width=0.005, period=0.05, start=9.0, count=10)  # eq. 43
    """

    def __init__(self, amplitude: npt.ArrayLike, width: float, period: float, start: float = 0.0,
                 count: int | None = None):
        self._a = _vector("amplitude", amplitude)
        self.dim = len(self._a)
        if not (0 < width <= period < math.inf):
            raise ConfigError(f"width, period: expected 0 < width <= period, found {width!r}, {period!r}")
        if count is not None and (int(count) != count or count < 1):
            raise ConfigError(f"count: expected a positive integer, found {count!r}")
        self._w, self._p, self._start = float(width), float(period), float(start)
        self._count = None if count is None else int(count)

    @property
    def stop(self) -> float:
        """End of the last pulse (s), ``inf`` if unlimited."""
        return math.inf if self._count is None else self._start + (self._count - 1) * self._p + self._w

    def value(self, t, x=None, x_dot=None):
        s = t - self._start
        if s < -TIME_TOL:
            return [0.0] * self.dim
        n = math.floor(s / self._p + TIME_TOL / self._p)
        if self._count is not None and n >= self._count:
            return [0.0] * self.dim
        if s - n * self._p < self._w - TIME_TOL:
            return list(self._a)
        return [0.0] * self.dim


class PDHuman(Signal):
    """Simulated human pulling the robot to a goal (eqs. 11 and 43), norm-saturated.

    ``F = sat(-K (x - x_goal) - B x_r', max_force)`` where ``x_r'`` is the robot's measured
    velocity and sat limits the Euclidean norm (in 1-D, the interval ``[-max, max]``).

    Parameters
    ----------
    goal : float or array-like, shape (dim,)
        Where the human wants the robot (m).
    stiffness : float, default 20
        K (N/m).
    damping : float, default 10
        B (N s/m).
    max_force : float, optional, default 10
        Saturation (N); None for none. Section 5 gives 10 N, Appendix A.5 says 5 N (see the
        Fig. 6 reproduction for why 10 N is used there).
    """

    state_dependent = True

    def __init__(self, goal: npt.ArrayLike, stiffness: float = 20.0, damping: float = 10.0,
                 max_force: float | None = 10.0):
        self._g = _vector("goal", goal)
        self.dim = len(self._g)
        self._k, self._b = float(stiffness), float(damping)
        self._max = None if max_force is None else float(max_force)
        if max_force is not None and not max_force > 0:
            raise ConfigError(f"max_force: expected a positive force (N), found {max_force!r}")

    @property
    def goal(self) -> np.ndarray:
        """The human's goal (m), shape (dim,)."""
        return np.array(self._g)

    def value(self, t, x=None, x_dot=None):
        xs = _state("x", x, self.dim)
        vs = _state("x_dot", x_dot, self.dim)
        f = [-self._k * (xs[i] - self._g[i]) - self._b * vs[i] for i in range(self.dim)]
        return _clamp_norm(f, self._max)


class VelocityTrackingHuman(Signal):
    """Simulated human demonstrating a task DS (eq. 46): ``F = sat(-K (x_r' - f(x)), max_force)``.

    Parameters
    ----------
    target : DS callable
        The task the human wants, ``f(x)`` (e.g. the counter-clockwise :class:`PolarDS`).
    gain : float, default 20
        K (N s/m).
    max_force : float, optional, default 2
        Norm saturation (N); the paper uses 2 N (20 N in one comparison).
    """

    state_dependent = True

    def __init__(self, target: Callable, gain: float = 20.0, max_force: float | None = 2.0):
        if not callable(target):
            raise ConfigError(f"target: expected a DS callable, found {type(target).__name__}")
        self._f = target
        self._fast = getattr(target, "at_point", None)
        self.dim = int(getattr(target, "dim", 1))
        self._k = float(gain)
        self._max = None if max_force is None else float(max_force)

    def value(self, t, x=None, x_dot=None):
        xs = _state("x", x, self.dim)
        vs = _state("x_dot", x_dot, self.dim)
        ft = self._fast(xs) if self._fast is not None else np.asarray(self._f(np.array(xs))).tolist()
        f = [-self._k * (vs[i] - ft[i]) for i in range(self.dim)]
        return _clamp_norm(f, self._max)


class Window(Signal):
    """``signal`` inside ``[start, stop)``, zero elsewhere."""

    def __init__(self, signal: Signal, start: float, stop: float = math.inf):
        if not stop > start:
            raise ConfigError(f"window: expected stop > start, found [{start!r}, {stop!r})")
        self.signal = signal
        self.start, self.stop = float(start), float(stop)
        self.dim = signal.dim
        self.state_dependent = signal.state_dependent

    def active(self, t: float) -> bool:
        """Whether ``t`` lies in the window."""
        return self.start - TIME_TOL <= t < self.stop - TIME_TOL

    def value(self, t, x=None, x_dot=None):
        if self.active(t):
            return self.signal.value(t, x, x_dot)
        return [0.0] * self.dim


class Sum(Signal):
    """The sum of signals of one dimension."""

    def __init__(self, *signals: Signal):
        flat: list[Signal] = []
        for s in signals:
            flat.extend(s.signals if isinstance(s, Sum) else [s])
        if not flat:
            raise ConfigError("Sum: expected at least one signal")
        dims = {s.dim for s in flat}
        if len(dims) != 1:
            raise ConfigError(f"Sum: expected signals of one dimension, found {sorted(dims)}")
        self.signals = flat
        self.dim = flat[0].dim
        self.state_dependent = any(s.state_dependent for s in flat)

    def value(self, t, x=None, x_dot=None):
        out = [0.0] * self.dim
        for s in self.signals:
            v = s.value(t, x, x_dot)
            out = [a + b for a, b in zip(out, v, strict=True)]
        return out


def schedule(*items: tuple[float, float, Signal] | Signal) -> Sum:
    """Sum of signals, each optionally gated: ``schedule((0, 2, noise), (3, 6, human), pulses)``.

    Parameters
    ----------
    *items : ``(start, stop, signal)`` or a Signal
        Gated or always-on components.
    """
    parts: list[Signal] = []
    for item in items:
        if isinstance(item, Signal):
            parts.append(item)
        else:
            try:
                start, stop, sig = item
            except (TypeError, ValueError):
                raise ConfigError(f"schedule: expected (start, stop, signal) or a Signal, found {item!r}") \
                    from None
            parts.append(Window(sig, start, stop))
    return Sum(*parts)


def windows_of(signal: Signal) -> list[tuple[float, float, Signal]]:
    """The ``(start, stop, inner signal)`` windows of a scheduled signal (for plots)."""
    parts = signal.signals if isinstance(signal, Sum) else [signal]
    return [(p.start, p.stop, p.signal) for p in parts if isinstance(p, Window)]
