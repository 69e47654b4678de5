"""The campaign: rows per run, resumable, crashes recorded, the summary, and the Dask path."""

from __future__ import annotations

import json
import platform

import numpy as np
import pytest

from lfd_ds.cli import main
from lfd_ds.experiments.campaign import campaign_runs, load_suite, read_rows, run_campaign
from lfd_ds.experiments.report.campaign import environment_note, summarize, to_markdown

pytestmark = pytest.mark.sim

QUICK = """
name = "{name}"
family = "{family}"
level = "{level}"
duration = 6.0
start = [0.10, -0.50, 0.18]
task = "retreat"
[[guidance]]
start = 2.5
goal = "{goal}"
[[disturbance]]
kind = "impact"
start = 1.0
magnitude = 45.0
[sensor]
bias = [{bias}, 0.0, 0.0]
[expect]
goal_error_m = false
"""

TIMING = ("real_time_factor", "real_time_factor_cpu", "loop_wall_s", "targets", "passed", "failed_targets")


def _suite(tmp_path, crash: bool = False):
    d = tmp_path / "suite"
    d.mkdir()
    (d / "a.toml").write_text(
        QUICK.format(name="a", family="quick", level="no bias", goal="reach-left", bias=0.0)
    )
    (d / "b.toml").write_text(
        QUICK.format(name="b", family="quick", level="bias 6 N", goal="reach-left", bias=6.0)
    )
    if crash:
        (d / "c.toml").write_text(
            QUICK.format(name="c", family="broken", level="unknown task", goal="reach-up", bias=0.0)
        )
    return d


def _strip(row: dict) -> dict:
    m = {k: v for k, v in row["metrics"].items() if k not in TIMING}
    return {**m, "guidance_phases": [{k: v for k, v in g.items()} for g in m["guidance_phases"]]}


def test_rows_resume_and_crashes(tmp_path, task_models):
    folder, _, _ = task_models
    runs = campaign_runs(load_suite(_suite(tmp_path, crash=True)), [0], ["paper"])
    out = tmp_path / "out"
    res = run_campaign(runs, out, models_dir=folder, jobs=1)
    assert res.ran == 3 and res.skipped == 0 and len(res.rows) == 3
    by = {r["scenario"]: r for r in res.rows}
    assert by["c"]["error"] and "reach-up" in by["c"]["error"] and by["c"]["passed"] is False
    assert by["a"]["error"] is None and by["a"]["parameters"]["name"] == "paper"
    assert by["b"]["targets"]["false_detections"] is False  # a 6 N offset, the paper's method
    # every row names the software it was computed with, a crashed one too
    assert all(r["environment"]["numpy"] == np.__version__ for r in res.rows)
    assert by["c"]["environment"]["python"] == platform.python_version()
    # re-running skips what is there; a lost row (and a truncated last line) is run again
    again = run_campaign(runs, out, models_dir=folder, jobs=1)
    assert again.ran == 0 and again.skipped == 3
    lines = (out / "runs.jsonl").read_text().splitlines()
    (out / "runs.jsonl").write_text("\n".join(lines[:2]) + "\n" + lines[2][:40])
    assert len(read_rows(out / "runs.jsonl")) == 2
    third = run_campaign(runs, out, models_dir=folder, jobs=1)
    assert third.ran == 1
    rows = read_rows(out / "runs.jsonl")
    assert sorted(r["scenario"] for r in rows) == ["a", "b", "c"]
    s = summarize(rows)
    assert s["runs"] == 3 and len(s["errors"]) == 1
    worst = s["worst"]["paper"]["false_detections"]
    assert worst["scenario"] == "b" and worst["value"] >= 1
    md = to_markdown(s)
    assert "| quick | bias 6 N |" in md and "crashed" in md


def test_the_same_seed_gives_the_same_rows_locally_and_on_a_dask_cluster(tmp_path, task_models):
    distributed = pytest.importorskip("distributed", reason="the Dask path needs the 'dist' extra")
    folder, _, _ = task_models
    runs = campaign_runs(load_suite(_suite(tmp_path)), [0, 1], ["proposed"])
    local = run_campaign(runs, tmp_path / "local", models_dir=folder, jobs=2)
    assert local.backend == "loky"
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = run_campaign(runs, tmp_path / "dask", models_dir=folder, client=client)
    assert dask.backend == "dask" and dask.ran == len(runs)
    a = {r["key"]: _strip(r) for r in local.rows}
    b = {r["key"]: _strip(r) for r in dask.rows}
    assert a.keys() == b.keys() and a == b


def test_cli_writes_the_summary_table_and_figure(tmp_path, task_models, capsys):
    folder, _, _ = task_models
    out = tmp_path / "camp"
    rc = main(
        [
            "campaign",
            "--suite",
            str(_suite(tmp_path)),
            "--controller",
            "proposed,impedance",
            "--out",
            str(out),
            "--models",
            str(folder),
            "--jobs",
            "1",
            "--quiet",
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "4 runs" in text and "impedance" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controllers"] == ["proposed", "impedance"] and summary["runs"] == 4
    assert (out / "campaign.png").stat().st_size > 10_000 and "Pass rate per family" in (
        out / "summary.md"
    ).read_text()
    assert main(["campaign", "--suite", "nope", "--out", str(out)]) == 1
    assert main(["campaign", "--suite", "smoke", "--controller", "best", "--out", str(out)]) == 1


def test_the_summary_says_when_rows_come_from_two_software_environments():
    def row(seed, env):
        return {"scenario": "a", "family": "f", "level": "l", "seed": seed, "controller": "proposed",
                "passed": True, "failed_targets": [], "metrics": None, "wall_s": 1.0,
                **({"environment": env} if env is not None else {})}

    here = {"lfd_ds": "0.1.0", "python": "3.11.7", "numpy": "2.4.6", "pybullet": "3.2.7"}
    one = summarize([row(0, here), row(1, dict(here))])
    assert len(one["environments"]) == 1 and one["environments"][0]["runs"] == 2
    assert environment_note(one) is None and "**Note:**" not in to_markdown(one)
    other = {**here, "numpy": "2.3.5"}
    mixed = summarize([row(0, here), row(1, here), row(2, other), row(3, None)])
    assert [e["runs"] for e in mixed["environments"]] == [2, 1, 1]
    note = environment_note(mixed)
    assert note.startswith("rows from 3 software environments")
    assert "numpy 2.3.5" in note and "no environment recorded" in note
    assert note in to_markdown(mixed)
