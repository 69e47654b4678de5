"""A learned gate on the energy tank: ``h_eff = h * g``, ``g`` a smoothed, hysteretic ``p(guidance)``.

:class:`LearnedDetector` keeps the guidance detector of Khoramshahi & Billard (2020, eqs. 4-8) as
it is and multiplies its interaction ratio by a gate ``g`` in [0, 1] that a
:class:`~lfd_ds.interaction.classifier.GuidanceClassifier` drives from the causal features of
:mod:`lfd_ds.interaction.features`:

* the classifier gives ``p`` every tick; the gate's target is 1 once ``p >= p_on`` has held for
  ``confirm_time`` (a persistence rule, as in intentional-contact detectors that ask for 1 s of
  consistent windows) and 0 once ``p <= p_off`` has held for ``close_time`` (hysteresis: between
  the two the target holds);
* with ``leaky_confirm`` (opt-in; off in ``proposed-learned``, see below) the confirmation is a
  counter, not a stopwatch: it counts up while ``p >= p_on``, down while ``p <= p_off``, holds in between, and
  stays within ``[0, confirm_time]``. Why: with 2 N of sensor noise per axis a person pushing
  18.7 N against the still robot gave ``p >= p_on`` for 0.296 s, then one doubtful window, and the
  stopwatch started again, twice (traced on seed 60 of ``sensor-noise-2N``: detected after 1.36 s
  against the 1 s target); the counter keeps what the sure windows showed and asks as many sure
  windows as there were doubtful ones. It still needs ``confirm_time`` more sure than doubtful
  windows, the cap keeps a long push from banking time, and the count is zero while the force is
  off (the features' ``quiet``): without that, a few windows of high ``p`` just after a let-go
  found the count still full, reopened the gate on the tank's undrained h, and made 0.06-0.28 s
  false detections (tuning seeds 0-4: fig13, a weak and a hesitant person, two drifting biases);
  within one contact the count is what counts, as before. Why it is off: it rides out the
  doubt a slow wobble raises too. On the tuning seeds 0-4 (docs/learned-detection.md, "A leaky
  confirmation") ``proposed-learned`` met 301 of 320 runs with it against 291 (similar switches,
  command delays, 2 N noise, hesitant people), but the 0.3 Hz wobble dragged the robot 40-382 mm
  instead of 16-35 mm, and once to another task's attractor;
* a contact whose features leave the *support* of the guidance seen in training for ``latch_time``
  (for example a force that keeps rising for longer than any person's did, or swings straight
  back) is rejected until the force has been off for ``rearm_time``: the classifier is not asked
  about what it has never seen (see ``support_margin`` of the classifier). With ``unlatch_time``
  (opt-in; off in ``proposed-learned``) it is also judged again once it has been back inside the
  support with ``p >= p_on`` for that long in a row. Why: a hesitant person who pushed in bursts
  against the holding robot left the support for 0.1 s and never let go fully between bursts
  (1.6 N), so the gate stayed shut for the 7 s they pushed on and they gave up 137 mm short
  (seed 1 of ``people-hesitant``). Why it is off: a 0.2 Hz wobble comes back inside the support,
  sure of a guidance, as long; with 0.6 s the robot followed two of five such wobbles on fresh
  seeds 90-94 by 36-39 mm (docs/learned-detection.md, "Re-judging a rejected contact");
* ``g`` follows its target through first-order lags (``rise_time`` up, ``fall_time`` down), so it
  is continuous and a single odd tick cannot open or close it;
* ``h_eff = h * g`` is what the admittance gets (eq. 3 with ``h_eff`` for ``h``), and what the task
  adaptation and the rest of the controller see as h.

Why stability and passivity still hold (Appendix A.2-A.3 of the paper): ``0 <= g <= 1``, so
``0 <= h_eff <= h <= 1`` at every tick, whatever the classifier outputs (a non-finite ``p`` cannot
occur: the features are finite and the network's output is clipped). The admittance law (eq. 3)
and the tank (eqs. 4-8) are unchanged; only the signal that plays the role of h is smaller.

* With the additive composition the proposed controller uses (eq. 39), the storage
  ``W = 1/2 x'^T M_a x' + d_a V(x)`` obeys eq. 40,
  ``dW/dt = h F_e^T x' - x'^T (d_a I - M_a f'(x)) x' + d_a x'^T f~(x)``, which has no ``dh/dt``
  term: it holds for any signal in [0, 1] and any way it varies in time. So with ``h_eff`` for h the
  stability condition is the paper's (``d_a > lambda_max(M_a f'(x))``, a small non-conservative
  part), and the only port through which the person exchanges energy is ``h_eff F_e^T x'``, a
  fraction of the one the tank alone would open. At ``h_eff = 0`` the robot is the stiff leader
  of eq. 36; at ``h_eff = 1`` the passive admittance of eq. 38.
* With the scaled composition (eq. 1), eq. 35's transition term ``-dh/dt x_t^T M_a x'`` appears as
  for the tank; the gate's first-order lag bounds ``|dg/dt| <= 1 / min(rise_time, fall_time)``, so
  the extra energy injected by a gate transition is bounded, as the paper notes for h.
* The gate is a multiplier on the *input* of the admittance, never a force or a velocity of its
  own: with ``h_eff = 0`` the admittance decays (``x_a' -> 0``) and the robot follows its DS.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from lfd_ds.errors import ConfigError
from lfd_ds.interaction._wrapped import WrappedDetector
from lfd_ds.interaction.classifier import GuidanceClassifier
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.features import GuidanceFeatures

__all__ = ["LearnedDetector", "gate_step", "replay_gate", "TANK_FEATURES", "MOTION_FEATURES"]

#: Features that depend on the tank's parameters, and on the robot's motion.
TANK_FEATURES = ("h", "energy", "power")
MOTION_FEATURES = ("coupling", "speed", "answer")


def gate_step(
    g: float,
    target: float,
    held: float,
    outside: float,
    low: float,
    p: float,
    supported: bool,
    quiet: float,
    dt: float,
    *,
    p_on: float,
    p_off: float,
    a_up: float,
    a_down: float,
    confirm: float = 0.0,
    rearm: float = 0.6,
    latch: float = 0.1,
    close: float = 0.0,
    leaky: bool = False,
    unlatch: float = 0.0,
) -> tuple[float, float, float, float, float]:
    """One step of the gate (pure): returns ``(g, target, held, outside, low)``.

    ``held`` is how long ``p >= p_on`` has held (s); the target opens once it reaches ``confirm``.
    With ``leaky`` it is a counter instead: up by ``dt`` while ``p >= p_on``, down by ``dt`` while
    ``p <= p_off``, unchanged in between, kept within ``[0, confirm]``, and zero while the force
    is off (``quiet > 0``), so a few doubtful windows cost as many good ones instead of the whole
    count (see the module docstring).
    ``low`` is how long ``p <= p_off`` has held (s); the target closes once it reaches ``close``
    (0: at the first such tick), so a single doubtful window inside a confirmed guidance does not
    drop it. ``outside`` is how long this contact has stayed outside the classifier's support
    (``supported`` False while the force is on, ``quiet == 0``; s). Once it reaches ``latch`` the
    contact is rejected (``p`` taken as 0, the target closed at once, whatever ``close``) until
    the force has been off for ``rearm`` seconds (``quiet``, s); a shorter excursion (a residual
    spike) is forgotten. With ``unlatch > 0`` a rejected contact is also judged again once it has
    been back inside the support with ``p >= p_on`` for ``unlatch`` seconds in a row (counted in
    ``outside`` beyond ``latch``: ``outside - latch`` is that time while rejected); the
    confirmation then starts from zero.
    """
    if quiet >= rearm:
        outside = 0.0
    elif outside < latch:
        outside = outside + dt if (not supported and quiet == 0.0) else 0.0
    elif unlatch > 0.0:               # rejected: back in the support and sure of a guidance?
        outside = outside + dt if (supported and p >= p_on and quiet == 0.0) else latch
        if outside >= latch + unlatch - 1e-12:
            outside = 0.0
    latched = outside >= latch - 1e-12
    if latched:
        p = 0.0
    if not leaky:
        held = held + dt if p >= p_on else 0.0
    elif quiet > 0.0:
        held = 0.0                      # the force is off: the count belongs to the contact that ended
    elif p >= p_on:
        held = held + dt if held + dt < confirm else confirm
    elif p <= p_off:
        held = held - dt if held > dt else 0.0
    low = low + dt if p <= p_off else 0.0
    if p >= p_on and held >= confirm - 1e-12:
        target = 1.0
    elif latched or (p <= p_off and low >= close - 1e-12):
        target = 0.0
    a = a_up if target > g else a_down
    g = g + a * (target - g)
    return (0.0 if g < 0.0 else (1.0 if g > 1.0 else g)), target, held, outside, low


def replay_gate(
    h: np.ndarray,
    p: np.ndarray,
    supported: np.ndarray,
    quiet: np.ndarray,
    dt: float,
    *,
    p_on: float,
    p_off: float,
    rise_time: float,
    fall_time: float,
    confirm_time: float = 0.0,
    rearm_time: float = 0.6,
    latch_time: float = 0.1,
    close_time: float = 0.0,
    leaky_confirm: bool = False,
    unlatch_time: float = 0.0,
) -> np.ndarray:
    """``h_eff`` of a :class:`LearnedDetector` replayed from the tank's ``h``, the classifier's ``p``
    and support test, and the features' quiet time of every tick (the same :func:`gate_step`)."""
    a_up, a_down = -math.expm1(-dt / rise_time), -math.expm1(-dt / fall_time)
    g, target, held, outside, low = 0.0, 0.0, 0.0, 0.0, 0.0
    out = np.empty(len(p))
    for k, (pk, sk, qk) in enumerate(
        zip(np.asarray(p).tolist(), np.asarray(supported).tolist(), np.asarray(quiet).tolist(), strict=True)
    ):
        g, target, held, outside, low = gate_step(
            g,
            target,
            held,
            outside,
            low,
            pk,
            sk,
            qk,
            dt,
            p_on=p_on,
            p_off=p_off,
            a_up=a_up,
            a_down=a_down,
            confirm=confirm_time,
            rearm=rearm_time,
            latch=latch_time,
            close=close_time,
            leaky=leaky_confirm,
            unlatch=unlatch_time,
        )
        out[k] = h[k] * g
    return out


class LearnedDetector(WrappedDetector):
    """The tank of :class:`~lfd_ds.interaction.detector.GuidanceDetector` gated by a classifier.

    Parameters
    ----------
    tank : GuidanceDetector
    classifier : GuidanceClassifier
    p_on, p_off : float
        Hysteresis thresholds of ``p(guidance)``, ``0 <= p_off < p_on <= 1``.
    rise_time, fall_time : float
        Time constants of the gate (s).
    confirm_time : float
        How long ``p >= p_on`` must hold before the gate opens (s).
    rearm_time : float
        How long the force must be off before a rejected contact may be judged again (s).
    latch_time : float
        How long a contact must stay outside the support to be rejected (s).
    close_time : float, default 0
        How long ``p <= p_off`` must hold before the gate closes (s); 0 closes at the first such tick.
    leaky_confirm : bool, default False
        Count the confirmation up and down (:func:`gate_step` ``leaky``) instead of restarting it
        at every tick with ``p < p_on``.
    unlatch_time : float, default 0
        A rejected contact that has been back inside the support with ``p >= p_on`` for this long
        (s) is judged again, as if the force had been off for ``rearm_time``; 0: only the force
        being off re-arms (:func:`gate_step` ``unlatch``).

    Notes
    -----
    The controller passes the robot's measured velocity with :meth:`set_motion` before each
    :meth:`step` (``uses_motion``); without it the motion features are zero.
    """

    uses_motion = True

    def __init__(
        self,
        tank: GuidanceDetector,
        classifier: GuidanceClassifier,
        *,
        p_on: float = 0.6,
        p_off: float = 0.4,
        rise_time: float = 0.1,
        fall_time: float = 0.1,
        confirm_time: float = 0.0,
        rearm_time: float = 0.6,
        latch_time: float = 0.1,
        close_time: float = 0.0,
        leaky_confirm: bool = False,
        unlatch_time: float = 0.0,
    ):
        if not isinstance(tank, GuidanceDetector):
            raise ConfigError(f"tank: expected a GuidanceDetector, found {type(tank).__name__}")
        if not hasattr(classifier, "classify"):
            raise ConfigError(
                f"classifier: expected a fitted GuidanceClassifier, found {type(classifier).__name__}"
            )
        if not 0.0 <= p_off < p_on <= 1.0:
            raise ConfigError(f"p_on, p_off: expected 0 <= p_off < p_on <= 1, found {p_on!r}, {p_off!r}")
        for name, v in (("rise_time", rise_time), ("fall_time", fall_time)):
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"{name}: expected a positive time (s), found {v!r}")
        for name, v in (
            ("confirm_time", confirm_time),
            ("rearm_time", rearm_time),
            ("latch_time", latch_time),
            ("close_time", close_time),
            ("unlatch_time", unlatch_time),
        ):
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"{name}: expected a time >= 0 (s), found {v!r}")
        if not isinstance(leaky_confirm, bool):
            raise ConfigError(f"leaky_confirm: expected true or false, found {leaky_confirm!r}")
        self.leaky_confirm = leaky_confirm
        self.confirm_time = float(confirm_time)
        self.rearm_time = float(rearm_time)
        self.latch_time = float(latch_time)
        self.close_time = float(close_time)
        self.unlatch_time = float(unlatch_time)
        self.tank = self._inner = tank
        self.classifier = classifier
        self.p_on, self.p_off = float(p_on), float(p_off)
        self.rise_time, self.fall_time = float(rise_time), float(fall_time)
        self._a_up = -math.expm1(-tank.dt / self.rise_time)
        self._a_down = -math.expm1(-tank.dt / self.fall_time)
        self.features = GuidanceFeatures(tank.dt, tank.dim)
        self._v = [0.0] * tank.dim
        self.reset()

    # -- the detector interface ----------------------------------------------------------------

    def reset(self) -> None:
        self.tank.reset()
        self.features.reset()
        self.g = 0.0
        self._target = 0.0
        self._held = 0.0
        self._outside = 0.0
        self._low = 0.0
        self.p = 0.0
        self._h = 0.0

    def set_motion(self, velocity: Sequence[float]) -> None:
        """The robot's measured velocity (m/s) of this tick, for the motion features."""
        self._v = velocity

    def _step_list(self, force: list[float]) -> float:
        tank = self.tank
        h = tank._step_list(force)
        feats = self.features
        vals = feats.update(tank._f, self._v, h, tank.energy, tank.input_power)
        self.p, supported = self.classifier.classify(vals)
        self.g, self._target, self._held, self._outside, self._low = gate_step(
            self.g,
            self._target,
            self._held,
            self._outside,
            self._low,
            self.p,
            supported,
            feats.quiet,
            tank.dt,
            p_on=self.p_on,
            p_off=self.p_off,
            a_up=self._a_up,
            a_down=self._a_down,
            confirm=self.confirm_time,
            rearm=self.rearm_time,
            latch=self.latch_time,
            close=self.close_time,
            leaky=self.leaky_confirm,
            unlatch=self.unlatch_time,
        )
        self._h = h * self.g
        return self._h

    @property
    def latched(self) -> bool:
        """Whether the current contact is rejected for leaving the classifier's support."""
        return self._outside >= self.latch_time - 1e-12

    def __repr__(self) -> str:
        return (
            f"LearnedDetector(tank={self.tank!r}, p_on={self.p_on}, p_off={self.p_off}, "
            f"confirm_time={self.confirm_time})"
        )
