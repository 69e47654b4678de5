"""Fig. 14: state-dependent compliance ``H(x)`` (eq. 17, Sec. 7.3) under Gaussian-noise forces.

Eq. 17 replaces the detector's ``h F_e`` of the admittance by a state-dependent gain:

.. math:: M_a \\ddot x_a = -D_a \\dot x_a + H(x) F_e, \\qquad \\dot x_d = f(x) + \\dot x_a
    \\quad \\text{(eq. 12, additive composition)}

so the robot is an admittance where ``H(x) > 0`` and tracks the DS velocity ``f(x)`` where
``H(x) = 0``. The paper gives no parameters for Fig. 14; this reproduction uses its 2-D
example (Appendix A.5): ``f(x) = [[-1.5, 1.5], [-2.4, -6]] x`` saturated at 2 m/s (eq. 44),
``M_a = diag(2, 2)``, ``D_a = diag(4, 4)``, ``x(0) = (-0.9, -0.6)``, dt = 1 ms, perfect
tracking, and the Gaussian noise ``N(0, 36)`` of eq. 43 on both axes for the whole run,
repeated five times (the caption) with independent noise. The designated region is our
choice: a disk of radius 0.15 m on the path, half-way to the attractor, where ``H = 1``,
with a cosine ramp to ``H = 0`` over 3 cm outside it (``H`` continuous, zero outside
``radius + margin``). The caption's "proportionally to h" is read as "to H(x)": under noise
the detector's h stays 0 (Figs. 5 and 6), so h alone would make the robot stiff everywhere.

The same five noise draws are also run with ``H = 1`` everywhere (a fixed admittance, eq. 3
with h = 1), the contrast that shows the compliance comes from ``H(x)``.

Numbers (per variant, over the five runs; "inside" is ``H(x) > 0``):

* the velocity deviation from the DS, ``||x_d' - f(x)|| = ||x_a||`` (m/s), RMS inside, outside,
  and outside after ``settle_time_constants * M_a / D_a`` from the last exit (the admittance's
  memory: outside the input is 0, so ``x_a`` decays freely as ``(1 - dt D_a / M_a)^k``);
* the displacement ``||x - x_clean||`` (m) from the noise-free run (the pure DS), inside and
  before the first entry;
* ``free_decay_error``: ``max ||x_a[k] - (1 - dt D/M) x_a[k-1]||`` over ticks outside the
  region, 0 when no force reaches the admittance there.
"""

from __future__ import annotations

import math

import numpy as np

from lfd_ds.actors.signals import GaussianNoise, Zero
from lfd_ds.ds.analytic import LinearDS
from lfd_ds.errors import ConfigError
from lfd_ds.evaluation.paper import FigureResult, merge_params
from lfd_ds.evaluation.paper._common import clean, norms, pyplot, rms, save, style
from lfd_ds.experiments.rollout import rollout
from lfd_ds.interaction.baselines import FixedAdmittance
from lfd_ds.robots.point import PointRobot

TITLE = "State-dependent compliance H(x) (eq. 17): compliant in a region, tracking the DS elsewhere"

PARAMS = {
    # Appendix A.5, 2-D example (eq. 44)
    "mass": [2.0, 2.0], "damping": [4.0, 4.0], "dt": 1e-3, "x0": [-0.9, -0.6],
    "A": [[-1.5, 1.5], [-2.4, -6.0]], "ds_max_speed": 2.0,
    # eq. 43's Gaussian noise N(0, 36), per axis, all along; five runs (Fig. 14 caption)
    "noise_std": 6.0, "runs": 5, "duration": 4.0,
    # the designated region (this reproduction's choice): H = 1 in the disk, cosine ramp to 0
    "region_center": [-0.35, 0.16], "region_radius": 0.15, "region_margin": 0.03,
    "settle_time_constants": 3.0,
}

VARIANTS = ("region", "constant")
"""``"region"``: H(x) of :class:`RegionGain`; ``"constant"``: H = 1 everywhere (fixed admittance)."""


class RegionGain:
    """``H(x)`` of eq. 17: 1 inside a disk (ball), a cosine ramp to 0 across a margin, 0 outside.

    .. math:: H(x) = \\begin{cases} 1 & d \\le r \\\\ \\tfrac12 (1 + \\cos(\\pi (d - r) / w))
        & r < d < r + w \\\\ 0 & d \\ge r + w \\end{cases}, \\qquad d = \\lVert x - c \\rVert

    Parameters
    ----------
    center : array-like, shape (n,)
        ``c`` (m).
    radius : float
        ``r`` (m), >= 0: full compliance within it.
    margin : float
        ``w`` (m), >= 0: width of the ramp (0 gives a step).
    """

    def __init__(self, center, radius: float, margin: float):
        self.center = [float(c) for c in np.asarray(center, dtype=float).reshape(-1)]
        self.radius = float(radius)
        self.margin = float(margin)
        if not (math.isfinite(self.radius) and self.radius >= 0 and math.isfinite(self.margin)
                and self.margin >= 0):
            raise ConfigError(f"region: expected radius >= 0 and margin >= 0 (m), found {radius!r}, "
                              f"{margin!r}")

    def distance(self, x) -> float:
        """``||x - c||`` (m)."""
        s = 0.0
        for a, c in zip(np.asarray(x, dtype=float).tolist(), self.center, strict=True):
            s += (a - c) * (a - c)
        return math.sqrt(s)

    def __call__(self, x) -> float:
        d = self.distance(x)
        if d <= self.radius:
            return 1.0
        if d >= self.radius + self.margin:
            return 0.0
        return 0.5 * (1.0 + math.cos(math.pi * (d - self.radius) / self.margin))

    def map(self, X: np.ndarray) -> np.ndarray:
        """H at every row of ``X``, shape (N,)."""
        return np.array([self(x) for x in np.asarray(X, dtype=float)])


def _ds(p: dict) -> LinearDS:
    return LinearDS(p["A"], max_speed=p["ds_max_speed"])


def _region(p: dict) -> RegionGain:
    return RegionGain(p["region_center"], p["region_radius"], p["region_margin"])


def _controller(p: dict, variant: str) -> FixedAdmittance:
    gain = _region(p) if variant == "region" else (lambda x: 1.0)
    return FixedAdmittance(_ds(p), p["mass"], p["damping"], p["dt"], state_gain=gain)


def noise_seed(seed: int, run: int, runs: int) -> int:
    """Seed of the noise of run ``run`` of figure seed ``seed`` (disjoint across figure seeds)."""
    return int(seed) * int(runs) + int(run)


def _variant_numbers(p: dict, t: np.ndarray, X: np.ndarray, XA: np.ndarray, x_clean: np.ndarray,
                     inside: np.ndarray) -> dict:
    """The numbers of one variant; ``X``, ``XA``: (runs, T, 2); ``inside``: (runs, T) bool."""
    dt = p["dt"]
    decay = 1.0 - dt * np.asarray(p["damping"]) / np.asarray(p["mass"])
    tau = float(np.max(np.asarray(p["mass"]) / np.asarray(p["damping"])))
    settle = p["settle_time_constants"] * tau
    speed = norms(XA.reshape(-1, 2)).reshape(XA.shape[:2])            # ||x_d' - f(x)|| = ||x_a||
    disp = norms((X - x_clean[None]).reshape(-1, 2)).reshape(X.shape[:2])
    before = np.zeros_like(inside)
    settled = np.zeros_like(inside)
    entry, exit_ = [], []
    for i, m in enumerate(inside):
        idx = np.flatnonzero(m)
        if idx.size == 0:
            entry.append(math.inf)
            exit_.append(math.inf)
            before[i] = True
            continue
        before[i, :idx[0]] = True
        settled[i] = ~m & (t >= t[idx[-1]] + settle - 1e-9)
        entry.append(float(t[idx[0]]))
        exit_.append(float(t[idx[-1]]))
    outside = ~inside
    # outside, eq. 17 has no input: x_a[k] = (1 - dt D/M) x_a[k-1] exactly (explicit Euler)
    resid = norms((XA[:, 1:] - decay * XA[:, :-1]).reshape(-1, 2)).reshape(XA.shape[0], -1)
    free = outside[:, 1:]
    speed_in, speed_out, speed_set = rms(speed[inside]), rms(speed[outside]), rms(speed[settled])
    return {
        "time_inside_mean": float(np.mean(inside.sum(axis=1)) * dt),
        "entry_time": entry, "exit_time": exit_,
        "velocity_deviation_rms_inside": speed_in,
        "velocity_deviation_rms_outside": speed_out,
        "velocity_deviation_rms_settled": speed_set,
        "velocity_deviation_max_settled": float(speed[settled].max()) if settled.any() else 0.0,
        "velocity_deviation_max_before_entry": float(speed[before].max()) if before.any() else 0.0,
        "ratio_inside_outside": speed_in / speed_out if speed_out > 0 else math.inf,
        "ratio_inside_settled": speed_in / speed_set if speed_set > 0 else math.inf,
        "displacement_max_inside": float(disp[inside].max()) if inside.any() else 0.0,
        "displacement_max_inside_per_run": [float(d[m].max()) if m.any() else 0.0
                                            for d, m in zip(disp, inside, strict=True)],
        "displacement_max_before_entry": float(disp[before].max()) if before.any() else 0.0,
        "free_decay_error": float(resid[free].max()) if free.any() else 0.0,
        "final_distance_to_attractor_max": float(np.max(norms(X[:, -1]))),
    }


def _theory(p: dict, time_inside: float) -> dict:
    """RMS of ``||x_a||`` under white noise: stationary, and averaged over a stay of ``time_inside``.

    Per axis ``x_a[k] = c x_a[k-1] + (dt / M) F_k`` with ``c = 1 - dt D / M`` and ``F_k ~ N(0, s^2)``:
    stationary variance ``(dt / M)^2 s^2 / (1 - c^2)`` (about ``s^2 dt / (2 M D)``). Entering at
    rest, the variance builds up as ``1 - exp(-2 t / tau)`` (``tau = M / D``), whose mean over
    ``[0, T]`` is ``1 - tau (1 - exp(-2 T / tau)) / (2 T)``.
    """
    dt, s = p["dt"], p["noise_std"]
    m, d = np.asarray(p["mass"], dtype=float), np.asarray(p["damping"], dtype=float)
    c = 1.0 - dt * d / m
    var = (dt / m) ** 2 * s * s / (1.0 - c * c)
    tau = m / d
    T = max(float(time_inside), dt)
    build = 1.0 - tau * (1.0 - np.exp(-2.0 * T / tau)) / (2.0 * T)
    return {"velocity_deviation_rms_stationary": float(np.sqrt(var.sum())),
            "velocity_deviation_rms_inside": float(np.sqrt((var * build).sum())),
            "time_constant": float(tau.max())}


def run(seed: int = 0, **params) -> FigureResult:
    """Simulate Fig. 14: ``runs`` noise draws with H(x) of the region and with H = 1."""
    p = merge_params(PARAMS, params, "fig14")
    runs = int(p["runs"])
    if runs < 1:
        raise ConfigError(f"fig14: runs: expected at least 1, found {p['runs']!r}")
    dt, T = p["dt"], p["duration"]
    region = _region(p)
    ref = rollout(_controller(p, "region"), PointRobot(p["x0"], dt), Zero(2), T)
    t, x_clean = ref.t, ref.x
    arrays: dict = {"t": t, "x_clean": x_clean}
    numbers: dict = {}
    for variant in VARIANTS:
        X, XA, XD, Hx = [], [], [], []
        for k in range(runs):
            noise = GaussianNoise(p["noise_std"], dim=2, dt=dt, seed=noise_seed(seed, k, runs))
            r = rollout(_controller(p, variant), PointRobot(p["x0"], dt), noise, T)
            X.append(r.x)
            XA.append(r.admittance_velocity)
            XD.append(r.desired_velocity)
            Hx.append(region.map(r.x))
        X, XA, Hx = np.array(X), np.array(XA), np.array(Hx)
        numbers[variant] = _variant_numbers(p, t, X, XA, x_clean, Hx > 0.0)
        arrays[f"x_{variant}"] = X
        arrays[f"xa_{variant}"] = XA
        arrays[f"H_{variant}"] = Hx
    numbers["theory"] = _theory(p, numbers["region"]["time_inside_mean"])
    reg, const = numbers["region"], numbers["constant"]
    th = numbers["theory"]
    summary = [
        f"H(x), {runs} runs of N(0, {p['noise_std'] ** 2:g}) noise: ||x_d' - f(x)|| RMS "
        f"{reg['velocity_deviation_rms_inside']:.3g} m/s inside the region (white-noise theory "
        f"{th['velocity_deviation_rms_inside']:.3g}), {reg['velocity_deviation_rms_outside']:.3g} outside, "
        f"{reg['velocity_deviation_rms_settled']:.2g} once {p['settle_time_constants']:g} M/D after the exit",
        f"H(x): displacement by the noise up to {1e3 * reg['displacement_max_inside']:.1f} mm inside "
        f"(smallest run {1e3 * min(reg['displacement_max_inside_per_run']):.1f} mm), "
        f"{1e3 * reg['displacement_max_before_entry']:.3g} mm before it; free-decay residual outside "
        f"{reg['free_decay_error']:.2g} m/s; final distance to the attractor "
        f"{1e3 * reg['final_distance_to_attractor_max']:.2g} mm",
        f"H = 1 everywhere (same noise): RMS {const['velocity_deviation_rms_inside']:.3g} m/s inside, "
        f"{const['velocity_deviation_rms_outside']:.3g} outside (stationary theory "
        f"{th['velocity_deviation_rms_stationary']:.3g}); ratio inside/outside "
        f"{const['ratio_inside_outside']:.2f} vs {reg['ratio_inside_outside']:.2f} with H(x); displacement "
        f"before the region {1e3 * const['displacement_max_before_entry']:.1f} mm",
    ]
    return FigureResult("fig14", TITLE, int(seed), clean(p), clean(numbers), arrays, summary)


def _draw_paths(ax, result: FigureResult, variant: str, lo, hi, grid: int) -> None:
    a, p = result.arrays, result.params
    if variant == "region":
        circle = np.linspace(0.0, 2.0 * np.pi, 200)
        c, r, w = p["region_center"], p["region_radius"], p["region_margin"]
        ax.fill(c[0] + (r + w) * np.cos(circle), c[1] + (r + w) * np.sin(circle), color="#ffe2bd", lw=0)
        ax.fill(c[0] + r * np.cos(circle), c[1] + r * np.sin(circle), color="#ffc27a", lw=0)
    else:
        ax.set_facecolor("#ffe2bd")  # compliant everywhere
    g1, g2 = np.meshgrid(np.linspace(lo[0], hi[0], grid), np.linspace(lo[1], hi[1], grid))
    V = _ds(p)(np.column_stack([g1.ravel(), g2.ravel()]))
    ax.streamplot(g1, g2, V[:, 0].reshape(g1.shape), V[:, 1].reshape(g1.shape), color="0.8",
                  density=0.9, linewidth=0.5, arrowsize=0.7)
    ax.plot(a["x_clean"][:, 0], a["x_clean"][:, 1], "k--", lw=1.0, label="DS, no force")
    for k, x in enumerate(a[f"x_{variant}"]):
        ax.plot(x[:, 0], x[:, 1], lw=0.9, color=f"C{k}", label=f"run {k + 1}")
    ax.plot(*p["x0"], "ks", ms=6)
    ax.plot(0, 0, "k*", ms=11)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")


def _path_panel(ax, result: FigureResult, variant: str, title: str, zoom: bool) -> None:
    if zoom:
        c = result.params["region_center"]
        lo, hi = (c[0] - 0.32, c[1] - 0.22), (c[0] + 0.4, c[1] + 0.2)
    else:
        lo, hi = (-1.0, -0.7), (0.15, 0.4)
    _draw_paths(ax, result, variant, lo, hi, 30 if zoom else 40)
    ax.set_xlabel("$x_1$ [m]")
    ax.set_ylabel("$x_2$ [m]")
    style(ax, legend=False)
    ax.set_title(title, fontsize=8, loc="left")


def plot(result: FigureResult, path):
    """(a) paths with H(x); (b, c) zoom with H(x) and with H = 1; (d) velocity deviation; (e) displacement."""
    plt = pyplot()
    a, n = result.arrays, result.numbers
    t = a["t"]
    fig = plt.figure(figsize=(13, 8.5))
    gs = fig.add_gridspec(2, 6, height_ratios=[1.0, 0.9])
    top = [fig.add_subplot(gs[0, 2 * i:2 * i + 2]) for i in range(3)]
    axes = [fig.add_subplot(gs[1, 0:3]), fig.add_subplot(gs[1, 3:6])]
    _path_panel(top[0], result, "region", "(a) H(x): compliant in the disk (orange), DS elsewhere", False)
    top[0].legend(loc="lower right", fontsize=7, framealpha=0.8)
    _path_panel(top[1], result, "region", "(b) zoom, H(x)", True)
    _path_panel(top[2], result, "constant", "(c) zoom, H = 1 everywhere (fixed admittance), same noise", True)
    for variant, ls, lw in (("constant", ":", 0.7), ("region", "-", 1.1)):
        speed = np.linalg.norm(a[f"xa_{variant}"], axis=2)
        disp = np.linalg.norm(a[f"x_{variant}"] - a["x_clean"][None], axis=2)
        for k in range(len(speed)):
            axes[0].plot(t, speed[k], ls=ls, lw=lw, color=f"C{k}")
            axes[1].plot(t, 1e3 * disp[k], ls=ls, lw=lw, color=f"C{k}")
    for ax in axes:
        ax.plot([], [], "k-", lw=1.1, label="H(x)")
        ax.plot([], [], "k:", lw=0.7, label="H = 1")
        for m in a["H_region"] > 0:
            idx = np.flatnonzero(m)
            if idx.size:
                ax.axvspan(t[idx[0]], t[idx[-1]], color="#ffb35c", alpha=0.06, lw=0)
        ax.set_xlabel("time [s]")
    reg = n["region"]
    style(axes[0], r"$\|\dot x_d - f(x)\| = \|\dot x_a\|$ [m/s]")
    axes[0].set_title(f"(d) deviation from the DS velocity (colour: run; orange: in the region)\n"
                         f"H(x): RMS {reg['velocity_deviation_rms_inside']:.3f} m/s inside, "
                         f"{reg['velocity_deviation_rms_outside']:.3f} outside", fontsize=8, loc="left")
    style(axes[1], r"$\|x - x_{clean}\|$ [mm]")
    tau = n["theory"]["time_constant"]
    axes[1].set_title(f"(e) displacement from the force-free run: with H(x) it starts in the region, grows\n"
                      f"for about M_a / D_a = {tau:g} s after the exit (the admittance's memory), then the "
                      f"DS absorbs it", fontsize=8, loc="left")
    fig.suptitle("Fig. 14 - " + TITLE, fontsize=10)
    fig.tight_layout()
    return save(fig, path)
