"""Synthetic demonstrations with a known true field, for tests and examples.

A learner can be checked against the field that made its data: :func:`true_field_2d` and
:func:`true_field_3d` are certified-stable mixtures of two linear systems
(:class:`~lfd_ds.ds.gmm_ds.GMMDS`), :func:`demos_2d` and :func:`demos_3d` are Euler rollouts
of them (:func:`rollout_demo`) from seeded random starts, so every call with the same
arguments gives the same data.

Examples
--------
>>> from lfd_ds.ds import SEDS
>>> from lfd_ds.testing import demos_2d, true_field_2d
>>> demos = demos_2d(n=4)
>>> model = SEDS().fit_demos(demos)                              # doctest: +SKIP
>>> X, _ = demos.stacked()
>>> abs(model(X) - true_field_2d()(X)).mean()                     # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from lfd_ds.data.demos import Demonstration, DemoSet
from lfd_ds.ds.gmm_ds import GMMDS

__all__ = ["ATTRACTOR_2D", "true_field_2d", "true_field_3d", "rollout_demo", "demos_2d", "demos_3d"]

#: x* of :func:`true_field_2d` (m).
ATTRACTOR_2D = np.array([0.3, -0.2])


def true_field_2d() -> GMMDS:
    """A 2-D field: two stable linear systems (``A_k + A_k^T < 0``) blended by two Gaussians.

    One component is a spiral around x* = :data:`ATTRACTOR_2D`, the other a skewed node;
    ``P = I`` certifies it.

    Returns
    -------
    GMMDS
        K = 2, d = 2, with ``attractor`` and ``P`` set.
    """
    A = np.array([[[-1.0, -2.0], [2.0, -1.0]],      # a spiral
                  [[-2.0, 0.5], [-0.5, -1.0]]])
    means = np.array([[-1.5, 1.0], [0.2, -0.1]])
    covs = np.array([[[0.5, 0.2], [0.2, 0.4]], [[0.3, -0.05], [-0.05, 0.2]]])
    return GMMDS([0.6, 0.4], means, covs, A, attractor=ATTRACTOR_2D, P=np.eye(2))


def true_field_3d() -> GMMDS:
    """A 3-D field on the scale of the robot tasks (decimetres around x*, ``P = I``).

    Returns
    -------
    GMMDS
        K = 2, d = 3, attractor (0.1, -0.5, 0.2) m.
    """
    rot = np.array([[0.0, -1.5, 0.0], [1.5, 0.0, 0.0], [0.0, 0.0, 0.0]])
    A = 1.5 * np.stack([-np.diag([1.0, 1.5, 2.0]) + rot, -np.diag([2.0, 1.0, 1.2]) + 0.3 * rot.T])
    att = np.array([0.1, -0.5, 0.2])
    means = np.array([[0.4, -0.3, 0.4], [0.15, -0.45, 0.25]])
    covs = np.array([np.diag([0.02, 0.02, 0.01]), np.diag([0.01, 0.005, 0.008])])
    return GMMDS([0.5, 0.5], means, covs, A, attractor=att, P=np.eye(3))


def rollout_demo(field: Callable[[np.ndarray], np.ndarray], x0: npt.ArrayLike, dt: float, T: float,
                 noise: float = 0.0, rng: np.random.Generator | None = None) -> Demonstration:
    """Forward-Euler rollout of ``field`` from ``x0`` as a demonstration.

    Parameters
    ----------
    field : callable, (d,) -> (d,)
        A dynamical system evaluated at one point.
    x0 : array-like, shape (d,)
        Start position.
    dt : float
        Step and sample period (s).
    T : float
        Duration (s): ``round(T / dt) + 1`` samples.
    noise : float
        Standard deviation of Gaussian noise added to the recorded velocities (the
        positions stay the noise-free rollout).
    rng : numpy.random.Generator, optional
        Source of the noise; ``default_rng(0)`` if not given.

    Returns
    -------
    Demonstration
        Times (T,), positions (T, d) and velocities ``field(x_t)`` (T, d).
    """
    n = int(round(T / dt)) + 1
    X = np.empty((n, len(x0)))
    V = np.empty_like(X)
    x = np.asarray(x0, float).copy()
    for i in range(n):
        v = field(x)
        X[i], V[i] = x, v
        x = x + dt * v
    if noise:
        V = V + noise * (rng or np.random.default_rng(0)).normal(size=V.shape)
    return Demonstration(np.arange(n) * dt, X, V)


def demos_2d(n: int = 6, T: float = 6.0, dt: float = 0.02, seed: int = 0, noise: float = 0.0) -> DemoSet:
    """Demonstrations of :func:`true_field_2d` from starts around (-2.5, 1.5).

    Parameters
    ----------
    n : int
        Number of demonstrations.
    T, dt : float
        Duration and sample period (s) of each.
    seed : int
        Seeds the starts (normal, standard deviation 0.4) and the velocity noise.
    noise : float
        Standard deviation of the velocity noise (m/s).

    Returns
    -------
    DemoSet
        ``n`` demonstrations of ``round(T / dt) + 1`` samples, task ``"spiral"``, ending
        close to :data:`ATTRACTOR_2D`.
    """
    rng = np.random.default_rng(seed)
    field = true_field_2d()
    starts = np.array([-2.5, 1.5]) + 0.4 * rng.normal(size=(n, 2))
    return DemoSet([rollout_demo(field, s, dt, T, noise, rng) for s in starts], units={"position": "m"},
                   frame="test", source="synthetic", task="spiral")


def demos_3d(n: int = 25, samples: int = 400, seed: int = 0) -> DemoSet:
    """Demonstrations of :func:`true_field_3d` at 125 Hz, in metres (like the robot tasks).

    Parameters
    ----------
    n : int
        Number of demonstrations (25, as recorded per robot task).
    samples : int
        Typical length; each demonstration has ``samples`` +- up to 100 samples.
    seed : int
        Seeds the starts (about 0.3 m from x*) and the lengths.

    Returns
    -------
    DemoSet
        Frame ``"base"``, 125 Hz, task ``"reach"``.
    """
    rng = np.random.default_rng(seed)
    field = true_field_3d()
    starts = field.attractor + np.array([0.25, 0.2, 0.15]) + 0.05 * rng.normal(size=(n, 3))
    dt = 1 / 125
    demos = [rollout_demo(field, s, dt, dt * (samples + int(rng.integers(-100, 100)))) for s in starts]
    return DemoSet(demos, frame="base", rate_hz=125.0, source="synthetic", task="reach")
