"""Evaluation: trajectory metrics, the LASA benchmark and the paper's figures.

``metrics``  accuracy metrics of learned fields and the rollouts they are computed on
``lasa``     the LASA handwriting benchmark under the ds-opt protocol (``lfd-ds bench lasa``)
``paper``    reproductions of the simulations of Khoramshahi & Billard 2020 (``lfd-ds paper``)

The metrics and the benchmark's entry points are re-exported here (numpy only; the LASA data
and scikit-learn are imported when a benchmark runs). ``paper`` is imported on its own.
"""

from __future__ import annotations

from lfd_ds.evaluation.lasa import BenchmarkResult, LearnerFactory, StableLinearDS, run_benchmark
from lfd_ds.evaluation.metrics import (
    Rollout,
    direction_error,
    dtw_distance,
    euler_rollout,
    pointwise_direction_error,
    pointwise_rmse,
    prediction_rmse,
    swept_error_area,
    time_aligned_rollout,
    velocity_rmse,
)

__all__ = [
    "pointwise_rmse", "prediction_rmse", "pointwise_direction_error", "direction_error", "dtw_distance",
    "swept_error_area", "velocity_rmse", "Rollout", "euler_rollout", "time_aligned_rollout",
    "BenchmarkResult", "LearnerFactory", "StableLinearDS", "run_benchmark",
]
