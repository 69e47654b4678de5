"""Matplotlib access for the package: headless (Agg) unless a GUI is asked for.

Use :func:`pyplot` instead of importing ``matplotlib.pyplot`` directly so that figures
render on machines without a display, and :func:`save_figure` to write them atomically.
"""

from __future__ import annotations

import os
from pathlib import Path

from lfd_ds._io import atomic_path

__all__ = ["pyplot", "save_figure"]


def pyplot(gui: bool = False):
    """Return ``matplotlib.pyplot`` with the Agg backend unless ``gui`` is true."""
    import matplotlib

    if not gui:
        matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | os.PathLike, dpi: int = 120) -> Path:
    """Save ``fig`` to ``path`` atomically (format from the suffix) and close it."""

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=path.suffix.lstrip(".") or "png")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path
