"""The animation of a session: a GIF (Pillow), and an MP4 when imageio-ffmpeg is installed.

:func:`write_animation` replays the recorded joint angles in PyBullet's headless renderer after
the run (so rendering does not slow the control loop), 320x240 at 10 fps, with a text overlay of
the time, the phase, h and the active task.
"""

from __future__ import annotations

import math
import time
import warnings
from pathlib import Path

import numpy as np

from lfd_ds._io import atomic_path
from lfd_ds.errors import require
from lfd_ds.experiments.report.figures import task_color
from lfd_ds.robots.ur5 import UR5Sim

__all__ = ["write_animation", "CAMERA"]

#: Camera of the animation: a three-quarter view from the person's side (-y), framing the
#: shared workspace of the tasks; the person's left (-x) is on the left of the picture.
CAMERA = {"target": (0.0, -0.36, 0.3), "distance": 1.15, "yaw": 20.0, "pitch": -22.0}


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
            rgba = _rgba(task_color(name, k))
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
