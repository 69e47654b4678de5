"""Tuning the guidance detector from recorded data (``lfd-ds tune``): the data-driven side of A.1.

:func:`~lfd_ds.interaction.tuning.tune_detector` chooses a tank from analytic worst cases (a step
force to detect, a disturbance level to reject). :func:`tune_from_logs` chooses it from recordings:
wrench logs of people guiding, and wrench logs of what must not count as guidance (bumps, cables,
vibration, a drifting sensor). For every candidate tank (trigger ``E_t``, size ``E_m = ratio E_t``,
dissipation ``P_d`` on a grid), the detector of Khoramshahi & Billard (2020, eqs. 4-8) is replayed
on every log, exactly as it would run at the control rate:

* the **delay** of a guidance log is the time from its onset (the first sample above
  ``onset_force``) to ``h >= 0.5``; a candidate meets the wanted delay when its worst guidance log
  does;
* the **margin** of a disturbance log is ``1 - max E / E_t``: 1 when the log puts no energy into the
  tank, 0 when it reaches the trigger (h would start to rise), negative beyond. A candidate's margin
  is its smallest one.

The chosen tank meets the wanted delay with the largest margin (ties: the shorter delay).

With a classifier (:class:`~lfd_ds.interaction.learned_detector.LearnedDetector`), the tank and the
gate are chosen together, on ``h_eff``: among the tanks whose own worst delay meets the wanted one
(the gate can only add delay), every gate threshold ``p_on`` and confirmation time is replayed; the
delay is to ``h_eff >= 0.5`` and the margin of a disturbance log is ``1 - max h_eff / 0.5`` (1: the
gate held the robot stiff, 0: a detection). The choice meets the wanted delay with the largest
margin again. A log that carries ``contact`` (who touched the tool) gives the onset of its first
contact; otherwise the onset is the first sample above ``onset_force``. The analytic prediction of the delay
(:func:`~lfd_ds.interaction.tuning.step_detection_time` for the weakest log's early force: the median
force over 0.3-1.0 s after its onset) is
printed beside the simulated one: the logs are what counts, the formula tells why.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from lfd_ds.errors import ConfigError, DataError
from lfd_ds.interaction.classifier import GuidanceClassifier
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.features import FEATURE_NAMES, GuidanceFeatures
from lfd_ds.interaction.learned_detector import TANK_FEATURES, replay_gate
from lfd_ds.interaction.tuning import step_detection_time

__all__ = ["tune_from_logs", "LogTuning", "replay"]

TRIGGERS = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0)
DISSIPATIONS = (0.5, 1.0, 1.5, 2.0, 2.5, 3.5, 5.0)
P_ONS = (0.5, 0.7, 0.9)
CONFIRM_TIMES = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)


@dataclass(frozen=True)
class LogTuning:
    """The result of :func:`tune_from_logs` (SI units)."""

    tank_size: float
    trigger: float
    dissipation: float
    met: bool
    wanted_delay_s: float
    delays_s: list
    worst_delay_s: float
    predicted_delay_s: float | None
    guidance_force_N: float
    margins: list
    margin: float
    candidates: int
    p_on: float | None = None
    confirm_time: float | None = None
    gated_tank: dict | None = None
    gated_met: bool | None = None
    gated_delays_s: list = field(default_factory=list)
    gated_margins: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return asdict(self)

    def detector_kwargs(self) -> dict:
        """``tank_size``, ``trigger``, ``dissipation`` for :class:`GuidanceDetector`."""
        return {"tank_size": self.tank_size, "trigger": self.trigger, "dissipation": self.dissipation}


def replay(detector, forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(h, E)`` of ``detector`` (reset first) over the force samples (T, 3)."""
    detector.reset()
    h = np.empty(len(forces))
    E = np.empty(len(forces))
    step = detector._step_list
    for k, f in enumerate(np.asarray(forces, dtype=float).tolist()):
        h[k] = step(f)
        E[k] = detector.energy
    return h, E


def _onset(forces: np.ndarray, onset_force: float) -> int:
    idx = np.flatnonzero(np.linalg.norm(forces, axis=1) > onset_force)
    return int(idx[0]) if idx.size else 0


def _delay(h: np.ndarray, start: int, dt: float) -> float:
    hit = np.flatnonzero(h[start:] >= 0.5)
    return math.inf if not hit.size else float(hit[0] * dt)


def tune_from_logs(
    guidance: Sequence[np.ndarray],
    disturbances: Sequence[np.ndarray],
    dt: float,
    *,
    delay: float,
    mass: float = 2.0,
    damping: float = 2.0,
    max_velocity: float | None = 2.0,
    max_acceleration: float | None = 10.0,
    max_force: float | None = 300.0,
    ratio: float = 2.0,
    triggers: Sequence[float] = TRIGGERS,
    dissipations: Sequence[float] = DISSIPATIONS,
    onset_force: float = 1.0,
    classifier: GuidanceClassifier | None = None,
    p_ons: Sequence[float] = P_ONS,
    confirm_times: Sequence[float] = CONFIRM_TIMES,
    contacts: Sequence[np.ndarray | None] | None = None,
    close_time: float = 0.0,
    leaky_confirm: bool = False,
) -> LogTuning:
    """Choose the tank (and the classifier's threshold) from recorded logs (module docstring).

    Parameters
    ----------
    guidance, disturbances : sequence of ndarray, shape (T, 3)
        Force samples at period ``dt`` (N).
    dt : float
        Control period (s).
    delay : float
        Wanted detection delay (s).
    mass, damping, max_velocity, max_acceleration, max_force
        The detector's virtual admittance and limits (kept).
    ratio : float
        ``E_m / E_t`` of the candidates (the paper's robot uses 2).
    triggers, dissipations : sequence of float
        The grid of ``E_t`` (J) and ``P_d`` (W).
    classifier : GuidanceClassifier, optional
        Also choose the gated tank, its ``p_on`` (``p_off = p_on - 0.2``) and confirmation time.
    p_ons, confirm_times : sequence of float
        The gate's grid.
    contacts : sequence of (ndarray or None), optional
        Per guidance log, who touched the tool (the onset is its first contact).
    close_time : float, default 0
        The gate's close time (s), kept fixed while the grid is searched.
    leaky_confirm : bool, default False
        Whether the gate's confirmation counts up and down (``LearnedDetector``'s
        ``leaky_confirm``), kept fixed while the grid is searched.
    """
    if not guidance:
        raise DataError("tune: expected at least one guidance log, found none")
    if not (math.isfinite(delay) and delay > 0):
        raise ConfigError(f"delay: expected a positive time (s), found {delay!r}")
    if not ratio > 1.0:
        raise ConfigError(f"ratio: expected E_m / E_t > 1, found {ratio!r}")
    G = [np.asarray(g, dtype=float) for g in guidance]
    D = [np.asarray(d, dtype=float) for d in disturbances]
    if contacts is not None and len(contacts) != len(G):
        raise DataError(
            f"tune: expected one contact label per guidance log ({len(G)}), found {len(contacts)}"
        )
    starts = [
        _onset(g, onset_force)
        if contacts is None or contacts[i] is None or not np.any(contacts[i])
        else int(np.argmax(np.asarray(contacts[i], dtype=bool)))
        for i, g in enumerate(G)
    ]
    early = [
        np.linalg.norm(g[s + int(0.3 / dt) : s + int(1.0 / dt)], axis=1)
        for g, s in zip(G, starts, strict=True)
    ]
    levels = [float(np.median(e)) for e in early if e.size]
    f_med = min(levels) if levels else 0.0
    limits = {"max_velocity": max_velocity, "max_acceleration": max_acceleration, "max_force": max_force}
    best = None
    n = 0
    triggers_all, dissipations_all, worst_all = [], [], []
    for et in triggers:
        for pd in dissipations:
            n += 1
            det = GuidanceDetector(mass, damping, ratio * et, et, pd, dt, dim=3, **limits)
            delays = [_delay(replay(det, g)[0], s, dt) for g, s in zip(G, starts, strict=True)]
            margins = [1.0 - float(replay(det, d)[1].max()) / et for d in D] or [1.0]
            worst, margin = max(delays), min(margins)
            triggers_all.append(et)
            dissipations_all.append(pd)
            worst_all.append(worst)
            key = (worst <= delay, margin, -worst)
            if best is None or key > best[0]:
                best = (key, et, pd, delays, margins)
    (_, et, pd, delays, margins) = best
    try:
        pred = step_detection_time(f_med, mass, damping, ratio * et, et, pd, level=0.5) if f_med > 0 else None
    except ConfigError:
        pred = None
    out = LogTuning(
        tank_size=ratio * et,
        trigger=et,
        dissipation=pd,
        met=max(delays) <= delay,
        wanted_delay_s=delay,
        delays_s=[_round(d) for d in delays],
        worst_delay_s=_round(max(delays)),
        predicted_delay_s=_round(pred) if pred is not None else None,
        guidance_force_N=round(f_med, 3),
        margins=[round(m, 4) for m in margins],
        margin=round(min(margins), 4),
        candidates=n,
    )
    if classifier is None:
        return out
    return _tune_gate(
        out,
        classifier,
        G,
        D,
        starts,
        dt,
        delay,
        [(t, d) for t, d, w in zip(triggers_all, dissipations_all, worst_all, strict=True) if w <= delay]
        or [(et, pd)],
        dict(mass=mass, damping=damping, **limits),
        ratio,
        p_ons,
        confirm_times,
        close_time,
        leaky_confirm,
    )


def _classifier_inputs(
    classifier: GuidanceClassifier, forces: np.ndarray, dt: float, tank: GuidanceDetector
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``p``, the support test and the quiet time of every sample (the robot at rest)."""
    feats = GuidanceFeatures(dt, 3)
    tank.reset()
    zero = [0.0, 0.0, 0.0]
    X = np.empty((len(forces), len(FEATURE_NAMES)))
    quiet = np.empty(len(forces))
    for k, f in enumerate(np.asarray(forces, dtype=float).tolist()):
        h = tank._step_list(f)
        X[k] = feats.update(tank._f, zero, h, tank.energy, tank.input_power)
        quiet[k] = feats.quiet
    return classifier.predict_proba(X)[:, 1], classifier.in_support(X), quiet


def _tune_gate(
    out: LogTuning,
    classifier: GuidanceClassifier,
    G,
    D,
    starts,
    dt,
    delay,
    tanks,
    admittance,
    ratio,
    p_ons,
    confirm_times,
    close_time,
    leaky_confirm=False,
) -> LogTuning:
    used = set(classifier._columns_names())
    if used & set(TANK_FEATURES):
        raise ConfigError(
            f"tune: the classifier uses the tank's own features {sorted(used & set(TANK_FEATURES))}; "
            "it cannot be re-tuned with another tank (train it without them)"
        )

    def tank(et, pd):
        return GuidanceDetector(tank_size=ratio * et, trigger=et, dissipation=pd, dt=dt, dim=3, **admittance)

    et0, pd0 = tanks[0]
    inputs_g = [_classifier_inputs(classifier, g, dt, tank(et0, pd0)) for g in G]
    inputs_d = [_classifier_inputs(classifier, d, dt, tank(et0, pd0)) for d in D]
    best = None
    for et, pd in tanks:
        hg = [replay(tank(et, pd), g)[0] for g in G]
        hd = [replay(tank(et, pd), d)[0] for d in D]
        for p_on in p_ons:
            for c in confirm_times:
                gate = {
                    "p_on": p_on,
                    "p_off": max(0.0, p_on - 0.2),
                    "rise_time": 0.1,
                    "fall_time": 0.1,
                    "confirm_time": c,
                    "close_time": close_time,
                    "leaky_confirm": leaky_confirm,
                }
                gd = [
                    _delay(replay_gate(h, *inp, dt, **gate), s, dt)
                    for h, inp, s in zip(hg, inputs_g, starts, strict=True)
                ]
                if max(gd) > delay and best is not None and best[0][0]:
                    continue  # cannot beat a candidate that meets the delay
                gm = [
                    1.0 - float(replay_gate(h, *inp, dt, **gate).max()) / 0.5
                    for h, inp in zip(hd, inputs_d, strict=True)
                ] or [1.0]
                # ties (the margin saturates at 1 once no log gets through): the most cautious gate
                # that still meets the wanted delay, which spends the delay budget on rejection
                key = (max(gd) <= delay, min(gm), max(gd) if max(gd) <= delay else -max(gd))
                if best is None or key > best[0]:
                    best = (key, et, pd, p_on, c, gd, gm)
    _, et, pd, p_on, c, gd, gm = best
    return LogTuning(
        **{
            **out.as_dict(),
            "p_on": p_on,
            "confirm_time": c,
            "gated_tank": {"tank_size": ratio * et, "trigger": et, "dissipation": pd},
            "gated_met": max(gd) <= delay,
            "gated_delays_s": [_round(d) for d in gd],
            "gated_margins": [round(m, 4) for m in gm],
        }
    )


def _round(v: float) -> float:
    return v if not math.isfinite(v) else round(float(v), 4)
