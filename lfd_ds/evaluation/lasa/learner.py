"""Learners of the LASA benchmark: picklable factories, the fit call, and a linear baseline.

A learner is any estimator with ``fit(X, X_dot[, attractor])`` and ``predict(X)``; a
factory builds a fresh one per shape from a seed (:class:`LearnerFactory`, which worker
processes can unpickle). ``"seds"`` names :class:`lfd_ds.ds.seds.SEDS`, imported only when
a factory resolves it; ``"linear"`` names :class:`StableLinearDS`.

:class:`StableLinearDS` is a one-component stable linear DS, the floor any learner should
beat: ``x_dot = A (x - x*)``, with A fitted by least squares and then projected (in the
Frobenius norm) onto ``A + A^T <= -2 margin I``: the skew-symmetric part of A is kept and
the eigenvalues of its symmetric part are clipped at ``-margin``. The Lyapunov function
``V = |x - x*|^2`` then certifies global asymptotic stability (the condition of
Khansari-Zadeh & Billard 2011 with a single component). Used by the benchmark's tests and
as ``lfd-ds bench lasa --learner linear``.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError

__all__ = ["NAMED_LEARNERS", "LearnerFactory", "as_factory", "fit_learner", "n_components", "certify",
           "StableLinearDS", "LinearStabilityReport"]

#: Short names of ``--learner`` / :class:`LearnerFactory` targets.
NAMED_LEARNERS: dict[str, str] = {
    "seds": "lfd_ds.ds.seds:SEDS",
    "linear": "lfd_ds.evaluation.lasa.learner:StableLinearDS",
}


@dataclass(frozen=True)
class LearnerFactory:
    """Picklable recipe for a fresh estimator: ``factory(seed) -> estimator``.

    Parameters
    ----------
    target : str or callable
        ``"module:attr"`` (or a short name: ``"seds"``, ``"linear"``), or the class/callable
        itself. It is called with ``random_state=seed`` when it accepts that keyword.
    params : dict
        Further keyword arguments (hyper-parameters).
    """

    target: str | Callable = "seds"
    params: dict = field(default_factory=dict)

    def resolve(self) -> Callable:
        """The class or callable named by ``target`` (its module imported now).

        Raises
        ------
        ConfigError
            If the spec is not ``module:attr`` or names nothing importable.
        """
        if not isinstance(self.target, str):
            return self.target
        spec = NAMED_LEARNERS.get(self.target, self.target)
        mod_name, sep, attr = spec.partition(":")
        if not sep or not attr:
            raise ConfigError(f"learner: expected 'module:callable' or one of {sorted(NAMED_LEARNERS)}, "
                              f"found {self.target!r}")
        try:
            mod = importlib.import_module(mod_name)
        except ModuleNotFoundError as exc:
            raise ConfigError(f"learner {spec}: module {mod_name} is not available ({exc})") from exc
        try:
            return getattr(mod, attr)
        except AttributeError:
            raise ConfigError(f"learner {spec}: {mod_name} has no attribute {attr!r}") from None

    @property
    def spec(self) -> str:
        """``"module:attr"`` of the target (what ``results.json`` records)."""
        if isinstance(self.target, str):
            return NAMED_LEARNERS.get(self.target, self.target)
        return f"{self.target.__module__}:{self.target.__qualname__}"

    def __call__(self, seed: int):
        target = self.resolve()
        kwargs = dict(self.params)
        try:
            takes_seed = "random_state" in inspect.signature(target).parameters
        except (TypeError, ValueError):
            takes_seed = False
        if takes_seed:
            kwargs.setdefault("random_state", seed)
        return target(**kwargs)


def as_factory(make_learner) -> Callable:
    """``make_learner`` as a callable ``seed -> estimator`` (None, a spec string or a class become a
    :class:`LearnerFactory`).

    Raises
    ------
    ConfigError
        If ``make_learner`` is not callable.
    """
    if make_learner is None:
        return LearnerFactory()
    if isinstance(make_learner, str) or inspect.isclass(make_learner):
        return LearnerFactory(make_learner)
    if not callable(make_learner):
        raise ConfigError(f"make_learner: expected a callable seed -> estimator, "
                          f"found {type(make_learner).__name__}")
    return make_learner


def fit_learner(model, X, X_dot, attractor):
    """``model.fit(X, X_dot, attractor=attractor)``, or ``model.fit(X, X_dot)`` when ``fit`` takes no
    attractor; returns what ``fit`` returns."""
    try:
        takes_attractor = "attractor" in inspect.signature(model.fit).parameters
    except (TypeError, ValueError):
        takes_attractor = False
    return model.fit(X, X_dot, attractor=attractor) if takes_attractor else model.fit(X, X_dot)


def n_components(model) -> int | None:
    """K of a fitted learner (``fit_info_``, ``A_`` or ``gmm_``), or None when it does not say."""
    info = getattr(model, "fit_info_", None) or {}
    for key in ("n_components", "K", "chosen_K", "k"):
        val = info.get(key) if isinstance(info, dict) else None
        if isinstance(val, (int, np.integer)):
            return int(val)
    A = getattr(model, "A_", None)
    if isinstance(A, np.ndarray) and A.ndim == 3:
        return int(A.shape[0])
    n = getattr(getattr(model, "gmm_", None), "n_components", None)
    return int(n) if isinstance(n, (int, np.integer)) else None


def certify(model) -> tuple[bool | None, str | None]:
    """(certified, note) from the learner's own ``check_stability()``.

    :class:`~lfd_ds.ds.seds.SEDS` runs :func:`lfd_ds.ds.certificate.check_stability` there
    (seed 0); a learner without the method gives ``(None, "learner has no certificate")``.
    """
    own = getattr(model, "check_stability", None)
    if not callable(own):
        return None, "learner has no certificate"
    report = own()
    ok = bool(getattr(report, "certified", report))
    return ok, None if ok else " ".join(str(report).split())[:500]


# -- the linear baseline ----------------------------------------------------------------------


@dataclass(frozen=True)
class LinearStabilityReport:
    """``certified`` when the largest eigenvalue of A + A^T is below zero."""

    certified: bool
    max_eig_sym: float


class StableLinearDS:
    """Least-squares linear DS projected to ``A + A^T <= -2 margin I``.

    Parameters
    ----------
    margin : float
        Required decay rate of V = |x - x*|^2 per unit |x - x*|^2, in 1/s.
    random_state : int, optional
        Unused (the fit is deterministic); accepted for the benchmark's factory protocol.
    """

    def __init__(self, margin: float = 1e-3, random_state: int | None = None):
        self.margin = margin
        self.random_state = random_state

    def get_params(self, deep: bool = True) -> dict:
        return {"margin": self.margin, "random_state": self.random_state}

    def fit(self, X: npt.ArrayLike, X_dot: npt.ArrayLike, attractor: npt.ArrayLike | None = None
            ) -> StableLinearDS:
        """Fit A on (N, d) positions and velocities; the attractor defaults to the origin."""
        X = np.asarray(X, dtype=float)
        V = np.asarray(X_dot, dtype=float)
        if X.ndim != 2 or X.shape != V.shape or len(X) <= X.shape[1]:
            raise DataError(f"fit: expected X and X_dot of the same shape (N, d) with N > d, "
                            f"found {X.shape} and {V.shape}")
        att = np.zeros(X.shape[1]) if attractor is None else np.asarray(attractor, float).reshape(-1)
        AT, *_ = np.linalg.lstsq(X - att, V, rcond=None)
        A = AT.T
        S, W = 0.5 * (A + A.T), 0.5 * (A - A.T)
        lam, Q = np.linalg.eigh(S)
        S = (Q * np.minimum(lam, -self.margin)) @ Q.T
        self.A_ = S + W
        self.attractor_ = att
        self.fit_info_ = {"n_components": 1, "projected": bool(np.any(lam > -self.margin))}
        return self

    def predict(self, X: npt.ArrayLike) -> np.ndarray:
        """Velocities (N, d) at positions (N, d)."""
        return (np.asarray(X, dtype=float) - self.attractor_) @ self.A_.T

    def check_stability(self) -> LinearStabilityReport:
        """The certificate: eig(A + A^T) < 0."""
        top = float(np.max(np.linalg.eigvalsh(self.A_ + self.A_.T)))
        return LinearStabilityReport(certified=top < 0.0, max_eig_sym=top)
