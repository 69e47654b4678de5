"""Can the UR5 do a task? Reachability of a task's attractor and start region.

Task files (:mod:`lfd_ds.data.tasks`) know nothing about robots; before a UR5 runs a task,
:func:`check_reachable` checks that the attractor and the corners of the start box are
reachable by the shipped UR5 model with the tool in the task's orientation, away from
singularities.
"""

from __future__ import annotations

import numpy as np

from lfd_ds.data.tasks import Task
from lfd_ds.errors import ConfigError
from lfd_ds.robots import kinematics as K
from lfd_ds.robots.assets.make_urdf import tcp_transform
from lfd_ds.robots.ur5 import SEED_Q

__all__ = ["check_reachable", "MIN_SINGULAR_VALUE"]

#: Smallest singular value of the TCP Jacobian accepted at a task's poses.
MIN_SINGULAR_VALUE = 0.05


def check_reachable(task: Task) -> Task:
    """Raise :class:`~lfd_ds.errors.ConfigError` unless the UR5 reaches ``task``'s poses.

    The attractor and the eight corners of the start box must have an inverse-kinematics
    solution on the elbow-up, wrist-down branch (:data:`~lfd_ds.robots.ur5.SEED_Q`) with the
    tool at the task's orientation, and a smallest Jacobian singular value of at least
    :data:`MIN_SINGULAR_VALUE`.

    Returns
    -------
    Task
        ``task`` itself, so that ``check_reachable(load_task(name))`` reads naturally.
    """
    where = f"task file {str(task.path)!r}" if task.path is not None else f"task {task.name!r}"
    R = K.quat_to_matrix(task.orientation)
    tool = tcp_transform()
    lo, hi = task.start_low, task.start_high
    corners = [np.where([(i >> b) & 1 for b in range(3)], hi, lo) for i in range(8)]
    for key, point in [("attractor", task.attractor)] + [("start", p) for p in corners]:
        try:
            q = K.inverse_kinematics(point, R, SEED_Q, tool, tol=1e-7)
        except ConfigError:
            raise ConfigError(f"{where}: key {key!r}: expected poses the UR5 can reach with the tool in the "
                              f"task's orientation, found {np.asarray(point).tolist()!r}") from None
        sigma = float(np.linalg.svd(K.jacobian(q, tool), compute_uv=False)[-1])
        if sigma < MIN_SINGULAR_VALUE:
            found = {"point": np.asarray(point).tolist(), "singular value": round(sigma, 4)}
            raise ConfigError(f"{where}: key {key!r}: expected poses away from singularities (smallest "
                              f"singular value >= {MIN_SINGULAR_VALUE}), found {found!r}")
    return task
