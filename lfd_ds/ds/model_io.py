"""Model files: versioned, human-readable JSON, re-certified on load; export to LASA's YAML.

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

Loading (:func:`load_model`) refuses, with :class:`~lfd_ds.errors.ModelFileError`, a
file that is missing, not JSON (for example truncated), of another format or version,
with missing or malformed fields, whose hash does not match (edited or corrupted), or
whose re-computed certificate fails: a file edited to be unstable is refused even when
its hash has been fixed up. Writes are atomic: a failed save leaves an existing file
intact, and an uncertified model is never written.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from lfd_ds._io import atomic_write_text, to_jsonable
from lfd_ds.errors import DataError, ModelFileError, StabilityError
from lfd_ds.ds.gmm_ds import GMMDS

__all__ = ["save_model", "load_model", "export_lasa_yaml", "model_to_dict", "FORMAT_NAME", "FORMAT_VERSION"]

FORMAT_NAME = "lfd_ds.model"
FORMAT_VERSION = 1


# -- JSON helpers ---------------------------------------------------------------------------------


def _plain(obj):
    """Plain JSON types: numpy -> lists/floats, tuples -> lists, non-finite floats -> None."""
    return to_jsonable(obj)


def _canonical(content: dict) -> bytes:
    return json.dumps(content, sort_keys=True, separators=(",", ":"), allow_nan=False,
                      ensure_ascii=True).encode("ascii")


def content_hash(content: dict) -> str:
    """SHA-256 (hex) of the canonical JSON of ``content`` (without its ``sha256`` field)."""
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


# -- saving ---------------------------------------------------------------------------------------


def model_to_dict(model) -> dict:
    """The file content of a fitted SEDS model (without the hash)."""
    from lfd_ds import __version__

    ds = model.ds_
    gmm = getattr(model, "gmm_", None)
    feature = None
    if gmm is not None:
        feature = {"features": getattr(model, "features", None), "weights": gmm.weights_,
                   "means": gmm.means_, "covariances": gmm.covariances_}
    report = getattr(model, "stability_report_", None)
    params = model.get_params(deep=False)
    if not isinstance(params.get("lyapunov"), str):
        params["lyapunov"] = np.asarray(params["lyapunov"], float)
    return _plain({
        "format": FORMAT_NAME, "version": FORMAT_VERSION, "model_type": "SEDS", "lfd_ds_version": __version__,
        "created_utc": _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat(),
        "dim": ds.dim, "n_components": ds.n_components,
        "ds": {"attractor": ds.attractor, "priors": ds.priors, "means": ds.means,
               "covariances": ds.covariances, "A": ds.A, "b": ds.b, "P": ds.P, "max_speed": ds.max_speed},
        "hyperparameters": params, "feature_mixture": feature,
        "training": getattr(model, "training_", {}), "fit_info": getattr(model, "fit_info_", {}),
        "certificate": None if report is None else report.to_dict(),
    })


def save_model(model, path: str | os.PathLike) -> Path:
    """Certify ``model`` and write it to ``path`` atomically (format above).

    The model's own ``stability_report_`` is reused when its fingerprint shows it was made
    for exactly this field and these check options (a model straight from ``fit`` or
    ``load_model``); otherwise (no report, or the model was changed since) the certificate
    is run again.

    Raises
    ------
    StabilityError
        If the model fails its certificate (nothing is written).
    """
    from lfd_ds.ds.certificate import certificate_fingerprint, check_stability

    if getattr(model, "ds_", None) is None:
        raise DataError("save: expected a fitted model (call fit or fit_demos first)")
    seed = getattr(model, "random_state", 0)
    report = getattr(model, "stability_report_", None)
    current = (report is not None and report.certified
               and report.fingerprint == certificate_fingerprint(model, random_state=seed))
    if not current:
        report = check_stability(model, random_state=seed)
    if not report.certified:
        raise StabilityError(f"refusing to save a model that fails its certificate: {report.failures()}",
                             report=report)
    model.stability_report_ = report
    content = model_to_dict(model)
    content["sha256"] = content_hash(content)
    return atomic_write_text(path, _dumps(content) + "\n")


# -- loading --------------------------------------------------------------------------------------


def _field(content: dict, key: str, where: str, kind=dict):
    if key not in content:
        raise ModelFileError(f"{where}: expected a field {key!r}, found none")
    val = content[key]
    if kind is not None and not isinstance(val, kind):
        raise ModelFileError(f"{where}: field {key!r} expected {kind.__name__}, found {type(val).__name__}")
    return val


def _rebuild_gmm(feature: dict | None):
    if not feature:
        return None
    from sklearn.mixture import GaussianMixture

    w, m, c = (np.asarray(feature[k], float) for k in ("weights", "means", "covariances"))
    gmm = GaussianMixture(n_components=len(w), covariance_type="full")
    gmm.weights_, gmm.means_, gmm.covariances_ = w, m, c
    chol = np.linalg.cholesky(c)
    gmm.precisions_cholesky_ = np.swapaxes(np.linalg.inv(chol), 1, 2)
    gmm.precisions_ = gmm.precisions_cholesky_ @ np.swapaxes(gmm.precisions_cholesky_, 1, 2)
    gmm.converged_, gmm.n_iter_, gmm.n_features_in_ = True, 0, m.shape[1]
    return gmm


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
        Missing, truncated or malformed file, unknown format or version, hash mismatch, or
        (with ``check``) a failed certificate.
    """
    from lfd_ds.ds.certificate import check_stability
    from lfd_ds.ds.seds import SEDS

    where = f"model file {str(path)!r}"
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
    if content.get("format") != FORMAT_NAME:
        raise ModelFileError(f"{where}: expected format {FORMAT_NAME!r}, found {content.get('format')!r}")
    if content.get("version") != FORMAT_VERSION:
        raise ModelFileError(f"{where}: expected version {FORMAT_VERSION}, found {content.get('version')!r}")
    stored = _field(content, "sha256", where, str)
    actual = content_hash(content)
    if stored != actual:
        raise ModelFileError(f"{where}: content hash mismatch (stored {stored[:12]}..., computed "
                             f"{actual[:12]}...): the file was edited or corrupted")
    dsd = _field(content, "ds", where)
    try:
        missing = [k for k in ("attractor", "priors", "means", "covariances", "A", "b", "P")
                   if dsd.get(k) is None]
        if missing:
            raise ModelFileError(f"{where}: ds is missing {missing}")
        ds = GMMDS(dsd["priors"], dsd["means"], dsd["covariances"], dsd["A"], dsd["b"], dsd["attractor"],
                   dsd["P"], dsd.get("max_speed"))
        if content.get("dim") != ds.dim or content.get("n_components") != ds.n_components:
            raise ModelFileError(f"{where}: dim/n_components ({content.get('dim')}, "
                                 f"{content.get('n_components')}) do not match the arrays "
                                 f"({ds.dim}, {ds.n_components})")
        params = _field(content, "hyperparameters", where)
        model = SEDS()
        known = model.get_params(deep=False)
        model.set_params(**{k: (tuple(v) if k == "n_components_range" else v)
                            for k, v in params.items() if k in known})
        model.gmm_ = _rebuild_gmm(content.get("feature_mixture"))
    except (DataError, ValueError, TypeError, KeyError, np.linalg.LinAlgError) as exc:
        raise ModelFileError(f"{where}: malformed model ({' '.join(str(exc).split())})") from exc
    model.ds_ = ds
    model._set_learned()
    model.training_ = dict(content.get("training") or {})
    model.fit_info_ = dict(content.get("fit_info") or {})
    if check:
        report = check_stability(model, random_state=model.random_state)
        if not report.certified:
            raise ModelFileError(f"{where}: the stored model fails its stability certificate "
                                 f"({report.failures()})")
        model.stability_report_ = report
    return model


# -- LASA YAML export -----------------------------------------------------------------------------


def _yaml_number(v: float) -> str:
    s = repr(float(v))
    if "e" in s and "." not in s.split("e")[0]:   # 1e-05 -> 1.0e-05 (YAML 1.1 floats need a dot)
        m, e = s.split("e")
        s = f"{m}.0e{e}"
    return s


def _yaml_list(values) -> str:
    return "[" + ", ".join(_yaml_number(v) for v in np.ravel(values, order="F")) + "]"


def export_lasa_yaml(model, path: str | os.PathLike, name: str | None = None) -> Path:
    """Write the model in the YAML layout of LASA's C++ LPV-DS / GMM-DS evaluators.

    Keys (lasa-code-notes §3.4; MATLAB ``save_lpvDS_to_Yaml`` layout): ``name``, ``K``,
    ``M`` (dimension), ``Priors`` (K), ``Mu`` (the M x K matrix of means), ``Sigma`` (the
    M x M x K covariances, full and symmetric), ``A`` (M x M x K), ``attractor`` (M), and,
    when known, ``x0_all`` (M x n demonstration starts) and ``dt``. Every matrix is
    flattened **column-major** (MATLAB order): ``Mu`` lists component after component,
    ``Sigma`` and ``A`` list each component's matrix column by column.

    Their evaluator computes ``x_dot = sum_k gamma_k(x) A_k (x - attractor)``: the offsets
    ``b_k = -A_k x*`` of this package are exactly that convention, so no ``b`` is written
    (a model whose ``b_k`` differ from ``-A_k x*`` is refused). Far from the data their
    code falls back to uniform weights where ours takes the slowest-decaying component;
    both are convex combinations of the certified systems.

    Parameters
    ----------
    model : SEDS or GMMDS
        A certified model (re-checked here).
    path : str or path-like
    name : str, optional
        Model name written to ``name`` (default: the training task or "lfd_ds_model").

    Returns
    -------
    Path

    Raises
    ------
    StabilityError
        If the model fails its certificate.
    DataError
        If some ``b_k`` is not ``-A_k x*``.
    """
    from lfd_ds import __version__
    from lfd_ds.ds.certificate import check_stability

    ds = model if isinstance(model, GMMDS) else model.ds_
    report = check_stability(model)
    if not report.certified:
        raise StabilityError(f"refusing to export a model that fails its certificate: {report.failures()}",
                             report=report)
    res = np.linalg.norm(np.einsum("kij,j->ki", ds.A, ds.attractor) + ds.b, axis=1)
    if np.any(res > report.equilibrium_tolerance):
        raise DataError(f"export_lasa_yaml: expected b_k = -A_k x* (the LPV-DS convention), found residual "
                        f"{res.max():.3g}")
    training = getattr(model, "training_", None) or {}
    name = name or training.get("task") or "lfd_ds_model"
    K, M = ds.n_components, ds.dim
    lines = [
        f"# GMM-based LPV-DS exported by lfd_ds {__version__}:",
        "#   x_dot = sum_k gamma_k(x) A_k (x - attractor),",
        "#   gamma_k(x) = Priors_k N(x | Mu_k, Sigma_k) / sum_j Priors_j N(x | Mu_j, Sigma_j)",
        "# matrices flattened column-major (MATLAB order); units of the training data "
        f"({training.get('units', {}).get('position', 'unknown')})",
        f"name: {json.dumps(str(name))}",
        f"K: {K}",
        f"M: {M}",
        f"Priors: {_yaml_list(ds.priors)}",
        f"Mu: {_yaml_list(ds.means.T)}",
        f"Sigma: {_yaml_list(np.transpose(ds.covariances, (1, 2, 0)))}",
        f"A: {_yaml_list(np.transpose(ds.A, (1, 2, 0)))}",
        f"attractor: {_yaml_list(ds.attractor)}",
    ]
    starts = training.get("starts")
    if starts:
        lines.append(f"x0_all: {_yaml_list(np.asarray(starts, float).T)}")
    if training.get("rate_hz"):
        lines.append(f"dt: {_yaml_number(1.0 / float(training['rate_hz']))}")
    return atomic_write_text(path, "\n".join(lines) + "\n")
