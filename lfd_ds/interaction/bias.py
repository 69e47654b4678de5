"""Sensor-offset handling: zeroing at start-up and a slow online estimate of the F/T offset.

The energy tank cannot tell a steady force from guidance: any persistent force above
``sqrt(P_d D)`` fills it (about 2.2 N for the session's detector, Khoramshahi & Billard 2020,
App. A.1), and an uncompensated tool of 0.2-0.5 kg or a poor zeroing leaves 2-5 N on the sensor.
The paper's answer is to zero the sensor; :class:`BiasEstimator` does that and keeps doing it:

1. **Zeroing at start-up.** For ``startup_time`` (0.3 s) after a reset the robot is held still
   (the controller commands zero velocity) and the samples are averaged; the mean is the first
   estimate. Nobody may touch the tool then (a real cell asks for it; the UR backend zeroes
   before it enables guidance). The mean leaves out the window's outliers: samples further from
   the window's median, on any axis, than ``max(5 N, 6 x 1.4826 MAD)`` (six robust standard
   deviations; :attr:`BiasEstimator.zero_outliers` counts them), and so does the noise estimate
   (step 4). The spike filter passes a glitch that lasts two samples (a spike whose packet the
   sensor chain repeats, a dropout after a spike): one tick cannot tell it from a real step. In
   the mean of a 37-sample zeroing such a pair of 160 N samples became a permanent 8.6 N offset
   that the quiet tests (3 N) never learn away; h reached 0.8 within 0.7 s and the robot drove
   178 mm with nobody touching it (``sensor-spikes-5pct``, seed 101). Without outliers, the estimate is
   the plain mean, the same floats as before.
2. **Online estimate.** Afterwards the estimate ``b`` follows slow changes (temperature drift,
   cable tension): every tick, when the detector's tank is nearly empty (``E < energy_quiet``,
   0.2 J: nothing persistent is pushing) and no guidance is detected (``h < h_quiet``), and the
   residual force, low-passed over ``filter_time``, is small (``|F - b| < quiet``), ``b`` moves
   toward it by at most ``rate dt`` per axis. A real push fills the tank within a fraction of a
   second and freezes the estimate; before that it can move ``b`` by a few hundredths of a newton.
3. **Absorbing a load that does not answer.** With ``absorb`` (the controller passes it while a
   probing gate, :mod:`lfd_ds.interaction.probe_gate`, has rejected the current contact
   ``max_probes`` times: the force did not answer the robot's motion, so it is no hand) the
   estimate moves toward the residual at ``absorb_rate`` (5 N/s), whatever the tank and h say. So an
   offset step that appears after the start-up, which the quiet tests below cannot learn, is
   learned in about a second once the probes have judged it.
4. **Absorbing an offset step** (``step_time``; 0.1 s, None turns it off). A sensor offset that
   appears after the start-up (a cable plugged in, a zero shift of the electronics) jumps
   between two samples; a hand cannot: its force rises over tens to hundreds of milliseconds
   (the simulated person's bandwidth is 50 ms, its contact ramps over 0.1-0.5 s). The rule has
   four tests, all while everything is quiet (the tests of step 2):

   a. **Jump.** The mean of the newest ``jump_ticks`` (3) samples differs from the low-passed
      residual by more than ``jump_force`` (1.8 N) and ``jump_noise`` (4.5) times the noise of a
      3-sample mean (the noise of a tick-to-tick change over ``sqrt(jump_ticks)``: 1.84 N with the
      session's 0.5 N sensor, 3.7 N with 1 N, 7.3 N with 2 N). The low-pass takes the new level
      in slowly (0.2 s), so the test has several ticks to see a jump.
   b. **Flat and at rest before.** The ``step_time`` of samples before the newer ``jump_ticks``
      agree half with half, per axis within four standard errors of the sensor's noise plus
      0.1 N, and their mean (the level before the jump, so a jump seen a few ticks late is measured
      in full) is within half ``jump_force`` of zero: an offset appears on a zeroed sensor. A slow
      swing near its peak is not flat there; a hand's burst falls to, or rises from, a weaker push.
   c. **Flat after.** The next ``step_time`` of residuals stays flat (the means of its two halves
      agree within four standard errors, no axis varies by more than twice its noise) at a level
      that differs from the one before by more than ``jump_force``.
   d. **Shape** (``shape_test``). Along the level change, the samples from ``step_time`` before
      the jump to the end of the window fit a step (flat, one tick of change, flat) better than
      the best first-order lag of 35 ms to 250 ms with any onset, by four noise variances of the
      squared residuals. A hand's force rises through its lag over several ticks (the simulated
      hand's 50 ms lag moves 15 % of the way per 8 ms tick); a sensor's offset moves in one.

   Then the difference is added to the estimate at once. A ramp (a hand), a pulse that returns
   (an impact, a spike the filter let through) or a vibration is left alone, and so is a step
   while the arm's own force ripple is on the sensor (the simulated UR5 shows about 5 N at 8 Hz
   while it accelerates): it is then taken for a push. The noise is the mean absolute
   tick-to-tick change per axis (``E|x_k - x_(k-1)| = 2 sigma / sqrt(pi)`` for white noise),
   measured during the zeroing (the robot holds still, nobody touches the tool; without a zeroing
   it is taken as 0).

   Why these tests (``tests/test_guards.py``; open loop, 0.5 N of noise per axis, steps at rest
   in random directions): one tick's change carries the noise of two samples (0.71 N per axis),
   so the rule's first jump test, one tick at 5.5 noise units, needed 3.9 N and caught a 3 N step
   in at most a third of the noise seeds. This one catches 3 N in 294, 3.25 N in 297 and 2.5 N in
   273 of 300 (the misses are the shape test's: the noise of the few samples around the jump
   can make a lag starting a tick early fit about as well). A lower threshold lets more of a
   hand's onsets reach the flatness tests, which 0.1 s of 0.5 N noise cannot tell from the tail
   of a 50 ms lag: a version with tests a and c only (2026-12-21) took the onsets of a hesitant
   hand's bursts for steps five times in one held-out session and lost its task. Tests b and d
   separate them by their shape over 0.2 s and by where they start: 500 seeds of bursts of
   3-16 N through the simulated hand's lag (45-55 ms), judged with h and the tank left out of
   the quiet tests, lost none; with lags of 30-80 ms, two onsets of a weak hand (bursts under
   4 N from about 0.4 N) whose lag was near 30 ms passed as steps. A step the rule misses is a
   force below the quiet tests' 3 N (learned at ``rate``) or, above it, still taken for a push
   (a sensitive tank, such as the learned gate's, may detect a missed step near 3 N before
   ``rate`` has learned it). The step is fed to the detector for ``step_time`` and a few ticks
   before it is absorbed, too short to fill the tank. Test d costs about 0.1 ms, only at the
   end of a window (after a jump while quiet), not every tick; its shapes are built when the
   estimator is made. A hand that landed within one tick and then held perfectly still for
   ``step_time`` would be absorbed too, and after its let-go the estimate's error would push
   like a force until the quiet test learns it away at ``rate``; no simulated hand does that, a
   real one slapped onto the tool might.
5. **Clamp.** ``|b_i| <= max_bias`` per axis (10 N): beyond that the offset is no offset (a
   broken sensor, a tool that should be declared as payload) and the estimate stops there.

What it handles (default parameters): a constant offset of up to 10 N per axis present at the
start, an offset drifting at up to ``rate`` = 0.5 N/s (the default suite checks 0.1 N/s), and an
offset step between two samples, while nothing pushes, above the threshold of step 4 (1.84 N with
the session's noise; a 3 N step in 98 % of noise seeds). A step that is slower than a
tick or two, or that comes while a hand is on the tool, is not learned by these tests: it looks
like a push, and the detector takes it for one.
Only a probing gate (step 3), or a re-zeroing at rest, removes it.

**A person leaning on the tool** does not become bias: a lean above the detection threshold is
detected as guidance within about a second and freezes the estimate for as long as it lasts (the
robot follows the lean as a passive follower, stopping at the workspace limits); after the let-go
the estimate resumes from where it was. A lean below the threshold (under about 2.2 N) cannot be
told from an offset; it is absorbed at ``rate`` and, after the let-go, leaves a residual below the
threshold, which is learned away again at ``rate``. Neither can fill the tank.

Why the stability argument still holds: the estimate changes only the force fed to the detector
and the admittance (``F_e - b`` instead of ``F_e``); the detector's tank (eqs. 4-8) keeps
``0 <= h <= 1`` for any input force, and the admittance law is unchanged. With a correct estimate
the input is the true external force; with an error it is the true force plus a bounded
(``<= max_bias``) term that varies slowly (or changes once, at an absorbed step), which the tank
rejects like any force below ``sqrt(P_d D)`` when it is small.
"""

from __future__ import annotations

import functools
import math
import statistics
from collections.abc import Sequence

import numpy as np

from lfd_ds.errors import ConfigError
from lfd_ds.interaction._tank import dot

__all__ = ["BiasEstimator", "bias_update"]

_SQRT_PI_2 = math.sqrt(math.pi) / 2.0
#: A zeroing sample is an outlier beyond this distance from the window's median (N, per axis) ...
_ZERO_OUTLIER_MIN = 5.0
#: ... or beyond this many robust standard deviations (1.4826 MAD), whichever is larger
_ZERO_OUTLIER_SIGMAS = 6.0
#: Time constants (s) of the lags a jump's shape is compared with (step 4)
_LAG_TIMES = (0.035, 0.05, 0.07, 0.1, 0.15, 0.25)
#: How many ticks the jump test of step 4a may fire after the jump (its change shrinks as the
#: low-pass takes the new level in)
_LATE = 3
#: How much better (noise variances of squared residuals) a step must fit than the best lag
_MODEL_MARGIN = 4.0


def _zero_inliers(samples: Sequence[Sequence[float]]) -> list[bool]:
    """Which zeroing samples are no outliers: within ``max(_ZERO_OUTLIER_MIN, _ZERO_OUTLIER_SIGMAS
    * 1.4826 MAD)`` of the window's median on every axis (step 1 of the module docstring)."""
    if not samples:
        return []
    keep = [True] * len(samples)
    for i in range(len(samples[0])):
        col = [x[i] for x in samples]
        med = statistics.median(col)
        mad = statistics.median(abs(c - med) for c in col)
        lim = max(_ZERO_OUTLIER_MIN, _ZERO_OUTLIER_SIGMAS * 1.4826 * mad)
        for k, c in enumerate(col):
            if not abs(c - med) <= lim:
                keep[k] = False
    return keep


def _zero_stats(samples: Sequence[Sequence[float]], keep: Sequence[bool]) -> tuple[list[float], list[float]]:
    """The sums and the mean absolute tick-to-tick changes of the kept zeroing samples (pairs of
    consecutive kept samples only)."""
    n = len(samples[0])
    sums = [sum(x[i] for x, k in zip(samples, keep, strict=True) if k) for i in range(n)]
    pairs = [(a, b) for a, b, ka, kb in zip(samples, samples[1:], keep, keep[1:], strict=False) if ka and kb]
    dabs = [sum(abs(b[i] - a[i]) for a, b in pairs) / len(pairs) if pairs else 0.0 for i in range(n)]
    return sums, dabs


def _lead2(hist: Sequence[Sequence[float]], m: int, n: int, bias: Sequence[float],
           lp: Sequence[float]) -> float:
    """The squared norm of the jump test's change (step 4a): the mean of the newest ``m`` samples of
    ``hist`` less the estimate ``bias``, against the low-passed residual ``lp`` (which has not
    taken this tick's sample yet). Each axis's mean adds left to right, and the squares add axis
    by axis, so every path (the 3-D one is unrolled for the 1 kHz loop) gives the same float."""
    if n == 3 and m == 3:   # the default, straight-line: 0.0 + a is a, so the same floats
        a, b, c = hist[-3], hist[-2], hist[-1]
        d0 = (a[0] + b[0] + c[0]) / 3 - bias[0] - lp[0]
        d1 = (a[1] + b[1] + c[1]) / 3 - bias[1] - lp[1]
        d2 = (a[2] + b[2] + c[2]) / 3 - bias[2] - lp[2]
        return d0 * d0 + d1 * d1 + d2 * d2
    j2 = 0.0
    k0 = len(hist) - m
    for i in range(n):
        new = 0.0
        for k in range(m):
            new += hist[k0 + k][i]
        d = new / m - bias[i] - lp[i]
        j2 += d * d
    return j2


@functools.lru_cache(maxsize=8)
def _shapes(length: int, dt: float):
    """The centred shapes of test d of step 4 over ``length`` samples of period ``dt``, with their
    squared norms: a one-tick step at every onset, and a first-order lag of every time constant of
    :data:`_LAG_TIMES` at every onset (built once per process: a few milliseconds)."""
    j = np.arange(length)
    onsets = np.arange(1, length)
    step = (j[None, :] >= onsets[:, None]).astype(float)
    lag = np.array([np.where(j >= p, -np.expm1(-(j - p + 1) * dt / tau), 0.0)
                    for tau in _LAG_TIMES for p in onsets[:-1]])
    step -= step.mean(axis=1, keepdims=True)
    lag -= lag.mean(axis=1, keepdims=True)
    return (step, np.einsum("ij,ij->i", step, step)), (lag, np.einsum("ij,ij->i", lag, lag))


def bias_update(
    bias: list[float],
    residual_lp: list[float],
    h: float,
    dt: float,
    *,
    rate: float,
    quiet: float,
    h_quiet: float,
    max_bias: float,
    energy: float = 0.0,
    energy_quiet: float = math.inf,
) -> list[float]:
    """One online step of the offset estimate (pure; see the module docstring).

    Parameters
    ----------
    bias : list of float
        Current estimate (N).
    residual_lp : list of float
        Low-passed ``F - bias`` (N).
    h : float
        The detector's interaction ratio of the previous tick.
    dt : float
    rate, quiet, h_quiet, max_bias : float
    energy, energy_quiet : float
        The detector's tank energy (J) and the level below which the estimate may learn.

    Returns
    -------
    list of float
        The new estimate.
    """
    if h >= h_quiet or energy >= energy_quiet:
        return bias
    s = 0.0
    for r in residual_lp:
        s += r * r
    if s >= quiet * quiet:
        return bias
    step = rate * dt
    out = []
    for b, r in zip(bias, residual_lp, strict=True):
        d = r if -step <= r <= step else (step if r > 0 else -step)
        nb = b + d
        out.append(max_bias if nb > max_bias else (-max_bias if nb < -max_bias else nb))
    return out


class BiasEstimator:
    """Zeroing at start-up and an online offset estimate (module docstring).

    Parameters
    ----------
    dim : int
    dt : float
        Sample period (s).
    startup_time : float
        Zeroing window after a reset (s).
    rate : float
        Largest change of the estimate (N/s per axis).
    quiet : float
        The estimate learns only while the low-passed residual is below this (N).
    h_quiet : float
        ... and while h is below this.
    energy_quiet : float
        ... and while the detector's tank energy is below this (J).
    max_bias : float
        Clamp of the estimate per axis (N).
    filter_time : float
        Time constant of the residual's low-pass (s).
    absorb_rate : float
        Largest change of the estimate (N/s per axis) while absorbing a load that does not answer.
    step_time : float or None
        How long the residual must stay flat after a jump for the jump to be absorbed as an offset
        step (s; step 4 of the module docstring); None: steps are not absorbed.
    jump_force : float
        Least jump, and least absorbed step (N, norm); the level before a jump must be within half
        of it from zero.
    jump_noise : float
        Least jump (norm) in multiples of its noise: the tick-to-tick change's noise
        (:attr:`noise`, the RMS over the axes of its standard deviation) over ``sqrt(jump_ticks)``.
    jump_ticks : int
        A jump is the mean of the newest ``jump_ticks`` samples against the low-passed residual
        (3; 1: the newest sample).
    shape_test : bool
        Absorb a jump only if its samples fit a one-tick step better than a hand's lag (test d of
        step 4; False: tests a-c alone).

    Attributes
    ----------
    bias : list of float
        The current estimate (N).
    zeroing : bool
        True during the start-up window.
    """

    def __init__(
        self,
        dim: int,
        dt: float,
        *,
        startup_time: float = 0.3,
        rate: float = 0.5,
        quiet: float = 3.0,
        h_quiet: float = 0.05,
        energy_quiet: float = 0.2,
        max_bias: float = 10.0,
        filter_time: float = 0.2,
        absorb_rate: float = 5.0,
        step_time: float | None = 0.1,
        jump_force: float = 1.8,
        jump_noise: float = 4.5,
        jump_ticks: int = 3,
        shape_test: bool = True,
    ):
        for name, v in (
            ("absorb_rate", absorb_rate),
            ("dt", dt),
            ("rate", rate),
            ("quiet", quiet),
            ("max_bias", max_bias),
            ("filter_time", filter_time),
            ("energy_quiet", energy_quiet),
            ("jump_force", jump_force),
            ("jump_noise", jump_noise),
            ("step_time", 1.0 if step_time is None else step_time),
        ):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"BiasEstimator.{name}: expected a positive number, found {v!r}")
        if not (math.isfinite(startup_time) and startup_time >= 0):
            raise ConfigError(f"BiasEstimator.startup_time: expected a time >= 0 (s), found {startup_time!r}")
        if not 0.0 < h_quiet <= 1.0:
            raise ConfigError(f"BiasEstimator.h_quiet: expected a level in (0, 1], found {h_quiet!r}")
        if isinstance(jump_ticks, bool) or not isinstance(jump_ticks, int) or jump_ticks < 1:
            raise ConfigError(
                f"BiasEstimator.jump_ticks: expected a whole number of ticks >= 1, found {jump_ticks!r}"
            )
        self.dim = int(dim)
        self.dt = float(dt)
        self.startup_ticks = int(round(startup_time / dt))
        self.rate = float(rate)
        self.quiet = float(quiet)
        self.h_quiet = float(h_quiet)
        self.energy_quiet = float(energy_quiet)
        self.max_bias = float(max_bias)
        self.absorb_rate = float(absorb_rate)
        self.step_ticks = None if step_time is None else max(2, int(round(step_time / dt)))
        self.jump_force = float(jump_force)
        self.jump_noise = float(jump_noise)
        self.jump_ticks = int(jump_ticks)
        if not isinstance(shape_test, bool):
            raise ConfigError(f"BiasEstimator.shape_test: expected True or False, found {shape_test!r}")
        self.shape_test = shape_test
        # the newer jump_ticks samples of the jump test (4a), and step_time of them before (4b, 4d)
        self._hist_len = self.jump_ticks + max(self.step_ticks or 0, self.jump_ticks)
        self._alpha = -math.expm1(-dt / filter_time)
        if self.step_ticks is not None and self.shape_test:   # built here, not inside the control loop
            _shapes(self._hist_len + self.step_ticks - 1, self.dt)
        self.reset()

    def reset(self) -> None:
        self.bias = [0.0] * self.dim
        self._lp = [0.0] * self.dim
        self._sum = [0.0] * self.dim
        self._k = 0
        self._prev: list[float] | None = None   # the zeroing's last sample (for tick-to-tick changes)
        self._hist: list[Sequence[float]] = []  # the last _hist_len samples (step 4a, 4b and 4d)
        self._dabs = [0.0] * self.dim           # the zeroing's mean absolute tick-to-tick change (N)
        self._zs: list[list[float]] = []        # the zeroing's samples (for its outlier test)
        self.zero_outliers = 0                  # zeroing samples left out as outliers
        self._jump2 = self.jump_force ** 2      # the squared jump threshold (set by the zeroing)
        self._window: list[list[float]] | None = None   # residuals after a jump, while it is judged
        self._base: list[float] = []                    # the low-passed residual before the jump
        self.steps = 0                          # offset steps absorbed

    @property
    def noise(self) -> float:
        """Standard deviation (N, the RMS over the axes) of the force's tick-to-tick change, from
        the mean absolute change (``sqrt(pi / 2)`` times it per axis, for white noise)."""
        return _SQRT_PI_2 * math.sqrt(2.0 * sum(d * d for d in self._dabs) / len(self._dabs))

    @property
    def zeroing(self) -> bool:
        return self._k < self.startup_ticks

    def estimate(self, rotation: Sequence[Sequence[float]] | None = None) -> list[float]:
        """The estimate in the base frame: :attr:`bias` turned by ``rotation`` (see :meth:`step`)."""
        b = self.bias
        if rotation is None:
            return list(b)
        R = rotation
        return [R[i][0] * b[0] + R[i][1] * b[1] + R[i][2] * b[2] for i in range(3)]

    def step(self, force: Sequence[float], h: float, energy: float = 0.0,
             rotation: Sequence[Sequence[float]] | None = None, absorb: bool = False) -> list[float]:
        """Update with one (filtered, finite) force sample and the detector's previous h and tank
        energy (J); returns ``F - b``. ``absorb``: the force is a load that does not answer (step 3
        of the module docstring); the estimate follows it at ``absorb_rate``.

        ``rotation`` (3x3, sensor frame to base frame; None: the frames agree) keeps the estimate
        in the sensor's frame, where an F/T offset is fixed: the force is turned into that frame,
        corrected there and turned back, so a tool that turns does not turn a zeroed offset into a
        force. Turning is norm-preserving, so the quiet tests and the argument above are unchanged.
        """
        if rotation is not None:
            R = rotation
            fs = [R[0][i] * force[0] + R[1][i] * force[1] + R[2][i] * force[2] for i in range(3)]
            fs = self.step(fs, h, energy, absorb=absorb)
            return [R[i][0] * fs[0] + R[i][1] * fs[1] + R[i][2] * fs[2] for i in range(3)]
        if self._k < self.startup_ticks:
            self._zero(force)
            return [0.0] * self.dim  # nothing to detect while zeroing
        if len(force) == 3 and self._window is None and not absorb:
            return self._step3(force, h, energy)
        return self._step_n(force, h, energy, absorb)

    def _step_n(self, force: Sequence[float], h: float, energy: float, absorb: bool) -> list[float]:
        """:meth:`step` after the zeroing, in the base frame, for any dimension."""
        a = self._alpha
        bias, lp = self.bias, self._lp
        n = len(bias)
        if self.step_ticks is not None:
            full = self._push(force)
            if self._window is not None:
                self._judge_step(force)
            elif full:
                # dot adds left to right, as _step3 does (sum() adds floats more exactly from 3.12)
                q2 = self.quiet * self.quiet
                if h < self.h_quiet and energy < self.energy_quiet and dot(lp, lp) < q2 and (
                        _lead2(self._hist, self.jump_ticks, n, bias, lp) > self._jump2):
                    self._open_window([force[i] - bias[i] for i in range(n)])
        s2 = 0.0
        for i in range(n):
            li = lp[i] + a * (force[i] - bias[i] - lp[i])
            lp[i] = li
            s2 += li * li
        if absorb or (h < self.h_quiet and energy < self.energy_quiet and s2 < self.quiet * self.quiet):
            # the pure bias_update, inlined for the 1 kHz loop (tested equal)
            step, m = (self.absorb_rate if absorb else self.rate) * self.dt, self.max_bias
            for i in range(n):
                r = lp[i]
                b = bias[i] + (r if -step <= r <= step else (step if r > 0 else -step))
                b = m if b > m else (-m if b < -m else b)
                if absorb:  # the residual moves with the estimate at once (no overshoot at the fast rate)
                    lp[i] -= b - bias[i]
                bias[i] = b
        return [force[i] - bias[i] for i in range(n)]

    def _step3(self, force: Sequence[float], h: float, energy: float) -> list[float]:
        """:meth:`step` for 3-D forces, no jump being judged and nothing to absorb, unrolled for
        the 1 kHz loop: the same operations in the same order as the general code, so the same
        floats bit for bit (tested on fuzzed inputs)."""
        f0, f1, f2 = force
        bias, lp = self.bias, self._lp
        b0, b1, b2 = bias
        quiet = h < self.h_quiet and energy < self.energy_quiet
        q2 = self.quiet * self.quiet
        if self.step_ticks is not None:
            hist = self._hist
            hist.append((f0, f1, f2))      # _push, inlined
            if len(hist) > self._hist_len:
                del hist[0]
            if quiet and len(hist) == self._hist_len and (
                    lp[0] * lp[0] + lp[1] * lp[1] + lp[2] * lp[2] < q2
                    and _lead2(hist, self.jump_ticks, 3, bias, lp) > self._jump2):
                self._open_window([f0 - b0, f1 - b1, f2 - b2])
        a = self._alpha
        l0 = lp[0] + a * (f0 - b0 - lp[0])
        l1 = lp[1] + a * (f1 - b1 - lp[1])
        l2 = lp[2] + a * (f2 - b2 - lp[2])
        lp[0], lp[1], lp[2] = l0, l1, l2
        if quiet and l0 * l0 + l1 * l1 + l2 * l2 < q2:
            step, m = self.rate * self.dt, self.max_bias
            b0 += l0 if -step <= l0 <= step else (step if l0 > 0 else -step)
            b1 += l1 if -step <= l1 <= step else (step if l1 > 0 else -step)
            b2 += l2 if -step <= l2 <= step else (step if l2 > 0 else -step)
            bias[0] = m if b0 > m else (-m if b0 < -m else b0)
            bias[1] = m if b1 > m else (-m if b1 < -m else b1)
            bias[2] = m if b2 > m else (-m if b2 < -m else b2)
        return [f0 - bias[0], f1 - bias[1], f2 - bias[2]]

    def _push(self, force: Sequence[float]) -> bool:
        """Keep ``force`` in the step rule's history; whether it holds its ``_hist_len`` samples."""
        hist = self._hist
        hist.append(tuple(force))
        if len(hist) > self._hist_len:
            del hist[0]
        return len(hist) == self._hist_len

    def _open_window(self, residual: list[float]) -> None:
        """A jump was seen: judge the next ``step_time`` (:meth:`_judge_step`) if the force was flat
        and at rest before it (step 4b). The samples of the history before the newer ``jump_ticks``
        (``step_time`` of them) must agree half with half, per axis within four standard errors of
        the sensor's noise plus 0.1 N; their mean is the level before the jump (:meth:`_at_rest`).
        A slow swing is not flat there. A refused jump costs this loop, ``step_time`` of samples per
        axis, on its tick, and the test of 4a may fire again on the next one (during the arm's
        force ripple it fires on many quiet ticks: about 8 us each at the session's 125 Hz)."""
        m, bias, hist = self.jump_ticks, self.bias, self._hist
        n = len(residual)
        k = len(hist) - m
        half = k // 2
        base = []
        for i in range(n):
            first = second = 0.0
            for j in range(half):
                first += hist[j][i]
            for j in range(half, k):
                second += hist[j][i]
            se = _SQRT_PI_2 * self._dabs[i] * math.sqrt(1.0 / half + 1.0 / (k - half))
            if not abs(second / (k - half) - first / half) <= 4.0 * se + 0.1:
                return
            base.append((first + second) / k - bias[i])
        if not self._at_rest(base):
            return
        self._window = [residual]
        self._base = base
        self._jump_hist = [[f[i] - bias[i] for i in range(n)] for f in hist]

    def _at_rest(self, base: list[float]) -> bool:
        """Whether the level before a jump is near zero (within half ``jump_force``): an offset that
        appears does so on a zeroed sensor; a hand's burst falls to, or rises from, a weaker push."""
        return dot(base, base) <= 0.25 * self.jump_force * self.jump_force

    def _is_step(self, level: list[float], spread2: float, sigma: list[float],
                 win: list[list[float]]) -> bool:
        """The shape test of step 4, along the level change: the samples from ``step_time`` before
        the jump to the end of its window fit a step (flat, one tick of change, flat) better, by
        ``_MODEL_MARGIN`` noise variances of the squared residuals, than the best first-order lag
        (time constants :data:`_LAG_TIMES`, from 35 ms; any onset): a hand's force rises through
        its lag over several ticks, a sensor's offset in one. ``win`` is the window after the jump;
        its first sample is the history's last, so it is left out."""
        n, base = len(level), self._base
        norm = math.sqrt(spread2)
        u = [(level[i] - base[i]) / norm for i in range(n)]
        y = np.array([sum(r[i] * u[i] for i in range(n)) for r in self._jump_hist + win[1:]])
        steps, lags = _shapes(len(y), self.dt)
        k = len(self._jump_hist) - self.jump_ticks      # samples before the newer jump_ticks
        yc = y - y.mean()
        syy = float(yc @ yc)
        step_gc, step_n2 = steps
        # the jump among the newer samples, or up to _LATE ticks before them (the test of 4a fired late)
        lo, hi = max(0, k - 1 - _LATE), k - 1 + self.jump_ticks
        ps = step_gc[lo:hi] @ yc
        sse_step = syy - float(np.max(ps * ps / step_n2[lo:hi]))
        lag_gc, lag_n2 = lags
        pl = lag_gc @ yc
        sse_lag = syy - float(np.max(pl * pl / lag_n2))
        s2 = sum(x * x for x in sigma) / n              # the noise variance of one sample along u
        return sse_lag - sse_step >= _MODEL_MARGIN * s2

    def _zero(self, force: Sequence[float]) -> None:
        """One sample of the start-up zeroing: the offset's mean and the noise's tick-to-tick change."""
        self._k += 1
        prev = self._prev
        for i, f in enumerate(force):
            self._sum[i] += f
            if prev is not None:
                self._dabs[i] += (abs(f - prev[i]) - self._dabs[i]) / (self._k - 1)
        self._prev = list(force)
        self._push(self._prev)
        self._zs.append(self._prev)
        if self._k == self.startup_ticks:
            m = self.max_bias
            keep = _zero_inliers(self._zs)
            kept = sum(keep)
            self.zero_outliers = len(keep) - kept
            n = self._k
            if self.zero_outliers and kept >= 2:   # else the running sums stand (the same floats)
                self._sum, self._dabs = _zero_stats(self._zs, keep)
                n = kept
            self.bias = [max(-m, min(m, s / n)) for s in self._sum]
            self._jump2 = max(self.jump_force, self.jump_noise * self.noise / math.sqrt(self.jump_ticks)) ** 2
            self._zs = []

    def _judge_step(self, force: Sequence[float]) -> None:
        """Step 4 of the module docstring: collect the window after a jump; once full, absorb the
        jump if the residual stayed flat at a new level."""
        n = len(force)
        win = self._window
        win.append([force[i] - self.bias[i] for i in range(n)])
        if len(win) < self.step_ticks:
            return
        self._window = None
        k = len(win)
        half = k // 2
        sigma = [_SQRT_PI_2 * x for x in self._dabs]   # per axis: E|x_k - x_(k-1)| = 2 sigma / sqrt(pi)
        level, spread2 = [], 0.0
        for i in range(n):
            col = [w[i] for w in win]
            mean = sum(col) / k
            first, second = sum(col[:half]) / half, sum(col[half:]) / (k - half)
            var = sum((c - mean) ** 2 for c in col) / (k - 1)
            se = sigma[i] * math.sqrt(1.0 / half + 1.0 / (k - half))
            if not (abs(second - first) <= 4.0 * se + 0.1 and var <= (2.0 * sigma[i] + 0.1) ** 2):
                return     # not flat (a ramp, a pulse that returns, a vibration), or not finite
            level.append(mean)
            spread2 += (mean - self._base[i]) ** 2
        if not spread2 >= self.jump_force * self.jump_force:
            return
        if self.shape_test and not self._is_step(level, spread2, sigma, win):
            return
        m = self.max_bias
        for i in range(n):
            b = self.bias[i] + level[i] - self._base[i]
            b = m if b > m else (-m if b < -m else b)
            self._lp[i] -= b - self.bias[i]
            self.bias[i] = b
        self.steps += 1
