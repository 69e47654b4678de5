"""Pictures of a session: the time series laid out like the paper's robot figures, and the 3-D TCP path.

* :func:`plot_session_axes` / :func:`plot_session` / :func:`plot_layout_axes`: the stacked panels of
  :mod:`lfd_ds.experiments.report.layout`, the one layout of Figs. 11-13 of Khoramshahi & Billard
  (2020): the robot's role on top, forces (the F/T force the controller read; the person's force
  dashed, which the controller never sees), h and the tank energy, then the beliefs and the
  velocities (Fig. 13), the per-axis desired, DS and admittance velocities (Fig. 12) or the
  velocities and the displacement (Fig. 11), with guidance phases shaded green and disturbances
  red; a 6-D run adds the moments, angular velocities and the orientation;
* :func:`plot_path3d`: the TCP path, coloured by phase, over the demonstrations (faint) with the
  attractors.

Each is a function of the :class:`~lfd_ds.experiments.result.SessionResult` alone (its
configuration included); files are written atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lfd_ds.errors import ConfigError
from lfd_ds.experiments.report.layout import (
    LAYOUTS,
    ROLES,
    TASK_COLORS,
    draw,
    layout_for,
    roles,
    task_color,
)
from lfd_ds.plotting import pyplot, save_figure

__all__ = ["plot_session", "plot_session_axes", "plot_layout_axes", "plot_path3d", "roles", "ROLES",
           "TASK_COLORS", "task_color"]


def plot_session_axes(res, axes=None):
    """Draw the Fig. 13-like time series of a session into five stacked axes and return them
    (:data:`~lfd_ds.experiments.report.layout.LAYOUTS` ``"fig13"``).

    Parameters
    ----------
    res : SessionResult
    axes : sequence of 5 matplotlib Axes, optional
        Role bar, forces, h and E, beliefs, velocities; made in a new figure when omitted.

    Returns
    -------
    ndarray of Axes, shape (5,)
    """
    if axes is not None and np.asarray(axes).reshape(-1).shape != (5,):
        raise ConfigError(f"axes: expected 5 axes (role, force, h, beliefs, velocity), found "
                          f"{np.asarray(axes).reshape(-1).shape[0]}")
    return draw(res, LAYOUTS["fig13"], axes)


def plot_layout_axes(res, panels=None, axes=None):
    """Draw a session with the layout of the paper's figure it reproduces (or ``panels``): Fig. 13
    with task adaptation, Fig. 12 with one DS, Fig. 11 with the null DS, and the torque, angular
    velocity and orientation panels for a 6-D run (:func:`~lfd_ds.experiments.report.layout.layout_for`).

    Returns
    -------
    ndarray of Axes
    """
    return draw(res, layout_for(res) if panels is None else panels, axes)


def plot_session(res, path: str | Path, dpi: int = 110) -> Path:
    """Write the time series of a session (:func:`plot_layout_axes`: the layout of the paper's
    figure it reproduces) to ``path``."""
    axes = plot_layout_axes(res)
    return save_figure(axes[0].figure, path, dpi=dpi)


def plot_path3d(res, path: str | Path, demos: dict | None = None, dpi: int = 110) -> Path:
    """Write the 3-D TCP path over the demonstrations (faint) and the attractors.

    Parameters
    ----------
    res : SessionResult
    path : path
    demos : dict, optional
        task name -> :class:`~lfd_ds.data.demos.DemoSet`, drawn faintly in the task's colour.
    """
    plt = pyplot()
    fig = plt.figure(figsize=(8.5, 7))
    ax = fig.add_subplot(projection="3d")
    names = [n for n in res.task_names if n != "null"]
    for k, name in enumerate(names):
        col = task_color(name, k)
        if demos and name in demos:
            for d in demos[name]:
                P = d.positions
                ax.plot(P[:, 0], P[:, 1], P[:, 2], color=col, lw=0.6, alpha=0.18)
        a = res.attractors[name]
        ax.scatter(*a, marker="*", s=260, color=col, edgecolor="k", zorder=5, label=f"x* {name}")
    x = res.x
    for p in res.phases:
        sel = (res.t >= p["start"]) & (res.t <= p["end"])
        if not np.any(sel):
            continue
        guided = p["kind"] == "guidance"
        ax.plot(x[sel, 0], x[sel, 1], x[sel, 2], color=task_color(p["task"]),
                lw=2.4 if not guided else 1.4, ls=(0, (2, 1.5)) if guided else "-",
                label=f"{p['name']} ({p['start']:.1f}-{p['end']:.1f} s)")
    ax.scatter(*x[0], marker="s", s=50, color="k", label="start")
    for d in res.trial.disturbances:
        i = min(int(np.searchsorted(res.t, d.start)), len(res.t) - 1)
        ax.scatter(*x[i], marker="x", s=45, color="tab:red")
    ax.scatter([], [], [], marker="x", color="tab:red", label="disturbance")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.view_init(elev=22, azim=-60)
    ax.legend(loc="upper left", fontsize=7, frameon=False, bbox_to_anchor=(0.0, 1.02))
    ax.set_title(f"TCP path, session '{res.scenario.name}' (seed {res.seed}); demonstrations faint",
                 fontsize=10)
    return save_figure(fig, path, dpi=dpi)
