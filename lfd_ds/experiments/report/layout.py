"""The one layout of the robot-experiment figures: stacked time-series panels over a shared time axis.

The paper's robot figures (Figs. 11-13 of Khoramshahi & Billard 2020) and every session figure
are built from the same panels, each a function ``panel(ax, res)`` of a
:class:`~lfd_ds.experiments.result.SessionResult`, drawn over the same phase shading (guidance
green, disturbances red):

==============  ===========================================================================
``role``        the robot's role per tick (stiff leader, compliant, passive, proactive follower)
                with the phase names above it
``force``       the F/T force the controller read, per axis; the person's force dashed
``torque``      the F/T moment, per axis; the person's moment dashed (6-D runs)
``tank``        h and the tank energy E, with E_t and E_m
``beliefs``     the beliefs of the task adaptation
``velocity``    desired and real velocity, per axis in one panel
``velocity_x``  one axis: desired ``x_d'``, task (DS) ``x_t'``, admittance ``x_a'`` and real
``velocity_y``  (Fig. 12's per-axis profiles, showing the command pass from one to the other)
``velocity_z``
``position``    displacement of the TCP from its start, per axis and its norm (Fig. 11)
``angular``     desired, orientation-DS and rotational-admittance angular velocity (6-D runs)
``orientation`` the tool's angle from its nominal orientation and from the person's wanted one
==============  ===========================================================================

:data:`LAYOUTS` names the panel stacks of the paper's figures; :func:`layout_for` picks the stack
of a run from what it has (task adaptation: Fig. 13; one DS: Fig. 12; the null DS: Fig. 11; a
rotational record adds the torque, angular-velocity and orientation panels), and :func:`draw`
stacks any list of panels into a figure.

The drawing primitives under the panels work on plain arrays, so the paper's simulated figures
(:mod:`lfd_ds.evaluation.paper`, Figs. 5-8) draw with them too: :func:`shade_windows` (guidance
green, disturbance red, the colours :data:`GUIDANCE_COLOR` and :data:`DISTURBANCE_COLOR`) and
:func:`tank_axes` (h and the tank energy E with E_t and E_m on a twin axis).
"""

from __future__ import annotations

import math

import numpy as np

from lfd_ds.errors import ConfigError
from lfd_ds.plotting import pyplot

__all__ = ["LAYOUTS", "PANELS", "HEIGHTS", "ROTATIONAL_PANELS", "layout_for", "draw", "shade", "roles",
           "ROLES", "TASK_COLORS", "task_color", "AXIS_COLORS", "figure_size", "shade_windows", "tank_axes",
           "GUIDANCE_COLOR", "DISTURBANCE_COLOR", "PHASE_ALPHA"]

#: Colours of the tasks in every picture.
TASK_COLORS = {"null": "0.6", "retreat": "tab:blue", "reach-left": "tab:orange", "reach-right": "tab:green"}
_FALLBACK = ["tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"]
#: Roles of the robot (Sec. 6.3), in the order of :func:`roles`' codes.
ROLES = ("stiff leader", "compliant", "passive follower", "proactive follower")
_ROLE_COLORS = ("0.85", "#fde0a0", "#f6a96b", "#7fc97f")
#: Colours of the x, y, z components.
AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")
#: Shading of the time windows: a person in contact (green) and a disturbance (red).
GUIDANCE_COLOR = "tab:green"
DISTURBANCE_COLOR = "tab:red"
#: Default opacity of each kind of window.
PHASE_ALPHA = {"guidance": 0.12, "disturbance": 0.25}
_PHASE_COLORS = {"guidance": GUIDANCE_COLOR, "disturbance": DISTURBANCE_COLOR}

#: Panel stacks of the paper's robot figures (Figs. 11, 12, 13).
LAYOUTS = {
    "fig11": ("role", "force", "tank", "velocity", "position"),
    "fig12": ("role", "force", "tank", "velocity_x", "velocity_y", "velocity_z"),
    "fig13": ("role", "force", "tank", "beliefs", "velocity"),
}
#: Panels added for a run with a rotational record (6-D).
ROTATIONAL_PANELS = ("torque", "angular", "orientation")
#: Relative heights of the panels.
HEIGHTS = {"role": 0.35, "force": 1.3, "torque": 1.0, "tank": 1.0, "beliefs": 1.0, "velocity": 1.3,
           "velocity_x": 0.9, "velocity_y": 0.9, "velocity_z": 0.9, "position": 0.9, "angular": 1.0,
           "orientation": 0.9}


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


def shade_windows(ax, windows, alpha: float | None = None) -> None:
    """Shade ``(start, stop, kind)`` time windows, kind ``"guidance"`` (green) or ``"disturbance"``
    (red), at ``alpha`` (default :data:`PHASE_ALPHA` of the kind)."""
    for start, stop, kind in windows:
        if kind not in _PHASE_COLORS:
            raise ConfigError(f"window kind: expected one of {sorted(_PHASE_COLORS)}, found {kind!r}")
        a = PHASE_ALPHA[kind] if alpha is None else alpha
        ax.axvspan(start, stop, color=_PHASE_COLORS[kind], alpha=a, lw=0)


def shade(ax, res) -> None:
    """Guidance phases green, disturbances (forces and moments) red (:func:`shade_windows`)."""
    windows = [(p["start"], p["end"], "guidance") for p in res.phases if p["kind"] == "guidance"]
    windows += [(d.start, max(d.end, d.start + 0.08), "disturbance")
                for d in (*res.trial.disturbances, *getattr(res.trial, "torque_disturbances", ()))]
    shade_windows(ax, windows)


def tank_axes(ax, t, *, h, energy, tank_size: float, trigger: float | None = None):
    """h on ``ax`` (blue, [0, 1]) and the tank energy E on a twin axis (black), with E_m dashed and
    E_t dotted: the tank panel of every figure. Returns ``(ax, ax_energy)``."""
    ax.plot(t, h, color="tab:blue", lw=1.2, label="h")
    ax.set_ylim(-0.05, 1.08)
    ax.set_ylabel("h")
    ax_e = ax.twinx()
    ax_e.plot(t, energy, color="k", lw=0.9, label="tank energy E")
    if trigger is not None:
        ax_e.axhline(trigger, color="k", ls=":", lw=0.7)
    ax_e.axhline(tank_size, color="k", ls="--", lw=0.7)
    ax_e.set_ylim(-0.05 * tank_size, tank_size * 1.08)
    ax_e.set_ylabel("E (J); E_t dotted, E_m dashed", fontsize=8)
    return ax, ax_e


def _legend(ax, **kw) -> None:
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1), fontsize=7.5, frameon=False, **kw)


# -- the panels -------------------------------------------------------------------------------
def role_panel(ax, res) -> None:
    t = res.t
    r = roles(res)
    for code, (name, col) in enumerate(zip(ROLES, _ROLE_COLORS, strict=True)):
        mask = r == code
        if np.any(mask):
            ax.fill_between(t, 0, 1, where=mask, color=col, step="post", lw=0, label=name)
    gi = 0
    for p in res.phases:
        up = p["kind"] == "guidance" and gi % 2 == 1
        gi += p["kind"] == "guidance"
        ax.text(0.5 * (p["start"] + p["end"]), 1.4 if up else 1.05, p["name"].split(" (")[0],
                ha="center", va="bottom", fontsize=7.5, clip_on=False)
    ax.set_ylim(0, 1)
    ax.set_yticks([])
    ax.set_ylabel("role", rotation=0, ha="right", va="center")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.6), fontsize=7, frameon=False)


def _wrench_panel(ax, t, sensed, person, *, symbol: str, source: str, unit: str, floor: float) -> None:
    """Sensed components per axis, the person's norm dashed, a symmetric range of at least ``floor``."""
    for i, (name, col) in enumerate(zip("xyz", AXIS_COLORS, strict=True)):
        ax.plot(t, sensed[:, i], color=col, lw=0.7, label=f"{symbol}_e,{name} ({source})")
    ax.plot(t, np.linalg.norm(person, axis=1), color="k", lw=1.0, ls="--",
            label=f"|{symbol}| of the person (not seen by the controller)")
    lim = max(floor, float(np.nanpercentile(np.abs(sensed), 99.9)) * 1.1)
    ax.set_ylim(-lim, lim)
    ax.set_ylabel(unit)
    ax.grid(alpha=0.3)
    _legend(ax)


def force_panel(ax, res) -> None:
    _wrench_panel(ax, res.t, res.force_sensed, res.force_human, symbol="F",
                  source="F/T, controller input", unit="force (N)", floor=25.0)


def torque_panel(ax, res) -> None:
    if res.torque_sensed is None:
        _empty(ax, "no moment record (wrench = force)")
        return
    _wrench_panel(ax, res.t, res.torque_sensed, res.torque_human, symbol="tau", source="F/T",
                  unit="moment (N m)", floor=5.0)


def tank_panel(ax, res) -> None:
    has_h = not np.all(np.isnan(res.h))
    if not has_h or np.all(np.isnan(res.energy)) or not res.config.has_detector:
        if has_h:                                   # a fixed admittance: h = 1, no tank
            ax.plot(res.t, res.h, color="tab:blue", lw=1.2, label="h")
        else:
            _empty(ax, "no guidance detection (every force passes)")
        ax.set_ylim(-0.05, 1.08)
        ax.set_ylabel("h")
        return
    det = res.config.detector
    ax, ax_e = tank_axes(ax, res.t, h=res.h, energy=res.energy, tank_size=det["tank_size"],
                         trigger=det["trigger"])
    lines = ax.get_lines()[:1] + ax_e.get_lines()[:1]
    ax.legend(lines, [ln.get_label() for ln in lines], loc="upper left", bbox_to_anchor=(1.06, 1),
              fontsize=8, frameon=False)


def belief_panel(ax, res) -> None:
    t = res.t
    for k, name in enumerate(res.task_names):
        ax.plot(t, res.beliefs[:, k], color=task_color(name, k), lw=1.3, ls=":" if name == "null" else "-",
                label=f"b({name})")
    ax.set_ylim(-0.05, 1.08)
    ax.set_ylabel("belief")
    _legend(ax)


def velocity_panel(ax, res) -> None:
    t = res.t
    for i, (name, col) in enumerate(zip("xyz", AXIS_COLORS, strict=True)):
        ax.plot(t, res.x_dot[:, i], color=col, lw=1.0, label=f"real x'_{name}")
        ax.plot(t, res.x_dot_desired[:, i], color=col, lw=0.8, ls="--", label=f"desired x'_d,{name}")
    ax.set_ylabel("velocity (m/s)")
    ax.grid(alpha=0.3)
    _legend(ax)


def axis_velocity_panel(ax, res, i: int) -> None:
    """One axis of Fig. 12: desired, task (DS), admittance and real velocity."""
    t = res.t
    name = "xyz"[i]
    ax.plot(t, res.x_dot_task[:, i], color="tab:green", lw=1.0, label=f"DS x'_t,{name}")
    ax.plot(t, res.x_dot_admittance[:, i], color="tab:orange", lw=1.0, label=f"admittance x'_a,{name}")
    ax.plot(t, res.x_dot_desired[:, i], color="k", lw=1.1, ls="--", label=f"desired x'_d,{name}")
    ax.plot(t, res.x_dot[:, i], color="tab:blue", lw=0.7, alpha=0.8, label=f"real x'_{name}")
    ax.set_ylabel(f"x'_{name} (m/s)")
    ax.grid(alpha=0.3)
    _legend(ax)


def position_panel(ax, res) -> None:
    t = res.t
    dx = res.x - res.x[0]
    for i, (name, col) in enumerate(zip("xyz", AXIS_COLORS, strict=True)):
        ax.plot(t, 100 * dx[:, i], color=col, lw=1.0, label=f"x_{name} - x_{name}(0)")
    ax.plot(t, 100 * np.linalg.norm(dx, axis=1), color="k", lw=1.0, ls="--", label="|x - x(0)|")
    ax.set_ylabel("displacement (cm)")
    ax.grid(alpha=0.3)
    _legend(ax)


def angular_panel(ax, res) -> None:
    t = res.t
    if res.angular_velocity is None:
        _empty(ax, "no rotational record")
        return
    w = np.linalg.norm
    if res.angular_velocity_desired is not None:
        ax.plot(t, w(res.angular_velocity_task, axis=1), color="tab:green", lw=1.0,
                label="|w_t| orientation DS")
        ax.plot(t, w(res.angular_velocity_admittance, axis=1), color="tab:orange", lw=1.0,
                label="|w_a| rotational admittance")
        ax.plot(t, w(res.angular_velocity_desired, axis=1), color="k", lw=1.1, ls="--", label="|w_d| desired")
    ax.plot(t, w(res.angular_velocity, axis=1), color="tab:blue", lw=0.7, label="|w| real")
    ax.set_ylabel("ang. vel. (rad/s)")
    ax.grid(alpha=0.3)
    _legend(ax)


def orientation_panel(ax, res) -> None:
    t = res.t
    if res.orientation is None:
        _empty(ax, "no rotational record")
        return
    q = res.orientation
    ax.plot(t, _angles(q, q[0]), color="k", lw=1.2, label="angle from the nominal orientation")
    for p in res.phases:
        goal = p.get("orientation_goal")
        if goal is not None:
            sel = (t >= p["start"]) & (t <= p["end"])
            ax.plot(t[sel], _angles(q[sel], np.asarray(goal)), color="tab:purple", lw=1.0, ls="--",
                    label=f"angle from the person's wanted one ({p['name']})")
    ax.set_ylabel("angle (deg)")
    ax.grid(alpha=0.3)
    _legend(ax)


def _angles(Q: np.ndarray, q: np.ndarray) -> np.ndarray:
    d = np.abs(Q @ q) / (np.linalg.norm(Q, axis=1) * np.linalg.norm(q))
    return np.degrees(2.0 * np.arccos(np.minimum(1.0, d)))


def _empty(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.4")


#: name -> panel function ``(ax, res)``.
PANELS = {
    "role": role_panel,
    "force": force_panel,
    "torque": torque_panel,
    "tank": tank_panel,
    "beliefs": belief_panel,
    "velocity": velocity_panel,
    "velocity_x": lambda ax, res: axis_velocity_panel(ax, res, 0),
    "velocity_y": lambda ax, res: axis_velocity_panel(ax, res, 1),
    "velocity_z": lambda ax, res: axis_velocity_panel(ax, res, 2),
    "position": position_panel,
    "angular": angular_panel,
    "orientation": orientation_panel,
}


def layout_for(res) -> tuple[str, ...]:
    """The panel stack of a run: :data:`LAYOUTS` ``fig13`` with task adaptation, ``fig12`` with one
    task's DS, ``fig11`` with the null DS; the rotational panels after the force when the run has a
    rotational record."""
    ds = getattr(res.config, "ds", "adaptive")
    panels = LAYOUTS[{"adaptive": "fig13", "task": "fig12", "null": "fig11"}[ds]]
    if getattr(res, "orientation", None) is None:
        return panels
    i = panels.index("tank")
    torque, *rest = ROTATIONAL_PANELS
    return (*panels[:i], torque, *panels[i:], *rest)


def draw(res, panels=None, axes=None, *, title: str | None = None):
    """Draw ``panels`` (names of :data:`PANELS`; default :func:`layout_for`) of a session, stacked.

    Parameters
    ----------
    res : SessionResult
    panels : sequence of str, optional
    axes : sequence of matplotlib Axes, optional
        One per panel, sharing the time axis; made in a new figure when omitted.
    title : str, optional
        The figure's title; default: the scenario, seed, controller and whether the targets held.

    Returns
    -------
    ndarray of Axes, shape (len(panels),)
    """
    panels = tuple(layout_for(res) if panels is None else panels)
    unknown = [p for p in panels if p not in PANELS]
    if unknown or not panels:
        raise ConfigError(f"panels: expected names among {sorted(PANELS)}, found {list(panels)}")
    plt = pyplot()
    if axes is None:
        _, axes = plt.subplots(len(panels), 1, figsize=figure_size(panels), sharex=True,
                               gridspec_kw={"height_ratios": [HEIGHTS[p] for p in panels]})
    axes = np.asarray(axes).reshape(-1)
    if axes.shape != (len(panels),):
        raise ConfigError(f"axes: expected {len(panels)} axes ({', '.join(panels)}), found {axes.shape[0]}")
    t = res.t
    for ax, name in zip(axes, panels, strict=True):
        PANELS[name](ax, res)
        shade(ax, res)
        ax.set_xlim(t[0], t[-1] + res.dt)
    axes[-1].set_xlabel("time (s)")
    fig = axes[0].figure
    fig.suptitle(_title(res) if title is None else title, fontsize=10)
    fig.tight_layout()
    return axes


def _title(res) -> str:
    targets = res.metrics.targets if res.metrics is not None else {}
    behaviour = [e.ok for k, e in targets.items() if k != "real_time_factor" and e.ok is not None]
    verdict = "" if not behaviour else "; interaction targets " + ("met" if all(behaviour) else "MISSED")
    return (f"session '{res.scenario.name}' (seed {res.seed}), controller {res.controller}: "
            f"green = guidance (person in contact), red = disturbance{verdict}")


def figure_size(panels) -> tuple[float, float]:
    """(width, height) in inches for a stack of panels."""
    return 12.0, 1.0 + 2.0 * math.fsum(HEIGHTS[p] for p in panels)
