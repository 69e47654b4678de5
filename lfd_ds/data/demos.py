"""Demonstrations: validated trajectories and the ``.npz`` file that holds a set of them.

A :class:`Demonstration` is one trajectory sampled at increasing times; a :class:`DemoSet`
is an ordered collection with shared metadata (units, frame, rate, source). Every
constructor validates its input and raises :class:`~lfd_ds.errors.DataError` with a
message that names what was expected and what was found.

File format (``DemoSet.save`` / :func:`load_demos`), version 1
---------------------------------------------------------------
A NumPy ``.npz`` archive (compressed, no pickles) with

``meta``
    a 0-d unicode array holding JSON: ``{"format": "lfd_ds.demos", "version": 1,
    "n_demos": int, "units": {...}, "frame": str, "rate_hz": float | null,
    "source": str, "task": str | null, "attractor": list | null, "extra": {...}}``
``times_<i>`` (T_i,), ``positions_<i>`` (T_i, d), ``velocities_<i>`` (T_i, d)
    for demonstration ``i`` (three digits, from ``000``);
``orientations_<i>`` (T_i, 4), ``wrenches_<i>`` (T_i, 6), ``<name>_<i>`` (T_i, ...)
    optional per-sample channels (quaternions as x, y, z, w; wrenches as force then torque).

Writes are atomic: a failed save never damages an existing file.
"""

from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from lfd_ds._io import atomic_path
from lfd_ds.errors import DataError

__all__ = ["Demonstration", "DemoSet", "load_demos", "estimate_velocities", "FORMAT_VERSION"]

FORMAT_NAME = "lfd_ds.demos"
FORMAT_VERSION = 1
MIN_SAMPLES = 5

DEFAULT_UNITS = {"time": "s", "position": "m", "velocity": "m/s", "force": "N", "torque": "N m"}


def _as_float_array(name: str, value, ndim: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{name}: expected a numeric array, found {type(value).__name__}") from exc
    if arr.ndim != ndim:
        want = "(T,)" if ndim == 1 else "(T, d)"
        raise DataError(f"{name}: expected an array of shape {want}, found shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise DataError(f"{name}: expected finite values, found {bad} NaN or infinite entries")
    return arr


def estimate_velocities(times: npt.ArrayLike, positions: npt.ArrayLike, window: int = 9) -> np.ndarray:
    """Smoothed velocities from positions.

    A Savitzky-Golay derivative (quadratic, ``window`` samples) when the sampling is
    uniform, otherwise central differences on Savitzky-Golay-smoothed positions.

    Parameters
    ----------
    times : array-like, shape (T,)
        Strictly increasing time stamps in seconds.
    positions : array-like, shape (T, d)
    window : int
        Odd window length in samples; shrunk to fit short trajectories.

    Returns
    -------
    velocities : ndarray, shape (T, d)
    """
    from scipy.signal import savgol_filter

    t = np.asarray(times, dtype=float)
    x = np.asarray(positions, dtype=float)
    n = len(t)
    if n < 3:
        raise DataError(f"velocity estimation: expected at least 3 samples, found {n}")
    w = min(window, n if n % 2 == 1 else n - 1)
    w = max(w, 3)
    poly = min(2, w - 1)
    dt = np.diff(t)
    if np.ptp(dt) <= 1e-3 * np.mean(dt):
        return savgol_filter(x, w, poly, deriv=1, delta=float(np.mean(dt)), axis=0)
    smooth = savgol_filter(x, w, poly, axis=0)
    return np.gradient(smooth, t, axis=0)


@dataclass(frozen=True, eq=False)
class Demonstration:
    """One demonstrated trajectory.

    Parameters
    ----------
    times : array-like, shape (T,)
        Strictly increasing time stamps in seconds.
    positions : array-like, shape (T, d)
        Positions (for the robot: end-effector in the base frame, metres).
    velocities : array-like, shape (T, d), optional
        Velocities; estimated with :func:`estimate_velocities` when omitted.
    orientations : array-like, shape (T, 4), optional
        Unit quaternions (x, y, z, w).
    wrenches : array-like, shape (T, 6), optional
        Measured external wrench (force, then torque).
    extras : mapping of str to array-like, optional
        Further per-sample channels; each has T rows.

    Raises
    ------
    DataError
        On NaN or infinite values, wrong shapes, fewer than 5 samples, non-increasing
        times or mismatched lengths.
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray | None = None
    orientations: np.ndarray | None = None
    wrenches: np.ndarray | None = None
    extras: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self):
        t = _as_float_array("times", self.times, 1)
        x = _as_float_array("positions", self.positions, 2)
        if len(t) < MIN_SAMPLES:
            raise DataError(f"demonstration: expected at least {MIN_SAMPLES} samples, found {len(t)}")
        if len(x) != len(t):
            raise DataError(f"positions: expected {len(t)} rows (one per time stamp), found {len(x)}")
        if x.shape[1] < 1:
            raise DataError("positions: expected at least one dimension, found 0")
        if np.any(np.diff(t) <= 0):
            raise DataError("times: expected strictly increasing time stamps")
        if self.velocities is None:
            v = estimate_velocities(t, x)
        else:
            v = _as_float_array("velocities", self.velocities, 2)
            if v.shape != x.shape:
                raise DataError(f"velocities: expected shape {x.shape} like positions, found {v.shape}")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "positions", x)
        object.__setattr__(self, "velocities", v)
        for name, width in (("orientations", 4), ("wrenches", 6)):
            val = getattr(self, name)
            if val is not None:
                arr = _as_float_array(name, val, 2)
                if arr.shape != (len(t), width):
                    raise DataError(f"{name}: expected shape ({len(t)}, {width}), found {arr.shape}")
                object.__setattr__(self, name, arr)
        extras = {}
        for key, val in dict(self.extras).items():
            arr = np.asarray(val, dtype=float)
            if arr.ndim == 0 or len(arr) != len(t):
                raise DataError(f"extras[{key!r}]: expected {len(t)} rows, found shape {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise DataError(f"extras[{key!r}]: expected finite values, found NaN or infinite entries")
            extras[key] = arr
        object.__setattr__(self, "extras", extras)

    # -- derived quantities -------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Number of samples T."""
        return len(self.times)

    @property
    def dim(self) -> int:
        """State dimension d."""
        return self.positions.shape[1]

    @property
    def duration(self) -> float:
        """Duration in seconds."""
        return float(self.times[-1] - self.times[0])

    @property
    def start(self) -> np.ndarray:
        """First position, shape (d,)."""
        return self.positions[0].copy()

    @property
    def end(self) -> np.ndarray:
        """Last position, shape (d,)."""
        return self.positions[-1].copy()

    # -- transformations (each returns a new Demonstration) -----------------------------
    def _select(self, idx) -> Demonstration:
        return Demonstration(
            times=self.times[idx],
            positions=self.positions[idx],
            velocities=self.velocities[idx],
            orientations=None if self.orientations is None else self.orientations[idx],
            wrenches=None if self.wrenches is None else self.wrenches[idx],
            extras={k: v[idx] for k, v in self.extras.items()},
        )

    def trimmed(self, speed_threshold: float) -> Demonstration:
        """Drop the standstill at both ends: samples slower than ``speed_threshold``.

        Leading slow samples are removed. Trailing slow samples are collapsed onto the last
        sample, which is kept, so the trajectory still ends exactly where it ended (a slow
        creep into the end point does not move the end point).

        Raises
        ------
        DataError
            If fewer than 5 samples move faster than the threshold.
        """
        speed = np.linalg.norm(self.velocities, axis=1)
        moving = np.flatnonzero(speed > speed_threshold)
        if len(moving) == 0 or moving[-1] - moving[0] + 1 < MIN_SAMPLES:
            raise DataError(
                f"demonstration: expected motion faster than {speed_threshold:g} over at least "
                f"{MIN_SAMPLES} samples, found {len(moving)} moving samples"
            )
        idx = np.arange(moving[0], moving[-1] + 1)
        if idx[-1] != self.n_samples - 1:
            idx = np.append(idx, self.n_samples - 1)
        return self._select(idx)

    def shifted(self, offset: npt.ArrayLike) -> Demonstration:
        """Translate the positions by ``offset`` (shape (d,)); velocities are unchanged."""
        off = np.asarray(offset, dtype=float).reshape(-1)
        if off.shape != (self.dim,):
            raise DataError(f"offset: expected shape ({self.dim},), found {off.shape}")
        return Demonstration(self.times, self.positions + off, self.velocities, self.orientations,
                             self.wrenches, self.extras)

    def subsampled(self, step: int) -> Demonstration:
        """Keep every ``step``-th sample (the last sample is always kept)."""
        if step < 1:
            raise DataError(f"subsample step: expected an integer >= 1, found {step}")
        idx = np.arange(0, self.n_samples, step)
        if idx[-1] != self.n_samples - 1:
            idx = np.append(idx, self.n_samples - 1)
        return self._select(idx)


def _end_tolerance(demos: Sequence[Demonstration], rtol: float, atol: float) -> float:
    allx = np.concatenate([d.positions for d in demos])
    extent = float(np.max(np.ptp(allx, axis=0)))
    return max(atol, rtol * extent)


class DemoSet(Sequence):
    """An ordered set of demonstrations with shared metadata.

    Parameters
    ----------
    demos : iterable of Demonstration
        At least one; all of the same dimension d.
    units : mapping, optional
        Units of each quantity; defaults to SI (s, m, m/s, N, N m).
    frame : str
        Frame the positions are expressed in (e.g. ``"ur5_base"``).
    rate_hz : float, optional
        Nominal sampling rate.
    source : str
        Where the data came from (command line, dataset name, ...).
    task : str, optional
        Task name.
    attractor : array-like, shape (d,), optional
        The common end point, if known.
    extra : mapping, optional
        Further JSON-serialisable metadata.
    """

    def __init__(self, demos: Iterable[Demonstration], units: Mapping[str, str] | None = None,
                 frame: str = "world", rate_hz: float | None = None, source: str = "",
                 task: str | None = None, attractor: npt.ArrayLike | None = None,
                 extra: Mapping | None = None):
        self._demos = list(demos)
        if not self._demos:
            raise DataError("demonstration set: expected at least one demonstration, found none")
        for i, d in enumerate(self._demos):
            if not isinstance(d, Demonstration):
                raise DataError(f"demonstration {i}: expected a Demonstration, found {type(d).__name__}")
        dims = {d.dim for d in self._demos}
        if len(dims) != 1:
            raise DataError(f"demonstration set: expected one common dimension, found {sorted(dims)}")
        self.units = dict(DEFAULT_UNITS if units is None else units)
        self.frame = str(frame)
        self.rate_hz = None if rate_hz is None else float(rate_hz)
        self.source = str(source)
        self.task = task
        if attractor is not None:
            att = np.asarray(attractor, dtype=float).reshape(-1)
            if att.shape != (self.dim,) or not np.all(np.isfinite(att)):
                raise DataError(f"attractor: expected {self.dim} finite values, found {att.tolist()}")
            attractor = att
        self.attractor = attractor
        self.extra = dict(extra or {})

    # -- sequence protocol ----------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._demos)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return self._with(self._demos[i])
        return self._demos[i]

    def __iter__(self) -> Iterator[Demonstration]:
        return iter(self._demos)

    def __repr__(self) -> str:
        n = [d.n_samples for d in self._demos]
        return (f"DemoSet({len(self)} demos, d={self.dim}, samples {min(n)}-{max(n)}, "
                f"frame={self.frame!r}, task={self.task!r})")

    def _with(self, demos, **changes) -> DemoSet:
        kw = dict(units=self.units, frame=self.frame, rate_hz=self.rate_hz, source=self.source,
                  task=self.task, attractor=self.attractor, extra=self.extra)
        kw.update(changes)
        return DemoSet(demos, **kw)

    @property
    def dim(self) -> int:
        """State dimension d."""
        return self._demos[0].dim

    # -- data for learning ------------------------------------------------------------------
    def stacked(self) -> tuple[np.ndarray, np.ndarray]:
        """All samples stacked: ``X`` (N, d) positions and ``X_dot`` (N, d) velocities."""
        X = np.concatenate([d.positions for d in self._demos])
        X_dot = np.concatenate([d.velocities for d in self._demos])
        return X, X_dot

    def end_points(self) -> np.ndarray:
        """Last position of every demonstration, shape (n_demos, d)."""
        return np.stack([d.end for d in self._demos])

    def start_points(self) -> np.ndarray:
        """First position of every demonstration, shape (n_demos, d)."""
        return np.stack([d.start for d in self._demos])

    def common_attractor(self, rtol: float = 0.05, atol: float = 1e-9) -> np.ndarray:
        """The mean end point, after checking that all demonstrations end together.

        The tolerance is ``max(atol, rtol * extent)`` with ``extent`` the largest range of
        the positions along any axis: by default every end point must lie within 5 % of
        the motion's size from the mean end point.

        Raises
        ------
        DataError
            If an end point is farther than the tolerance from the mean end point.
        """
        ends = self.end_points()
        mean = ends.mean(axis=0)
        dist = np.linalg.norm(ends - mean, axis=1)
        tol = _end_tolerance(self._demos, rtol, atol)
        worst = int(np.argmax(dist))
        if dist[worst] > tol:
            raise DataError(
                f"demonstrations do not end at a common attractor: demonstration {worst} ends "
                f"{dist[worst]:.4g} from the mean end point, tolerance {tol:.4g} "
                f"(= max({atol:g}, {rtol:g} x motion extent))"
            )
        return mean

    def check_velocities(self, min_speed: float = 0.0) -> None:
        """Raise :class:`DataError` if a demonstration has (all) zero velocities."""
        for i, d in enumerate(self._demos):
            peak = float(np.max(np.linalg.norm(d.velocities, axis=1)))
            if not peak > min_speed:
                raise DataError(
                    f"demonstration {i}: expected non-zero velocities, found peak speed {peak:g}"
                )

    def preprocessed(self, trim_speed: float | None = None, attractor: npt.ArrayLike | None = None,
                     rtol: float = 0.05) -> DemoSet:
        """Trim standstill at the ends, then translate each demonstration to end at the attractor.

        Parameters
        ----------
        trim_speed : float, optional
            Speed below which leading and trailing samples are dropped; no trimming if None.
        attractor : array-like, shape (d,), optional
            Target end point; defaults to :meth:`common_attractor` (which checks the ends).
        rtol : float
            Relative end-point tolerance passed to :meth:`common_attractor`.
        """
        self.check_velocities()
        demos = list(self._demos)
        if trim_speed is not None:
            demos = [d.trimmed(trim_speed) for d in demos]
        tmp = self._with(demos)
        att = tmp.common_attractor(rtol=rtol) if attractor is None else np.asarray(attractor, float)
        if attractor is not None:
            tmp.common_attractor(rtol=rtol)  # the ends must still agree with each other
        demos = [d.shifted(att - d.end) for d in demos]
        return self._with(demos, attractor=att)

    def split(self, indices: Sequence[int]) -> tuple[DemoSet, DemoSet]:
        """Split into (selected, rest) by demonstration index."""
        sel = set(int(i) for i in indices)
        a = [d for i, d in enumerate(self._demos) if i in sel]
        b = [d for i, d in enumerate(self._demos) if i not in sel]
        return self._with(a), self._with(b)

    # -- file I/O ---------------------------------------------------------------------------
    def metadata(self) -> dict:
        """The JSON metadata written to the file."""
        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "n_demos": len(self),
            "dim": self.dim,
            "units": self.units,
            "frame": self.frame,
            "rate_hz": self.rate_hz,
            "source": self.source,
            "task": self.task,
            "attractor": None if self.attractor is None else [float(v) for v in self.attractor],
            "extra": self.extra,
        }

    def save(self, path: str | os.PathLike) -> Path:
        """Write the set to ``path`` (``.npz``) atomically; see the module docstring."""
        arrays = {"meta": np.array(json.dumps(self.metadata(), allow_nan=False))}
        for i, d in enumerate(self._demos):
            arrays[f"times_{i:03d}"] = d.times
            arrays[f"positions_{i:03d}"] = d.positions
            arrays[f"velocities_{i:03d}"] = d.velocities
            if d.orientations is not None:
                arrays[f"orientations_{i:03d}"] = d.orientations
            if d.wrenches is not None:
                arrays[f"wrenches_{i:03d}"] = d.wrenches
            for k, v in d.extras.items():
                if not k.isidentifier():
                    raise DataError(f"extras key {k!r}: expected an identifier")
                arrays[f"x_{k}_{i:03d}"] = v
        path = Path(path)
        if path.suffix != ".npz":
            raise DataError(f"demonstration file: expected a .npz path, found {str(path)!r}")
        with atomic_path(path) as tmp:
            np.savez_compressed(tmp, **arrays)
        return path


def load_demos(path: str | os.PathLike) -> DemoSet:
    """Load a :class:`DemoSet` written by :meth:`DemoSet.save`.

    Raises
    ------
    DataError
        If the file is missing, not an lfd_ds demonstration archive, of an unknown version,
        truncated, or holds invalid data.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"demonstration file {str(path)!r}: not found")
    try:
        with np.load(path, allow_pickle=False) as npz:
            files = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise DataError(f"demonstration file {str(path)!r}: not a readable .npz archive ({exc})") from exc
    if "meta" not in files:
        raise DataError(f"demonstration file {str(path)!r}: expected a 'meta' entry, found none")
    try:
        meta = json.loads(str(files["meta"]))
    except json.JSONDecodeError as exc:
        raise DataError(f"demonstration file {str(path)!r}: metadata is not valid JSON") from exc
    if meta.get("format") != FORMAT_NAME:
        raise DataError(f"demonstration file {str(path)!r}: expected format {FORMAT_NAME!r}, "
                        f"found {meta.get('format')!r}")
    if meta.get("version") != FORMAT_VERSION:
        raise DataError(f"demonstration file {str(path)!r}: expected version {FORMAT_VERSION}, "
                        f"found {meta.get('version')!r}")
    n = meta.get("n_demos")
    if not isinstance(n, int) or n < 1:
        raise DataError(f"demonstration file {str(path)!r}: bad n_demos {n!r}")
    demos = []
    for i in range(n):
        key = f"{i:03d}"
        missing = [f"{c}_{key}" for c in ("times", "positions", "velocities") if f"{c}_{key}" not in files]
        if missing:
            raise DataError(f"demonstration file {str(path)!r}: truncated, missing {missing}")
        extras = {k[2:-4]: v for k, v in files.items() if k.startswith("x_") and k.endswith("_" + key)}
        try:
            demos.append(Demonstration(
                times=files[f"times_{key}"], positions=files[f"positions_{key}"],
                velocities=files[f"velocities_{key}"], orientations=files.get(f"orientations_{key}"),
                wrenches=files.get(f"wrenches_{key}"), extras=extras))
        except DataError as exc:
            raise DataError(f"demonstration file {str(path)!r}, demonstration {i}: {exc}") from exc
    return DemoSet(demos, units=meta.get("units"), frame=meta.get("frame", "world"),
                   rate_hz=meta.get("rate_hz"), source=meta.get("source", ""), task=meta.get("task"),
                   attractor=meta.get("attractor"), extra=meta.get("extra"))
