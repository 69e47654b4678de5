"""Faults of the wrist F/T reading a controller sees (not of the physics).

:class:`WrenchFaults` corrupts the wrench between the sensor and the controller, the way a
real sensor chain fails: non-finite samples, single-sample spikes (within and beyond the
sensor's range) and dropouts (the reading freezes or reads zeros). It is seeded, so the same
seed gives the same faults.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lfd_ds.errors import ConfigError

__all__ = ["WrenchFaults"]


@dataclass(frozen=True)
class WrenchFaults:
    """Faults injected into the wrench the controller reads (not into the physics).

    Per control tick, independently: with probability ``nan_rate`` one force component becomes NaN;
    with ``spike_rate`` one force component gets ``+-spike`` N (a single-sample glitch; half of
    them within the sensor's 300 N range, half beyond); with ``dropout_rate`` the sensor freezes
    (holds its last value) or reads zeros for 2-12 ticks.

    Parameters
    ----------
    nan_rate, spike_rate, dropout_rate : float
        Probabilities per tick, in [0, 1].
    spike : float
        Spike size (N); the in-range half uses ``spike / 4``.
    seed : int
    """

    nan_rate: float = 0.01
    spike_rate: float = 0.01
    dropout_rate: float = 0.005
    spike: float = 1000.0
    seed: int = 0

    def __post_init__(self):
        for name in ("nan_rate", "spike_rate", "dropout_rate"):
            v = getattr(self, name)
            if not (0.0 <= v <= 1.0):
                raise ConfigError(f"WrenchFaults.{name}: expected a probability in [0, 1], found {v!r}")

    def injector(self) -> Callable[[np.ndarray], np.ndarray]:
        rng = np.random.default_rng([self.seed, 77])
        state = {"left": 0, "held": None, "zeros": False}

        def inject(w: np.ndarray) -> np.ndarray:
            w = w.copy()
            if state["left"] > 0:
                state["left"] -= 1
                return np.zeros(6) if state["zeros"] else state["held"].copy()
            if rng.random() < self.dropout_rate:
                state["left"] = int(rng.integers(2, 13))
                state["zeros"] = bool(rng.random() < 0.5)
                state["held"] = w.copy()
            if rng.random() < self.nan_rate:
                w[int(rng.integers(0, 3))] = math.nan
            if rng.random() < self.spike_rate:
                size = self.spike if rng.random() < 0.5 else self.spike / 4
                w[int(rng.integers(0, 3))] += size * (1 if rng.random() < 0.5 else -1)
            return w

        return inject
