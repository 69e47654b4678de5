"""Causal features of guidance: what a short history of the wrench and the robot's motion says.

The energy tank (Khoramshahi & Billard 2020, eqs. 4-8) tells inputs apart by their strength and
duration only. A hand that guides also has a *shape*: its force rises within a few tenths of a
second and then holds one direction; it answers the robot's motion (a hand tracking a wanted
velocity pushes less once the robot yields); it does not reverse. A cable's wobble reverses every
half period, a shove is over within half a second, a bias does not change at all. The paper names
the way out as future work (Sec. 7.1, "a two-class classification problem");
:class:`GuidanceFeatures` computes, every control tick and in O(1) time, the features a classifier
needs for it (:mod:`lfd_ds.interaction.classifier`):

====  =========================  ==================================================================
 k    name                       what
====  =========================  ==================================================================
 0    ``force_slow``             ``log(1 + |F_s|)``, ``F_s`` the force low-passed over 0.5 s (N)
 1    ``force_fast``             ``log(1 + |F_f|)``, ``F_f`` low-passed over 50 ms
 2    ``consistency``            ``|F_s| / mean |F|`` over 0.5 s: 1 for one direction, 0 for none
 3    ``agreement``              ``cos(F_f, F_s)``: below 0 when the force reverses
 4    ``slew``                   ``log(1 + |dF/dt|)`` low-passed over 0.2 s (N/s)
 5    ``slew_ratio``             slew over ``|F_f| + 1 N``
 6    ``persistence``            seconds the force has held one direction above 1.5 N (capped 3 s)
 7    ``coupling``               ``F . v / (|F| |v|)`` low-passed over 0.3 s: positive when the
                                 robot moves with the force
 8    ``speed``                  ``log(1 + 100 |v|)``, ``v`` the measured velocity (m/s)
 9    ``h``                      the tank's interaction ratio
10    ``energy``                 ``log(1 + E)``, the tank's energy (J)
11    ``power``                  ``log(1 + P_i)``, the tank's input power low-passed over 0.2 s (W)
12    ``rise``                   ``d|F_s|/dt / (|F_s| + 1)`` low-passed over 0.2 s: how the
                                 sustained force is changing (1/s)
13    ``answer``                 low-passed ``-(d|F_f|/dt) (F_f . v)`` sign test: positive when the
                                 force drops as the robot moves with it (a hand that is followed)
14    ``reversals``              reversals of the force (low-passed over 0.2 s, above 3 N, the
                                 direction turned by more than ~110 degrees within 0.6 s), counted
                                 with a 4 s forgetting time: a cable or a hose swings straight
                                 back, a hand that changes its mind lets go first
15    ``flat_age``               seconds the force has held a level (``|F_f|`` within 10 % + 0.5 N
                                 of ``|F|`` low-passed over 0.3 s; capped 3 s): a hand holds a level,
                                 a slow wobble is level only briefly at its crest
16    ``peak_ratio``             ``|F_f|`` over its peak in this contact (forgotten over 2 s): 1 while
                                 the force rises or holds, below 1 once it falls back
17    ``rising_age``             seconds the force has kept rising (``|F_f|`` above the level band of
                                 ``flat_age``; capped 3 s): a hand reaches its level within a few
                                 tenths of a second, a slow wobble keeps rising for a quarter period
18    ``slew_smooth``            ``log(1 + |dF_f/dt|)`` low-passed over 0.2 s: ``slew`` of the force
                                 low-passed over 50 ms instead of the raw samples (N/s)
19    ``slew_smooth_ratio``      ``slew_smooth``'s rate over ``|F_f| + 1 N``
====  =========================  ==================================================================

``slew`` and ``slew_ratio`` difference the raw samples, so at rest and under a steady push they
measure the sensor's white noise more than the hand: about ``sqrt(6) sigma / dt``, 150 N/s at
the session's 0.5 N per axis and 125 Hz, against the 50-100 N/s of a hand's ramp. A classifier
that uses them has learned the noise of the sensor it was trained with: the shipped one, trained
at 0.5 N, is slower to detect a person at 0.25 N or at 1.5-3 N of noise than at 0.5-1 N
(docs/learned-detection.md, "The sensor's noise in the features"). ``slew_smooth`` differences
``F_f`` instead, whose per-tick change has about ``a sqrt(2 / (2 - a)) / sqrt(2)``, 0.11, of the
raw change's white noise (``a`` the 50 ms filter's gain per tick), so a hand's ramp stands above
it up to about 2 N of noise; a ramp keeps its slope through a 50 ms lag, so shoves and hands still
differ. Just after a 12 N push's 0.25 s ramp (tests/test_classifier.py) the log of the slew
is 3.4-4.3 for 0.1-2 N of noise with ``slew_smooth`` and 3.8-6.3 with ``slew``; under the steady
hold after it, where only the noise changes the force, both grow with the noise alike (by 0.7 per
doubling), ``slew_smooth`` from a level 2.0-2.3 lower.
:data:`~lfd_ds.interaction.classifier.NOISE_ROBUST_FEATURES` uses the two instead of ``slew`` and
``slew_ratio``. A feature's definition never changes under its name: new ones are appended, and a
classifier file lists the names it was computed with.

All filters are causal first-order low-passes (``a = 1 - exp(-dt / tau)``), so a feature at tick k
uses samples up to k only, and updating costs a few microseconds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["GuidanceFeatures", "FEATURE_NAMES", "N_FEATURES"]

FEATURE_NAMES = (
    "force_slow",
    "force_fast",
    "consistency",
    "agreement",
    "slew",
    "slew_ratio",
    "persistence",
    "coupling",
    "speed",
    "h",
    "energy",
    "power",
    "rise",
    "answer",
    "reversals",
    "flat_age",
    "peak_ratio",
    "rising_age",
    "slew_smooth",
    "slew_smooth_ratio",
)
N_FEATURES = len(FEATURE_NAMES)
_TAUS = {
    "fast": 0.05,
    "slow": 0.5,
    "slew": 0.2,
    "vel": 0.1,
    "coupling": 0.3,
    "power": 0.2,
    "mid": 0.2,
    "reversals": 4.0,
    "peak": 2.0,
}
PERSIST_FORCE = 1.5  # N
PERSIST_COS = 0.7
PERSIST_MAX = 3.0  # s
REVERSAL_FORCE = 3.0  # N, on the force low-passed over 0.2 s
REVERSAL_COS = -0.35
REVERSAL_GAP = 0.6  # s: a turn through a longer rest is a new contact, not a reversal
FLAT_FRACTION = 0.1  # a level: |F| over 50 ms within 10 % (+ 0.5 N) of |F| over 0.3 s
FLAT_FORCE = 0.5  # N


def _a(dt: float, tau: float) -> float:
    return -math.expm1(-dt / tau)


class GuidanceFeatures:
    """The features of the module docstring, updated once per control tick.

    Parameters
    ----------
    dt : float
        Control period (s).
    dim : int
        Force dimension (3).
    """

    def __init__(self, dt: float, dim: int = 3):
        self.dt = float(dt)
        self.dim = int(dim)
        self._alpha = {k: _a(self.dt, tau) for k, tau in _TAUS.items()}
        self.reset()

    def reset(self) -> None:
        d = self.dim
        self._ff = [0.0] * d
        self._fs = [0.0] * d
        self._nf = 0.0
        self._prev = [0.0] * d
        self._slew = 0.0
        self._prev_f = [0.0] * d
        self._slew_f = 0.0
        self._v = [0.0] * d
        self._fv = 0.0
        self._p = 0.0
        self._persist = 0.0
        self._dir = [0.0] * d
        self._rise = 0.0
        self._fs_norm = 0.0
        self._ff_norm = 0.0
        self._answer = 0.0
        self._fm = [0.0] * d
        self._held = None
        self._below = 0.0
        self._rising = 0.0
        #: seconds since the force (over 50 ms) was last above 1.5 N
        self.quiet = math.inf
        self._rev = 0.0
        self._flat = 0.0
        self._peak = 0.0
        self.values = [0.0] * N_FEATURES

    def update(
        self, force: Sequence[float], velocity: Sequence[float], h: float, energy: float, power: float
    ) -> list[float]:
        """Take one tick's (filtered, bias-corrected) force (N), measured velocity (m/s) and the
        tank's h, energy (J) and input power (W); return the feature vector (a list)."""
        al = self._alpha
        af, as_, asl, av, ac, ap = al["fast"], al["slow"], al["slew"], al["vel"], al["coupling"], al["power"]
        dt = self.dt
        am = al["mid"]
        ff, fs, fm, v, prev, prev_f = self._ff, self._fs, self._fm, self._v, self._prev, self._prev_f
        nF = dF = dFf = fmn = 0.0
        for i in range(self.dim):
            f = force[i]
            ff[i] += af * (f - ff[i])
            d = ff[i] - prev_f[i]
            dFf += d * d
            prev_f[i] = ff[i]
            fs[i] += as_ * (f - fs[i])
            fm[i] += am * (f - fm[i])
            fmn += fm[i] * fm[i]
            v[i] += av * (velocity[i] - v[i])
            nF += f * f
            d = f - prev[i]
            dF += d * d
            prev[i] = f
        nF = math.sqrt(nF)
        self._nf += as_ * (nF - self._nf)
        self._slew += asl * (math.sqrt(dF) / dt - self._slew)
        self._slew_f += asl * (math.sqrt(dFf) / dt - self._slew_f)
        ffn = fsn = vn = fv = fa = 0.0
        for i in range(self.dim):
            ffn += ff[i] * ff[i]
            fsn += fs[i] * fs[i]
            vn += v[i] * v[i]
            fv += ff[i] * v[i]
            fa += ff[i] * fs[i]
        ffn, fsn, vn = math.sqrt(ffn), math.sqrt(fsn), math.sqrt(vn)
        cos_fv = fv / (ffn * vn) if ffn > 1e-6 and vn > 1e-4 else 0.0
        self._fv += ac * (cos_fv - self._fv)
        self._p += ap * (max(power, 0.0) - self._p)
        # persistence of one direction
        if ffn > PERSIST_FORCE:
            if self._persist == 0.0:
                self._dir = [a / ffn for a in ff]
                self._persist = dt
            else:
                c = sum(ff[i] * self._dir[i] for i in range(self.dim)) / ffn
                self._persist = self._persist + dt if c > PERSIST_COS else 0.0
        else:
            self._persist = 0.0
        # how the sustained force changes, and whether the force answers the motion
        rise = (fsn - self._fs_norm) / dt / (fsn + 1.0)
        self._rise += asl * (rise - self._rise)
        dffn = (ffn - self._ff_norm) / dt
        ans = -math.copysign(1.0, dffn) * cos_fv if abs(dffn) > 1.0 and vn > 1e-3 else 0.0
        self._answer += ac * (ans - self._answer)
        self._fs_norm, self._ff_norm = fsn, ffn
        # reversals of a held direction; how long the level has held; the fall from the crest
        self._rev *= 1.0 - al["reversals"]
        fmn = math.sqrt(fmn)
        if fmn > REVERSAL_FORCE:
            held = self._held
            if held is None or self._below >= REVERSAL_GAP:
                self._held = [a / fmn for a in fm]  # a new contact: no reversal
            elif (fm[0] * held[0] + fm[1] * held[1] + fm[2] * held[2]) / fmn < REVERSAL_COS:
                self._rev += 1.0
                self._held = [a / fmn for a in fm]
            self._below = 0.0
        else:
            self._below += dt
        if ffn > PERSIST_FORCE:
            band = FLAT_FRACTION * fmn + FLAT_FORCE
            level = abs(ffn - fmn) < band
            self._flat = self._flat + dt if level else 0.0
            self._rising = self._rising + dt if ffn - fmn >= band else 0.0
            self.quiet = 0.0
            self._peak = max(ffn, self._peak - al["peak"] * self._peak)
        else:
            self._flat = 0.0
            self._peak = 0.0
            self._rising = 0.0
            self.quiet += dt
        vals = self.values
        vals[0] = math.log1p(fsn)
        vals[1] = math.log1p(ffn)
        vals[2] = fsn / (self._nf + 0.1)
        vals[3] = fa / (ffn * fsn) if ffn > 1e-6 and fsn > 1e-6 else 0.0
        vals[4] = math.log1p(self._slew)
        vals[5] = self._slew / (ffn + 1.0)
        vals[6] = min(self._persist, PERSIST_MAX)
        vals[7] = self._fv
        vals[8] = math.log1p(100.0 * vn)
        vals[9] = h
        vals[10] = math.log1p(max(energy, 0.0))
        vals[11] = math.log1p(self._p)
        vals[12] = self._rise
        vals[13] = self._answer
        vals[14] = self._rev
        vals[15] = min(self._flat, PERSIST_MAX)
        vals[16] = ffn / self._peak if self._peak > 1e-9 else 0.0
        vals[17] = min(self._rising, PERSIST_MAX)
        vals[18] = math.log1p(self._slew_f)
        vals[19] = self._slew_f / (ffn + 1.0)
        return vals
