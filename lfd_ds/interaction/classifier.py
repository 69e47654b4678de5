"""Guidance detection as two-class classification: a small network on causal window features.

:class:`GuidanceClassifier` is a scikit-learn estimator (``fit`` / ``predict_proba`` / ``predict``,
clonable, hyper-parameters only in ``__init__``) that maps the features of
:mod:`lfd_ds.interaction.features` to ``p(guidance)``: a standardisation and one hidden layer of
``tanh`` units with a logistic output (scikit-learn's ``MLPClassifier`` fits it; the evaluation is
our own few lines of numpy, so a loaded file needs no scikit-learn and runs in microseconds).

File format ``lfd_ds.classifier`` version 1 (JSON, no pickle): ``format``, ``version``,
``lfd_ds_version``, ``feature_names``, ``hyperparameters``, ``scaler`` (``mean``, ``scale``),
``support`` (``low``, ``high``; ``null`` for unbounded),
``layers`` (a list of ``{"W": [[...]], "b": [...]}``), ``training`` (what it was trained on, its
scores), and ``sha256`` over the canonical JSON of the rest. :func:`load_classifier` refuses a file
that is missing, not JSON, of another format or version, for other features (``feature_names`` lists
today's names up to the last one the classifier uses, so a file of the older features keeps its
bytes when newer ones are appended, and loads), with malformed arrays, or whose hash does not match
(edited or corrupted). Writes are atomic.

References
----------
M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to human
guidance in physical human-robot interaction", Autonomous Robots 44, 1411-1429, 2020, Sec. 7.1.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from pathlib import Path

import numpy as np
import numpy.typing as npt

from lfd_ds._io import atomic_write_text, read_versioned_json, to_jsonable
from lfd_ds._version import __version__
from lfd_ds.errors import ConfigError, DataError, ModelFileError
from lfd_ds.interaction.features import FEATURE_NAMES, N_FEATURES

__all__ = ["GuidanceClassifier", "load_classifier", "FORMAT_NAME", "FORMAT_VERSION", "FORCE_SHAPE_FEATURES",
           "NOISE_ROBUST_FEATURES", "FEATURE_SETS", "SHAPE_FEATURES"]

#: The features whose range the support test bounds: the force's *shape*. Its intensity and its
#: duration (how hard, how long: force, slew, energy, power, persistence, level) are left unbounded,
#: because a stronger or longer push than any seen is still a push.
SHAPE_FEATURES = ("consistency", "agreement", "slew_ratio", "rise", "reversals", "peak_ratio", "rising_age",
                  "slew_smooth_ratio")
#: The default features: the shape of the force only. The tank's own state (h, energy, power) is
#: left out so that one classifier serves any tank (``lfd-ds tune`` chooses the tank and the
#: threshold together), and the robot's motion is left out because the training sessions were run
#: by another controller (the tank alone), whose motion a gated robot would not reproduce: a
#: classifier that learned "the robot moves, so someone guides" would wait for a motion it
#: prevents. Both remain available by name.
FORCE_SHAPE_FEATURES = (
    "force_slow",
    "force_fast",
    "consistency",
    "agreement",
    "slew",
    "slew_ratio",
    "persistence",
    "rise",
    "reversals",
    "flat_age",
    "peak_ratio",
    "rising_age",
)
#: :data:`FORCE_SHAPE_FEATURES` with the slew of the 50 ms low-passed force instead of the raw
#: samples' (``slew_smooth``, ``slew_smooth_ratio`` in the place of ``slew``, ``slew_ratio``), which
#: a hand's ramp, not the sensor's white noise, sets (:mod:`lfd_ds.interaction.features`); opt-in,
#: ``lfd-ds classifier train --features noise-robust`` (docs/learned-detection.md, "The sensor's
#: noise in the features", says what it costs and why the shipped file keeps the raw slew).
NOISE_ROBUST_FEATURES = tuple(
    {"slew": "slew_smooth", "slew_ratio": "slew_smooth_ratio"}.get(n, n) for n in FORCE_SHAPE_FEATURES
)
#: The named feature sets of ``lfd-ds classifier train --features``.
FEATURE_SETS = {"force-shape": FORCE_SHAPE_FEATURES, "noise-robust": NOISE_ROBUST_FEATURES}

FORMAT_NAME = "lfd_ds.classifier"
FORMAT_VERSION = 1


def _canonical(content: dict) -> bytes:
    return json.dumps(
        {k: v for k, v in content.items() if k != "sha256"},
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    ).encode("ascii")


class GuidanceClassifier:
    """``p(guidance)`` from guidance features (see the module docstring).

    Parameters
    ----------
    hidden : int
        Hidden units (0: a logistic regression on the standardised features).
    alpha : float
        L2 penalty.
    max_iter : int
        Iterations of the optimiser (L-BFGS).
    random_state : int or None
    features : tuple of str, optional
        The features used, by name (:data:`~lfd_ds.interaction.features.FEATURE_NAMES`; default
        :data:`FORCE_SHAPE_FEATURES`).
        The input is always the whole feature vector; the classifier picks its columns.
    support_margin : float or None
        Open-set rejection: ``p(guidance) = 0`` for an input outside the *support* of the guidance
        windows seen in training (per shape feature, :data:`SHAPE_FEATURES`, their range widened
        by ``support_margin`` times it; intensity and duration features are not bounded).
        A discriminative model says nothing trustworthy about inputs unlike anything it saw; for
        a gate that lets a person move the robot, "never seen a person do this" must mean "no".
        ``None`` turns it off.

    Attributes
    ----------
    mean_, scale_ : ndarray, shape (n_used,)
    support_ : ndarray, shape (2, n_used)
        Lower and upper bounds of the support (``-inf``/``inf`` when off).
    layers_ : list of (W, b)
    classes_ : ndarray ``[0, 1]``
    training_ : dict
        What the model was fitted on (set by the caller; saved in the file).
    """

    def __init__(
        self,
        hidden: int = 16,
        alpha: float = 1e-3,
        max_iter: int = 400,
        random_state=0,
        features: tuple[str, ...] | None = None,
        support_margin: float | None = 0.1,
    ):
        self.hidden = hidden
        self.support_margin = support_margin
        self.alpha = alpha
        self.max_iter = max_iter
        self.random_state = random_state
        self.features = features

    # -- scikit-learn API --------------------------------------------------------------------------
    def get_params(self, deep: bool = True) -> dict:
        return {
            "hidden": self.hidden,
            "alpha": self.alpha,
            "max_iter": self.max_iter,
            "random_state": self.random_state,
            "features": self.features,
            "support_margin": self.support_margin,
        }

    def _columns_names(self) -> tuple[str, ...]:
        return tuple(FEATURE_NAMES[i] for i in self._columns())

    def _columns(self) -> list[int]:
        names = FORCE_SHAPE_FEATURES if self.features is None else tuple(self.features)
        unknown = [n for n in names if n not in FEATURE_NAMES]
        if unknown or not names or len(set(names)) != len(names):
            raise ConfigError(
                f"features: expected distinct names among {list(FEATURE_NAMES)}, found {list(names)}"
            )
        return [FEATURE_NAMES.index(n) for n in names]

    def set_params(self, **params) -> GuidanceClassifier:
        for k, v in params.items():
            if k not in self.get_params():
                raise ConfigError(
                    f"GuidanceClassifier: expected a parameter among {sorted(self.get_params())}, found {k!r}"
                )
            setattr(self, k, v)
        return self

    def fit(self, X: npt.ArrayLike, y: npt.ArrayLike, sample_weight=None) -> GuidanceClassifier:
        """Fit on features ``X`` (n, n_features) and labels ``y`` (n,) in {0, 1}."""
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.linear_model import LogisticRegression
        from sklearn.neural_network import MLPClassifier

        X = np.asarray(X, dtype=float)
        y = np.asarray(y).astype(int).reshape(-1)
        if X.ndim != 2 or X.shape[1] != N_FEATURES or X.shape[0] != y.shape[0]:
            raise DataError(
                f"GuidanceClassifier.fit: expected X of shape (n, {N_FEATURES}) and y of shape (n,), "
                f"found {X.shape} and {y.shape}"
            )
        if not np.all(np.isfinite(X)):
            raise DataError("GuidanceClassifier.fit: expected finite features, found NaN or inf")
        if set(np.unique(y)) != {0, 1}:
            raise DataError(
                f"GuidanceClassifier.fit: expected labels 0 and 1, found {sorted(set(np.unique(y)))}"
            )
        if int(self.hidden) < 0:
            raise ConfigError(f"hidden: expected an integer >= 0, found {self.hidden!r}")
        cols = self._columns()
        X = X[:, cols]
        mean, scale = X.mean(axis=0), X.std(axis=0)
        scale[scale < 1e-9] = 1.0
        Z = (X - mean) / scale
        if sample_weight is None:  # balance the classes
            w1 = 0.5 / max(1, int(y.sum()))
            w0 = 0.5 / max(1, int((1 - y).sum()))
            sample_weight = np.where(y == 1, w1, w0) * len(y)
        if int(self.hidden) == 0:
            lr = LogisticRegression(C=1.0 / max(self.alpha, 1e-12), max_iter=int(self.max_iter))
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", ConvergenceWarning)
                lr.fit(Z, y, sample_weight=sample_weight)
            self.layers_ = [(lr.coef_.T.copy(), lr.intercept_.copy())]
        else:
            # MLPClassifier has no sample weights: resample to balance the classes
            rng = np.random.default_rng(self.random_state)
            idx1, idx0 = np.flatnonzero(y == 1), np.flatnonzero(y == 0)
            n = max(len(idx1), len(idx0))
            pick = np.concatenate([rng.choice(idx1, n), rng.choice(idx0, n)])
            mlp = MLPClassifier(
                hidden_layer_sizes=(int(self.hidden),),
                activation="tanh",
                solver="lbfgs",
                alpha=float(self.alpha),
                max_iter=int(self.max_iter),
                random_state=self.random_state,
            )
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", ConvergenceWarning)
                mlp.fit(Z[pick], y[pick])
            self.layers_ = [(W.copy(), b.copy()) for W, b in zip(mlp.coefs_, mlp.intercepts_, strict=True)]
        #: whether the optimiser stopped at its tolerance (False: at ``max_iter``; the fit is still used)
        self.converged_ = not any(issubclass(w.category, ConvergenceWarning) for w in caught)
        self.mean_, self.scale_ = mean, scale
        if self.support_margin is None:
            self.support_ = np.stack([np.full(len(cols), -np.inf), np.full(len(cols), np.inf)])
        else:
            if not (math.isfinite(self.support_margin) and self.support_margin >= 0):
                raise ConfigError(
                    f"support_margin: expected a number >= 0 or None, found {self.support_margin!r}"
                )
            pos = X[y == 1]
            lo, hi = pos.min(axis=0), pos.max(axis=0)
            pad = float(self.support_margin) * (hi - lo)
            bounded = np.array([FEATURE_NAMES[c] in SHAPE_FEATURES for c in cols])
            self.support_ = np.stack([np.where(bounded, lo - pad, -np.inf),
                                      np.where(bounded, hi + pad, np.inf)])
        self.classes_ = np.array([0, 1])
        self.n_features_in_ = N_FEATURES
        self.training_ = getattr(self, "training_", {})
        self._prepare()
        return self

    def _prepare(self) -> None:
        self._cols = self._columns()
        self._W = [np.asarray(W, dtype=float) for W, _ in self.layers_]
        self._b = [np.asarray(b, dtype=float) for _, b in self.layers_]
        self._inv_scale = 1.0 / np.asarray(self.scale_, dtype=float)
        self._lo, self._hi = (np.asarray(a, dtype=float) for a in self.support_)
        # the controller's tick (classify): in_support's test on plain floats, (column, low, high)
        self._bounds = list(zip(np.asarray(self._cols).tolist(), self._lo.tolist(), self._hi.tolist(),
                                strict=True))
        self._w_out = self._W[-1][:, 0]

    def _check_fitted(self) -> None:
        if not hasattr(self, "layers_"):
            raise DataError("GuidanceClassifier: expected a fitted classifier (call fit or load_classifier)")

    def decision_function(self, X: npt.ArrayLike) -> np.ndarray:
        """The logit of ``p(guidance)``, shape (n,)."""
        self._check_fitted()
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != N_FEATURES:
            raise DataError(
                f"GuidanceClassifier: expected features of shape (n, {N_FEATURES}), found {X.shape}"
            )
        Z = (X[:, self._cols] - self.mean_) * self._inv_scale
        for W, b in zip(self._W[:-1], self._b[:-1], strict=True):
            Z = np.tanh(Z @ W + b)
        return (Z @ self._W[-1] + self._b[-1]).reshape(-1)

    def in_support(self, X: npt.ArrayLike) -> np.ndarray:
        """Whether each row lies in the support of the training guidance, shape (n,)."""
        self._check_fitted()
        Xc = np.asarray(X, dtype=float)[:, self._cols]
        return np.all((Xc >= self._lo) & (Xc <= self._hi), axis=1)

    def predict_proba(self, X: npt.ArrayLike) -> np.ndarray:
        """``[p(not guidance), p(guidance)]`` per row, shape (n, 2); ``p(guidance) = 0`` outside the
        support."""
        p = 1.0 / (1.0 + np.exp(-np.clip(self.decision_function(X), -50, 50)))
        p = np.where(self.in_support(X), p, 0.0)
        return np.stack([1.0 - p, p], axis=1)

    def predict(self, X: npt.ArrayLike) -> np.ndarray:
        return (self.predict_proba(X)[:, 1] >= 0.5).astype(int)

    def classify(self, features) -> tuple[float, bool]:
        """``(p(guidance), in the support)`` of one feature vector (the controller's tick; ``p`` is 0
        outside the support)."""
        xs = []
        for i, lo, hi in self._bounds:  # in_support's test on floats: a NaN feature is outside too
            v = float(features[i])
            if not lo <= v <= hi:
                return 0.0, False
            xs.append(v)
        z = (np.array(xs) - self.mean_) * self._inv_scale
        for W, b in zip(self._W[:-1], self._b[:-1], strict=True):
            z = np.tanh(z @ W + b)
        s = float(z @ self._w_out + self._b[-1][0])
        return 1.0 / (1.0 + math.exp(-max(-50.0, min(50.0, s)))), True

    def supports(self, features) -> bool:
        """Whether one feature vector lies in the support of the training guidance."""
        return self.classify(features)[1]

    def probability(self, features) -> float:
        """``p(guidance)`` of one feature vector; 0 outside the support."""
        return self.classify(features)[0]

    # -- file format ---------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        self._check_fitted()
        content = to_jsonable(
            {
                "format": FORMAT_NAME,
                "version": FORMAT_VERSION,
                "lfd_ds_version": __version__,
                # the names up to the last one it uses: a file of features that were there before
                # newer ones were appended stays the bytes it was (load_classifier takes a first part)
                "feature_names": list(FEATURE_NAMES[: max(self._columns()) + 1]),
                "hyperparameters": self.get_params(),
                "scaler": {"mean": self.mean_, "scale": self.scale_},
                "support": {
                    "low": [v if math.isfinite(v) else None for v in self.support_[0].tolist()],
                    "high": [v if math.isfinite(v) else None for v in self.support_[1].tolist()],
                },
                "layers": [{"W": W, "b": b} for W, b in self.layers_],
                "training": getattr(self, "training_", {}),
            }
        )
        content["sha256"] = hashlib.sha256(_canonical(content)).hexdigest()
        return content

    def save(self, path: str | os.PathLike) -> Path:
        """Write the classifier file (JSON, atomic)."""
        return atomic_write_text(path, json.dumps(self.to_dict(), indent=1) + "\n")


def load_classifier(path: str | os.PathLike) -> GuidanceClassifier:
    """Read and check a classifier file (see the module docstring)."""
    where = f"classifier file {str(path)!r}"
    content = read_versioned_json(path, where, FORMAT_NAME, FORMAT_VERSION)
    stored = content.get("sha256")
    if not isinstance(stored, str) or stored != hashlib.sha256(_canonical(content)).hexdigest():
        raise ModelFileError(f"{where}: content hash mismatch: the file was edited or corrupted")
    names = content.get("feature_names")
    # features are only ever appended (a definition never changes under its name), so a file
    # written before the newest ones lists a prefix of today's names, and its columns still hold
    if not (isinstance(names, list) and names and names == list(FEATURE_NAMES[: len(names)])):
        raise ModelFileError(
            f"{where}: expected the features {list(FEATURE_NAMES)} or a first part of them, found {names}"
        )
    try:
        params = content["hyperparameters"]
        feats = params.get("features")
        clf = GuidanceClassifier(
            **{k: params[k] for k in ("hidden", "alpha", "max_iter", "random_state")},
            features=None if feats is None else tuple(feats),
            support_margin=params.get("support_margin"),
        )
        cols = clf._columns()
        if max(cols) >= len(names):
            raise ConfigError(f"features {list(clf._columns_names())} beyond the file's feature_names")
        sup = content["support"]
        support = np.array(
            [
                [-np.inf if v is None else float(v) for v in sup["low"]],
                [np.inf if v is None else float(v) for v in sup["high"]],
            ]
        )
        mean = np.asarray(content["scaler"]["mean"], dtype=float)
        scale = np.asarray(content["scaler"]["scale"], dtype=float)
        layers = [
            (np.asarray(L["W"], dtype=float), np.asarray(L["b"], dtype=float)) for L in content["layers"]
        ]
    except (KeyError, TypeError, ValueError, ConfigError) as exc:
        raise ModelFileError(f"{where}: malformed classifier ({exc})") from exc
    n = len(cols)
    shapes_ok = (
        mean.shape == (n,)
        and scale.shape == (n,)
        and support.shape == (2, n)
        and bool(layers)
        and np.all(scale > 0)
        and not np.any(np.isnan(support))
    )
    prev = n
    for W, b in layers:
        shapes_ok = shapes_ok and W.ndim == 2 and W.shape[0] == prev and b.shape == (W.shape[1],)
        prev = W.shape[1] if W.ndim == 2 else -1
    if (
        not shapes_ok
        or prev != 1
        or not all(np.all(np.isfinite(W)) and np.all(np.isfinite(b)) for W, b in layers)
    ):
        raise ModelFileError(f"{where}: malformed classifier (layer shapes or values)")
    clf.mean_, clf.scale_, clf.layers_, clf.support_ = mean, scale, layers, support
    clf.classes_ = np.array([0, 1])
    clf.n_features_in_ = N_FEATURES
    clf.training_ = dict(content.get("training") or {})
    clf._prepare()
    return clf
