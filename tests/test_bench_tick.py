"""``lfd-ds bench tick`` runs, prints its figures and writes them (timing targets are not asserted here)."""

from __future__ import annotations

import json

from lfd_ds import cli
from lfd_ds.commands import bench_tick


def test_bench_tick_prints_and_writes_its_figures(tmp_path, capsys):
    path = tmp_path / "tick.json"
    assert cli.main(["bench", "tick", "--steps", "300", "--warmup", "20", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    for word in ("detector_step", "controller_step", "median", "p99", "target"):
        assert word in out
    doc = json.loads(path.read_text())
    for case in ("detector_step", "controller_step", "controller_step_all_options"):
        r = doc["results"][case]
        assert r["n"] == 300 and 0 < r["median_us"] <= r["p99_us"]
    assert doc["dim"] == 3 and doc["target_median_us"] == 20.0
    assert doc["reference_us"] > 0 and "machine reference" in out
    assert doc["results"]["controller_step_guards_probe"]["n"] == 300


def test_strict_mode_fails_when_the_target_is_missed(monkeypatch, capsys):
    monkeypatch.setattr(bench_tick, "TARGET_US", 0.0)  # no step can take 0 us
    assert cli.main(["bench", "tick", "--steps", "200", "--warmup", "0", "--strict"]) == 3
    assert "MISSED" in capsys.readouterr().out


def test_bad_options_give_one_line(capsys):
    assert cli.main(["bench", "tick", "--steps", "5"]) == 1
    assert "--steps" in capsys.readouterr().err
