"""The stress campaign: every scenario of a suite, times seeds, times controllers, on one machine
or a Dask cluster, resumable.

A *suite* is a folder of scenario files (:mod:`lfd_ds.experiments.scenarios`); ``smoke`` and
``default`` ship in ``scenarios/suites/``. :func:`run_campaign` runs each (scenario, seed,
controller) once through joblib: local processes by default (loky, one worker per core), or a
Dask distributed cluster through joblib's Dask backend (``scheduler="tcp://..."`` or a
``dask.distributed.Client``). There is no scheduler of our own.

Each finished run appends one JSON line to ``runs.jsonl`` (:func:`run_row`: scenario, family,
level, seed, controller, its parameters, the metrics, pass/fail per target, wall time, and the
error if it failed). A re-run skips the runs already there (their key is the scenario's content
hash, the seed and the controller), so an interrupted campaign loses nothing it finished, and a
crashing run is recorded with its error while the campaign goes on. The summary
(:mod:`lfd_ds.experiments.report.campaign`) is computed from ``runs.jsonl`` alone.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from joblib import Parallel, delayed, parallel_config

from lfd_ds._environment import environment
from lfd_ds._version import __version__
from lfd_ds.data.tasks import load_tasks
from lfd_ds.errors import ConfigError, LfdDsError
from lfd_ds.experiments.controllers import CONTROLLERS, controller_config
from lfd_ds.experiments.scenarios import Scenario, scenarios_dir
from lfd_ds.experiments.session import run_trial
from lfd_ds.experiments.training import ensure_models
from lfd_ds.experiments.trial import draw_trial
from lfd_ds.robots.reach import check_reachable

__all__ = [
    "RunSpec",
    "load_suite",
    "shipped_suites",
    "campaign_runs",
    "run_row",
    "run_campaign",
    "read_rows",
    "CampaignResult",
    "ALL_CONTROLLERS",
    "worker_models",
]

#: What ``--controller all`` runs.
ALL_CONTROLLERS = tuple(CONTROLLERS)


def shipped_suites() -> list[str]:
    """Names of the shipped suites (folders of ``scenarios/suites/``)."""
    root = scenarios_dir() / "suites"
    return sorted(p.name for p in root.iterdir() if p.is_dir()) if root.is_dir() else []


def load_suite(suite: str | os.PathLike) -> list[Scenario]:
    """The scenarios of a suite: a shipped name or a folder of ``.toml`` files (sorted by file name)."""
    path = Path(suite)
    if not path.is_dir():
        shipped = scenarios_dir() / "suites" / str(suite)
        if not shipped.is_dir():
            raise ConfigError(
                f"suite: expected one of {shipped_suites()} or a folder of scenario files, "
                f"found {str(suite)!r}"
            )
        path = shipped
    files = sorted(path.glob("*.toml"))
    if not files:
        raise ConfigError(f"suite {str(path)!r}: expected scenario files (*.toml), found none")
    return [Scenario.from_file(f) for f in files]


def scenario_hash(sc: Scenario) -> str:
    """SHA-256 (hex, 16 chars) of the scenario's content (not of its path)."""
    doc = {k: v for k, v in sc.as_dict().items() if k != "file"}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign."""

    scenario: Scenario
    seed: int
    controller: str

    @property
    def key(self) -> str:
        return f"{self.scenario_hash}/{self.seed}/{self.controller}"

    @functools.cached_property
    def scenario_hash(self) -> str:
        return scenario_hash(self.scenario)


def campaign_runs(
    scenarios: Sequence[Scenario], seeds: Iterable[int], controllers: Sequence[str]
) -> list[RunSpec]:
    """Every (scenario, seed, controller), scenario-major."""
    for c in controllers:
        if c not in CONTROLLERS:
            raise ConfigError(f"controller: expected one of {sorted(CONTROLLERS)} or 'all', found {c!r}")
    seeds = list(seeds)
    return [RunSpec(sc, int(s), c) for sc in scenarios for s in seeds for c in controllers]


# ------------------------------------------------------------------------------------------
# one run (in a worker)
# ------------------------------------------------------------------------------------------

_CACHE: dict = {}


def worker_models(models_dir: str):
    """Models and tasks, loaded once per worker process (models re-certified on load)."""
    key = (models_dir, tuple(sorted((p.name, p.stat().st_mtime_ns) for p in Path(models_dir).glob("*.json"))))
    if key not in _CACHE:
        tasks = {n: check_reachable(t) for n, t in load_tasks().items()}
        _CACHE.clear()
        _CACHE[key] = (ensure_models(models_dir, tasks), tasks)
    return _CACHE[key]


def run_row(spec: RunSpec, models_dir: str) -> dict:
    """Run one (scenario, seed, controller) and return its row; never raises (an error is recorded)."""
    sc = spec.scenario
    row = {
        "key": spec.key,
        "scenario": sc.name,
        "file": None if sc.path is None else str(sc.path),
        "family": sc.family,
        "level": sc.level,
        "seed": spec.seed,
        "controller": spec.controller,
        "lfd_ds_version": __version__,
        "environment": environment(),
    }
    t0 = time.perf_counter()
    try:
        models, tasks = worker_models(models_dir)
        config = controller_config(spec.controller)
        row["parameters"] = config.as_dict()
        trial = draw_trial(sc, spec.seed, tasks)
        res = run_trial(trial, models, tasks, config, seed=spec.seed)
        # what the run used: the controller adjusted by the scenario's [control] table
        row["parameters"] = res.config.as_dict()
        m = res.metrics
        doc = m.to_dict()
        for g in doc["guidance_phases"]:
            g.pop("events", None)
        row.update(
            metrics=doc,
            targets={k: e.ok for k, e in m.targets.items()},
            passed=m.passed,
            failed_targets=m.failed_targets,
            error=None,
        )
    except Exception as exc:  # noqa: BLE001 - a crashing run is recorded and the campaign goes on
        row.update(
            metrics=None,
            targets={},
            passed=False,
            failed_targets=["error"],
            error=f"{type(exc).__name__}: {' '.join(str(exc).split())}",
            traceback=traceback.format_exc(limit=6),
        )
    row["wall_s"] = round(time.perf_counter() - t0, 3)
    return row


# ------------------------------------------------------------------------------------------
# the campaign
# ------------------------------------------------------------------------------------------


def read_rows(path: str | os.PathLike) -> list[dict]:
    """The rows of a ``runs.jsonl`` (a truncated last line, from an interruption, is skipped)."""
    p = Path(path)
    if not p.is_file():
        return []
    rows = []
    for line in p.read_text(encoding="utf-8").splitlines():
        if not line.strip():
            continue
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return rows


@dataclass
class CampaignResult:
    """What :func:`run_campaign` did."""

    out: Path
    rows: list
    ran: int
    skipped: int
    wall_s: float
    jobs: int
    backend: str

    @property
    def runs_path(self) -> Path:
        return self.out / "runs.jsonl"


def _append(fh, row: dict) -> None:
    fh.write(json.dumps(row, allow_nan=False, default=str) + "\n")
    fh.flush()
    os.fsync(fh.fileno())


def run_campaign(
    runs: Sequence[RunSpec],
    out: str | os.PathLike,
    *,
    models_dir: str | os.PathLike | None = None,
    jobs: int | None = None,
    scheduler: str | None = None,
    client=None,
    progress: Callable[[int, int, dict], None] | None = None,
) -> CampaignResult:
    """Run ``runs`` (skipping those already in ``out/runs.jsonl``) and append a row for each.

    Parameters
    ----------
    runs : sequence of RunSpec
    out : path
        Output folder (``runs.jsonl``; models in ``out/models`` unless ``models_dir``).
    models_dir : path, optional
        Folder of the task models; missing ones are trained there first (in this process).
    jobs : int, optional
        Local worker processes (default: one per core); 1 runs in this process.
    scheduler : str, optional
        Address of a Dask distributed scheduler: the runs go there through joblib's Dask backend.
    client : dask.distributed.Client, optional
        An existing Dask client (for example of a ``LocalCluster``), instead of ``scheduler``.
    progress : callable, optional
        ``progress(done, total, row)`` after each finished run.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    mdir = Path(models_dir) if models_dir is not None else out / "models"
    tasks = {n: check_reachable(t) for n, t in load_tasks().items()}
    ensure_models(mdir, tasks)  # trained once, here, not in every worker
    path = out / "runs.jsonl"
    done = {r.get("key") for r in read_rows(path)}
    todo = [r for r in runs if r.key not in done]
    skipped = len(runs) - len(todo)
    t0 = time.perf_counter()
    n_jobs = jobs if jobs is not None else (os.cpu_count() or 1)
    if not isinstance(n_jobs, int) or n_jobs < 1:
        raise LfdDsError(f"jobs: expected an integer >= 1, found {n_jobs!r}")
    backend = "sequential"
    new_rows = []
    if path.is_file() and path.stat().st_size:
        with open(path, "rb") as fh:
            fh.seek(-1, os.SEEK_END)
            torn = fh.read(1) != b"\n"  # an interrupted write left half a line
        if torn:
            with open(path, "a", encoding="utf-8") as fh:
                fh.write("\n")
    with open(path, "a", encoding="utf-8") as fh:
        if not todo:
            pass
        elif client is not None or scheduler is not None:
            backend = "dask"
            own = None
            if client is None:
                from dask.distributed import Client  # optional extra 'dist'

                client = own = Client(scheduler)
            try:
                with parallel_config(backend="dask"):
                    for row in Parallel(n_jobs=-1, return_as="generator_unordered")(
                        delayed(run_row)(r, str(mdir)) for r in todo
                    ):
                        _append(fh, row)
                        new_rows.append(row)
                        if progress:
                            progress(len(new_rows), len(todo), row)
            finally:
                if own is not None:
                    own.close()
        elif n_jobs == 1:
            for r in todo:
                row = run_row(r, str(mdir))
                _append(fh, row)
                new_rows.append(row)
                if progress:
                    progress(len(new_rows), len(todo), row)
        else:
            backend = "loky"
            parallel = Parallel(
                n_jobs=n_jobs, return_as="generator_unordered", batch_size=1, pre_dispatch="2*n_jobs"
            )
            for row in parallel(delayed(run_row)(r, str(mdir)) for r in todo):
                _append(fh, row)
                new_rows.append(row)
                if progress:
                    progress(len(new_rows), len(todo), row)
    wall = time.perf_counter() - t0
    return CampaignResult(
        out=out,
        rows=read_rows(path),
        ran=len(new_rows),
        skipped=skipped,
        wall_s=wall,
        jobs=n_jobs,
        backend=backend,
    )
