"""``lfd-ds record``: determinism, metadata, Ctrl-C keeps what is finished, errors as one line."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_ds import load_demos
from lfd_ds.actors import teleop
from lfd_ds.cli import main

pytestmark = pytest.mark.sim


def record(out, n=2, seed=5, task="retreat"):
    return main(["record", "--task", task, "--n", str(n), "--seed", str(seed), "--out", str(out), "--quiet"])


def test_same_seed_same_recordings_and_more_demos_keep_the_first(tmp_path):
    assert record(tmp_path / "a", n=2) == 0
    assert record(tmp_path / "b", n=3) == 0
    a, b = load_demos(tmp_path / "a" / "retreat.npz"), load_demos(tmp_path / "b" / "retreat.npz")
    assert len(a) == 2 and len(b) == 3
    for da, db in zip(a, b[:2], strict=True):
        for name in ("times", "positions", "velocities", "orientations", "wrenches"):
            assert np.array_equal(getattr(da, name), getattr(db, name)), name
        assert np.array_equal(da.extras["joint_positions"], db.extras["joint_positions"])
    assert not np.array_equal(b[1].positions[0], b[2].positions[0])   # demonstrations differ


def test_metadata(tmp_path, capsys):
    assert record(tmp_path, n=1, seed=9, task="reach-left") == 0
    assert "wrote 1 demonstrations" in capsys.readouterr().out
    d = load_demos(tmp_path / "reach-left.npz")
    assert d.frame == "ur5_base" and d.rate_hz == 125.0 and d.task == "reach-left"
    assert d.source == f"lfd-ds record --task reach-left --n 1 --seed 9 --out {tmp_path}"
    assert d.attractor == pytest.approx([-0.22, -0.52, 0.18])
    assert d.units["position"] == "m" and d.units["force"] == "N" and d.units["joint_positions"] == "rad"
    assert d.extra["seed"] == 9 and d.extra["physics_hz"] == 1000.0 and d.extra["control_hz"] == 125.0
    assert d.extra["interrupted"] is False and len(d.extra["demonstrations"]) == 1
    assert d.extra["sensor"]["force_deadzone"] == 5.0


def _interrupt_at(monkeypatch, index):
    real = teleop.record_demo

    def fake(sim, task, seed, i, on_tick=None):
        if i == index:
            raise KeyboardInterrupt
        return real(sim, task, seed, i, on_tick)

    monkeypatch.setattr(teleop, "record_demo", fake)


def test_ctrl_c_keeps_every_finished_demonstration(tmp_path, monkeypatch, capsys):
    _interrupt_at(monkeypatch, 2)
    assert record(tmp_path, n=5) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == f"lfd-ds record: interrupted; saved the 2 finished of 5 demonstrations to " \
                      f"{tmp_path / 'retreat.npz'}"
    d = load_demos(tmp_path / "retreat.npz")
    assert len(d) == 2 and d.extra["interrupted"] is True and d.extra["n_requested"] == 5
    assert [p.name for p in tmp_path.iterdir()] == ["retreat.npz"]   # no temporary file left


def test_ctrl_c_never_replaces_a_full_recording(tmp_path, monkeypatch, capsys):
    assert record(tmp_path, n=2) == 0
    before = (tmp_path / "retreat.npz").read_bytes()
    _interrupt_at(monkeypatch, 1)
    assert record(tmp_path, n=3, seed=6) == 130
    assert (tmp_path / "retreat.npz").read_bytes() == before
    assert len(load_demos(tmp_path / "retreat.partial.npz")) == 1
    assert "retreat.partial.npz" in capsys.readouterr().err


def test_ctrl_c_before_the_first_demonstration_writes_nothing(tmp_path, monkeypatch, capsys):
    _interrupt_at(monkeypatch, 0)
    assert record(tmp_path, n=3) == 130
    assert "nothing written" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_bad_arguments_are_one_line_errors(tmp_path, capsys):
    assert record(tmp_path, task="no-such-task") == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no such task" in err
    assert record(tmp_path, n=0) == 1
    assert "--n" in capsys.readouterr().err
