"""Recorded wrench logs: what a detector is tuned on (``lfd-ds tune``).

Three formats are read, each a single recording:

* a session trace (``session.npz`` from ``lfd-ds session``): the force the detector got
  (``force_used``, after the spike filter and the bias estimate) when present, else the sensed
  force (``force_sensed``), with its time stamps ``t``;
* a plain ``.npz`` with arrays ``t`` (T,) and ``wrench`` (T, 3 or 6) or ``force`` (T, 3), and
  optionally ``contact`` (T,), whether a person touched the tool (the label; ``lfd-ds classifier
  train --logs`` writes these);
* a ``.csv`` with a header row and columns ``t, fx, fy, fz`` (more columns, such as torques, are
  ignored), in seconds and newtons.

:func:`load_wrench_log` checks them (increasing finite time stamps, at least two samples, finite
forces) and :meth:`WrenchLog.resampled` brings a log to a control period by linear interpolation.
"""

from __future__ import annotations

import csv
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lfd_ds.errors import DataError

__all__ = ["WrenchLog", "load_wrench_log"]


@dataclass(frozen=True)
class WrenchLog:
    """A force recording: ``t`` (T,) s and ``force`` (T, 3) N, with where it came from, and
    ``contact`` (T,) bool when the log says when a person touched the tool."""

    t: np.ndarray
    force: np.ndarray
    source: str
    contact: np.ndarray | None = None

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def resampled(self, dt: float) -> np.ndarray:
        """The force at ``t0, t0 + dt, ...`` (linear interpolation), shape (n, 3)."""
        tt = np.arange(self.t[0], self.t[-1] + 1e-12, dt)
        return np.stack([np.interp(tt, self.t, self.force[:, i]) for i in range(3)], axis=1)

    def resampled_contact(self, dt: float) -> np.ndarray | None:
        """``contact`` at the samples of :meth:`resampled` (nearest earlier sample), or None."""
        if self.contact is None:
            return None
        tt = np.arange(self.t[0], self.t[-1] + 1e-12, dt)
        idx = np.clip(np.searchsorted(self.t, tt + 1e-12, side="right") - 1, 0, len(self.t) - 1)
        return self.contact[idx]


def _check(t, f, where: str, contact=None) -> WrenchLog:
    t = np.asarray(t, dtype=float).reshape(-1)
    f = np.asarray(f, dtype=float)
    if f.ndim != 2 or f.shape[0] != t.shape[0] or f.shape[1] < 3:
        raise DataError(
            f"{where}: expected time stamps (T,) and forces (T, 3 or more), found {t.shape} and {f.shape}"
        )
    if t.shape[0] < 2:
        raise DataError(f"{where}: expected at least 2 samples, found {t.shape[0]}")
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        raise DataError(f"{where}: expected finite, increasing time stamps")
    f = f[:, :3]
    if not np.all(np.isfinite(f)):
        raise DataError(
            f"{where}: expected finite forces, found NaN or inf in {int((~np.isfinite(f)).sum())} values"
        )
    if contact is not None:
        contact = np.asarray(contact).reshape(-1)
        if contact.shape != t.shape:
            raise DataError(f"{where}: expected 'contact' of shape {t.shape}, found {contact.shape}")
        contact = contact.astype(bool)
    return WrenchLog(t, f, where, contact)


def load_wrench_log(path: str | os.PathLike) -> WrenchLog:
    """Read a wrench log (see the module docstring)."""
    p = Path(path)
    where = f"wrench log {str(p)!r}"
    if not p.is_file():
        raise DataError(f"{where}: not found")
    if p.suffix.lower() == ".csv":
        try:
            with open(p, newline="", encoding="utf-8") as fh:
                rows = list(csv.reader(fh))
        except (OSError, UnicodeDecodeError) as exc:
            raise DataError(f"{where}: not readable ({exc})") from exc
        if not rows:
            raise DataError(f"{where}: empty")
        head = [h.strip().lower() for h in rows[0]]
        need = ["t", "fx", "fy", "fz"]
        if any(n not in head for n in need):
            raise DataError(f"{where}: expected a header with columns {need}, found {head}")
        idx = [head.index(n) for n in need]
        try:
            data = np.array([[float(r[i]) for i in idx] for r in rows[1:] if r], dtype=float)
        except (ValueError, IndexError) as exc:
            raise DataError(f"{where}: expected numbers in columns {need} ({exc})") from exc
        if data.ndim != 2 or data.shape[0] < 2:
            raise DataError(f"{where}: expected at least 2 samples")
        return _check(data[:, 0], data[:, 1:4], where)
    try:
        with np.load(p, allow_pickle=False) as z:
            keys = set(z.files)
            if "t" not in keys:
                raise DataError(f"{where}: expected an array 't', found {sorted(keys)}")
            for k in ("force_used", "wrench", "force", "force_sensed"):
                if k in keys:
                    return _check(z["t"], z[k], where, z["contact"] if "contact" in keys else None)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise DataError(f"{where}: not a readable .npz archive ({exc})") from exc
    raise DataError(
        f"{where}: expected an array 'force_used', 'wrench', 'force' or 'force_sensed', found {sorted(keys)}"
    )
