"""Learning guidance detection from the campaign's generators: data, training, evaluation.

* :func:`generate_traces` runs scenario families (people, disturbances, sensor faults) on the
  simulated UR5 and keeps what a detector sees: the force after the spike filter and the bias
  estimate, the measured velocity, and who touches the tool (the label: a person in contact).
* :func:`trace_features` replays a trace through a tank (any parameters: the replay is exact, the
  tank is deterministic) and :class:`~lfd_ds.interaction.features.GuidanceFeatures`, one feature
  vector per tick.
* :func:`train_classifier` fits a :class:`~lfd_ds.interaction.classifier.GuidanceClassifier` on the
  families of a suite **without** the held-out ones (default: the slow wobble) and on training seeds
  that no campaign reports (100 and up).
* :func:`evaluate_classifier` scores it on held-out seeds of every family and on the held-out
  families: window accuracy per family, the confusion table, ROC curves against the tank's h alone,
  and the detection delays (first contact to ``h_eff >= 0.5``) of the gated detector.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed

from lfd_ds.data.wrench_logs import load_wrench_log
from lfd_ds.errors import ConfigError, DataError
from lfd_ds.experiments.campaign import load_suite, worker_models
from lfd_ds.experiments.controllers import DETECTOR, ControllerConfig, controller_config
from lfd_ds.experiments.report.metrics import contact_mask
from lfd_ds.experiments.scenarios import Scenario
from lfd_ds.experiments.session import run_trial
from lfd_ds.experiments.trial import draw_trial
from lfd_ds.interaction.classifier import FEATURE_SETS, GuidanceClassifier
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.features import FEATURE_NAMES, N_FEATURES, GuidanceFeatures
from lfd_ds.interaction.learned_detector import replay_gate

__all__ = [
    "generate_traces",
    "trace_features",
    "build_dataset",
    "train_classifier",
    "evaluate_classifier",
    "detector_outputs",
    "trade_off",
    "save_logs",
    "load_logs",
    "canonical_order",
    "gated_h",
    "tank_h",
    "HELD_OUT_FAMILIES",
    "UNTRAINED_FAMILIES",
    "force_scenarios",
    "TRAIN_SEEDS",
    "EVAL_SEEDS",
    "roc_curve",
    "noisier",
    "noise_range",
    "feature_set",
    "NOISE_AUGMENT",
    "recording_controller",
    "recording_record",
]

#: Families kept out of training and used to test generalisation.
HELD_OUT_FAMILIES = ("disturbance: slow wobble",)
#: Families of the default suite newer than the shipped classifier, which never trains on them (so
#: ``lfd-ds classifier train`` still writes the shipped file byte for byte); they are scored like
#: every other family, as families it never saw.
UNTRAINED_FAMILIES = ("sensor: offset step",)
#: The task-fit gate's values of the controller that records the labelled sessions (see
#: :func:`recording_controller`): the earlier values, which ``proposed`` had when the shipped
#: classifier's data were recorded.
RECORDING_TASK_FIT = {"fit_angle": 25.0, "window": 0.25, "evidence": 0.2}
#: Seeds of the training data and of the evaluation (no campaign reports them).
TRAIN_SEEDS = (100, 101)
EVAL_SEEDS = (200, 201)
#: ``lfd-ds classifier train --noise LOW HIGH``'s suggestion (N per axis): every second session in
#: the canonical order also seen through a noisier sensor (:func:`noisier`). Measured, not used for
#: the shipped file (docs/learned-detection.md, "A noisier sensor in training"): trained so, the
#: learned gate detected noisy hands sooner but let 1 Hz wobbles through, 286 of 320 runs against
#: 291 on fresh seeds 90-94.
NOISE_AUGMENT = (0.5, 3.0)
#: The family whose detection delay the trade-off curve reports.
WEAK_FAMILY = "people: weak"
#: Operating points of the trade-off curve: the gate's confirmation times (s), the tank's triggers (J).
CONFIRM_TIMES = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8)
TANK_TRIGGERS = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0)


def recording_controller() -> ControllerConfig:
    """The controller that drives the sessions the classifier is trained and evaluated on.

    ``proposed`` (the tank, no learned gate: the data must not depend on the classifier they
    train) with the task-fit gate pinned to :data:`RECORDING_TASK_FIT`, committing as soon as a
    task explains the guidance (``commit = "explained"``, as when the data were first recorded).
    Pinned because the data are part of the classifier's recipe: when ``proposed``'s gate later
    waited for a closer fit, the people of the training sessions pushed longer (13.2 % of the
    windows a contact instead of 10.9 %) and ``lfd-ds classifier train`` silently wrote another
    file than the shipped one. A change here is a new classifier: retrain, and measure it again.
    The bias guard's step rule, the task-fit gate's switch by the fit, the probe's assist and its
    hold and veto (all newer than the shipped file) are off, as they were when the data were recorded.
    """
    return controller_config("proposed").replace(task_fit_params=dict(RECORDING_TASK_FIT),
                                                 commit="explained", bias_steps=False, fit_switch=False,
                                                 assist=False, probe=False)


def recording_record() -> dict:
    """The parameters of :func:`recording_controller` (its description left out), as
    ``lfd-ds classifier train`` writes them beside the classifier (``recorded_with.json``), so a
    test can tell when the shipped file's data would no longer be recorded the same way."""
    params = recording_controller().as_dict()
    params.pop("description", None)
    return {"controller": params}


def _one_trace(sc: Scenario, seed: int, models_dir: str, controller: ControllerConfig) -> dict:
    models, tasks = worker_models(models_dir)
    trial = draw_trial(sc, seed, tasks)
    res = run_trial(trial, models, tasks, controller, seed=seed, reference=False)
    return {
        "scenario": sc.name,
        "family": sc.family,
        "level": sc.level,
        "seed": seed,
        "dt": res.dt,
        "force": np.asarray(res.force_used, dtype=np.float32),
        "velocity": np.asarray(res.x_dot, np.float32),
        "contact": contact_mask(res.person, res.person_state),
    }


def generate_traces(
    scenarios: Sequence[Scenario],
    seeds: Iterable[int],
    models_dir: str,
    *,
    jobs: int | None = None,
    controller: ControllerConfig | None = None,
) -> list[dict]:
    """Run every (scenario, seed) with ``controller`` (default :func:`recording_controller`) and keep
    the detector's inputs."""
    seeds = list(seeds)
    controller = recording_controller() if controller is None else controller
    work = [(sc, s) for sc in scenarios for s in seeds]
    return list(
        Parallel(n_jobs=jobs or -1, batch_size=1)(
            delayed(_one_trace)(sc, s, str(models_dir), controller) for sc, s in work
        )
    )


def trace_features(trace: dict, tank: dict = DETECTOR) -> tuple[np.ndarray, np.ndarray]:
    """The features of every tick of ``trace`` (T, n_features), replaying ``tank``'s detector, and
    the features' quiet time (T,) (s since the force was last on; the gate's re-arming clock)."""
    dt = float(trace["dt"])
    det = GuidanceDetector(dt=dt, dim=3, **tank)
    feat = GuidanceFeatures(dt, 3)
    F = np.asarray(trace["force"], dtype=float).tolist()
    V = np.asarray(trace["velocity"], dtype=float).tolist()
    out = np.empty((len(F), N_FEATURES))
    quiet = np.empty(len(F))
    for k, (f, v) in enumerate(zip(F, V, strict=True)):
        h = det._step_list(f)
        out[k] = feat.update(det._f, v, h, det.energy, det.input_power)
        quiet[k] = feat.quiet
    return out, quiet


def build_dataset(
    traces: Sequence[dict], tank: dict = DETECTOR, stride: int = 2
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(X, y, family index)`` of every ``stride``-th tick of the traces."""
    Xs, ys, fs = [], [], []
    for i, tr in enumerate(traces):
        X, _ = trace_features(tr, tank)
        Xs.append(X[::stride])
        ys.append(np.asarray(tr["contact"], dtype=int)[::stride])
        fs.append(np.full(len(X[::stride]), i))
    return np.concatenate(Xs), np.concatenate(ys), np.concatenate(fs)


def load_logs(folder) -> list[dict]:
    """The traces written by :func:`save_logs` (every ``*.npz`` under ``folder``), sorted by path.

    A log needs ``t``, ``force`` and ``contact``; ``velocity`` (zeros if missing), ``dt``,
    ``scenario``, ``family`` and ``seed`` are read when present.
    """
    paths = sorted(Path(folder).rglob("*.npz"))
    if not paths:
        raise DataError(f"logs {str(folder)!r}: expected .npz wrench logs with a 'contact' label, found none")
    out = []
    for p in paths:
        log = load_wrench_log(p)
        if log.contact is None:
            raise DataError(f"wrench log {str(p)!r}: expected a 'contact' array (the label), found none")
        with np.load(p, allow_pickle=False) as z:
            # the period written with the log; else the median step of t, rounded to 1e-12 s, so
            # the float error of np.arange(n) * dt does not change the detector the features replay
            if "dt" in z.files and np.asarray(z["dt"]).size == 1:
                dt = float(np.asarray(z["dt"], dtype=float).reshape(-1)[0])
            else:
                dt = round(float(np.median(np.diff(log.t))), 12)
            v = (
                np.asarray(z["velocity"], dtype=np.float32)
                if "velocity" in z.files
                else np.zeros_like(log.force)
            )
            meta = {k: z[k].item() for k in ("scenario", "family", "seed") if k in z.files}
        if not (math.isfinite(dt) and dt > 0):
            raise DataError(f"wrench log {str(p)!r}: expected a period dt > 0 (s), found {dt!r}")
        if v.shape != log.force.shape:
            raise DataError(
                f"wrench log {str(p)!r}: expected 'velocity' of shape {log.force.shape}, found {v.shape}"
            )
        out.append(
            {
                "scenario": str(meta.get("scenario", p.stem)),
                "family": str(meta.get("family", "")),
                "seed": int(meta.get("seed", 0)),
                "level": "",
                "dt": dt,
                "force": log.force.astype(np.float32),
                "velocity": v,
                "contact": log.contact,
            }
        )
    return out


def force_scenarios(scenarios: Sequence) -> list:
    """The scenarios the learned gate is trained and evaluated on: those that run on the force
    alone (``[control] wrench = "force"``). The gate reads the force only, in a 6-D session too, so
    the torque family's people who only turn the tool (a guidance with no force) would teach it
    that a still force can be a guidance, and would be counted as its misses."""
    return [s for s in scenarios if s.control.wrench == "force"]


def train_classifier(
    suite: str = "default",
    models_dir: str = "",
    *,
    held_out: Sequence[str] = HELD_OUT_FAMILIES,
    seeds: Sequence[int] = TRAIN_SEEDS,
    tank: dict = DETECTOR,
    jobs: int | None = None,
    hidden: int = 16,
    random_state: int = 0,
    stride: int = 4,
    traces: Sequence[dict] | None = None,
    noise: tuple[float, float] | None = None,
    features: Sequence[str] | None = None,
) -> tuple[GuidanceClassifier, dict, list[dict]]:
    """Generate the training traces (or take ``traces``, e.g. :func:`load_logs`) and fit the
    classifier; returns it, a training report and the traces (every ``stride``-th tick is a
    training window). Traces of the ``held_out`` families and of :data:`UNTRAINED_FAMILIES` are
    left out either way. With ``noise`` (N per axis, e.g. :data:`NOISE_AUGMENT`; off by default, as
    for the shipped file) every second trace in the canonical order is trained on through a
    noisier sensor (:func:`noisier`; the returned traces are the recorded ones). ``features``: the
    classifier's features by name (default its own,
    :data:`~lfd_ds.interaction.classifier.FORCE_SHAPE_FEATURES`; e.g.
    :data:`~lfd_ds.interaction.classifier.NOISE_ROBUST_FEATURES`). Both are checked before any
    session is simulated."""
    noise = None if noise is None else noise_range(noise)
    clf = GuidanceClassifier(hidden=hidden, random_state=random_state,
                             features=None if features is None else tuple(features))
    clf._columns()                          # an unknown feature name is refused here, not after the data
    t0 = time.perf_counter()
    skip = set(held_out) | set(UNTRAINED_FAMILIES)
    if traces is None:
        scenarios = [s for s in force_scenarios(load_suite(suite)) if s.family not in skip]
        if not scenarios:
            raise ConfigError(f"suite {suite!r}: no scenario left after holding out {list(held_out)}")
        traces = generate_traces(scenarios, seeds, models_dir, jobs=jobs)
    else:
        traces = [t for t in traces if t["family"] not in skip]
        scenarios = sorted({t["scenario"] for t in traces})
        seeds = sorted({int(t["seed"]) for t in traces})
        if not traces or not any(np.any(t["contact"]) for t in traces):
            raise DataError(
                "train: expected logs with and without a person in contact, found "
                f"{len(traces)} logs" + (" and no contact" if traces else "")
            )
    traces = canonical_order(traces)
    t1 = time.perf_counter()
    X, y, _ = build_dataset(noisier(traces, noise, random_state), tank, stride=stride)
    clf.fit(X, y)
    t2 = time.perf_counter()
    acc = float(np.mean(clf.predict(X) == y))
    clf.training_ = {
        "suite": str(suite),
        "held_out_families": list(held_out),
        "seeds": sorted(int(a) for a in seeds),
        "scenarios": len(scenarios),
        "sessions": len(traces),
        "samples": int(len(y)),
        "positive_fraction": round(float(y.mean()), 4),
        "train_accuracy": round(acc, 4),
        "converged": bool(clf.converged_),
        "features": list(clf._columns_names()),
        "tank": dict(tank),
    }
    if noise is not None and noise[1] > 0.0:
        clf.training_["noise_augment"] = list(noise)
    # the timings go to the report, not into the file: the same data give the same file
    return clf, {**clf.training_, "data_s": round(t1 - t0, 2), "fit_s": round(t2 - t1, 2)}, traces


def noise_range(noise) -> tuple[float, float]:
    """``noise`` as ``(low, high)`` floats, checked: two finite numbers with ``0 <= low <= high`` (N)."""
    try:
        lo, hi = (float(a) for a in noise)
    except (TypeError, ValueError):
        raise ConfigError(f"noise: expected two numbers low, high (N), found {noise!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
        raise ConfigError(f"noise: expected 0 <= low <= high (N), found {noise!r}")
    return lo, hi


def feature_set(spec: str) -> tuple[str, ...]:
    """The classifier features ``lfd-ds classifier train --features`` names: a set of
    :data:`~lfd_ds.interaction.classifier.FEATURE_SETS` (``force-shape``, ``noise-robust``) or
    feature names separated by commas, checked against
    :data:`~lfd_ds.interaction.features.FEATURE_NAMES`."""
    if not isinstance(spec, str):
        raise ConfigError(f"features: expected a feature set or names separated by commas, found {spec!r}")
    if spec.strip() in FEATURE_SETS:
        return tuple(FEATURE_SETS[spec.strip()])
    names = tuple(n.strip() for n in spec.split(",") if n.strip())
    unknown = [n for n in names if n not in FEATURE_NAMES]
    if not names or unknown or len(set(names)) != len(names):
        raise ConfigError(
            f"features: expected one of {sorted(FEATURE_SETS)} or distinct names among "
            f"{list(FEATURE_NAMES)}, found {spec!r}"
        )
    return names


def noisier(traces: Sequence[dict], noise: tuple[float, float] | None, random_state: int = 0) -> list[dict]:
    """``traces`` with every second one (odd positions) seen through a noisier sensor: white noise
    of standard deviation ``sigma ~ U(noise)`` (N per axis; one draw per trace) added to its force,
    its label, velocity and everything else unchanged. ``None`` or ``(0, 0)``: the traces as given.

    Deterministic: the draws come from ``numpy.random.default_rng(random_state)`` in the order of
    ``traces`` (the canonical order when training), so the same traces give the same data. Only
    the force is changed: a session recorded with that noise would also move a little differently,
    by what the noise does through the open admittance (M 6 kg, D 60 N s/m: white noise of sigma
    per axis at 125 Hz gives a velocity noise of about ``sigma sqrt(dt / (2 M D))``, 7 mm/s for
    2 N), which the clean velocity leaves out.
    """
    if noise is None:
        return list(traces)
    lo, hi = noise_range(noise)
    if hi == 0.0:
        return list(traces)
    rng = np.random.default_rng(random_state)
    out = []
    for i, tr in enumerate(traces):
        if i % 2 == 0:
            out.append(tr)
            continue
        sigma = rng.uniform(lo, hi)
        f = np.asarray(tr["force"], dtype=float)
        out.append({**tr, "force": (f + rng.normal(0.0, sigma, f.shape)).astype(np.float32)})
    return out


def _kind(trace: dict) -> str:
    """``"guidance"`` if a person touched the tool in ``trace``, else ``"disturbances"``."""
    return "guidance" if np.any(trace["contact"]) else "disturbances"


def canonical_order(traces: Sequence[dict]) -> list[dict]:
    """The traces in the one order training uses, whichever way they came: by kind (disturbance
    logs first), then scenario name, then seed (a total order on what :func:`save_logs` keeps).
    The fit (an MLP with a shuffling optimiser) depends on the order of its samples, so training
    from simulation and from the logs of that simulation give the same classifier file."""
    return sorted(traces, key=lambda t: (_kind(t), str(t["scenario"]), int(t["seed"])))


def save_logs(traces: Sequence[dict], folder) -> dict[str, int]:
    """Write each trace as a wrench log (``t``, ``force``, ``velocity``, ``contact``) under
    ``folder/guidance`` (a person touched the tool) or ``folder/disturbances`` (nobody did), for
    ``lfd-ds tune``. Returns how many of each."""
    root = Path(folder)
    counts = {"guidance": 0, "disturbances": 0}
    for tr in traces:
        kind = _kind(tr)
        (root / kind).mkdir(parents=True, exist_ok=True)
        t = np.arange(len(tr["force"])) * float(tr["dt"])
        path = root / kind / f"{tr['scenario']}_seed{tr['seed']}.npz"
        tmp = path.with_suffix(".tmp.npz")
        np.savez_compressed(
            tmp,
            t=t,
            force=tr["force"],
            velocity=tr["velocity"],
            contact=tr["contact"],
            dt=np.array(float(tr["dt"])),
            scenario=np.array(tr["scenario"]),
            family=np.array(tr["family"]),
            seed=np.array(int(tr["seed"])),
        )
        tmp.replace(path)
        counts[kind] += 1
    return counts


def roc_curve(score: np.ndarray, y: np.ndarray, n: int = 60) -> list[tuple[float, float, float]]:
    """``(threshold, false-positive rate, true-positive rate)`` for thresholds over ``score``."""
    qs = np.unique(np.quantile(score, np.linspace(0.0, 1.0, n)))
    pos, neg = max(1, int(y.sum())), max(1, int((1 - y).sum()))
    return [
        (float(q), float(np.sum((score >= q) & (y == 0)) / neg), float(np.sum((score >= q) & (y == 1)) / pos))
        for q in qs
    ]


def gated_h(
    h: np.ndarray, p: np.ndarray, supported: np.ndarray, quiet: np.ndarray, dt: float, **gate
) -> np.ndarray:
    """``h_eff`` replayed (:func:`~lfd_ds.interaction.learned_detector.replay_gate`); ``gate`` as
    :data:`~lfd_ds.experiments.controllers.LEARNED_GATE`."""
    return replay_gate(h, p, supported, quiet, dt, **gate)


def tank_h(trace: dict, tank: dict) -> np.ndarray:
    """The tank's ``h`` of every tick of ``trace``."""
    det = GuidanceDetector(dt=float(trace["dt"]), dim=3, **tank)
    step = det._step_list
    return np.array([step(f) for f in np.asarray(trace["force"], dtype=float).tolist()])


def _episodes(mask: np.ndarray) -> list[tuple[int, int]]:
    d = np.diff(np.r_[0, mask.astype(np.int8), 0])
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def _delays(y: np.ndarray, det: np.ndarray, dt: float) -> list[float | None]:
    """Per contact episode: seconds from its first tick to the first detected tick in it (None: never)."""
    out: list[float | None] = []
    for s, e in _episodes(y):
        hit = np.flatnonzero(det[s:e])
        out.append(round(float(hit[0] * dt), 3) if hit.size else None)
    return out


def _operating_point(outputs: Sequence[dict], key: str, weak: str = WEAK_FAMILY) -> dict:
    """Weak-person delays, missed guidances and false detections of one detector output."""
    weak_d, missed, n_guid = [], 0, 0
    false: dict[str, list[int]] = {}
    for o in outputs:
        det = o[key] >= 0.5
        if o["y"].any():
            d = _delays(o["y"], det, o["dt"])
            missed += sum(x is None for x in d)
            n_guid += len(d)
            if o["family"] == weak:
                weak_d += d
        else:
            false.setdefault(o["family"], []).append(len(_episodes(det)))
    found = [d for d in weak_d if d is not None]
    return {
        "weak_worst_delay_s": max(found) if found and len(found) == len(weak_d) else None,
        "weak_median_delay_s": float(np.median(found)) if found else None,
        "weak_missed": len(weak_d) - len(found),
        "missed_guidances": missed,
        "guidances": n_guid,
        "false_detection_sessions": {f: int(sum(v > 0 for v in vs)) for f, vs in sorted(false.items())},
        "sessions": {f: len(vs) for f, vs in sorted(false.items())},
    }


def detector_outputs(
    clf: GuidanceClassifier,
    traces: Sequence[dict],
    *,
    tank: dict,
    gate: dict,
    reference_tank: dict = DETECTOR,
) -> list[dict]:
    """Per trace: the label, ``p``, the support test, the learned detector's ``h_eff`` (``tank`` under
    ``gate``) and the reference tank's ``h`` alone (the proposed controller's detector)."""
    out = []
    for tr in traces:
        X, quiet = trace_features(tr, tank)
        p = clf.predict_proba(X)[:, 1]
        sup = clf.in_support(X)
        dt = float(tr["dt"])
        out.append(
            {
                "scenario": tr["scenario"],
                "family": tr["family"],
                "seed": tr["seed"],
                "dt": dt,
                "y": np.asarray(tr["contact"], dtype=bool),
                "p": p,
                "supported": sup,
                "quiet": quiet,
                "h_learned_tank": X[:, 9],
                "h_eff": gated_h(X[:, 9], p, sup, quiet, dt, **gate),
                "h_tank": tank_h(tr, reference_tank),
            }
        )
    return out


def trade_off(
    outputs: Sequence[dict],
    *,
    gate: dict,
    reference_tank: dict = DETECTOR,
    traces: Sequence[dict],
    confirm_times: Sequence[float] = CONFIRM_TIMES,
    triggers: Sequence[float] = TANK_TRIGGERS,
) -> dict:
    """The operating points of both detectors: the learned gate over ``confirm_time``, the tank alone
    over its trigger ``E_t`` (``E_m = 2 E_t``, the reference dissipation)."""
    learned = []
    for c in confirm_times:
        g = {**gate, "confirm_time": float(c)}
        rows = [
            {**o, "x": gated_h(o["h_learned_tank"], o["p"], o["supported"], o["quiet"], o["dt"], **g)}
            for o in outputs
        ]
        learned.append({"confirm_time_s": float(c), **_operating_point(rows, "x")})
    tank = []
    for et in triggers:
        tk = {**reference_tank, "trigger": float(et), "tank_size": 2.0 * float(et)}
        rows = [{**o, "x": tank_h(tr, tk)} for o, tr in zip(outputs, traces, strict=True)]
        tank.append({"trigger_J": float(et), **_operating_point(rows, "x")})
    return {"learned": learned, "tank": tank}


def evaluate_classifier(
    clf: GuidanceClassifier,
    traces: Sequence[dict],
    *,
    tank: dict,
    gate: dict,
    reference_tank: dict = DETECTOR,
    held_out: Sequence[str] = HELD_OUT_FAMILIES,
    curve: bool = True,
) -> dict:
    """Window accuracy per family (the learned detector ``h_eff >= 0.5``, the classifier alone
    ``p >= 0.5``, the tank alone ``h >= 0.5``), the confusion tables, ROC curves, detection delays,
    false detections per family, and the trade-off curve of both detectors. The held-out
    families are ``held_out`` and :data:`UNTRAINED_FAMILIES`: neither was trained on."""
    held_out = tuple(held_out) + tuple(f for f in UNTRAINED_FAMILIES if f not in held_out)
    outs = detector_outputs(clf, traces, tank=tank, gate=gate, reference_tank=reference_tank)
    per_family: dict = {}
    confusion = {k: {"tp": 0, "fp": 0, "tn": 0, "fn": 0} for k in ("learned", "classifier", "tank")}
    scores, tank_scores, labels = [], [], []
    delays: dict = {"learned": [], "tank": []}
    for o in outs:
        y = o["y"]
        preds = {"learned": o["h_eff"] >= 0.5, "classifier": o["p"] >= 0.5, "tank": o["h_tank"] >= 0.5}
        fam = per_family.setdefault(
            o["family"],
            {
                "windows": 0,
                "held_out": o["family"] in held_out,
                "sessions": 0,
                **{f"{k}_correct": 0 for k in preds},
                **{f"{k}_false_sessions": 0 for k in preds},
            },
        )
        fam["windows"] += len(y)
        fam["sessions"] += 1
        for k, pr in preds.items():
            fam[f"{k}_correct"] += int(np.sum(pr == y))
            c = confusion[k]
            c["tp"] += int(np.sum(pr & y))
            c["fp"] += int(np.sum(pr & ~y))
            c["tn"] += int(np.sum(~pr & ~y))
            c["fn"] += int(np.sum(~pr & y))
            if not y.any() and pr.any():
                fam[f"{k}_false_sessions"] += 1
        scores.append(o["p"][::2])
        tank_scores.append(o["h_tank"][::2])
        labels.append(y[::2].astype(int))
        for key, hk in (("learned", "h_eff"), ("tank", "h_tank")):
            for d in _delays(y, o[hk] >= 0.5, o["dt"]):
                delays[key].append({"family": o["family"], "delay_s": d})
    for fam in per_family.values():
        for k in ("learned", "classifier", "tank"):
            fam[f"{k}_accuracy"] = round(fam[f"{k}_correct"] / max(1, fam["windows"]), 4)

    def acc(c):
        return round((c["tp"] + c["tn"]) / max(1, sum(c.values())), 4)

    held = [f for f in per_family.values() if f["held_out"]]
    n_held = max(1, sum(f["windows"] for f in held))
    s, ts, yl = np.concatenate(scores), np.concatenate(tank_scores), np.concatenate(labels)
    return {
        "per_family": per_family,
        "confusion": confusion,
        "accuracy": {k: acc(c) for k, c in confusion.items()},
        "held_out_accuracy": {
            k: round(sum(f[f"{k}_correct"] for f in held) / n_held, 4)
            for k in ("learned", "classifier", "tank")
        }
        if held
        else None,
        "roc": {"classifier": roc_curve(s, yl), "tank": roc_curve(ts, yl)},
        "detection_delays_s": delays,
        "operating_point": {
            "learned": _operating_point(outs, "h_eff"),
            "tank": _operating_point(outs, "h_tank"),
        },
        "trade_off": trade_off(outs, gate=gate, reference_tank=reference_tank, traces=traces)
        if curve
        else None,
        "gate": dict(gate),
        "tank": dict(tank),
        "reference_tank": dict(reference_tank),
        "held_out_families": list(held_out),
        "sessions": len(outs),
    }
