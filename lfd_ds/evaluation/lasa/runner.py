"""Running the LASA benchmark: fit and evaluate every shape, in this process or in workers.

:func:`run_benchmark` is the entry point (``lfd-ds bench lasa`` calls it); data, protocol,
learners and outputs are in the sibling modules :mod:`~lfd_ds.evaluation.lasa.data`,
:mod:`~lfd_ds.evaluation.lasa.protocol`, :mod:`~lfd_ds.evaluation.lasa.learner` and
:mod:`~lfd_ds.evaluation.lasa.report`.

Fit time is the wall clock around ``fit`` only, measured inside the process that fits,
after the one-off imports (:func:`_warm_imports`) and with one BLAS thread per process.
One deterministic run per shape (``random_state=seed``); the published anchors averaged
10 (ds-opt) or 2 (independent LPV-DS) repetitions. A learner that fails on a shape is
recorded as ``status = "error"`` and the other shapes still run.
"""

from __future__ import annotations

import contextlib
import importlib
import multiprocessing as mp
import os
import pickle
import sys
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field

import numpy as np
from threadpoolctl import threadpool_limits

from lfd_ds.errors import LfdDsError
from lfd_ds.evaluation.lasa.data import lasa_module, load_shape, resolve_shapes
from lfd_ds.evaluation.lasa.learner import as_factory, certify, fit_learner, n_components
from lfd_ds.evaluation.lasa.protocol import PROTOCOL, TEST_DEMOS, TRAIN_DEMOS, evaluate_model, protocol_split
from lfd_ds.evaluation.lasa.report import field_samples, jsonable, summarize, write_outputs

__all__ = ["evaluate_shape", "default_jobs", "BenchmarkResult", "run_benchmark"]


def evaluate_shape(name: str, make_learner: Callable | None = None, seed: int = 0,
                   keep_model: bool = True) -> tuple[dict, dict]:
    """Fit and evaluate one shape under the protocol.

    Errors of the learner (including a failed certificate or solver) do not propagate:
    they are recorded as ``status = "error"`` with the message and traceback.

    Parameters
    ----------
    name : str
        A shape of :data:`SHAPES`.
    make_learner : callable, optional
        ``make_learner(seed) -> estimator`` with ``fit(X, X_dot[, attractor])`` and
        ``predict(X)``; default :class:`LearnerFactory` (``lfd_ds.SEDS``).
    seed : int
        Passed to the factory.
    keep_model : bool
        Return the fitted model in the plot data (for ``plot_field``).

    Returns
    -------
    record : dict
        JSON-ready per-shape results (see ``results.json``).
    plot : dict
        Demonstrations, rollouts, field samples and (optionally) the model, for the figure.
    """
    factory = as_factory(make_learner)
    demoset = load_shape(name)
    train, test = protocol_split(demoset, TRAIN_DEMOS), protocol_split(demoset, TEST_DEMOS)
    rec: dict = {"shape": demoset.task, "status": "ok", "error": None}
    plot: dict = {"train": train.positions, "test": test.positions, "model": None}
    try:
        model = factory(seed)
        t0, c0 = time.perf_counter(), time.process_time()
        fitted = fit_learner(model, train.X, train.X_dot, np.zeros(2))
        rec["fit_time_s"] = time.perf_counter() - t0
        rec["fit_cpu_s"] = time.process_time() - c0
        model = fitted if fitted is not None else model
        rec["K"] = n_components(model)
        t0 = time.perf_counter()
        rec["certified"], rec["certificate_note"] = certify(model)
        rec["certify_time_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        rec["train"], plot["rollouts_train"] = evaluate_model(model.predict, train)
        rec["test"], plot["rollouts_test"] = evaluate_model(model.predict, test)
        rec["eval_time_s"] = time.perf_counter() - t0
        rec["fit_info"] = jsonable(getattr(model, "fit_info_", None))
        plot["field"] = field_samples(model.predict, demoset)
        plot["model"] = model if keep_model else None
    except Exception as exc:  # noqa: BLE001 - one failing shape must not end the benchmark
        rec.update(status="error", error=f"{type(exc).__name__}: {' '.join(str(exc).split())}",
                   traceback=traceback.format_exc(limit=20))
    return rec, plot


# -- the benchmark --------------------------------------------------------------------------------


def default_jobs() -> int:
    """min(2, number of usable CPUs)."""
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        n = os.cpu_count() or 1
    return max(1, min(2, n))


def _one_thread():
    """Limit BLAS/OpenMP to one thread (a context manager; restores on exit).

    Used in every mode so that the numbers do not depend on ``jobs`` (multi-threaded
    reductions change the last bits, which the solvers can amplify to ~1e-5) and fit
    times are measured under the same conditions.
    """
    return threadpool_limits(limits=1)


def _warm_imports(limit_threads: bool) -> None:
    """Import what fitting needs, so that fit times exclude one-off import costs."""
    lasa_module()
    for mod in ("scipy.linalg", "scipy.spatial.distance", "sklearn.mixture", "cvxpy", "clarabel"):
        with contextlib.suppress(ImportError):
            importlib.import_module(mod)
    if limit_threads:  # a worker process: keep the limit for its lifetime
        _one_thread()


def _worker(name: str, factory, seed: int) -> tuple[dict, dict]:
    rec, plot = evaluate_shape(name, factory, seed, keep_model=True)
    try:
        plot["model"] = pickle.dumps(plot["model"])
    except Exception:  # noqa: BLE001 - the figure falls back to the sampled field
        plot["model"] = None
    return rec, plot


@dataclass
class BenchmarkResult:
    """Outcome of :func:`run_benchmark`.

    Attributes
    ----------
    records : list of dict
        Per-shape results in the order of the shapes asked for.
    summary : dict
        Aggregates, targets, protocol, learner, environment and anchors.
    plots : dict
        Per-shape plot data (not serialised).
    """

    records: list[dict]
    summary: dict
    plots: dict = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict:
        """The content of ``results.json``."""
        return {"format": "lfd_ds.bench.lasa", "version": 1, "summary": self.summary,
                "shapes": {r["shape"]: r for r in self.records}}

    def write(self, out_dir, figure: bool = True) -> dict:
        """Write ``results.json``, ``results.md`` and (if ``figure``) ``grid.png`` atomically.

        Returns
        -------
        dict
            Output name -> path.
        """
        return write_outputs(self, out_dir, figure=figure)


def run_benchmark(shapes: Sequence[str] | None = None, make_learner: Callable | None = None,
                  seed: int = 0, jobs: int = 1, progress: bool = True) -> BenchmarkResult:
    """Run the LASA benchmark: fit and evaluate every shape, then aggregate.

    Parameters
    ----------
    shapes : sequence of str, optional
        Shape names (case-insensitive); all 26 by default.
    make_learner : callable, str or class, optional
        ``make_learner(seed) -> estimator`` (fresh, unfitted), a ``"module:attr"`` string,
        or an estimator class (called with ``random_state=seed``). Default ``lfd_ds.SEDS``
        with default settings. With ``jobs > 1`` it must be picklable (a module-level
        function, a class or a :class:`LearnerFactory`; not a lambda).
    seed : int
        ``random_state`` of every shape's learner.
    jobs : int
        Worker processes (spawned); 1 runs in this process. Fit times are measured inside
        the workers; parallel workers on as many cores inflate them slightly.
    progress : bool
        Show a tqdm progress bar on stderr.

    Returns
    -------
    BenchmarkResult
    """
    names = resolve_shapes(shapes)
    factory = as_factory(make_learner)
    lasa_module()  # fail early and clearly without the extra
    probe = factory(seed)  # fail early when the learner cannot be built
    jobs = max(1, min(int(jobs), len(names)))
    if jobs > 1:
        try:
            pickle.dumps(factory)
        except Exception:  # noqa: BLE001
            warnings.warn("make_learner cannot be pickled for worker processes; running with jobs=1",
                          stacklevel=2)
            jobs = 1
    from tqdm.auto import tqdm

    t_start = time.perf_counter()
    results: dict[str, tuple[dict, dict]] = {}
    bar = tqdm(total=len(names), desc="LASA", unit="shape", disable=not progress, file=sys.stderr,
               dynamic_ncols=True)

    def done(name, rec, plot):
        results[name] = (rec, plot)
        if rec["status"] == "ok":
            bar.set_postfix_str(f"{name}: test RMSE {rec['test']['rmse']:.2f} DTWD {rec['test']['dtwd']:.0f} "
                                f"fit {rec['fit_time_s']:.2f}s")
        else:
            bar.set_postfix_str(f"{name}: {rec['error'][:60]}")
        bar.update(1)

    try:
        if jobs == 1:
            _warm_imports(limit_threads=False)
            with _one_thread():
                for name in names:
                    done(name, *evaluate_shape(name, factory, seed, keep_model=True))
        else:
            pool = ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn"),
                                       initializer=_warm_imports, initargs=(True,))
            try:
                futures = {pool.submit(_worker, name, factory, seed): name for name in names}
                for fut in as_completed(futures):
                    try:
                        rec, plot = fut.result()
                    except BrokenProcessPool as exc:
                        raise LfdDsError(f"a worker process died while fitting {futures[fut]}; rerun that "
                                         f"shape with --jobs 1 to see why") from exc
                    if plot.get("model") is not None:
                        try:
                            plot["model"] = pickle.loads(plot["model"])
                        except Exception:  # noqa: BLE001
                            plot["model"] = None
                    done(futures[fut], rec, plot)
            except BaseException:  # Ctrl-C or a dead worker: do not wait for the remaining shapes
                pool.shutdown(wait=False, cancel_futures=True)
                raise
            pool.shutdown(wait=True)
    finally:
        bar.close()
    wall = time.perf_counter() - t_start
    records = [results[n][0] for n in names]
    summary = summarize(records, probe=probe, factory=factory, seed=seed, jobs=jobs, wall_time_s=wall,
                        protocol=PROTOCOL)
    return BenchmarkResult(records=records, summary=summary, plots={n: results[n][1] for n in names})
