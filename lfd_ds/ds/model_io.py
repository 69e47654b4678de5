"""The model file format: canonical JSON, its SHA-256, the header, atomic writes, validated reads.

This module knows bytes, not models. What goes into the body is the model's own business
(:meth:`SEDS.to_state <lfd_ds.ds.seds.SEDS.to_state>` and
:meth:`SEDS.from_state <lfd_ds.ds.seds.SEDS.from_state>`); certifying on save, refusing an
uncertified model and re-certifying on load are the policy of :mod:`lfd_ds.ds.files`
(:func:`~lfd_ds.ds.files.save_model`, :func:`~lfd_ds.ds.files.load_model`). The LASA YAML
export lives in :mod:`lfd_ds.ds.lasa_yaml`.

File format ``lfd_ds.model`` version 1
--------------------------------------
A JSON object (UTF-8; numbers are shortest round-trip decimals, so values reload bit for
bit; small numeric arrays sit on one line each)::

    format           "lfd_ds.model"
    version          1
    model_type       "SEDS"
    lfd_ds_version   package version that wrote the file
    created_utc      ISO 8601 time stamp
    dim, n_components
    ds               everything needed to evaluate the field and re-check its certificate:
                     attractor (d), priors (K), means (K x d), covariances (K x d x d),
                     A (K x d x d), b (K x d), P (d x d), max_speed (number or null).
                     f(x) = sum_k gamma_k(x) (A_k x + b_k), gamma_k the posteriors of the
                     position mixture (priors, means, covariances); units: those of the data
                     (see training.units; the robot models use m and m/s).
    hyperparameters  the SEDS constructor arguments
    feature_mixture  the GaussianMixture over the clustering features (optional)
    training         data box, extent, time scale, demonstration starts, units, frame, task
    fit_info         solver, status, timings, objective, chosen K and the BIC table, P fit
    certificate      the stability report at save time (informative; recomputed on load)
    sha256           SHA-256 of the canonical JSON (sorted keys, no spaces) of all the
                     other fields

The first five fields are the header (:data:`HEADER_FIELDS`, written by
:func:`write_model_file`); ``dim`` to ``fit_info`` are the model's state
(:meth:`~lfd_ds.ds.seds.SEDS.to_state`) and ``certificate`` the report it was saved with
(:meth:`~lfd_ds.ds.seds.SEDS.save`).

:func:`read_model_file` refuses, with :class:`~lfd_ds.errors.ModelFileError`, a file that
is missing, not JSON (for example truncated), not an object, of another format or version,
without a ``sha256`` or whose hash does not match (edited or corrupted);
:func:`require_field` refuses missing or mistyped fields. Writes are atomic: a failed write
leaves an existing file intact.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
from pathlib import Path

from lfd_ds._io import atomic_write_text, read_versioned_json, to_jsonable
from lfd_ds._version import __version__
from lfd_ds.errors import ModelFileError

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "HEADER_FIELDS", "content_hash", "file_header", "file_label",
           "write_model_file", "read_model_file", "require_field"]

FORMAT_NAME = "lfd_ds.model"
FORMAT_VERSION = 1
#: The fields every model file starts with, in this order.
HEADER_FIELDS = ("format", "version", "model_type", "lfd_ds_version", "created_utc")


# -- bytes ------------------------------------------------------------------------------------------


def _canonical(content: dict) -> bytes:
    return json.dumps(content, sort_keys=True, separators=(",", ":"), allow_nan=False,
                      ensure_ascii=True).encode("ascii")


def content_hash(content: dict) -> str:
    """SHA-256 (hex) of the canonical JSON of ``content`` (without its ``sha256`` field).

    Canonical: sorted keys, no spaces, ASCII, NaN refused. The order of the fields in the
    file does not matter.
    """
    return hashlib.sha256(_canonical({k: v for k, v in content.items() if k != "sha256"})).hexdigest()


def _is_flat(v) -> bool:
    return isinstance(v, list) and all(not isinstance(x, (list, dict)) for x in v)


def _dumps(obj, indent: int = 0) -> str:
    """JSON with one line per innermost list (readable matrices)."""
    pad, inner = " " * indent, " " * (indent + 2)
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {_dumps(v, indent + 2)}" for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list):
        if _is_flat(obj):
            return "[" + ", ".join(json.dumps(x, allow_nan=False) for x in obj) + "]"
        return "[\n" + ",\n".join(inner + _dumps(v, indent + 2) for v in obj) + "\n" + pad + "]"
    return json.dumps(obj, allow_nan=False)


# -- writing --------------------------------------------------------------------------------------


def file_header(model_type: str) -> dict:
    """The header fields (:data:`HEADER_FIELDS`) of a file written now by this package."""
    return {"format": FORMAT_NAME, "version": FORMAT_VERSION, "model_type": model_type,
            "lfd_ds_version": __version__,
            "created_utc": _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()}


def write_model_file(path: str | os.PathLike, model_type: str, body: dict) -> Path:
    """Write header, ``body`` and hash to ``path`` atomically (format above).

    Parameters
    ----------
    path : str or path-like
    model_type : str
        The class of model, e.g. ``"SEDS"`` (what the loader dispatches on).
    body : dict
        The fields after the header, in file order; numpy arrays and scalars are turned
        into plain JSON (non-finite floats become null).

    Returns
    -------
    Path

    Raises
    ------
    ModelFileError
        If ``body`` holds a header field or ``sha256`` (those belong to this module).
    """
    clash = sorted(set(body) & {*HEADER_FIELDS, "sha256"})
    if clash:
        raise ModelFileError(f"model file {str(path)!r}: expected a body without the header fields, "
                             f"found {clash}")
    content = {**file_header(model_type), **to_jsonable(body)}
    content["sha256"] = content_hash(content)
    return atomic_write_text(path, _dumps(content) + "\n")


# -- reading --------------------------------------------------------------------------------------


def file_label(path: str | os.PathLike) -> str:
    """How messages name a model file: ``model file '<path>'``."""
    return f"model file {str(path)!r}"


def require_field(content: dict, key: str, where: str, kind: type | None = dict):
    """``content[key]``, checked to exist and (unless ``kind`` is None) to be a ``kind``.

    Parameters
    ----------
    content : dict
    key : str
    where : str
        Prefix of the message (see :func:`file_label`).
    kind : type or None

    Raises
    ------
    ModelFileError
        If the field is missing or of another type.
    """
    if key not in content:
        raise ModelFileError(f"{where}: expected a field {key!r}, found none")
    val = content[key]
    if kind is not None and not isinstance(val, kind):
        raise ModelFileError(f"{where}: field {key!r} expected {kind.__name__}, found {type(val).__name__}")
    return val


def read_model_file(path: str | os.PathLike) -> dict:
    """Read a model file and check its format, version and hash.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    dict
        Every field of the file (header, model state, ``certificate``, ``sha256``), as JSON
        types. The body is not interpreted here.

    Raises
    ------
    ModelFileError
        Missing or unreadable file, not JSON (truncated or corrupted), not an object,
        another format or version, no ``sha256``, or a hash that does not match.
    """
    where = file_label(path)
    content = read_versioned_json(path, where, FORMAT_NAME, FORMAT_VERSION)
    stored = require_field(content, "sha256", where, str)
    actual = content_hash(content)
    if stored != actual:
        raise ModelFileError(f"{where}: content hash mismatch (stored {stored[:12]}..., computed "
                             f"{actual[:12]}...): the file was edited or corrupted")
    return content
