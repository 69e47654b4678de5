"""Fig. 14 (eq. 17): compliant only in the designated region, tracking the DS elsewhere, over 5 seeds.

Each figure seed runs five noise draws (the caption's five runs), so the claims below hold over
25 realisations of the N(0, 36) noise. The same checks applied to the H = 1 runs of the same
figures (a fixed admittance on the same noise) fail: :func:`test_the_claims_fail_with_constant_h`.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from lfd_ds import cli
from lfd_ds.errors import ConfigError
from lfd_ds.evaluation import paper
from lfd_ds.evaluation.paper import fig14

SEEDS = (0, 1, 2, 3, 4)


@pytest.fixture(scope="module")
def results():
    return [fig14.run(seed=s) for s in SEEDS]


def compliant_inside(n: dict, theory: dict) -> None:
    """Inside the region the noise moves the robot: its velocity leaves the DS by the admittance's
    response, close to the white-noise theory, and every run is displaced by millimetres."""
    assert n["velocity_deviation_rms_inside"] >= 0.5 * theory["velocity_deviation_rms_inside"]   # ~0.05 m/s
    assert min(n["displacement_max_inside_per_run"]) >= 2e-3                                      # >= 2 mm


def tracking_outside(n: dict) -> None:
    """Outside it the robot tracks the DS: exactly before the region, and after it once the
    admittance's own memory (3 M_a / D_a = 1.5 s) has decayed."""
    assert n["displacement_max_before_entry"] == 0.0
    assert n["velocity_deviation_max_before_entry"] == 0.0
    assert n["free_decay_error"] <= 1e-12                # no force reaches the admittance outside
    assert n["velocity_deviation_max_settled"] <= 0.01   # m/s, vs ~0.05 inside
    assert n["final_distance_to_attractor_max"] <= 2e-3  # m: the DS brings every run to the attractor


def contrast(n: dict) -> None:
    """The compliance is clearly larger inside than outside."""
    assert n["ratio_inside_outside"] >= 2.0        # tail of x_a after the exit included
    assert n["ratio_inside_settled"] >= 10.0


def test_compliant_inside_the_region(results):
    for r in results:
        compliant_inside(r.numbers["region"], r.numbers["theory"])


def test_tracks_the_ds_outside_the_region(results):
    for r in results:
        tracking_outside(r.numbers["region"])


def test_compliance_is_clearly_larger_inside(results):
    for r in results:
        contrast(r.numbers["region"])


def test_the_claims_fail_with_constant_h(results):
    """The checks can fail: with H = 1 everywhere (same noise) the robot is displaced before the
    region, forces reach the admittance everywhere and inside is not more compliant than outside."""
    for r in results:
        const = r.numbers["constant"]
        with pytest.raises(AssertionError):
            tracking_outside(const)
        with pytest.raises(AssertionError):
            contrast(const)
        # compliance inside holds for both: the difference is what happens outside, claim by claim
        compliant_inside(const, r.numbers["theory"])
        assert const["displacement_max_before_entry"] >= 5e-3          # vs exactly 0 with H(x)
        assert const["velocity_deviation_max_before_entry"] >= 0.05
        assert const["free_decay_error"] >= 1e-3                       # forces enter the admittance
        assert const["velocity_deviation_max_settled"] >= 0.05         # vs <= 0.01
        assert const["ratio_inside_outside"] <= 1.6 and const["ratio_inside_settled"] <= 2.0


def test_the_uniform_admittance_matches_the_white_noise_theory(results):
    """With H = 1 the admittance is an Ornstein-Uhlenbeck velocity: RMS ||x_a|| ~ sqrt(s^2 dt / (M D))."""
    rms = [r.numbers["constant"]["velocity_deviation_rms_outside"] for r in results]
    assert np.mean(rms) == pytest.approx(results[0].numbers["theory"]["velocity_deviation_rms_stationary"],
                                         rel=0.15)


def test_runs_are_deterministic_and_use_the_papers_parameters(results):
    r = results[0]
    assert fig14.run(seed=0, runs=1).numbers["region"]["entry_time"] == r.numbers["region"]["entry_time"][:1]
    np.testing.assert_array_equal(fig14.run(seed=0, runs=2).arrays["x_region"], r.arrays["x_region"][:2])
    assert r.numbers != results[1].numbers
    p = r.params
    assert p["mass"] == [2.0, 2.0] and p["damping"] == [4.0, 4.0] and p["x0"] == [-0.9, -0.6]   # A.5
    assert p["A"] == [[-1.5, 1.5], [-2.4, -6.0]] and p["ds_max_speed"] == 2.0                   # eq. 44
    assert p["noise_std"] == 6.0 and p["runs"] == 5                                 # eq. 43, caption
    assert r.arrays["x_region"].shape == (5, 4000, 2)


def test_region_gain_is_continuous_and_zero_outside():
    H = fig14.RegionGain([0.0, 0.0], 0.1, 0.05)
    assert H(np.array([0.05, 0.0])) == 1.0 and H(np.array([0.15, 0.0])) == 0.0
    assert H(np.array([0.125, 0.0])) == pytest.approx(0.5)
    d = np.linspace(0.0, 0.2, 2001)
    values = H.map(np.column_stack([d, np.zeros_like(d)]))
    assert np.all(np.diff(values) <= 0) and np.max(np.abs(np.diff(values))) < 0.01
    with pytest.raises(ConfigError):
        fig14.RegionGain([0.0, 0.0], -1.0, 0.0)
    with pytest.raises(ConfigError, match="unknown parameter"):
        fig14.run(not_a_parameter=1)


def test_registered_and_written_by_the_cli(tmp_path, capsys, results):
    assert "fig14" in paper.available()
    assert cli.main(["paper", "fig14", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "fig14" in text and "inside" in text
    assert (tmp_path / "fig14.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((tmp_path / "fig14.json").read_text())
    assert doc["figure"] == "fig14" and doc["numbers"] == results[0].numbers
    assert set(doc["numbers"]) == {"region", "constant", "theory"}
