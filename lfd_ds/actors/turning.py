"""A simulated person who also turns the tool: the hand applies a moment as well as a force.

:class:`TurningPerson` is a :class:`~lfd_ds.actors.person.SimulatedPerson` (the same state machine,
force law, contact envelope and let-go rules) that also wants the tool at an orientation: the one
it had at the first contact, turned by ``turn`` (a rotation vector, base frame). Its moment is the
rotational copy of the force law,

.. math:: \\tau = e(t)\\, \\mathrm{lowpass}_{\\tau_f}
    \\big(\\mathrm{sat}_{\\tau_{max}}(K_r(\\omega_h - \\omega))\\big), \\qquad
    \\omega_h = \\mathrm{sat}_{\\omega_{pref}}\\big(k_r \\log(q_g \\otimes q^{-1})\\big),

with the same envelope ``e(t)`` and hand lag as the force. The tool is "on the goal" only when the
position is within ``goal_radius`` and the orientation within ``tolerance_deg``; a robot that keeps
the orientation held (``wrench = "force"``) therefore never lets the person finish the turn, and
the person gives up after ``give_up_after``. The numbers (6 N m, 20 N m s/rad, 0.5 rad/s) are ours:
a hand twisting a tool by its handle.

The person perceives the true orientation and angular velocity of the tool, at the control rate;
the robot's controller feels the moment through the wrist F/T sensor only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
import numpy.typing as npt

from lfd_ds._vec3 import clamp3, point3
from lfd_ds.actors.person import SimulatedPerson
from lfd_ds.ds.orientation import rotation_angle, rotation_vector
from lfd_ds.errors import ConfigError
from lfd_ds.robots.kinematics import integrate_quaternion

__all__ = ["TurnParams", "TurningPerson"]


@dataclass(frozen=True)
class TurnParams:
    """How a hand twists the tool (SI units).

    Attributes
    ----------
    max_torque : float
        Saturation of the hand's moment (N m).
    gain : float
        Angular-velocity tracking gain ``K_r`` (N m s/rad).
    preferred_speed : float
        ``omega_pref`` (rad/s).
    approach_gain : float
        ``k_r`` (1/s).
    tolerance_deg : float
        The orientation is reached within this angle (degrees).
    """

    max_torque: float = 6.0
    gain: float = 20.0
    preferred_speed: float = 0.5
    approach_gain: float = 3.0
    tolerance_deg: float = 3.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"TurnParams.{f.name}: expected a positive finite number, found {v!r}")


class TurningPerson(SimulatedPerson):
    """A person guiding the tool to ``goal`` and turning it by ``turn`` (see the module docstring).

    Parameters
    ----------
    goal, start_time, via, impatient, params, release
        As for :class:`~lfd_ds.actors.person.SimulatedPerson`.
    turn : array-like, shape (3,)
        Rotation vector (rad, base frame) from the orientation at the first contact to the wanted one.
    turn_params : TurnParams, optional

    Attributes
    ----------
    torque : list of 3 floats
        The moment (N m, base frame) the hand applies about the TCP until the next call.
    orientation_goal : ndarray, shape (4,) or None
        The wanted orientation ``(x, y, z, w)``, set at the first contact.
    """

    def __init__(self, goal: npt.ArrayLike, start_time: float, *, turn: npt.ArrayLike,
                 turn_params: TurnParams | None = None, via: Sequence[npt.ArrayLike] = (),
                 impatient: bool = False, params=None, release: str | float = "recognised"):
        rv = point3("turn", turn)
        if not 0.0 < math.hypot(*rv) < math.pi:
            raise ConfigError(f"turn: expected a rotation vector with an angle in (0, pi) rad, "
                              f"found {list(rv)}")
        self.turn = rv
        self.turn_params = TurnParams() if turn_params is None else turn_params
        if not isinstance(self.turn_params, TurnParams):
            raise ConfigError(f"turn_params: expected TurnParams, found {type(turn_params).__name__}")
        super().__init__(goal, start_time, via=via, impatient=impatient, params=params, release=release)

    def reset(self) -> None:
        super().reset()
        self.torque = [0.0, 0.0, 0.0]
        self._filtered_torque = [0.0, 0.0, 0.0]
        self.orientation_goal: np.ndarray | None = None
        self._q: list[float] | None = None

    def orientation_error(self, orientation: Sequence[float]) -> float:
        """Angle (rad) from ``orientation`` to the wanted one (nan before the first contact)."""
        if self.orientation_goal is None:
            return math.nan
        return rotation_angle(self.orientation_goal, orientation)

    def _on_goal(self, x) -> bool:
        q = self._q
        return (super()._on_goal(x) and q is not None and self.orientation_goal is not None
                and math.degrees(rotation_angle(self.orientation_goal, q)) < self.turn_params.tolerance_deg)

    def update(self, t: float, x: Sequence[float], v: Sequence[float],
               orientation: Sequence[float] | None = None,
               angular_velocity: Sequence[float] | None = None) -> list[float]:
        """Perceive the tool and return the hand force; the moment is in :attr:`torque`.

        Parameters
        ----------
        t, x, v
            As for :meth:`SimulatedPerson.update`.
        orientation : sequence of 4 floats
            True TCP orientation ``(x, y, z, w)``.
        angular_velocity : sequence of 3 floats, optional
            True TCP angular velocity (rad/s, base frame); zero if not given.
        """
        if orientation is None:
            raise ConfigError("TurningPerson.update: expected the tool's orientation, found none")
        t_prev = self._t_prev
        self._q = [float(a) for a in orientation]
        force = super().update(t, x, v)
        if self.first_contact is not None and self.orientation_goal is None:
            self.orientation_goal = integrate_quaternion(self._q, self.turn)
        if not self.in_contact or self.orientation_goal is None:
            self._filtered_torque = [0.0, 0.0, 0.0]
            self.torque = [0.0, 0.0, 0.0]
            return force
        tp = self.turn_params
        w = [0.0, 0.0, 0.0] if angular_velocity is None else [float(a) for a in angular_velocity]
        e = rotation_vector(self.orientation_goal, self._q)
        wh = clamp3([tp.approach_gain * a for a in e], tp.preferred_speed)
        cmd = clamp3([tp.gain * (wh[i] - w[i]) for i in range(3)], tp.max_torque)
        dt = 0.0 if t_prev is None else max(0.0, t - t_prev)
        a = -math.expm1(-dt / self.params.force_time_constant)
        self._filtered_torque = [f + a * (c - f) for f, c in zip(self._filtered_torque, cmd, strict=True)]
        env = self.envelope
        self.torque = [env * f for f in self._filtered_torque]
        return force

    def __repr__(self) -> str:
        return (f"TurningPerson(goal={list(self.goal)}, turn={list(self.turn)}, "
                f"start_time={self.start_time}, state={self.state_name!r})")
