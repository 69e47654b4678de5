"""Pictures of a session: the Fig. 13-like time series and the 3-D TCP path.

* :func:`plot_session_axes` / :func:`plot_session`: forces (the F/T force the controller read;
  the person's force dashed, which the controller never sees), h and the tank energy, the
  beliefs, desired and real velocities, with guidance phases shaded green, disturbances red and
  the robot's role on top, as in Fig. 13 of Khoramshahi & Billard (2020);
* :func:`plot_path3d`: the TCP path, coloured by phase, over the demonstrations (faint) with the
  attractors.

Each is a function of the :class:`~lfd_ds.experiments.result.SessionResult` alone (its
configuration included); files are written atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lfd_ds.errors import ConfigError
from lfd_ds.plotting import pyplot, save_figure

__all__ = ["plot_session", "plot_session_axes", "plot_path3d", "roles", "ROLES", "TASK_COLORS", "task_color"]

#: Colours of the tasks in every picture.
TASK_COLORS = {"null": "0.6", "retreat": "tab:blue", "reach-left": "tab:orange", "reach-right": "tab:green"}
_FALLBACK = ["tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"]
#: Roles of the robot (Sec. 6.3), in the order of :func:`roles`' codes.
ROLES = ("stiff leader", "compliant", "passive follower", "proactive follower")
_ROLE_COLORS = ("0.85", "#fde0a0", "#f6a96b", "#7fc97f")


def task_color(name: str, k: int = 0) -> str:
    """The colour of task ``name`` in every picture (``k``: its index, for unknown names; None: no
    task, a point goal)."""
    if name is None:
        return "0.35"
    return TASK_COLORS.get(name, _FALLBACK[k % len(_FALLBACK)])


def roles(res) -> np.ndarray:
    """The robot's role per tick (codes into :data:`ROLES`), from what the controller knows.

    stiff leader: h < 0.1; proactive follower: h >= 0.1, a sensed force above 2 N and a task
    velocity above 2 cm/s within 60 degrees of it (the task helps the person); passive follower:
    h >= 0.9 otherwise; compliant: the rest (h rising or decaying).
    """
    h = np.nan_to_num(res.h, nan=1.0)
    F = res.force_sensed
    xt = res.x_dot_task
    fn = np.linalg.norm(F, axis=1)
    tn = np.linalg.norm(xt, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.einsum("ij,ij->i", F, xt) / (fn * tn)
    out = np.where(h < 0.1, 0, np.where(h >= 0.9, 2, 1))
    pro = (h >= 0.1) & (fn > 2.0) & (tn > 0.02) & (np.nan_to_num(cos) > 0.5)
    return np.where(pro, 3, out)


def _shade(ax, res) -> None:
    for p in res.phases:
        if p["kind"] == "guidance":
            ax.axvspan(p["start"], p["end"], color="tab:green", alpha=0.12, lw=0)
    for d in res.trial.disturbances:
        ax.axvspan(d.start, max(d.end, d.start + 0.08), color="tab:red", alpha=0.25, lw=0)


def plot_session_axes(res, axes=None):
    """Draw the Fig. 13-like time series of a session into five stacked axes and return them.

    Parameters
    ----------
    res : SessionResult
    axes : sequence of 5 matplotlib Axes, optional
        Role bar, forces, h and E, beliefs, velocities; made in a new figure when omitted.

    Returns
    -------
    ndarray of Axes, shape (5,)
    """
    plt = pyplot()
    t = res.t
    if axes is None:
        _, axes = plt.subplots(5, 1, figsize=(12, 11), sharex=True,
                               gridspec_kw={"height_ratios": [0.35, 1.3, 1, 1, 1.3]})
    axes = np.asarray(axes).reshape(-1)
    if axes.shape != (5,):
        raise ConfigError(f"axes: expected 5 axes (role, force, h, beliefs, velocity), found {axes.shape[0]}")
    ax_role, ax_f, ax_h, ax_b, ax_v = axes
    fig = ax_role.figure
    # roles and phase names
    r = roles(res)
    for code, (name, col) in enumerate(zip(ROLES, _ROLE_COLORS, strict=True)):
        mask = r == code
        if np.any(mask):
            ax_role.fill_between(t, 0, 1, where=mask, color=col, step="post", lw=0, label=name)
    gi = 0
    for p in res.phases:
        up = p["kind"] == "guidance" and gi % 2 == 1
        gi += p["kind"] == "guidance"
        ax_role.text(0.5 * (p["start"] + p["end"]), 1.4 if up else 1.05, p["name"].split(" (")[0],
                     ha="center", va="bottom", fontsize=7.5, clip_on=False)
    ax_role.set_ylim(0, 1)
    ax_role.set_yticks([])
    ax_role.set_ylabel("role", rotation=0, ha="right", va="center")
    ax_role.legend(loc="upper left", bbox_to_anchor=(1.0, 1.6), fontsize=7, frameon=False)
    # forces
    for i, (ax_name, col) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"), strict=True)):
        ax_f.plot(t, res.force_sensed[:, i], color=col, lw=0.7,
                  label=f"F_e,{ax_name} (F/T, controller input)")
    ax_f.plot(t, np.linalg.norm(res.force_human, axis=1), color="k", lw=1.0, ls="--",
              label="|F| of the person (not seen by the controller)")
    lim = max(25.0, float(np.nanpercentile(np.abs(res.force_sensed), 99.9)) * 1.1)
    ax_f.set_ylim(-lim, lim)
    ax_f.set_ylabel("force (N)")
    # h and E
    if np.all(np.isnan(res.h)):
        ax_h.text(0.5, 0.5, "no guidance detection (every force passes)", transform=ax_h.transAxes,
                  ha="center", va="center", color="0.4")
    else:
        ax_h.plot(t, res.h, color="tab:blue", lw=1.2, label="h")
    ax_h.set_ylim(-0.05, 1.08)
    ax_h.set_ylabel("h")
    if not np.all(np.isnan(res.energy)) and res.config.has_detector:
        det = res.config.detector
        ax_e = ax_h.twinx()
        ax_e.plot(t, res.energy, color="k", lw=0.9, label="tank energy E")
        ax_e.axhline(det["trigger"], color="k", ls=":", lw=0.7)
        ax_e.axhline(det["tank_size"], color="k", ls="--", lw=0.7)
        ax_e.set_ylim(-0.2, det["tank_size"] * 1.08)
        ax_e.set_ylabel("E (J); E_t dotted, E_m dashed", fontsize=8)
        lines = ax_h.get_lines()[:1] + ax_e.get_lines()[:1]
        ax_h.legend(lines, [ln.get_label() for ln in lines], loc="upper left", bbox_to_anchor=(1.06, 1),
                    fontsize=8, frameon=False)
    # beliefs
    for k, name in enumerate(res.task_names):
        ax_b.plot(t, res.beliefs[:, k], color=task_color(name, k), lw=1.3, ls=":" if name == "null" else "-",
                  label=f"b({name})")
    ax_b.set_ylim(-0.05, 1.08)
    ax_b.set_ylabel("belief")
    # velocities
    for i, (ax_name, col) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"), strict=True)):
        ax_v.plot(t, res.x_dot[:, i], color=col, lw=1.0, label=f"real x'_{ax_name}")
        ax_v.plot(t, res.x_dot_desired[:, i], color=col, lw=0.8, ls="--", label=f"desired x'_d,{ax_name}")
    ax_v.set_ylabel("velocity (m/s)")
    ax_v.set_xlabel("time (s)")
    for ax in axes:
        _shade(ax, res)
        ax.set_xlim(t[0], t[-1] + res.dt)
    for ax in (ax_f, ax_b, ax_v):
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1), fontsize=7.5, frameon=False)
    ax_f.grid(alpha=0.3)
    ax_v.grid(alpha=0.3)
    targets = res.metrics.targets if res.metrics is not None else {}
    behaviour = [e.ok for k, e in targets.items() if k != "real_time_factor" and e.ok is not None]
    verdict = ("" if not behaviour else
               "; interaction targets " + ("met" if all(behaviour) else "MISSED"))
    fig.suptitle(f"session '{res.scenario.name}' (seed {res.seed}), controller {res.controller}: "
                 f"green = guidance (person in contact), red = disturbance{verdict}", fontsize=10)
    fig.tight_layout()
    return axes


def plot_session(res, path: str | Path, dpi: int = 110) -> Path:
    """Write the Fig. 13-like time series of a session (:func:`plot_session_axes`) to ``path``."""
    axes = plot_session_axes(res)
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
