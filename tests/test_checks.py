"""The one positive-number check that the detectors, the admittances and the UR backend share."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_ds._checks import positive
from lfd_ds.errors import ConfigError
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.robots.ur import URRobot


@pytest.mark.parametrize("value", [0.008, 2, np.float64(0.5), np.int64(3)])
def test_a_finite_positive_real_passes_as_a_float(value):
    out = positive("dt", value)
    assert isinstance(out, float) and out == float(value)


@pytest.mark.parametrize("value, found", [(True, "True"), ("0.008", "'0.008'"), (float("nan"), "nan"),
                                          (float("inf"), "inf"), (-1.0, "-1.0"), (0.0, "0.0"),
                                          (None, "None")])
def test_anything_else_names_the_key_the_rule_and_the_value(value, found):
    with pytest.raises(ConfigError) as exc:
        positive("dt", value)
    assert str(exc.value) == f"dt: expected a finite number > 0, found {found}"


def test_zero_and_none_only_when_allowed():
    assert positive("t", 0.0, allow_zero=True) == 0.0
    assert positive("limit", None, allow_none=True) is None
    with pytest.raises(ConfigError, match=r"expected a finite number >= 0, found -0.1"):
        positive("t", -0.1, allow_zero=True)


def test_the_detector_and_the_ur_backend_use_it():
    with pytest.raises(ConfigError, match=r"^dt: expected a finite number > 0, found True$"):
        GuidanceDetector(2.0, 2.0, 4.0, 2.0, 2.5, dt=True)    # float(True) == 1.0 passed before
    with pytest.raises(ConfigError, match=r"^URRobot.watchdog_hz: expected a finite number > 0, found 0$"):
        URRobot("localhost", control=object(), receive=object(), watchdog_hz=0)
