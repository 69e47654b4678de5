"""Fig. 10: the trained DS of every reaching task, rolled out from its demonstration starts.

Sec. 6: the authors "collected 25 demonstrations per task" and trained one DS per reaching task;
Fig. 10 shows the desired trajectories the DS generate, squares at the initial positions and stars
at the targets. This reproduction takes every task of ``tasks/`` with its shipped demonstrations
(``demos/<task>.npz``, 25 each), the certified SEDS model of :mod:`lfd_ds.experiments.training`
(the model ``lfd-ds train`` and ``lfd-ds session`` use), and integrates ``x' = f(x)`` by explicit
Euler at the robot's control period (dt = 8 ms, Appendix A.6) from the first sample of every
demonstration, in the UR5 base frame. It draws the rollouts in 3-D and in the xy, xz and yz
projections.

Models: ``models=None`` fits them in memory from the demonstrations (about 0.6 s per task,
deterministic, seed 0); ``models=DIR`` loads ``DIR/<task>.json`` and trains the missing ones
there first (:func:`~lfd_ds.experiments.training.ensure_models`, as the session does), so
``lfd-ds paper fig10 --models session_out/models`` shares the session's model cache.

Numbers per task: the distance to the attractor at the end of the rollout, the time to come within
``tolerance`` of it, and how closely the rollout follows its demonstration (RMS over the
demonstration's samples of the distance to the nearest rollout point, m).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lfd_ds.data.demos import load_demos
from lfd_ds.data.tasks import load_tasks
from lfd_ds.errors import ConfigError, DataError
from lfd_ds.evaluation.paper import FigureResult, merge_params
from lfd_ds.evaluation.paper._common import clean, pyplot, save, style
from lfd_ds.experiments.report.figures import task_color
from lfd_ds.experiments.training import default_demos_path, ensure_models, fit_task

TITLE = "Trained DS of every task: rollouts from the demonstration starts (squares) to the targets (stars)"

PARAMS = {
    "models": None,       # folder of <task>.json (trained there if missing); None: fit in memory
    "tasks": None,        # task names; None: every task of tasks/
    "dt": 0.008,          # s, the robot's control period (Appendix A.6)
    "duration": 10.0,     # s of rollout (the longest demonstration lasts 6.7 s)
    "tolerance": 1e-3,    # m, "converged": within this distance of the attractor
}

_PLANES = ((0, 1), (0, 2), (1, 2))
_AXES = "xyz"


def _models(p: dict, names: list[str]) -> tuple[dict, dict, str, str]:
    """``(models, demos, source, note)`` for the task names (``note``: what was trained now)."""
    demos = {n: load_demos(default_demos_path(n)) for n in names}
    if p["models"] is None:
        return ({n: fit_task(n, seed=0)[0] for n in names}, demos, "fitted in memory from demos/ (seed 0)",
                "")
    folder = Path(p["models"])
    trained: list[str] = []
    models = ensure_models(folder, names, log=trained.append)
    note = f"; trained {len(trained)} missing model(s) there" if trained else ""
    return models, demos, str(folder), note


def euler_paths(model, starts: np.ndarray, dt: float, steps: int) -> np.ndarray:
    """Explicit-Euler rollouts ``x_{k+1} = x_k + f(x_k) dt`` of all starts at once.

    Parameters
    ----------
    model : DS callable, (N, d) -> (N, d)
    starts : ndarray, shape (N, d)
    dt : float
        Step (s).
    steps : int
        Number of steps.

    Returns
    -------
    ndarray, shape (steps + 1, N, d)
        Row 0 is ``starts``.

    Raises
    ------
    DataError
        If a state becomes non-finite.
    """
    X = np.array(starts, dtype=float)
    out = np.empty((steps + 1, *X.shape))
    out[0] = X
    for k in range(steps):
        X = X + dt * np.asarray(model(X), dtype=float)
        out[k + 1] = X
    if not np.all(np.isfinite(out)):
        raise DataError("fig10: a rollout left the finite numbers")
    return out


def _follow_error(demo_positions: np.ndarray, path: np.ndarray) -> float:
    """RMS over the demonstration's samples of the distance to the nearest point of ``path`` (m)."""
    d2 = ((demo_positions[:, None, :] - path[None, :, :]) ** 2).sum(axis=2)
    return float(np.sqrt(np.mean(d2.min(axis=1))))


def _padded(rows: list[np.ndarray]) -> np.ndarray:
    """Stack (T_i, d) arrays into (N, max T_i, d), padding with NaN (matplotlib skips NaN)."""
    out = np.full((len(rows), max(len(r) for r in rows), rows[0].shape[1]), np.nan)
    for i, r in enumerate(rows):
        out[i, :len(r)] = r
    return out


def run(seed: int = 0, **params) -> FigureResult:
    """Roll out every task's DS from its demonstration starts; ``seed`` is unused (deterministic)."""
    p = merge_params(PARAMS, params, "fig10")
    all_tasks = load_tasks()
    names = list(all_tasks) if p["tasks"] is None else [str(n) for n in p["tasks"]]
    unknown = sorted(set(names) - set(all_tasks))
    if unknown or not names:
        raise ConfigError(f"fig10: tasks: expected some of {sorted(all_tasks)}, found {names!r}")
    if not (p["dt"] > 0 and p["duration"] > 0 and p["tolerance"] > 0):
        raise ConfigError(f"fig10: dt, duration and tolerance must be positive, found {p['dt']!r}, "
                          f"{p['duration']!r}, {p['tolerance']!r}")
    models, demos, source, note = _models(p, names)
    dt = float(p["dt"])
    steps = int(math.ceil(p["duration"] / dt))
    tol = float(p["tolerance"])
    arrays: dict = {}
    per_task: dict = {}
    for name in names:
        model, ds = models[name], demos[name]
        att = np.asarray(model.attractor, dtype=float)
        starts = ds.start_points()
        paths = euler_paths(model, starts, dt, steps)                      # (steps + 1, N, 3)
        dist = np.linalg.norm(paths - att, axis=2)                          # (steps + 1, N)
        outside = dist > tol
        # first time after which the rollout stays within the tolerance (inf: never)
        last_out = np.array([np.flatnonzero(col)[-1] if col.any() else -1 for col in outside.T])
        t_in = np.where(last_out < steps, (last_out + 1) * dt, math.inf)
        sub = paths[::2]
        follow = [_follow_error(d.positions, sub[:, i]) for i, d in enumerate(ds)]
        per_task[name] = {
            "n_demos": len(ds),
            "attractor": att.tolist(),
            "task_attractor": np.asarray(all_tasks[name].attractor, dtype=float).tolist(),
            "starts": starts.tolist(),
            "final_distance": dist[-1].tolist(),
            "final_distance_max": float(dist[-1].max()),
            "time_to_tolerance": t_in.tolist(),
            "time_to_tolerance_max": float(t_in.max()),
            "demo_duration_max": float(max(d.duration for d in ds)),
            "converged": bool(np.all(np.isfinite(t_in))),
            "follow_error_rms": follow,
            "follow_error_rms_mean": float(np.mean(follow)),
            "follow_error_rms_max": float(np.max(follow)),
            "start_distance_min": float(dist[0].min()),
        }
        arrays[f"{name}.paths"] = paths[::5].transpose(1, 0, 2)               # (N, T', 3), every 40 ms
        arrays[f"{name}.starts"] = starts
        arrays[f"{name}.attractor"] = att
        arrays[f"{name}.demos"] = _padded([d.positions[::4] for d in ds])
    numbers = {
        "models": source,
        "task_names": names,
        "n_tasks": len(names),
        "n_rollouts": int(sum(v["n_demos"] for v in per_task.values())),
        "tolerance": tol,
        "all_converged": all(v["converged"] for v in per_task.values()),
        "final_distance_max": max(v["final_distance_max"] for v in per_task.values()),
        "time_to_tolerance_max": max(v["time_to_tolerance_max"] for v in per_task.values()),
        "follow_error_rms_mean": float(np.mean([v["follow_error_rms_mean"] for v in per_task.values()])),
        "tasks": per_task,
    }
    summary = [
        f"{numbers['n_tasks']} tasks, {numbers['n_rollouts']} rollouts from the demonstration starts "
        f"(models: {source}{note}); all within {1e3 * tol:g} mm of their attractor: "
        f"{numbers['all_converged']} "
        f"(latest after {numbers['time_to_tolerance_max']:.2f} s; max distance at "
        f"{p['duration']:g} s: {numbers['final_distance_max']:.2g} m)",
    ]
    summary += [f"  {n}: {v['n_demos']} starts, within {1e3 * tol:g} mm after <= "
                f"{v['time_to_tolerance_max']:.2f} s (demos last <= {v['demo_duration_max']:.2f} s); "
                f"rollout-to-demo RMS distance {1e3 * v['follow_error_rms_mean']:.1f} mm mean, "
                f"{1e3 * v['follow_error_rms_max']:.1f} mm max" for n, v in per_task.items()]
    return FigureResult("fig10", TITLE, int(seed), clean(p), clean(numbers), arrays, summary)


def plot(result: FigureResult, path):
    """3-D view and the xy, xz, yz projections; demonstrations faint, rollouts solid."""
    plt = pyplot()
    a = result.arrays
    names = result.numbers["task_names"]
    fig = plt.figure(figsize=(12, 10))
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    planes = [fig.add_subplot(2, 2, k + 2) for k in range(3)]
    for k, name in enumerate(names):
        col = task_color(name, k)
        paths, starts, att = a[f"{name}.paths"], a[f"{name}.starts"], a[f"{name}.attractor"]
        for j, P in enumerate(paths):
            D = a[f"{name}.demos"][j]
            ax3.plot(P[:, 0], P[:, 1], P[:, 2], color=col, lw=0.8, alpha=0.8)
            for ax, (i0, i1) in zip(planes, _PLANES, strict=True):
                ax.plot(D[:, i0], D[:, i1], color=col, lw=0.5, alpha=0.18)
                ax.plot(P[:, i0], P[:, i1], color=col, lw=0.8, alpha=0.85,
                        label=name if j == 0 else None)
        ax3.scatter(starts[:, 0], starts[:, 1], starts[:, 2], marker="s", s=14, color=col, edgecolor="k",
                    linewidth=0.4)
        ax3.scatter(*att, marker="*", s=220, color=col, edgecolor="k", zorder=5)
        for ax, (i0, i1) in zip(planes, _PLANES, strict=True):
            ax.scatter(starts[:, i0], starts[:, i1], marker="s", s=12, color=col, edgecolor="k",
                       linewidth=0.4, zorder=4)
            ax.scatter(att[i0], att[i1], marker="*", s=200, color=col, edgecolor="k", zorder=5)
    pts = np.concatenate([a[f"{name}.paths"].reshape(-1, 3) for name in names])
    ax3.set_box_aspect(np.ptp(pts, axis=0))  # metres alike on the three axes
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_title("(a) 3-D, UR5 base frame", fontsize=9, loc="left")
    for ax, (i0, i1), tag in zip(planes, _PLANES, "bcd", strict=True):
        ax.set_xlabel(f"{_AXES[i0]} [m]")
        ax.set_ylabel(f"{_AXES[i1]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        style(ax, legend=False)
        ax.set_title(f"({tag}) {_AXES[i0]}{_AXES[i1]} projection", fontsize=9, loc="left")
    planes[0].legend(loc="best", fontsize=7, framealpha=0.8)
    n = result.numbers
    fig.suptitle(f"Fig. 10 - {TITLE}\n{n['n_rollouts']} rollouts (solid) over the demonstrations (faint); "
                 f"all within {1e3 * n['tolerance']:g} mm of the target after "
                 f"{n['time_to_tolerance_max']:.1f} s", fontsize=10)
    fig.tight_layout()
    return save(fig, path)
