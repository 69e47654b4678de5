"""Actors: what pushes on a robot, behind one :class:`~lfd_ds.actors.base.ForceSource` protocol.

Signals of the paper's simulations, the closed-loop simulated person of a UR5 session, impacts
and vibration; and the scripted teleoperator that records demonstrations.
"""

from lfd_ds.actors.base import ForceSource
from lfd_ds.actors.disturbances import DisturbanceSchedule, ForceMixer, Impact, Vibration
from lfd_ds.actors.person import PersonParams, SimulatedPerson
from lfd_ds.actors.signals import (
    Constant,
    GaussianNoise,
    ImpulseTrain,
    PDHuman,
    Signal,
    VelocityTrackingHuman,
    Zero,
    schedule,
)

__all__ = ["ForceSource", "DisturbanceSchedule", "ForceMixer", "Impact", "Vibration", "PersonParams",
           "SimulatedPerson", "Constant", "GaussianNoise", "ImpulseTrain", "PDHuman", "Signal",
           "VelocityTrackingHuman", "Zero", "schedule"]
