"""Pure update laws of the human-guidance detector (eqs. 4-8 of Khoramshahi & Billard 2020).

Every function here is pure and works on Python floats and lists of floats: the detector
runs at 1 kHz, and numpy calls on 3-element arrays cost about a microsecond each, so the
hot path stays in plain float arithmetic. :class:`~lfd_ds.interaction.detector.GuidanceDetector`
is the stateful shell that calls these functions in this order, once per sample k:

1. :func:`sanitize_force`: a non-finite sample, or one whose norm exceeds the sensor range,
   is a fault and becomes zero force (no trustworthy measurement, no guidance).
2. :func:`mass_damper_step`: explicit Euler step of the virtual admittance (eq. 5),
   ``v_k = v_{k-1} + dt M^-1 (-D v_{k-1} + F_k)``, with optional norm limits on the
   acceleration and the velocity (the authors' code).
3. :func:`dot`: input power ``P_i,k = v_k^T F_k`` (eq. 6).
4. :func:`tank_update`: one Euler step of eq. 7 with h held over the step, clamped to
   ``[0, max_fill * E_m]``.
5. :func:`interaction_ratio`: eq. 8.

References
----------
M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to
human guidance in physical human-robot interaction", Autonomous Robots 44, 2020.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = [
    "sanitize_force",
    "mass_damper_step",
    "dot",
    "clamp_norm",
    "tank_update",
    "interaction_ratio",
    "max_interaction_ratio",
]

_isfinite = math.isfinite


def sanitize_force(force: Sequence[float], max_force: float | None) -> tuple[list[float], bool]:
    """Return ``(force, is_fault)``; a fault sample is replaced by zero force.

    Parameters
    ----------
    force : sequence of float, length n
        One force sample (N).
    max_force : float or None
        Sensor range (N): a sample whose Euclidean norm exceeds it is a fault. ``None``
        accepts any finite sample.

    Returns
    -------
    force : list of float, length n
        The sample itself, or zeros if it is a fault.
    is_fault : bool
        True if any component is NaN or infinite, or the norm exceeds ``max_force``.
    """
    if len(force) == 3:  # the 1 kHz loop's common case: a finite in-range sample, in one test
        f0, f1, f2 = force
        s = f0 * f0 + f1 * f1 + f2 * f2   # NaN or inf if a component is not finite
        if _isfinite(s) and (max_force is None or s <= max_force * max_force):
            return [f0, f1, f2], False    # (an overflowing sum goes the general way)
    for f in force:
        if not _isfinite(f):
            return [0.0] * len(force), True
    if max_force is not None:
        s = 0.0
        for f in force:
            s += f * f
        # compare squares: no sqrt needed; s may overflow to inf for huge finite samples
        if s > max_force * max_force:
            return [0.0] * len(force), True
    return list(force), False


def clamp_norm(v: list[float], limit: float | None) -> list[float]:
    """Scale ``v`` down to Euclidean norm ``limit`` if it is longer (``None``: no limit).

    Robust to overflow of the squared norm: huge finite vectors are rescaled first.
    """
    if limit is None:
        return v
    if len(v) == 3:  # unrolled for the 1 kHz loop: the same sum, in the same order
        s = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    else:
        s = 0.0
        for a in v:
            s += a * a
    if s <= limit * limit:
        return v
    if s == math.inf:  # components finite but the squared norm overflowed
        big = max(abs(a) for a in v)
        v = [a / big for a in v]
        s = 0.0
        for a in v:
            s += a * a
    scale = limit / math.sqrt(s)
    return [a * scale for a in v]


def mass_damper_step(
    velocity: Sequence[float],
    force: Sequence[float],
    inv_mass: Sequence[float],
    damping: Sequence[float],
    dt: float,
    max_acceleration: float | None = None,
    max_velocity: float | None = None,
) -> list[float]:
    """One explicit Euler step of a diagonal mass-damper ``M v' = -D v + F``.

    This is the virtual admittance of eq. 5 (``F = F_e``) and the admittance of eq. 3
    (``F = h~ G H(x) F_e``, see :func:`~lfd_ds.interaction.admittance.admittance_step`).

    Parameters
    ----------
    velocity : sequence of float, length n
        Virtual velocity ``x~'_{k-1}`` (m/s).
    force : sequence of float, length n
        Sanitised external force ``F_e,k`` (N).
    inv_mass, damping : sequence of float, length n
        Diagonals of ``M^-1`` (1/kg) and ``D`` (N s/m).
    dt : float
        Sample period (s).
    max_acceleration, max_velocity : float or None
        Norm limits (m/s^2, m/s) applied to the acceleration before the step and to the
        velocity after it, as in the authors' code. ``None``: no limit (the paper).

    Returns
    -------
    velocity : list of float, length n
        ``x~'_k``. May be non-finite on overflow; the caller checks.
    """
    if len(velocity) == 3:
        return _mass_damper_step3(velocity, force, inv_mass, damping, dt, max_acceleration, max_velocity)
    return _mass_damper_step_n(velocity, force, inv_mass, damping, dt, max_acceleration, max_velocity)


def _mass_damper_step_n(velocity, force, inv_mass, damping, dt, max_acceleration, max_velocity
                        ) -> list[float]:
    """:func:`mass_damper_step` for any n."""
    acc = [(force[i] - damping[i] * velocity[i]) * inv_mass[i] for i in range(len(velocity))]
    if max_acceleration is not None:
        acc = clamp_norm(acc, max_acceleration)
    new = [velocity[i] + acc[i] * dt for i in range(len(velocity))]
    if max_velocity is not None:
        new = clamp_norm(new, max_velocity)
    return new


def _mass_damper_step3(velocity, force, inv_mass, damping, dt, max_acceleration, max_velocity
                       ) -> list[float]:
    """:func:`mass_damper_step` for n = 3, unrolled for the 1 kHz loop: the same operations in the
    same order, so the same floats bit for bit (tested on fuzzed inputs)."""
    v0, v1, v2 = velocity
    a0 = (force[0] - damping[0] * v0) * inv_mass[0]
    a1 = (force[1] - damping[1] * v1) * inv_mass[1]
    a2 = (force[2] - damping[2] * v2) * inv_mass[2]
    if max_acceleration is not None:
        s = a0 * a0 + a1 * a1 + a2 * a2
        if not s <= max_acceleration * max_acceleration:  # over the limit, or non-finite
            a0, a1, a2 = clamp_norm([a0, a1, a2], max_acceleration)
    new = [v0 + a0 * dt, v1 + a1 * dt, v2 + a2 * dt]
    if max_velocity is not None:
        return clamp_norm(new, max_velocity)
    return new


def dot(a: Sequence[float], b: Sequence[float]) -> float:
    """``a^T b`` for two equal-length float sequences (input power of eq. 6)."""
    s = 0.0
    for i in range(len(a)):
        s += a[i] * b[i]
    return s


def tank_update(
    energy: float,
    h_prev: float,
    input_power: float,
    prev_input_power: float,
    dissipation: float,
    dt: float,
    cap: float,
    lag_output_power: bool = False,
) -> float:
    """One explicit Euler step of the energy tank, eq. 7, clamped to ``[0, cap]``.

    Default (``lag_output_power=False``), h held over the step::

        E_k = E_{k-1} + (P_i,k - h_{k-1} P_i,k - (1 - h_{k-1}) P_d) dt

    Authors' code (``lag_output_power=True``): the output power uses the previous sample::

        E_k = E_{k-1} + (P_i,k - h_{k-1} P_i,k-1 - (1 - h_{k-1}) P_d) dt

    Parameters
    ----------
    energy : float
        ``E_{k-1}`` (J).
    h_prev : float
        ``h_{k-1}`` in [0, 1].
    input_power, prev_input_power : float
        ``P_i,k`` and ``P_i,k-1`` (W), finite.
    dissipation : float
        ``P_d`` (W).
    dt : float
        Sample period (s).
    cap : float
        Upper clamp ``max_fill * E_m`` (J).
    lag_output_power : bool
        Select the recursion (see above).

    Returns
    -------
    energy : float
        ``E_k`` in ``[0, cap]``. Finite inputs cannot give NaN: an overflow to +-inf is
        clamped.
    """
    p_out = h_prev * (prev_input_power if lag_output_power else input_power)
    e = energy + (input_power - p_out - (1.0 - h_prev) * dissipation) * dt
    if e < 0.0:
        return 0.0
    if e > cap:
        return cap
    return e


def interaction_ratio(energy: float, trigger: float, tank_size: float) -> float:
    """Human-interaction ratio h from the tank energy, eq. 8 (capped at 1).

    ``h = 0`` for ``E <= E_t``, ``(E - E_t) / (E_m - E_t)`` above, ``min(h, 1)``.
    """
    if energy <= trigger:
        return 0.0
    h = (energy - trigger) / (tank_size - trigger)
    return 1.0 if h > 1.0 else h


def max_interaction_ratio(tank_size: float, trigger: float, max_fill: float) -> float:
    """Largest h reachable with the tank capped at ``max_fill * E_m``.

    ``h_max = (max_fill E_m - E_t) / (E_m - E_t)``: 0.98 for E_m = 2, E_t = 1 (and for the
    robot's E_m = 4, E_t = 2) with ``max_fill = 0.99``.
    """
    return interaction_ratio(max_fill * tank_size, trigger, tank_size)
