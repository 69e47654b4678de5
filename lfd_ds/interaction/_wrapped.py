"""The detector interface of a gate that wraps an inner force detector.

:class:`~lfd_ds.interaction.learned_detector.LearnedDetector`,
:class:`~lfd_ds.interaction.probe_gate.ProbeGate` and
:class:`~lfd_ds.interaction.learned_wrench.LearnedWrenchDetector` each hold a detector of the
force (``_inner``) and a ratio of their own (``_h``, from their ``_step_list``). The controller,
the bias guard and the session read the same attributes of all of them; this mixin gives them once.
"""

from __future__ import annotations

import numpy as np

__all__ = ["WrappedDetector"]


class WrappedDetector:
    """Read-only detector state: ``h`` is the wrapper's own ratio, the rest the inner detector's."""

    _inner: object
    _h: float

    def step(self, force) -> float:
        """One sample of the force (N): the wrapper's ratio (its ``_step_list`` on a list)."""
        f = [float(a) for a in np.asarray(force, dtype=float).reshape(-1)]
        return self._step_list(f)

    @property
    def dim(self) -> int:
        return self._inner.dim

    @property
    def dt(self) -> float:
        return self._inner.dt

    @property
    def h(self) -> float:
        """The wrapper's ratio (what the admittance gets)."""
        return self._h

    @property
    def tank_h(self) -> float:
        """The inner detector's own h."""
        return self._inner.h

    @property
    def energy(self) -> float:
        return self._inner.energy

    @property
    def input_power(self) -> float:
        return self._inner.input_power

    @property
    def _f(self) -> list[float]:
        return self._inner._f

    @property
    def force(self) -> np.ndarray:
        return self._inner.force

    @property
    def human_force(self) -> np.ndarray:
        return self._h * np.asarray(self._inner.force)

    @property
    def faults(self) -> int:
        return self._inner.faults
