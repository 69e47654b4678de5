"""The learned gate on the full wrench: the gate judges the force, the tank judges the torque.

:class:`LearnedDetector` is trained on forces (the campaign's people push; nobody in its training
data turns the tool), so on a 6-D wrench it cannot be asked about a twist: a person who only
turns the handle applies a still force, which the classifier calls "no guidance". The 6-D tank
of :mod:`lfd_ds.interaction.wrench_detector` fed the same wrench would let through exactly what
the gate is there to reject (a 400 ms shove fills it as it fills the force tank). So
:class:`LearnedWrenchDetector` keeps two judges, one per channel:

* the force: the :class:`~lfd_ds.interaction.learned_detector.LearnedDetector` as on 3-D sessions,
  bit for bit (same tank, same features, same gate), giving ``h_f``;
* the torque: a :class:`~lfd_ds.interaction.wrench_detector.WrenchDetector` fed the torque alone
  (zero force), i.e. eqs. 4-8 on the rotational virtual admittance, with the tank the tank-only
  controller uses, giving ``h_tau``;

and the interaction ratio is ``h = max(h_f, h_tau)``: a guidance in either channel makes the robot
compliant in both, as the single 6-D tank of the authors' code does.

Why stability and passivity still hold: ``h_f`` and ``h_tau`` are each in ``[0, 1]`` (the gate's
argument in :mod:`lfd_ds.interaction.learned_detector`, and eq. 8 for the tank), so their maximum
is in ``[0, 1]`` at every tick. The admittance laws (eq. 3 for the translation, its rotational
half in :mod:`lfd_ds.interaction.wrench_controller`) and the two tanks are unchanged; only the
signal that plays the role of h is chosen. The additive composition's storage derivative (eq. 40)
has no ``dh/dt`` term, so any signal in [0, 1] keeps it; where a ``dh/dt`` term appears (the
scaled composition, eq. 35, and the rotation's eq. 1), the maximum of two Lipschitz signals is
Lipschitz with the larger of their constants, so the injected energy stays bounded as for h.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError
from lfd_ds.interaction._wrapped import WrappedDetector
from lfd_ds.interaction.learned_detector import LearnedDetector
from lfd_ds.interaction.wrench_detector import WrenchDetector

__all__ = ["LearnedWrenchDetector"]


class LearnedWrenchDetector(WrappedDetector):
    """``h = max(h_f, h_tau)``: the learned gate on the force, a tank on the torque (module docstring).

    Parameters
    ----------
    force : LearnedDetector
        The learned gate on its force tank (3-D).
    torque : WrenchDetector
        The tank that judges the torque; it is fed zero force, so only its rotational virtual
        admittance fills it.

    Notes
    -----
    It has the interface :class:`~lfd_ds.interaction.wrench_controller.WrenchComplianceController`
    needs of its detector: the torque of a sample arrives through :meth:`set_torque` before
    :meth:`step` takes its force. ``energy``, ``input_power`` and ``force`` are the force tank's
    (what the bias guard asks about is the force).
    """

    uses_motion = True

    def __init__(self, force: LearnedDetector, torque: WrenchDetector):
        if not isinstance(force, LearnedDetector):
            raise ConfigError(f"force: expected a LearnedDetector, found {type(force).__name__}")
        if not isinstance(torque, WrenchDetector):
            raise ConfigError(f"torque: expected a WrenchDetector, found {type(torque).__name__}")
        if abs(force.dt - torque.dt) > 1e-12 * max(force.dt, torque.dt):
            raise ConfigError(f"torque: expected the force detector's period {force.dt} s, "
                              f"found {torque.dt} s")
        self.force_detector = self._inner = force
        self.torque_detector = torque
        self._zero = [0.0, 0.0, 0.0]
        self.reset()

    def reset(self) -> None:
        self.force_detector.reset()
        self.torque_detector.reset()
        self._h = 0.0

    def set_motion(self, velocity: Sequence[float]) -> None:
        """The robot's measured linear velocity (m/s), for the gate's motion features."""
        self.force_detector.set_motion(velocity)

    def set_torque(self, torque: npt.ArrayLike) -> None:
        """The moment (N m, base frame) of the sample :meth:`step` processes next."""
        self.torque_detector.set_torque(torque)

    def _step_list(self, force: list[float]) -> float:
        h_f = self.force_detector._step_list(force)
        h_tau = self.torque_detector._step_list(self._zero)
        self._h = h_f if h_f >= h_tau else h_tau
        return self._h

    def step(self, force) -> float:
        """One sample: ``force`` (N, 3 values) with the torque of :meth:`set_torque`; returns h."""
        try:
            f = np.asarray(force, dtype=float).reshape(-1).tolist()
        except (TypeError, ValueError):
            raise DataError(f"force: expected 3 numbers, found {force!r}") from None
        if len(f) != 3:
            raise DataError(f"force: expected shape (3,), found {len(f)} values")
        return self._step_list(f)

    # -- read-only state -----------------------------------------------------------------
    @property
    def force_h(self) -> float:
        """``h_f``, the gated force tank's ratio."""
        return self.force_detector.h

    @property
    def torque_h(self) -> float:
        """``h_tau``, the torque tank's ratio."""
        return self.torque_detector.h

    @property
    def torque(self) -> np.ndarray:
        return self.torque_detector.torque

    @property
    def torque_list(self) -> list[float]:
        return self.torque_detector.torque_list

    @property
    def faults(self) -> int:
        return self.force_detector.faults + self.torque_detector.faults

    def __repr__(self) -> str:
        return f"LearnedWrenchDetector(force={self.force_detector!r}, torque={self.torque_detector!r})"
