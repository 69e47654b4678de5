"""Synthetic ground-truth fields and demonstrations shared by the learning tests.

Imported by the other ``test_seds*``/``test_model_io*``/... files (pytest puts this folder
on ``sys.path``); its own tests check that the ground truth is what the others assume.
"""

from __future__ import annotations

import numpy as np

from lfd_ds.data.demos import Demonstration, DemoSet
from lfd_ds.ds.certificate import check_stability
from lfd_ds.ds.gmm_ds import GMMDS

ATTRACTOR_2D = np.array([0.3, -0.2])


def true_field_2d() -> GMMDS:
    """Two stable linear systems (A_k + A_k^T < 0) blended by a 2-component mixture."""
    A = np.array([[[-1.0, -2.0], [2.0, -1.0]],      # a spiral
                  [[-2.0, 0.5], [-0.5, -1.0]]])
    means = np.array([[-1.5, 1.0], [0.2, -0.1]])
    covs = np.array([[[0.5, 0.2], [0.2, 0.4]], [[0.3, -0.05], [-0.05, 0.2]]])
    return GMMDS([0.6, 0.4], means, covs, A, attractor=ATTRACTOR_2D, P=np.eye(2))


def true_field_3d() -> GMMDS:
    rot = np.array([[0.0, -1.5, 0.0], [1.5, 0.0, 0.0], [0.0, 0.0, 0.0]])
    A = 1.5 * np.stack([-np.diag([1.0, 1.5, 2.0]) + rot, -np.diag([2.0, 1.0, 1.2]) + 0.3 * rot.T])
    att = np.array([0.1, -0.5, 0.2])
    means = np.array([[0.4, -0.3, 0.4], [0.15, -0.45, 0.25]])
    covs = np.array([np.diag([0.02, 0.02, 0.01]), np.diag([0.01, 0.005, 0.008])])
    return GMMDS([0.5, 0.5], means, covs, A, attractor=att, P=np.eye(3))


def rollout(field, x0, dt: float, T: float, noise: float = 0.0, rng=None) -> Demonstration:
    """Euler rollout of ``field`` from ``x0`` (T seconds at step dt) as a Demonstration."""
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
    rng = np.random.default_rng(seed)
    field = true_field_2d()
    starts = np.array([-2.5, 1.5]) + 0.4 * rng.normal(size=(n, 2))
    return DemoSet([rollout(field, s, dt, T, noise, rng) for s in starts], units={"position": "m"},
                   frame="test", source="synthetic", task="spiral")


def demos_3d(n: int = 25, samples: int = 400, seed: int = 0) -> DemoSet:
    """25 demonstrations of ~400 samples at 125 Hz, in metres (like the robot tasks)."""
    rng = np.random.default_rng(seed)
    field = true_field_3d()
    starts = field.attractor + np.array([0.25, 0.2, 0.15]) + 0.05 * rng.normal(size=(n, 3))
    dt = 1 / 125
    demos = [rollout(field, s, dt, dt * (samples + int(rng.integers(-100, 100)))) for s in starts]
    return DemoSet(demos, frame="base", rate_hz=125.0, source="synthetic", task="reach")


def test_true_fields_are_certified():
    for field in (true_field_2d(), true_field_3d()):
        report = check_stability(field)
        assert report.certified, report.summary()


def test_demonstrations_end_at_the_attractor():
    for demos, att in ((demos_2d(), ATTRACTOR_2D), (demos_3d(n=3), true_field_3d().attractor)):
        ends = demos.end_points()
        extent = np.ptp(np.concatenate([d.positions for d in demos]), axis=0).max()
        assert np.max(np.linalg.norm(ends - att, axis=1)) < 0.02 * extent
