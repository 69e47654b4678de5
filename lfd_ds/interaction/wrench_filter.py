"""Robust pre-filtering of the F/T force: spikes, non-finite samples, and a sensor-health watch.

A real sensor chain sends, now and then, a sample that is no force at all: an in-range glitch of
tens to hundreds of newtons for one sample, a NaN, a frozen value. The energy tank integrates
everything it is given, so a few glitches of 100-280 N can fill it (Khoramshahi & Billard 2020
leave sensor faults to the sensor). :class:`SpikeFilter` removes them before the detector, with
a causal test that a hand force always passes without delay:

* a sample within ``jump`` newtons (per tick) of the last accepted one is accepted at once;
* a sample that jumps further is held back for one tick (the previous value is output). If the
  next sample confirms the jump (it lies within ``jump`` of it), the jump was real and the new
  level is accepted: one tick of delay, only for a step this abrupt. If the next sample is back
  near the old level, the held sample was a spike and is dropped;
* a non-finite sample, or one whose norm exceeds the sensor range ``max_force``, is invalid:
  the last accepted value is held.

A hand's force is band-limited (a first-order lag of tens of milliseconds, ramps of 0.1-0.4 s),
so it changes by a few newtons per 8 ms tick: it never trips the test and reaches the detector
with no added delay. The default ``jump`` of 25 N per tick lets a 40 N push that rises in 20 ms
through.

**Health.** Consecutive ticks without an accepted sample (invalid, or a jump not yet confirmed)
are counted; when they last longer than ``unusable_after`` seconds (default 0.1 s), the sensor is
*unusable* and :attr:`SpikeFilter.unusable` is set until a valid sample arrives. A controller
then stops the robot and says so (the robot must not move on a force it cannot read).

The filter sits in front of the detector and does not change the detector or the admittance: it
only replaces some input samples by the previous accepted one, so h stays in [0, 1] and the
stability and passivity arguments (Appendix A.2-A.3) apply to the filtered force as they did to
the raw one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from lfd_ds.errors import ConfigError

__all__ = ["SpikeFilter", "spike_filter_step", "JUMP", "UNUSABLE_AFTER"]

#: Largest change of an accepted force per tick (N).
JUMP = 25.0
#: Time without an accepted sample after which the sensor counts as unusable (s).
UNUSABLE_AFTER = 0.1


def _dist2(a: Sequence[float], b: Sequence[float]) -> float:
    s = 0.0
    for x, y in zip(a, b, strict=True):
        d = x - y
        s += d * d
    return s


def _valid(f: Sequence[float], max_force: float) -> bool:
    s = 0.0
    for a in f:
        if not math.isfinite(a):
            return False
        s += a * a
    return s <= max_force * max_force


def spike_filter_step(
    sample: Sequence[float], accepted: list[float], pending: list[float] | None, jump: float, max_force: float
) -> tuple[list[float], list[float], list[float] | None, str]:
    """One step of the spike test (pure).

    Parameters
    ----------
    sample : sequence of float
        The new force sample (N).
    accepted : list of float
        The last accepted force.
    pending : list of float or None
        A held-back jump waiting for confirmation.
    jump, max_force : float
        Per-tick jump threshold and sensor range (N).

    Returns
    -------
    out, accepted, pending, status
        The force to use, the new accepted force and pending sample, and ``"ok"``,
        ``"confirmed"`` (a real step, one tick late), ``"held"`` (a jump waiting),
        ``"spike"`` (the held sample was dropped; this one accepted) or ``"invalid"``.
    """
    j2 = jump * jump
    if not _valid(sample, max_force):
        return list(accepted), accepted, None, "invalid"
    s = list(sample)
    if pending is None:
        if _dist2(s, accepted) <= j2:
            return s, s, None, "ok"
        return list(accepted), accepted, s, "held"
    if _dist2(s, pending) <= j2:
        return s, s, None, "confirmed"
    if _dist2(s, accepted) <= j2:
        return s, s, None, "spike"
    return list(accepted), accepted, s, "held"


class SpikeFilter:
    """Causal spike and fault filter of a force signal, with a health watch (module docstring).

    Parameters
    ----------
    dim : int
    dt : float
        Sample period (s).
    jump : float
        Per-tick jump threshold (N).
    max_force : float
        Sensor range (N); larger samples are invalid.
    unusable_after : float
        Seconds without an accepted sample after which :attr:`unusable` is set.
    """

    def __init__(
        self,
        dim: int,
        dt: float,
        jump: float = JUMP,
        max_force: float = 300.0,
        unusable_after: float = UNUSABLE_AFTER,
    ):
        for name, v in (
            ("dt", dt),
            ("jump", jump),
            ("max_force", max_force),
            ("unusable_after", unusable_after),
        ):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"SpikeFilter.{name}: expected a positive number, found {v!r}")
        self.dim = int(dim)
        self.dt = float(dt)
        self.jump = float(jump)
        self.max_force = float(max_force)
        self.unusable_after = float(unusable_after)
        self.reset()

    def reset(self) -> None:
        self._accepted = [0.0] * self.dim
        self._pending: list[float] | None = None
        self._dark = 0
        self.counts = {"invalid": 0, "spike": 0, "confirmed": 0, "held": 0}
        self.status = "ok"

    @property
    def unusable(self) -> bool:
        """Whether no sample has been accepted for longer than ``unusable_after``."""
        return self._dark * self.dt > self.unusable_after

    @property
    def dark_time(self) -> float:
        """Time since the last accepted sample (s)."""
        return self._dark * self.dt

    def step(self, sample: Sequence[float]) -> list[float]:
        """Filter one sample; returns the force to use (a list of ``dim`` floats)."""
        if self._pending is None and len(sample) == 3:
            # the 1 kHz loop's common tick, inlined: a valid sample within ``jump`` of the last
            # accepted one is "ok" (the test of spike_filter_step, the same floats; tested equal)
            f0, f1, f2 = sample
            b0, b1, b2 = self._accepted
            d0, d1, d2 = f0 - b0, f1 - b1, f2 - b2
            m, j = self.max_force, self.jump
            # a NaN or inf component makes the sum NaN or inf, which fails the test (and so does a
            # finite sample whose sum overflows: the general code judges it)
            s = f0 * f0 + f1 * f1 + f2 * f2
            if math.isfinite(s) and s <= m * m and d0 * d0 + d1 * d1 + d2 * d2 <= j * j:
                out = self._accepted = [f0, f1, f2]
                self.status = "ok"
                self._dark = 0
                return out
        out, self._accepted, self._pending, status = spike_filter_step(
            sample, self._accepted, self._pending, self.jump, self.max_force
        )
        self.status = status
        if status in self.counts:
            self.counts[status] += 1
        self._dark = self._dark + 1 if status in ("invalid", "held") else 0
        return out
