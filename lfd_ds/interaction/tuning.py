"""Detection and release times of the guidance detector, and tuning from wanted behaviour.

Appendix A.1 of Khoramshahi & Billard (2020) as tools. Above the trigger, with
``P_o = h P_i`` and a constant input power, eq. 7 gives ``dh/dt = (1 - h)(P_i - P_d) / (E_m - E_t)``
(eq. 19), so

* detection (h from 0 to ``level``, empty tank): the energy ``E_t`` must first be stored, then
  ``ln(1 / (1 - level)) (E_m - E_t)`` more "budget" must be gathered at rate ``P_i - P_d``
  (eq. 21, :func:`predicted_detection_time`);
* release (``P_i = 0``): ``1 - h`` grows as ``exp(P_d t / (E_m - E_t))``, so h falls from
  ``h0`` to 0 in ``ln(1 / (1 - h0)) (E_m - E_t) / P_d`` (eq. 22, :func:`predicted_release_time`),
  and the tank then empties in ``E_t / P_d`` more.

For a step force ``F`` through the virtual admittance the input power is not constant but
``P_i(t) = F^2 / D (1 - exp(-t D / M))``; :func:`step_detection_time` integrates this exactly.
:func:`tune_detector` inverts these relations: tank parameters from a wanted detection time,
the guidance force to detect and the disturbance level to reject.

All times are continuous-time results; the discrete detector (Euler, ``dt``) agrees to
``O(dt)`` (see the tests).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from lfd_ds.errors import ConfigError
from lfd_ds.interaction import _tank
from lfd_ds.interaction.detector import GuidanceDetector

__all__ = [
    "predicted_detection_time",
    "predicted_release_time",
    "step_input_power",
    "step_detection_time",
    "tune_detector",
    "DetectorTuning",
]


def _check_tank(tank_size: float, trigger: float, dissipation: float) -> None:
    if not (math.isfinite(tank_size) and math.isfinite(trigger) and 0.0 <= trigger < tank_size):
        raise ConfigError(f"tank: expected 0 <= trigger < tank_size, found trigger={trigger!r}, "
                          f"tank_size={tank_size!r}")
    if not (math.isfinite(dissipation) and dissipation > 0):
        raise ConfigError(f"dissipation: expected a positive finite power (W), found {dissipation!r}")


def _check_level(level: float, allow_zero: bool = True) -> float:
    if not ((0.0 <= level if allow_zero else 0.0 < level) and level < 1.0):
        raise ConfigError(f"level: expected {'0 <=' if allow_zero else '0 <'} level < 1, found {level!r}")
    return math.log(1.0 / (1.0 - level))


def _reachable(level: float, tank_size: float, trigger: float, max_fill: float | None) -> bool:
    return max_fill is None or level <= _tank.max_interaction_ratio(tank_size, trigger, max_fill)


def predicted_detection_time(input_power: float, tank_size: float, trigger: float, dissipation: float,
                             *, level: float = 0.9, formula: str = "paper",
                             max_fill: float | None = 0.99) -> float:
    """Time for h to reach ``level`` from an empty tank under a constant input power (eq. 21).

    Parameters
    ----------
    input_power : float
        Constant ``P~_i`` (W).
    tank_size, trigger, dissipation : float
        ``E_m``, ``E_t`` (J) and ``P~_d`` (W).
    level : float, default 0.9
        Target h; 0 gives the time at which the energy reaches the trigger.
    formula : {"paper", "exact"}
        ``"paper"``: eq. 21, ``T_u = L (E_m - E_t) / (P_i - P_d) + E_t / P_i`` with
        ``L = ln(1 / (1 - level))`` (the paper prints L rounded to 2.32 for level 0.9;
        ln 10 = 2.303). Its second term neglects the dissipation below the trigger.
        ``"exact"``: the exact solution of eq. 7 for constant ``P_i``,
        ``T_u = (E_t + L (E_m - E_t)) / (P_i - P_d)``.
    max_fill : float or None, default 0.99
        Tank cap of the detector (fraction of ``E_m``); a level above the reachable
        ``h_max`` is never reached (``inf``). None: no cap.

    Returns
    -------
    float
        Seconds; ``inf`` if ``P_i <= P_d`` or ``level > h_max``.
    """
    _check_tank(tank_size, trigger, dissipation)
    L = _check_level(level)
    if input_power <= dissipation or not _reachable(level, tank_size, trigger, max_fill):
        return math.inf
    rise = L * (tank_size - trigger) / (input_power - dissipation)
    if formula == "paper":
        return rise + trigger / input_power
    if formula == "exact":
        return rise + trigger / (input_power - dissipation)
    raise ConfigError(f"formula: expected 'paper' or 'exact', found {formula!r}")


def predicted_release_time(tank_size: float, trigger: float, dissipation: float,
                           initial_ratio: float | None = 0.9, *, to_empty: bool = False,
                           max_fill: float = 0.99) -> float:
    """Time for h to fall to 0 once the input power stops (eq. 22, exact form).

    ``T_d = ln(1 / (1 - h0)) (E_m - E_t) / P_d``, plus ``E_t / P_d`` with ``to_empty`` (the
    time until the tank is empty, i.e. until a new detection starts from scratch). Eq. 22
    prints the factor for ``h0 = 0.9`` rounded to 2.32 (ln 10 = 2.303).

    Parameters
    ----------
    tank_size, trigger, dissipation : float
        ``E_m``, ``E_t`` (J), ``P~_d`` (W).
    initial_ratio : float or None, default 0.9
        h when the force stops. None: ``h_max = (max_fill E_m - E_t) / (E_m - E_t)``, where a
        sustained push leaves the capped tank (0.98 for the paper's parameters).
    to_empty : bool
        Add the time to drain the trigger energy ``E_t``.
    max_fill : float, default 0.99
        Tank cap, used when ``initial_ratio`` is None.

    Returns
    -------
    float
        Seconds (``inf`` for ``initial_ratio = 1``: an uncapped full tank never drains).
    """
    _check_tank(tank_size, trigger, dissipation)
    h0 = _tank.max_interaction_ratio(tank_size, trigger, max_fill) if initial_ratio is None \
        else float(initial_ratio)
    if not (0.0 <= h0 <= 1.0):
        raise ConfigError(f"initial_ratio: expected 0 <= h0 <= 1, found {initial_ratio!r}")
    if h0 == 1.0:
        return math.inf
    t = math.log(1.0 / (1.0 - h0)) * (tank_size - trigger) / dissipation
    return t + trigger / dissipation if to_empty else t


def step_input_power(force: float, mass: float, damping: float, t: float) -> float:
    """Input power ``P~_i(t)`` (W) of a constant force ``|F|`` applied at t = 0 to the virtual
    admittance at rest: ``F^2 / D (1 - exp(-t D / M))`` (``F^2 t / M`` for D = 0)."""
    if damping == 0:
        return force * force * t / mass
    return force * force / damping * -math.expm1(-t * damping / mass)


def _step_energy(force: float, mass: float, damping: float, t: float) -> float:
    """``int_0^t P_i``: ``F^2 / D (t - tau (1 - exp(-t / tau)))`` with ``tau = M / D``."""
    if damping == 0:
        return force * force * t * t / (2.0 * mass)
    tau = mass / damping
    return force * force / damping * (t + tau * math.expm1(-t / tau))


def _power_onset(force: float, mass: float, damping: float, dissipation: float) -> float:
    """Time at which the step input power first exceeds ``P_d`` (requires ``F^2 > P_d D``)."""
    if damping == 0:
        return dissipation * mass / (force * force)
    return -(mass / damping) * math.log1p(-dissipation * damping / (force * force))


def step_detection_time(force: float, mass: float, damping: float, tank_size: float, trigger: float,
                        dissipation: float, *, level: float = 0.9, max_fill: float | None = 0.99) -> float:
    """Exact (continuous-time) time for h to reach ``level`` under a step force.

    A constant force of norm ``|F|`` starts at t = 0 on the virtual admittance at rest (scalar
    or isotropic ``M``, ``D``) with an empty tank. The tank stays empty until ``P_i(t)``
    exceeds ``P_d`` at ``t0``; then h reaches ``level`` at the T that solves
    ``int_t0^T (P_i - P_d) dt = E_t + ln(1 / (1 - level)) (E_m - E_t)``.

    Parameters
    ----------
    force : float
        Force magnitude (N).
    mass, damping : float
        Virtual admittance ``M`` (kg) and ``D`` (N s/m).
    tank_size, trigger, dissipation : float
        ``E_m``, ``E_t`` (J), ``P~_d`` (W).
    level : float, default 0.9
        Target h; 0 gives the time at which the energy reaches the trigger.
    max_fill : float or None, default 0.99
        See :func:`predicted_detection_time`.

    Returns
    -------
    float
        Seconds; ``inf`` if the force is too small (``F^2 / D <= P_d``) or the level is
        unreachable.
    """
    _check_tank(tank_size, trigger, dissipation)
    L = _check_level(level)
    force = abs(float(force))
    if not (mass > 0 and damping >= 0):
        raise ConfigError(f"mass, damping: expected M > 0 and D >= 0, found {mass!r}, {damping!r}")
    if not _reachable(level, tank_size, trigger, max_fill):
        return math.inf
    if damping > 0 and force * force <= dissipation * damping:
        return math.inf
    if force == 0:
        return math.inf
    t0 = _power_onset(force, mass, damping, dissipation)
    budget = trigger + L * (tank_size - trigger)
    g0 = _step_energy(force, mass, damping, t0)

    def excess(t: float) -> float:
        return _step_energy(force, mass, damping, t) - g0 - dissipation * (t - t0) - budget

    hi = t0 + 1e-3
    while excess(hi) < 0:
        hi = t0 + 2.0 * (hi - t0)
    from scipy.optimize import brentq

    return float(brentq(excess, t0, hi, xtol=1e-12, rtol=1e-12))


@dataclass(frozen=True)
class DetectorTuning:
    """Detector parameters from :func:`tune_detector` and what they promise.

    Attributes
    ----------
    mass, damping, tank_size, trigger, dissipation, dt, max_fill : float
        Constructor arguments of :class:`~lfd_ds.interaction.detector.GuidanceDetector`.
    dim : int
        Force dimension.
    level : float
        The h counted as "detected".
    detection_time : float
        Predicted time (s) to reach ``level`` under a step of ``guidance_force``
        (:func:`step_detection_time`).
    release_time : float
        Predicted time (s) for h to fall from ``level`` to 0 (:func:`predicted_release_time`).
    rejected_force : float
        Any constant force with a norm below ``sqrt(P_d D)`` (N) never fills the tank.
    guidance_force, disturbance_force, noise_std : float
        The inputs of the tuning.
    """

    mass: float
    damping: float
    tank_size: float
    trigger: float
    dissipation: float
    dt: float
    max_fill: float
    dim: int
    level: float
    detection_time: float
    release_time: float
    rejected_force: float
    guidance_force: float
    disturbance_force: float
    noise_std: float

    def kwargs(self) -> dict:
        """Keyword arguments for :class:`~lfd_ds.interaction.detector.GuidanceDetector`."""
        return {k: getattr(self, k) for k in ("mass", "damping", "tank_size", "trigger", "dissipation",
                                              "dt", "max_fill", "dim")}

    def detector(self, **options):
        """A :class:`~lfd_ds.interaction.detector.GuidanceDetector` with these parameters."""

        return GuidanceDetector(**{**self.kwargs(), **options})

    def as_dict(self) -> dict:
        """All fields as a JSON-able dict."""
        return asdict(self)


def tune_detector(detection_time: float, guidance_force: float, disturbance_force: float = 0.0, *,
                  noise_std: float = 0.0, mass: float = 1.0, damping: float = 8.0, dt: float = 1e-3,
                  release_time: float | None = None, level: float = 0.9, margin: float = 2.0,
                  max_fill: float = 0.99, dim: int = 1) -> DetectorTuning:
    """Detector parameters from a wanted detection time and the disturbances to reject.

    1. Dissipation: ``P_d = margin * max(F_dist^2 / D, n dt sigma^2 / M)``. A constant force of
       norm F gives at most ``F^2 / D`` of input power, so every persistent force below
       ``F_dist`` (and, with ``margin > 1``, white noise of standard deviation ``sigma`` per
       axis, whose mean input power is ``n dt sigma^2 / M``) leaves the tank empty.
    2. Budget: a step of ``guidance_force`` must gather
       ``B = E_t + ln(1 / (1 - level)) (E_m - E_t)`` of excess energy by ``detection_time``
       (:func:`step_detection_time`, transient of the virtual admittance included).
    3. Split of B: from ``release_time`` if given (``E_m - E_t = T_d P_d / ln(1 / (1 - level))``,
       eq. 22), otherwise ``E_m = 2 E_t`` as in the paper's parameters.

    Parameters
    ----------
    detection_time : float
        Wanted time (s) from the onset of a ``guidance_force`` step to ``h >= level``.
    guidance_force : float
        Norm of the smallest persistent human force to detect (N).
    disturbance_force : float, default 0
        Norm of the largest persistent disturbance to reject (N).
    noise_std : float, default 0
        Standard deviation of white force noise per axis (N) to reject.
    mass, damping : float
        Virtual admittance ``M`` (kg), ``D`` (N s/m); defaults are the paper's Fig. 5 values.
    dt : float
        Sample period (s) of the detector.
    release_time : float, optional
        Wanted time (s) for h to fall from ``level`` to 0 after the force stops.
    level : float, default 0.9
    margin : float, default 2
        Safety factor (> 1) on the disturbance power.
    max_fill : float, default 0.99
        Tank cap of the detector.
    dim : int, default 1
        Force dimension n.

    Returns
    -------
    DetectorTuning

    Raises
    ------
    ConfigError
        If the wish cannot be met (no disturbance level given, a guidance force too close to
        the disturbance, a detection time too short for the virtual admittance, or a release
        time too long for the detection time).

    Examples
    --------
    >>> tuning = tune_detector(0.5, guidance_force=10.0, disturbance_force=4.0)
    >>> det = tuning.detector()
    """
    for name, value in (("detection_time", detection_time), ("guidance_force", guidance_force),
                        ("mass", mass), ("dt", dt)):
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(f"{name}: expected a positive finite number, found {value!r}")
    if not (math.isfinite(damping) and damping >= 0):
        raise ConfigError(f"damping: expected a non-negative finite number, found {damping!r}")
    if not (margin > 1):
        raise ConfigError(f"margin: expected > 1, found {margin!r}")
    L = _check_level(level, allow_zero=False)
    p_force = disturbance_force ** 2 / damping if damping > 0 and disturbance_force > 0 else 0.0
    if damping == 0 and disturbance_force > 0:
        raise ConfigError("damping: an undamped virtual admittance integrates any constant "
                          "disturbance without bound; expected damping > 0 with disturbance_force")
    p_noise = dim * dt * noise_std ** 2 / mass
    p_dist = max(p_force, p_noise)
    if p_dist <= 0:
        raise ConfigError("disturbance: expected disturbance_force > 0 or noise_std > 0 (the "
                          "dissipation is set from the disturbance to reject)")
    dissipation = margin * p_dist
    if damping > 0 and guidance_force ** 2 / damping <= dissipation:
        raise ConfigError(
            f"guidance_force: {guidance_force} N gives at most {guidance_force ** 2 / damping:.3g} W of "
            f"input power, which does not exceed the dissipation {dissipation:.3g} W needed to reject "
            f"the disturbance; expected a guidance force above {math.sqrt(dissipation * damping):.3g} N")
    t0 = _power_onset(guidance_force, mass, damping, dissipation)
    budget_at = _step_energy(guidance_force, mass, damping, detection_time) \
        - _step_energy(guidance_force, mass, damping, t0) - dissipation * (detection_time - t0)
    if detection_time <= t0 or budget_at <= 0:
        raise ConfigError(f"detection_time: {detection_time} s is too short; the virtual admittance "
                          f"needs {t0:.3g} s before its input power exceeds the dissipation")
    if release_time is None:
        trigger = budget_at / (1.0 + L)
        span = trigger
    else:
        if not (math.isfinite(release_time) and release_time > 0):
            raise ConfigError(f"release_time: expected a positive finite number, found {release_time!r}")
        span = release_time * dissipation / L
        trigger = budget_at - L * span
        if trigger < 0:
            raise ConfigError(f"release_time: {release_time} s needs more energy than a {detection_time} s "
                              f"detection can gather; expected at most "
                              f"{budget_at / dissipation:.3g} s")
    tank_size = trigger + span
    if not _reachable(level, tank_size, trigger, max_fill):
        need = (trigger + (1.0 + level) / 2.0 * span) / tank_size
        raise ConfigError(
            f"level: {level} exceeds h_max = {_tank.max_interaction_ratio(tank_size, trigger, max_fill):.3g} "
            f"of the tank capped at max_fill = {max_fill} (E_m - E_t = {span:.3g} J is only "
            f"{100 * span / tank_size:.2g}% of E_m = {tank_size:.3g} J); expected a longer release_time, a "
            f"larger dissipation (disturbance level) or max_fill >= {need:.6g}")
    return DetectorTuning(
        mass=float(mass), damping=float(damping), tank_size=tank_size, trigger=trigger,
        dissipation=dissipation, dt=float(dt), max_fill=float(max_fill), dim=int(dim), level=float(level),
        detection_time=step_detection_time(guidance_force, mass, damping, tank_size, trigger, dissipation,
                                           level=level, max_fill=max_fill),
        release_time=predicted_release_time(tank_size, trigger, dissipation, level),
        rejected_force=math.sqrt(dissipation * damping), guidance_force=float(guidance_force),
        disturbance_force=float(disturbance_force), noise_std=float(noise_std),
    )
