"""Figures of learned fields: streamlines, demonstrations and the mixture's ellipses.

2-D models are drawn on one axes; 3-D models on three planes through the attractor
(xy, xz, yz), each showing the in-plane components of f on that plane, the projected
demonstrations and the projected 2-sigma ellipses of the position mixture.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lfd_ds.ds.gmm_ds import GMMDS
from lfd_ds.errors import DataError
from lfd_ds.plotting import pyplot

__all__ = ["plot_field"]

_PLANES = ((0, 1), (0, 2), (1, 2))
_AXES = "xyz"


def _field_of(model):
    ds = model if isinstance(model, GMMDS) else getattr(model, "ds_", None)
    if ds is None and callable(model) and getattr(model, "attractor", None) is not None:
        return model, None
    if ds is None:
        raise DataError(f"plot_field: expected a fitted model or a DS, found {type(model).__name__}")
    return ds, ds


def _demo_arrays(demos) -> list[np.ndarray]:
    if demos is None:
        return []
    if hasattr(demos, "positions"):           # one Demonstration
        return [np.asarray(demos.positions, float)]
    out = []
    for d in demos:
        out.append(np.asarray(getattr(d, "positions", d), float))
    return out


def _limits(model, ds, demos: list[np.ndarray], att: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pts = [att[None]] + demos
    training = getattr(model, "training_", None) or {}
    if "box_min" in training:
        pts += [np.asarray(training["box_min"], float)[None], np.asarray(training["box_max"], float)[None]]
    elif ds is not None:
        sig = np.sqrt(np.diagonal(ds.covariances, axis1=1, axis2=2))
        pts += [ds.means - 2 * sig, ds.means + 2 * sig]
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    span = np.maximum(hi - lo, 0.3 * float(np.max(hi - lo)) + 1e-12)
    centre = (lo + hi) / 2
    return centre - 0.6 * span, centre + 0.6 * span


def _ellipse(mean2: np.ndarray, cov2: np.ndarray, n: int = 60) -> np.ndarray:
    w, U = np.linalg.eigh(cov2)
    t = np.linspace(0, 2 * np.pi, n)
    return mean2[:, None] + U @ (2.0 * np.sqrt(np.maximum(w, 0))[:, None] * np.vstack([np.cos(t), np.sin(t)]))


def _draw_plane(ax, predict, ds, demos, att, lo, hi, plane, grid, density, ellipses, dim):
    i, j = plane
    gx, gy = np.linspace(lo[i], hi[i], grid), np.linspace(lo[j], hi[j], grid)
    XX, YY = np.meshgrid(gx, gy)
    pts = np.tile(att, (grid * grid, 1))
    pts[:, i], pts[:, j] = XX.ravel(), YY.ravel()
    F = np.asarray(predict(pts), float)
    U, V = F[:, i].reshape(XX.shape), F[:, j].reshape(XX.shape)
    ax.streamplot(gx, gy, U, V, color="0.55", density=density, linewidth=0.7, arrowsize=0.7)
    if ellipses and ds is not None:
        for k in range(ds.n_components):
            e = _ellipse(ds.means[k, [i, j]], ds.covariances[k][np.ix_([i, j], [i, j])])
            ax.plot(e[0], e[1], color="tab:green", lw=0.8, alpha=0.8)
    for x in demos:
        ax.plot(x[:, i], x[:, j], color="tab:red", lw=1.0, alpha=0.8)
        ax.plot(x[0, i], x[0, j], "o", color="tab:red", ms=2.5)
    ax.plot(att[i], att[j], marker="*", color="k", ms=10, ls="none")
    ax.set_xlim(lo[i], hi[i])
    ax.set_ylim(lo[j], hi[j])
    ax.set_aspect("equal", adjustable="box")
    if dim > 1:
        ax.set_xlabel(_AXES[i] if dim <= 3 else f"x{i}")
        ax.set_ylabel(_AXES[j] if dim <= 3 else f"x{j}")


def plot_field(model, demos=None, ax=None, grid: int = 60, density: float = 1.2, ellipses: bool = True,
               title: str | None = None):
    """Streamlines of a learned field with the demonstrations and the mixture's ellipses.

    Parameters
    ----------
    model : SEDS, GMMDS or a DS callable with ``attractor``
        d = 2, or d = 3 (three planes through the attractor).
    demos : DemoSet, Demonstration or sequence of (T, d) arrays, optional
        Drawn in red (start points as dots).
    ax : matplotlib Axes or sequence of 3 Axes, optional
        Where to draw; a new figure by default.
    grid : int
        Grid points per axis for the streamlines.
    density : float
        ``streamplot`` density.
    ellipses : bool
        Draw the 2-sigma ellipses of the position mixture (green).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    predict, ds = _field_of(model)
    att = np.asarray(getattr(model, "attractor", None) if ds is None else ds.attractor, float)
    dim = int(att.shape[0])
    if dim not in (2, 3):
        raise DataError(f"plot_field: expected a 2-D or 3-D model, found d = {dim}")
    arrays = _demo_arrays(demos)
    for x in arrays:
        if x.ndim != 2 or x.shape[1] != dim:
            raise DataError(f"plot_field: expected demonstrations of shape (T, {dim}), found {x.shape}")
    lo, hi = _limits(model, ds, arrays, att)
    plt = pyplot()
    planes = _PLANES[:1] if dim == 2 else _PLANES
    if ax is None:
        fig, axes = plt.subplots(1, len(planes), figsize=(5.2 * len(planes), 4.8), squeeze=False)
        axes = list(axes.ravel())
    else:
        axes = list(ax) if isinstance(ax, (Sequence, np.ndarray)) else [ax]
        if len(axes) != len(planes):
            raise DataError(f"plot_field: expected {len(planes)} axes for a {dim}-D model, found {len(axes)}")
        fig = axes[0].figure
    for a, plane in zip(axes, planes, strict=True):
        _draw_plane(a, predict, ds, arrays, att, lo, hi, plane, grid, density, ellipses, dim)
        if dim == 3:
            a.set_title(f"{_AXES[plane[0]]}{_AXES[plane[1]]} plane through x*", fontsize=9)
    if title:
        fig.suptitle(title)
    return fig
