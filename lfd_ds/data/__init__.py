"""Data: task definitions and recorded demonstrations (the first rooms of the data's way).

``tasks/*.toml`` (:mod:`~lfd_ds.data.tasks`, schema only: a robot checks reachability itself)
and ``demos/*.npz`` (:mod:`~lfd_ds.data.demos`).
"""

from lfd_ds.data.demos import Demonstration, DemoSet, estimate_velocities, load_demos
from lfd_ds.data.tasks import FRAME, Task, TeleopSpec, load_task, load_tasks, tasks_dir

__all__ = ["Demonstration", "DemoSet", "estimate_velocities", "load_demos",
           "FRAME", "Task", "TeleopSpec", "load_task", "load_tasks", "tasks_dir"]
