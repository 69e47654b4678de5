"""``lfd-ds bench tick``: time of one guidance-detector step and one full controller step.

Each call is timed on its own with ``time.perf_counter_ns`` over a closed loop (3-D point robot
at 1 kHz, analytic linear DS, F/T samples with noise and a push that ramps over 0.2 s), after a
warm-up; the report gives the median, the 99th percentile and the mean in microseconds, and the
timer's own cost.
The target for the full controller step is a median of at most 20 us (a 1 kHz loop has 1000 us,
the UR5's 125 Hz loop 8000 us). Timings depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import numpy as np

from lfd_ds._io import write_json
from lfd_ds.ds.analytic import LinearDS
from lfd_ds.errors import ConfigError
from lfd_ds.experiments.controllers import (
    LEARNED_GATE,
    LEARNED_TANK,
    cached_classifier,
    controller_config,
    default_classifier_path,
)
from lfd_ds.interaction.adaptation import TaskAdaptation
from lfd_ds.interaction.admittance import Admittance
from lfd_ds.interaction.bias import BiasEstimator
from lfd_ds.interaction.controller import MotionComplianceController
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.learned_detector import LearnedDetector
from lfd_ds.interaction.limits import CommandLimits
from lfd_ds.interaction.probe_gate import ProbeGate
from lfd_ds.interaction.task_fit import TaskFitGate
from lfd_ds.interaction.wrench_filter import SpikeFilter

SUMMARY = "time one guidance-detector step and one full controller step (median, p99 in us)"
EXAMPLES = """\
  lfd-ds bench tick                         20000 timed steps of each
  lfd-ds bench tick --steps 100000 --json tick.json
  lfd-ds bench tick --strict                exit status 3 if the 20 us median target is missed
"""

TARGET_US = 20.0
#: Median target of the controller step with the learned guidance gate (us).
LEARNED_TARGET_US = 50.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--steps", type=int, default=20000, help="timed calls per case (default 20000)")
    parser.add_argument("--warmup", type=int, default=2000, help="untimed calls first (default 2000)")
    parser.add_argument("--dim", type=int, default=3, help="task-space dimension (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the force samples")
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    parser.add_argument("--strict", action="store_true",
                        help=f"exit status 3 if the controller median exceeds {TARGET_US:g} us")


def _stats(ns) -> dict:
    us = np.asarray(ns, dtype=float) / 1e3
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)),
            "mean_us": float(us.mean()), "n": int(us.size)}


def _cases(dim: int):
    dt = 1e-3
    A = -2.0 * np.eye(dim) + 0.5 * np.eye(dim, k=1) - 0.5 * np.eye(dim, k=-1)

    def detector():
        # the robot's detector parameters (Appendix A.6)
        return GuidanceDetector(2.0, 2.0, 4.0, 2.0, 2.5, dt, dim=dim)

    def controller(**adm):
        return MotionComplianceController(LinearDS(A, max_speed=0.5), detector(),
                                          Admittance(6.0, 60.0, dt, dim=dim, **adm), max_speed=1.5)

    def guarded(task, det=None):
        box = ([-1.0] * dim, [1.0] * dim)
        return MotionComplianceController(task, det or detector(), Admittance(6.0, 60.0, dt, dim=dim),
                                          max_speed=0.5,
                                          wrench_filter=SpikeFilter(dim, dt), bias=BiasEstimator(dim, dt),
                                          limits=CommandLimits(0.5, 2.0, box))

    proposed = controller_config("proposed")

    def assisted(config=proposed):
        # proposed's detector: the tank behind the probing gate (its assist; with probe, hold and veto)
        return ProbeGate(detector(), **config.probe_gate_args)

    attractors = [np.full(dim, a) for a in (0.0, 0.3, -0.3)]
    tasks = {f"t{i}": LinearDS(A, attractor=a, max_speed=0.5) for i, a in enumerate(attractors)}

    cases = {
        "detector_step": ("GuidanceDetector.step", detector()),
        "controller_step": ("MotionComplianceController.step (additive, linear DS, speed limits)",
                            controller()),
        "controller_step_all_options": (
            "... with min compliance, parallel/orthogonal damping, velocity/acceleration limits",
            controller(min_compliance=(0.05, 0.2), damping_parallel=20.0, damping_orthogonal=60.0,
                       max_velocity=1.5, max_acceleration=1.0)),
        "controller_step_guards": (
            "... with every guard: spike filter, bias estimate, speed/acceleration/workspace limits"
            + (", the probing gate" if dim == 3 else ""),
            guarded(LinearDS(A, max_speed=0.5), assisted() if dim == 3 else None)),
        "controller_step_adaptive": (
            "MotionComplianceController.step with the authors' adaptation of 3 linear DS, no guards",
            MotionComplianceController(TaskAdaptation(tasks, initial="t0"), detector(),
                                       Admittance(6.0, 60.0, dt, dim=dim), max_speed=1.5)),
        "controller_step_guards_adaptive": (
            "... and the task-fit gate over a matching-law adaptation of 3 linear DS (the session's shape)",
            guarded(TaskFitGate(TaskAdaptation(tasks, initial="t0", gain=100.0, law="matching"),
                                switch_by_fit=True), assisted() if dim == 3 else None)),
    }
    if dim == 3:
        cases["controller_step_guards_probe"] = (
            "... with every guard and the vetoing probing gate ([control] probe, opt-in)",
            guarded(LinearDS(A, max_speed=0.5), assisted(proposed.replace(probe=True))))
    if dim == 3 and default_classifier_path().is_file():
        learned = LearnedDetector(GuidanceDetector(dt=dt, dim=3, **LEARNED_TANK),
                                  cached_classifier(default_classifier_path()), **LEARNED_GATE)
        cases["controller_step_learned"] = (
            "... the guards and the learned gate (features, classifier, gate) on the guidance detector",
            guarded(LinearDS(A, max_speed=0.5), learned))
    return cases


def machine_reference(calls: int = 2000) -> float:
    """Median time (us) of one fixed pure-Python workload, ``sum(range(1000))``: the machine's speed
    for code like the controller's at the time of the run, printed beside the tick figures so
    that runs of different days or machines can be set against it."""
    clock = time.perf_counter_ns
    ns = []
    for _ in range(calls):
        t0 = clock()
        sum(range(1000))
        ns.append(clock() - t0)
    return _stats(ns)["median_us"]


def measure(steps: int = 20000, warmup: int = 2000, dim: int = 3, seed: int = 0) -> dict:
    """Run the benchmark and return its figures (see the module docstring)."""
    rng = np.random.default_rng(seed)
    n = steps + warmup
    F = rng.normal(0.0, 2.0, size=(n, dim))
    # a push in the middle third that rises and falls over 0.2 s, as a hand's does: a push that
    # jumped in one tick would be absorbed by the bias estimate as an offset step (bias.py, step 4)
    k = np.arange(n)
    ramp = np.clip(np.minimum(k - n // 3, 2 * n // 3 - k) / 200.0, 0.0, 1.0)
    F += (10.0 / np.sqrt(dim)) * ramp[:, None]
    clock = time.perf_counter_ns
    overhead = []
    for _ in range(5000):
        t0 = clock()
        t1 = clock()
        overhead.append(t1 - t0)
    results = {}
    for key, (label, obj) in _cases(dim).items():
        x = np.full(dim, 0.2)
        v = np.zeros(dim)
        ns = []
        if key == "detector_step":
            step = obj.step
            for k in range(n):
                f = F[k]
                t0 = clock()
                step(f)
                t1 = clock()
                if k >= warmup:
                    ns.append(t1 - t0)
        else:
            step = obj.step
            for k in range(n):
                f = F[k]
                t0 = clock()
                xd = step(x, f, v)
                t1 = clock()
                if k >= warmup:
                    ns.append(t1 - t0)
                v = xd
                x = x + xd * 1e-3
        results[key] = {"what": label, **_stats(ns)}
    return {
        "reference_us": machine_reference(),
        "results": results, "timer_overhead_us": _stats(overhead)["median_us"], "dim": dim,
        "target_median_us": TARGET_US,
        "target_met": all(results[k]["median_us"] <= TARGET_US
                          for k in ("controller_step", "controller_step_guards")),
        "learned_target_median_us": LEARNED_TARGET_US,
        "learned_target_met": (results["controller_step_learned"]["median_us"] <= LEARNED_TARGET_US
                               if "controller_step_learned" in results else None),
        "machine": {"python": platform.python_version(), "implementation": platform.python_implementation(),
                    "numpy": np.__version__, "cpus": os.cpu_count(), "platform": platform.platform(),
                    "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None},
    }


def run(args: argparse.Namespace) -> int:
    if args.steps < 100 or args.warmup < 0 or args.dim < 1:
        raise ConfigError(f"expected --steps >= 100, --warmup >= 0, --dim >= 1, found {args.steps}, "
                          f"{args.warmup}, {args.dim}")
    out = measure(args.steps, args.warmup, args.dim, args.seed)
    m = out["machine"]
    print(f"bench tick: {args.steps} timed calls per case, {args.dim}-D, Python {m['python']}, numpy "
          f"{m['numpy']}, {m['cpus']} CPUs, load {m['load_average_1min']:.2f} (shared machines are noisy)")
    print(f"{'case':<30} {'median':>9} {'p99':>9} {'mean':>9}  [us]")
    for key, r in out["results"].items():
        print(f"{key:<30} {r['median_us']:9.2f} {r['p99_us']:9.2f} {r['mean_us']:9.2f}  {r['what']}")
    print(f"timer overhead {out['timer_overhead_us']:.3f} us per call (included above); machine "
          f"reference: sum(range(1000)) takes {out['reference_us']:.1f} us here")
    verdict = "met" if out["target_met"] else "MISSED"
    print(f"target: controller step median <= {TARGET_US:g} us, with and without the guards: {verdict}")
    if out["learned_target_met"] is not None:
        print(f"target: controller step with the learned gate median <= {LEARNED_TARGET_US:g} us: "
              f"{'met' if out['learned_target_met'] else 'MISSED'}")
    if args.json:
        write_json(args.json, out)
    if args.strict and not (out["target_met"] and out["learned_target_met"] is not False):
        return 3
    return 0


if __name__ == "__main__":  # pragma: no cover
    json.dump(measure(), sys.stdout, indent=2)
