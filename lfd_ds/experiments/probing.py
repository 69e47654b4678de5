"""Probing: does the force answer the robot's motion? What separates a weak hand from a slow cable.

For its first second a slow wobble (a cable pulling at 0.2-0.5 Hz) and a weak person (5-8 N) look
alike to any detector that only *listens* to the wrench: both rise smoothly to a few newtons and
hold one direction. What tells them apart is causal: a hand is a feedback controller (it pushes to
make the tool move the way it wants), a cable is not. If the robot *moves a little* and watches the
force, a hand answers and a cable does not.

:func:`run_probe` does exactly that on a :class:`~lfd_ds.robots.point.PointRobot` with the real
actors (the :class:`~lfd_ds.actors.person.SimulatedPerson` and the disturbances of
:mod:`lfd_ds.actors.disturbances`) and a noisy force sensor. Once the measured force exceeds
``onset_force``, the robot superimposes a small sinusoidal velocity ``a sin(2 pi f t)`` along an axis
*orthogonal* to the force (a force-limited hand is saturated along its push, so its magnitude cannot
answer, but its direction does), for ``window`` seconds; then :func:`answer` regresses the force
along that axis on the probe velocity (with an offset and a linear trend) and reports
``b = -dF/dv`` in N s/m, the damping with which the force source resists the motion. A hand that
tracks a wanted velocity with gain ``K`` and saturates at ``F_max`` answers with about
``K F_max / |K v_wanted|``; a force that ignores the motion answers 0 (plus the sensor noise's share).

The probe's displacement is ``a / (2 pi f)`` (1.6 mm for the defaults): the price of asking. This is
an analysis of what would separate the two, reported by ``lfd-ds classifier probe``; the shipped
controllers do not probe (a probe is motion that neither a task nor a person asked for).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from lfd_ds.actors.disturbances import Shove, Wobble
from lfd_ds.actors.person import SimulatedPerson, person_params
from lfd_ds.errors import ConfigError
from lfd_ds.robots.point import PointRobot

__all__ = ["answer", "run_probe", "probe_cases", "probe_study", "ProbeResult", "PROBE"]

#: Probe velocity amplitude (m/s), frequency (Hz) and length (s); sensor noise (N per axis).
PROBE = {"amplitude": 0.03, "frequency": 3.0, "window": 1.0, "noise": 0.5, "onset_force": 2.0}
X0 = (0.1, -0.5, 0.18)


@dataclass(frozen=True)
class ProbeResult:
    """One probe: who pushed, how hard, and how the force answered (SI units)."""

    case: str
    hand: bool
    seed: int
    answer_Ns_per_m: float
    force_N: float
    probe_start_s: float
    displacement_mm: float

    def as_dict(self) -> dict:
        return asdict(self)


def answer(
    force_axis: np.ndarray, probe_velocity: np.ndarray, dt: float, force_along: np.ndarray | None = None
) -> float:
    """``-dF/dv`` (N s/m): least squares of the force along the probe axis on the probe velocity,
    an offset, a linear trend (the slow part of a wobble or of a ramp) and, if given, the force
    along the push (what an axis a few degrees off the push lets leak in)."""
    f = np.asarray(force_axis, dtype=float)
    v = np.asarray(probe_velocity, dtype=float)
    if f.shape != v.shape or f.ndim != 1 or f.size < 8:
        raise ConfigError(
            f"answer: expected two equal 1-D series of at least 8 samples, found {f.shape}, {v.shape}"
        )
    t = np.arange(f.size) * dt
    cols = [v, np.ones_like(v), t - t.mean()]
    if force_along is not None:
        cols.append(np.asarray(force_along, dtype=float))
    A = np.stack(cols, axis=1)
    coef, *_ = np.linalg.lstsq(A, f, rcond=None)
    return float(-coef[0])


def _axis(u: np.ndarray) -> np.ndarray:
    ref = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    a = np.cross(u, ref)
    return a / np.linalg.norm(a)


def run_probe(
    source: Callable,
    *,
    hand: bool,
    case: str = "",
    seed: int = 0,
    dt: float = 0.008,
    duration: float = 4.0,
    amplitude: float = PROBE["amplitude"],
    frequency: float = PROBE["frequency"],
    window: float = PROBE["window"],
    noise: float = PROBE["noise"],
    onset_force: float = PROBE["onset_force"],
) -> ProbeResult:
    """Probe one force source (``source(t, x, v) -> force``) from rest at :data:`X0`.

    The robot holds still until the measured force (low-passed over 50 ms) exceeds
    ``onset_force``, then probes for ``window`` seconds and holds still again.
    """
    if not (amplitude > 0 and frequency > 0 and window > 0 and noise >= 0):
        raise ConfigError(
            "run_probe: expected amplitude, frequency, window > 0 and noise >= 0, found "
            f"{amplitude!r}, {frequency!r}, {window!r}, {noise!r}"
        )
    rng = np.random.default_rng(seed)
    robot = PointRobot(X0, dt)
    obs = robot.reset()
    n = int(round(duration / dt))
    n_win = int(round(window / dt))
    a = -math.expm1(-dt / 0.05)
    f_lp = np.zeros(3)
    start, axis = None, None
    f_ax, f_al, v_pr = [], [], []
    cmd = np.zeros(3)
    for k in range(n):
        t = k * dt
        f = np.asarray(source(t, obs.ee_position, obs.ee_velocity), dtype=float) + rng.normal(0.0, noise, 3)
        f_lp += a * (f - f_lp)
        if start is None and np.linalg.norm(f_lp) > onset_force:
            start, push = k, f_lp / np.linalg.norm(f_lp)
            axis = _axis(push)
        if start is not None and k - start < n_win:
            f_ax.append(float(f @ axis))
            f_al.append(float(f @ push))
            v_pr.append(float(cmd @ axis))  # the velocity the robot had while this force was felt
            cmd = amplitude * math.sin(2.0 * math.pi * frequency * (k + 1 - start) * dt) * axis
        else:
            cmd = np.zeros(3)
        obs = robot.step(cmd)
        if start is not None and k - start >= n_win:
            break
    if start is None or len(f_ax) < n_win:
        return ProbeResult(case, hand, seed, 0.0, float(np.linalg.norm(f_lp)), math.nan, 0.0)
    return ProbeResult(
        case,
        hand,
        seed,
        round(answer(np.array(f_ax), np.array(v_pr), dt, np.array(f_al)), 3),
        round(float(np.linalg.norm(f_lp)), 3),
        round(start * dt, 3),
        round(1e3 * amplitude / (2.0 * math.pi * frequency), 3),
    )


def probe_cases(seed: int) -> dict[str, tuple[bool, Callable]]:
    """The sources probed: people of several profiles, and what must not count as guidance."""
    rng = np.random.default_rng(seed)
    goal = np.asarray(X0) + np.array([0.0, 0.3, 0.1])
    u = rng.normal(size=3)
    u /= np.linalg.norm(u)
    cases: dict[str, tuple[bool, Callable]] = {}
    for profile, fixed in (
        ("weak", {"max_force": 5.0}),
        ("weak", {"max_force": 8.0}),
        ("nominal", {}),
        ("hesitant", {}),
    ):
        name = f"person: {profile}" + (f" {fixed['max_force']:g} N" if fixed else "")
        p = SimulatedPerson(goal, 0.2, params=person_params(profile, rng, **fixed), release="goal")
        cases[name] = (True, p.update)
    for hz in (0.2, 0.3, 0.5, 1.0):
        w = Wobble(start=0.2, duration=8.0, amplitude=tuple(10.0 * u), frequency=hz)
        cases[f"wobble: 10 N at {hz:g} Hz"] = (False, w)
    sh = Shove(start=0.2, duration=0.4, peak=40.0, direction=tuple(u))
    cases["shove: 40 N for 400 ms"] = (False, sh)
    bias = 5.0 * u
    cases["offset: 5 N"] = (False, lambda t, x=None, v=None: bias)
    return cases


def probe_study(seeds: Sequence[int] = range(10), **probe) -> dict:
    """Every case of :func:`probe_cases` over ``seeds``: the answers, per case and per class, and
    the widest threshold that separates hands from the rest."""
    rows: list[ProbeResult] = []
    for s in seeds:
        for name, (hand, src) in probe_cases(int(s)).items():
            rows.append(run_probe(src, hand=hand, case=name, seed=int(s), **probe))
    per_case: dict[str, dict] = {}
    for r in rows:
        c = per_case.setdefault(r.case, {"hand": r.hand, "answers": []})
        c["answers"].append(r.answer_Ns_per_m)
    for c in per_case.values():
        a = np.asarray(c["answers"])
        c.update(
            min=round(float(a.min()), 2), median=round(float(np.median(a)), 2), max=round(float(a.max()), 2)
        )
    hands = [r.answer_Ns_per_m for r in rows if r.hand]
    others = [r.answer_Ns_per_m for r in rows if not r.hand]
    lo, hi = (min(hands) if hands else math.nan), (max(others) if others else math.nan)
    return {
        "probe": {**PROBE, **probe},
        "seeds": [int(s) for s in seeds],
        "per_case": per_case,
        "rows": [r.as_dict() for r in rows],
        "weakest_hand_answer": round(lo, 3),
        "strongest_other_answer": round(hi, 3),
        "separated": bool(lo > hi),
        "threshold_Ns_per_m": round((lo + hi) / 2.0, 3) if lo > hi else None,
        "displacement_mm": round(
            1e3
            * probe.get("amplitude", PROBE["amplitude"])
            / (2.0 * math.pi * probe.get("frequency", PROBE["frequency"])),
            3,
        ),
    }
