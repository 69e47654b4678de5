"""What the UR backend watches besides the wrench: the controller's safety status bits and the timing
of its own periodic loop (deadline misses, jitter)."""

from __future__ import annotations

import math

from lfd_ds.robots.base import RobotStatus

__all__ = ["SAFETY_BITS", "ROBOT_MODES", "safety_problem", "LoopTiming"]

#: Bits of ``getSafetyStatusBits()`` (ur_rtde's docstring, bits 0-10).
SAFETY_BITS = ("normal mode", "reduced mode", "protective stopped", "recovery mode", "safeguard stopped",
               "system emergency stopped", "robot emergency stopped", "emergency stopped", "violation",
               "fault", "stopped due to safety")
_EMERGENCY = (5, 6, 7)
_PROTECTIVE = (2, 4, 10)
_FAULTY = (3, 8, 9)
#: ``getRobotMode()`` values.
ROBOT_MODES = {-1: "no controller", 0: "disconnected", 1: "confirm safety", 2: "booting", 3: "power off",
               4: "power on", 5: "idle", 6: "backdrive", 7: "running", 8: "updating firmware"}


def safety_problem(bits: int) -> tuple[RobotStatus, str] | None:
    """What ``getSafetyStatusBits()`` forbids: ``(status, description)``, or None in normal or
    reduced mode.

    Emergency stops (bits 5-7) come first, then protective and safeguard stops (2, 4, 10), then
    recovery mode, violations and faults (3, 8, 9).
    """
    b = int(bits)
    groups = ((_EMERGENCY, RobotStatus.EMERGENCY_STOP), (_PROTECTIVE, RobotStatus.PROTECTIVE_STOP),
              (_FAULTY, RobotStatus.FAULT))
    for group, status in groups:
        hit = [SAFETY_BITS[i] for i in group if b >> i & 1]
        if hit:
            return status, f"the robot reports {' and '.join(hit)} (safety status bits {b:#05x})"
    return None


class LoopTiming:
    """Deadline misses and jitter of a periodic loop, from its measured periods.

    Parameters
    ----------
    period : float
        The loop's period ``dt`` (s).
    tolerance : float
        A period longer than ``dt + tolerance`` (s) missed its deadline.
    """

    def __init__(self, period: float, tolerance: float):
        self.period = float(period)
        self.tolerance = float(tolerance)
        self.reset()

    def reset(self) -> None:
        self.periods = 0
        self.misses = 0
        self.streak = 0
        self.longest_streak = 0
        self.max_period = 0.0
        self.max_jitter = 0.0
        self._sum = 0.0
        self._sq = 0.0

    def add(self, measured: float) -> bool:
        """Count one measured period (s); returns whether it missed its deadline."""
        e = measured - self.period
        self.periods += 1
        self._sum += measured
        self._sq += e * e
        self.max_jitter = max(self.max_jitter, abs(e))
        self.max_period = max(self.max_period, measured)
        late = e > self.tolerance
        if late:
            self.misses += 1
            self.streak += 1
            self.longest_streak = max(self.longest_streak, self.streak)
        else:
            self.streak = 0
        return late

    def as_dict(self) -> dict:
        """JSON-ready statistics (s): ``periods``, ``deadline_misses``, ``longest_miss_streak``,
        ``period_mean_s``, ``period_max_s``, ``jitter_rms_s`` (RMS of period - dt), ``jitter_max_s``."""
        n = self.periods

        def r(v):
            return None if not n else round(float(v), 7)

        return {"period_s": self.period, "deadline_tolerance_s": round(self.tolerance, 7), "periods": n,
                "deadline_misses": self.misses, "longest_miss_streak": self.longest_streak,
                "period_mean_s": r(self._sum / n if n else 0.0), "period_max_s": r(self.max_period),
                "jitter_rms_s": r(math.sqrt(self._sq / n) if n else 0.0), "jitter_max_s": r(self.max_jitter)}


