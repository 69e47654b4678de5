"""The learned guidance gate: features, the classifier and its file, h_eff in [0, 1], log tuning."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfd_ds.cli import main
from lfd_ds.data.wrench_logs import load_wrench_log
from lfd_ds.errors import ConfigError, DataError, ModelFileError
from lfd_ds.experiments.detection import noisier, train_classifier
from lfd_ds.interaction.classifier import GuidanceClassifier, load_classifier
from lfd_ds.interaction.detector import GuidanceDetector
from lfd_ds.interaction.features import N_FEATURES, GuidanceFeatures
from lfd_ds.interaction.learned_detector import LearnedDetector, gate_step
from lfd_ds.interaction.log_tuning import tune_from_logs

DT = 0.008
TANK = dict(
    mass=2.0,
    damping=2.0,
    tank_size=2.0,
    trigger=1.0,
    dissipation=2.0,
    max_acceleration=10.0,
    max_velocity=2.0,
    max_force=300.0,
)


def _push(T=600, force=15.0, start=100, ramp=0.25):
    t = np.arange(T) * DT
    env = np.clip((t - start * DT) / ramp, 0, 1)
    return np.stack([force * env, 0.3 * force * env, np.zeros(T)], axis=1)


def _wobble(T=600, amp=8.0, hz=0.3):
    t = np.arange(T) * DT
    return np.stack([amp * np.sin(2 * np.pi * hz * t), np.zeros(T), np.zeros(T)], axis=1)


def _features(F, V=None):
    feat, det = GuidanceFeatures(DT), GuidanceDetector(dt=DT, dim=3, **TANK)
    V = np.zeros_like(F) if V is None else V
    out = []
    for f, v in zip(F.tolist(), V.tolist(), strict=True):
        h = det._step_list(f)
        out.append(list(feat.update(det._f, v, h, det.energy, det.input_power)))
    return np.array(out)


def _dataset(seed=0):
    rng = np.random.default_rng(seed)
    X, y = [], []
    for _ in range(6):
        F = _push(force=rng.uniform(6, 20)) + rng.normal(0, 0.5, (600, 3))
        V = np.zeros_like(F)
        V[150:, 0] = 0.1  # the robot yields to the hand
        X.append(_features(F, V))
        y.append((np.arange(600) >= 100).astype(int))
        W = _wobble(amp=rng.uniform(6, 10), hz=rng.uniform(0.8, 1.5)) + rng.normal(0, 0.5, (600, 3))
        X.append(_features(W))
        y.append(np.zeros(600, dtype=int))
    return np.concatenate(X), np.concatenate(y)


@pytest.fixture(scope="module")
def fitted():
    X, y = _dataset()
    return GuidanceClassifier(hidden=8, random_state=0).fit(X, y), X, y


@pytest.fixture(scope="module")
def fitted_without_support():
    X, y = _dataset()
    return GuidanceClassifier(hidden=8, random_state=0, support_margin=None).fit(X, y)


def test_features_are_finite_causal_and_tell_the_shapes_apart():
    F = _push() + np.random.default_rng(0).normal(0, 0.5, (600, 3))
    X = _features(F)
    assert X.shape == (600, N_FEATURES) and np.all(np.isfinite(X))
    X2 = _features(np.concatenate([F[:300], -F[300:]]))
    np.testing.assert_array_equal(X[:300], X2[:300])  # causal: the future does not matter
    Xw = _features(_wobble())
    assert (
        X[-1, 6] == pytest.approx(3.0) and Xw[:, 6].max() < 2.0
    )  # persistence: a push holds, a wobble reverses


def test_classifier_learns_and_clones(fitted):
    from sklearn.base import clone

    clf, X, y = fitted
    assert np.mean(clf.predict(X) == y) > 0.9
    p = clf.predict_proba(X[:5])
    assert p.shape == (5, 2) and np.allclose(p.sum(axis=1), 1.0)
    assert clf.probability(X[0]) == pytest.approx(p[0, 1])
    c = clone(clf)
    assert c.get_params() == clf.get_params() and not hasattr(c, "layers_")
    with pytest.raises(DataError):
        GuidanceClassifier().fit(X[:, :3], y)
    with pytest.raises(ConfigError, match="features"):
        GuidanceClassifier(features=("force_slow", "no such feature")).fit(X, y)
    only = GuidanceClassifier(hidden=0, features=("force_slow", "persistence")).fit(X, y)
    assert only.mean_.shape == (2,) and only.predict_proba(X[:3]).shape == (3, 2)


def test_file_round_trip_and_tampering(fitted, tmp_path):
    clf, X, _ = fitted
    path = clf.save(tmp_path / "g.json")
    again = load_classifier(path)
    np.testing.assert_allclose(again.predict_proba(X[:50]), clf.predict_proba(X[:50]), rtol=0, atol=1e-12)
    doc = json.loads(path.read_text())
    doc["layers"][0]["b"][0] += 1.0  # edited
    (tmp_path / "t.json").write_text(json.dumps(doc))
    with pytest.raises(ModelFileError, match="hash"):
        load_classifier(tmp_path / "t.json")
    (tmp_path / "cut.json").write_text(path.read_text()[:100])
    with pytest.raises(ModelFileError, match="JSON"):
        load_classifier(tmp_path / "cut.json")
    doc = json.loads(path.read_text())
    doc["support"]["high"][0] = -1.0  # a narrower support: edited
    (tmp_path / "s.json").write_text(json.dumps(doc))
    with pytest.raises(ModelFileError, match="hash"):
        load_classifier(tmp_path / "s.json")
    doc = json.loads(path.read_text())
    doc["format"] = "something.else"
    (tmp_path / "f.json").write_text(json.dumps(doc))
    with pytest.raises(ModelFileError, match="format"):
        load_classifier(tmp_path / "f.json")
    with pytest.raises(ModelFileError, match="not found"):
        load_classifier(tmp_path / "none.json")


@settings(max_examples=60, deadline=None)
@given(
    forces=st.lists(
        st.lists(
            st.one_of(st.floats(-400, 400), st.just(math.nan), st.just(math.inf)), min_size=3, max_size=3
        ),
        min_size=1,
        max_size=80,
    ),
    speeds=st.floats(-2, 2),
)
def test_h_eff_stays_in_the_unit_interval_under_any_input(fitted, forces, speeds):
    clf = fitted[0]
    for leaky, unlatch in ((False, 0.0), (True, 0.0), (False, 0.05)):
        det = LearnedDetector(GuidanceDetector(dt=DT, dim=3, **TANK), clf, confirm_time=0.05,
                              leaky_confirm=leaky, unlatch_time=unlatch)
        for f in forces:
            det.set_motion([speeds, 0.0, 0.0])
            h = det.step(f)
            assert 0.0 <= h <= 1.0 and h <= det.tank_h + 1e-12 and 0.0 <= det.g <= 1.0
            assert math.isfinite(det.p)


def _gate(g, target, held, outside, low, p, supported=True, quiet=0.0, confirm=0.0, close=0.0, leaky=False,
          unlatch=0.0):
    return gate_step(
        g,
        target,
        held,
        outside,
        low,
        p,
        supported,
        quiet,
        DT,
        p_on=0.6,
        p_off=0.4,
        a_up=0.1,
        a_down=0.1,
        confirm=confirm,
        rearm=0.6,
        latch=2 * DT,
        close=close,
        leaky=leaky,
        unlatch=unlatch,
    )


def test_the_gate_has_hysteresis_confirmation_and_a_latch():
    st = (0.0, 0.0, 0.0, 0.0, 0.0)
    st = _gate(*st, 0.5)
    assert st[:2] == (0.0, 0.0)  # between the thresholds: holds
    for _ in range(50):
        st = _gate(*st, 0.7)
    assert st[1] == 1.0 and st[0] > 0.99
    st = _gate(*st, 0.5)
    assert st[1] == 1.0  # still holds on
    # confirmation: p must hold for 0.2 s (25 ticks) before the target opens
    st = (0.0, 0.0, 0.0, 0.0, 0.0)
    for k in range(24):
        st = _gate(*st, 0.9, confirm=0.2)
        assert st[1] == 0.0, k
    st = _gate(*st, 0.9, confirm=0.2)
    assert st[1] == 1.0
    # one tick outside the support is forgotten; two latch the contact until the force was off 0.6 s
    st = _gate(*st, 0.9, supported=False)
    st = _gate(*st, 0.9, supported=True)
    assert st[3] == 0.0 and st[1] == 1.0
    st = _gate(*_gate(*st, 0.9, supported=False), 0.9, supported=False)
    assert st[3] >= 2 * DT - 1e-12 and st[1] == 0.0
    st = _gate(*st, 0.9, supported=True, quiet=0.0)
    assert st[1] == 0.0  # back in the support: still rejected
    st = _gate(*st, 0.9, supported=True, quiet=0.61)
    assert st[3] == 0.0 and st[1] == 1.0  # re-armed by a rest
    with pytest.raises(ConfigError):
        LearnedDetector(GuidanceDetector(dt=DT, dim=3, **TANK), GuidanceClassifier(), p_on=0.3, p_off=0.5)


def _latched(unlatch):
    st = (1.0, 1.0, 1.0, 0.0, 0.0)
    for _ in range(2):                                   # two ticks outside the support: rejected
        st = _gate(*st, 0.9, supported=False, unlatch=unlatch)
    assert st[1] == 0.0 and st[3] >= 2 * DT - 1e-12
    return st


def test_a_rejected_contact_back_in_the_support_and_sure_for_unlatch_time_is_judged_again():
    """The hesitant person of seed 1 left the support for 0.1 s against the holding robot and never
    let go fully between bursts (1.6 N): without ``unlatch`` the gate stayed shut for the 7 s they
    pushed on. With it, ``unlatch`` seconds of sure, supported windows in a row re-arm the contact,
    and the confirmation starts from zero (fails with ``unlatch=0``)."""
    n, c = 25, 3 * DT                                    # unlatch 0.2 s = 25 ticks; confirm 3 ticks
    for unlatch, opens in ((0.0, False), (n * DT, True)):
        st = _latched(unlatch)
        for k in range(n - 1):
            st = _gate(*st, 0.9, confirm=c, unlatch=unlatch)
            assert st[1] == 0.0 and st[3] >= 2 * DT - 1e-12, k          # still rejected
        st = _gate(*st, 0.9, confirm=c, unlatch=unlatch)
        assert (st[3] == 0.0) == opens                   # the last sure tick re-arms ...
        assert st[1] == 0.0 and st[2] <= DT + 1e-12      # ... and the confirmation starts from zero
        st = _gate(*_gate(*st, 0.9, confirm=c, unlatch=unlatch), 0.9, confirm=c, unlatch=unlatch)
        assert (st[1] == 1.0) == opens                   # open after the confirmation
    # one doubtful or unsupported window restarts the count; the force off for rearm re-arms anyway
    for bad in ({"p": 0.5}, {"p": 0.9, "supported": False}):
        st = _latched(n * DT)
        for _ in range(n - 1):
            st = _gate(*st, 0.9, unlatch=n * DT)
        st = _gate(*st[:5], **{"supported": True, **bad}, unlatch=n * DT)
        assert st[3] == pytest.approx(2 * DT, abs=1e-12) and st[1] == 0.0
        st = _gate(*st, 0.9, unlatch=n * DT)
        assert st[3] > 2 * DT and st[1] == 0.0           # counting again from one tick
    st = _gate(*_latched(n * DT), 0.9, quiet=0.61, unlatch=n * DT)
    assert st[3] == 0.0 and st[1] == 1.0
    with pytest.raises(ConfigError, match="unlatch_time"):
        LearnedDetector(GuidanceDetector(dt=DT, dim=3, **TANK), GuidanceClassifier(), unlatch_time=-1.0)


def test_the_gate_closes_only_after_close_time_but_a_latch_closes_it_at_once():
    opened = (1.0, 1.0, 1.0, 0.0, 0.0)
    # close time 0 (the rule off): one doubtful tick closes the target
    assert _gate(*opened, 0.1)[1] == 0.0
    # close time 3 ticks: two doubtful ticks are ridden out, the third closes
    st = _gate(*opened, 0.1, close=3 * DT)
    st = _gate(*st, 0.1, close=3 * DT)
    assert st[1] == 1.0
    assert _gate(*_gate(*st, 0.9, close=3 * DT), 0.1, close=3 * DT)[1] == 1.0  # p recovered: reset
    assert _gate(*st, 0.1, close=3 * DT)[1] == 0.0
    # leaving the support latches and closes at once, whatever the close time
    st = _gate(*_gate(*opened, 0.9, supported=False, close=1.0), 0.9, supported=False, close=1.0)
    assert st[1] == 0.0


def _ticks_to_open(ps, leaky, confirm=0.2):
    st = (0.0, 0.0, 0.0, 0.0, 0.0)
    for k, p in enumerate(ps):
        st = _gate(*st, p, confirm=confirm, leaky=leaky)
        if st[1] == 1.0:
            return k + 1
    return None


def test_a_leaky_confirmation_costs_a_doubtful_window_instead_of_the_whole_count():
    # 0.2 s confirmation = 25 ticks; 20 sure ticks, 2 doubtful (p <= p_off), then sure again
    ps = [0.9] * 20 + [0.1] * 2 + [0.9] * 40
    assert _ticks_to_open(ps, leaky=False) == 22 + 25          # the count starts again
    assert _ticks_to_open(ps, leaky=True) == 22 + 7            # 20 - 2 = 18 kept: 7 more
    # between the thresholds the leaky count holds; the restarting one starts again
    ps = [0.9] * 20 + [0.5] * 5 + [0.9] * 40
    assert _ticks_to_open(ps, leaky=True) == 25 + 5
    assert _ticks_to_open(ps, leaky=False) == 25 + 25
    # it still needs as many sure ticks as doubtful ones plus the confirmation
    assert _ticks_to_open([0.9, 0.1] * 200, leaky=True) is None
    assert _ticks_to_open([0.9] * 24, leaky=True) is None
    # the count is the contact's: it is zero while the force is off (quiet > 0)
    st = (0.0, 0.0, 0.0, 0.0, 0.0)
    for _ in range(20):
        st = _gate(*st, 0.9, confirm=0.2, leaky=True)
    st = _gate(*st, 0.9, quiet=DT, confirm=0.2, leaky=True)
    assert st[2] == 0.0
    # the count is capped at the confirmation: a long sure stretch does not bank time for later
    st = (0.0, 0.0, 0.0, 0.0, 0.0)
    for _ in range(200):
        st = _gate(*st, 0.9, confirm=0.2, leaky=True)
    assert st[2] == pytest.approx(0.2)
    with pytest.raises(ConfigError, match="leaky_confirm"):
        LearnedDetector(GuidanceDetector(dt=DT, dim=3, **TANK), GuidanceClassifier(), leaky_confirm=1)


def _h_eff(clf, F, **gate):
    det = LearnedDetector(GuidanceDetector(dt=DT, dim=3, **TANK), clf, **gate)
    return np.array([det.step(f) for f in F])


def test_a_family_left_out_of_training_is_still_rejected(fitted, fitted_without_support):
    """Trained on pushes and 0.8-1.5 Hz wobble only, the detector rejects slow wobble it never saw:
    a 0.2 Hz one keeps rising for longer than any push did, and every swing of a 0.3 Hz one after
    the first reverses straight back; both leave the support of the pushes. Without the support
    test the same network lets them through; pushes pass either way."""
    rng = np.random.default_rng(9)
    slow = _wobble(T=2000, amp=10.0, hz=0.2) + rng.normal(0, 0.5, (2000, 3))
    mid = _wobble(T=2000, amp=8.0, hz=0.3) + rng.normal(0, 0.5, (2000, 3))
    push = _push(T=600, force=7.0) + rng.normal(0, 0.5, (600, 3))
    first_swing = int(1.0 / (2 * 0.3) / DT)  # the first half period of the 0.3 Hz wobble
    assert _h_eff(fitted[0], slow, confirm_time=0.2).max() < 0.5
    assert _h_eff(fitted[0], mid, confirm_time=0.2)[first_swing + 25 :].max() < 0.5
    assert _h_eff(fitted_without_support, slow, confirm_time=0.2).max() >= 0.5
    assert _h_eff(fitted_without_support, mid, confirm_time=0.2)[first_swing + 25 :].max() >= 0.5
    for clf in (fitted[0], fitted_without_support):
        assert _h_eff(clf, push, confirm_time=0.2).max() >= 0.5


def test_wrench_logs_in_three_formats(tmp_path):
    t = np.arange(100) * 0.01
    F = np.stack([np.sin(t), t, -t], axis=1)
    np.savez(tmp_path / "a.npz", t=t, wrench=np.concatenate([F, np.zeros_like(F)], axis=1))
    (tmp_path / "b.csv").write_text(
        "t,fx,fy,fz,tx\n" + "\n".join(f"{a},{b},{c},{d},0" for a, (b, c, d) in zip(t, F, strict=True))
    )
    for name in ("a.npz", "b.csv"):
        log = load_wrench_log(tmp_path / name)
        np.testing.assert_allclose(log.force, F) and np.testing.assert_allclose(log.t, t)
    assert load_wrench_log(tmp_path / "a.npz").resampled(0.02).shape == (50, 3)
    (tmp_path / "c.csv").write_text("time,x\n1,2\n")
    with pytest.raises(DataError, match="header"):
        load_wrench_log(tmp_path / "c.csv")
    np.savez(tmp_path / "d.npz", t=t[::-1], force=F)
    with pytest.raises(DataError, match="increasing"):
        load_wrench_log(tmp_path / "d.npz")


def test_tuning_from_logs_meets_the_delay_with_the_largest_margin():
    guidance = [_push(T=500, force=f) for f in (6.0, 10.0, 15.0)]
    disturbances = [_wobble(T=800, amp=2.0, hz=0.5), np.tile([1.5, 0.0, 0.0], (800, 1))]
    res = tune_from_logs(guidance, disturbances, DT, delay=1.0)
    assert res.met and res.worst_delay_s <= 1.0 and res.margin > 0.0
    assert res.predicted_delay_s is not None and res.candidates > 10
    fast = tune_from_logs(guidance, disturbances, DT, delay=0.5)
    assert fast.trigger <= res.trigger or not fast.met  # a shorter wanted delay: a smaller tank
    with pytest.raises(DataError):
        tune_from_logs([], [], DT, delay=1.0)


def test_tuning_with_a_classifier_chooses_tank_and_gate_together(fitted):
    noise = np.random.default_rng(1).normal(0, 0.5, (500, 3))
    guidance = [_push(T=500, force=f) + noise for f in (7.0, 12.0)]
    shove = _push(T=300, force=30.0) * (np.arange(300) < 140)[:, None]
    disturbances = [_wobble(T=800, amp=8.0, hz=1.0), shove]
    res = tune_from_logs(guidance, disturbances, DT, delay=1.5, classifier=fitted[0],
                         triggers=(0.25, 0.5, 1.0), dissipations=(1.0, 2.0), p_ons=(0.5, 0.7),
                         confirm_times=(0.0, 0.2))
    assert res.p_on in (0.5, 0.7) and res.confirm_time in (0.0, 0.2)
    assert res.gated_tank["trigger"] in (0.25, 0.5, 1.0)
    assert res.gated_met and max(res.gated_delays_s) <= 1.5
    assert len(res.gated_margins) == 2


def test_logs_round_trip_with_their_labels(tmp_path):
    from lfd_ds.experiments.detection import load_logs, save_logs

    tr = {"scenario": "s", "family": "people: weak", "seed": 3, "dt": DT,
          "force": _push(T=50).astype(np.float32), "velocity": np.zeros((50, 3), np.float32),
          "contact": np.arange(50) > 10}
    assert save_logs([tr], tmp_path) == {"guidance": 1, "disturbances": 0}
    (back,) = load_logs(tmp_path)
    assert back["family"] == "people: weak" and back["seed"] == 3 and back["dt"] == pytest.approx(DT)
    np.testing.assert_array_equal(back["contact"], tr["contact"])
    np.testing.assert_allclose(back["force"], tr["force"])
    with pytest.raises(DataError):
        load_logs(tmp_path / "empty")
    bad = tmp_path / "bad"
    bad.mkdir()
    np.savez(bad / "x.npz", t=np.arange(10) * DT, force=np.zeros((10, 3)), contact=np.zeros(10, bool),
             dt=np.array(float("nan")))
    with pytest.raises(DataError, match="period dt"):
        load_logs(bad)


def test_the_force_gate_is_trained_and_scored_on_force_scenarios_only():
    from lfd_ds.experiments.campaign import load_suite
    from lfd_ds.experiments.detection import HELD_OUT_FAMILIES, UNTRAINED_FAMILIES, force_scenarios

    suite = load_suite("default")
    kept = force_scenarios(suite)
    assert all(s.control.wrench == "force" for s in kept)
    dropped = {s.family for s in suite} - {s.family for s in kept}
    assert dropped and all(f.startswith("torque") for f in dropped)
    # the shipped classifier's training set: the force scenarios minus the held-out family
    # (the families newer than the shipped file are not trained on: the command still writes it)
    assert len([s for s in kept if s.family not in (*HELD_OUT_FAMILIES, *UNTRAINED_FAMILIES)]) == 48
    assert {s.family for s in kept} >= set(UNTRAINED_FAMILIES)


def test_training_from_simulation_and_from_its_logs_gives_one_classifier(tmp_path):
    """The fit depends on the order of its samples: both paths train in the canonical order."""
    from lfd_ds.experiments.detection import canonical_order, load_logs, save_logs

    rng = np.random.default_rng(5)
    traces = []
    for seed in (100, 101):
        for name, F, contact in (
            ("push", _push(T=300, force=rng.uniform(8, 18), start=60), np.arange(300) >= 60),
            ("wobble", _wobble(T=300, amp=rng.uniform(6, 10), hz=1.2), np.zeros(300, bool)),
        ):
            F = (F + rng.normal(0, 0.5, F.shape)).astype(np.float32)
            traces.append({"scenario": name, "family": name, "seed": seed, "dt": DT, "force": F,
                           "velocity": np.zeros_like(F), "contact": contact})
    order = [t["scenario"] + str(t["seed"]) for t in canonical_order(traces[::-1])]
    assert order == ["wobble100", "wobble101", "push100", "push101"]   # disturbances first

    def weights(trs):
        clf, _, _ = train_classifier(traces=trs, held_out=(), tank=TANK, hidden=4)
        return json.dumps(clf.to_dict()["layers"])

    save_logs(traces, tmp_path)
    assert weights(traces) == weights(traces[::-1]) == weights(load_logs(tmp_path))
    files = [train_classifier(traces=trs, held_out=(), tank=TANK, hidden=4)[0].save(tmp_path / f"{i}.json")
             for i, trs in enumerate((traces, load_logs(tmp_path)))]
    assert files[0].read_bytes() == files[1].read_bytes()      # the file itself, bit for bit


def test_the_shipped_classifier_is_what_training_writes_now():
    """Its record says what ``lfd-ds classifier train --out classifier`` runs with today: the force
    scenarios of the default suite but the held-out family, the training seeds, the gate's tank."""
    from lfd_ds.experiments.controllers import LEARNED_TANK, default_classifier_path
    from lfd_ds.experiments.detection import HELD_OUT_FAMILIES, TRAIN_SEEDS

    rec = load_classifier(default_classifier_path()).training_
    assert rec["tank"] == LEARNED_TANK
    assert "noise_augment" not in rec          # trained without the noisier sensor (measured, not shipped)
    assert rec["held_out_families"] == list(HELD_OUT_FAMILIES) and rec["seeds"] == list(TRAIN_SEEDS)
    assert rec["scenarios"] == 48 and rec["sessions"] == 96


def test_the_shipped_classifier_was_recorded_with_the_recording_controller():
    """The training sessions are driven by a pinned controller (``recording_controller``), and the
    shipped ``recorded_with.json`` says which: when ``proposed``'s task-fit gate changed, the
    unpinned sessions changed with it and ``classifier train`` wrote another file than the shipped
    one. A change to the recording controller must come with a retrained classifier."""
    from lfd_ds._io import to_jsonable
    from lfd_ds.experiments.controllers import controller_config, default_classifier_path
    from lfd_ds.experiments.detection import RECORDING_TASK_FIT, recording_controller, recording_record

    shipped = json.loads((default_classifier_path().parent / "recorded_with.json").read_text())
    assert shipped == json.loads(json.dumps(to_jsonable(recording_record())))
    cfg = recording_controller()
    assert cfg.name == "proposed" and cfg.detector_kind == "tank" and not cfg.probe
    assert dict(cfg.task_fit_params) == RECORDING_TASK_FIT
    # proposed's own gate has moved on since (docs/guards.md, "The task-fit gate's angle")
    assert dict(controller_config("proposed").task_fit_params) != RECORDING_TASK_FIT


def test_the_evaluation_scores_every_family_and_counts_the_untrained_ones_as_held_out():
    """``classifier eval``'s tables: the accuracy of every tick, per family and in all, with the
    families never trained on (the held-out one and ``UNTRAINED_FAMILIES``) scored apart."""
    from lfd_ds.experiments.detection import HELD_OUT_FAMILIES, UNTRAINED_FAMILIES, evaluate_classifier

    rng = np.random.default_rng(9)
    traces = []
    for fam, F, contact in (
        ("people: strong", _push(T=400, force=15.0, start=80), np.arange(400) >= 80),
        ("disturbance: shoves", np.zeros((400, 3)), np.zeros(400, bool)),
        (HELD_OUT_FAMILIES[0], _wobble(T=400, amp=8.0, hz=0.4), np.zeros(400, bool)),
        (UNTRAINED_FAMILIES[0], _push(T=400, force=5.0, start=80, ramp=0.01), np.zeros(400, bool)),
    ):
        traces.append({"scenario": fam, "family": fam, "seed": 200, "level": "", "dt": DT,
                       "force": (F + rng.normal(0, 0.3, F.shape)).astype(np.float32),
                       "velocity": np.zeros((400, 3), np.float32), "contact": contact})
    clf = GuidanceClassifier(hidden=4, random_state=0).fit(*_dataset())
    gate = {"p_on": 0.7, "p_off": 0.3, "rise_time": 0.1, "fall_time": 0.1, "confirm_time": 0.3,
            "rearm_time": 0.6, "latch_time": 0.1, "close_time": 0.0}
    ev = evaluate_classifier(clf, traces, tank=TANK, gate=gate, reference_tank=TANK, curve=False)
    fams = ev["per_family"]
    assert set(fams) == {t["family"] for t in traces} and ev["sessions"] == 4
    assert [f for f, v in fams.items() if v["held_out"]] == [HELD_OUT_FAMILIES[0], UNTRAINED_FAMILIES[0]]
    assert ev["held_out_families"] == [HELD_OUT_FAMILIES[0], UNTRAINED_FAMILIES[0]]
    for k, c in ev["confusion"].items():
        assert sum(c.values()) == 1600 and 0.0 <= ev["accuracy"][k] <= 1.0
    held = [fams[f] for f in ev["held_out_families"]]
    for k in ("learned", "classifier", "tank"):
        want = sum(f[f"{k}_correct"] for f in held) / sum(f["windows"] for f in held)
        assert ev["held_out_accuracy"][k] == pytest.approx(want, abs=1e-4)


def test_the_ticks_classify_agrees_with_predict_proba_and_rejects_nan():
    """``classify`` (the controller's per-tick path, on floats) gives ``predict_proba``'s p and
    ``in_support``'s verdict; a NaN feature is outside the support (it used to give p = 1: the
    NaN slipped past both comparisons and the logit's clip turned it into +50)."""
    from lfd_ds.experiments.controllers import default_classifier_path

    clf = load_classifier(default_classifier_path())
    rng = np.random.default_rng(7)
    mid = [0.0] * N_FEATURES
    for i, lo, hi in clf._bounds:
        lo2, hi2 = (lo if math.isfinite(lo) else hi - 2.0), (hi if math.isfinite(hi) else lo + 2.0)
        mid[i] = 0.5 * (lo2 + hi2) if math.isfinite(lo2) and math.isfinite(hi2) else 0.0
    inside = 0
    for k in range(400):
        v = np.array(mid) + rng.normal(0.0, 0.3 if k % 2 else 3.0, N_FEATURES) * np.abs(np.array(mid) + 1.0)
        if k % 10 == 0:
            v[rng.integers(N_FEATURES)] = np.nan
        p, supported = clf.classify(v.tolist())
        assert supported == bool(clf.in_support(v[None, :])[0])
        assert p == pytest.approx(clf.predict_proba(v[None, :])[0, 1], rel=1e-9, abs=1e-12)
        inside += supported
    assert 50 < inside < 400                 # both branches were exercised
    nan = list(mid)
    nan[clf._bounds[0][0]] = math.nan
    assert clf.classify(mid)[1] and clf.classify(nan) == (0.0, False)


@pytest.mark.parametrize("flag, want", [([], True), (["--bias-steps", "off"], False)])
def test_the_evaluation_records_its_sessions_with_the_deployed_bias_guard_unless_told(
    tmp_path, monkeypatch, flag, want
):
    """``classifier eval`` records its sessions as the guarded controllers run them, the bias
    estimate's offset-step rule on (an offset step at rest is absorbed before any detector sees
    it), and with ``--bias-steps off`` as the training sessions were recorded; the recorder is
    otherwise the training data's (:func:`recording_controller`)."""
    import argparse

    import lfd_ds.commands.classifier as cmd
    from lfd_ds.experiments.detection import recording_controller

    seen = {}

    class Stop(Exception):
        pass

    def fake(scenarios, seeds, models, *, jobs=None, controller=None):
        seen["controller"] = controller
        raise Stop

    monkeypatch.setattr(cmd, "generate_traces", fake)
    monkeypatch.setattr(cmd, "_models", lambda args: str(tmp_path))
    parser = argparse.ArgumentParser()
    cmd.add_arguments(parser)
    with pytest.raises(Stop):
        cmd.run(parser.parse_args(["eval", "--out", str(tmp_path), *flag]))
    assert seen["controller"] == recording_controller().replace(bias_steps=want)


def _trace(name, F, contact, seed, V=None):
    F = np.asarray(F, dtype=np.float32)
    return {"scenario": name, "family": name, "seed": seed, "dt": DT, "force": F,
            "velocity": np.zeros_like(F) if V is None else V.astype(np.float32), "contact": contact}


def test_noisier_adds_noise_to_every_second_trace_and_nothing_else():
    traces = [_trace(f"s{i}", _push(T=300), np.arange(300) >= 100, 100 + i) for i in range(4)]
    out = noisier(traces, (1.0, 3.0), random_state=0)
    assert [t["scenario"] for t in out] == [t["scenario"] for t in traces]
    for i, (a, b) in enumerate(zip(traces, out, strict=True)):
        assert b["contact"] is a["contact"] and b["velocity"] is a["velocity"]
        d = np.asarray(b["force"], float) - np.asarray(a["force"], float)
        if i % 2 == 0:
            assert b is a
        else:
            assert 0.8 < d.std() < 3.2 and b["force"].dtype == np.float32
    again = noisier(traces, (1.0, 3.0), random_state=0)
    assert all(np.array_equal(x["force"], y["force"]) for x, y in zip(out, again, strict=True))
    assert not np.array_equal(noisier(traces, (1.0, 3.0), random_state=1)[1]["force"], out[1]["force"])
    assert noisier(traces, None) == traces and noisier(traces, (0.0, 0.0)) == traces
    assert np.array_equal(traces[1]["force"], _push(T=300).astype(np.float32))   # the input is kept


@pytest.mark.parametrize("bad", [(2.0, 1.0), (-1.0, 1.0), (0.0, math.nan), (0.0, math.inf)])
def test_noisier_refuses_a_bad_range(bad):
    with pytest.raises(ConfigError, match="noise"):
        noisier([_trace("a", _push(T=50), np.ones(50, bool), 0)] * 2, bad)


def _yielding():
    """The robot's velocity while it yields to a hand from tick 150 on."""
    V = np.zeros((600, 3))
    V[150:, 0] = 0.1
    return V


def _hands_and_cables(noise=0.3):
    """Synthetic training traces: pushes the robot yields to, vibrations and 1.2 Hz wobbles, seen
    through ``noise`` N of sensor noise, four seeds."""
    rng = np.random.default_rng(3)
    traces = []
    t = np.arange(600) * DT
    for seed in (100, 101, 102, 103):
        for name, F, c in (
            ("push", _push(force=rng.uniform(8, 18)), np.arange(600) >= 100),
            ("vibration", np.stack([6 * np.sin(2 * np.pi * rng.uniform(6, 12) * t)] + [np.zeros(600)] * 2, 1),
             np.zeros(600, bool)),
            ("wobble", _wobble(amp=rng.uniform(6, 10), hz=1.2), np.zeros(600, bool)),
        ):
            F = F + rng.normal(0, noise, F.shape)
            traces.append(_trace(name, F, c, seed, _yielding() if name == "push" else np.zeros((600, 3))))
    return traces


def test_a_noisy_hand_stays_a_hand_once_trained_through_a_noisier_sensor():
    """Trained on clean pushes beside vibrations and wobbles, the classifier takes a push seen
    through 2.5 N of sensor noise for a disturbance on about half its windows; with every second
    training session seen through a noisier sensor it does not (fails with ``noise=None``)."""
    traces = _hands_and_cables()
    V = _yielding()
    noisy_push = _features(_push(force=12.0) + np.random.default_rng(9).normal(0, 2.5, (600, 3)), V)
    doubtful = {}
    for noise in (None, (1.0, 3.0)):
        clf, rep, _ = train_classifier(traces=traces, held_out=(), tank=TANK, hidden=4, noise=noise)
        doubtful[noise] = float(np.mean(clf.predict_proba(noisy_push)[150:, 1] < 0.7))
        assert ("noise_augment" in clf.training_) == (noise is not None)
    assert doubtful[None] > 0.3 and doubtful[(1.0, 3.0)] < 0.02, doubtful


@pytest.mark.parametrize("noise", [["3", "1"], ["1", "nan"], ["-1", "2"]])
def test_classifier_train_refuses_a_bad_noise_range_before_simulating(tmp_path, capsys, noise):
    assert main(["classifier", "train", "--out", str(tmp_path), "--noise", *noise]) == 1
    err = capsys.readouterr().err.strip()
    assert "noise: expected 0 <= low <= high (N)" in err and err.count("\n") == 0
    assert not (tmp_path / "guidance.json").exists()


def test_the_smooth_slew_of_a_hands_ramp_hardly_moves_with_the_sensor_noise():
    """``slew`` differences the raw samples, so its value on a hand's ramp is mostly the sensor's
    noise; ``slew_smooth`` differences the 50 ms low-passed force, and the ramp sets it."""
    from lfd_ds.interaction.features import FEATURE_NAMES

    raw, smooth = [], []
    for sigma in (0.1, 0.5, 2.0):   # tick 140: 0.07 s after the 0.25 s ramp, which the 0.2 s low-pass carries
        X = _features(_push(force=12.0) + np.random.default_rng(9).normal(0, sigma, (600, 3)))
        raw.append(X[140, FEATURE_NAMES.index("slew")])
        smooth.append(X[140, FEATURE_NAMES.index("slew_smooth")])
    assert max(raw) - min(raw) > 2.0 and max(smooth) - min(smooth) < 1.0, (raw, smooth)


def test_a_noise_robust_classifier_keeps_a_noisier_hand_a_hand():
    """Trained at 0.3 N of noise beside vibrations and wobbles, the classifier on the default
    features doubts a push seen through 1 N of noise on a quarter of its windows; on
    ``NOISE_ROBUST_FEATURES`` it hardly does (fails with the default features)."""
    from lfd_ds.interaction.classifier import NOISE_ROBUST_FEATURES

    traces = _hands_and_cables()
    V = _yielding()
    push = _features(_push(force=12.0) + np.random.default_rng(9).normal(0, 1.0, (600, 3)), V)
    doubtful = {}
    for name, feats in (("default", None), ("noise-robust", NOISE_ROBUST_FEATURES)):
        clf = train_classifier(traces=traces, held_out=(), tank=TANK, hidden=4, features=feats)[0]
        doubtful[name] = float(np.mean(clf.predict_proba(push)[150:, 1] < 0.7))
    assert clf.training_["features"] == list(NOISE_ROBUST_FEATURES)
    assert doubtful["default"] > 0.2 and doubtful["noise-robust"] < 0.05, doubtful


def test_a_file_written_before_newer_features_still_loads_and_other_lists_are_refused(fitted, tmp_path):
    import hashlib

    from lfd_ds.interaction.classifier import _canonical
    from lfd_ds.interaction.features import FEATURE_NAMES

    clf, X, y = fitted
    doc = clf.to_dict()

    def write(name, names, features=None):
        d = dict(doc, feature_names=names)
        if features is not None:
            d["hyperparameters"] = dict(d["hyperparameters"], features=list(features))
        d["sha256"] = hashlib.sha256(_canonical(d)).hexdigest()
        (tmp_path / name).write_text(json.dumps(d))
        return tmp_path / name

    old = load_classifier(write("old.json", list(FEATURE_NAMES[:18])))   # before the smooth slew
    np.testing.assert_allclose(old.predict_proba(X[:50]), clf.predict_proba(X[:50]), rtol=0, atol=1e-12)
    with pytest.raises(ModelFileError, match="first part"):
        load_classifier(write("order.json", list(reversed(FEATURE_NAMES))))
    with pytest.raises(ModelFileError, match="first part"):
        load_classifier(write("other.json", ["force_slow", "something else"]))
    uses_new = ("slew_smooth",) + tuple(clf._columns_names()[1:])
    with pytest.raises(ModelFileError, match="beyond"):
        load_classifier(write("beyond.json", list(FEATURE_NAMES[:18]), features=uses_new))


def test_feature_sets_by_name_and_by_list():
    from lfd_ds.experiments.detection import feature_set
    from lfd_ds.interaction.classifier import FORCE_SHAPE_FEATURES, NOISE_ROBUST_FEATURES

    assert feature_set("force-shape") == FORCE_SHAPE_FEATURES
    assert feature_set("noise-robust") == NOISE_ROBUST_FEATURES
    assert "slew" not in NOISE_ROBUST_FEATURES and len(NOISE_ROBUST_FEATURES) == len(FORCE_SHAPE_FEATURES)
    assert feature_set(" force_slow, slew_smooth ") == ("force_slow", "slew_smooth")
    for bad in ("", "nonsense", "force_slow,force_slow", "force_slow,,what"):
        with pytest.raises(ConfigError, match="features"):
            feature_set(bad)


def test_classifier_train_refuses_unknown_features_before_simulating(tmp_path, capsys):
    assert main(["classifier", "train", "--out", str(tmp_path), "--features", "slew,no_such"]) == 1
    err = capsys.readouterr().err.strip()
    assert "features: expected one of ['force-shape', 'noise-robust']" in err and err.count("\n") == 0
    assert not (tmp_path / "guidance.json").exists()


@pytest.mark.parametrize("kw", [{"features": ("slew", "no_such")}, {"noise": (2.0, 1.0)}])
def test_train_classifier_refuses_bad_arguments_before_simulating(monkeypatch, kw):
    import lfd_ds.experiments.detection as detection

    def simulate(*a, **k):
        raise AssertionError("simulated before the arguments were checked")

    monkeypatch.setattr(detection, "generate_traces", simulate)
    with pytest.raises(ConfigError, match="features|noise"):
        detection.train_classifier("default", "", **kw)


def test_a_file_lists_the_feature_names_up_to_the_last_one_it_uses(fitted, tmp_path):
    """So the default recipe writes the bytes it wrote before the noise-robust features were
    appended (fails if every file lists all of today's names)."""
    from lfd_ds.interaction.classifier import NOISE_ROBUST_FEATURES
    from lfd_ds.interaction.features import FEATURE_NAMES

    clf, X, y = fitted
    assert clf.to_dict()["feature_names"] == list(FEATURE_NAMES[: FEATURE_NAMES.index("rising_age") + 1])
    robust = GuidanceClassifier(hidden=0, features=NOISE_ROBUST_FEATURES).fit(X, y)
    assert robust.to_dict()["feature_names"] == list(FEATURE_NAMES)
    again = load_classifier(robust.save(tmp_path / "r.json"))
    np.testing.assert_allclose(again.predict_proba(X[:50]), robust.predict_proba(X[:50]), rtol=0, atol=1e-12)
