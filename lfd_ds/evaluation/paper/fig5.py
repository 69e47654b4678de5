"""Fig. 5: the guidance detector versus first-order low-pass filters.

Gaussian noise N(0, 36), a persistent step and a train of 10-ms impulses every 50 ms go through
the detector (M = 1, D = 8, E_m = 2, E_t = 1, P_d = 2, dt = 1 ms, caption of Fig. 5) and through
low-pass filters of several bandwidths. The detector passes only the step (after a delay close
to eq. 21), the filters pass a share of every disturbance.

The paper does not give the step and impulse amplitudes or the phase timing beyond the step at
t = 3-6 s; this reproduction uses 10 N for both (the detector separates them by persistence, not
by magnitude), noise for t in [0, 2) s and impulses for t in [8.5, 10.5) s, after the tank has
emptied from the step, so the release time can be measured undisturbed.

An impulse train is rejected when its mean input power stays below ``P_d``. The virtual velocity
carries over between pulses (time constant M/D = 0.125 s > the 50 ms period), so the mean power
is about ``duty^2 F^2 / D + F^2 w^2 / (2 M period)`` (duty = w / period): 0.6 W for 10 N, but
2.4 W > P_d for 20 N, which the detector rightly treats as a persistent 4 N mean push.
"""

from __future__ import annotations

import numpy as np

from lfd_ds.actors.signals import Constant, GaussianNoise, ImpulseTrain, schedule
from lfd_ds.evaluation.paper import FigureResult, merge_params
from lfd_ds.evaluation.paper._common import (
    FORCE_COLOR,
    HUMAN_COLOR,
    clean,
    energy_panel,
    first_time,
    mask,
    pyplot,
    rms,
    save,
    shade,
    style,
)
from lfd_ds.experiments.report.layout import DISTURBANCE_COLOR
from lfd_ds.interaction.baselines import LowPassFilter
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.tuning import predicted_detection_time, predicted_release_time, step_detection_time

TITLE = "Human-guidance detection vs. low-pass filters (noise, step, impulse train)"

PARAMS = {
    "mass": 1.0, "damping": 8.0, "tank_size": 2.0, "trigger": 1.0, "dissipation": 2.0, "dt": 1e-3,
    "duration": 11.0,
    "noise_std": 6.0, "noise_window": [0.0, 2.0],
    "step_force": 10.0, "step_window": [3.0, 6.0],
    "impulse_force": 10.0, "impulse_width": 0.01, "impulse_period": 0.05, "impulse_window": [8.5, 10.5],
    "lowpass_cutoffs_hz": [1.0, 5.0, 20.0],
}


def run(seed: int = 0, **params) -> FigureResult:
    """Simulate Fig. 5; see :data:`PARAMS` for the parameters (SI units)."""
    p = merge_params(PARAMS, params, "fig5")
    dt = p["dt"]
    T = int(round(p["duration"] / dt))
    t = np.arange(T) * dt
    (n0, n1), (s0, s1), (i0, i1) = p["noise_window"], p["step_window"], p["impulse_window"]
    count = int(round((i1 - i0) / p["impulse_period"]))
    signal = schedule(
        (n0, n1, GaussianNoise(p["noise_std"], dt=dt, seed=seed)),
        (s0, s1, Constant(p["step_force"])),
        ImpulseTrain(p["impulse_force"], p["impulse_width"], p["impulse_period"], start=i0, count=count),
    )
    F = signal.sample(t)
    det = GuidanceDetector(p["mass"], p["damping"], p["tank_size"], p["trigger"], p["dissipation"], dt)
    trace = det.run(F)
    filters = [LowPassFilter(dt, c) for c in p["lowpass_cutoffs_hz"]]
    Y = np.stack([f.run(F[:, 0]) for f in filters], axis=1)

    noise, imp = mask(t, n0, n1), mask(t, i0, i1)
    fe, fh = F[:, 0], trace.human_force[:, 0]
    h, E = trace.h, trace.energy

    detected = first_time(t, h >= 0.9, after=s0)
    delay = detected - s0
    p_in = p["step_force"] ** 2 / p["damping"]
    args = (p["tank_size"], p["trigger"], p["dissipation"])
    eq21 = predicted_detection_time(p_in, *args)
    eq21_exact = predicted_detection_time(p_in, *args, formula="exact")
    step_exact = step_detection_time(p["step_force"], p["mass"], p["damping"], *args)
    h_at_release = float(h[mask(t, s0, s1)][-1])
    released = first_time(t, h <= 0.0, after=s1) - s1
    emptied = first_time(t, E <= 0.0, after=s1) - s1

    lowpass = []
    for c, y in zip(p["lowpass_cutoffs_hz"], Y.T, strict=True):
        rise = first_time(t, y >= 0.9 * p["step_force"], after=s0) - s0
        lowpass.append({
            "cutoff_hz": c,
            "noise_rms_share": rms(y[noise]) / rms(fe[noise]),
            "impulse_mean_share": float(np.mean(np.abs(y[imp])) / np.mean(np.abs(fe[imp]))),
            "impulse_peak_force": float(np.max(np.abs(y[imp]))),
            "step_rise_time_90": rise,
        })
    tau = p["mass"] / p["damping"]
    numbers = {
        "detector": {
            "h_max_noise": float(h[noise].max()), "h_max_impulses": float(h[imp].max()),
            "energy_max_noise": float(E[noise].max()), "energy_max_impulses": float(E[imp].max()),
            "human_force_rms_noise": rms(fh[noise]), "human_force_rms_impulses": rms(fh[imp]),
            "noise_rms_share": rms(fh[noise]) / rms(fe[noise]),
            "impulse_mean_share": float(np.mean(np.abs(fh[imp])) / np.mean(np.abs(fe[imp]))),
            "step_detection_delay": delay,
            "step_h_final": h_at_release,
            "release_time_h0": released, "release_time_empty": emptied,
        },
        "predictions": {
            "step_input_power": p_in,
            "eq21_detection_time": eq21,
            "eq21_exact_constant_power": eq21_exact,
            "step_detection_time_exact": step_exact,
            "transient_bound": tau * p_in / (p_in - p["dissipation"]),
            "release_time_h0": predicted_release_time(*args, h_at_release),
            "release_time_empty": predicted_release_time(*args, h_at_release, to_empty=True),
            "impulse_mean_input_power": _impulse_power(p),
            "noise_mean_input_power": dt * p["noise_std"] ** 2 / p["mass"],
        },
        "lowpass": lowpass,
    }
    summary = [
        f"noise:    detector h_max {numbers['detector']['h_max_noise']:.3g}, passes "
        f"{100 * numbers['detector']['noise_rms_share']:.3g}% of the noise RMS; low-pass "
        + ", ".join(f"{lp['cutoff_hz']:g} Hz {100 * lp['noise_rms_share']:.3g}%" for lp in lowpass),
        f"step:     detected (h >= 0.9) after {delay:.3f} s (eq. 21: {eq21:.3f} s, exact step: "
        f"{step_exact:.3f} s); low-pass 90% rise "
        + ", ".join(f"{lp['step_rise_time_90']:.3f} s" for lp in lowpass),
        f"impulses: detector h_max {numbers['detector']['h_max_impulses']:.3g}; low-pass pass "
        + ", ".join(f"{100 * lp['impulse_mean_share']:.3g}%" for lp in lowpass) + " of the mean force",
        f"release:  h from {h_at_release:.3f} to 0 in {released:.3f} s (predicted "
        f"{numbers['predictions']['release_time_h0']:.3f} s)",
    ]
    arrays = {"t": t, "force": fe, "human_force": fh, "h": h, "energy": E, "lowpass": Y,
              "virtual_velocity": trace.virtual_velocity[:, 0]}
    return FigureResult("fig5", TITLE, int(seed), clean(p), clean(numbers), arrays, summary)


def _impulse_power(p: dict) -> float:
    """Approximate mean input power (W) of the impulse train in steady state (module docstring)."""
    duty = p["impulse_width"] / p["impulse_period"]
    f2, w = p["impulse_force"] ** 2, p["impulse_width"]
    return duty ** 2 * f2 / p["damping"] + f2 * w ** 2 / (2 * p["mass"] * p["impulse_period"])


def plot(result: FigureResult, path):
    """Three panels: F_e and F_h; low-pass outputs; E and h."""
    plt = pyplot()
    a, p = result.arrays, result.params
    t = a["t"]
    phases = [(*p["noise_window"], "disturbance"), (*p["step_window"], "guidance"),
              (*p["impulse_window"], "disturbance")]
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    ax = axes[0]
    ax.plot(t, a["force"], color=FORCE_COLOR, lw=0.6, label="$F_e$")
    ax.plot(t, a["human_force"], color=HUMAN_COLOR, lw=1.4, label=r"$\tilde F_h = h F_e$ (detector)")
    shade(ax, phases)
    style(ax, "force [N]")
    ax.set_title("(a) guidance detection", fontsize=9, loc="left")
    ax = axes[1]
    ax.plot(t, a["force"], color=FORCE_COLOR, lw=0.4, alpha=0.5, label="$F_e$")
    for c, y, col in zip(p["lowpass_cutoffs_hz"], a["lowpass"].T, ("C1", "C4", DISTURBANCE_COLOR),
                         strict=False):
        ax.plot(t, y, lw=1.0, color=col, label=f"low-pass {c:g} Hz")
    shade(ax, phases)
    style(ax, "force [N]")
    ax.set_title("(b) first-order low-pass filters", fontsize=9, loc="left")
    ax = axes[2]
    energy_panel(ax, t, a["energy"], a["h"], p["tank_size"], p["trigger"])
    shade(ax, phases)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_xlabel("time [s]")
    ax.set_title(f"(c) tank energy E (black, $E_m$ = {p['tank_size']:g} dashed) and h (blue)",
                 fontsize=9, loc="left")
    fig.suptitle("Fig. 5 - " + TITLE, fontsize=10)
    fig.tight_layout()
    return save(fig, path)
