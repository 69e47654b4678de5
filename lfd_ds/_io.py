"""Small I/O helpers shared by the package: atomic writes and the shipped data folders.

Files are never overwritten in place: content goes to a temporary file in the same
folder, is flushed to disk, and then renamed over the target (``os.replace`` is atomic on
POSIX and Windows). A crash or a failed write leaves the previous file untouched.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from lfd_ds.errors import ModelFileError

__all__ = [
    "read_versioned_json",
    "atomic_path",
    "atomic_write_text",
    "atomic_write_bytes",
    "write_json",
    "to_jsonable",
    "data_dir",
    "repo_root",
]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` on success.

    The temporary file keeps the target's suffix (``np.savez`` and image writers look at
    it). If the body raises, the temporary file is removed and ``path`` is unchanged.

    Examples
    --------
    >>> with atomic_path("demos.npz") as tmp:          # doctest: +SKIP
    ...     np.savez_compressed(tmp, x=x)
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp" + target.suffix,
                                    dir=target.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    # mkstemp creates the file 0600; give it the mode a plain open() would (or the old file's)
    try:
        mode = target.stat().st_mode & 0o777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    os.chmod(tmp, mode)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:  # make sure the bytes are on disk before the rename
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically and return the path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically and return the path."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_json(path: str | os.PathLike, obj, indent: int = 2) -> Path:
    """Serialise ``obj`` as JSON (NaN and infinities refused) and write it atomically."""
    text = json.dumps(obj, indent=indent, allow_nan=False, sort_keys=False, default=_json_default)
    return atomic_write_text(path, text + "\n")


def to_jsonable(obj, digits: int | None = None, max_items: int | None = None, _depth: int = 0):
    """Plain JSON types for ``obj``, recursively.

    numpy arrays and scalars become lists and Python numbers, tuples become lists, paths
    strings, non-finite floats ``None``; anything else its ``repr``.

    Parameters
    ----------
    digits : int, optional
        Round floats to this many significant digits (for human-facing summaries).
    max_items : int, optional
        Longer sequences are cut to this many items, larger arrays replaced by a
        description, and nesting deeper than 5 levels by a ``repr`` (for metadata of unknown
        size, such as an estimator's parameters).
    """

    def rec(v):
        return to_jsonable(v, digits, max_items, _depth + 1)

    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        if not math.isfinite(v):
            return None
        return float(f"{v:.{digits}g}") if digits else v
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, Path):
        return str(obj)
    if max_items is not None and _depth > 5:
        return repr(obj)[:200]
    if isinstance(obj, dict):
        return {str(k): rec(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        items = obj if max_items is None else obj[:max_items]
        return [rec(v) for v in items]
    if isinstance(obj, np.ndarray):
        if max_items is not None and obj.size > max_items:
            return f"array{obj.shape}"
        return rec(obj.tolist())
    return repr(obj)[:200] if max_items is not None else repr(obj)


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"object of type {type(obj).__name__} is not JSON serialisable")


def read_versioned_json(path: str | os.PathLike, where: str, format_name: str, version: int) -> dict:
    """Read a versioned JSON file (a model or a classifier file) and check its header.

    Returns the object; raises :class:`~lfd_ds.errors.ModelFileError` naming ``where`` for a missing
    or unreadable file, text that is not JSON (truncated or corrupted), something other than an
    object, or another ``format`` or ``version``. The caller checks the body and its hash.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ModelFileError(f"{where}: not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelFileError(f"{where}: not readable ({exc})") from exc
    try:
        content = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ModelFileError(f"{where}: not valid JSON, truncated or corrupted "
                             f"({exc.msg} at line {exc.lineno})") from exc
    if not isinstance(content, dict):
        raise ModelFileError(f"{where}: expected a JSON object, found {type(content).__name__}")
    if content.get("format") != format_name:
        raise ModelFileError(f"{where}: expected format {format_name!r}, found {content.get('format')!r}")
    if content.get("version") != version:
        raise ModelFileError(f"{where}: expected version {version}, found {content.get('version')!r}")
    return content


def repo_root() -> Path:
    """The source checkout holding this package (meaningful for editable installs)."""
    return Path(__file__).resolve().parent.parent


def data_dir(name: str) -> Path:
    """Locate a shipped data folder (``"tasks"``, ``"demos"``, ``"scenarios"`` or ``"classifier"``).

    Wheels carry copies under ``lfd_ds/_data/<name>``; a source checkout or an editable
    install uses ``<checkout>/<name>``. The environment variable ``LFD_DS_<NAME>_DIR``
    overrides both. Never relative to the current working directory.
    """
    override = os.environ.get(f"LFD_DS_{name.upper()}_DIR")
    if override:
        return Path(override)
    packaged = Path(__file__).resolve().parent / "_data" / name
    if packaged.is_dir():
        return packaged
    return repo_root() / name
