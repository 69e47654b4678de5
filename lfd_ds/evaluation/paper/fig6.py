"""Fig. 6: a 1-D interaction with noise, a simulated human and shocks; fixed admittance for contrast.

Appendix A.5: ``x_t' = -3x`` saturated at 2 m/s, M_a = 1, D_a = 10 (the admittance and the
virtual admittance of the detector), E_m = 2, E_t = 1, P_d = 2, x(0) = 1, dt = 1 ms, perfect
tracking, eq. 1 (``x_d' = (1 - h) x_t' + x_a'``). External forces (eq. 43): N(0, 36) noise for
0 < t < 2; the simulated human ``-20 (x - 1) - 10 x_r'`` for 3 < t < 6; 10 N pulses of 5 ms
every 50 ms, 10 times from t = 9.

Human saturation: Section 5 says [-10, 10] N, Appendix A.5 says [-5, 5] N. With D = 10 a force
of norm F gives at most ``F^2 / D`` of input power: 2.5 W at 5 N, barely above P_d = 2 W, so h
could not rise within the 3-s push (eq. 21 gives about 5 s); the paper's figure shows h near 1
soon after t = 3, which matches 10 N. This reproduction uses 10 N and reports the 5-N variant's
numbers (``numbers["appendix_5N_variant"]``).

The noise is N(0, 36) as in Appendix A.5 (Section 5's text says N(0, 1), the milder case).

Fixed admittance baselines (``x_d' = x_t' + x_a'``, no detection, M_a = 1) with dampings 1, 10
and 100 show the trade-off: low damping follows the human but lets disturbances through, high
damping tracks but the human must push hard. Human effort (work, impulse) over the push and the
deviation from the same run without disturbances (``tracking_error``) are measured for each.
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
    pyplot,
    save,
    shade,
    style,
    tracking_error,
)
from lfd_ds.experiments.rollout import rollout
from lfd_ds.interaction.admittance import Admittance
from lfd_ds.interaction.baselines import FixedAdmittance
from lfd_ds.interaction.controller import MotionComplianceController
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.tuning import predicted_release_time
from lfd_ds.robots.point import PointRobot

TITLE = "1-D interaction: disturbances rejected, human guidance followed, fixed admittance for contrast"

PARAMS = {
    "mass": 1.0, "damping": 10.0, "tank_size": 2.0, "trigger": 1.0, "dissipation": 2.0, "dt": 1e-3,
    "duration": 10.0, "x0": 1.0, "ds_gain": 3.0, "ds_max_speed": 2.0, "composition": "scaled",
    "noise_std": 6.0, "noise_window": [0.0, 2.0],
    "human_goal": 1.0, "human_stiffness": 20.0, "human_damping": 10.0, "human_max_force": 10.0,
    "human_window": [3.0, 6.0],
    "pulse_force": 10.0, "pulse_width": 0.005, "pulse_period": 0.05, "pulse_start": 9.0, "pulse_count": 10,
    "fixed_dampings": [1.0, 10.0, 100.0], "fixed_mass": 1.0,
    "return_tolerance": 0.01,
}


def _signals(p: dict, seed: int, human_max_force: float | None = None, disturbances: bool = True):
    h0, h1 = p["human_window"]
    human = PDHuman(p["human_goal"], p["human_stiffness"], p["human_damping"],
                    p["human_max_force"] if human_max_force is None else human_max_force)
    if not disturbances:
        return schedule((h0, h1, human))
    return schedule(
        (*p["noise_window"], GaussianNoise(p["noise_std"], dt=p["dt"], seed=seed)),
        (h0, h1, human),
        ImpulseTrain(p["pulse_force"], p["pulse_width"], p["pulse_period"], start=p["pulse_start"],
                     count=p["pulse_count"]),
    )


def _controller(p: dict):
    dt = p["dt"]
    ds = LinearDS(-p["ds_gain"], max_speed=p["ds_max_speed"])
    det = GuidanceDetector(p["mass"], p["damping"], p["tank_size"], p["trigger"], p["dissipation"], dt)
    return MotionComplianceController(ds, det, Admittance(p["mass"], p["damping"], dt),
                                      composition=p["composition"])


def run(seed: int = 0, **params) -> FigureResult:
    """Simulate Fig. 6; see :data:`PARAMS` (SI units)."""
    p = merge_params(PARAMS, params, "fig6")
    dt, T = p["dt"], p["duration"]
    ds = LinearDS(-p["ds_gain"], max_speed=p["ds_max_speed"])
    force, clean_force = _signals(p, seed), _signals(p, seed, disturbances=False)
    run_ = rollout(_controller(p), PointRobot([p["x0"]], dt), force, T)
    clean_run = rollout(_controller(p), PointRobot([p["x0"]], dt), clean_force, T)
    ref = rollout(_controller(p), PointRobot([p["x0"]], dt), Zero(1), T)
    t = run_.t
    (n0, n1), (h0, h1) = p["noise_window"], p["human_window"]
    pulse_end = p["pulse_start"] + p["pulse_count"] * p["pulse_period"]
    dist_windows = [(n0, h0), (p["pulse_start"], T)]  # each disturbance until the next phase

    in_dist = mask(t, *dist_windows[0]) | mask(t, *dist_windows[1])

    def metrics(r, r_clean) -> dict:
        x = r.x[:, 0]
        k_end = np.flatnonzero(mask(t, h0, h1))[-1]
        back = first_time(t, np.abs(x) <= p["return_tolerance"], after=h1)
        return {
            "tracking_error": tracking_error(t, r.x, r_clean.x, dist_windows),
            "velocity_deviation_max": float(np.max(np.abs(r.desired_velocity[in_dist, 0]
                                                          - ds(r.x[in_dist])[:, 0]))),
            "human_effort": human_effort(t, r.force, r.x_dot, h0, h1),
            "x_push_end": float(x[k_end]),
            "goal_error_push_end": float(abs(x[k_end] - p["human_goal"])),
            "x_max_push": float(x[mask(t, h0, h1)].max()),
            "return_time": back - h1,
            "x_final": float(x[-1]),
        }

    proposed = metrics(run_, clean_run)
    h = run_.h
    push = mask(t, h0, h1)
    k_end = np.flatnonzero(push)[-1]
    h_end = float(h[k_end])
    det_args = (p["tank_size"], p["trigger"], p["dissipation"])
    released = first_time(t, h <= 0.0, after=h1) - h1
    proposed.update({
        "h_max_noise": float(h[mask(t, n0, n1)].max()),
        "h_max_pulses": float(h[mask(t, p["pulse_start"], T)].max()),
        "h_max_push": float(h[push].max()),
        "h_push_end": h_end,
        "detection_time_h09": first_time(t, h >= 0.9, after=h0) - h0,
        "release_time_h0": released,
        "predicted_release_time_h0": predicted_release_time(*det_args, h_end),
        "h_final": float(h[-1]),
    })
    fixed = {}
    fixed_x = []
    for D in p["fixed_dampings"]:
        r = rollout(FixedAdmittance(ds, p["fixed_mass"], D, dt), PointRobot([p["x0"]], dt), force, T)
        rc = rollout(FixedAdmittance(ds, p["fixed_mass"], D, dt), PointRobot([p["x0"]], dt), clean_force, T)
        fixed[f"{D:g}"] = metrics(r, rc)
        fixed_x.append(r.x[:, 0])
    # Appendix A.5 variant: the human saturated at 5 N
    r5 = rollout(_controller(p), PointRobot([p["x0"]], dt), _signals(p, seed, human_max_force=5.0), T)
    variant = {"human_max_force": 5.0, "h_max_push": float(r5.h[push].max()),
               "x_push_end": float(r5.x[k_end, 0]), "max_input_power": 25.0 / p["damping"]}
    numbers = {"proposed": proposed, "fixed_admittance": fixed, "appendix_5N_variant": variant,
               "pulse_end": pulse_end}
    eff = proposed["human_effort"]
    summary = [
        f"disturbances: proposed deviates {proposed['tracking_error']['max']:.2g} m from the undisturbed run "
        f"(h_max {max(proposed['h_max_noise'], proposed['h_max_pulses']):.2g}); fixed admittance "
        + ", ".join(f"D={k}: {v['tracking_error']['max']:.3g} m" for k, v in fixed.items()),
        f"human push: h reaches {proposed['h_max_push']:.3f} (h >= 0.9 after "
        f"{proposed['detection_time_h09']:.2f} s), x = {proposed['x_push_end']:.3f} at t = {h1:g} s "
        f"(goal {p['human_goal']:g}); fixed "
        + ", ".join(f"D={k}: x = {v['x_push_end']:.3f}" for k, v in fixed.items()),
        f"human effort (impulse): proposed {eff['impulse']:.2f} N s, work {eff['work']:.2f} J; fixed "
        + ", ".join(f"D={k}: {v['human_effort']['impulse']:.2f} N s" for k, v in fixed.items()),
        f"release: h to 0 in {released:.2f} s (predicted {proposed['predicted_release_time_h0']:.2f} s), "
        f"|x| <= {p['return_tolerance']:g} m after {proposed['return_time']:.2f} s",
        f"appendix 5 N human: h only reaches {variant['h_max_push']:.2f} (input power <= "
        f"{variant['max_input_power']:.2f} W vs P_d = {p['dissipation']:g} W)",
    ]
    arrays = {"t": t, "x": run_.x[:, 0], "x_ref": ref.x[:, 0], "force": run_.force[:, 0],
              "human_force": run_.h * run_.force[:, 0], "h": h, "energy": run_.energy,
              "task_velocity": run_.task_velocity[:, 0],
              "admittance_velocity": run_.admittance_velocity[:, 0],
              "desired_velocity": run_.desired_velocity[:, 0], "fixed_x": np.stack(fixed_x, axis=1),
              "h_5N": r5.h, "x_5N": r5.x[:, 0]}
    return FigureResult("fig6", TITLE, int(seed), clean(p), clean(numbers), arrays, summary)


def _phases(p: dict) -> list:
    end = p["pulse_start"] + p["pulse_count"] * p["pulse_period"]
    return [(*p["noise_window"], "disturbance"), (*p["human_window"], "guidance"),
            (p["pulse_start"], end, "disturbance")]


def plot(result: FigureResult, path):
    """Four panels: position; forces; E and h; fixed admittance with several dampings."""
    plt = pyplot()
    a, p = result.arrays, result.params
    t = a["t"]
    phases = _phases(p)
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    ax = axes[0]
    ax.plot(t, a["x_ref"], "k--", lw=0.9, label="undisturbed DS")
    ax.plot(t, a["x"], color=HUMAN_COLOR, lw=1.4, label="x (proposed)")
    ax.axhline(p["human_goal"], color="0.3", lw=0.6, ls=":")
    shade(ax, phases)
    style(ax, "x [m]")
    ax.set_title("(a) position, proposed controller", fontsize=9, loc="left")
    ax = axes[1]
    ax.plot(t, a["force"], color=FORCE_COLOR, lw=0.6, label="$F_e$")
    ax.plot(t, a["human_force"], color=HUMAN_COLOR, lw=1.3, label=r"$\tilde F_h = h F_e$")
    shade(ax, phases)
    style(ax, "force [N]")
    ax.set_title("(b) external and estimated human force", fontsize=9, loc="left")
    ax = axes[2]
    energy_panel(ax, t, a["energy"], a["h"], p["tank_size"], p["trigger"])
    shade(ax, phases)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_title("(c) tank energy E (black) and h (blue)", fontsize=9, loc="left")
    ax = axes[3]
    for D, x, col in zip(p["fixed_dampings"], a["fixed_x"].T, ("C1", "C2", "C3", "C5"), strict=False):
        ax.plot(t, x, lw=1.0, color=col, label=f"fixed admittance D = {D:g}")
    ax.plot(t, a["x"], color=HUMAN_COLOR, lw=1.4, label="proposed")
    shade(ax, phases)
    style(ax, "x [m]")
    ax.set_xlabel("time [s]")
    ax.set_title("(d) fixed admittance around the DS (no detection)", fontsize=9, loc="left")
    fig.suptitle("Fig. 6 - " + TITLE, fontsize=10)
    fig.tight_layout()
    return save(fig, path)
