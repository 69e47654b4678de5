"""The software a result was computed with: Python, the machine's architecture and the versions of
the packages whose floating point reaches the numbers (the simulator, the solvers, numpy).

Why it is recorded: a row's numbers depend on the code, the models and the software. On
2026-12-18 a fresh machine printed the main session's block digit for digit, but
``lfd-ds classifier train`` wrote another file than the shipped one: its training windows agreed
with the shipped data to 4e-10, and the classifier's fit (stopped at ``max_iter`` of a non-convex
problem) turned those last digits into other weights. So campaign rows and session metrics name
their environment, and a campaign summary says when its rows come from more than one (a campaign
resumed on another machine).
"""

from __future__ import annotations

import functools
import json
import platform
from importlib import metadata

from lfd_ds._version import __version__

__all__ = ["PACKAGES", "environment", "environment_key"]

#: Distributions whose version is recorded (None when not installed).
PACKAGES = ("numpy", "scipy", "scikit-learn", "cvxpy", "clarabel", "pybullet", "joblib")


@functools.lru_cache(maxsize=1)
def _cached() -> tuple[tuple[str, str | None], ...]:
    items: list[tuple[str, str | None]] = [
        ("lfd_ds", __version__),
        ("python", platform.python_version()),
        ("machine", platform.machine()),
    ]
    for name in PACKAGES:
        try:
            items.append((name, metadata.version(name)))
        except metadata.PackageNotFoundError:
            items.append((name, None))
    return tuple(items)


def environment() -> dict[str, str | None]:
    """``{"lfd_ds", "python", "machine", <package>: version or None}`` of this process (a new dict)."""
    return dict(_cached())


def environment_key(env: dict | None) -> str:
    """A canonical string of an environment record (rows without one: ``"unrecorded"``)."""
    if not env:
        return "unrecorded"
    return json.dumps(env, sort_keys=True, separators=(",", ":"))
