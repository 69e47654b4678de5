"""``lfd-ds plot`` and ``plot_field``: 2-D and 3-D figures from model files."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_ds import SEDS, cli
from lfd_ds.ds.plots import plot_field
from lfd_ds.errors import DataError
from lfd_ds.plotting import pyplot
from lfd_ds.testing import demos_2d, demos_3d

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("plot")
    d2, d3 = demos_2d(n=3), demos_3d(n=5)
    SEDS().fit_demos(d2).save(root / "m2.json")
    SEDS().fit_demos(d3).save(root / "m3.json")
    d2.save(root / "d2.npz")
    d3.save(root / "d3.npz")
    return root


@pytest.mark.parametrize("dim", [2, 3])
def test_plot_command_writes_a_png(files, tmp_path, capsys, dim):
    out = tmp_path / f"field{dim}.png"
    args = ["plot", str(files / f"m{dim}.json"), "--demos", str(files / f"d{dim}.npz"), "--out", str(out)]
    assert cli.main(args) == 0
    assert out.read_bytes()[:8] == PNG and out.stat().st_size > 10_000
    assert str(out) in capsys.readouterr().out


def test_plot_command_defaults_next_to_the_model(files):
    assert cli.main(["plot", str(files / "m2.json")]) == 0
    assert (files / "m2.png").read_bytes()[:8] == PNG


def test_plot_command_refuses_a_bad_model_file(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    assert cli.main(["plot", str(bad)]) == 1
    assert "not valid JSON" in capsys.readouterr().err


def test_plot_field_draws_into_given_axes(files):
    from lfd_ds.ds import load_model

    plt = pyplot()
    m2, m3 = load_model(files / "m2.json"), load_model(files / "m3.json")
    fig, ax = plt.subplots()
    assert plot_field(m2, demos=demos_2d(n=2), ax=ax) is fig
    assert len(ax.lines) > m2.n_components_          # ellipses + demonstrations + attractor
    fig3 = plot_field(m3)
    assert len(fig3.axes) == 3 and "xz" in fig3.axes[1].get_title()
    with pytest.raises(DataError, match="expected 3 axes"):
        plot_field(m3, ax=ax)
    with pytest.raises(DataError, match=r"shape \(T, 2\)"):
        plot_field(m2, demos=[np.zeros((5, 3))])
    plt.close("all")
