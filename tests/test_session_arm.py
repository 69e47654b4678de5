"""``lfd-ds session --robot``: the dry run without a robot fails in one line, the emulator's dry run
checks without moving, and a session on an arm prints its limits and asks before it moves."""

from __future__ import annotations

import json

import pytest

from lfd_ds.cli import main
from lfd_ds.commands import session as session_cmd
from lfd_ds.robots.ur import URRobot
from lfd_ds.robots.ur_emulator import UREmulator

pytestmark = pytest.mark.sim


def test_a_dry_run_without_a_robot_fails_with_one_clear_line(tmp_path, capfd):
    rc = main(["session", "--robot", "ur:127.0.0.1", "--dry-run", "--out", str(tmp_path)])
    out, err = capfd.readouterr()            # file descriptors: ur_rtde prints from C++
    assert rc == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("lfd-ds session: error: ")
    assert "127.0.0.1" in lines[0] and "Traceback" not in err
    assert not (tmp_path / "models").exists()                 # failed before anything else


@pytest.mark.parametrize("argv, words", [
    (["--robot", "kuka"], "expected 'sim', 'emulator'"),
    (["--dry-run"], "--dry-run: expected --robot ur:HOST or emulator"),
])
def test_robot_options_are_checked(argv, words, capsys, tmp_path):
    assert main(["session", *argv, "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]


def test_a_dry_run_on_the_emulator_connects_reads_and_checks_without_moving(task_models, tmp_path, capsys):
    folder, _, _ = task_models
    assert main(["session", "--robot", "emulator", "--dry-run", "--scenario", "short",
                 "--models", str(folder), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "control script running True" in out and "speed         <= 0.25 m/s" in out
    assert "setWatchdog before the first command" in out and "nothing moved" in out
    assert not (tmp_path / "metrics.json").exists()


@pytest.fixture
def arm(monkeypatch):
    """``--robot ur:HOST`` connected to an emulated arm instead of a real one."""
    emu = UREmulator(seed=0)
    monkeypatch.setattr(session_cmd, "connect_arm", lambda choice, frequency, limits: URRobot(
        choice.host, frequency=frequency, control=emu.control, receive=emu.receive, limits=limits))
    yield emu
    emu.close()


def test_a_session_on_an_arm_does_not_move_without_a_yes(arm, task_models, tmp_path, monkeypatch, capsys):
    folder, _, _ = task_models
    monkeypatch.setattr("builtins.input", lambda prompt="": "sure")
    assert main(["session", "--robot", "ur:10.0.0.2", "--scenario", "short", "--models", str(folder),
                 "--out", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    assert "first motion  a straight move to" in captured.out
    assert "motion not confirmed (expected 'yes', found 'sure'); nothing moved" in captured.err
    assert arm.robot_time == 0.0 and not arm.control.isConnected()          # no period ran; closed


def test_a_session_on_an_arm_runs_with_the_real_person_as_guidance(arm, task_models, tmp_path, monkeypatch,
                                                                  capsys):
    folder, _, _ = task_models
    monkeypatch.setattr("builtins.input", lambda prompt="": "yes")
    assert main(["session", "--robot", "ur:10.0.0.2", "--scenario", "short", "--models", str(folder),
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "robot loop: 1750 periods" in out
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert doc["robot"] == "ur:10.0.0.2" and doc["limits"]["max_speed_mps"] == 0.25
    assert doc["environment"]["machine"]       # the software and machine the arm's run was computed on
    assert doc["robot_loop"]["deadline_misses"] == 0 and doc["stop"] is None
    assert doc["trial"]["guidances"] == [] and doc["trial"]["disturbances"] == []     # no simulated person
    assert all(t["ok"] is not False for t in doc["targets"].values() if t["target"] != ">= 10.0")
    assert doc["autonomous_phases"][0]["task"] == "retreat"
    assert (tmp_path / "session.npz").is_file() and (tmp_path / "session.png").is_file()
