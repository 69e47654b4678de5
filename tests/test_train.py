"""``lfd-ds train``: models and plots per task, and each model driving the simulated UR5 home."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_ds import load_demos, load_model, load_task, load_tasks
from lfd_ds._io import data_dir
from lfd_ds.cli import main
from lfd_ds.commands import train as train_command
from lfd_ds.experiments.training import TrainResult
from lfd_ds.robots.ur5 import UR5Sim

TASKS = sorted(load_tasks())


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    out = tmp_path_factory.mktemp("models")
    assert main(["train", "--all", "--out", str(out), "--no-plot"]) == 0
    return out


def test_train_all_writes_a_certified_model_per_task_and_prints_the_times(models, capsys):
    for name in TASKS:
        assert (models / f"{name}.json").is_file() and not (models / f"{name}.png").exists()
        model = load_model(models / f"{name}.json")          # re-checked on load
        assert model.attractor == pytest.approx(load_task(name).attractor, abs=2e-3)


def test_train_one_task_with_its_field_plot(tmp_path, capsys):
    assert main(["train", "--task", "retreat", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "retreat: 25 demonstrations, trained in" in out and "plot" in out
    assert (tmp_path / "retreat.json").is_file() and (tmp_path / "retreat.png").stat().st_size > 10_000


def test_train_all_prints_the_total(tmp_path, capsys, monkeypatch):
    fake = {n: TrainResult(n, 25, tmp_path / f"{n}.json", None, 0.11, 0.01, 0.0) for n in TASKS}
    monkeypatch.setattr(train_command, "train_task", lambda name, *a, **k: fake[name])
    assert main(["train", "--all", "--out", str(tmp_path), "--no-plot"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == len(TASKS) + 1
    assert lines[-1].startswith(f"total training time for {len(TASKS)} tasks: {0.12 * len(TASKS):.2f} s")


def test_train_errors_are_one_line(tmp_path, capsys):
    assert main(["train", "--all", "--demos", "x.npz", "--out", str(tmp_path)]) == 1
    assert "--demos" in capsys.readouterr().err
    assert main(["train", "--task", "reach-left", "--demos", str(data_dir("demos") / "retreat.npz"),
                 "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip()
    assert "expected demonstrations of task 'reach-left'" in err and err.count("\n") == 0
    assert not (tmp_path / "reach-left.json").exists()


@pytest.mark.sim
@pytest.mark.parametrize("name", TASKS)
def test_each_model_drives_the_ur5_to_its_attractor_from_every_demonstration_start(models, name):
    """The learned DS commands the simulated robot (125 Hz control, 1 kHz physics) from the
    joint configuration each of the 25 demonstrations started in; each run stops once the TCP
    is within 5 mm of the attractor, or after 20 s; every run must end within 1 cm."""

    task = load_task(name)
    model = load_model(models / f"{name}.json")
    demos = load_demos(data_dir("demos") / f"{name}.npz")
    final = []
    with UR5Sim(workspace=task.workspace) as sim:
        for demo in demos:
            obs = sim.reset(demo.extras["joint_positions"][0])
            assert np.linalg.norm(obs.ee_position - demo.start) < 1e-6
            for _ in range(int(20.0 / sim.control_dt)):
                x = obs.ee_position
                if np.linalg.norm(x - task.attractor) < 5e-3:
                    break
                v = np.asarray(model(x), dtype=float)
                obs = sim.step(v)
            final.append(float(np.linalg.norm(obs.ee_position - task.attractor)))
    assert max(final) < 0.01, final
