"""Fig. 15: tank energy over the magnitude and the duration of a constant force (Appendix A.1).

A constant force F starts at t = 0 on the detector at rest (the Fig. 5 parameters: M = 1, D = 8,
E_m = 2, E_t = 1, P_d = 2, dt = 1 ms, capped at 0.99 E_m); the energy after a push of duration T
is E(F, T). The tank acts as a classifier on (magnitude, duration):

* below ``F* = sqrt(P_d D)`` (4 N here) the input power ``F^2 / D (1 - exp(-t D / M))`` never
  exceeds ``P_d`` and the tank stays empty for any duration;
* above it, the trigger and detection boundaries follow the exact step solution
  (:func:`~lfd_ds.interaction.tuning.step_detection_time`), which approaches eq. 21 as F grows.
"""

from __future__ import annotations

import math

import numpy as np

from lfd_ds.evaluation.paper import FigureResult, merge_params
from lfd_ds.evaluation.paper._common import clean, pyplot, save
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.tuning import predicted_detection_time, step_detection_time

TITLE = "Tank energy over force magnitude and duration (the tank as a classifier)"

PARAMS = {
    "mass": 1.0, "damping": 8.0, "tank_size": 2.0, "trigger": 1.0, "dissipation": 2.0, "dt": 1e-3,
    "max_force": 20.0, "n_forces": 81, "max_duration": 3.0, "level": 0.9,
}


def run(seed: int = 0, **params) -> FigureResult:
    """Sweep force magnitudes and durations; ``seed`` is unused (deterministic input)."""
    p = merge_params(PARAMS, params, "fig15")
    dt = p["dt"]
    forces = np.linspace(0.0, p["max_force"], int(p["n_forces"]))
    T = int(round(p["max_duration"] / dt))
    durations = (np.arange(T) + 1) * dt  # row k: after the sample at k dt, i.e. a push of (k + 1) dt
    det = GuidanceDetector(p["mass"], p["damping"], p["tank_size"], p["trigger"], p["dissipation"], dt)
    E = np.empty((forces.size, T))
    H = np.empty((forces.size, T))
    for i, F in enumerate(forces):
        det.reset()
        tr = det.run(np.full((T, 1), F))
        E[i], H[i] = tr.energy, tr.h
    args = (p["mass"], p["damping"], p["tank_size"], p["trigger"], p["dissipation"])
    t_trigger = np.array([step_detection_time(F, *args, level=0.0) for F in forces])
    t_detect = np.array([step_detection_time(F, *args, level=p["level"]) for F in forces])
    eq21 = np.array([predicted_detection_time(F * F / p["damping"], *args[2:], level=p["level"])
                     for F in forces])

    def first(mask_row: np.ndarray) -> float:
        idx = np.flatnonzero(mask_row)
        return float(durations[idx[0]]) if idx.size else math.inf

    sim_trigger = np.array([first(row > p["trigger"]) for row in E])
    sim_detect = np.array([first(row >= p["level"]) for row in H])
    threshold = math.sqrt(p["dissipation"] * p["damping"])
    below = forces < threshold
    finite = np.isfinite(t_detect) & np.isfinite(sim_detect)
    fin_trig = np.isfinite(t_trigger) & np.isfinite(sim_trigger)
    numbers = {
        "threshold_force": threshold,
        "energy_max_below_threshold": float(E[below].max()) if below.any() else 0.0,
        "energy_cap": float(E.max()),
        "detected_forces_min": float(forces[np.isfinite(sim_detect)].min()) if np.isfinite(sim_detect).any()
        else None,
        "trigger_time_max_abs_error": float(np.max(np.abs(sim_trigger[fin_trig] - t_trigger[fin_trig]))),
        "detection_time_max_abs_error": float(np.max(np.abs(sim_detect[finite] - t_detect[finite]))),
        "energy_monotone_in_force": bool(np.all(np.diff(E, axis=0) >= -1e-12)),
        "energy_monotone_in_duration": bool(np.all(np.diff(E, axis=1) >= -1e-12)),
        "detection_time_at_max_force": float(sim_detect[-1]),
        "eq21_at_max_force": float(eq21[-1]),
        "max_duration": p["max_duration"],
    }
    summary = [
        f"forces below sqrt(P_d D) = {threshold:.2f} N never fill the tank (max E "
        f"{numbers['energy_max_below_threshold']:.2g} J over {p['max_duration']:g} s)",
        f"simulated trigger/detection times match the exact step solution within "
        f"{1e3 * numbers['trigger_time_max_abs_error']:.1f} / "
        f"{1e3 * numbers['detection_time_max_abs_error']:.1f} ms",
        f"at {p['max_force']:g} N: detected after {sim_detect[-1]:.3f} s (eq. 21: {eq21[-1]:.3f} s)",
    ]
    step = max(1, int(round(0.01 / dt)))
    arrays = {"forces": forces, "durations": durations[step - 1::step], "energy": E[:, step - 1::step],
              "t_trigger": t_trigger, "t_detect": t_detect, "eq21": eq21, "sim_trigger": sim_trigger,
              "sim_detect": sim_detect}
    return FigureResult("fig15", TITLE, int(seed), clean(p), clean(numbers), arrays, summary)


def plot(result: FigureResult, path):
    """Energy map with the analytic trigger / detection boundaries and the threshold force."""
    plt = pyplot()
    a, p = result.arrays, result.params
    fig, ax = plt.subplots(figsize=(7.5, 5))
    mesh = ax.pcolormesh(a["durations"], a["forces"], a["energy"], shading="auto", cmap="viridis",
                         vmin=0, vmax=p["tank_size"])
    fig.colorbar(mesh, ax=ax, label="tank energy E [J]")
    ax.contour(a["durations"], a["forces"], a["energy"], levels=[p["trigger"]], colors="w", linewidths=1.0)
    ok = np.isfinite(a["t_trigger"])
    ax.plot(a["t_trigger"][ok], a["forces"][ok], "w--", lw=1.2, label="exact: E reaches $E_t$ (h > 0)")
    ok = np.isfinite(a["t_detect"])
    ax.plot(a["t_detect"][ok], a["forces"][ok], "--", color="orange", lw=1.4,
            label=f"exact: h reaches {p['level']:g}")
    ok = np.isfinite(a["eq21"])
    ax.plot(a["eq21"][ok], a["forces"][ok], ":", color="red", lw=1.4, label="eq. 21 (constant power)")
    thr = result.numbers["threshold_force"]
    ax.axhline(thr, color="w", lw=0.8, ls=":")
    ax.text(0.02 * p["max_duration"], thr + 0.3, r"$\sqrt{P_d D}$: never detected below", color="w",
            fontsize=8)
    ax.set_xlim(0, p["max_duration"])
    ax.set_ylim(0, p["max_force"])
    ax.set_xlabel("duration of the force [s]")
    ax.set_ylabel("force magnitude [N]")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    ax.set_title("Fig. 15 - " + TITLE, fontsize=9)
    fig.tight_layout()
    return save(fig, path)
