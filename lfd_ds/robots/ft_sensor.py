"""Wrist force/torque sensing: from PyBullet's joint F/T reading to the external wrench at the TCP.

PyBullet's ``enableJointForceTorqueSensor`` on the fixed joint between the flange and the tool
reports the wrench **exerted by the parent (wrist 3) on the child (the tool)**, expressed in the
child's **centre-of-mass frame** and taken **about the centre of mass** (identified on a model with
rotated and offset frames; see ``tests/test_ft_sensor.py``). Newton-Euler for the tool then gives
the external (hand) wrench; the pure functions below do that, and :class:`FTSensorModel` adds the
imperfections of a real sensor chain as in the authors' UR5 setup (Khoramshahi & Billard 2020,
Sec. 6 and App. A.6, with the Robotiq FT 300): bias, noise, a per-axis dead-zone of 5 N / 0.5 N m
and a first-order low-pass.

Frames: ``R_c`` (3, 3) rotates CoM-frame vectors into the base frame; every returned vector is in
the base frame. Units: N, N m, m, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lfd_ds.errors import ConfigError
from lfd_ds.robots.kinematics import cross3 as _cross

__all__ = [
    "GRAVITY",
    "external_wrench",
    "period_wrench",
    "deadzone",
    "lowpass_weight",
    "FTSensorModel",
    "SensorChain",
]

#: Gravity in the base frame (m/s^2); the UR5 base is mounted upright.
GRAVITY = np.array([0.0, 0.0, -9.81])


def external_wrench(parent_force: np.ndarray, parent_moment: np.ndarray, mass: float,
                    inertia: np.ndarray, com_to_tcp: np.ndarray, acceleration: np.ndarray,
                    angular_velocity: np.ndarray, angular_acceleration: np.ndarray,
                    gravity: np.ndarray = GRAVITY) -> np.ndarray:
    """External wrench on the tool at the TCP from the sensed parent-on-child wrench.

    Newton-Euler for the tool (mass ``m``, inertia ``I`` about its CoM ``c``), with the
    external force ``F`` acting at the TCP and an external moment ``M`` (about the TCP):

    .. math::
        m a_c = m g + F_p + F, \\qquad
        I \\dot\\omega + \\omega \\times I \\omega = M_p + r \\times F + M

    so ``F = m (a_c - g) - F_p`` and ``M = I w' + w x I w - M_p - r x F`` with ``r`` from the
    CoM to the TCP. With zero acceleration this is pure gravity compensation.

    Parameters
    ----------
    parent_force, parent_moment : ndarray, shape (3,)
        Wrench of the parent on the tool, base frame, moment about the tool CoM (N, N m);
        ``R_c @ reading[:3]`` and ``R_c @ reading[3:]`` of PyBullet's joint sensor.
    mass : float
        Tool mass (kg).
    inertia : ndarray, shape (3, 3)
        Tool inertia about its CoM in the base frame (kg m^2).
    com_to_tcp : ndarray, shape (3,)
        Vector from the tool CoM to the TCP, base frame (m).
    acceleration : ndarray, shape (3,)
        Acceleration of the tool CoM (m/s^2).
    angular_velocity, angular_acceleration : ndarray, shape (3,)
        Of the tool (rad/s, rad/s^2).
    gravity : ndarray, shape (3,)

    Returns
    -------
    wrench : ndarray, shape (6,)
        External force (N) and moment about the TCP (N m), base frame.
    """
    force = mass * (acceleration - gravity) - parent_force
    moment = (inertia @ angular_acceleration + _cross(angular_velocity, inertia @ angular_velocity)
              - parent_moment - _cross(com_to_tcp, force))
    return np.concatenate([force, moment])


def period_wrench(reading: np.ndarray, R_com_mid: np.ndarray, R_com_end: np.ndarray, mass: float,
                  inertia_local: np.ndarray, com_to_tcp: np.ndarray, v_com_start: np.ndarray,
                  v_com_end: np.ndarray, w_start: np.ndarray, w_end: np.ndarray, period: float,
                  gravity: np.ndarray = GRAVITY) -> np.ndarray:
    """External wrench at the TCP averaged over one control period, from the mean joint reading.

    The mean CoM acceleration over the period is its velocity change divided by the period,
    which is exact for PyBullet's semi-implicit integration; the mean reading is rotated into
    the base frame with the mid-period orientation (exact to second order in the rotation over
    the period).

    Parameters
    ----------
    reading : ndarray, shape (6,)
        Mean over the period of PyBullet's F/T joint reading: parent-on-tool force and moment
        about the CoM, in the tool's CoM frame.
    R_com_mid, R_com_end : ndarray, shape (3, 3)
        CoM frame in the base frame at mid-period and at the end.
    mass : float
    inertia_local : ndarray, shape (3, 3)
        Inertia about the CoM in the CoM frame.
    com_to_tcp : ndarray, shape (3,)
        Base frame, at the end of the period.
    v_com_start, v_com_end, w_start, w_end : ndarray, shape (3,)
        CoM velocity and angular velocity at the period's start and end.
    period : float
        s.

    Returns
    -------
    wrench : ndarray, shape (6,)
    """
    inv = 1.0 / period
    inertia = R_com_end @ inertia_local @ R_com_end.T
    return external_wrench(R_com_mid @ reading[:3], R_com_mid @ reading[3:], mass, inertia, com_to_tcp,
                           (v_com_end - v_com_start) * inv, w_end, (w_end - w_start) * inv, gravity)


def deadzone(wrench: np.ndarray, force_threshold: float, torque_threshold: float) -> np.ndarray:
    """Per-axis hard dead-zone: components below the threshold become 0, others pass unchanged.

    This is the rule of the authors' UR5 admittance controller (zeroing, not shrinkage),
    applied there per sensor axis with 5 N and 0.5 N m.

    Parameters
    ----------
    wrench : ndarray, shape (6,)
    force_threshold, torque_threshold : float
        N and N m; 0 disables.
    """
    out = wrench.copy()
    out[:3][np.abs(out[:3]) < force_threshold] = 0.0
    out[3:][np.abs(out[3:]) < torque_threshold] = 0.0
    return out


def lowpass_weight(time_constant: float, dt: float) -> float:
    """Weight ``beta`` of the new sample in ``y <- (1 - beta) y + beta u`` for a time constant.

    ``beta = 1 - exp(-dt / tau)``; ``tau = 0`` gives 1 (no filtering).
    """
    if time_constant <= 0:
        return 1.0
    return 1.0 - math.exp(-dt / time_constant)


@dataclass(frozen=True)
class FTSensorModel:
    """Imperfections of the wrist F/T sensor chain (all off by default: an ideal sensor).

    Applied in this order to each control-period sample: bias and white noise on the raw
    reading (sensor frame), compensation to the external wrench, the per-axis dead-zone in the
    sensor frame, rotation to the base frame, then the first-order low-pass.

    Parameters
    ----------
    force_noise, torque_noise : float
        Standard deviation of white noise per axis and sample (N, N m).
    force_bias, torque_bias : float
        Standard deviation of a constant per-axis offset drawn at every reset (N, N m), as left
        by an imperfect zeroing.
    force_deadzone, torque_deadzone : float
        Per-axis dead-zone thresholds (N, N m).
    lowpass_time_constant : float
        Time constant of the first-order low-pass (s); 0 disables it.
    """

    force_noise: float = 0.0
    torque_noise: float = 0.0
    force_bias: float = 0.0
    torque_bias: float = 0.0
    force_deadzone: float = 0.0
    torque_deadzone: float = 0.0
    lowpass_time_constant: float = 0.0

    def __post_init__(self):
        for name in ("force_noise", "torque_noise", "force_bias", "torque_bias", "force_deadzone",
                     "torque_deadzone", "lowpass_time_constant"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"FTSensorModel.{name}: expected a finite number >= 0, found {v!r}")

    @classmethod
    def ideal(cls) -> FTSensorModel:
        """No noise, bias, dead-zone or filter."""
        return cls()

    @classmethod
    def authors(cls) -> FTSensorModel:
        """The chain of the authors' UR5 + FT 300 setup.

        Dead-zone 5 N / 0.5 N m and a low-pass with weight 0.1 per sample at the FT 300's
        100 Hz stream (time constant 0.01 / -ln(0.9) = 95 ms), from their admittance controller;
        white noise of 0.1 N / 0.005 N m per sample and no bias (the sensor is zeroed at start-up)
        are our assumptions for a strain-gauge sensor of this class.
        """
        return cls(force_noise=0.1, torque_noise=0.005, force_deadzone=5.0, torque_deadzone=0.5,
                   lowpass_time_constant=0.01 / -math.log(0.9))

    @property
    def is_ideal(self) -> bool:
        return self == FTSensorModel()


@dataclass
class SensorChain:
    """Stateful shell around :class:`FTSensorModel`: holds the RNG, bias and filter state.

    Parameters
    ----------
    model : FTSensorModel
    dt : float
        Sample period (s), the control period.
    rng : numpy.random.Generator
    """

    model: FTSensorModel
    dt: float
    rng: np.random.Generator
    bias: np.ndarray = field(default_factory=lambda: np.zeros(6))
    _state: np.ndarray | None = None

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Draw a new bias and clear the filter."""
        if rng is not None:
            self.rng = rng
        m = self.model
        scale = np.array([m.force_bias] * 3 + [m.torque_bias] * 3)
        self.bias = self.rng.standard_normal(6) * scale if np.any(scale > 0) else np.zeros(6)
        self._state = None

    def corrupt(self, reading: np.ndarray) -> np.ndarray:
        """Raw sensor-frame reading (6,) plus bias and noise."""
        m = self.model
        out = reading + self.bias
        if m.force_noise > 0 or m.torque_noise > 0:
            out = out + self.rng.standard_normal(6) * np.array([m.force_noise] * 3 + [m.torque_noise] * 3)
        return out

    def finish(self, wrench_base: np.ndarray, R_sensor: np.ndarray) -> np.ndarray:
        """Dead-zone (sensor frame) and low-pass of a compensated base-frame wrench (6,)."""
        m = self.model
        w = wrench_base
        if m.force_deadzone > 0 or m.torque_deadzone > 0:
            local = np.concatenate([R_sensor.T @ w[:3], R_sensor.T @ w[3:]])
            local = deadzone(local, m.force_deadzone, m.torque_deadzone)
            w = np.concatenate([R_sensor @ local[:3], R_sensor @ local[3:]])
        if m.lowpass_time_constant > 0:
            beta = lowpass_weight(m.lowpass_time_constant, self.dt)
            self._state = w.copy() if self._state is None else (1 - beta) * self._state + beta * w
            w = self._state.copy()
        return w
