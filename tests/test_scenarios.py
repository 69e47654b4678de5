"""Session scenarios: the shipped ones, seeded variations, validation."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from lfd_ds import ConfigError, load_tasks
from lfd_ds.experiments.scenarios import (
    SCENARIOS,
    DisturbanceSpec,
    PersonScript,
    Phase,
    Scenario,
    build_scenario,
)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_shipped_scenarios_are_valid_and_use_known_tasks(name):
    tasks = load_tasks()
    for seed in (None, 0, 1, 2, 17):
        sc = build_scenario(name, seed)
        sc.check_tasks(tasks)
        assert sc.phases[0].kind == "autonomous" and sc.phases[0].task == sc.initial_task
        assert sc.guidance_phases, "a session shows at least one guidance"
        lo, hi = tasks[sc.initial_task].start_region
        assert np.all(np.asarray(sc.start_position) >= lo) and np.all(np.asarray(sc.start_position) <= hi)
        assert sc.disturbances and {d.kind for d in sc.disturbances} == {"impact", "vibration"}
        json.dumps(sc.as_dict())                                    # serialisable as metadata


def test_fig13_tells_the_papers_story():
    sc = build_scenario("fig13", 0)
    kinds = [p.kind for p in sc.phases]
    assert kinds == ["autonomous", "guidance", "autonomous", "guidance", "autonomous"]
    tasks = [p.task for p in sc.phases]
    assert tasks == ["retreat", "reach-left", "reach-left", "reach-right", "reach-right"]
    partial = sc.guidance_phases[1].person
    assert partial.impatient and len(partial.via) == 1
    # disturbances hit the robot while it works alone: before the first guidance and between them
    g = [p.start for p in sc.guidance_phases]
    assert any(d.end < g[0] for d in sc.disturbances)
    assert any(g[0] + 4 < d.start < g[1] for d in sc.disturbances)
    assert any(d.start > g[1] + 4 for d in sc.disturbances)


def test_seeds_vary_the_scenario_deterministically():
    a, b, c = build_scenario("fig13", 3), build_scenario("fig13", 3), build_scenario("fig13", 4)
    assert a == b
    assert a != c
    assert [d.start for d in a.disturbances] != [d.start for d in c.disturbances]
    assert a.guidance_phases[0].person.params != c.guidance_phases[0].person.params
    nominal = build_scenario("fig13", None)
    assert nominal.guidance_phases[0].start == 10.0 and nominal.seed is None


def test_without_disturbances_keeps_everything_else():
    sc = build_scenario("short", 1)
    ref = sc.without_disturbances()
    assert ref.disturbances == () and len(ref.disturbance_schedule()) == 0
    assert replace(ref, disturbances=sc.disturbances) == sc


def test_disturbance_schedule_matches_the_specs():
    sc = build_scenario("short", 0)
    sched = sc.disturbance_schedule()
    assert [w[:2] for w in sched.windows] == sorted((d.start, d.end) for d in sc.disturbances)
    imp = next(d for d in sc.disturbances if d.kind == "impact")
    t_peak = imp.start + imp.duration / 2
    assert np.linalg.norm(sched(t_peak)) == pytest.approx(imp.amplitude, rel=1e-9)


def test_unknown_names_and_bad_seeds():
    with pytest.raises(ConfigError, match="fig13"):
        build_scenario("nope")
    with pytest.raises(ConfigError, match="seed"):
        build_scenario("fig13", 1.5)
    sc = build_scenario("short", 0)
    with pytest.raises(ConfigError, match="reach-left"):
        sc.check_tasks({"retreat"})


def _phases(g_start=5.0):
    return (Phase("a", "autonomous", "retreat", 0.0),
            Phase("g", "guidance", "reach-left", g_start, PersonScript()),
            Phase("b", "autonomous", "reach-left", g_start))


@pytest.mark.parametrize("make, match", [
    (lambda: Scenario("x", "", 10.0, "retreat", (0, 0, 0), _phases(),
                      (DisturbanceSpec("impact", 4.5, 0.01, 30.0),)), "within 1 s"),
    (lambda: Scenario("x", "", 10.0, "retreat", (0, 0, 0), _phases(),
                      (DisturbanceSpec("vibration", 8.0, 3.0, 5.0, frequency=10.0),)), "ends after"),
    (lambda: Scenario("x", "", 10.0, "reach-left", (0, 0, 0), _phases()), "first phase"),
    (lambda: Scenario("x", "", 10.0, "retreat", (0, 0, 0), _phases(12.0)), "inside the duration"),
    (lambda: Scenario("x", "", 10.0, "retreat", (0, 0, 0),
                      _phases()[:2] + (Phase("b", "autonomous", "retreat", 5.0),)), "should run"),
    (lambda: Scenario("x", "", 10.0, "retreat", (0, 0, 0), _phases()[:1] + _phases()[2:]), "alternate"),
    (lambda: Phase("g", "guidance", "reach-left", 1.0), "PersonScript"),
    (lambda: Phase("g", "flying", "reach-left", 1.0), "kind"),
    (lambda: DisturbanceSpec("earthquake", 1.0, 1.0, 1.0), "kind"),
    (lambda: DisturbanceSpec("impact", 1.0, 0.0, 10.0), "duration"),
])
def test_invalid_scenarios_are_refused(make, match):
    with pytest.raises(ConfigError, match=match):
        make()
