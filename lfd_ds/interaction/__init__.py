"""Interaction: guidance detection, admittance, task adaptation and the controllers that compose them.

The update laws are pure functions (``_tank``, ``admittance_step``, ``adaptation_step``,
``impedance_step``); the classes hold state and call them (Khoramshahi & Billard 2019, 2020).
"""

from lfd_ds.interaction.adaptation import DEFAULT_GAIN, AdaptationTrace, TaskAdaptation, switch_margin
from lfd_ds.interaction.admittance import Admittance
from lfd_ds.interaction.baselines import FixedAdmittance, LowPassFilter
from lfd_ds.interaction.controller import COMPOSITIONS, MotionComplianceController
from lfd_ds.interaction.detector import DetectorTrace, GuidanceDetector
from lfd_ds.interaction.impedance import FixedImpedance, FixedImpedanceController
from lfd_ds.interaction.tuning import (
    DetectorTuning,
    predicted_detection_time,
    predicted_release_time,
    step_detection_time,
    tune_detector,
)

__all__ = ["DEFAULT_GAIN", "AdaptationTrace", "TaskAdaptation", "switch_margin", "Admittance",
           "FixedAdmittance", "LowPassFilter", "COMPOSITIONS", "MotionComplianceController", "DetectorTrace",
           "GuidanceDetector", "FixedImpedance", "FixedImpedanceController", "DetectorTuning",
           "predicted_detection_time", "predicted_release_time", "step_detection_time", "tune_detector"]
