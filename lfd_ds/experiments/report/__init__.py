"""What is reported about a session, each a function of its :class:`~lfd_ds.experiments.result.SessionResult`.

* :mod:`~lfd_ds.experiments.report.metrics`: the metrics and targets, defined once;
* :mod:`~lfd_ds.experiments.report.records`: the typed dataclasses they return;
* :mod:`~lfd_ds.experiments.report.figures`: the Fig. 13-like time series and the 3-D path;
* :mod:`~lfd_ds.experiments.report.animation`: the GIF / MP4 (needs the ``sim`` extra);
* :mod:`~lfd_ds.experiments.report.tables`: the comparison table of controllers.
"""

from lfd_ds.experiments.report.figures import plot_path3d, plot_session, plot_session_axes, roles
from lfd_ds.experiments.report.metrics import (
    AutonomousMetrics,
    GuidanceMetrics,
    SessionMetrics,
    TargetCheck,
    compute_metrics,
)
from lfd_ds.experiments.report.tables import compare_table

__all__ = [
    "AutonomousMetrics",
    "GuidanceMetrics",
    "SessionMetrics",
    "TargetCheck",
    "compare_table",
    "compute_metrics",
    "plot_path3d",
    "plot_session",
    "plot_session_axes",
    "roles",
]
