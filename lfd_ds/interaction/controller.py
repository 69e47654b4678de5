"""Motion-compliance control: a DS task, the guidance detector and the gated admittance composed
into one desired velocity (Khoramshahi & Billard 2020, Fig. 2, eqs. 1, 12 and 39)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError
from lfd_ds.interaction._tank import clamp_norm
from lfd_ds.interaction.bias import BiasEstimator
from lfd_ds.interaction.limits import CommandLimits, limit_command
from lfd_ds.interaction.wrench_filter import SpikeFilter

__all__ = ["MotionComplianceController", "COMPOSITIONS"]

COMPOSITIONS = ("additive", "scaled")


def _list(name: str, value, dim: int) -> list[float]:
    """A (dim,) input as a list of floats (NaN allowed); wrong shapes raise DataError."""
    if isinstance(value, np.ndarray):
        if value.shape == (dim,):
            return value.tolist()
        if value.ndim == 0 and dim == 1:
            return [float(value)]
        raise DataError(f"{name}: expected shape ({dim},), found {value.shape}")
    if dim == 1 and isinstance(value, (int, float)) and not isinstance(value, bool):
        return [float(value)]
    try:
        out = [float(a) for a in value]
    except (TypeError, ValueError):
        raise DataError(f"{name}: expected {dim} numbers, found {value!r}") from None
    if len(out) != dim:
        raise DataError(f"{name}: expected shape ({dim},), found {len(out)} values")
    return out


def _finite(v: list[float]) -> bool:
    for a in v:
        if not math.isfinite(a):
            return False
    return True


class MotionComplianceController:
    """Desired velocity from a DS task, human-guidance detection and a gated admittance.

    One call of :meth:`step` per control tick (period ``dt`` of the detector and the admittance):

    1. the detector turns the external force into ``h`` and a sanitised force (faults -> 0);
    2. the task gives ``x_t'``: ``task.step(x, x_dot_real, dt)`` for an adaptive task (task
       adaptation, every tick, with the measured robot velocity), else ``task(x)`` (a DS);
    3. the admittance integrates ``M_a x_a'' = -D_a x_a' + h~ G H(x) F_e`` on the *sanitised*
       force (never a raw sample);
    4. composition, then the norm limit ``max_speed``:

       * ``"additive"`` (eqs. 12 / 39, the authors' final code): ``x_d' = x_t' + x_a'``;
       * ``"scaled"`` (eq. 1): ``x_d' = (1 - h) x_t' + x_a'``.

    Parameters
    ----------
    task : DS callable or object with ``step(x, x_dot_real, dt) -> x_dot``
        The motion generator. A DS may also offer ``at_point(list) -> list`` (the analytic DS
        do), used as a pure-Python fast path.
    detector : GuidanceDetector
        Human-guidance detector (any object with ``step(force) -> h``, ``force``, ``dim``,
        ``dt``, ``reset()``).
    admittance : Admittance
        The gated admittance, same dimension and period as the detector.
    composition : {"additive", "scaled"}, default "additive"
    max_speed : float, optional
        Norm limit of the desired velocity (m/s). Default: none (the output is still finite).
    wrench_filter : SpikeFilter, optional
        Robust pre-filter of the force (:mod:`lfd_ds.interaction.wrench_filter`), before the
        detector. When it declares the sensor unusable the controller stops: it commands zero
        velocity from then on and sets :attr:`stop_reason`.
    bias : BiasEstimator, optional
        Zeroing at start-up and online offset estimate (:mod:`lfd_ds.interaction.bias`): the
        detector and the admittance get ``F - b``; during the zeroing window the command is zero.
        With a probing detector (``probes``), a contact it reports ``unanswered`` is absorbed into
        the estimate (``BiasEstimator.step(..., absorb=True)``).
    limits : CommandLimits, optional
        Speed, acceleration and workspace limits applied to the command last
        (:mod:`lfd_ds.interaction.limits`).

    The guards are off by default: without them this is the paper's controller as published.

    Notes
    -----
    *Energy (Appendix A.3).* With the storage ``W = 1/2 x'^T M_a x' + d_a V(x)`` (V the DS
    potential, ``f = -grad V + f~``) and perfect tracking:

    * ``"scaled"`` (eq. 1): ``dW/dt`` (eq. 35) contains ``-h' x_t'^T M_a x'``: a rising h
      brakes the task and a falling h re-accelerates it, a bounded but active energy
      injection during transitions. At h = 1 the robot is a pure passive admittance
      (eq. 38: ``dW/dt = F_e^T x' - d_a ||x'||^2 + ...``), fully leaving the task to the human.
    * ``"additive"`` (eq. 39): ``dW/dt = h F_e^T x' - x'^T (d_a I - M_a f'(x)) x' + d_a x'^T f~(x)``
      (eq. 40): no ``h'`` term, stable when ``d_a > lambda_max(M_a f'(x))`` and the
      non-conservative part is small. The task velocity is always present: it perturbs a
      human who wants to take over, but it is what lets an adaptive task be proactive.

    *Faults.* Force samples: see the detector. A non-finite position means the state is
    unknown: the task velocity is zero for that tick (the task is not evaluated, an adaptive
    task is not updated) while the admittance keeps integrating the sanitised force (a state
    gain H(x) is evaluated at the last finite position). A non-finite or missing measured
    velocity is replaced by the previous desired velocity (perfect-tracking estimate). A task
    returning a non-finite velocity gives zero task velocity. Each case is counted in
    :attr:`faults`. The output is always finite and within ``max_speed``.

    Examples
    --------
    >>> from lfd_ds import Admittance, GuidanceDetector, LinearDS
    >>> det = GuidanceDetector(mass=1.0, damping=10.0, tank_size=2.0, trigger=1.0,
    ...                        dissipation=2.0, dt=1e-3)
    >>> ctrl = MotionComplianceController(LinearDS(-3.0, max_speed=2.0), det,
    ...                                   Admittance(1.0, 10.0, dt=1e-3), composition="scaled")
    >>> ctrl.step(np.array([1.0]), np.array([0.0]))
    array([-2.])
    """

    def __init__(self, task, detector, admittance, composition: str = "additive",
                 max_speed: float | None = None, *, wrench_filter: SpikeFilter | None = None,
                 bias: BiasEstimator | None = None, limits: CommandLimits | None = None):
        if composition not in COMPOSITIONS:
            raise ConfigError(f"composition: expected one of {COMPOSITIONS}, found {composition!r}")
        if not (hasattr(task, "step") or callable(task)):
            raise ConfigError(f"task: expected a DS callable or an object with step(x, x_dot_real, dt), "
                              f"found {type(task).__name__}")
        d = int(detector.dim)
        if int(admittance.dim) != d:
            raise ConfigError(f"admittance: expected dimension {d} (the detector's), found {admittance.dim}")
        task_dim = getattr(task, "dim", None)
        if task_dim is not None and int(task_dim) != d:
            raise ConfigError(f"task: expected dimension {d} (the detector's), found {task_dim}")
        if not math.isclose(float(detector.dt), float(admittance.dt), rel_tol=1e-12):
            raise ConfigError(f"admittance.dt: expected the detector's period {detector.dt} s, "
                              f"found {admittance.dt} s")
        if max_speed is not None and not (math.isfinite(max_speed) and max_speed > 0):
            raise ConfigError(f"max_speed: expected a positive finite speed (m/s), found {max_speed!r}")
        self._task = task
        self._detector = detector
        self._admittance = admittance
        self._composition = composition
        self._scaled = composition == "scaled"
        self._max_speed = None if max_speed is None else float(max_speed)
        self._dim = d
        self._dt = float(detector.dt)
        self._adaptive = hasattr(task, "step")
        self._fast_task = None if self._adaptive else getattr(task, "at_point", None)
        self._det_fast = getattr(detector, "_step_list", None)
        self._det_motion = bool(getattr(detector, "uses_motion", False))
        self._probe = detector if getattr(detector, "probes", False) else None
        self._adm_fast = admittance._step_list
        self._filter = wrench_filter
        self._bias = bias
        self._sensor_rotation: list[list[float]] | None = None
        self._limits = limits
        self._guided_task = bool(getattr(task, "uses_guidance", False))
        self._guided_fast = getattr(task, "_step_list", None) if self._guided_task else None
        # TaskAdaptation's list-based step (same result as step(), without the array round trips)
        plain_adaptive = self._adaptive and not self._guided_task
        self._adaptive_fast = getattr(task, "_step", None) if plain_adaptive else None
        self.reset()

    def reset(self) -> None:
        """Reset the detector, the admittance, the task (if it can) and the fault counters."""
        self._detector.reset()
        self._admittance.reset()
        if hasattr(self._task, "reset"):
            self._task.reset()
        zero = [0.0] * self._dim
        self._xt = zero
        self._xa = zero
        self._xd = zero
        self._last_x = None
        self._force_used = zero
        self._holding = False
        self.stop_reason: str | None = None
        for guard in (self._filter, self._bias):
            if guard is not None:
                guard.reset()
        self._position_faults = 0
        self._velocity_faults = 0
        self._task_faults = 0
        self._output_faults = 0

    def step(self, x: npt.ArrayLike, force: npt.ArrayLike, x_dot_real: npt.ArrayLike | None = None
             ) -> np.ndarray:
        """One control tick: the desired velocity ``x_d'`` (m/s), shape (d,).

        Parameters
        ----------
        x : array-like, shape (d,)
            Measured robot position (m).
        force : array-like, shape (d,)
            External force from the F/T sensor (N), raw: faults are handled here.
        x_dot_real : array-like, shape (d,), optional
            Measured robot velocity (m/s); default the previous desired velocity.

        Returns
        -------
        ndarray, shape (d,)
            Finite, with norm at most ``max_speed``.
        """
        d = self._dim
        xl = _list("x", x, d)
        fl = _list("force", force, d)
        if self._filter is not None:
            fl = self._filter.step(fl)
            if self._filter.unusable and self.stop_reason is None:
                self.stop_reason = (f"F/T sensor unusable: no valid force sample for "
                                    f"{self._filter.dark_time:.3f} s")
        if self._bias is not None:
            # a load that a probing gate judged as no hand (it did not answer) may become bias
            absorb = self._probe is not None and getattr(self._probe, "unanswered", False)
            fl = self._bias.step(fl, self._detector.h, self._detector.energy, self._sensor_rotation, absorb)
        self._force_used = fl
        if x_dot_real is None:
            vr = self._xd
        else:
            vr = _list("x_dot_real", x_dot_real, d)
            if not _finite(vr):
                self._velocity_faults += 1
                vr = self._xd
        if self._det_motion:
            self._detector.set_motion(vr)
        if self.stop_reason is not None or (self._bias is not None and self._bias.zeroing):
            # stopped, or zeroing the sensor: hold still (the detector sees the zeroed force)
            if self._det_fast is not None:
                self._det_fast(fl)
            zero = [0.0] * d
            self._xt = self._xa = self._xd = zero
            self._holding = True
            return np.zeros(d)
        self._holding = False
        if self._det_fast is not None:
            h = self._det_fast(fl)
            f = self._detector._f
        else:
            h = float(self._detector.step(np.array(fl)))
            f = _list("detector.force", self._detector.force, d)
        if _finite(xl):
            self._last_x = xl
            xt = self._task_velocity(xl, vr, h, f)
        else:
            self._position_faults += 1
            xt = [0.0] * d
        s = 0.0
        for a in vr:
            s += a * a
        xa = self._adm_fast(f, h, self._last_x, xt, math.sqrt(s))
        if self._scaled:
            g = 1.0 - h
            xd = [g * xt[i] + xa[i] for i in range(d)]
        elif d == 3:
            xd = [xt[0] + xa[0], xt[1] + xa[1], xt[2] + xa[2]]
        else:
            xd = [xt[i] + xa[i] for i in range(d)]
        if self._probe is not None:  # a probing detector's bounded test motion (probe_gate)
            p = self._probe.probe_velocity
            xd = [xd[i] + p[i] for i in range(d)]
        if not _finite(xd):  # only reachable by overflow of huge finite parts without max_speed
            self._output_faults += 1
            xd = [0.0] * d
        xd = clamp_norm(xd, self._max_speed)
        if self._limits is not None:
            xd = limit_command(xd, self._xd, self._last_x, self._limits, self._dt)
        self._xt = xt
        self._xa = xa
        self._xd = xd
        return np.array(xd)

    def _task_velocity(self, xl: list[float], vr: list[float], h: float, f: list[float]) -> list[float]:
        d = self._dim
        if self._fast_task is not None:
            xt = self._fast_task(xl)
        elif self._guided_fast is not None and self._task.dim == d:
            xt = self._guided_fast(xl, vr, self._dt, h, f)
        elif self._guided_task:
            out = self._task.step(np.array(xl), np.array(vr), self._dt, h=h, force=np.array(f))
            xt = _list("task.step(...)", np.asarray(out, dtype=float), d)
        elif self._adaptive_fast is not None and getattr(self._task, "dim", None) == d:
            xt = list(self._adaptive_fast(xl, vr, self._dt))
        elif self._adaptive:
            out = self._task.step(np.array(xl), np.array(vr), self._dt)
            xt = _list("task.step(...)", np.asarray(out, dtype=float), d)
        else:
            xt = _list("task(x)", np.asarray(self._task(np.array(xl)), dtype=float), d)
        if not _finite(xt):
            self._task_faults += 1
            return [0.0] * d
        return xt

    # -- read-only state -----------------------------------------------------------------
    @property
    def h(self) -> float:
        """Human-interaction ratio of the last tick."""
        return self._detector.h

    @property
    def energy(self) -> float:
        """Tank energy of the detector (J)."""
        return self._detector.energy

    @property
    def force_used(self) -> np.ndarray:
        """The force the detector got on the last tick, after the guards (N), shape (d,)."""
        return np.array(self._force_used)

    def set_sensor_rotation(self, rotation) -> None:
        """Tell the bias guard the F/T sensor's orientation for the next :meth:`step`.

        ``rotation`` is the 3x3 rotation from the sensor's (tool) frame to the base frame, or
        None (default: the orientation is held, so the base frame serves). The bias guard then
        keeps its estimate in the sensor's frame (:meth:`BiasEstimator.step`): the force is
        corrected by ``F - R b_s``, still a bounded offset estimate subtracted from the force, so
        the argument in :mod:`lfd_ds.interaction.bias` holds (h in [0, 1], the admittance law
        intact).
        """
        if rotation is None:
            self._sensor_rotation = None
            return
        try:
            R = [[float(a) for a in row] for row in rotation]
        except (TypeError, ValueError) as exc:
            raise DataError(f"rotation: expected a 3x3 matrix, found {type(rotation).__name__}") from exc
        if self._dim != 3 or len(R) != 3 or any(len(row) != 3 for row in R) or not all(
                math.isfinite(a) for row in R for a in row):
            raise DataError(f"rotation: expected a finite 3x3 matrix for a 3-D controller, found {R} "
                            f"(dimension {self._dim})")
        self._sensor_rotation = R

    @property
    def bias_estimate(self) -> np.ndarray | None:
        """The current sensor-offset estimate (N, base frame), or None without the bias guard."""
        return None if self._bias is None else np.array(self._bias.estimate(self._sensor_rotation))

    @property
    def holding(self) -> bool:
        """Whether the last tick held still on a guard (stopped, or zeroing the sensor)."""
        return self._holding

    @property
    def stopped(self) -> bool:
        """Whether the controller stopped on a guard (:attr:`stop_reason`)."""
        return self.stop_reason is not None

    @property
    def task_velocity(self) -> np.ndarray:
        """``x_t'`` of the last tick (m/s), shape (d,)."""
        return np.array(self._xt)

    @property
    def admittance_velocity(self) -> np.ndarray:
        """``x_a'`` of the last tick (m/s), shape (d,)."""
        return np.array(self._xa)

    @property
    def desired_velocity(self) -> np.ndarray:
        """``x_d'`` of the last tick (m/s), shape (d,), after the speed limit."""
        return np.array(self._xd)

    @property
    def faults(self) -> dict[str, int]:
        """Counts of handled faults: ``force`` (detector), ``position``, ``velocity``, ``task``,
        ``admittance`` (overflow) and ``output`` (overflow of the composition); with the spike
        filter also ``filter_invalid``, ``filter_spikes``, ``filter_confirmed_steps``; with the bias
        estimate ``zeroing_outliers`` (start-up samples the zeroing left out)."""
        out = {"force": int(getattr(self._detector, "faults", 0)), "position": self._position_faults,
               "velocity": self._velocity_faults, "task": self._task_faults,
               "admittance": int(getattr(self._admittance, "faults", 0)), "output": self._output_faults}
        if self._filter is not None:
            c = self._filter.counts
            out.update(filter_invalid=c["invalid"], filter_spikes=c["spike"],
                       filter_confirmed_steps=c["confirmed"])
        if self._bias is not None:
            out["zeroing_outliers"] = int(self._bias.zero_outliers)
        return out

    @property
    def task(self):
        """The task (DS or adaptive task)."""
        return self._task

    @property
    def detector(self):
        """The guidance detector."""
        return self._detector

    @property
    def admittance(self):
        """The admittance."""
        return self._admittance

    @property
    def composition(self) -> str:
        """``"additive"`` or ``"scaled"``."""
        return self._composition

    @property
    def max_speed(self) -> float | None:
        """Norm limit of the desired velocity (m/s), or None."""
        return self._max_speed

    @property
    def dim(self) -> int:
        """Dimension d."""
        return self._dim

    @property
    def dt(self) -> float:
        """Control period (s)."""
        return self._dt

    def __repr__(self) -> str:
        return (f"MotionComplianceController(task={self._task!r}, detector={self._detector!r}, "
                f"admittance={self._admittance!r}, composition={self._composition!r}, "
                f"max_speed={self._max_speed})")
