"""Vector fields: analytic DS, GMM-weighted linear DS, the SEDS estimator, Lyapunov certificates.

Every dynamical system is a callable ``ds(X) -> X_dot`` vectorised over ``X`` of shape
(N, d) (a single point of shape (d,) returns shape (d,)), with ``dim`` and ``attractor``
attributes: the :class:`~lfd_ds.ds.base.DynamicalSystem` protocol.

Modules, each importing only from those above it in this list (and from ``lfd_ds.errors``,
``lfd_ds._io``, ``lfd_ds.plotting``, ``lfd_ds.data``)::

    base            DynamicalSystem, SupportsAtPoint (protocols)
    analytic        LinearDS, NullDS, PolarDS
    gmm_ds          GMMDS, the mixture of linear systems
    lyapunov        learn_lyapunov_matrix (stage 2 of SEDS), solve_checked
    certificate     check_stability, StabilityReport, current_report
    model_io        the model file format (bytes, hash, header, validation)
    lasa_yaml       export_lasa_yaml
    plots           plot_field
    mixture         stage 1 of SEDS (scikit-learn's GaussianMixture)
    linear_systems  stage 3 of SEDS (cvxpy, imported when a program is built)
    seds            SEDS
    files           save_model, load_model

``import lfd_ds.ds`` needs numpy only. The names that need scikit-learn (``SEDS``,
``save_model``, ``load_model``: about 0.9 s of imports) are loaded on first use, so the
interaction controller, which imports :mod:`lfd_ds.ds.analytic`, does not pay for them.
"""

from __future__ import annotations

import importlib

from lfd_ds.ds.analytic import LinearDS, NullDS, PolarDS
from lfd_ds.ds.base import DynamicalSystem, SupportsAtPoint
from lfd_ds.ds.certificate import StabilityReport, check_stability
from lfd_ds.ds.gmm_ds import GMMDS
from lfd_ds.ds.lasa_yaml import export_lasa_yaml
from lfd_ds.ds.lyapunov import learn_lyapunov_matrix
from lfd_ds.ds.plots import plot_field

# name -> module, imported on first access (scikit-learn)
_LAZY: dict[str, str] = {
    "SEDS": "lfd_ds.ds.seds",
    "save_model": "lfd_ds.ds.files",
    "load_model": "lfd_ds.ds.files",
}

__all__ = [
    "DynamicalSystem", "SupportsAtPoint", "LinearDS", "NullDS", "PolarDS", "GMMDS", "SEDS",
    "check_stability", "StabilityReport", "learn_lyapunov_matrix", "save_model", "load_model",
    "export_lasa_yaml", "plot_field",
]


def __getattr__(name: str):
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'lfd_ds.ds' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
