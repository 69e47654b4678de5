"""The scripted teleoperator: a simulated person driving the UR5 with a 6-D mouse.

For each demonstration the operator draws (seeded by ``(seed, index)``) a start in the task's
start region, zero to a few via-points off the straight line, a peak speed and a tremor, plans
a minimum-jerk motion through the via-points to the attractor (Flash & Hogan 1985), and drives
the robot with velocity commands through :meth:`UR5Sim.step`: the plan's velocity, a slow visual
correction toward the plan, and band-limited hand tremor. At the end it homes onto the
attractor and lets go (the mouse's dead-band: exactly zero command), so every demonstration ends
at rest on the attractor. What is recorded is what the simulated robot did, at the control rate.

References
----------
T. Flash and N. Hogan, "The coordination of arm movements: an experimentally confirmed
mathematical model", J. Neuroscience 5(7), 1688-1703, 1985 (minimum-jerk motion; with via-points
the optimum is a quintic spline continuous up to the 4th derivative).
R. J. Elble and W. C. Koller, "Tremor", Johns Hopkins University Press, 1990 (physiological
tremor of the hand: 8-12 Hz, well below a millimetre).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lfd_ds.data.demos import Demonstration
from lfd_ds.data.tasks import Task
from lfd_ds.errors import ConfigError

__all__ = [
    "MinimumJerkSpline",
    "TeleopPlan",
    "demo_rng",
    "plan_demo",
    "band_limited_noise",
    "drive",
    "record_demo",
    "OPERATOR_GAIN",
    "HOMING_GAIN",
]

#: Gain of the operator's visual correction toward the planned path (1/s).
OPERATOR_GAIN = 2.0
#: Gain (1/s), speed limit (m/s), tolerance (m) and time limit (s) of the final homing.
HOMING_GAIN = 4.0
HOMING_SPEED = 0.05
HOMING_TOLERANCE = 2e-4
HOMING_TIMEOUT = 2.0
#: Margin (m) kept between the planned path and the workspace box.
WORKSPACE_MARGIN = 0.01
#: Tremor fade-in at the start and fade-out before the end of the motion (s).
TREMOR_RAMP = 0.25


class MinimumJerkSpline:
    """Minimum-jerk path through points at given times, at rest at both ends.

    The minimiser of the integrated squared jerk through the points is a quintic per segment,
    continuous up to the 4th derivative at the via-points, with zero velocity and acceleration
    at the ends (Flash & Hogan 1985). One linear system gives all coefficients.

    Parameters
    ----------
    points : array-like, shape (N + 2, d)
        Start, via-points, end.
    times : array-like, shape (N + 2,)
        Strictly increasing times (s) of the points.
    """

    def __init__(self, points, times):
        P = np.asarray(points, dtype=float)
        t = np.asarray(times, dtype=float)
        if P.ndim != 2 or len(P) < 2 or t.shape != (len(P),) or np.any(np.diff(t) <= 0):
            raise ConfigError(f"minimum-jerk spline: expected (N+2, d) points and N+2 increasing times, "
                              f"found points {P.shape} and times {t.shape}")
        n_seg = len(P) - 1
        h = np.diff(t)
        A = np.zeros((6 * n_seg, 6 * n_seg))
        b = np.zeros((6 * n_seg, P.shape[1]))

        def deriv_row(s, d):  # coefficients of the d-th derivative of sum c_i s^i at s
            row = np.zeros(6)
            for i in range(d, 6):
                row[i] = math.factorial(i) / math.factorial(i - d) * s ** (i - d)
            return row

        r = 0
        for d in range(3):  # start: position, velocity, acceleration
            A[r, 0:6] = deriv_row(0.0, d)
            b[r] = P[0] if d == 0 else 0.0
            r += 1
        last = 6 * (n_seg - 1)
        for d in range(3):  # end
            A[r, last:last + 6] = deriv_row(h[-1], d)
            b[r] = P[-1] if d == 0 else 0.0
            r += 1
        for j in range(1, n_seg):  # via-point j joins segments j-1 and j
            c0, c1 = 6 * (j - 1), 6 * j
            A[r, c0:c0 + 6] = deriv_row(h[j - 1], 0)
            b[r] = P[j]
            r += 1
            A[r, c1:c1 + 6] = deriv_row(0.0, 0)
            b[r] = P[j]
            r += 1
            for d in range(1, 5):
                A[r, c0:c0 + 6] = deriv_row(h[j - 1], d)
                A[r, c1:c1 + 6] = -deriv_row(0.0, d)
                r += 1
        self.coefficients = np.linalg.solve(A, b).reshape(n_seg, 6, -1)
        self.times = t
        self.points = P

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])

    def evaluate(self, t, derivative: int = 0) -> np.ndarray:
        """Position (``derivative=0``), velocity (1), ... at times ``t`` (M,); shape (M, d).

        Times outside the spline's span are clamped (rest before and after)."""
        tt = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), self.times[0], self.times[-1])
        seg = np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, len(self.coefficients) - 1)
        s = tt - self.times[seg]
        out = np.zeros((len(tt), self.coefficients.shape[2]))
        for i in range(derivative, 6):
            k = math.factorial(i) / math.factorial(i - derivative)
            out += (k * s ** (i - derivative))[:, None] * self.coefficients[seg, i, :]
        return out


def demo_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of demonstration ``index`` of a recording seeded with ``seed``.

    Independent of how many demonstrations are recorded, so recording 25 then 30 gives the
    same first 25.
    """
    return np.random.default_rng([int(seed), int(index)])


def band_limited_noise(n: int, dt: float, band: tuple[float, float], rms: float,
                       rng: np.random.Generator, dim: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Gaussian noise with its spectrum confined to ``band``, and its exact derivative.

    Parameters
    ----------
    n : int
        Number of samples.
    dt : float
        Sample period (s).
    band : (float, float)
        Pass band (Hz), below the Nyquist frequency.
    rms : float
        RMS value per axis of the output.

    Returns
    -------
    x, x_dot : ndarray, shape (n, dim)
        The signal and its time derivative (per second).
    """
    m = max(n, int(round(4.0 / dt)))  # at least 4 s of spectrum so the band holds several bins
    white = rng.standard_normal((m, dim))
    spec = np.fft.rfft(white, axis=0)
    freqs = np.fft.rfftfreq(m, dt)
    spec[(freqs < band[0]) | (freqs > band[1])] = 0.0
    x = np.fft.irfft(spec, m, axis=0)[:n]
    x_dot = np.fft.irfft(spec * (2j * np.pi * freqs)[:, None], m, axis=0)[:n]
    scale = rms / np.maximum(np.sqrt(np.mean(x ** 2, axis=0)), 1e-300) if rms > 0 else np.zeros(dim)
    return x * scale, x_dot * scale


@dataclass(frozen=True, eq=False)
class TeleopPlan:
    """One demonstration's script, drawn by :func:`plan_demo`.

    Attributes
    ----------
    start, goal : ndarray, shape (3,)
        Start and attractor (m).
    via_points : ndarray, shape (N, 3)
    path : MinimumJerkSpline
        The planned motion, from time 0 to ``duration``.
    peak_speed : float
        m/s.
    tremor_rms : float
        m.
    tremor_seed : int
    """

    start: np.ndarray
    goal: np.ndarray
    via_points: np.ndarray
    path: MinimumJerkSpline
    peak_speed: float
    tremor_rms: float
    tremor_seed: int
    sensor_seed: int

    @property
    def duration(self) -> float:
        return self.path.duration

    def info(self) -> dict:
        """JSON-ready summary (for the recording's metadata)."""
        return {"start": self.start.round(6).tolist(), "via_points": self.via_points.round(6).tolist(),
                "peak_speed": round(self.peak_speed, 6), "duration": round(self.duration, 6),
                "tremor_rms": round(self.tremor_rms, 8)}


def _inside(P: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    return bool(np.all(P >= lo) and np.all(P <= hi))


def plan_demo(task: Task, rng: np.random.Generator) -> TeleopPlan:
    """Draw one demonstration's start, via-points, speed and tremor, and plan its motion.

    Raises
    ------
    ConfigError
        If no start at ``min_distance`` from the attractor is found in the start region.
    """
    spec = task.teleop
    goal = task.attractor.copy()
    lo, hi = task.start_region
    for _ in range(1000):
        start = rng.uniform(lo, hi)
        if np.linalg.norm(start - goal) >= spec.min_distance:
            break
    else:  # pragma: no cover - the task loader checks that such starts exist
        raise ConfigError(f"task {task.name!r}: no start found at least {spec.min_distance} m from "
                          f"the attractor")
    n_via = int(rng.integers(spec.via_points[0], spec.via_points[1] + 1))
    peak = float(rng.uniform(*spec.peak_speed))
    tremor_rms = float(rng.uniform(*spec.tremor_amplitude))
    tremor_seed = int(rng.integers(2 ** 31))
    sensor_seed = int(rng.integers(2 ** 31))
    ws_lo = task.workspace_low + WORKSPACE_MARGIN
    ws_hi = task.workspace_high - WORKSPACE_MARGIN
    d = goal - start
    for attempt in range(20):
        k = n_via if attempt < 19 else 0  # give up on via-points rather than leave the box
        fractions = np.sort(rng.uniform(*spec.via_fraction, size=k))
        via = []
        for f in fractions:
            n = rng.standard_normal(3)
            n -= (n @ d) / (d @ d) * d
            n /= np.linalg.norm(n)
            via.append(start + f * d + rng.uniform(*spec.via_offset) * n)
        via = np.array(via).reshape(-1, 3)
        points = np.vstack([start, via, goal])
        chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
        unit = MinimumJerkSpline(points, chord / chord[-1])
        grid = np.linspace(0.0, 1.0, 801)
        if not _inside(unit.evaluate(grid), ws_lo, ws_hi):
            continue
        v_unit = float(np.max(np.linalg.norm(unit.evaluate(grid, 1), axis=1)))
        duration = max(v_unit / peak, 1.0)
        path = MinimumJerkSpline(points, chord / chord[-1] * duration)
        return TeleopPlan(start=start, goal=goal, via_points=via, path=path, peak_speed=peak,
                          tremor_rms=tremor_rms, tremor_seed=tremor_seed, sensor_seed=sensor_seed)
    raise ConfigError(  # pragma: no cover
        f"task {task.name!r}: could not plan a path inside the workspace from {start.round(3).tolist()}")


def _envelope(t: np.ndarray, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """Smooth 0 -> 1 -> 0 weight of the tremor (fade in after the start, out before t_end)."""
    def smooth(u):  # C1 ramp and its derivative, u in [0, 1]
        u = np.clip(u, 0.0, 1.0)
        return 3 * u ** 2 - 2 * u ** 3, 6 * u - 6 * u ** 2
    a, da = smooth(t / TREMOR_RAMP)
    b, db = smooth((t_end - t) / TREMOR_RAMP)
    return a * b, (da * b - a * db) / TREMOR_RAMP


def drive(sim, task: Task, plan: TeleopPlan, on_tick=None) -> Demonstration:
    """Run a plan on the simulated robot and return what the robot did.

    Parameters
    ----------
    sim : UR5Sim
        Reset here to the plan's start (tool in the task's orientation).
    task : Task
    plan : TeleopPlan
    on_tick : callable, optional
        Called with each :class:`~lfd_ds.robots.ur5.Observation` (e.g. to draw a GUI marker).

    Returns
    -------
    Demonstration
        Times, TCP positions, velocities, orientations and measured wrenches at the control
        rate, with the joint positions as the extra ``joint_positions``.
    """
    T = sim.dt
    obs = sim.reset(position=plan.start, orientation=task.orientation, seed=plan.sensor_seed)
    log = [obs]
    n_motion = int(math.ceil(plan.duration / T))
    n_total = n_motion + int(math.ceil((HOMING_TIMEOUT + task.teleop.rest) / T)) + 2
    tremor, _ = band_limited_noise(n_total, T, task.teleop.tremor_band, plan.tremor_rms,
                                            np.random.default_rng(plan.tremor_seed))
    times = np.arange(n_motion + 1) * T
    x_plan = plan.path.evaluate(times)
    env, denv = _envelope(times, plan.duration)
    target = x_plan + env[:, None] * tremor[: n_motion + 1]        # where the hand means the tool to be
    for k in range(n_motion):
        # the hand's velocity over this period, plus a slow visual correction toward the intent
        v = (target[k + 1] - target[k]) / T + OPERATOR_GAIN * (target[k] - obs.ee_position)
        obs = sim.step(v)
        log.append(obs)
        if on_tick is not None:
            on_tick(obs)
    # home onto the attractor, then let go of the mouse (exactly zero command) and rest
    for _ in range(int(math.ceil(HOMING_TIMEOUT / T))):
        err = plan.goal - obs.ee_position
        if np.linalg.norm(err) < HOMING_TOLERANCE:
            break
        v = HOMING_GAIN * err
        speed = float(np.linalg.norm(v))
        obs = sim.step(v if speed <= HOMING_SPEED else v * (HOMING_SPEED / speed))
        log.append(obs)
        if on_tick is not None:
            on_tick(obs)
    for _ in range(int(math.ceil(task.teleop.rest / T))):
        obs = sim.step([0.0, 0.0, 0.0])
        log.append(obs)
        if on_tick is not None:
            on_tick(obs)
    return Demonstration(
        times=np.array([o.time for o in log]),
        positions=np.array([o.ee_position for o in log]),
        velocities=np.array([o.ee_velocity for o in log]),
        orientations=np.array([o.ee_orientation for o in log]),
        wrenches=np.array([o.wrench for o in log]),
        extras={"joint_positions": np.array([o.joint_positions for o in log])},
    )


def record_demo(sim, task: Task, seed: int, index: int, on_tick=None) -> tuple[Demonstration, dict]:
    """Plan and drive demonstration ``index`` of a recording seeded with ``seed``.

    Returns
    -------
    demo : Demonstration
    info : dict
        The plan's summary (start, via-points, peak speed, duration, tremor).
    """
    plan = plan_demo(task, demo_rng(seed, index))
    demo = drive(sim, task, plan, on_tick=on_tick)
    return demo, {"index": int(index), **plan.info()}
