"""Motion-compliance control on the full wrench: the translational controller plus its rotational half.

One control tick (``wrench = "full"``), with the 6-D detector of
:mod:`lfd_ds.interaction.wrench_detector` inside the translational
:class:`~lfd_ds.interaction.controller.MotionComplianceController`::

    detector.set_torque(tau_e)                 the sample's moment first
    v_d = translation.step(x, f_e, x_r')       eqs. 1/12 as before; its detector sees [f_e; tau_e]
    h   = detector.h                           one h for both halves (eqs. 4-8, 6-D power)
    w_a = rotation_admittance(h tau_e)         eq. 3, rotational part of A.6: J = diag(1, 1, 0.5), D = 15
    w_t = orientation_ds(q)                    back to the nominal orientation (lfd_ds.ds.orientation)
    w_d = (1 - h) w_t + w_a                    eq. 1, norm-limited

The rotation always uses eq. 1: there is no rotational task to adapt to, so the reason the
proactive follower keeps the task velocity (eq. 12) does not apply, and with eq. 1 a detected
person turns the tool against ``(1 - h) = 2 %`` of the orientation DS instead of a rotational
spring. When h returns to 0 the orientation DS takes the tool back along its stable field. The
energy argument of Appendix A.3 carries over with the angular velocity and the rotational
admittance in place of the linear ones (the storage ``1/2 w^T J w + d theta^2 / 2``); the ``h'``
term of eq. 35 is bounded as it is for translation.

While the translational controller holds still on a guard (stopped, or zeroing the sensor) the
rotation holds too. The orientation is needed every tick: a non-finite one gives zero
orientation-DS velocity for that tick (counted in :attr:`faults` as ``orientation``).

References
----------
M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to human
guidance in physical human-robot interaction", Autonomous Robots 44, 1411-1429, 2020.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from lfd_ds.ds.orientation import OrientationDS, rotation_matrix
from lfd_ds.errors import ConfigError, DataError
from lfd_ds.interaction._tank import clamp_norm
from lfd_ds.interaction.admittance import Admittance
from lfd_ds.interaction.controller import MotionComplianceController
from lfd_ds.interaction.learned_wrench import LearnedWrenchDetector
from lfd_ds.interaction.wrench_detector import WrenchDetector

__all__ = ["WrenchComplianceController"]


class WrenchComplianceController:
    """A :class:`~lfd_ds.interaction.controller.MotionComplianceController` for the force and a
    gated rotational admittance with an orientation DS for the torque (module docstring).

    Parameters
    ----------
    translation : MotionComplianceController
        Its detector must be a :class:`~lfd_ds.interaction.wrench_detector.WrenchDetector` (one tank
        on the 6-D wrench) or a :class:`~lfd_ds.interaction.learned_wrench.LearnedWrenchDetector`
        (the learned gate on the force, a tank on the torque).
    rotation : Admittance
        The rotational admittance (3-D, kg m^2 and N m s/rad), same period.
    orientation : OrientationDS
        The rotational motion generator; a DS without a target takes the first measured
        orientation as its nominal one.
    max_angular_speed : float, optional
        Norm limit of the commanded angular velocity (rad/s).
    """

    def __init__(self, translation: MotionComplianceController, rotation: Admittance,
                 orientation: OrientationDS, max_angular_speed: float | None = None):
        if not isinstance(translation.detector, (WrenchDetector, LearnedWrenchDetector)):
            raise ConfigError(f"WrenchComplianceController: expected a translation controller with a "
                              f"WrenchDetector or a LearnedWrenchDetector, found "
                              f"{type(translation.detector).__name__}")
        if int(rotation.dim) != 3 or not math.isclose(rotation.dt, translation.dt, rel_tol=1e-12):
            raise ConfigError(f"rotation: expected a 3-D admittance at the control period "
                              f"{translation.dt} s, found dim {rotation.dim}, dt {rotation.dt} s")
        w_max = max_angular_speed
        if w_max is not None and not (math.isfinite(w_max) and w_max > 0):
            raise ConfigError(f"max_angular_speed: expected a positive speed (rad/s), found {w_max!r}")
        self._translation = translation
        self._detector: WrenchDetector | LearnedWrenchDetector = translation.detector
        self._rotation = rotation
        self._orientation = orientation
        self._max_w = None if max_angular_speed is None else float(max_angular_speed)
        self._rot_fast = rotation._step_list
        self._ds_fast = orientation.at_point
        self._nominal_given = orientation.target is not None
        self.reset()

    def reset(self) -> None:
        """Reset both halves (a DS without a given target forgets the nominal orientation)."""
        self._translation.reset()
        self._translation.set_sensor_rotation(None)
        self._rotation.reset()
        zero = [0.0, 0.0, 0.0]
        self._wt = self._wa = self._wd = zero
        self._orientation_faults = 0
        self._fresh = not self._nominal_given

    def step(self, x: npt.ArrayLike, wrench: npt.ArrayLike, x_dot_real: npt.ArrayLike | None = None,
             orientation: npt.ArrayLike | None = None) -> np.ndarray:
        """One control tick: the desired twist ``[x_d'; w_d]`` (m/s, rad/s), shape (6,).

        Parameters
        ----------
        x : array-like, shape (3,)
            TCP position (m).
        wrench : array-like, shape (6,)
            F/T estimate at the TCP: force (N) then moment (N m), base frame, raw.
        x_dot_real : array-like, shape (3,), optional
            Measured TCP velocity (m/s).
        orientation : array-like, shape (4,)
            Measured TCP orientation ``(x, y, z, w)``.
        """
        w = wrench.tolist() if isinstance(wrench, np.ndarray) else [float(a) for a in wrench]
        if len(w) != 6:
            raise DataError(f"wrench: expected shape (6,), found {len(w)} values")
        self._detector.set_torque(w[3:])
        q = None if orientation is None else [float(a) for a in orientation]
        valid = q is not None and len(q) == 4 and all(math.isfinite(a) for a in q) and any(q)
        if valid:        # the bias guard keeps the F/T offset in the sensor's (tool) frame
            self._translation.set_sensor_rotation(rotation_matrix(q))
        v = self._translation.step(x, w[:3], x_dot_real)
        zero = [0.0, 0.0, 0.0]
        if self._translation.holding:
            self._rotation.reset()
            self._wt = self._wa = self._wd = zero
            return np.concatenate([v, np.zeros(3)])
        h = self._detector.h
        wa = self._rot_fast(self._detector.torque_list, h, None, None, None)
        if not valid:
            self._orientation_faults += 1
            wt = zero
        else:
            if self._fresh:
                self._orientation.set_target(q)
                self._fresh = False
            wt = self._ds_fast(q)
        g = 1.0 - h
        wd = [g * wt[i] + wa[i] for i in range(3)]
        if not all(math.isfinite(a) for a in wd):
            wd = zero
        wd = clamp_norm(wd, self._max_w)
        self._wt, self._wa, self._wd = wt, wa, wd
        return np.concatenate([v, np.array(wd)])

    # -- read-only state ---------------------------------------------------------------
    @property
    def translation(self) -> MotionComplianceController:
        return self._translation

    @property
    def rotation(self) -> Admittance:
        return self._rotation

    @property
    def orientation_ds(self) -> OrientationDS:
        return self._orientation

    @property
    def h(self) -> float:
        return self._detector.h

    @property
    def energy(self) -> float:
        return self._detector.energy

    @property
    def task_velocity(self) -> np.ndarray:
        return self._translation.task_velocity

    @property
    def admittance_velocity(self) -> np.ndarray:
        return self._translation.admittance_velocity

    @property
    def desired_velocity(self) -> np.ndarray:
        return self._translation.desired_velocity

    @property
    def angular_task_velocity(self) -> np.ndarray:
        """``w_t`` of the last tick (rad/s), shape (3,)."""
        return np.array(self._wt)

    @property
    def angular_admittance_velocity(self) -> np.ndarray:
        """``w_a`` of the last tick (rad/s), shape (3,)."""
        return np.array(self._wa)

    @property
    def angular_desired_velocity(self) -> np.ndarray:
        """``w_d`` of the last tick (rad/s), shape (3,)."""
        return np.array(self._wd)

    @property
    def torque_used(self) -> np.ndarray:
        """The torque the detector and the rotational admittance got (N m), shape (3,)."""
        return self._detector.torque

    @property
    def force_used(self) -> np.ndarray:
        return self._translation.force_used

    @property
    def bias_estimate(self) -> np.ndarray | None:
        return self._translation.bias_estimate

    @property
    def stopped(self) -> bool:
        return self._translation.stopped

    @property
    def stop_reason(self) -> str | None:
        return self._translation.stop_reason

    @property
    def faults(self) -> dict[str, int]:
        """The translational controller's counts plus ``orientation`` (ticks without a usable one)."""
        return {**self._translation.faults, "orientation": self._orientation_faults}

    @property
    def dt(self) -> float:
        return self._translation.dt

    def __repr__(self) -> str:
        return (f"WrenchComplianceController(translation={self._translation!r}, rotation={self._rotation!r}, "
                f"orientation={self._orientation!r})")
