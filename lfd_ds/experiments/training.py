"""Task models from demonstrations: the step between ``demos/`` and the certified model files.

``lfd-ds train`` and the proactive-follower session both go through these functions, so a
task is always learned the same way: its demonstrations (``demos/<task>.npz`` by default)
are checked, fitted by :class:`~lfd_ds.ds.seds.SEDS` with its default settings (``fit``
certifies the model or raises :class:`~lfd_ds.errors.StabilityError`), and saved as
``<out>/<task>.json`` (atomic; re-certified when loaded).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from lfd_ds._io import data_dir
from lfd_ds.data.demos import load_demos
from lfd_ds.ds import SEDS, load_model, plot_field
from lfd_ds.errors import DataError
from lfd_ds.plotting import pyplot, save_figure

__all__ = ["TrainResult", "MODEL_SEED", "default_demos_path", "fit_task", "train_task", "ensure_models"]

#: The learner's seed (``random_state``) of the task models the session, the campaign and the paper's
#: figures train: a property of the model set, never of a session's seed, so a models folder holds
#: the same models whichever session filled it (``lfd-ds train --seed`` chooses another set).
MODEL_SEED = 0


@dataclass(frozen=True)
class TrainResult:
    """What :func:`train_task` did, with its timings in seconds."""

    name: str
    n_demos: int
    model_path: Path
    plot_path: Path | None
    fit_s: float
    save_s: float
    plot_s: float

    @property
    def train_s(self) -> float:
        """Fitting (certificate included) plus saving."""
        return self.fit_s + self.save_s


def default_demos_path(name: str) -> Path:
    """``demos/<name>.npz`` in the shipped data folder (see :func:`lfd_ds._io.data_dir`)."""

    return data_dir("demos") / f"{name}.npz"


def fit_task(name: str, demos_path: str | os.PathLike | None = None, seed: int = 0):
    """Fit the certified DS of task ``name``; returns ``(model, demos)``.

    Raises
    ------
    DataError
        If the file is missing or invalid, or holds demonstrations of another task.
    StabilityError
        If the learned DS fails its certificate (nothing is returned).
    """

    path = Path(demos_path) if demos_path is not None else default_demos_path(name)
    demos = load_demos(path)
    if demos.task is not None and demos.task != name:
        raise DataError(f"{path}: expected demonstrations of task {name!r}, found task {demos.task!r}")
    return SEDS(random_state=seed).fit_demos(demos), demos


def train_task(name: str, out_dir: str | os.PathLike, demos_path: str | os.PathLike | None = None,
               seed: int = 0, plot: bool = True) -> TrainResult:
    """Fit, certify and save task ``name`` to ``<out_dir>/<name>.json`` (+ ``<name>.png``)."""

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    model, demos = fit_task(name, demos_path, seed)
    t1 = time.perf_counter()
    model_path = model.save(out / f"{name}.json") or out / f"{name}.json"
    t2 = time.perf_counter()
    plot_path = None
    if plot:
        pyplot()  # headless (Agg) before the figure is made
        plot_path = save_figure(plot_field(model, demos=demos,
                                           title=f"{name}: learned DS over {len(demos)} demonstrations"),
                                out / f"{name}.png")
    t3 = time.perf_counter()
    return TrainResult(name, len(demos), Path(model_path), plot_path, t1 - t0, t2 - t1, t3 - t2)


def ensure_models(out_dir: str | os.PathLike, names: Iterable[str], seed: int = MODEL_SEED,
                  log: Callable[[str], None] | None = None) -> dict:
    """Load ``<out_dir>/<name>.json`` for every task, training the missing ones first.

    Every model is re-certified when it is loaded (:func:`lfd_ds.load_model`).

    Returns
    -------
    dict
        task name -> fitted model (a DS).
    """

    out = Path(out_dir)
    models = {}
    for name in names:
        path = out / f"{name}.json"
        if not path.is_file():
            r = train_task(name, out, seed=seed, plot=False)
            if log:
                log(f"trained {name} from {r.n_demos} demonstrations in {r.train_s:.2f} s -> {path}")
        models[name] = load_model(path)
    return models
