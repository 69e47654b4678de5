"""Fig. 10: every task's trained DS, rolled out from its demonstration starts, reaches its attractor."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lfd_ds import cli
from lfd_ds.errors import ConfigError
from lfd_ds.evaluation import paper
from lfd_ds.evaluation.paper import fig10

TOLERANCE = 1e-3  # m: every rollout ends within 1 mm of its attractor


@pytest.fixture(scope="module")
def result(task_models):
    folder, _, _ = task_models
    return fig10.run(models=str(folder))


def test_every_rollout_converges_to_its_attractor(result, task_models):
    _, models, tasks = task_models
    n = result.numbers
    assert n["tolerance"] == TOLERANCE and n["task_names"] == list(tasks)
    assert n["all_converged"] and n["final_distance_max"] <= TOLERANCE
    for name, v in n["tasks"].items():
        assert v["n_demos"] == 25                                  # Sec. 6: 25 demonstrations per task
        assert len(v["final_distance"]) == len(v["time_to_tolerance"]) == len(v["starts"]) == 25
        assert max(v["final_distance"]) <= TOLERANCE
        # within the tolerance in less than the duration of the rollout (10 s), and once there it stays
        assert all(t <= result.params["duration"] for t in v["time_to_tolerance"])
        np.testing.assert_allclose(v["attractor"], models[name].attractor, atol=1e-9)
        np.testing.assert_allclose(v["attractor"], v["task_attractor"], atol=1e-9)  # the task's target
        assert v["start_distance_min"] >= 0.1          # the starts are away from the target
        assert v["follow_error_rms_max"] < 0.1         # the rollouts stay near their demonstrations
        paths = result.arrays[f"{name}.paths"]
        np.testing.assert_array_equal(paths[:, 0], result.arrays[f"{name}.starts"])
        assert np.max(np.linalg.norm(paths[:, -1] - v["attractor"], axis=1)) <= TOLERANCE


def test_json_structure(result):
    doc = json.loads(json.dumps(result.to_json()))
    assert doc["figure"] == "fig10" and set(doc["params"]) == set(fig10.PARAMS)
    n = doc["numbers"]
    assert {"models", "task_names", "n_tasks", "n_rollouts", "tolerance", "all_converged",
            "final_distance_max", "time_to_tolerance_max", "follow_error_rms_mean", "tasks"} <= set(n)
    assert n["n_tasks"] == len(n["tasks"]) == 6 and n["n_rollouts"] == 150
    keys = {"n_demos", "attractor", "task_attractor", "starts", "final_distance", "final_distance_max",
            "time_to_tolerance", "time_to_tolerance_max", "demo_duration_max", "converged",
            "follow_error_rms", "follow_error_rms_mean", "follow_error_rms_max", "start_distance_min"}
    for v in n["tasks"].values():
        assert set(v) == keys
        assert len(v["attractor"]) == 3 and np.shape(v["starts"]) == (25, 3)


def test_unknown_tasks_and_parameters_are_refused():
    with pytest.raises(ConfigError, match="tasks"):
        fig10.run(tasks=["no-such-task"])
    with pytest.raises(ConfigError, match="unknown parameter"):
        fig10.run(not_a_parameter=1)


def test_cli_uses_the_model_folder(task_models, tmp_path, capsys, result):
    folder, _, _ = task_models
    assert "fig10" in paper.available()
    assert cli.main(["paper", "fig10", "--out", str(tmp_path), "--models", str(folder)]) == 0
    text = capsys.readouterr().out
    assert "fig10" in text and "150 rollouts" in text
    assert not (tmp_path / "models").exists()     # the given folder is used, nothing trained
    assert (tmp_path / "fig10.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((tmp_path / "fig10.json").read_text())
    assert doc["numbers"] == result.numbers
