"""What is reported about a session: its metrics, the Fig. 13-like time series, the 3-D path, the
animation, the comparison table. Every file is written atomically (:mod:`lfd_ds._io`).

* :func:`compute_metrics`: the metrics of issue 5 and the targets, from a
  :class:`~lfd_ds.experiments.session.SessionResult`;
* :func:`plot_session`: forces (the F/T force the controller read; the person's force dashed,
  which the controller never sees), h and the tank energy, the beliefs, desired and real
  velocities, with guidance phases shaded green, disturbances red and the robot's role on top,
  as in Fig. 13 of Khoramshahi & Billard (2020);
* :func:`plot_path3d`: the TCP path, coloured by phase, over the demonstrations (faint) with the
  attractors;
* :func:`write_animation`: a GIF (Pillow) of PyBullet's headless renderer, replayed from the
  recorded joint angles after the run (so rendering does not slow the control loop), 320x240 at
  10 fps, with a text overlay of the time, the phase, h and the active task; an MP4 too when
  imageio-ffmpeg is installed;
* :func:`compare_table`: the side-by-side table of ``--compare`` (markdown and JSON).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from lfd_ds._io import atomic_path, atomic_write_text, write_json
from lfd_ds.plotting import pyplot, save_figure

__all__ = ["compute_metrics", "TARGETS", "plot_session", "plot_path3d", "write_animation", "compare_table",
           "roles", "ROLES", "TASK_COLORS"]

#: The issue's targets: metric -> (comparison, bound).
TARGETS = {
    "false_detections": ("==", 0),
    "max_deviation_under_disturbance_m": ("<=", 0.005),
    "detection_latency_s": ("<=", 1.0),
    "final_error_m": ("<=", 0.01),
    "real_time_factor": (">=", 10.0),
}
DETECTED = 0.9          # h counted as "detected" (the paper's T_u level, A.1)
ONSET = 0.1             # h counted as a detection episode (false detections)
LET_GO_GRACE = 0.5      # s after the let-go in which an episode still counts as the person's
SETTLE = 1.0            # s after a disturbance still attributed to it

#: Colours of the tasks in every picture.
TASK_COLORS = {"null": "0.6", "retreat": "tab:blue", "reach-left": "tab:orange", "reach-right": "tab:green"}
_FALLBACK = ["tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"]
#: Roles of the robot (Sec. 6.3), in the order of :func:`roles`' codes.
ROLES = ("stiff leader", "compliant", "passive follower", "proactive follower")
_ROLE_COLORS = ("0.85", "#fde0a0", "#f6a96b", "#7fc97f")
#: Camera of the animation: a three-quarter view from the person's side (-y), framing the
#: shared workspace of the tasks; the person's left (-x) is on the left of the picture.
CAMERA = {"target": (0.0, -0.36, 0.3), "distance": 1.15, "yaw": 20.0, "pitch": -22.0}


def _color(name: str, k: int = 0) -> str:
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
    for d in res.scenario.disturbances:
        ax.axvspan(d.start, max(d.end, d.start + 0.08), color="tab:red", alpha=0.25, lw=0)


def plot_session(res, path: str | Path, dpi: int = 110) -> Path:
    """Write the Fig. 13-like time series of a :class:`~lfd_ds.experiments.session.SessionResult`."""
    plt = pyplot()
    t = res.t
    fig, axes = plt.subplots(5, 1, figsize=(12, 11), sharex=True,
                             gridspec_kw={"height_ratios": [0.35, 1.3, 1, 1, 1.3]})
    ax_role, ax_f, ax_h, ax_b, ax_v = axes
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
    if not np.all(np.isnan(res.energy)):
        from lfd_ds.experiments.session import DETECTOR

        ax_e = ax_h.twinx()
        ax_e.plot(t, res.energy, color="k", lw=0.9, label="tank energy E")
        ax_e.axhline(DETECTOR["trigger"], color="k", ls=":", lw=0.7)
        ax_e.axhline(DETECTOR["tank_size"], color="k", ls="--", lw=0.7)
        ax_e.set_ylim(-0.2, DETECTOR["tank_size"] * 1.08)
        ax_e.set_ylabel("E (J); E_t dotted, E_m dashed", fontsize=8)
        lines = ax_h.get_lines()[:1] + ax_e.get_lines()[:1]
        ax_h.legend(lines, [ln.get_label() for ln in lines], loc="upper left", bbox_to_anchor=(1.06, 1),
                    fontsize=8, frameon=False)
    # beliefs
    for k, name in enumerate(res.task_names):
        ax_b.plot(t, res.beliefs[:, k], color=_color(name, k), lw=1.3, ls=":" if name == "null" else "-",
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
    targets = res.metrics.get("targets", {})
    behaviour = [e["ok"] for k, e in targets.items() if k != "real_time_factor" and e["ok"] is not None]
    verdict = ("" if not behaviour else
               "; interaction targets " + ("met" if all(behaviour) else "MISSED"))
    fig.suptitle(f"session '{res.scenario.name}' (seed {res.seed}), controller {res.controller}: "
                 f"green = guidance (person in contact), red = disturbance{verdict}", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path, dpi=dpi)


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
        col = _color(name, k)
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
        ax.plot(x[sel, 0], x[sel, 1], x[sel, 2], color=_color(p["task"]),
                lw=2.4 if not guided else 1.4, ls=(0, (2, 1.5)) if guided else "-",
                label=f"{p['name']} ({p['start']:.1f}-{p['end']:.1f} s)")
    ax.scatter(*x[0], marker="s", s=50, color="k", label="start")
    for d in res.scenario.disturbances:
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


def _overlay(img: np.ndarray, lines: list[str]):
    from PIL import Image, ImageDraw, ImageFont

    im = Image.fromarray(img)
    draw = ImageDraw.Draw(im)
    font = ImageFont.load_default()
    y = 2
    for line in lines:
        box = draw.textbbox((3, y), line, font=font)
        draw.rectangle((box[0] - 2, box[1] - 1, box[2] + 2, box[3] + 1), fill=(255, 255, 255))
        draw.text((3, y), line, fill=(0, 0, 0), font=font)
        y = box[3] + 3
    return im


def write_animation(res, path: str | Path, fps: float = 10.0, size: tuple[int, int] = (320, 240),
                    mp4: bool | None = None) -> dict:
    """Render the session to a GIF (and an MP4 when possible), replaying the recorded joints.

    Parameters
    ----------
    res : SessionResult
    path : path
        The ``.gif`` to write; the MP4 goes next to it with the ``.mp4`` suffix.
    fps : float
        Frames per second of simulated time (10).
    size : (int, int)
        Width and height in pixels.
    mp4 : bool, optional
        Write the MP4 (None: when imageio-ffmpeg is installed).

    Returns
    -------
    dict
        ``gif``, ``mp4`` (path or None), ``frames``, ``render_s`` (PyBullet rendering and overlay),
        ``encode_s``.
    """
    from lfd_ds.errors import require
    from lfd_ds.robots.ur5 import UR5Sim

    require("PIL", "sim")
    from PIL import Image
    path = Path(path)
    t = res.t
    n = int(math.floor(len(t) * res.dt * fps + 1e-9))
    idx = np.minimum(np.round(np.arange(n) / (fps * res.dt)).astype(int), len(t) - 1)  # frame i at i / fps
    step = max(1, int(round(1.0 / (fps * res.dt))))
    frames = []
    w, h = size
    t0 = time.perf_counter()
    with UR5Sim(seed=0) as sim:
        sim.reset()
        for k, name in enumerate(n for n in res.task_names if n != "null"):
            rgba = _rgba(_color(name, k))
            sim.add_marker(res.attractors[name], radius=0.02, rgba=rgba)
        hidden = np.array([0.0, 0.0, -5.0])
        hand = sim.add_marker(hidden, radius=0.03, rgba=(0.93, 0.72, 0.58, 1.0))
        bump = sim.add_marker(hidden, radius=0.025, rgba=(0.9, 0.1, 0.1, 1.0))
        names = res.task_names
        for k in idx:
            sim.set_joint_positions(res.joints[k])
            tcp = res.x[k]
            touching = res.person[k] >= 0 and np.linalg.norm(res.force_human[k]) > 0
            sim.move_marker(hand, tcp + np.array([0.0, -0.04, 0.0]) if touching else hidden)
            hit = np.linalg.norm(res.force_disturbance[max(0, k - step + 1):k + 1], axis=1).max() > 2.0
            sim.move_marker(bump, tcp + np.array([0.04, 0.0, 0.0]) if hit else hidden)
            img = sim.render(width=w, height=h, **CAMERA)
            phase = res.phase_at(float(t[k]))
            hk = res.h[k]
            lines = [f"t = {t[k]:5.1f} s   h = {'n/a' if math.isnan(hk) else f'{hk:.2f}'}",
                     f"{phase['name'] if phase else ''}",
                     f"robot's task: {names[int(np.argmax(res.beliefs[k]))]}"]
            frames.append(_overlay(img, lines))
    render_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    pal = _palette(frames)
    gif = [im.quantize(palette=pal, dither=Image.Dither.NONE) for im in frames]
    with atomic_path(path) as tmp:
        gif[0].save(tmp, format="GIF", save_all=True, append_images=gif[1:],
                    duration=int(round(1000 / fps)), loop=0)
    out = {"gif": path, "mp4": None, "frames": len(frames), "render_s": render_s}
    if mp4 is None:
        try:
            import imageio.v2  # noqa: F401
            import imageio_ffmpeg  # noqa: F401
            mp4 = True
        except ImportError:
            mp4 = False
    if mp4:
        import warnings

        import imageio.v2 as imageio

        mp4_path = path.with_suffix(".mp4")
        try:
            with atomic_path(mp4_path) as tmp:
                writer = imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=8,
                                            format="FFMPEG")
                for im in frames:
                    writer.append_data(np.asarray(im))
                writer.close()
            out["mp4"] = mp4_path
        except Exception as exc:  # noqa: BLE001 - the MP4 is optional; the GIF is written
            warnings.warn(f"write_animation: no MP4 ({type(exc).__name__}: {exc}); the GIF is written",
                          RuntimeWarning, stacklevel=2)
    out["encode_s"] = time.perf_counter() - t1
    return out


def _palette(frames: list, colors: int = 128):
    """One palette for every frame (from a strip of 12 of them): fast, and no flicker."""
    from PIL import Image

    pick = frames[:: max(1, len(frames) // 12)][:12]
    w, h = pick[0].size
    strip = Image.new("RGB", (w * len(pick), h))
    for i, im in enumerate(pick):
        strip.paste(im, (i * w, 0))
    return strip.quantize(colors=colors, method=Image.Quantize.FASTOCTREE)


def _rgba(color: str) -> tuple[float, float, float, float]:
    from matplotlib.colors import to_rgba

    return tuple(float(c) for c in to_rgba(color))


def _mm(v):
    if v is None:
        return None
    if isinstance(v, list):
        return [_mm(a) for a in v]
    return round(1000.0 * v, 3)


def _fmt(v, nd: int = 3) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    if isinstance(v, list):
        return ", ".join(_fmt(a, nd) for a in v)
    return str(v)


def compare_table(results: dict, md_path: str | Path, json_path: str | Path) -> dict:
    """Write the side-by-side comparison of several controllers on the same scenario and seed.

    Parameters
    ----------
    results : dict
        controller name -> SessionResult.
    md_path, json_path : path

    Returns
    -------
    dict
        The table as written to JSON (``rows``: one dict per controller).
    """
    from lfd_ds.experiments.session import CONTROLLERS

    rows = []
    for name, res in results.items():
        m = res.metrics
        lat = m.get("detection_latency_s") or []
        rows.append({
            "controller": name,
            "description": CONTROLLERS.get(name, ""),
            "human_work_J": m.get("human_work_total_J"),
            "human_impulse_Ns": m.get("human_impulse_total_Ns"),
            "guidance_duration_s": [g["duration_s"] for g in m.get("guidance_phases", [])],
            "recognition_time_s": m.get("recognition_time_s"),
            "recognized": m.get("recognized"),
            "recognized_at_release": m.get("recognized_at_release"),
            "tracking_error_rms_mps": m.get("tracking_error_rms_mps"),
            "max_deviation_under_disturbance_m": m.get("max_deviation_under_disturbance_m"),
            "final_error_m": m.get("final_error_m"),
            "false_detections": m.get("false_detections"),
            "detection_latency_s": lat if name == "proposed" else None,
        })
    sc = next(iter(results.values())).scenario
    seed = next(iter(results.values())).seed
    table = {"scenario": sc.name, "seed": seed, "rows": rows,
             "notes": {"human_work_J": "sum over guidance phases of int F_h . x' dt (person's force, true "
                                       "velocity)",
                       "human_impulse_Ns": "sum over guidance phases of int |F_h| dt",
                       "tracking_error_rms_mps": "RMS of |x' - x_t'| over the autonomous phases",
                       "max_deviation_under_disturbance_m": "largest |x - x_ref| change over a disturbance "
                                                            "window (x_ref: the run without disturbances)"}}
    write_json(json_path, table)
    cols = [("controller", "controller"), ("human work (J)", "human_work_J"),
            ("human impulse (N s)", "human_impulse_Ns"), ("guidance durations (s)", "guidance_duration_s"),
            ("recognition times (s)", "recognition_time_s"),
            ("task at each release", "recognized_at_release"),
            ("tracking error RMS (mm/s)", "tracking_error_rms_mps"),
            ("max deviation under disturbance (mm)", "max_deviation_under_disturbance_m"),
            ("final errors (mm)", "final_error_m"), ("false detections", "false_detections")]
    in_mm = {"tracking_error_rms_mps", "max_deviation_under_disturbance_m", "final_error_m"}
    lines = [f"# Comparison on scenario '{sc.name}' (seed {seed})", "",
             "| " + " | ".join(c for c, _ in cols) + " |", "|" + "---|" * len(cols)]
    for row in rows:
        lines.append("| " + " | ".join(_fmt(_mm(row[k]) if k in in_mm else row[k]) for _, k in cols) + " |")
    lines += ["", *(f"* `{r['controller']}`: {r['description']}" for r in rows), "",
              *(f"* {k}: {v}" for k, v in table["notes"].items()), ""]
    atomic_write_text(md_path, "\n".join(lines))
    return table


# ------------------------------------------------------------------------------------------
# metrics
# ------------------------------------------------------------------------------------------

def _first(mask: np.ndarray, t: np.ndarray) -> float | None:
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


def _r(v, nd: int = 4):
    return None if v is None or not math.isfinite(v) else round(float(v), nd)


def compute_metrics(res) -> dict:
    """The session's metrics (all times in s, distances in m, forces in N) of a
    :class:`~lfd_ds.experiments.session.SessionResult`.

    * ``false_detections``: detection episodes (maximal runs of ``h > 0.1``) that start while no
      person guides, i.e. outside every ``[first contact, last let-go + 0.5 s]``; the episode of a
      guidance may outlast the let-go (h decays for some seconds) and is not counted. None without
      a detector. ``false_detection_times_s``, ``time_in_false_detections_s``,
      ``max_h_in_false_detections`` describe them.
    * ``release_time_s`` (per guidance phase, in ``guidance_phases``): from the last let-go to
      ``h <= 0.1``, with ``predicted_release_time_s`` from eq. 19 for the h at the let-go and no
      input power (the lingering virtual velocity times the sensor bias makes it longer or shorter).
    * ``max_deviation_under_disturbance_m``: over every disturbance window (from its onset to
      1 s after its end) that does not overlap a guidance (from 0.5 s before the first contact to
      the end of its detection episode, or to 0.5 s after the let-go without a detector), the largest
      ``|(x - x_ref)(t) - (x - x_ref)(t0)|``, ``x_ref`` the same run without disturbances (same
      seed, same sensor noise) and ``t0`` the onset (the offset removes differences carried over
      from earlier events). ``deviation_per_disturbance_m`` lists them.
    * ``detection_latency_s`` (per guidance phase): first ``h >= 0.9`` after the first contact,
      minus the first contact; ``detection_onset_s``: the same for ``h > 0.1``.
    * ``recognition_time_s`` (per guidance phase): first time the intended task's belief exceeds
      0.5 after the first contact (until the next guidance), minus the first contact.
    * ``recognized``: the tasks the adaptation switched to (largest belief), in order;
      ``switches``: when; ``recognized_at_release``: the active task when each guidance ended.
    * ``final_error_m`` (per autonomous phase): ``|x - x*|`` of the phase's task at its end.
    * ``human_work_J`` / ``human_impulse_Ns`` (per guidance phase): ``int F_h . x' dt`` and
      ``int |F_h| dt`` over the phase; ``human_peak_force_N``; ``contact_time_s``.
    * ``tracking_error_rms_mps``: RMS of ``|x' - x_t'|`` over the autonomous phases.
    * ``real_time_factor``: simulated time / wall time of the control loop;
      ``real_time_factor_cpu``: the same with the process's CPU time (insensitive to other load on a
      shared machine, for reference; the target uses the wall time).
    """
    from lfd_ds.experiments.session import DETECTOR

    t, dt = res.t, res.dt
    x, v = res.x, res.x_dot
    names = list(res.task_names)
    phases = res.phases
    guid = [p for p in phases if p["kind"] == "guidance"]
    auto = [p for p in phases if p["kind"] == "autonomous"]
    has_h = res.controller == "proposed"
    guided = [(p["start"], p["end"] + LET_GO_GRACE) for p in guid]

    def in_windows(tt: float, wins) -> bool:
        return any(a <= tt < b for a, b in wins)

    m: dict = {"scenario": res.scenario.name, "seed": res.seed, "controller": res.controller}
    # -- detection episodes and false detections
    episodes: list[tuple[float, float, float]] = []           # (start, end, max h)
    if has_h:
        h = res.h
        above = h > ONSET
        first = np.flatnonzero(above & ~np.r_[False, above[:-1]])
        last = np.flatnonzero(above & ~np.r_[above[1:], False])
        episodes = [(float(t[a]), float(t[b]) + dt, float(h[a:b + 1].max()))
                    for a, b in zip(first, last, strict=True)]
        false = [e for e in episodes if not in_windows(e[0], guided)]
        m["false_detections"] = len(false)
        m["false_detection_times_s"] = [_r(e[0], 3) for e in false]
        m["time_in_false_detections_s"] = _r(sum(e[1] - e[0] for e in false), 3)
        m["max_h_in_false_detections"] = _r(max((e[2] for e in false), default=0.0), 4)
    else:
        m["false_detections"] = None
    windows = []                                                # guidance spans for the deviation
    for p, (a, b) in zip(guid, guided, strict=True):
        own = [e for e in episodes if a <= e[0] < b]
        windows.append((p["start"] - 0.5, max([b] + [e[1] for e in own])))
    # -- deviation under disturbance
    devs = []
    ref = res.reference
    for d in res.scenario.disturbances:
        a, b = d.start, d.end + SETTLE
        entry = {"kind": d.kind, "start_s": _r(d.start, 3), "amplitude_N": _r(d.amplitude, 2)}
        if any(a < e and b > s for s, e in windows):
            entry["skipped"] = "overlaps a guidance"
        elif ref is None:
            entry["skipped"] = "no reference run"
        else:
            sel = (t >= a) & (t < b)
            i0 = int(np.flatnonzero(sel)[0])
            diff = (x - ref.x)[sel] - (x[i0] - ref.x[i0])
            entry["deviation_m"] = _r(float(np.max(np.linalg.norm(diff, axis=1))), 9)
        devs.append(entry)
    vals = [e["deviation_m"] for e in devs if "deviation_m" in e]
    m["max_deviation_under_disturbance_m"] = max(vals) if vals else None
    m["deviation_per_disturbance_m"] = devs
    # -- beliefs: switches
    winner = np.argmax(res.beliefs, axis=1)
    sw = np.flatnonzero(winner[1:] != winner[:-1]) + 1
    m["initial_task"] = names[int(winner[0])]
    m["switches"] = [{"t_s": _r(float(t[i]), 3), "from": names[int(winner[i - 1])],
                      "to": names[int(winner[i])]} for i in sw]
    m["recognized"] = [s["to"] for s in m["switches"]]
    # -- guidance phases
    lat, onset, rec, work, imp, at_rel, per = [], [], [], [], [], [], []
    starts = [p["start"] for p in guid] + [math.inf]
    for j, p in enumerate(guid):
        c, e = p["start"], p["end"]
        after = t >= c
        col = names.index(p["task"])
        d_lat = d_on = t_rel = t_pred = None
        if has_h:
            hit = _first(after & (res.h >= DETECTED), t)
            d_lat = None if hit is None else hit - c
            hit = _first(after & (res.h > ONSET), t)
            d_on = None if hit is None else hit - c
            k_go = min(int(np.searchsorted(t, e)), len(t) - 1)
            h_go = float(res.h[k_go])
            back = _first((t >= e) & (res.h <= ONSET), t)
            t_rel = None if back is None else back - e
            if h_go >= 1.0:
                t_pred = math.inf                   # a full, uncapped tank never drains
            elif h_go > ONSET:          # eq. 19 with no input: 1 - h grows as exp(P_d t / (E_m - E_t))
                t_pred = math.log((1 - ONSET) / (1 - h_go)) * (DETECTOR["tank_size"] - DETECTOR["trigger"]) \
                    / DETECTOR["dissipation"]
            else:
                t_pred = 0.0
        hit = _first(after & (t < starts[j + 1]) & (res.beliefs[:, col] > 0.5), t)
        d_rec = None if hit is None else hit - c
        sel = (t >= c) & (t < e)
        F = res.force_human[sel]
        vm = 0.5 * (v[sel] + v[np.minimum(np.flatnonzero(sel) + 1, len(t) - 1)])    # mean over each tick
        w = float(np.sum(np.einsum("ij,ij->i", F, vm)) * dt)
        J = float(np.sum(np.linalg.norm(F, axis=1)) * dt)
        ke = min(int(np.searchsorted(t, e)), len(t) - 1)
        active = names[int(winner[ke])]
        wrong = sorted({s["to"] for s in m["switches"] if c <= s["t_s"] < e and s["to"] != p["task"]})
        lat.append(_r(d_lat, 3))
        onset.append(_r(d_on, 3))
        rec.append(_r(d_rec, 3))
        work.append(_r(w, 3))
        imp.append(_r(J, 3))
        at_rel.append(active)
        per.append({"name": p["name"], "task": p["task"], "start_s": _r(c, 3), "end_s": _r(e, 3),
                    "duration_s": _r(e - c, 3), "detection_latency_s": lat[-1],
                    "detection_onset_s": onset[-1], "recognition_time_s": rec[-1],
                    "recognized_at_release": active, "wrong_recognitions": wrong,
                    "human_work_J": work[-1], "human_impulse_Ns": imp[-1],
                    "human_peak_force_N": _r(float(np.max(np.linalg.norm(F, axis=1), initial=0.0)), 2),
                    "contact_time_s": _r(float(np.sum(np.linalg.norm(F, axis=1) > 0) * dt), 3),
                    "release_time_s": _r(t_rel, 3), "predicted_release_time_s": _r(t_pred, 3),
                    "engagements": p.get("engagements"), "person_succeeded": p.get("person_succeeded"),
                    "events": p.get("events", [])})
    m["detection_latency_s"] = lat
    m["detection_onset_s"] = onset
    m["recognition_time_s"] = rec
    m["recognized_at_release"] = at_rel
    m["human_work_J"] = work
    m["human_impulse_Ns"] = imp
    # -- autonomous phases
    fe, pa, sq, n_sq = [], [], 0.0, 0
    for p in auto:
        ke = min(int(np.searchsorted(t, p["end"])) - 1, len(t) - 1)
        err = float(np.linalg.norm(x[ke] - res.attractors[p["task"]]))
        fe.append(_r(err, 9))
        sel = (t >= p["start"]) & (t < p["end"])
        te = np.linalg.norm(v[sel] - res.x_dot_task[sel], axis=1)
        sq += float(np.sum(te ** 2))
        n_sq += int(sel.sum())
        near = np.flatnonzero(sel & (np.linalg.norm(x - res.attractors[p["task"]], axis=1) > 0.01))
        pa.append({"name": p["name"], "task": p["task"], "start_s": _r(p["start"], 3),
                   "end_s": _r(p["end"], 3),
                   "final_error_m": fe[-1], "active_task_at_end": names[int(winner[ke])],
                   "last_time_off_target_s": _r(float(t[near[-1]]), 3) if near.size else None,
                   "tracking_error_rms_mps": _r(float(np.sqrt(np.mean(te ** 2))) if te.size else None, 5)})
    m["final_error_m"] = fe
    m["tracking_error_rms_mps"] = _r(math.sqrt(sq / n_sq) if n_sq else None, 5)
    m["human_work_total_J"] = _r(float(np.nansum([a for a in work if a is not None])), 3)
    m["human_impulse_total_Ns"] = _r(float(np.nansum([a for a in imp if a is not None])), 3)
    loop = res.timing.get("loop_s", math.nan)
    m["real_time_factor"] = _r(res.timing.get("simulated_s", math.nan) / loop if loop > 0 else None, 2)
    m["real_time_factor_method"] = ("simulated time / wall time of the control loop (physics, F/T, "
                                    "controller, person, recording; time.perf_counter); rendering excluded")
    cpu = res.timing.get("loop_cpu_s", math.nan)
    m["real_time_factor_cpu"] = _r(res.timing.get("simulated_s", math.nan) / cpu if cpu > 0 else None, 2)
    m["simulated_s"] = _r(res.timing.get("simulated_s"), 3)
    m["loop_wall_s"] = _r(loop, 3)
    m["guidance_phases"] = per
    m["autonomous_phases"] = pa
    m["controller_faults"] = {k: int(v) for k, v in res.faults.items()}
    m["targets"] = _targets(m)
    m["all_targets_met"] = all(e["ok"] for e in m["targets"].values() if e["ok"] is not None)
    return m


def _targets(m: dict) -> dict:
    out = {}
    for key, (op, bound) in TARGETS.items():
        val = m.get(key)
        vals = val if isinstance(val, list) else [val]
        if val is None or (isinstance(val, list) and not val):
            ok = None
        elif any(a is None for a in vals):
            ok = False                               # e.g. a guidance never detected
        elif op == "==":
            ok = all(a == bound for a in vals)
        elif op == "<=":
            ok = all(a <= bound for a in vals)
        else:
            ok = all(a >= bound for a in vals)
        out[key] = {"value": val, "target": f"{op} {bound}", "ok": ok}
    return out
