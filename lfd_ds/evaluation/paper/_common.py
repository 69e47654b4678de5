"""Shared pieces of the figure reproductions: phase shading, the energy/h panel, metrics, JSON hygiene."""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from lfd_ds._io import to_jsonable
from lfd_ds.experiments.report.layout import shade_windows, tank_axes
from lfd_ds.plotting import pyplot as _pyplot
from lfd_ds.plotting import save_figure

FORCE_COLOR = "0.55"           # external force F_e
HUMAN_COLOR = "#1f77b4"        # estimated human force / h


def shade(ax, phases: Iterable[tuple[float, float, str]], alpha: float = 0.12) -> None:
    """Shade ``(start, stop, kind)`` time windows as the session figures do
    (:func:`lfd_ds.experiments.report.layout.shade_windows`)."""
    shade_windows(ax, phases, alpha=alpha)


def energy_panel(ax, t: np.ndarray, energy: np.ndarray, h: np.ndarray, tank_size: float,
                 trigger: float | None = None):
    """h and the tank energy, the session figures' tank panel
    (:func:`lfd_ds.experiments.report.layout.tank_axes`)."""
    return tank_axes(ax, t, h=h, energy=energy, tank_size=tank_size, trigger=trigger)


def style(ax, ylabel: str | None = None, legend: bool = True) -> None:
    """Common axis styling."""
    ax.grid(True, lw=0.3, alpha=0.5)
    if ylabel:
        ax.set_ylabel(ylabel)
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=7, framealpha=0.7, ncol=2)


def mask(t: np.ndarray, start: float, stop: float) -> np.ndarray:
    """Boolean mask of ``start <= t < stop``."""
    return (t >= start - 1e-9) & (t < stop - 1e-9)


def first_time(t: np.ndarray, condition: np.ndarray, after: float = -math.inf) -> float:
    """First ``t`` at or after ``after`` where ``condition`` holds; ``inf`` if never."""
    idx = np.flatnonzero(condition & (t >= after - 1e-9))
    return float(t[idx[0]]) if idx.size else math.inf


def rms(x: np.ndarray) -> float:
    """Root mean square over all entries (0 for an empty array)."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else 0.0


def norms(X: np.ndarray) -> np.ndarray:
    """Row norms of (T, d), or absolute values of (T,)."""
    X = np.asarray(X, dtype=float)
    return np.abs(X) if X.ndim == 1 else np.linalg.norm(X, axis=1)


def human_effort(t: np.ndarray, force: np.ndarray, velocity: np.ndarray, start: float, stop: float) -> dict:
    """Effort of the human over ``[start, stop)``.

    Returns ``work`` (J, ``int F^T x' dt``: energy the human injects), ``impulse`` (N s,
    ``int ||F|| dt``), ``mean_force`` and ``peak_force`` (N).
    """
    m = mask(t, start, stop)
    dt = float(t[1] - t[0])
    F = np.atleast_2d(force.T).T[m]
    V = np.atleast_2d(velocity.T).T[m]
    fn = norms(F)
    return {"work": float(np.sum(F * V) * dt), "impulse": float(np.sum(fn) * dt),
            "mean_force": float(np.mean(fn)) if fn.size else 0.0,
            "peak_force": float(np.max(fn)) if fn.size else 0.0}


def tracking_error(t: np.ndarray, x: np.ndarray, x_clean: np.ndarray,
                   windows: Iterable[tuple[float, float]]) -> dict:
    """What the disturbances did to the motion: ``||x - x_clean||`` (m) over the given windows.

    ``x_clean`` is the same closed loop (same controller, same human) without the disturbances.
    Returns the ``max`` and ``rms`` over all windows.
    """
    m = np.zeros(t.shape, dtype=bool)
    for start, stop in windows:
        m |= mask(t, start, stop)
    e = norms(np.asarray(x, dtype=float) - np.asarray(x_clean, dtype=float))[m]
    return {"max": float(np.max(e)) if e.size else 0.0, "rms": rms(e)}


def clean(obj):
    """Make ``obj`` JSON-safe: numpy scalars to Python, non-finite floats to None, 6 significant digits."""

    return to_jsonable(obj, digits=6)


def save(fig, path) -> Path:
    """Write ``fig`` atomically as PNG and close it."""

    return save_figure(fig, path, dpi=130)


def pyplot():
    """Headless matplotlib."""

    return _pyplot()
