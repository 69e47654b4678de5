"""Reproductions of Khoramshahi & Billard (2020): the simulations of Figs. 5, 6, 7, 8, 14 and 15, and Fig. 10.

Figure-module protocol
----------------------
Every module listed in :data:`FIGURES` provides

``TITLE``
    one line: what the figure shows;
``PARAMS``
    the default parameters (a JSON-able dict; Appendix A.5 of the paper where it gives them);
``run(seed: int = 0, **params) -> FigureResult``
    the simulation. Keyword arguments override entries of ``PARAMS`` (unknown names raise
    :class:`~lfd_ds.errors.ConfigError`). Every random draw derives from ``seed``;
``plot(result: FigureResult, path) -> pathlib.Path``
    a PNG laid out like the paper's panels, written atomically (``lfd_ds.plotting.save_figure``).

A module that is not part of the build (e.g. ``fig8`` before it lands) is skipped by
:func:`available`. ``lfd-ds paper NAME --out DIR`` writes ``DIR/NAME.png`` and ``DIR/NAME.json``
(:meth:`FigureResult.to_json`). A figure whose ``PARAMS`` has a ``"models"`` entry (fig10: the
trained task models) gets ``models=DIR`` from ``lfd-ds paper --models DIR`` (default ``OUT/models``,
trained there when missing).
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass, field
from typing import Any

from lfd_ds._version import __version__
from lfd_ds.errors import ConfigError

__all__ = ["FIGURES", "FigureResult", "available", "load", "merge_params"]

FIGURES: dict[str, str] = {
    "fig5": "lfd_ds.evaluation.paper.fig5",
    "fig6": "lfd_ds.evaluation.paper.fig6",
    "fig7": "lfd_ds.evaluation.paper.fig7",
    "fig8": "lfd_ds.evaluation.paper.fig8",
    "fig10": "lfd_ds.evaluation.paper.fig10",
    "fig14": "lfd_ds.evaluation.paper.fig14",
    "fig15": "lfd_ds.evaluation.paper.fig15",
}


@dataclass
class FigureResult:
    """What a figure's ``run`` returns.

    Attributes
    ----------
    name : str
        Registry key, e.g. ``"fig6"``.
    title : str
        One line.
    seed : int
        The seed of the run.
    params : dict
        The parameters used (JSON-able).
    numbers : dict
        The figure's key numbers (JSON-able: floats, ints, bools, strings, lists, dicts).
    arrays : dict of str to ndarray
        Time series and grids for plotting and tests.
    summary : list of str
        A few lines for the command line.
    """

    name: str
    title: str
    seed: int
    params: dict
    numbers: dict
    arrays: dict = field(default_factory=dict)
    summary: list = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        """The JSON document written next to the PNG (no arrays)."""

        return {"figure": self.name, "title": self.title, "seed": self.seed, "lfd_ds_version": __version__,
                "params": self.params, "numbers": self.numbers, "summary": list(self.summary)}


def available() -> dict[str, str]:
    """The figures of :data:`FIGURES` whose module exists in this build (name -> module)."""
    out = {}
    for name, module in FIGURES.items():
        try:
            spec = importlib.util.find_spec(module)
        except ModuleNotFoundError:
            spec = None
        if spec is not None:
            out[name] = module
    return out


def load(name: str):
    """Import the module of figure ``name``; ``ConfigError`` if unknown or not in this build."""
    if name not in FIGURES:
        raise ConfigError(f"figure: expected one of {sorted(FIGURES)}, found {name!r}")
    if name not in available():
        raise ConfigError(f"figure {name!r} is not part of this build (module {FIGURES[name]} is missing)")
    return importlib.import_module(FIGURES[name])


def merge_params(defaults: dict, overrides: dict, figure: str) -> dict:
    """``defaults`` updated with ``overrides``; unknown names raise ``ConfigError``."""
    unknown = sorted(set(overrides) - set(defaults))
    if unknown:
        raise ConfigError(f"{figure}: unknown parameter(s) {unknown}; expected some of {sorted(defaults)}")
    return {**defaults, **overrides}
