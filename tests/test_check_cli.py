"""``lfd-ds check``: exit 0 for a certified file, 1 for a failing or bad one (one line)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lfd_ds import SEDS, cli
from lfd_ds.ds.model_io import content_hash
from lfd_ds.testing import demos_2d


@pytest.fixture(scope="module")
def good_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("models") / "spiral.json"
    SEDS().fit_demos(demos_2d(n=4)).save(path)
    return path


def _edited(good_file, tmp_path, edit, fix_hash=True):
    content = json.loads(good_file.read_text())
    edit(content)
    if fix_hash:
        content["sha256"] = content_hash(content)
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(content))
    return path


def test_certified_file_exits_0(good_file, capsys):
    assert cli.main(["check", str(good_file)]) == 0
    out = capsys.readouterr().out
    assert "stability certificate: CERTIFIED" in out and "[ok] rollouts from random points" in out


def test_unstable_file_prints_the_report_and_exits_1(good_file, tmp_path, capsys):
    def destabilise(c):
        att = np.array(c["ds"]["attractor"])
        c["ds"]["A"][0] = [[0.5, 0.0], [0.0, 0.5]]
        c["ds"]["b"][0] = (-0.5 * att).tolist()

    path = _edited(good_file, tmp_path, destabilise)
    assert cli.main(["check", str(path)]) == 1
    out = capsys.readouterr().out
    assert "NOT CERTIFIED" in out and "[FAIL] A_k^T P + P A_k" in out


def test_wrong_offset_exits_1(good_file, tmp_path, capsys):
    path = _edited(good_file, tmp_path, lambda c: c["ds"]["b"][0].__setitem__(0, 1.0))
    assert cli.main(["check", str(path)]) == 1
    assert "[FAIL] b_k = -A_k x*" in capsys.readouterr().out


@pytest.mark.parametrize("kind", ["tampered", "truncated", "missing", "not json"])
def test_bad_file_is_one_line_and_exit_1(good_file, tmp_path, capsys, kind):
    if kind == "tampered":
        path = _edited(good_file, tmp_path, lambda c: c["ds"]["P"][0].__setitem__(0, 2.0), fix_hash=False)
    elif kind == "truncated":
        path = tmp_path / "t.json"
        path.write_text(good_file.read_text()[:500])
    elif kind == "missing":
        path = tmp_path / "absent.json"
    else:
        path = tmp_path / "x.json"
        path.write_text("hello")
    assert cli.main(["check", str(path)]) == 1
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert captured.out == "" and len(err.splitlines()) == 1 and err.startswith("lfd-ds check: error:")
    assert "Traceback" not in err


def test_several_files_fail_if_one_fails(good_file, tmp_path, capsys):
    def destabilise(c):
        c["ds"]["A"][0] = [[0.5, 0.0], [0.0, 0.5]]
        c["ds"]["b"][0] = (-0.5 * np.array(c["ds"]["attractor"])).tolist()

    bad = _edited(good_file, tmp_path, destabilise)
    assert cli.main(["check", str(good_file), str(bad), "--seed", "3"]) == 1
    out = capsys.readouterr().out
    assert f"{good_file}:" in out and "CERTIFIED" in out and "NOT CERTIFIED" in out
