"""Reaching tasks of the simulated UR5: attractor, start region, workspace, scripted-operator settings.

A task lives in a TOML file (``tasks/<name>.toml``, found through
:func:`lfd_ds._io.data_dir`); its name is the file's stem. Positions are metres in the UR5
base frame (``"ur5_base"``: UR's *Base* frame, z up; the person works on the -y side). Example::

    description = "reach to a target low on the person's left, in front of the robot"
    attractor = [-0.22, -0.52, 0.18]

    [start]                      # box the demonstrations start in
    low = [-0.05, -0.42, 0.26]
    high = [0.30, -0.25, 0.40]

    [workspace]                  # box of the workspace rule
    low = [-0.35, -0.60, 0.10]
    high = [0.35, -0.22, 0.42]

    [teleop]                     # the scripted operator (lfd_ds.actors.teleop); defaults shown
    peak_speed = [0.15, 0.30]    # m/s
    via_points = [0, 2]          # how many
    via_fraction = [0.25, 0.75]  # where along the way
    via_offset = [0.02, 0.08]    # m, away from the straight line
    tremor_amplitude = [0.0001, 0.0005]  # m RMS
    tremor_band = [8.0, 12.0]    # Hz
    rest = 0.2                   # s at rest on the attractor at the end
    min_distance = 0.15          # m, nearest start to the attractor

Every problem raises :class:`~lfd_ds.errors.ConfigError` naming the file, the key, what was
expected and what was found. This module checks the schema and the geometry of the boxes only;
whether a robot can reach the task is the robot's question
(:func:`lfd_ds.robots.reach.check_reachable` for the UR5).
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lfd_ds._io import data_dir
from lfd_ds.errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["Task", "TeleopSpec", "load_task", "load_tasks", "tasks_dir", "FRAME"]

#: Frame every task is expressed in.
FRAME = "ur5_base"

_TOP_KEYS = {"name", "description", "frame", "attractor", "orientation", "start", "workspace", "teleop"}
_TELEOP_DEFAULTS = {
    "peak_speed": (0.15, 0.30),
    "via_points": (0, 2),
    "via_fraction": (0.25, 0.75),
    "via_offset": (0.02, 0.08),
    "tremor_amplitude": (0.0001, 0.0005),
    "tremor_band": (8.0, 12.0),
    "rest": 0.2,
    "min_distance": 0.15,
}


@dataclass(frozen=True)
class TeleopSpec:
    """What the scripted operator draws from, per demonstration (uniform in each range).

    Attributes
    ----------
    peak_speed : (float, float)
        Peak TCP speed of the planned minimum-jerk motion (m/s).
    via_points : (int, int)
        Number of via-points (inclusive range).
    via_fraction : (float, float)
        Where the via-points sit along the start-attractor line (fractions in (0, 1)).
    via_offset : (float, float)
        Distance of a via-point from that line (m).
    tremor_amplitude : (float, float)
        RMS amplitude of the hand tremor (m).
    tremor_band : (float, float)
        Frequency band of the tremor (Hz).
    rest : float
        Time at rest on the attractor at the end of a demonstration (s).
    min_distance : float
        Smallest distance from a start to the attractor (m).
    """

    peak_speed: tuple[float, float] = _TELEOP_DEFAULTS["peak_speed"]
    via_points: tuple[int, int] = _TELEOP_DEFAULTS["via_points"]
    via_fraction: tuple[float, float] = _TELEOP_DEFAULTS["via_fraction"]
    via_offset: tuple[float, float] = _TELEOP_DEFAULTS["via_offset"]
    tremor_amplitude: tuple[float, float] = _TELEOP_DEFAULTS["tremor_amplitude"]
    tremor_band: tuple[float, float] = _TELEOP_DEFAULTS["tremor_band"]
    rest: float = _TELEOP_DEFAULTS["rest"]
    min_distance: float = _TELEOP_DEFAULTS["min_distance"]

    def as_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in self.__dict__.items()}


@dataclass(frozen=True, eq=False)
class Task:
    """A reaching task in the UR5 base frame.

    Attributes
    ----------
    name : str
    description : str
    attractor : ndarray, shape (3,)
        Target position (m).
    start_low, start_high : ndarray, shape (3,)
        Box the demonstrations start in (m).
    workspace_low, workspace_high : ndarray, shape (3,)
        Workspace box (m).
    orientation : ndarray, shape (4,)
        TCP orientation held during the task (x, y, z, w); tool down by default.
    teleop : TeleopSpec
    path : Path or None
        File it was loaded from.
    """

    name: str
    description: str
    attractor: np.ndarray
    start_low: np.ndarray
    start_high: np.ndarray
    workspace_low: np.ndarray
    workspace_high: np.ndarray
    orientation: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0, 0.0]))
    teleop: TeleopSpec = field(default_factory=TeleopSpec)
    path: Path | None = None

    @property
    def workspace(self) -> tuple[np.ndarray, np.ndarray]:
        """``(low, high)`` of the workspace box."""
        return self.workspace_low.copy(), self.workspace_high.copy()

    @property
    def start_region(self) -> tuple[np.ndarray, np.ndarray]:
        """``(low, high)`` of the start box."""
        return self.start_low.copy(), self.start_high.copy()

    def as_dict(self) -> dict:
        """JSON-ready description (for metadata)."""
        return {
            "name": self.name, "description": self.description, "frame": FRAME,
            "attractor": self.attractor.tolist(), "orientation": self.orientation.tolist(),
            "start": {"low": self.start_low.tolist(), "high": self.start_high.tolist()},
            "workspace": {"low": self.workspace_low.tolist(), "high": self.workspace_high.tolist()},
            "teleop": self.teleop.as_dict(),
        }


def tasks_dir() -> Path:
    """The folder of the shipped task files."""
    return data_dir("tasks")


class _Checker:
    def __init__(self, path: Path):
        self.path = path

    def fail(self, key: str, expected: str, found) -> ConfigError:
        return ConfigError(f"task file {str(self.path)!r}: key {key!r}: expected {expected}, found {found!r}")

    def vector(self, table: dict, key: str, n: int, where: str = "") -> np.ndarray:
        full = f"{where}{key}"
        if key not in table:
            raise self.fail(full, f"{n} numbers", "nothing (missing)")
        v = table[key]
        if (not isinstance(v, list) or len(v) != n
                or not all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in v)
                or not all(math.isfinite(a) for a in v)):
            raise self.fail(full, f"a list of {n} finite numbers", v)
        return np.array(v, dtype=float)

    def box(self, table: dict, key: str) -> tuple[np.ndarray, np.ndarray]:
        sub = table.get(key)
        if not isinstance(sub, dict):
            raise self.fail(key, "a table with 'low' and 'high'",
                            sub if sub is not None else "nothing (missing)")
        extra = set(sub) - {"low", "high"}
        if extra:
            raise self.fail(f"{key}.{sorted(extra)[0]}", "only 'low' and 'high'", sorted(extra))
        lo, hi = self.vector(sub, "low", 3, f"{key}."), self.vector(sub, "high", 3, f"{key}.")
        if np.any(lo >= hi):
            raise self.fail(key, "low < high on every axis", {"low": lo.tolist(), "high": hi.tolist()})
        return lo, hi

    def range(self, table: dict, key: str, integer: bool = False, positive: bool = False,
              unit: tuple[float, float] | None = None) -> tuple:
        full = f"teleop.{key}"
        v = table[key]
        kind = int if integer else (int, float)
        if (not isinstance(v, list) or len(v) != 2 or any(isinstance(a, bool) for a in v)
                or not all(isinstance(a, kind) for a in v) or not all(math.isfinite(a) for a in v)):
            what = "two integers [min, max]" if integer else "two numbers [min, max]"
            raise self.fail(full, what, v)
        lo, hi = v
        if lo > hi or lo < 0 or (positive and lo <= 0):
            need = "0 < min <= max" if positive else "0 <= min <= max"
            raise self.fail(full, need, v)
        if unit is not None and not (unit[0] < lo and hi < unit[1]):
            raise self.fail(full, f"values strictly between {unit[0]} and {unit[1]}", v)
        return (int(lo), int(hi)) if integer else (float(lo), float(hi))

    def number(self, table: dict, key: str, positive: bool = False) -> float:
        v = table[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0 \
                or (positive and v <= 0):
            raise self.fail(f"teleop.{key}", "a number > 0" if positive else "a number >= 0", v)
        return float(v)


def _parse(path: Path, data: dict) -> Task:
    c = _Checker(path)
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise c.fail(sorted(unknown)[0], f"one of {sorted(_TOP_KEYS)}", sorted(unknown)[0])
    name = path.stem
    if "name" in data and data["name"] != name:
        raise c.fail("name", f"the file's stem {name!r} (or no name key)", data["name"])
    description = data.get("description", "")
    if not isinstance(description, str):
        raise c.fail("description", "a string", description)
    frame = data.get("frame", FRAME)
    if frame != FRAME:
        raise c.fail("frame", repr(FRAME), frame)
    attractor = c.vector(data, "attractor", 3)
    orientation = np.array([0.0, 1.0, 0.0, 0.0])
    if "orientation" in data:
        orientation = c.vector(data, "orientation", 4)
        n = float(np.linalg.norm(orientation))
        if abs(n - 1.0) > 1e-6:
            raise c.fail("orientation", "a unit quaternion (x, y, z, w)", data["orientation"])
    start_lo, start_hi = c.box(data, "start")
    ws_lo, ws_hi = c.box(data, "workspace")

    teleop_table = data.get("teleop", {})
    if not isinstance(teleop_table, dict):
        raise c.fail("teleop", "a table", teleop_table)
    unknown = set(teleop_table) - set(_TELEOP_DEFAULTS)
    if unknown:
        k = sorted(unknown)[0]
        raise c.fail(f"teleop.{k}", f"one of {sorted(_TELEOP_DEFAULTS)}", k)
    t = {**{k: list(v) if isinstance(v, tuple) else v for k, v in _TELEOP_DEFAULTS.items()}, **teleop_table}
    teleop = TeleopSpec(
        peak_speed=c.range(t, "peak_speed", positive=True),
        via_points=c.range(t, "via_points", integer=True),
        via_fraction=c.range(t, "via_fraction", unit=(0.0, 1.0)),
        via_offset=c.range(t, "via_offset"),
        tremor_amplitude=c.range(t, "tremor_amplitude"),
        tremor_band=c.range(t, "tremor_band", positive=True),
        rest=c.number(t, "rest"),
        min_distance=c.number(t, "min_distance"),
    )
    # geometry: everything inside the workspace, starts far enough from the attractor
    if np.any(attractor <= ws_lo) or np.any(attractor >= ws_hi):
        raise c.fail("attractor", f"a point inside the workspace box {ws_lo.tolist()}..{ws_hi.tolist()}",
                     attractor.tolist())
    if np.any(start_lo < ws_lo) or np.any(start_hi > ws_hi):
        raise c.fail("start", f"a box inside the workspace box {ws_lo.tolist()}..{ws_hi.tolist()}",
                     {"low": start_lo.tolist(), "high": start_hi.tolist()})
    farthest = float(np.linalg.norm(np.maximum(np.abs(start_lo - attractor), np.abs(start_hi - attractor))))
    if farthest < teleop.min_distance:
        raise c.fail("teleop.min_distance", f"at most {farthest:.3f} m (the start box's farthest corner "
                     "from the attractor)", teleop.min_distance)
    return Task(name=name, description=description, attractor=attractor, start_low=start_lo,
                start_high=start_hi, workspace_low=ws_lo, workspace_high=ws_hi, orientation=orientation,
                teleop=teleop, path=path)


def load_task(name_or_path: str | os.PathLike) -> Task:
    """Load and validate a task by name (from :func:`tasks_dir`) or from a ``.toml`` path.

    Raises
    ------
    ConfigError
        If the task does not exist or its file is invalid.
    """
    text = str(name_or_path)
    if text.endswith(".toml") or os.sep in text or "/" in text:
        path = Path(text)
    else:
        path = tasks_dir() / f"{text}.toml"
        if not path.is_file():
            known = sorted(p.stem for p in tasks_dir().glob("*.toml"))
            raise ConfigError(f"task {text!r}: expected one of {known} (in {str(tasks_dir())!r}), found no "
                              f"such task")
    if not path.is_file():
        raise ConfigError(f"task file {str(path)!r}: expected an existing file, found nothing there")
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"task file {str(path)!r}: expected valid TOML, found a syntax error "
                          f"({exc})") from exc
    return _parse(path, data)


def load_tasks() -> dict[str, Task]:
    """Every task in :func:`tasks_dir`, by name (sorted)."""
    return {p.stem: load_task(p) for p in sorted(tasks_dir().glob("*.toml"))}
