"""A probing gate on a guidance detector: ask the force whether it answers before following it.

For its first second a slow wobble (a cable pulling at 0.2-0.5 Hz) and a weak person look alike to
a detector that only listens to the wrench (README, "Learned guidance detection"). A hand is a
feedback controller, a cable is not: if the robot moves a little, a hand's force answers the
motion and a cable's does not (the open-loop study of :mod:`lfd_ds.experiments.probing`: every
hand answered with 14-60 N s/m, every wobble, shove and offset with at most 6.2).

:class:`ProbeGate` wraps a detector (the tank, or the tank under the learned gate) and does this in
the closed loop:

1. **Onset.** When the force the detector sees (low-passed over ``smoothing`` s) exceeds
   the onset force and no probe has judged this contact yet, a probe starts along the axis
   orthogonal to the force (horizontal when the force is not vertical): a small sinusoidal
   velocity ``amplitude sin(2 pi frequency tau)``, added to the command by the controller
   (:attr:`probe_velocity`), for whole periods: its displacement ``amplitude / (2 pi frequency)
   (1 - cos(2 pi frequency tau))`` goes out by at most 3.2 mm (default) to one side and is zero
   again at the end of every period, so a probe leaves the tool where it found it, even where no
   task pulls it back (holding). (A sine starts smoothly from rest, which a cosine does not: in the
   closed loop a cosine's start made a 400 ms shove answer like a hand.)
   The onset force is ``onset_force``, or ``noise_onset`` times the smoothed force's noise if
   that is larger, and a contact ends below ``off_force`` or ``noise_off`` times the noise: the
   noise per axis is estimated all the time as the mean absolute tick-to-tick change of the force
   (``E|x_k - x_(k-1)| = 2 sigma / sqrt(pi)`` for white noise, over ``noise_time`` s; samples that
   repeat exactly, a held or zeroed reading, do not count), which a hand's or a cable's slow
   force barely changes. A fixed 1.5 N onset sits inside a 2 N sensor's smoothed noise (0.57 N
   per axis, 0.9 N typical norm): probes ran on nobody, were rejected twice, and the contact could
   never end, so a person who came later was absorbed as a load (2 N noise family, 4 of 5 fresh
   seeds). A constant false-alarm rate, as radar detectors keep it.
2. **Lock-in.** Over ``window`` s the gate regresses the force along the axis and the robot's
   *measured* velocity along it on the probe's sine and cosine, an offset, a linear trend and the
   force along the push (what a slightly tilted axis lets in). The two phasors give the answer
   ``b = -Re(F / V)`` (N s/m): the damping with which the force source resists the motion at the
   probe's frequency. The robot's tracking lag turns the phasors alike, so it drops out; a force
   that ignores the motion has no component at the probe's frequency (answer near 0), and a
   spring-like pull answers in quadrature, which the real part discards.
3. **Verdict.** ``b >= threshold`` with this tick's force still above ``onset_force``: a hand; the gate opens
   and stays open for this contact (a hand that let go during the probe is rejected: the tank
   still holds its push, which an open gate would follow with nobody there). With
   a finite ``early_factor`` the fit is also taken on every tick from the first whole probe period
   on, and an answer of ``early_factor`` times the threshold ends the probe there (the probe's
   motion then runs to the end of its period, back home; a rejection always waits for the whole
   window). It is off by default (None). Over one period the arm's own settling as it stops
   (+-5 N at about 12 Hz) answers like a firm hand: 35-46 N s/m on the tuning seeds of an earlier
   version, and on 2026-12-22 43 N s/m at 1.5 times the threshold, on tick 42, in a session whose
   5 N offset step, so accepted, was then followed for 10 s with nobody there
   (docs/guards.md, "Holding back until the force answers: measured, not shipped"). Otherwise (or
   when the robot could not move: no velocity at the probe's frequency) the contact is rejected:
   the gate stays closed and the probe is repeated after ``retry`` s while the force lasts (a hand
   that was misjudged gets another chance), up to ``max_probes`` probes per contact. A contact
   rejected that many times is a *load that does not answer* (:attr:`unanswered`: a cable's
   steady pull, a sensor offset that appeared after the start-up): it is not probed again, and
   the controller's bias estimate absorbs it (:meth:`BiasEstimator.step`, ``absorb``), so that a
   fault costs at most ``max_probes`` probes, however long it lasts. Once the force has been
   below ``off_force`` for ``rearm`` s (absorbed, or gone), the next onset is a new contact and is
   probed, even while the inner detector's h still drains. A contact ends when the
   force has been below ``off_force`` for ``rearm`` s, a rejected one only once the inner
   detector's h is at most ``rearm_h`` (a tank's h outlasts a shove by seconds: reopening on it
   would make the robot compliant with nobody there); the next onset probes again.

4. **Strong onsets** (``settle``, with ``max_probe_force``). A contact whose force is above
   ``max_probe_force`` (18 N with ``[control] probe``) at its onset is a knock, a shove, or a
   strong hand.
   Its probe waits ``settle`` s (0.15) before it moves; a force that fades below ``fade`` (half)
   of its peak meanwhile or in the probe's first period is rejected without a verdict (home the
   shorter way; no try counted). A 15 ms knock and a 100 ms shove thus move the tool by nothing
   or a fraction of a mm (Fig. 11 asks the null DS to keep its place within 1 mm under both),
   and a strong hand is probed 0.15 s later. A hand's onset is a rising force of a few N: it
   never waits. Without ``settle`` such contacts are not probed at all (the assist alone).

5. **Assist** (``assist_time``; ``proposed``'s default, with ``veto=False, hold=False``). A hand
   that answered, and whose push held its direction through the probe (its smoothed force along
   the onset's direction never below the release force: a random force answers by chance, but
   turns), is followed at once: ``h_eff = max(h g, a)``, with ``a`` rising to 1 with time
   constant ``assist_time`` until the smoothed force first falls below the release force (the
   let-go; sensor noise after it must not bring the assist back), then falling to 0. Without the
   veto a rejection closes nothing and absorbs nothing, so ``h_eff >= h`` at every tick: the
   probe can only make a hand's detection sooner (a weak or hesitant hand's tank takes 1-2 s; the
   verdict comes 0.67 s after the onset). With the hold and the veto (``[control] probe = true``)
   ``h_eff`` is 0 until the verdict: a slow wobble and a 400 ms shove fill the tank before any
   verdict, and the hold keeps them out; once an accepted hand has let go the gate opens no
   further.

The gate ``g`` (target 1 when idle or confirmed, 0 while probing (``hold=True``) or rejected)
follows its target through a first-order lag with time constant ``gate_time``, and the detector's
ratio becomes ``h_eff = h * g``. Here h is the inner detector's ratio; once a probe has accepted the
contact, the ratio of the inner detector's tank (``trust_answer``: a learned gate's doubts about
the window's shape do not outrank a hand's answer).

Why stability and passivity still hold (Appendix A.2-A.3 of the paper): ``0 <= g <= 1``, so
``0 <= h_eff <= h <= 1`` at every tick (either h is a tank's or a gated tank's, in [0, 1]), and
with the assist ``0 <= max(h g, a) <= 1`` (``0 <= a <= 1``, clamped); the
tank (eqs. 4-8) and the admittance law (eq. 3) are untouched, and only the signal playing h is
smaller (or, with the assist, larger, still in [0, 1]). With the additive composition the storage
function's derivative (eq. 40) has no ``dh/dt`` term, so any such signal keeps the paper's
condition. The probe itself is a bounded velocity (``amplitude``) added to the command for at
most ``window`` s per onset (rounded to whole periods, so its net displacement is zero); like
the task velocity it is an exogenous, bounded input, not a feedback of the force, and the command
limits apply to it.

The price: the probe is motion that neither the task nor a person asked for. It runs only while
a force above ``onset_force`` acts on the tool after the spike filter and the bias estimate, at
most 3.2 mm, once per ``retry`` s and at most ``max_probes`` times per contact; with ``hold`` a
person waits for the verdict (a whole period after the onset with the early verdict, else
``window`` s; 0.15 s more after a strong onset) before the robot yields, and a hand
misjudged ``max_probes`` times is absorbed as a load until the contact ends (let go, push again).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from lfd_ds.errors import ConfigError
from lfd_ds.interaction._wrapped import WrappedDetector

__all__ = ["ProbeGate", "probe_axis", "lock_in_answer", "PROBE_GATE"]

#: Default probe: velocity amplitude (m/s), frequency (Hz), window (s); onset and release forces
#: (N), the answer threshold (N s/m; the open-loop study's gap lies between 6.2 and 14), the
#: re-arming and retry times (s), the gate's and the force filter's time constants (s), the inner
#: h that lets a rejected contact end, the early-verdict factor. Chosen on seeds 0-1 of 11
#: campaign scenarios (docs/probing.md). The probes per contact (the first and
#: one retry: every misjudged hand of the earlier held-out campaign was followed at its first
#: retry), the window of whole periods (two, against one: one period misjudged hands and once
#: took an offset step for a hand) and no early verdict (after one period a force step and the
#: arm's settling answered like a hand) were set later, on seeds 0-2 of 14 scenarios.
#: The onset and release forces scale with the sensor's noise (``noise_onset``, ``noise_off``: multiples
#: of the smoothed force's noise; ``noise_time``: the noise estimate's time constant, s); set on
#: seeds 0-4 (docs/probing.md).
PROBE_GATE = {"amplitude": 0.03, "frequency": 3.0, "window": 0.5, "onset_force": 1.5, "off_force": 0.75,
              "threshold": 10.0, "rearm": 0.6, "retry": 1.5, "gate_time": 0.02, "smoothing": 0.05,
              "rearm_h": 0.1, "early_factor": None, "max_probes": 2, "noise_onset": 4.5, "noise_off": 3.0,
              "noise_time": 1.0}

#: E|x - y| / sigma for two independent normal samples of deviation sigma: 2 / sqrt(pi)
_MEAN_ABS_DIFF = 2.0 / math.sqrt(math.pi)
#: Changed samples before the noise estimate sets the onset and release forces (the fixed ones until then)
_MIN_NOISE_SAMPLES = 2

#: How many verdicts :attr:`ProbeGate.answers` keeps.
MAX_ANSWERS = 1000

_IDLE, _PROBING, _ACCEPTED, _REJECTED = "idle", "probing", "accepted", "rejected"
_N = 5  # regressors: sin, cos, 1, tau, force along the push


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def probe_axis(push: list[float]) -> list[float]:
    """A unit axis orthogonal to ``push`` (3-D): horizontal unless the push is near vertical."""
    n = math.sqrt(sum(a * a for a in push))
    u = [a / n for a in push]
    ref = [0.0, 0.0, 1.0] if abs(u[2]) < 0.9 else [1.0, 0.0, 0.0]
    a = [u[1] * ref[2] - u[2] * ref[1], u[2] * ref[0] - u[0] * ref[2], u[0] * ref[1] - u[1] * ref[0]]
    m = math.sqrt(sum(c * c for c in a))
    return [c / m for c in a]


def lock_in_answer(R: np.ndarray, bf: np.ndarray, bv: np.ndarray, min_speed: float) -> float | None:
    """``-Re(F / V)`` (N s/m) from the normal equations ``R`` (5x5) and the right-hand sides of the
    force ``bf`` and the velocity ``bv`` along the axis; None when the velocity's phasor is below
    ``min_speed`` (m/s: the robot did not move at the probe's frequency) or the system is singular."""
    try:
        cf = np.linalg.solve(R, bf)
        cv = np.linalg.solve(R, bv)
    except np.linalg.LinAlgError:
        return None
    vv = float(cv[0] * cv[0] + cv[1] * cv[1])
    if not (math.isfinite(vv) and vv >= min_speed * min_speed):
        return None
    b = -float(cf[0] * cv[0] + cf[1] * cv[1]) / vv
    return b if math.isfinite(b) else None


class ProbeGate(WrappedDetector):
    """``h_eff = h * g``: a detector whose contacts are let through only when the force answers a probe
    (with ``assist_time`` and ``veto=False``, ``proposed``'s default: ``h_eff = max(h, a)``, a hand that
    answers is followed at once and nothing is vetoed).

    Parameters
    ----------
    detector : GuidanceDetector or LearnedDetector
        The inner detector (3-D); its h is gated.
    amplitude, frequency, window : float
        The probe's velocity amplitude (m/s), frequency (Hz) and length (s, rounded to whole
        periods: 0.5 s at 3 Hz is two periods, 0.67 s).
    onset_force, off_force : float
        A contact starts when the smoothed force exceeds ``onset_force`` (N) and ends when it has
        stayed below ``off_force`` (N) for ``rearm`` s.
    threshold : float
        The smallest answer (N s/m) counted as a hand.
    rearm, retry : float
        Quiet time that ends a contact (s); time after a rejection before the next probe (s).
    gate_time : float
        Time constant of the gate (s).
    open_time : float or None
        Time constant of the gate's opening (s; None: ``gate_time``). With ``hold`` the tank fills
        while the probe holds h at 0, and a fast opening hands the held-back person a full tank
        at once: the robot lurches forward, and the person's own take-over of the guidance
        (the simulated person's test) then restarts on a tenth of a newton. ``proposed`` opens
        with the assist's time constant (0.1 s).
    smoothing : float
        Time constant of the force's low-pass filter (s).
    rearm_h : float
        The inner detector's h below which a rejected contact may end (in [0, 1)).
    early_factor : float or None
        An answer of this many times ``threshold`` after a whole period ends the probe (>= 1; None,
        the default, or inf: always the whole window).
    max_probes : int or None
        Probes per contact (>= 1); a contact rejected that many times is :attr:`unanswered` and is
        not probed again. None: no limit (a retry every ``retry`` s for as long as the force lasts).
    trust_answer : bool, default True
        An accepted contact gets the inner detector's *tank* ratio (its ``tank_h``), not the inner
        gate's: the probe's verdict (the force answered the motion) outranks a learned gate's view
        of the window's shape, which a robot that holds still during the probe pushes outside what
        it saw in training. No effect on a plain tank. False: the inner gate keeps its own rules.
    hold : bool, default True
        Keep the gate closed while probing (False: the inner detector decides until the verdict).
    assist_time : float or None
        Once a probe has accepted the contact and the smoothed force kept the onset's direction
        through the probe (its component along the onset's direction never below the release
        force), ``h_eff`` is at least an assist ratio ``a`` that rises toward 1 with this time
        constant (s) until the smoothed force first falls below the release force (the let-go),
        then falls toward 0 with it and stays off until a probe accepts again (at once when the
        contact ends): a hand that answered is followed without
        waiting for its force to fill the tank (a weak or hesitant hand's takes 1-2 s). The
        direction test keeps a random force out, whose lock-in answer is itself random (a
        3 N RMS force band-limited to 10 Hz answered above the threshold in 3 of 5 tuning runs).
        None (the default): off, ``h_eff = h g``.
    max_probe_force : float or None
        A contact whose force (this tick's, after the spike filter and the bias estimate) exceeds
        this norm (N) is not probed: a probe under way is cut short (it runs to the end of its
        period, back where it started) and the contact is rejected without a verdict, and none
        starts again until the contact ends. Impacts and shoves (20-60 N) are the tank's to judge,
        and so are strong hands, which fill it in 0.3-0.4 s; the assist is for weak ones. None
        (the default): no limit.
    settle : float or None
        With ``max_probe_force``: a contact whose force (this tick's) exceeds it at the onset is not
        refused but waits ``settle`` s before its probe moves, and one whose smoothed force falls
        below ``fade`` times its peak during the wait or the probe's first period is a knock or a
        short shove: rejected without a verdict (retraced home if the probe had begun; it does not
        count toward ``max_probes``). A force above ``max_probe_force`` later in a probe no longer
        cuts it short. A hand's onset is a rising force a few N strong, so this delays no hand;
        it keeps a 15 ms knock and a 100 ms shove from drawing a 3.2 mm probe while the gate
        holds h back (``hold``). None (the default): a contact above ``max_probe_force`` is not probed.
    fade : float
        The share of its peak (in (0, 1)) below which a waited contact's smoothed force is a knock's.
    veto : bool, default True
        Close the gate on a rejected contact. False: the gate stays open whatever the verdict
        (``g = 1`` unless ``hold`` and probing) and no contact is :attr:`unanswered` (the bias guard
        absorbs none), so the probe can only add to the inner detector, through ``assist_time``:
        ``h_eff = max(h, a)``.
    noise_onset, noise_off : float or None
        The onset and release forces are at least these multiples of the smoothed force's noise
        (:attr:`noise`), so a noisy sensor neither starts probes on its own noise nor keeps a
        contact from ever ending (None: the fixed ``onset_force`` and ``off_force``).
    noise_time : float
        Time constant (s) of the noise estimate: the mean absolute tick-to-tick change of the
        force, whose white noise it measures while a hand's or a cable's slow force barely adds to it.
    """

    uses_motion = True
    probes = True

    def __init__(self, detector, *, amplitude: float = PROBE_GATE["amplitude"],
                 frequency: float = PROBE_GATE["frequency"], window: float = PROBE_GATE["window"],
                 onset_force: float = PROBE_GATE["onset_force"], off_force: float = PROBE_GATE["off_force"],
                 threshold: float = PROBE_GATE["threshold"], rearm: float = PROBE_GATE["rearm"],
                 retry: float = PROBE_GATE["retry"], gate_time: float = PROBE_GATE["gate_time"],
                 smoothing: float = PROBE_GATE["smoothing"], rearm_h: float = PROBE_GATE["rearm_h"],
                 early_factor: float | None = PROBE_GATE["early_factor"],
                 max_probes: int | None = PROBE_GATE["max_probes"], trust_answer: bool = True,
                 hold: bool = True, noise_onset: float | None = PROBE_GATE["noise_onset"],
                 noise_off: float | None = PROBE_GATE["noise_off"],
                 noise_time: float = PROBE_GATE["noise_time"], assist_time: float | None = None,
                 open_time: float | None = None,
                 max_probe_force: float | None = None, veto: bool = True, settle: float | None = None,
                 fade: float = 0.5):
        if int(detector.dim) != 3:
            raise ConfigError(f"ProbeGate: expected a 3-D detector, found dimension {detector.dim}")
        for name, v in (("amplitude", amplitude), ("frequency", frequency), ("window", window),
                        ("onset_force", onset_force), ("off_force", off_force), ("threshold", threshold),
                        ("gate_time", gate_time), ("smoothing", smoothing), ("noise_time", noise_time)):
            if not (_is_number(v) and math.isfinite(v) and v > 0):
                raise ConfigError(f"ProbeGate: {name}: expected a positive number, found {v!r}")
        for name, v in (("rearm", rearm), ("retry", retry)):
            if not (_is_number(v) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"ProbeGate: {name}: expected a time >= 0 (s), found {v!r}")
        if off_force >= onset_force:
            raise ConfigError(f"ProbeGate: off_force: expected below onset_force {onset_force!r} N, "
                              f"found {off_force!r}")
        dt = float(detector.dt)
        if frequency * dt >= 0.25:
            raise ConfigError(f"ProbeGate: frequency: expected below a quarter of the control rate "
                              f"{0.25 / dt:g} Hz, found {frequency!r}")
        if window * frequency < 1.0:
            raise ConfigError(f"ProbeGate: window: expected at least one probe period "
                              f"({1.0 / frequency:g} s), found {window!r}")
        self.detector = self._inner = detector
        self.amplitude, self.frequency, self.window = float(amplitude), float(frequency), float(window)
        self.onset_force, self.off_force = float(onset_force), float(off_force)
        self.threshold, self.rearm, self.retry = float(threshold), float(rearm), float(retry)
        self.gate_time, self.smoothing, self.hold = float(gate_time), float(smoothing), bool(hold)
        if open_time is not None and not (_is_number(open_time) and math.isfinite(open_time)
                                          and open_time > 0):
            raise ConfigError(f"ProbeGate: open_time: expected a positive time (s) or None (gate_time), "
                              f"found {open_time!r}")
        self.open_time = self.gate_time if open_time is None else float(open_time)
        if not (_is_number(rearm_h) and 0.0 <= rearm_h < 1.0):
            raise ConfigError(f"ProbeGate: rearm_h: expected a ratio in [0, 1), found {rearm_h!r}")
        self.rearm_h = float(rearm_h)
        if early_factor is None:
            early_factor = math.inf  # never early
        if not (_is_number(early_factor) and early_factor >= 1.0):
            raise ConfigError(f"ProbeGate: early_factor: expected a number >= 1 (None or inf: never "
                              f"early), found {early_factor!r}")
        self.early_factor = float(early_factor)
        self._early = math.isfinite(self.early_factor)  # no fit at whole periods when never early
        if max_probes is not None and not (isinstance(max_probes, int) and not isinstance(max_probes, bool)
                                           and max_probes >= 1):
            raise ConfigError(f"ProbeGate: max_probes: expected a whole number >= 1 or None (no limit), "
                              f"found {max_probes!r}")
        self.max_probes = max_probes
        self.trust_answer = bool(trust_answer)
        for name, v in (("noise_onset", noise_onset), ("noise_off", noise_off)):
            if v is not None and not (_is_number(v) and math.isfinite(v) and v > 0):
                raise ConfigError(f"ProbeGate: {name}: expected a positive number or None, found {v!r}")
        mixed = (noise_onset is None) != (noise_off is None)
        if mixed or (noise_onset is not None and noise_off >= noise_onset):
            raise ConfigError(f"ProbeGate: noise_onset and noise_off: expected both None or noise_off below "
                              f"noise_onset, found {noise_onset!r} and {noise_off!r}")
        self.noise_onset = None if noise_onset is None else float(noise_onset)
        self.noise_off = None if noise_off is None else float(noise_off)
        self.noise_time = float(noise_time)
        if assist_time is not None and not (_is_number(assist_time) and math.isfinite(assist_time)
                                            and assist_time > 0):
            raise ConfigError(f"ProbeGate: assist_time: expected a positive time (s) or None (off), "
                              f"found {assist_time!r}")
        self.assist_time = None if assist_time is None else float(assist_time)
        self.veto = bool(veto)
        cap = max_probe_force
        if cap is not None and not (_is_number(cap) and cap > onset_force):
            raise ConfigError(f"ProbeGate: max_probe_force: expected a force above onset_force "
                              f"{onset_force!r} N or None (no limit), found {cap!r}")
        self.max_probe_force = math.inf if max_probe_force is None else float(max_probe_force)
        if settle is not None and not (_is_number(settle) and math.isfinite(settle) and settle >= 0):
            raise ConfigError(f"ProbeGate: settle: expected a time >= 0 (s) or None (strong contacts are "
                              f"not probed), found {settle!r}")
        if not (_is_number(fade) and 0.0 < fade < 1.0):
            raise ConfigError(f"ProbeGate: fade: expected a share of the peak in (0, 1), found {fade!r}")
        self.settle = None if settle is None else float(settle)
        self.fade = float(fade)
        self._n_settle = 0 if settle is None else int(round(self.settle / dt))
        self._a_assist = 0.0 if assist_time is None else -math.expm1(-dt / self.assist_time)
        self._a_noise = -math.expm1(-dt / self.noise_time)
        self._a_lp = -math.expm1(-dt / self.smoothing)
        # the smoothed force's noise per axis, over the raw force's: a first-order low-pass of factor
        # a passes sqrt(a / (2 - a)) of white noise
        self._lp_noise_gain = math.sqrt(self._a_lp / (2.0 - self._a_lp))
        self._a_g = -math.expm1(-dt / self.gate_time)
        self._a_up = -math.expm1(-dt / self.open_time)
        # A period of whole ticks, and the window of whole periods: the commanded velocity
        # A sin(omega j dt), j = 1..n, then sums to zero displacement exactly, also when an early
        # verdict ends it (3 Hz becomes 2.98 Hz at 125 Hz).
        self._n_period = max(2, int(round(1.0 / (self.frequency * dt))))
        self._omega = 2.0 * math.pi / (self._n_period * dt)
        self._n_window = self._n_period * max(1, int(round(self.window * self.frequency)))
        # early fits on every tick from the first whole period on: a hand whose answer needs more
        # than one period (its grip still tightening) is accepted on the tick its answer suffices
        self._n_early = 1
        #: below this velocity phasor (m/s, a tenth of the probe's RMS speed) the robot did not move
        self._min_speed = 0.1 * self.amplitude / math.sqrt(2.0)
        self.reset()

    # -- the detector interface ----------------------------------------------------------------

    def reset(self) -> None:
        self.detector.reset()
        self.state = _IDLE
        self.g = 1.0
        self.assist = 0.0
        self._steady = self._assisted = False
        self._gone = False  # the accepted hand has let go (the gate opens no further)
        self._strong = False  # this contact's force exceeded max_probe_force: no probe until it ends
        self._wait = 0  # ticks a strong onset's probe still waits (settle)
        self._waited = False  # this probe began with a strong onset: the fade test runs in its first period
        self._peak = 0.0  # the smoothed force's peak since a waited probe's onset (N)
        self._h = 0.0
        self._f_lp = [0.0, 0.0, 0.0]
        self._f_prev = None
        self._abs_diff = 0.0  # mean absolute tick-to-tick change of the force, per axis (N)
        self._n_diff = 0
        self._lp_noise = 0.0  # the smoothed force's noise per axis (N), once _MIN_NOISE_SAMPLES are in
        self._onset, self._off = self.onset_force, self.off_force
        self._quiet = 0.0
        self._since = 0.0  # s in the current state
        self._k = 0  # ticks of the current probe
        self._tries = 0  # probes of the current contact
        self._coast = 0  # ticks left of a probe whose contact ended before its verdict
        self._retrace = 0  # ticks left (the last one still) of a probe cut short and retraced
        self._axis = [0.0, 0.0, 0.0]
        self._push = [0.0, 0.0, 0.0]
        self._probe = [0.0, 0.0, 0.0]
        self._v = [0.0, 0.0, 0.0]
        self._R = [[0.0] * _N for _ in range(_N)]
        self._bf = [0.0] * _N
        self._bv = [0.0] * _N
        #: the latest verdicts: (time of the verdict in s since reset, answer in N s/m or None); the
        #: last :data:`MAX_ANSWERS`, so a long session under a steady force does not grow it
        self.answers: deque[tuple[float, float | None]] = deque(maxlen=MAX_ANSWERS)
        self._t = 0.0

    def set_motion(self, velocity) -> None:
        """The robot's measured velocity (m/s) of this tick, for the lock-in and the inner detector."""
        self._v = velocity
        if getattr(self.detector, "uses_motion", False):
            self.detector.set_motion(velocity)

    @property
    def probe_velocity(self) -> list[float]:
        """The probe's velocity for this tick's command (m/s; zero unless probing)."""
        return self._probe

    def _start_probe(self, strong: bool = False) -> None:
        """Begin a probe (``strong``: a strong onset with ``settle``, which waits and is fade-tested)."""
        self._waited = strong
        self._wait = self._n_settle if strong else 0
        self._peak = 0.0
        self._aim()
        self._R = [[0.0] * _N for _ in range(_N)]
        self._bf = [0.0] * _N
        self._bv = [0.0] * _N
        self._k = 0
        self._tries += 1
        self._steady = True
        self.state, self._since = _PROBING, 0.0

    def _aim(self) -> None:
        """The push's direction and the probe's axis, from the smoothed force of this tick."""
        n = math.sqrt(sum(a * a for a in self._f_lp))
        self._push = [a / n for a in self._f_lp]
        self._axis = probe_axis(self._f_lp)

    def _accumulate(self, f: list[float]) -> None:
        ax, pu, v = self._axis, self._push, self._v
        dt = self.detector.dt
        tau = self._k * dt
        ph = self._omega * tau
        r = (math.sin(ph), math.cos(ph), 1.0, tau, f[0] * pu[0] + f[1] * pu[1] + f[2] * pu[2])
        fa = f[0] * ax[0] + f[1] * ax[1] + f[2] * ax[2]
        va = v[0] * ax[0] + v[1] * ax[1] + v[2] * ax[2]
        R, bf, bv = self._R, self._bf, self._bv
        for i in range(_N):
            ri = r[i]
            row = R[i]
            for j in range(i, _N):
                row[j] += ri * r[j]
            bf[i] += ri * fa
            bv[i] += ri * va

    def _verdict(self) -> float | None:
        R = np.array(self._R)
        R = np.triu(R) + np.triu(R, 1).T
        return lock_in_answer(R, np.array(self._bf), np.array(self._bv), self._min_speed)

    def _go_home(self, retrace: bool) -> None:
        """End a probe without a verdict: the ticks that bring the tool back where the probe found
        it, run from this tick on (retracing the period so far when ``retrace`` and that is the
        shorter way, else running to the end of the period)."""
        km = self._k % self._n_period
        if retrace and km and 2 * km <= self._n_period:
            self._retrace = km + 1
        else:
            self._coast = (self._n_period - km) % self._n_period
            if not self._coast:
                self._probe = [0.0, 0.0, 0.0]

    def _back(self, dt: float) -> None:
        """One tick of a retraced probe: the velocity of tick ``_retrace - 1`` of its period, negated
        (zero on the last tick: home)."""
        r = self._retrace = self._retrace - 1
        if r > 0:
            s = -self.amplitude * math.sin(self._omega * r * dt)
            ax = self._axis
            self._probe = [s * ax[0], s * ax[1], s * ax[2]]
        else:
            self._probe = [0.0, 0.0, 0.0]

    def _command(self, dt: float) -> None:
        """The probe's velocity at tick ``_k`` (zero at every whole period: back where it started)."""
        s = self.amplitude * math.sin(self._omega * self._k * dt)
        ax = self._axis
        self._probe = [s * ax[0], s * ax[1], s * ax[2]]

    def _step_list(self, force: list[float]) -> float:
        det = self.detector
        h = det._step_list(force)
        if self.trust_answer and self.state == _ACCEPTED:
            h = getattr(det, "tank_h", h)  # a hand by its answer: the tank's h, not the inner gate's
        f = det._f
        f0, f1, f2 = f[0], f[1], f[2]
        dt = det.dt
        self._t += dt
        a = self._a_lp
        lp = self._f_lp
        l0 = lp[0] + a * (f0 - lp[0])  # unrolled 3-D low-pass (the hot path of every tick)
        l1 = lp[1] + a * (f1 - lp[1])
        l2 = lp[2] + a * (f2 - lp[2])
        self._f_lp = lp = [l0, l1, l2]
        mag = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
        if self.noise_onset is not None:
            fp = self._f_prev
            if fp is not None:
                d = (abs(f0 - fp[0]) + abs(f1 - fp[1]) + abs(f2 - fp[2])) / 3.0
                if d > 0.0:  # a sample that repeats exactly is a held one (zeroing, dropout), not noise
                    n = self._n_diff = self._n_diff + 1  # the plain mean until it has noise_time s of samples
                    w = self._a_noise
                    if 1.0 / n > w:
                        w = 1.0 / n
                    ad = self._abs_diff = self._abs_diff + w * (d - self._abs_diff)
                    if n >= _MIN_NOISE_SAMPLES:  # else one jump (an impact) would set it
                        ln = self._lp_noise = ad / _MEAN_ABS_DIFF * self._lp_noise_gain
                        self._onset = max(self.onset_force, self.noise_onset * ln)
                        self._off = max(self.off_force, self.noise_off * ln)
            self._f_prev = f
        self._quiet = self._quiet + dt if mag < self._off else 0.0
        self._since += dt
        strong = f0 * f0 + f1 * f1 + f2 * f2 > self.max_probe_force * self.max_probe_force
        waits = strong and self.settle is not None  # with settle a strong onset waits, never refused
        if strong and not waits:
            self._strong = True
        elif self._strong and self._quiet >= self.rearm:
            self._strong = False  # the strong contact is over
        state = self.state
        if state != _IDLE and self._quiet >= self.rearm and (state != _REJECTED or h <= self.rearm_h):
            # the contact is over; a rejected one only once the inner detector has let go of what it
            # put in (a tank's h outlasts the force: reopening on it would follow nobody)
            if state == _PROBING:  # no verdict; the motion runs to the end of its period (back home)
                self._go_home(retrace=False)
            state = self.state = _IDLE
            self._tries = 0
        elif self._tries and self._quiet >= self.rearm and state == _REJECTED:
            # the force has gone (absorbed as bias, or removed) while the tank still drains: the next
            # onset is a new contact and is probed (a person need not wait for the tank)
            self._tries = 0
        if state == _PROBING and self._strong:
            # cut short, rejected without a verdict: back home by the shorter way, retracing the
            # period so far (its velocities negated, in reverse) or running to its end
            self._go_home(retrace=True)
            self.answers.append((round(self._t, 6), None))
            state = self.state = _REJECTED
            self._since, self._assisted = 0.0, False
        elif state == _PROBING and self._waited and self._k < self._n_period:
            # a strong onset (settle): a force that fades below its peak's share in the wait or the
            # first period is a knock or a short shove, rejected without a verdict, home the shorter way
            if mag > self._peak:
                self._peak = mag
            elif mag < self.fade * self._peak:
                self._go_home(retrace=True)
                self.answers.append((round(self._t, 6), None))
                state = self.state = _REJECTED
                self._since, self._assisted = 0.0, False
                self._tries -= 1  # a knock's probe is no try: a hand that comes after it gets both
        if self._retrace:
            self._back(dt)
        elif self._coast:
            self._k += 1
            self._coast -= 1
            if self._coast:
                self._command(dt)
            else:  # the period is over: exactly still
                self._probe = [0.0, 0.0, 0.0]
        elif state == _IDLE and mag > self._onset and not self._strong:
            self._start_probe(waits)
        elif (state == _REJECTED and self._since >= self.retry and mag > self._onset
              and not self._exhausted and not self._strong):
            self._start_probe(waits)
        if self.state == _PROBING and self._wait:
            self._wait -= 1  # a strong onset waits still (settle); the push's direction is taken after
            if not self._wait:
                self._aim()
        elif self.state == _PROBING:
            early = None
            if (self._early and self._k >= self._n_period and self._k % self._n_early == 0
                    and self._k < self._n_window):
                early = self._verdict()  # a clear answer from the first period on ends the probe early
                if early is None or early < self.early_factor * self.threshold:
                    early = None
            if self._k < self._n_window and early is None:
                pu = self._push
                if lp[0] * pu[0] + lp[1] * pu[1] + lp[2] * pu[2] < self._off:
                    self._steady = False  # the smoothed force left its direction: no hand's steady push
                self._accumulate(f)
                self._k += 1
                self._command(dt)
            else:
                b = self._verdict() if early is None else early
                self.answers.append((round(self._t, 6), b))
                # a hand, and still there: a person who let go during the probe (an abrupt let-go)
                # leaves a tank full of their push, which an open gate would follow with nobody there
                now = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])  # this tick's, not the 50 ms lag's
                hand = b is not None and b >= self.threshold and now >= self.onset_force
                self.state = _ACCEPTED if hand else _REJECTED
                self._assisted = hand and self._steady
                self._gone = False
                self._since = 0.0
                self._go_home(retrace=False)  # an early verdict between whole periods: run to its end
                self._probe = [0.0, 0.0, 0.0]
        state = self.state
        target = 0.0 if (state == _REJECTED and self.veto) or (state == _PROBING and self.hold) else 1.0
        g = self.g
        gone = state == _ACCEPTED and (self._gone or mag < self._off)
        if gone and target > g:
            target = g  # let go: the gate opens no further (h_eff never rises with nobody there)
        if g != target:  # (g == target: the lag's step is zero, g stays as it is)
            g = g + (self._a_up if target > g else self._a_g) * (target - g)
            g = self.g = 0.0 if g < 0.0 else (1.0 if g > 1.0 else g)
        self._gone = gone
        hg = h * g
        if self._a_assist:
            if state == _ACCEPTED:
                if mag < self._off:
                    self._assisted = False  # let go: the assist ends until a probe accepts again
                aim = 1.0 if self._assisted else 0.0
                a = self.assist + self._a_assist * (aim - self.assist)
                self.assist = 0.0 if a < 0.0 else (1.0 if a > 1.0 else a)
            else:
                self.assist = 0.0
            if self.assist > hg:
                hg = self.assist
        self._h = hg
        return self._h

    @property
    def noise(self) -> float:
        """The estimated white noise of the smoothed force, per axis (N): the scale of the onset and
        release forces (``noise_onset``, ``noise_off``); 0 with them off."""
        return self._lp_noise

    @property
    def onset(self) -> float:
        """The onset force in use (N): ``onset_force``, or more on a noisy sensor."""
        return self._onset

    @property
    def probing(self) -> bool:
        return self.state == _PROBING

    @property
    def unanswered(self) -> bool:
        """Whether the current contact was rejected ``max_probes`` times: a load that does not answer,
        which is not probed again (the bias guard may absorb it) until the contact ends. Never
        without ``veto``: a verdict that closes nothing absorbs nothing either."""
        return self.veto and self._exhausted

    @property
    def _exhausted(self) -> bool:
        """The current contact was rejected ``max_probes`` times: it is not probed again until it ends."""
        return self.state == _REJECTED and self.max_probes is not None and self._tries >= self.max_probes

    def __repr__(self) -> str:
        return (f"ProbeGate({self.detector!r}, amplitude={self.amplitude}, frequency={self.frequency}, "
                f"window={self.window}, threshold={self.threshold}, max_probes={self.max_probes})")
