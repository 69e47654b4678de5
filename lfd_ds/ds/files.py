"""Saving and loading certified models: the policy on top of the file format.

Three parts meet here, and only here:

* :mod:`lfd_ds.ds.model_io` knows the bytes: canonical JSON, SHA-256, header, atomic
  writes, validated reads. It knows no model class.
* The model classes know their content: :meth:`SEDS.to_state <lfd_ds.ds.seds.SEDS.to_state>`
  and :meth:`SEDS.from_state <lfd_ds.ds.seds.SEDS.from_state>`.
* This module knows the rules: :func:`load_model` reads and validates the file,
  dispatches on its ``model_type`` (:data:`MODEL_TYPES`), rebuilds the model and
  re-certifies it, refusing a model that fails (a file edited to be unstable is refused
  even when its hash has been fixed up); :func:`save_model` writes any model of
  :data:`MODEL_TYPES` after certifying it and refuses an uncertified one.

Why :func:`save_model` calls the model's own ``save``: this module imports :mod:`~lfd_ds.ds.seds`
(loading has to build a ``SEDS``), so ``SEDS.save`` cannot call up into it without an import
cycle. ``SEDS.save`` therefore does the writing itself from the two lower pieces
(:func:`~lfd_ds.ds.certificate.current_report` for "certified, reusing a certificate that still
holds", :func:`~lfd_ds.ds.model_io.write_model_file` for the bytes), and :func:`save_model` is
the type-checked entry point for any model class. Dependencies inside ``lfd_ds.ds`` run one way::

    model_io, certificate  <-  seds  <-  files
"""

from __future__ import annotations

import os
from pathlib import Path

from lfd_ds.ds import certificate
from lfd_ds.ds.model_io import file_label, read_model_file, require_field
from lfd_ds.ds.seds import MODEL_TYPE as SEDS_MODEL_TYPE
from lfd_ds.ds.seds import SEDS
from lfd_ds.errors import DataError, ModelFileError

__all__ = ["MODEL_TYPES", "save_model", "load_model"]

#: ``model_type`` of a file -> the class that reads it (``from_state``) and writes it (``save``).
MODEL_TYPES: dict[str, type] = {SEDS_MODEL_TYPE: SEDS}


def save_model(model, path: str | os.PathLike) -> Path:
    """Certify ``model`` and write it to ``path`` atomically (format of :mod:`lfd_ds.ds.model_io`).

    The model's own ``stability_report_`` is reused when its fingerprint shows it was made
    for exactly this field and these check options (a model straight from ``fit`` or
    :func:`load_model`); otherwise (no report, or the model was changed since) the
    certificate is run again.

    Parameters
    ----------
    model : SEDS
        A fitted model of one of the :data:`MODEL_TYPES`.
    path : str or path-like

    Returns
    -------
    Path

    Raises
    ------
    DataError
        If ``model`` is of no known model type or is not fitted.
    StabilityError
        If the model fails its certificate (nothing is written).
    """
    if not isinstance(model, tuple(MODEL_TYPES.values())):
        raise DataError(f"save_model: expected a model of type {' or '.join(MODEL_TYPES)}, "
                        f"found {type(model).__name__}")
    return model.save(path)


def load_model(path: str | os.PathLike, check: bool = True):
    """Read a model file, verify it and (by default) re-check its certificate.

    Parameters
    ----------
    path : str or path-like
    check : bool
        Re-run :func:`~lfd_ds.ds.certificate.check_stability` and refuse a failing model;
        ``False`` only validates the file (``lfd-ds check`` uses it to print the report).

    Returns
    -------
    SEDS
        A fitted estimator (``model(X)``, ``A_``, ``stability_report_`` when checked, ...).

    Raises
    ------
    ModelFileError
        Missing, truncated or malformed file, unknown format, version or model type, hash
        mismatch, or (with ``check``) a failed certificate.
    """
    where = file_label(path)
    content = read_model_file(path)
    model_type = require_field(content, "model_type", where, str)
    cls = MODEL_TYPES.get(model_type)
    if cls is None:
        raise ModelFileError(f"{where}: expected model_type {' or '.join(map(repr, MODEL_TYPES))}, "
                             f"found {model_type!r}")
    try:
        model = cls.from_state(content)
    except DataError as exc:
        raise ModelFileError(f"{where}: malformed model ({' '.join(str(exc).split())})") from exc
    if check:
        # through the module, so that a patched check_stability is seen (tests count the calls)
        report = certificate.check_stability(model, random_state=model.random_state)
        if not report.certified:
            raise ModelFileError(f"{where}: the stored model fails its stability certificate "
                                 f"({report.failures()})")
        model.stability_report_ = report
    return model
