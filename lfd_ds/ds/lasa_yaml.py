"""Export of a certified model to the YAML layout of LASA's C++ LPV-DS / GMM-DS evaluators.

See :func:`export_lasa_yaml`. The file is an interchange format for LASA's tools, not a
model file of this package (that is :mod:`lfd_ds.ds.model_io`): it cannot be loaded back.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from lfd_ds._io import atomic_write_text
from lfd_ds._version import __version__
from lfd_ds.ds import certificate
from lfd_ds.ds.gmm_ds import GMMDS
from lfd_ds.errors import DataError, StabilityError

__all__ = ["export_lasa_yaml"]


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
    ds = model if isinstance(model, GMMDS) else model.ds_
    report = certificate.check_stability(model)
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
