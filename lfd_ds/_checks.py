"""The one check of a positive scalar parameter, for every constructor that takes one."""

from __future__ import annotations

import math
import numbers

from lfd_ds.errors import ConfigError

__all__ = ["positive"]


def positive(name: str, value, *, allow_zero: bool = False, allow_none: bool = False) -> float | None:
    """``value`` as a float if it is a finite real number > 0 (>= 0 with ``allow_zero``).

    A bool or a string is not a number here (``True`` is not a time step, ``"2"`` is a typo in a
    config); numpy scalars are. ``allow_none`` lets None through (an optional limit). Anything
    else raises :class:`~lfd_ds.errors.ConfigError` naming ``name``, what was expected and what
    was found.
    """
    if value is None and allow_none:
        return None
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or (value == 0 and not allow_zero):
        need = ">= 0" if allow_zero else "> 0"
        also = " or None" if allow_none else ""
        raise ConfigError(f"{name}: expected a finite number {need}{also}, found {value!r}")
    return float(value)
