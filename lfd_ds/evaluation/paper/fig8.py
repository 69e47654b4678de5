"""Fig. 8: task adaptation gated by guidance detection (f2 -> f1) against fixed impedance.

Setting (Section 5 and Appendix A.5 of Khoramshahi & Billard 2020 [1]_): two limit-cycle DS of
eq. 45 (``theta' = +-10 rad/s``, ``r' = -15 (r - 0.022)``), f1 counter-clockwise and f2 clockwise;
x(0) = [0.022, 0], at rest, dt = 1 ms; the robot starts on f2. From t = 0.3 s a simulated human
wants f1 and pushes with ``F_e = -20 (x' - f1(x))``, norm-limited to 2 N (eq. 46).

*Proposed* (upper row of the figure): the guidance detector (E_m = 0.2 J, E_t = 0.1 J,
P_d = 0.2 W; its virtual admittance, eq. 5, uses the same M_a = 0.05 kg and D_a = 2 N s/m as the
admittance, the paper's eqs. 3 and 5 share the symbols and A.5 gives one pair), the admittance
driven by ``h F_e``, eq. 12 (``x_d' = x_t' + x_a'``) with ``x_t'`` from the task adaptation of
Khoramshahi & Billard 2019 [2]_ (:class:`~lfd_ds.interaction.adaptation.TaskAdaptation`), and a
perfectly tracking robot.

*Fixed impedance* (lower row): a robot of mass M = 1 kg (A.5: M = diag(1, 1), C = 0) driven by
``-D (x' - x_d') + F_e`` with ``x_d'`` from the same task adaptation and no detection
(:class:`~lfd_ds.interaction.impedance.FixedImpedance`), for D = 4 (2 N human), D = 40 (2 N) and
D = 40 with the human's limit raised to 20 N.

Adaptation gain. The 2020 paper does not state it. ``adaptation_gain = 40 s/m^2`` (the authors'
per-event gain 0.32 at the UR5's 125 Hz update rate, within the code's reconfigure range 0-10) is
chosen so that the robot first follows passively and then proactively: the belief in f1 passes
0.5 about 20 ms after h peaks and inside the paper's 0.4-0.6 s window, and the 20-N impedance
case still switches well within the 2-s run. A higher gain switches before the detector has
settled (100: 0.47 s, at the peak of h), a lower one after 0.6 s (20: 0.66 s, and the 20-N case
only at 1.45 s). ``run(adaptation_gain=...)`` explores it.

What this reproduction finds (``lfd-ds paper fig8``). The belief in f1 passes 0.5 at 0.54 s and
the robot then runs f1 on its own; D = 4 switches but tracks poorly, D = 40 with the 2-N human
does not switch, D = 40 with the 20-N human switches at 0.92 s for ten times the human impulse.
Three statements of the paper are not reproduced, and ``numbers["claims"]`` says so:

* *h approaches 1.* h starts at 0.38 s and passes 0.5 at 0.42 s, but peaks at 0.67 (0.52 s).
  Once h > 0 the admittance (D_a = 2) lets the human bring the robot close to f1, the human's
  force falls below 1 N within 50 ms, and the detector's input power (about ``|F|^2 / D_a`` for
  a slowly varying force) nears P_d = 0.2 W, so the tank stops filling: h grows only while
  ``|F| > sqrt(P_d D_a) = 0.63 N``. Once the robot runs f1 the force vanishes and h decays (the
  robot leads again). No adaptation gain changes this (gain 10: peak 0.79, switch at 0.89 s).
  With dt >= 8 ms h does reach its cap: the human-admittance loop (time constant
  ``M_a / (D_a + 20 h)``, about 2.3 ms) is then under-resolved and rings; 1 ms (the paper's) is
  needed here.
* *All impedance cases brake longer and adapt later than the proposed method.* True for D = 40;
  with D = 4 the human turns the soft robot in 0.08 s (proposed: 0.12 s, which include the
  detection delay) and the belief switches at 0.51 s (proposed: 0.54 s). With D = 4 the robot's
  own lag already moves the belief in f1 to about 0.1 before the human arrives: it runs below
  half of f2's speed, which is the switch condition of the adaptation law for opposite fields.

References
----------
.. [1] M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to
   human guidance in physical human-robot interaction", Autonomous Robots 44, 1411-1429, 2020.
.. [2] M. Khoramshahi and A. Billard, "A dynamical system approach to task-adaptation in physical
   human-robot interaction", Autonomous Robots 43, 927-946, 2019.
"""

from __future__ import annotations

import math

import numpy as np

from lfd_ds.actors.signals import VelocityTrackingHuman
from lfd_ds.ds.analytic import PolarDS
from lfd_ds.evaluation.paper import FigureResult, merge_params
from lfd_ds.evaluation.paper._common import (
    FORCE_COLOR,
    HUMAN_COLOR,
    clean,
    energy_panel,
    first_time,
    human_effort,
    mask,
    pyplot,
    rms,
    save,
    style,
)
from lfd_ds.experiments.report.layout import GUIDANCE_COLOR
from lfd_ds.experiments.rollout import Rollout, rollout
from lfd_ds.interaction.adaptation import TaskAdaptation
from lfd_ds.interaction.admittance import Admittance
from lfd_ds.interaction.controller import MotionComplianceController
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.impedance import FixedImpedance, FixedImpedanceController
from lfd_ds.robots.point import PointRobot

TITLE = "Task adaptation under detected human guidance (f2 -> f1) vs. fixed impedance"

PARAMS = {
    "dt": 1e-3, "duration": 2.0, "x0": [0.022, 0.0],
    "angular_speed": 10.0, "radial_gain": 15.0, "radius": 0.022,
    "tank_size": 0.2, "trigger": 0.1, "dissipation": 0.2,
    "admittance_mass": 0.05, "admittance_damping": 2.0,
    "adaptation_gain": 40.0,
    "human_start": 0.3, "human_gain": 20.0, "human_max_force": 2.0,
    "robot_mass": 1.0,
    "impedance_cases": [[4.0, 2.0], [40.0, 2.0], [40.0, 20.0]],
    "switch_threshold": 0.5, "settled_belief": 0.99, "final_window": 0.5,
}

F1_COLOR = "#1f77b4"       # blue: counter-clockwise f1 (the human's task)
F2_COLOR = "#d62728"       # red: clockwise f2 (the initial task)
TRANSITION_COLOR = "0.6"   # gray: transition


def _tasks(p: dict) -> tuple[PolarDS, PolarDS]:
    return PolarDS.pair(p["angular_speed"], p["radial_gain"], p["radius"])


def _adaptation(p: dict, f1, f2, law: str = "authors", gain: float | None = None) -> TaskAdaptation:
    return TaskAdaptation({"f1": f1, "f2": f2}, gain=p["adaptation_gain"] if gain is None else gain,
                          initial="f2", law=law)


def _human(p: dict, f1, max_force: float):
    return VelocityTrackingHuman(f1, p["human_gain"], max_force).during(p["human_start"])


_RECORD = {"beliefs": lambda c: c.task.beliefs, "task_velocity": lambda c: c.task_velocity}


def run_proposed(p: dict, law: str = "authors", gain: float | None = None) -> Rollout:
    """The proposed controller (detector + admittance + task adaptation, eq. 12), perfect tracking;
    ``law``/``gain`` of the task adaptation (default: the authors' law and the figure's gain)."""
    f1, f2 = _tasks(p)
    dt, M, D = p["dt"], p["admittance_mass"], p["admittance_damping"]
    det = GuidanceDetector(M, D, p["tank_size"], p["trigger"], p["dissipation"], dt, dim=2)
    ctrl = MotionComplianceController(_adaptation(p, f1, f2, law, gain), det, Admittance(M, D, dt, dim=2),
                                      composition="additive")
    return rollout(ctrl, PointRobot(p["x0"], dt), _human(p, f1, p["human_max_force"]), p["duration"],
                   record=_RECORD)


def run_impedance(p: dict, damping: float, max_force: float) -> Rollout:
    """Fixed impedance ``M x'' = -D (x' - x_d') + F_e`` around the adapted DS, no detection."""
    f1, f2 = _tasks(p)
    ctrl = FixedImpedanceController(_adaptation(p, f1, f2),
                                    FixedImpedance(p["robot_mass"], damping, p["dt"], dim=2))
    return rollout(ctrl, PointRobot(p["x0"], p["dt"]), _human(p, f1, max_force), p["duration"],
                   record=_RECORD)


def _none_if_inf(v: float) -> float | None:
    return None if not math.isfinite(v) else v


def _metrics(p: dict, r: Rollout) -> dict:
    """Switch, human effort and tracking of one run.

    Tracking compares the velocity the robot realises over tick k (the measured velocity of tick
    k + 1) with the task velocity ``x_t'`` of tick k; braking is the time from the human's start
    until the human's power ``F_e^T x'`` first turns positive (the robot moves the human's way).
    """
    t, dt, t0, T = r.t, p["dt"], p["human_start"], p["duration"]
    b = r.extra["beliefs"]
    xt = r.extra["task_velocity"]
    b1, b2 = b[:, 1], b[:, 2]
    switch = first_time(t, b1 > p["switch_threshold"], after=t0)
    winner_change = first_time(t, np.argmax(b, axis=1) == 1, after=t0)
    settled = first_time(t, b1 >= p["settled_belief"], after=t0)
    eff = human_effort(t, r.force, r.x_dot, t0, T)
    power = np.sum(r.force * r.x_dot, axis=1)
    helping = first_time(t, power > 0.0, after=t0)
    brake = mask(t, t0, min(helping, T))
    err = np.linalg.norm(r.x_dot[1:] - xt[:-1], axis=1)       # realised over tick k vs x_t'(k)
    te = t[:-1]
    radius_err = np.abs(np.linalg.norm(r.x, axis=1) - p["radius"])
    final = mask(te, T - p["final_window"], T)
    return {
        "switched": bool(b1[-1] > p["switch_threshold"]),
        "switch_time_s": _none_if_inf(switch),
        "winner_change_time_s": _none_if_inf(winner_change),
        "settled_time_s": _none_if_inf(settled),
        "final_beliefs": {"null": float(b[-1, 0]), "f1": float(b1[-1]), "f2": float(b2[-1])},
        "belief_f1_at_human_start": float(b1[max(0, int(np.searchsorted(t, t0 - 1e-9)) - 1)]),
        "human_work_J": eff["work"],
        "human_impulse_Ns": eff["impulse"],
        "human_peak_force_N": eff["peak_force"],
        "human_braking_s": float(min(helping, T) - t0),
        "human_braking_work_J": float(np.sum(power[brake]) * dt),
        "tracking_error_autonomous_mps": rms(err[mask(te, 0.0, t0)]),
        "tracking_error_final_mps": rms(err[final]),
        "radius_error_autonomous_max_m": float(np.max(radius_err[mask(t, 0.0, t0)])),
        "radius_error_final_max_m": float(np.max(radius_err[mask(t, T - p["final_window"], T)])),
    }


def run(seed: int = 0, **params) -> FigureResult:
    """Simulate Fig. 8 (deterministic; ``seed`` is recorded only). See :data:`PARAMS` (SI units)."""
    p = merge_params(PARAMS, params, "fig8")
    cases = [(float(D), float(F)) for D, F in p["impedance_cases"]]
    prop = run_proposed(p)
    t, h, t0 = prop.t, prop.h, p["human_start"]
    proposed = _metrics(p, prop)
    k_peak = int(np.argmax(h))
    proposed.update({
        "h_onset_s": _none_if_inf(first_time(t, h > 0.0, after=t0)),
        "h_first_above_0.5_s": _none_if_inf(first_time(t, h > 0.5, after=t0)),
        "h_first_above_0.9_s": _none_if_inf(first_time(t, h > 0.9, after=t0)),
        "h_max": float(h[k_peak]),
        "h_max_time_s": float(t[k_peak]),
        "h_final": float(h[-1]),
        "admittance_speed_max_mps": float(np.max(np.linalg.norm(prop.admittance_velocity, axis=1))),
    })
    # lfd_ds' other belief laws at the proposed controller's gain (100 s/m^2), each on every
    # contact: the velocity-matching law (proposed's) and the direction law (opt-in there, once a
    # guidance is detected): the same story?
    matching = _metrics(p, run_proposed(p, law="matching", gain=100.0))
    direction = _metrics(p, run_proposed(p, law="direction", gain=100.0))
    imp_runs = [run_impedance(p, D, F) for D, F in cases]
    impedance = {_case_name(D, F): {"damping": D, "human_max_force_N": F, **_metrics(p, r)}
                 for (D, F), r in zip(cases, imp_runs, strict=True)}
    claims = _claims(proposed, impedance, cases)
    numbers = {
        "proposed": proposed,
        "proposed_matching_law": matching,
        "proposed_direction_law": direction,
        "impedance": impedance,
        "adaptation_gain": float(p["adaptation_gain"]),
        "adaptation_gain_per_event_at_125Hz": float(p["adaptation_gain"]) / 125.0,
        "min_force_to_keep_filling_N": math.sqrt(p["dissipation"] * p["admittance_damping"]),
        "claims": claims,
    }
    summary = _summary(proposed, impedance, claims, p)
    arrays = {"t": t, "x": prop.x, "x_dot": prop.x_dot, "force": prop.force, "h": h, "energy": prop.energy,
              "task_velocity": prop.extra["task_velocity"], "admittance_velocity": prop.admittance_velocity,
              "beliefs": prop.extra["beliefs"]}
    for (D, F), r in zip(cases, imp_runs, strict=True):
        key = _array_key(D, F)
        arrays[f"{key}_x"] = r.x
        arrays[f"{key}_x_dot"] = r.x_dot
        arrays[f"{key}_force"] = r.force
        arrays[f"{key}_task_velocity"] = r.extra["task_velocity"]
        arrays[f"{key}_beliefs"] = r.extra["beliefs"]
    return FigureResult("fig8", TITLE, int(seed), clean(p), clean(numbers), arrays, summary)


def _case_name(D: float, F: float) -> str:
    return f"D={D:g}, {F:g} N"


def _array_key(D: float, F: float) -> str:
    """Prefix of a case's arrays, safe as an ``.npz`` member name, e.g. ``impedance_D40_F20``."""
    return f"impedance_D{D:g}_F{F:g}".replace(".", "p")


def _claims(proposed: dict, impedance: dict, cases) -> dict:
    """The paper's statements about Fig. 8, evaluated on this run (True/False, never asserted here)."""
    by = {(c["damping"], c["human_max_force_N"]): c for c in impedance.values()}
    low = by.get((4.0, 2.0))
    stiff = by.get((40.0, 2.0))
    strong = by.get((40.0, 20.0))
    out = {
        "proposed_switches_to_f1": proposed["switched"],
        "proposed_switch_in_0.4_0.6_s": proposed["switch_time_s"] is not None
        and 0.4 <= proposed["switch_time_s"] <= 0.6,
        "h_above_0.9_in_0.4_0.6_s": proposed["h_first_above_0.9_s"] is not None
        and 0.4 <= proposed["h_first_above_0.9_s"] <= 0.6,
    }
    if low is not None:
        out["D4_switches"] = low["switched"]
        out["D4_tracks_worse_than_D40"] = stiff is not None and (
            low["tracking_error_final_mps"] > 2.0 * stiff["tracking_error_final_mps"]
            and low["radius_error_final_max_m"] > 2.0 * stiff["radius_error_final_max_m"])
    if stiff is not None:
        out["D40_2N_does_not_switch"] = not stiff["switched"]
    if strong is not None:
        out["D40_20N_switches"] = strong["switched"]
        out["D40_20N_more_effort_than_proposed"] = (
            strong["human_impulse_Ns"] > proposed["human_impulse_Ns"])
        out["D40_20N_switches_later_than_proposed"] = (
            strong["switch_time_s"] is not None and proposed["switch_time_s"] is not None
            and strong["switch_time_s"] > proposed["switch_time_s"])
    out["impedance_brakes_longer_than_proposed"] = all(
        c["human_braking_s"] > proposed["human_braking_s"] for c in impedance.values())
    out["impedance_switches_later_than_proposed"] = proposed["switch_time_s"] is not None and all(
        c["switch_time_s"] is None or c["switch_time_s"] > proposed["switch_time_s"]
        for c in impedance.values())                      # never switching counts as later
    return out


def _fmt(v, unit: str = "s", nd: int = 3) -> str:
    return "never" if v is None else f"{v:.{nd}f} {unit}"


def _summary(proposed: dict, impedance: dict, claims: dict, p: dict) -> list[str]:
    lines = [
        f"proposed: h > 0 at {_fmt(proposed['h_onset_s'])}, > 0.5 at "
        f"{_fmt(proposed['h_first_above_0.5_s'])}, > 0.9 {_fmt(proposed['h_first_above_0.9_s'])}; "
        f"peak h = {proposed['h_max']:.3f} at "
        f"{proposed['h_max_time_s']:.3f} s",
        f"proposed: belief in f1 > {p['switch_threshold']:g} at {_fmt(proposed['switch_time_s'])} "
        f"(gain {p['adaptation_gain']:g} s/m^2); human work {proposed['human_work_J']:.4f} J, impulse "
        f"{proposed['human_impulse_Ns']:.3f} N s, braking {proposed['human_braking_s']:.3f} s",
    ]
    for name, c in impedance.items():
        lines.append(
            f"impedance {name}: switched {c['switched']} ({_fmt(c['switch_time_s'])}); tracking error "
            f"{c['tracking_error_autonomous_mps']:.3f} m/s before the human, "
            f"{c['tracking_error_final_mps']:.3f} m/s at the end; impulse "
            f"{c['human_impulse_Ns']:.3f} N s, work {c['human_work_J']:.4f} J, braking "
            f"{c['human_braking_s']:.3f} s")
    failed = [k for k, v in claims.items() if not v]
    lines.append("paper's claims: " + ("all hold" if not failed else "not reproduced: " + ", ".join(failed)))
    return lines


# -- figure -------------------------------------------------------------------------------------


def _field(ax, f, color, lim, n=13):
    g = np.linspace(-lim, lim, n)
    X, Y = np.meshgrid(g, g)
    V = f(np.stack([X.ravel(), Y.ravel()], axis=1))
    speed = np.linalg.norm(V, axis=1) + 1e-12
    ax.quiver(X.ravel(), Y.ravel(), V[:, 0] / speed, V[:, 1] / speed, color=color, alpha=0.3,
              scale=30, width=0.004, headwidth=3.5)


def _path(ax, t, x, beliefs, settled: float, t_end: float):
    """The path coloured by phase; later phases drawn thinner on top so the retraced arc shows."""
    phase = np.where(beliefs[:, 2] >= settled, 2, np.where(beliefs[:, 1] >= settled, 1, 0))
    keep = t <= t_end
    style_of = {2: (F2_COLOR, 5.0, "on $f_2$ (clockwise)"), 0: (TRANSITION_COLOR, 3.2, "transition"),
                1: (F1_COLOR, 1.5, "on $f_1$ (counter-clockwise)")}
    for k in (2, 0, 1):
        color, lw, label = style_of[k]
        sel = np.where(keep & (phase == k), 0.0, np.nan)
        if np.all(np.isnan(sel)):
            continue
        ax.plot(x[:, 0] + sel, x[:, 1] + sel, color=color, lw=lw, label=label, solid_capstyle="round")
        idx = np.flatnonzero(keep & (phase == k))
        j = idx[len(idx) // 2]
        if j + 1 < len(x):
            ax.annotate("", xy=x[j + 1], xytext=x[j],
                        arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.2, "mutation_scale": 14})


def _velocity(ax, t, x_dot, task_velocity, real_label: str):
    ax.plot(t, task_velocity[:, 0], color="k", lw=0.9, ls="--", label=r"desired $\dot x_{t,1}$")
    ax.plot(t, x_dot[:, 0], color=HUMAN_COLOR, lw=1.1, alpha=0.85, label=real_label)
    style(ax, "velocity $x_1$ [m/s]")
    top = max(0.3, 1.1 * float(np.max(np.abs(np.concatenate([task_velocity[:, 0], x_dot[:, 0]])))))
    ax.set_ylim(-top, top)
    ax.legend(loc="lower left", fontsize=6.5, frameon=False, ncol=2)


def _beliefs(ax, t, beliefs, force=None):
    ax.plot(t, beliefs[:, 1], color=F1_COLOR, lw=1.4, label="$b_{f_1}$")
    ax.plot(t, beliefs[:, 2], color=F2_COLOR, lw=1.1, label="$b_{f_2}$")
    ax.set_ylim(-0.05, 1.08)
    ax.set_ylabel("belief", fontsize=8)
    ax.grid(True, lw=0.3, alpha=0.5)
    handles, labels = ax.get_legend_handles_labels()
    if force is not None:
        ax2 = ax.twinx()
        line, = ax2.plot(t, np.linalg.norm(force, axis=1), color=FORCE_COLOR, lw=0.9, label=r"$\|F_e\|$")
        ax2.set_ylabel(r"$\|F_e\|$ [N]", color=FORCE_COLOR, fontsize=8)
        ax2.tick_params(axis="y", colors=FORCE_COLOR, labelsize=7)
        ax2.set_ylim(bottom=0.0)
        handles.append(line)
        labels.append(line.get_label())
    ax.legend(handles, labels, loc="center right", fontsize=6.5, frameon=False)


def plot(result: FigureResult, path):
    """(a) path over both fields coloured by the active task; (b) proposed (upper) and impedance (lower)."""
    plt = pyplot()
    a, p, n = result.arrays, result.params, result.numbers
    t = a["t"]
    t0 = p["human_start"]
    f1, f2 = _tasks(p)
    cases = [(_case_name(float(D), float(F)), _array_key(float(D), float(F)))
             for D, F in p["impedance_cases"]]
    pr = n["proposed"]
    fig = plt.figure(figsize=(15.5, 8.6))
    gs = fig.add_gridspec(4, 4, width_ratios=[1.3, 1, 1, 1], height_ratios=[1.15, 0.75, 1.15, 0.75],
                          wspace=0.5, hspace=0.55)

    ax = fig.add_subplot(gs[:, 0])
    lim = 1.7 * p["radius"]
    _field(ax, f1, F1_COLOR, lim)
    _field(ax, f2, F2_COLOR, lim)
    settled = pr["settled_time_s"] if pr["settled_time_s"] is not None else t[-1]
    _path(ax, t, a["x"], a["beliefs"], p["settled_belief"], min(t[-1], settled + 0.3))
    k0 = int(np.searchsorted(t, t0))
    ax.plot(*a["x"][k0], "k^", ms=6, label=f"human joins (t = {t0:g} s)")
    ax.plot(*a["x"][0], "ko", ms=4, label="start")
    ax.set_aspect("equal")
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("$x_1$ [m]")
    ax.set_ylabel("$x_2$ [m]")
    ax.legend(loc="lower left", fontsize=7, frameon=True)
    ax.set_title("(a) proposed: path over $f_1$ (blue) and $f_2$ (red)", fontsize=9, loc="left")

    ax = fig.add_subplot(gs[0:2, 1])
    energy_panel(ax, t, a["energy"], a["h"], p["tank_size"], p["trigger"])
    ax.axvspan(t0, t[-1], color=GUIDANCE_COLOR, alpha=0.08, lw=0)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_xlabel("time [s]")
    ax.set_title(f"(b) proposed: tank E and h (peak {pr['h_max']:.2f})", fontsize=9, loc="left")

    ax = fig.add_subplot(gs[0:2, 2])
    F = np.linalg.norm(a["force"], axis=1)
    ax.plot(t, F, color=FORCE_COLOR, lw=1.0, label=r"$\|F_e\|$ [N]")
    ax.plot(t, a["h"] * F, color=HUMAN_COLOR, lw=1.2, label=r"$h\|F_e\|$ [N]")
    ax.plot(t, np.sum(a["force"] * a["x_dot"], axis=1), color="k", lw=0.8, ls="--",
            label=r"$F_e^T\dot x$ [W]")
    ax.axhline(0.0, color="0.3", lw=0.5)
    style(ax, "N / W")
    ax.set_xlabel("time [s]")
    ax.set_title(f"human effort: {pr['human_impulse_Ns']:.2f} N s, {pr['human_work_J']:.3f} J",
                 fontsize=9, loc="left")

    ax = fig.add_subplot(gs[0, 3])
    _velocity(ax, t, a["x_dot"], a["task_velocity"], "real (perfect tracking)")
    ax.set_title(f"velocity; $f_1$ belief > 0.5 at {_fmt(pr['switch_time_s'])}", fontsize=9, loc="left")
    _beliefs(fig.add_subplot(gs[1, 3], sharex=ax), t, a["beliefs"])

    for j, (name, key) in enumerate(cases[:3]):
        c = n["impedance"][name]
        ax = fig.add_subplot(gs[2, 1 + j])
        _velocity(ax, t, a[f"{key}_x_dot"], a[f"{key}_task_velocity"], "real")
        verdict = f"switch at {_fmt(c['switch_time_s'])}" if c["switched"] else "no switch"
        ax.set_title(f"impedance {name}: {verdict}", fontsize=9, loc="left")
        axb = fig.add_subplot(gs[3, 1 + j], sharex=ax)
        _beliefs(axb, t, a[f"{key}_beliefs"], a[f"{key}_force"])
        axb.set_xlabel("time [s]")
        axb.set_title(f"human effort {c['human_impulse_Ns']:.2f} N s", fontsize=8, loc="left")
    fig.suptitle("Fig. 8 - " + TITLE + "  (upper row: proposed, eq. 12, perfect tracking; lower row: "
                 "fixed impedance, M = 1 kg)", fontsize=10)
    return save(fig, path)
