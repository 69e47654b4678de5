"""Probing separates a weak hand from a slow cable: the hand's force answers a small motion."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_ds.errors import ConfigError
from lfd_ds.experiments.probing import answer, probe_study, run_probe


def test_every_hand_answers_and_nothing_else_does():
    res = probe_study(range(3))
    assert res["separated"], (res["weakest_hand_answer"], res["strongest_other_answer"])
    assert res["weakest_hand_answer"] > 10.0 and res["strongest_other_answer"] < 8.0
    assert res["displacement_mm"] < 2.0                        # the price of asking
    weak = res["per_case"]["person: weak 5 N"]
    assert weak["hand"] and weak["min"] > 10.0


def test_the_answer_is_minus_df_dv_and_ignores_a_trend():
    dt = 0.008
    t = np.arange(125) * dt
    v = 0.03 * np.sin(2 * np.pi * 3.0 * t)
    f = -50.0 * v + 2.0 + 3.0 * t                              # a 50 N s/m hand on a rising offset
    assert answer(f, v, dt) == pytest.approx(50.0, rel=1e-9)
    assert abs(answer(2.0 + 3.0 * t, v, dt)) < 1e-9            # a force that ignores the motion
    with pytest.raises(ConfigError):
        answer(f[:5], v[:5], dt)


def test_a_source_that_never_pushes_is_not_probed():
    r = run_probe(lambda t, x=None, v=None: np.zeros(3), hand=False, noise=0.0)
    assert r.answer_Ns_per_m == 0.0 and np.isnan(r.probe_start_s)
