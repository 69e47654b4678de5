"""Fig. 7: the 2-D interaction with the linear DS of eq. 44.

Appendix A.5: ``f(x) = [[-1.5, 1.5], [-2.4, -6]] x`` saturated at 2 m/s, M_a = diag(2, 2),
D_a = diag(4, 4) (admittance and detector), E_m = 2, E_t = 1, P_d = 2, x(0) = (-0.9, -0.6),
dt = 1 ms, eq. 1, perfect tracking. For 3 < t < 6 a simulated human pulls the robot to
(0.5, 0.5) with ``-20 (x - g) - 10 x_r'`` (norm-saturated at 10 N, as in Fig. 6); then the robot
returns to the attractor along the DS, on a different path than before the guidance (the
reactivity of a DS).

The paper's Fig. 7 shows no disturbances; to tell "the same story" as Fig. 6 this reproduction
adds the Fig. 6 disturbances per axis (N(0, 36) noise for t < 2, 10 pulses of 10 N along
(1, 1)/sqrt(2) from t = 9); ``noise_std=0`` and ``pulse_count=0`` remove them.
"""

from __future__ import annotations

import numpy as np

from lfd_ds.actors.signals import GaussianNoise, ImpulseTrain, PDHuman, Zero, schedule
from lfd_ds.ds.analytic import LinearDS
from lfd_ds.evaluation.paper import FigureResult, merge_params
from lfd_ds.evaluation.paper._common import (
    FORCE_COLOR,
    HUMAN_COLOR,
    clean,
    energy_panel,
    first_time,
    human_effort,
    mask,
    norms,
    pyplot,
    save,
    shade,
    style,
    tracking_error,
)
from lfd_ds.experiments.rollout import rollout
from lfd_ds.interaction.admittance import Admittance
from lfd_ds.interaction.controller import MotionComplianceController
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.tuning import predicted_release_time
from lfd_ds.robots.point import PointRobot

TITLE = "2-D interaction with the linear DS of eq. 44: tracking, guidance, return along the DS"

PARAMS = {
    "mass": [2.0, 2.0], "damping": [4.0, 4.0], "tank_size": 2.0, "trigger": 1.0, "dissipation": 2.0,
    "dt": 1e-3, "duration": 10.0, "x0": [-0.9, -0.6], "A": [[-1.5, 1.5], [-2.4, -6.0]],
    "ds_max_speed": 2.0, "composition": "scaled",
    "noise_std": 6.0, "noise_window": [0.0, 2.0],
    "human_goal": [0.5, 0.5], "human_stiffness": 20.0, "human_damping": 10.0, "human_max_force": 10.0,
    "human_window": [3.0, 6.0],
    "pulse_force": 10.0, "pulse_width": 0.005, "pulse_period": 0.05, "pulse_start": 9.0, "pulse_count": 10,
    "return_tolerance": 0.01,
}


def _ds(p: dict) -> LinearDS:
    return LinearDS(p["A"], max_speed=p["ds_max_speed"])


def _controller(p: dict):
    dt = p["dt"]
    det = GuidanceDetector(p["mass"], p["damping"], p["tank_size"], p["trigger"], p["dissipation"], dt)
    return MotionComplianceController(_ds(p), det, Admittance(p["mass"], p["damping"], dt),
                                      composition=p["composition"])


def run(seed: int = 0, **params) -> FigureResult:
    """Simulate Fig. 7; see :data:`PARAMS` (SI units)."""
    p = merge_params(PARAMS, params, "fig7")
    dt, T = p["dt"], p["duration"]
    parts = [(*p["human_window"], PDHuman(p["human_goal"], p["human_stiffness"], p["human_damping"],
                                          p["human_max_force"]))]
    if p["noise_std"] > 0:
        parts.append((*p["noise_window"], GaussianNoise(p["noise_std"], dim=2, dt=dt, seed=seed)))
    if p["pulse_count"] > 0:
        amp = p["pulse_force"] * np.ones(2) / np.sqrt(2.0)
        parts.append(ImpulseTrain(amp, p["pulse_width"], p["pulse_period"], start=p["pulse_start"],
                                  count=p["pulse_count"]))
    force = schedule(*parts)
    r = rollout(_controller(p), PointRobot(p["x0"], dt), force, T)
    r_clean = rollout(_controller(p), PointRobot(p["x0"], dt), schedule(parts[0]), T)
    ref = rollout(_controller(p), PointRobot(p["x0"], dt), Zero(2), T)
    t, h = r.t, r.h
    (n0, n1), (h0, h1) = p["noise_window"], p["human_window"]
    push = mask(t, h0, h1)
    k_end = np.flatnonzero(push)[-1]
    goal = np.asarray(p["human_goal"])
    dist = norms(r.x - goal)
    h_end = float(h[k_end])
    released = first_time(t, h <= 0.0, after=h1) - h1
    back = first_time(t, norms(r.x) <= p["return_tolerance"], after=h1) - h1
    numbers = {
        "tracking_error": tracking_error(t, r.x, r_clean.x, [(n0, h0), (p["pulse_start"], T)]),
        "h_max_noise": float(h[mask(t, n0, n1)].max()),
        "h_max_pulses": float(h[mask(t, p["pulse_start"], T)].max()),
        "h_max_push": float(h[push].max()),
        "detection_time_h09": first_time(t, h >= 0.9, after=h0) - h0,
        "goal_distance_push_end": float(dist[k_end]),
        "goal_distance_min": float(dist[push].min()),
        "human_effort": human_effort(t, r.force, r.x_dot, h0, h1),
        "human_force_after_detection": float(np.mean(norms(r.force[mask(t, h0 + 0.5, h1)]))),
        "h_push_end": h_end,
        "release_time_h0": released,
        "predicted_release_time_h0": predicted_release_time(p["tank_size"], p["trigger"], p["dissipation"],
                                                            h_end),
        "return_time": back,
        "final_distance_to_attractor": float(norms(r.x)[-1]),
        "h_final": float(h[-1]),
    }
    summary = [
        f"disturbances: deviation from the undisturbed run {numbers['tracking_error']['max']:.2g} m "
        f"(h_max {max(numbers['h_max_noise'], numbers['h_max_pulses']):.2g})",
        f"human push: h reaches {numbers['h_max_push']:.3f} (h >= 0.9 after "
        f"{numbers['detection_time_h09']:.2f} s); distance to the goal "
        f"{numbers['goal_distance_push_end']:.3f} m at t = {h1:g} s; mean force after detection "
        f"{numbers['human_force_after_detection']:.2f} N",
        f"release: h to 0 in {released:.2f} s (predicted {numbers['predicted_release_time_h0']:.2f} s); "
        f"back within {p['return_tolerance']:g} m of the attractor after {back:.2f} s",
    ]
    arrays = {"t": t, "x": r.x, "x_ref": ref.x, "force": r.force, "human_force": h[:, None] * r.force,
              "h": h, "energy": r.energy, "desired_velocity": r.desired_velocity}
    return FigureResult("fig7", TITLE, int(seed), clean(p), clean(numbers), arrays, summary)


def plot(result: FigureResult, path):
    """Left: the DS vector field with the trajectory coloured by h. Right: x(t), forces, E and h."""
    plt = pyplot()
    a, p = result.arrays, result.params
    t, x = a["t"], a["x"]
    end = p["pulse_start"] + p["pulse_count"] * p["pulse_period"]
    phases = [(*p["human_window"], "guidance")]
    if p["noise_std"] > 0:
        phases.append((*p["noise_window"], "disturbance"))
    if p["pulse_count"] > 0:
        phases.append((p["pulse_start"], end, "disturbance"))
    fig = plt.figure(figsize=(12, 6.5))
    gs = fig.add_gridspec(3, 2, width_ratios=[1.1, 1.4])
    ax = fig.add_subplot(gs[:, 0])
    lo = np.minimum(x.min(axis=0), -1.0) - 0.1
    hi = np.maximum(x.max(axis=0), 0.6) + 0.1
    g1, g2 = np.meshgrid(np.linspace(lo[0], hi[0], 40), np.linspace(lo[1], hi[1], 40))
    V = _ds(p)(np.column_stack([g1.ravel(), g2.ravel()]))
    ax.streamplot(g1, g2, V[:, 0].reshape(g1.shape), V[:, 1].reshape(g1.shape), color="0.75",
                  density=1.1, linewidth=0.6, arrowsize=0.8)
    ax.plot(a["x_ref"][:, 0], a["x_ref"][:, 1], "k--", lw=0.9, label="undisturbed DS")
    sc = ax.scatter(x[::10, 0], x[::10, 1], c=a["h"][::10], cmap="coolwarm", vmin=0, vmax=1, s=4, zorder=3)
    fig.colorbar(sc, ax=ax, label="h", fraction=0.04)
    ax.plot(*p["x0"], "ks", ms=6, label="start")
    ax.plot(*p["human_goal"], "*", color="#2ca02c", ms=12, label="human goal")
    ax.plot(0, 0, "k*", ms=10, label="attractor")
    ax.set_xlabel("$x_1$ [m]")
    ax.set_ylabel("$x_2$ [m]")
    ax.set_aspect("equal")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title("(a) trajectory over the DS of eq. 44 (colour: h)", fontsize=9, loc="left")
    axs = [fig.add_subplot(gs[i, 1]) for i in range(3)]
    ax = axs[0]
    ax.plot(t, x[:, 0], lw=1.2, label="$x_1$")
    ax.plot(t, x[:, 1], lw=1.2, label="$x_2$")
    shade(ax, phases)
    style(ax, "x [m]")
    ax.set_title("(b) position", fontsize=9, loc="left")
    ax = axs[1]
    ax.plot(t, norms(a["force"]), color=FORCE_COLOR, lw=0.6, label=r"$\|F_e\|$")
    ax.plot(t, norms(a["human_force"]), color=HUMAN_COLOR, lw=1.3, label=r"$\|\tilde F_h\|$")
    shade(ax, phases)
    style(ax, "force [N]")
    ax.set_title("(c) force norms", fontsize=9, loc="left")
    ax = axs[2]
    energy_panel(ax, t, a["energy"], a["h"], p["tank_size"], p["trigger"])
    shade(ax, phases)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_xlabel("time [s]")
    ax.set_title("(d) tank energy E (black) and h (blue)", fontsize=9, loc="left")
    for ax in axs[:2]:
        ax.sharex(axs[2])
        ax.tick_params(labelbottom=False)
    fig.suptitle("Fig. 7 - " + TITLE, fontsize=10)
    fig.tight_layout()
    return save(fig, path)
