"""Task adaptation (Khoramshahi & Billard 2019): the law, its invariants, faults, rate independence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lfd_ds.ds.analytic import LinearDS
from lfd_ds.errors import ConfigError, DataError
from lfd_ds.interaction.adaptation import (
    TaskAdaptation,
    adaptation_step,
    raw_update,
    switch_margin,
    winner_take_all,
)

# -- helpers ------------------------------------------------------------------------------------


def polar(sign: float, omega: float = 10.0, k: float = 15.0, r0: float = 0.022):
    """Eq. 45 of Khoramshahi & Billard 2020, written independently of lfd_ds.ds.analytic."""
    def f(X):
        X = np.asarray(X, dtype=float)
        x, y = X[..., 0], X[..., 1]
        r = np.hypot(x, y)
        th = np.arctan2(y, x)
        rd, thd = -k * (r - r0), sign * omega
        return np.stack([rd * np.cos(th) - r * thd * np.sin(th), rd * np.sin(th) + r * thd * np.cos(th)], -1)
    return f


F1, F2 = polar(+1.0), polar(-1.0)


def linear(A):
    A = np.asarray(A, dtype=float)

    def f(X):
        return np.asarray(X, dtype=float) @ A.T
    f.dim = A.shape[0]
    return f


def reference_event(b, F, v, eps):
    """Literal transcription of the authors' per-event update (lasa-code-notes §2.2), numpy.

    Includes the -1000 null penalty as a penalty (not as an event) and the per-event gain eps.
    """
    b = np.asarray(b, float)
    F = np.asarray(F, float)
    v = np.asarray(v, float)
    xd = b @ F
    K = len(b)
    r = np.zeros(K)
    for i in range(1, K):
        r[i] = -np.sum((v - F[i]) ** 2) - 2 * F[i] @ (xd - b[i] * F[i])
    r[0] = -v @ v - max(0.0, max(2 * F[i] @ (xd - b[i] * F[i]) for i in range(1, K)))
    if b[0] < 0.2:
        r[0] -= 1000.0
    w = int(np.argmax(r))
    if b[w] == 1.0:
        d = np.zeros(K)
    else:
        u = max((i for i in range(K) if i != w), key=lambda i: (r[i], -i))
        r = r - (r[w] + r[u]) / 2
        active = (b != 0) | (r > 0)
        S = r[active].sum()
        d = r.copy()
        d[w] = r[w] - S
    nb = np.clip(b + eps * d, 0, 1)
    return nb / nb.sum()


def fig8_like(hz: float, gain: float = 40.0, share: float = 0.7, t_human: float = 0.3, T: float = 1.0,
              per_event_eps: float | None = None):
    """Kinematic Fig.-8-like scenario: the robot runs f2; from t_human a person makes the measured
    velocity x_r = x_d + share (f1 - x_d). Returns the first time b_f1 > 0.5 (s)."""
    dt = 1.0 / hz
    g = gain if per_event_eps is None else per_event_eps / dt
    ta = TaskAdaptation({"f1": F1, "f2": F2}, initial="f2", gain=g)
    x = np.array([0.022, 0.0])
    v = np.zeros(2)
    for k in range(int(round(T * hz))):
        t = (k + 1) * dt                     # time at the end of this update
        xd = ta.step(x, v, dt)
        c = share if t > t_human else 0.0
        v = xd + c * (F1(x) - xd)
        x = x + v * dt
        if ta.beliefs[1] > 0.5:
            return t
    return None


# -- construction -------------------------------------------------------------------------------


def test_task_forms_names_and_initial():
    a = TaskAdaptation({"ccw": F1, "cw": F2}, initial="cw")
    b = TaskAdaptation([("ccw", F1), ("cw", F2)], initial=2)
    c = TaskAdaptation([F1, F2], initial=[0.0, 0.0, 3.0])
    assert a.task_names == ("null", "ccw", "cw")
    assert c.task_names == ("null", "task1", "task2")
    for ta in (a, b, c):
        np.testing.assert_array_equal(ta.beliefs, [0.0, 0.0, 1.0])
        assert ta.winner == 2
    assert a.active_task == "cw"
    assert TaskAdaptation([F1]).active_task == "null"      # default start: the null DS (authors)


@pytest.mark.parametrize("kwargs, match", [
    ({"tasks": {}}, "at least one"),
    ({"tasks": {"null": F1}}, "unique"),
    ({"tasks": [("a", F1), ("a", F2)]}, "unique"),
    ({"tasks": {"a": 3.0}}, "not callable"),
    ({"tasks": {"a": F1}, "gain": 0.0}, "gain"),
    ({"tasks": {"a": F1}, "gain": float("nan")}, "gain"),
    ({"tasks": {"a": F1}, "initial": "b"}, "initial"),
    ({"tasks": {"a": F1}, "initial": 5}, "index"),
    ({"tasks": {"a": F1}, "initial": [1.0, -1.0]}, "non-negative"),
    ({"tasks": {"a": F1}, "initial": [1.0, 1.0, 1.0]}, "shape"),
    ({"tasks": {"a": F1}, "null_lockout": 2.0}, "null_lockout"),
    ({"tasks": {"a": linear(np.eye(2)), "b": linear(np.eye(3))}}, "dimension"),
])
def test_bad_configuration_is_a_config_error(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        TaskAdaptation(**kwargs)


def test_bad_call_is_a_data_error():
    ta = TaskAdaptation({"a": F1, "b": F2})
    with pytest.raises(DataError, match="dt"):
        ta.step([0.02, 0.0], [0.0, 0.0], 0.0)
    with pytest.raises(DataError, match="dt"):
        ta.step([0.02, 0.0], [0.0, 0.0], float("nan"))
    ta.step([0.02, 0.0], [0.0, 0.0], 0.01)
    with pytest.raises(DataError, match="shape"):
        ta.step([0.02, 0.0, 1.0], [0.0, 0.0], 0.01)
    bad = TaskAdaptation({"a": lambda X: np.zeros(3)})
    with pytest.raises(DataError, match="returned"):
        bad.step([0.0, 0.0], [0.0, 0.0], 0.01)


# -- the law ------------------------------------------------------------------------------------


def test_raw_update_matches_the_written_law():
    rng = np.random.default_rng(0)
    b = np.array([0.1, 0.3, 0.6])
    F = np.vstack([np.zeros(2), rng.normal(size=(2, 2))])
    v = rng.normal(size=2)
    xd = b @ F
    r = raw_update(b, F, v)
    for i in (1, 2):
        assert r[i] == pytest.approx(-np.sum((v - F[i]) ** 2) - 2 * F[i] @ (xd - b[i] * F[i]))
    cross = [2 * F[i] @ (xd - b[i] * F[i]) for i in (1, 2)]
    assert r[0] == pytest.approx(-v @ v - max(0.0, *cross))
    assert raw_update(b, F, v, null_margin=False)[0] == pytest.approx(-v @ v)


def test_winner_take_all_properties():
    b = np.array([0.0, 0.4, 0.6, 0.0])
    r = np.array([-3.0, 1.0, -0.5, -2.0])
    delta, w = winner_take_all(b, r)
    assert w == 1
    active = (b > 0) | (delta > 0)
    active[w] = True
    assert delta[active].sum() == pytest.approx(0.0, abs=1e-12)
    assert delta[w] > 0 and np.all(np.delete(delta, w) <= 0)
    # a pure belief in the winner: nothing moves (authors' code)
    d0, w0 = winner_take_all(np.array([0.0, 1.0, 0.0, 0.0]), r)
    assert w0 == 1 and np.all(d0 == 0)
    # ties go to the lowest index
    assert winner_take_all(b, np.array([0.0, 1.0, 1.0, 0.0]))[1] == 1


@settings(max_examples=150, deadline=None)
@given(st.integers(2, 4), st.integers(1, 3), st.integers(0, 10_000),
       st.sampled_from([0.01, 0.1, 1.0]), st.booleans())
def test_one_step_equals_the_authors_per_event_update(n_tasks, d, seed, eps, start_pure):
    """With a per-event gain (rate = eps) the step reproduces the code literally, including the
    -1000 null penalty, whose effect is saturated for these eps (1000 eps >= 1)."""
    rng = np.random.default_rng(seed)
    K = n_tasks + 1
    if start_pure:
        b = np.zeros(K)
        b[rng.integers(K)] = 1.0
    else:
        b = rng.dirichlet(np.ones(K) * 0.7)
        b[rng.random(K) < 0.3] = 0.0
        if b.sum() == 0:
            b[0] = 1.0
        b /= b.sum()
    F = np.vstack([np.zeros(d), rng.normal(scale=0.3, size=(n_tasks, d))])
    v = rng.normal(scale=0.3, size=d)
    out = adaptation_step(b, F, v, eps)
    assert out is not None
    np.testing.assert_allclose(out[0], reference_event(b, F, v, eps), atol=1e-12)


def test_switch_margin_is_the_raw_update_difference():
    rng = np.random.default_rng(3)
    for _ in range(20):
        fk, fm, v = rng.normal(size=(3, 3))
        r = raw_update([0.0, 0.0, 1.0], np.vstack([np.zeros(3), fk, fm]), v)
        assert switch_margin(v, fk, fm) == pytest.approx(r[1] - r[2])
    # opposite fields: the switch starts when the robot is slowed below half its speed
    f = np.array([0.22, 0.0])
    assert switch_margin(-0.49 * f, f, -f) > 0 > switch_margin(-0.51 * f, f, -f)


def test_perfect_tracking_never_switches():
    """Without a person, x_r = x_d: a pure belief is a fixed point (no drift, bit for bit)."""
    ta = TaskAdaptation({"f1": F1, "f2": F2}, initial="f2")
    x, v, dt = np.array([0.022, 0.0]), np.zeros(2), 1e-3
    for _ in range(2000):
        v = ta.step(x, v, dt)
        x = x + v * dt
    np.testing.assert_array_equal(ta.beliefs, [0.0, 0.0, 1.0])
    assert np.hypot(*x) == pytest.approx(0.022, rel=1e-2)     # and it tracks f2's cycle


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(2, 4), st.integers(2, 3), st.integers(0, 10_000))
def test_converges_from_null_to_the_task_that_matches_the_measured_velocity(n_tasks, d, seed):
    rng = np.random.default_rng(seed)
    As = [rng.normal(size=(d, d)) for _ in range(n_tasks)]
    x = rng.normal(size=d)
    F = np.array([A @ x for A in As])
    speeds = np.linalg.norm(F, axis=1)
    k = int(rng.integers(n_tasks))
    gaps = np.linalg.norm(F - F[k], axis=1)
    if speeds[k] < 0.05 or np.any(np.delete(gaps, k) < 0.2 * speeds[k]):
        return                                    # indistinguishable fields: nothing to assert
    ta = TaskAdaptation({f"t{i}": linear(A) for i, A in enumerate(As)}, gain=40.0 / speeds[k] ** 2)
    dt = 1e-2
    for _ in range(500):                          # 5 s, 200 natural time constants
        ta.step(x, F[k], dt)
    assert ta.winner == k + 1
    assert ta.beliefs[k + 1] > 0.999


def test_leaves_a_wrong_task_when_the_switch_condition_holds():
    rng = np.random.default_rng(11)
    done = 0
    for _ in range(200):
        A1, A2 = rng.normal(size=(2, 2, 2))
        x = rng.normal(size=2)
        f1, f2 = A1 @ x, A2 @ x
        if switch_margin(f1, f1, f2) <= 0.05 * (f1 @ f1 + f2 @ f2):
            continue
        ta = TaskAdaptation({"a": linear(A1), "b": linear(A2)}, initial="b",
                            gain=40.0 / max(f1 @ f1, f2 @ f2))
        for _ in range(600):
            ta.step(x, f1, 1e-2)
        assert ta.active_task == "a" and ta.beliefs[1] > 0.99
        done += 1
    assert done > 50


def test_null_lockout_keeps_the_task_after_release():
    """Once the null belief drops below 0.2 it jumps to 0 and stays there (authors' code); with
    the lock-out off, a robot held still drifts back to the null DS."""
    f = linear(np.array([[0.0, -1.0], [1.0, 0.0]]))
    x = np.array([0.2, 0.0])
    fx = f(x)
    for lockout, expect in ((0.2, "task1"), (None, "null")):
        ta = TaskAdaptation([f], gain=200.0, null_lockout=lockout)
        b0_prev, lingered = 1.0, False
        for _ in range(300):
            ta.step(x, fx, 1e-2)
            b0 = ta.beliefs[0]
            if lockout is not None and 0.0 < b0 < 0.2 and b0_prev < 0.2:
                lingered = True        # below the lock-out for a second step: must not happen
            b0_prev = b0
        assert ta.active_task == "task1"
        assert not lingered
        for _ in range(1000):                   # the person holds the robot still for 10 s
            ta.step(x, np.zeros(2), 1e-2)
        assert ta.active_task == expect


# -- rate independence --------------------------------------------------------------------------


def test_switch_time_does_not_depend_on_the_control_rate():
    """Same scenario at 125 Hz, 250 Hz and 1 kHz. Tolerance 12 ms = 1.5 periods at 125 Hz: the
    switch is detected at a sample (one period of quantisation) plus the O(dt) Euler error."""
    times = {hz: fig8_like(hz) for hz in (125, 250, 1000)}
    assert all(t is not None for t in times.values()), times
    assert 0.35 < times[1000] < 0.7
    spread = max(times.values()) - min(times.values())
    assert spread <= 0.012, times
    # The authors' per-event gain (no dt) fails the same check: that is what the dt buys.
    eps = 40.0 / 250.0                                # equal to gain 40 at 250 Hz
    per_event = {hz: fig8_like(hz, per_event_eps=eps) for hz in (125, 1000)}
    t125, t1000 = per_event[125], per_event[1000]
    assert t1000 is not None and (t125 is None or abs(t125 - t1000) > 0.05), per_event


# -- invariants and faults ----------------------------------------------------------------------

finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
anything = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e300, -1e300]))


def _random_tasks(seed: int, n_tasks: int, d: int):
    rng = np.random.default_rng(seed)
    return {f"t{i}": linear(rng.normal(size=(d, d))) for i in range(n_tasks)}, rng


@settings(max_examples=120, deadline=None)
@given(st.integers(1, 4), st.integers(1, 3), st.integers(0, 10_000),
       st.lists(st.tuples(st.lists(finite, min_size=3, max_size=3), st.lists(finite, min_size=3, max_size=3),
                          st.floats(1e-5, 1.0)), min_size=1, max_size=15),
       st.floats(1e-3, 1e5), st.sampled_from([0.2, None]))
def test_beliefs_stay_a_distribution_under_arbitrary_finite_inputs(n_tasks, d, seed, samples, gain, lockout):
    tasks, rng = _random_tasks(seed, n_tasks, d)
    b0 = rng.dirichlet(np.ones(n_tasks + 1))
    ta = TaskAdaptation(tasks, gain=gain, initial=b0, null_lockout=lockout)
    for x, v, dt in samples:
        out = ta.step(np.array(x[:d]), np.array(v[:d]), dt)
        b = ta.beliefs
        assert np.all(np.isfinite(out)) and out.shape == (d,)
        assert np.all((b >= 0.0) & (b <= 1.0))
        assert math.isclose(b.sum(), 1.0, rel_tol=0, abs_tol=1e-12)


@settings(max_examples=120, deadline=None)
@given(st.integers(1, 3), st.integers(1, 3), st.integers(0, 10_000),
       st.lists(st.tuples(st.lists(anything, min_size=3, max_size=3),
                          st.lists(anything, min_size=3, max_size=3)), min_size=1, max_size=10))
def test_non_finite_or_absurd_inputs_never_give_a_non_finite_output(n_tasks, d, seed, samples):
    tasks, rng = _random_tasks(seed, n_tasks, d)
    ta = TaskAdaptation(tasks, initial=rng.dirichlet(np.ones(n_tasks + 1)))
    for x, v in samples:
        x, v = np.array(x[:d]), np.array(v[:d])
        before, faults = ta.beliefs, ta.n_faults
        out = ta.step(x, v, 0.004)
        b = ta.beliefs
        assert np.all(np.isfinite(out))
        assert np.all((b >= 0.0) & (b <= 1.0)) and math.isclose(b.sum(), 1.0, abs_tol=1e-12)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(v))):
            np.testing.assert_array_equal(b, before)          # previous beliefs kept
            assert ta.n_faults == faults + 1                  # and the fault counted


def test_each_fault_is_handled_as_documented():
    calls = {"n": 0}

    def flaky(X):
        calls["n"] += 1
        return np.full(2, np.nan) if calls["n"] == 3 else F2(X)

    ta = TaskAdaptation({"f1": F1, "f2": flaky}, initial=[0.0, 0.5, 0.5])
    x, v = np.array([0.022, 0.0]), np.array([0.0, -0.2])
    good = ta.step(x, v, 0.004)                                         # call 1
    b = ta.beliefs
    held = ta.step(np.array([np.nan, 0.0]), v, 0.004)                   # position fault: no call
    np.testing.assert_array_equal(ta.beliefs, b)
    np.testing.assert_allclose(held, b @ ta.task_velocities)
    assert ta.n_faults == 1 and "position" in ta.last_fault
    ta.step(x, np.array([np.inf, 0.0]), 0.004)                          # call 2: velocity fault
    np.testing.assert_array_equal(ta.beliefs, b)
    assert ta.n_faults == 2 and "measured velocity" in ta.last_fault
    out = ta.step(x, v, 0.004)                                          # call 3: task NaN -> zero
    np.testing.assert_array_equal(ta.beliefs, b)
    np.testing.assert_array_equal(ta.task_velocities[2], [0.0, 0.0])
    np.testing.assert_allclose(out, b[1] * F1(x))
    assert ta.n_faults == 3 and "'f2'" in ta.last_fault
    assert np.all(np.isfinite(good))
    ta.reset()
    assert ta.n_faults == 0 and ta.last_fault is None


def test_run_replays_and_reports_switch_time():
    dt = 0.004
    t = np.arange(0.0, 1.0, dt)
    th = 10.0 * t
    X = 0.022 * np.stack([np.cos(th), np.sin(th)], 1)
    V = F1(X)                                    # the data go counter-clockwise: f1
    ta = TaskAdaptation({"f1": F1, "f2": F2}, initial="f2")
    trace = ta.run(X, V, dt)
    assert trace.beliefs.shape == (t.size, 3) and trace.desired_velocity.shape == X.shape
    ts = trace.switch_time("f1")
    assert ts is not None and ts < 0.3
    assert trace.winner[-1] == 1 and trace.task_names[1] == "f1"
    np.testing.assert_allclose(trace.beliefs.sum(1), 1.0, atol=1e-12)
    with pytest.raises(DataError):
        ta.run(X, V[:-1], dt)


def test_step_uses_the_plain_python_fast_path():
    """Not a timing assertion: the step runs without numpy arrays per task when the DS
    offers ``at_point`` (the analytic DS do), so check that path is the one taken."""
    class Counting:
        dim = 2

        def __init__(self, f):
            self.f, self.fast_calls = f, 0

        def __call__(self, X):
            raise AssertionError("the vectorised path should not be used")

        def at_point(self, x):
            self.fast_calls += 1
            return self.f(np.array(x)).tolist()

    a, b = Counting(F1), Counting(F2)
    ta = TaskAdaptation({"a": a, "b": b})
    ta.step([0.022, 0.0], [0.0, 0.1], 0.001)
    assert a.fast_calls == 1 and b.fast_calls == 1


# -- the direction law ---------------------------------------------------------------------------


def _unit(deg: float, speed: float = 1.0) -> np.ndarray:
    a = math.radians(deg)
    return speed * np.array([math.cos(a), math.sin(a)])


def test_direction_law_matches_its_formula_and_ignores_speeds():
    from lfd_ds.interaction.adaptation_law import DIRECTION_FULL_SPEED, DIRECTION_MIN_SPEED, DIRECTION_SPEED

    rng = np.random.default_rng(3)
    b = np.array([0.2, 0.5, 0.3])
    lo, hi = DIRECTION_MIN_SPEED, DIRECTION_FULL_SPEED
    for _ in range(50):
        F = np.vstack([np.zeros(2), rng.normal(0.0, 0.3, size=(2, 2))])
        v = rng.normal(0.0, 0.3, size=2)
        speed = np.linalg.norm(v)
        w = DIRECTION_SPEED ** 2 * (min(1.0, ((speed - lo) / (hi - lo)) ** 2) if speed >= lo else 0.0)
        r = raw_update(b, F, v, law="direction")
        for i in (1, 2):
            want = -w * np.sum((v / speed - F[i] / np.linalg.norm(F[i])) ** 2)
            assert r[i] == pytest.approx(want, rel=1e-9, abs=1e-15)
        assert r[0] == pytest.approx(-w)                       # the null DS: 60 degrees off anything
        if speed > hi:
            # neither the person's speed nor the fields' speeds matter, only directions
            scaled = raw_update(b, F * [[1.0], [0.2], [3.0]], v * 3.0, law="direction")
            np.testing.assert_allclose(scaled, r, rtol=1e-9, atol=1e-15)
    # at rest, and below the least speed, nothing moves; above it the updates grow as a square
    F = np.vstack([np.zeros(2), _unit(0, 0.2), _unit(40, 0.2)])
    assert np.all(raw_update(b, F, [0.0, 0.0], law="direction") == 0.0)
    assert np.all(raw_update(b, F, _unit(10, 0.9 * lo), law="direction") == 0.0)
    half = raw_update(b, F, _unit(10, lo + 0.5 * (hi - lo)), law="direction")
    full = raw_update(b, F, _unit(10, 2.0 * hi), law="direction")
    np.testing.assert_allclose(half, 0.25 * full, rtol=1e-12)


def test_direction_law_overflow_is_a_fault_not_a_direction():
    F = np.vstack([np.zeros(2), _unit(0, 0.2), _unit(40, 0.2)])
    assert np.all(np.isnan(raw_update([0.0, 1.0, 0.0], F, [1e200, 1e200], law="direction")))
    ta = TaskAdaptation({"a": linear_field(_unit(0, 0.2)), "b": linear_field(_unit(40, 0.2))},
                        initial="a", gain=100.0, law="direction")
    ta.step([0.0, 0.0], [1e200, 1e200], 0.001)
    assert ta.n_faults == 1 and ta.beliefs[1] == 1.0


def test_direction_law_gives_the_null_ds_a_motion_no_task_explains():
    F = np.vstack([np.zeros(2), _unit(0, 0.2), _unit(180, 0.2)])
    b = np.array([0.0, 1.0, 0.0])
    assert int(np.argmax(raw_update(b, F, _unit(59, 0.1), law="direction"))) == 1
    assert int(np.argmax(raw_update(b, F, _unit(61, 0.1), law="direction"))) == 0
    assert int(np.argmax(raw_update(b, F, _unit(150, 0.1), law="direction"))) == 2


def _switch_time(law: str, gain: float, angle: float, person_speed: float, task_speed: float = 0.25,
                 dt: float = 0.001, horizon: float = 5.0) -> float | None:
    tasks = {"a": linear_field(_unit(0, task_speed)), "b": linear_field(_unit(angle, task_speed))}
    ta = TaskAdaptation(tasks, initial="a", gain=gain, law=law)
    v = _unit(angle, person_speed)
    for k in range(int(horizon / dt)):
        ta.step([0.0, 0.0], v, dt)
        if ta.beliefs[2] > 0.5:
            return (k + 1) * dt
    return None


def linear_field(velocity):
    """A constant field (the task's velocity where the robot is)."""
    velocity = np.asarray(velocity, dtype=float)

    def f(X):
        return np.broadcast_to(velocity, np.shape(X)).copy()
    return f


@pytest.mark.parametrize("angle", [30.0, 45.0])
def test_direction_law_switches_to_a_similar_task_sooner_than_the_matching_law(angle):
    """A committed robot moved along a task ``angle`` degrees away at 0.1 m/s, below the fields'
    0.25 m/s (an ordinary guiding speed): the authors' law never switches, the matching law does,
    and the direction law sooner, at the proposed controller's gain."""
    assert _switch_time("authors", 40.0, angle, 0.1) is None
    matching = _switch_time("matching", 100.0, angle, 0.1)
    direction = _switch_time("direction", 100.0, angle, 0.1)
    assert matching is not None and direction is not None
    assert direction < 0.75 * matching, (direction, matching)
    # and it does not depend on how fast the person moves the robot (above the fade-out speed)
    assert _switch_time("direction", 100.0, angle, 0.2) == pytest.approx(direction, abs=2e-3)


def test_attractors_are_aligned_with_the_beliefs():
    ad = TaskAdaptation({"a": LinearDS(-np.eye(2), attractor=[1.0, 2.0]), "b": lambda x: -np.asarray(x)})
    null, a, b = ad.attractors
    assert null is None and b is None
    np.testing.assert_array_equal(a, [1.0, 2.0])
