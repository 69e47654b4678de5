"""Figs. 11 and 12 of Khoramshahi & Billard (2020) as shipped scenarios, seed 0 (seeds 0-4 are
measured in the README): each meets its own targets, and the claims behind them hold on the trace.

* Fig. 11, the null DS: x_t' = 0 throughout, both bouts of perturbation rejected (h stays 0, the
  tool keeps its position), both guidances detected within 1 s and followed, the RMS of
  ``|x_d' - x'|`` below the paper's 0.02.
* Fig. 12, one DS with eq. 1: ``x_d' = (1 - h) x_t' + x_a'`` on the trace, the knocks at 10 s
  rejected, a 17 s guidance, a hand-back without a step in the command while a hard switch would
  have stepped by ``|x_t'|``, and the target reached within 1 cm before and after.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from lfd_ds.errors import ConfigError
from lfd_ds.experiments.report.figures import plot_layout_axes, plot_session, plot_session_axes
from lfd_ds.experiments.report.layout import LAYOUTS, layout_for
from lfd_ds.experiments.scenarios import shipped_scenarios
from lfd_ds.experiments.session import run_session

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def runs(task_models):
    _, models, tasks = task_models
    return {name: run_session(name, seed=0, models=models, tasks=tasks) for name in ("fig11", "fig12")}


def _window(res, a: float, b: float) -> np.ndarray:
    return (res.t >= a) & (res.t < b)


def test_fig11_holds_rejects_the_perturbations_and_follows_the_guidance(runs):
    res = runs["fig11"]
    m = res.metrics
    assert m.passed, m.failed_targets
    assert res.config.ds == "null" and np.all(res.x_dot_task == 0.0) and res.task_names == ("null",)
    assert m.false_detections == 0
    assert len(m.detection_latency_s) == 2 and max(m.detection_latency_s) <= 1.0
    for a, b in ((5.0, 10.5), (25.0, 29.5)):          # the perturbations: rejected, position kept
        sel = _window(res, a, b)
        assert np.nanmax(res.h[sel]) == 0.0
        assert np.linalg.norm(res.x[sel] - res.x[sel][0], axis=1).max() < 1e-3
    assert max(m.goal_error_m) <= 0.02                 # followed to where the person wanted it
    assert np.linalg.norm(res.x[-1] - res.x[0]) > 0.05
    rms = m.targets["velocity_rms_mps"]
    assert rms.ok and rms.value <= 0.02 and rms.target == "<= 0.02"


def test_fig12_eq1_composition_smooth_hand_back_and_target(runs):
    res = runs["fig12"]
    m = res.metrics
    assert m.passed, m.failed_targets
    assert res.config.composition == "scaled" and res.config.ds == "task"
    raw = (1.0 - res.h)[:, None] * res.x_dot_task + res.x_dot_admittance     # eq. 1
    same = np.linalg.norm(res.x_dot_desired - raw, axis=1) < 1e-9
    assert same.mean() > 0.99                           # the command limits act on the rest
    assert np.nanmax(res.h[_window(res, 9.0, 11.5)]) == 0.0       # the knocks are rejected
    (g,) = m.guidance_phases
    assert 14.0 < g.start_s < 16.0 and 30.0 < g.end_s < 34.0
    (step,) = m.targets["handback_step_mps"].value
    k = int(np.searchsorted(res.t, g.end_s))
    assert step <= 0.01 < 3 * 0.01 < np.linalg.norm(res.x_dot_task[k])  # a hard switch: a step of |x_t'|
    assert len(m.final_error_m) == 2 and max(m.final_error_m) <= 0.01  # the target, before and after


def test_the_figures_follow_the_papers_layouts(runs, tmp_path):
    assert {"fig11", "fig12", "fig13", "torque"} <= set(shipped_scenarios())
    assert layout_for(runs["fig11"]) == LAYOUTS["fig11"]
    assert layout_for(runs["fig12"]) == LAYOUTS["fig12"]
    adaptive = SimpleNamespace(config=SimpleNamespace(ds="adaptive"), orientation=None)
    assert layout_for(adaptive) == LAYOUTS["fig13"]
    six = SimpleNamespace(config=SimpleNamespace(ds="task"), orientation=np.zeros((1, 4)))
    assert layout_for(six) == ("role", "force", "torque", "tank", "velocity_x", "velocity_y", "velocity_z",
                               "angular", "orientation")
    for name, res in runs.items():
        assert plot_session(res, tmp_path / f"{name}.png").stat().st_size > 10_000
    assert len(plot_session_axes(runs["fig11"])) == 5   # the Fig. 13 stack, from the same panels
    with pytest.raises(ConfigError, match="panels: expected names among"):
        plot_layout_axes(runs["fig11"], panels=("role", "nothing"))


def test_the_paper_simulations_draw_with_the_same_layout_primitives():
    from lfd_ds.evaluation.paper import _common
    from lfd_ds.experiments.report import layout
    from lfd_ds.plotting import pyplot

    plt = pyplot()
    fig, ax = plt.subplots()
    t = np.linspace(0.0, 1.0, 11)
    a, a_e = _common.energy_panel(ax, t, np.linspace(0, 2, 11), np.linspace(0, 1, 11), 2.0, 1.0)
    assert a.get_ylabel() == "h" and a_e.get_ylabel().startswith("E (J)")   # the session's tank panel
    _common.shade(ax, [(0.1, 0.2, "guidance"), (0.3, 0.4, "disturbance")])
    assert len(ax.patches) == 2
    with pytest.raises(ConfigError, match="window kind: expected one of"):
        layout.shade_windows(ax, [(0.0, 1.0, "bump")])
    plt.close(fig)
