"""What pushes on a robot: one protocol for every external force.

A :class:`ForceSource` is a callable ``source(t, x=None, x_dot=None) -> force`` in newtons,
base frame, shape ``(dim,)``. Everything that pushes on a simulated robot is one:

==================================================  =====================================  ==========
source                                              module                                 closed loop
==================================================  =====================================  ==========
signals of the paper's simulations (noise, steps,   :mod:`lfd_ds.actors.signals`           some
impulse trains, PD and velocity-tracking humans)
the simulated person of a UR5 session               :mod:`lfd_ds.actors.person`            yes
impacts, vibration and their schedule               :mod:`lfd_ds.actors.disturbances`      no
==================================================  =====================================  ==========

``state_dependent`` tells a loop how to evaluate a source. A closed-loop source (a person)
perceives the robot and is evaluated once per control tick with the measured state; its force
is held over the period. A source of time only (a disturbance) can be evaluated at any rate,
for example every physics step of :meth:`~lfd_ds.robots.ur5.UR5Sim.apply_external_force`, so a
10 ms impact is simulated exactly. :class:`~lfd_ds.actors.disturbances.ForceMixer` combines both
for a physics-rate simulator. The robot's controller never sees a source: it feels the force
through the robot's F/T sensor only.

The scripted teleoperator (:mod:`lfd_ds.actors.teleop`) is the one actor that commands the
robot's velocity instead of pushing on it.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy.typing as npt

__all__ = ["ForceSource"]


@runtime_checkable
class ForceSource(Protocol):
    """An external force as a function of time and, for closed-loop sources, of the robot state.

    Attributes
    ----------
    dim : int
        Number of force components.
    state_dependent : bool
        True when the force depends on ``x`` / ``x_dot`` (evaluate once per control tick with
        the measured state, hold over the period); False for a force of time only.
    """

    dim: int
    state_dependent: bool

    def __call__(self, t: float, x: npt.ArrayLike | None = None,
                 x_dot: npt.ArrayLike | None = None) -> npt.ArrayLike:
        """The force (N), shape ``(dim,)``, at time ``t`` (s) for the robot at ``x`` (m),
        ``x_dot`` (m/s)."""
        ...
