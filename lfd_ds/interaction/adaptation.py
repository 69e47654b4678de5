"""Task adaptation: beliefs over candidate dynamical systems, updated from the measured velocity.

The robot holds a belief :math:`b_i \\in [0, 1]` in each of N candidate task DS :math:`f_i` and in
the null DS :math:`f_0 \\equiv 0`, with :math:`\\sum_i b_i = 1`, and commands

.. math::  \\dot x_d = \\sum_{i=0}^{N} b_i f_i(x)

(Khoramshahi & Billard 2019 [1]_; the 2020 paper [2]_ feeds this :math:`\\dot x_d` as the task
velocity :math:`\\dot x_t` of its eq. 12). When a person pushes the robot, the measured velocity
:math:`\\dot x_r` departs from :math:`\\dot x_d`; the beliefs move toward the task whose field explains
it best, so the robot ends up doing what the person shows (the *proactive follower*).

The law follows the authors' public implementation (``epfl-lasa/task_adaptation``,
``TaskAdaptor.cpp``), written here from its description, in continuous time:

1. raw update, for every task :math:`i \\ge 1`,

   .. math::  r_i = -\\|\\dot x_r - f_i\\|^2 - 2 f_i^T (\\dot x_d - b_i f_i),

   i.e. :math:`r_i = -\\partial J / \\partial b_i` for
   :math:`J(b) = \\sum_i b_i \\|\\dot x_r - f_i\\|^2 + \\sum_i \\sum_{j \\ne i} b_i b_j f_i^T f_j`;
   for the null DS :math:`r_0 = -\\|\\dot x_r\\|^2 - \\max(0, \\max_i 2 f_i^T(\\dot x_d - b_i f_i))`
   (the authors' "harder to go to null" margin, ``null_margin``);
2. winner-take-all: winner :math:`w = \\arg\\max r` (ties to the lowest index), runner-up :math:`u`;
   no update if :math:`b_w = 1`; otherwise :math:`r \\leftarrow r - (r_w + r_u)/2`,
   :math:`S = \\sum_{i \\in A} r_i` over the active set :math:`A = \\{i: b_i > 0 \\text{ or } r_i > 0\\}`,
   :math:`\\Delta_i = r_i` and :math:`\\Delta_w = r_w - S`, so the active updates sum to zero;
3. step :math:`b \\leftarrow \\mathrm{clip}(b + \\epsilon\\, \\Delta t\\, \\Delta, 0, 1)`, then
   :math:`b \\leftarrow b / \\sum b`.

A derived consequence worth knowing: from a pure belief :math:`b = e_m`, task :math:`k` beats
:math:`m` in the winner-take-all (and, if it is the winner, the switch starts) exactly when

.. math::  2 \\dot x_r^T (f_k - f_m) > \\|f_k\\|^2 - \\|f_m\\|^2 + 2 f_k^T f_m

(:func:`switch_margin`). For two opposite fields (:math:`f_m = -f_k`, Fig. 8 of [2]_) this reads
:math:`\\dot x_r^T \\hat f_k > -\\|f_k\\|/2`: the person must slow the robot to less than half its
speed. For two nearly equal fields the right side is about :math:`2\\|f\\|^2` and the vertex
:math:`e_m` is sticky; the cross term of :math:`J` penalises mixing correlated tasks.

Deviations from the authors' code, each on purpose
--------------------------------------------------
* **Continuous-time gain.** The code adds :math:`\\epsilon \\Delta` once per update event (no
  :math:`\\Delta t`; the event rate is that of the slowest input topic, about 125 Hz on the UR5), so
  its behaviour changes with the rate. Here ``gain`` is a rate, :math:`\\epsilon_{cont} \\approx
  \\epsilon f_{update}`, in 1/s per (m/s)^2 (units s m^-2), multiplied by the ``dt`` of each call:
  switch times agree across control rates to within the Euler error and one period (tested at
  125 Hz, 250 Hz and 1 kHz).
* **Every call is an update event.** The code updates only when all inputs are new; a caller that
  holds stale inputs should simply not call :meth:`TaskAdaptation.step` (or call it with the
  time since the last update as ``dt``).
* **The null-DS lock-out is an event, not a penalty.** The code subtracts 1000 from :math:`r_0`
  once :math:`b_0 < 0.2` ("make it impossible to go back to null"). With any per-event gain used in
  practice (:math:`1000\\,\\epsilon \\ge 1`) this clips :math:`b_0` to 0 and the winner to 1 before
  renormalisation, in one event; a literal penalty times ``gain * dt`` would instead depend on the
  rate. Here, while :math:`b_0 <` ``null_lockout``, the null DS cannot win or be runner-up and, if
  :math:`b_0 > 0`, that step sets :math:`b_0 = 0` and :math:`b_w = 1` before renormalising:
  the saturated outcome of the code, at every rate. ``null_lockout=None`` disables it.
* **Both null-DS hacks are kept by default** (``null_margin=True``, ``null_lockout=0.2``): the null
  DS is the idle start of a session; a person who slows the robot down to hand it a new task must
  not send it back to idle, and once a task is taken, releasing the robot must leave it doing that
  task. Both can be switched off to study the plain law.
* **Double precision** throughout (the code uses single precision floats).

A second law, on purpose (``law="matching"``; the default stays the authors')
-----------------------------------------------------------------------------
With the authors' law a committed robot cannot switch to a similar task: from a pure belief
:math:`e_m` the switch toward :math:`f_k` needs (above, with :math:`|f_k| = |f_m| = s`, angle
:math:`\\theta`, and the person moving the robot along :math:`f_k` at speed :math:`v`)
:math:`v > s \\cos\\theta / (1 - \\cos\\theta)`: 2.4 times the task speed at 45 degrees, 6.5 times at
30. The cross term :math:`2 f_i^T(\\dot x_d - b_i f_i)` of :math:`r_i`, which penalises mixing
correlated tasks, is what makes the vertex sticky; a library of more than three tasks has such
pairs. The *matching* law drops it, :math:`r_i = -\\|\\dot x_r - f_i\\|^2` for every candidate (the
null DS, whose field is zero, included, and no null margin): the beliefs flow to the field nearest
to the measured velocity, and winner-take-all, the clipping and the renormalisation still end them
on a vertex. A committed robot moved along :math:`f_k` now switches as soon as
:math:`\\|\\dot x_r - f_k\\| < \\|\\dot x_r - f_m\\|`, whatever the angle. The price: the law no longer
prefers pure beliefs among correlated tasks, which matters little once winner-take-all acts, and
it changes the switching time of dissimilar tasks (for Fig. 8's opposite fields it switches as fast
as the authors' law, :mod:`lfd_ds.evaluation.paper.fig8`). The proposed controller uses it behind
:class:`~lfd_ds.interaction.task_fit.TaskFitGate`, which also updates the beliefs only while someone
guides.

A third law: directions (``law="direction"``; opt-in behind the task-fit gate)
-----------------------------------------------------------------------------
The matching law's raw updates differ between two tasks by
:math:`2 |\\dot x_r| |f| (\\cos\\theta_k - \\cos\\theta_m)` (equal field speeds :math:`|f|`): they shrink
with the speed of the person's motion and of the fields, so a person guiding at 0.1 m/s, slower
than fields of 0.25 m/s, moves the beliefs of a committed robot to a task 30 degrees away in
1.49 s (``tests/test_adaptation.py``), on top of the time the detection, the task-fit gate and its
offer take. The *direction* law compares directions only,
:math:`r_i = -s^2 w \\|\\dot x_r / |\\dot x_r| - f_i / |f_i|\\|^2 = -2 s^2 w (1 - \\cos\\theta_i)`, with
the reference speed :math:`s` = :data:`~lfd_ds.interaction.adaptation_law.DIRECTION_SPEED`
(0.2 m/s): the same switch takes 0.93 s whatever the person's speed. The null DS (no direction)
gets :math:`r_0 = -s^2 w`, the value of a field 60 degrees off the motion, so a motion that no task
comes within 60 degrees of moves the beliefs to the null DS (unless it is locked out,
``null_lockout``); a zero field counts the same. The
weight :math:`w` is 0 below :data:`~lfd_ds.interaction.adaptation_law.DIRECTION_MIN_SPEED`
(0.02 m/s), 1 from :data:`~lfd_ds.interaction.adaptation_law.DIRECTION_FULL_SPEED` (0.05 m/s) and
grows as a square between: the direction of a robot settling at an attractor while h drains is
noise, and a weight that only faded there (``min(1, v / 0.05)`` or its square) let the beliefs
wander to another task in the seconds h takes to drain, and the robot stopped 10-15 mm short of
the attractor (docs/guards.md, "Judging a detected guidance by its direction").

What it gives up is the matching law's caution: a brief motion in a task's direction (a 200 ms
shove at an attractor, h up to 0.46) moves the beliefs as much as a person's guidance would. The
task-fit gate therefore offers it only for a *detected* guidance
(:class:`~lfd_ds.interaction.task_fit.TaskFitGate` ``detected_law``): the matching law until h
reaches 0.5, the direction law from then until the guidance ends; off by default, as it also
commits sooner near a point that is no task (measured in :mod:`lfd_ds.interaction.task_fit`).
Fig. 8 tells the same story with it (``lfd-ds paper fig8``, ``proposed_direction_law``). Why
stability holds: a law only
changes how the beliefs move on the simplex; the robot still follows a convex combination of
certified stable DS.
* **Clipping and renormalisation kept** as in the code (renormalisation since 2017-07).
* **Faults never reach the command.** A non-finite position keeps the previous beliefs and the
  previous task velocities; a non-finite task velocity is replaced by zero (as the LASA DS nodes
  do) and skips the belief update; a non-finite measured velocity, or a raw update that overflows,
  skips the belief update; a desired velocity that overflows becomes zero. Each case adds one to
  :attr:`TaskAdaptation.n_faults` and the reason is kept in :attr:`TaskAdaptation.last_fault`.
  The output is always finite and the beliefs always lie in [0, 1] and sum to 1.

References
----------
.. [1] M. Khoramshahi and A. Billard, "A dynamical system approach to task-adaptation in physical
   human-robot interaction", Autonomous Robots 43, 927-946, 2019.
.. [2] M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to
   human guidance in physical human-robot interaction", Autonomous Robots 44, 1411-1429, 2020.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError
from lfd_ds.interaction.adaptation_law import (
    DEFAULT_GAIN,
    LAWS,
    NULL_NAME,
    _adaptation_step,
    _law,
    adaptation_step,
    raw_update,
    switch_margin,
    winner_take_all,
)

__all__ = [
    "TaskAdaptation",
    "AdaptationTrace",
    "raw_update",
    "winner_take_all",
    "adaptation_step",
    "switch_margin",
    "DEFAULT_GAIN",
    "NULL_NAME",
    "LAWS",
]

# --------------------------------------------------------------------------------------------
# stateful shell
# --------------------------------------------------------------------------------------------

DS = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class AdaptationTrace:
    """Result of :meth:`TaskAdaptation.run`.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Time of each sample in s (from 0, step ``dt``).
    desired_velocity : ndarray, shape (T, d)
        :math:`\\dot x_d` returned at each step, m/s.
    beliefs : ndarray, shape (T, K)
        Beliefs after each step (null DS first).
    winner : ndarray of int, shape (T,)
        Index of the largest belief after each step.
    task_names : tuple of str
        Names aligned with the belief columns.
    """

    t: np.ndarray
    desired_velocity: np.ndarray
    beliefs: np.ndarray
    winner: np.ndarray
    task_names: tuple[str, ...]

    def switch_time(self, task: int | str, threshold: float = 0.5) -> float | None:
        """First time (s) the belief in ``task`` exceeds ``threshold``; ``None`` if never."""
        k = task if isinstance(task, int) else self.task_names.index(task)
        hit = np.flatnonzero(self.beliefs[:, k] > threshold)
        return float(self.t[hit[0]]) if hit.size else None


class TaskAdaptation:
    """Beliefs over candidate DS and the null DS; :meth:`step` returns the adapted velocity.

    Implements the task-adaptation law of Khoramshahi & Billard (2019) as in the authors' code
    (see the module docstring for the law and every deviation). Anything with
    ``step(x, x_dot_real, dt) -> x_dot`` can be the task of
    :class:`~lfd_ds.interaction.controller.MotionComplianceController`; this class is one.

    Parameters
    ----------
    tasks : mapping of str to DS, or sequence of (str, DS) pairs, or sequence of DS
        The N >= 1 candidate dynamical systems ``ds(X) -> X_dot`` (CONTRIBUTING.md protocol).
        Without names, a DS's ``name`` attribute is used, else ``"task1"``, ``"task2"``, ...
    gain : float
        Continuous-time adaptation gain :math:`\\epsilon_{cont}` in 1/s per (m/s)^2, > 0.
        Relates to the authors' per-event gain by :math:`\\epsilon_{cont} \\approx \\epsilon f_{update}`.
    initial : str or int or array_like of shape (N+1,), optional
        Initial beliefs: a task name or index (a pure belief) or a full vector (normalised).
        Default: the null DS (index 0), as in the authors' code.
    null_margin : bool
        Keep the authors' margin that makes the null DS harder to win (default True).
    null_lockout : float or None
        Once the null belief is below this value the null DS is out for good (authors: 0.2).
        ``None`` lets the null DS compete like any task.
    dim : int, optional
        State dimension d; taken from the tasks' ``dim`` attributes or the first call otherwise.
    law : {"authors", "matching", "direction"}
        Raw-update law (:data:`LAWS`; the second and third laws are explained in the module docstring).

    Attributes
    ----------
    beliefs : ndarray, shape (N+1,)
        Current beliefs (a copy), null DS first: ``beliefs[i]`` is :math:`b_i` of the paper, with
        ``beliefs[0]`` the null DS and ``beliefs[i]`` the i-th task, aligned with ``task_names``.
    task_names : tuple of str
        ``("null", name_1, ..., name_N)``.
    task_velocities : ndarray, shape (N+1, d)
        The last :math:`f_i(x)` (row 0 is the null DS, zero).
    desired_velocity : ndarray, shape (d,)
        The last returned :math:`\\dot x_d`.
    favoured : int
        Winner of the last raw update (the task the data favours now), -1 before the first update.
    n_faults : int
        Number of steps with a non-finite input or an overflow (see the module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> from lfd_ds.ds.analytic import PolarDS
    >>> ccw, cw = PolarDS.pair()                  # eq. 45 of the 2020 paper
    >>> ta = TaskAdaptation({"ccw": ccw, "cw": cw}, initial="cw")
    >>> x = np.array([0.022, 0.0])
    >>> for _ in range(100):                      # the robot is moved counter-clockwise for 0.4 s
    ...     v = ta.step(x, ccw(x), dt=0.004)
    >>> ta.active_task, np.round(ta.beliefs, 3).tolist()
    ('ccw', [0.0, 1.0, 0.0])
    """

    def __init__(self, tasks: Mapping[str, DS] | Sequence[tuple[str, DS]] | Sequence[DS], *,
                 gain: float = DEFAULT_GAIN, initial: str | int | npt.ArrayLike | None = None,
                 null_margin: bool = True, null_lockout: float | None = 0.2,
                 dim: int | None = None, law: str = "authors"):
        names, fns = _parse_tasks(tasks)
        try:
            gain = float(gain)
        except (TypeError, ValueError):
            raise ConfigError(f"gain must be a finite positive rate in s/m^2, got {gain!r}") from None
        if not math.isfinite(gain) or gain <= 0.0:
            raise ConfigError(f"gain must be a finite positive rate in s/m^2, got {gain!r}")
        if null_lockout is not None:
            null_lockout = float(null_lockout)
            if not 0.0 <= null_lockout <= 1.0:
                raise ConfigError(f"null_lockout must be in [0, 1] or None, got {null_lockout!r}")
        dims = {int(f.dim) for f in fns if getattr(f, "dim", None) is not None}
        if dim is not None:
            dims.add(int(dim))
        if len(dims) > 1:
            raise ConfigError(f"tasks must share one state dimension, found dimensions {sorted(dims)}")
        self.gain = gain
        self.law = law
        self._law = _law(law)
        self.null_margin = bool(null_margin)
        self.null_lockout = null_lockout
        self._fns: tuple[DS, ...] = tuple(fns)
        self._fast = tuple(getattr(f, "at_point", None) for f in fns)
        self._names: tuple[str, ...] = (NULL_NAME, *names)
        self._dim: int | None = dims.pop() if dims else None
        self._initial = initial
        self.reset(initial)

    # -- properties -----------------------------------------------------------------------------
    @property
    def task_names(self) -> tuple[str, ...]:
        """``("null", name_1, ..., name_N)``, aligned with :attr:`beliefs`."""
        return self._names

    @property
    def n_tasks(self) -> int:
        """N, the number of candidate tasks (the null DS not counted)."""
        return len(self._fns)

    @property
    def attractors(self) -> tuple[np.ndarray | None, ...]:
        """The tasks' attractors, aligned with :attr:`beliefs`: None for the null DS and for a task
        without one (a plain callable)."""
        out: list[np.ndarray | None] = [None]
        for f in self._fns:
            a = getattr(f, "attractor", None)
            out.append(None if a is None else np.array(a, dtype=float).reshape(-1))
        return tuple(out)

    @property
    def dim(self) -> int | None:
        """State dimension d (``None`` until known)."""
        return self._dim

    @property
    def beliefs(self) -> np.ndarray:
        """Current beliefs, shape (N+1,), null DS first (a copy)."""
        return np.array(self._b)

    @property
    def winner(self) -> int:
        """Index (into :attr:`beliefs`) of the largest belief; ties go to the lowest index."""
        b = self._b
        w = 0
        for i in range(1, len(b)):
            if b[i] > b[w]:
                w = i
        return w

    @property
    def active_task(self) -> str:
        """Name of the task with the largest belief."""
        return self._names[self.winner]

    @property
    def task_velocities(self) -> np.ndarray:
        """The last evaluated :math:`f_i(x)`, shape (N+1, d), row 0 the null DS (a copy)."""
        return np.array(self._F, dtype=float).reshape(len(self._names), self._dim or 0)

    @property
    def desired_velocity(self) -> np.ndarray:
        """The last returned desired velocity, shape (d,) (a copy)."""
        return np.array(self._out, dtype=float)

    # -- state ----------------------------------------------------------------------------------
    def reset(self, initial: str | int | npt.ArrayLike | None = None) -> TaskAdaptation:
        """Reset the beliefs (default: the constructor's ``initial``) and the fault counter.

        Parameters
        ----------
        initial : str or int or array_like of shape (N+1,), optional
            A task name, an index into :attr:`beliefs`, or a belief vector (non-negative, finite,
            normalised here).

        Returns
        -------
        TaskAdaptation
            ``self``.
        """
        if initial is None:
            initial = self._initial
        self._b: list[float] = self._initial_beliefs(initial)
        self._set_dim(self._dim)
        self.favoured = -1
        self.n_faults = 0
        self.last_fault: str | None = None
        return self

    def _initial_beliefs(self, initial) -> list[float]:
        K = len(self._names)
        if initial is None:
            initial = 0
        if isinstance(initial, str):
            if initial not in self._names:
                raise ConfigError(f"initial task {initial!r} is not one of {list(self._names)}")
            initial = self._names.index(initial)
        if isinstance(initial, (int, np.integer)) and not isinstance(initial, bool):
            if not 0 <= int(initial) < K:
                raise ConfigError(f"initial task index must be in [0, {K - 1}], got {initial}")
            b = [0.0] * K
            b[int(initial)] = 1.0
            return b
        arr = np.asarray(initial, dtype=float)
        if arr.shape != (K,):
            raise ConfigError(f"initial beliefs must have shape ({K},) (null DS first), got {arr.shape}")
        if not np.all(np.isfinite(arr)) or np.any(arr < 0.0) or not arr.sum() > 0.0:
            raise ConfigError(f"initial beliefs must be finite, non-negative, not all zero; got {arr}")
        return [min(1.0, a) for a in (arr / arr.sum()).tolist()]

    def _set_dim(self, d: int | None) -> None:
        self._dim = d
        n = d or 0
        self._F: list[list[float]] = [[0.0] * n for _ in self._names]
        self._out: list[float] = [0.0] * n

    def _fault(self, reason: str) -> None:
        self.n_faults += 1
        self.last_fault = reason

    # -- evaluation -----------------------------------------------------------------------------
    def evaluate(self, x: npt.ArrayLike) -> np.ndarray:
        """Task velocities :math:`f_i(x)` at one position, shape (N+1, d), row 0 zero.

        Non-finite rows are returned as they are (:meth:`step` handles them).
        """
        xl = np.asarray(x, dtype=float).reshape(-1).tolist()
        return np.array(self._evaluate(xl, len(xl)))

    def _evaluate(self, xl: list[float], d: int) -> list[list[float]]:
        F = [[0.0] * d]
        for i, (f, fast) in enumerate(zip(self._fns, self._fast, strict=True), start=1):
            if fast is not None:
                y = fast(xl)
            else:
                with np.errstate(all="ignore"):
                    y = np.asarray(f(np.array(xl)), dtype=float)
                if y.shape != (d,):
                    raise DataError(f"task {self._names[i]!r} returned shape {y.shape} for a point of "
                                    f"shape ({d},); expected ({d},)")
                y = y.tolist()
            if len(y) != d:
                raise DataError(f"task {self._names[i]!r} returned {len(y)} values for a point of "
                                f"dimension {d}")
            F.append([float(a) for a in y])
        return F

    def step(self, x: npt.ArrayLike, x_dot_real: npt.ArrayLike, dt: float, *,
             update: bool = True) -> np.ndarray:
        """Update the beliefs from one measurement and return the desired velocity.

        Parameters
        ----------
        x : array_like, shape (d,)
            Measured position in m.
        x_dot_real : array_like, shape (d,)
            Measured velocity :math:`\\dot x_r` in m/s.
        dt : float
            Time since the previous update in s (> 0, finite).
        update : bool
            Update the beliefs (default); False only evaluates the tasks with the beliefs held.

        Returns
        -------
        ndarray, shape (d,)
            :math:`\\dot x_d = \\sum_i b_i f_i(x)` with the updated beliefs, in m/s. Always finite.

        Raises
        ------
        DataError
            If ``x`` or ``x_dot_real`` is not a vector of the state dimension, ``dt`` is not a
            finite positive number, or a task returns the wrong shape.
        """
        xl = _vector_list(x)
        vl = _vector_list(x_dot_real)
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            raise DataError(f"dt must be a finite positive time step in s, got {dt!r}") from None
        if not math.isfinite(dt) or dt <= 0.0:
            raise DataError(f"dt must be a finite positive time step in s, got {dt!r}")
        if self._dim is None:
            self._set_dim(len(xl))
        d = self._dim
        if len(xl) != d or len(vl) != d:
            raise DataError(f"x and x_dot_real must have shape ({d},), got ({len(xl)},) and ({len(vl)},)")
        return np.array(self._step(xl, vl, dt, update))

    __call__ = step

    def _step(self, xl: list[float], vl: list[float], dt: float, update: bool = True,
              law: str | None = None) -> list[float]:
        """:meth:`step` on lists; ``law`` (one of :data:`LAWS`, checked by the caller) overrides the
        adaptation's law for this update (:class:`~lfd_ds.interaction.task_fit.TaskFitGate`'s
        ``detected_law``)."""
        d = self._dim
        if not all(math.isfinite(a) for a in xl):
            self._fault("non-finite position: previous beliefs and task velocities kept")
            F = self._F               # zero-order hold of the last valid evaluation
            update = False
        else:
            F = self._evaluate(xl, d)
            bad = [i for i, row in enumerate(F) if not all(math.isfinite(a) for a in row)]
            if bad:
                self._fault("non-finite task velocity from "
                            + ", ".join(repr(self._names[i]) for i in bad) + ": replaced by zero, "
                            "beliefs kept")
                for i in bad:
                    F[i] = [0.0] * d
                update = False
            self._F = F
        if update and not all(math.isfinite(a) for a in vl):
            self._fault("non-finite measured velocity: beliefs kept")
            update = False
        if update:
            result = _adaptation_step(self._b, F, vl, self.gain * dt, self.null_margin, self.null_lockout,
                                      self._law if law is None else law)
            if result is None:
                self._fault("belief update overflowed: beliefs kept")
            else:
                self._b, self.favoured = result
        out = [0.0] * d
        for bi, Fi in zip(self._b, F, strict=True):
            if bi != 0.0:
                for j in range(d):
                    out[j] += bi * Fi[j]
        if not all(math.isfinite(a) for a in out):
            self._fault("desired velocity overflowed: zero commanded")
            out = [0.0] * d
        self._out = out
        return out

    def run(self, X: npt.ArrayLike, X_dot_real: npt.ArrayLike, dt: float, *,
            reset: bool = True) -> AdaptationTrace:
        """Replay recorded positions and velocities (open loop) through :meth:`step`.

        Parameters
        ----------
        X : array_like, shape (T, d)
            Positions in m.
        X_dot_real : array_like, shape (T, d)
            Measured velocities in m/s.
        dt : float
            Sample period in s.
        reset : bool
            Reset to the initial beliefs first (default True).

        Returns
        -------
        AdaptationTrace
            Desired velocities, beliefs and winners at every sample.
        """
        X = np.asarray(X, dtype=float)
        V = np.asarray(X_dot_real, dtype=float)
        if X.ndim != 2 or V.shape != X.shape:
            raise DataError(f"X and X_dot_real must both have shape (T, d), got {X.shape} and {V.shape}")
        if reset:
            self.reset()
        T = X.shape[0]
        out = np.zeros_like(X)
        B = np.zeros((T, len(self._names)))
        W = np.zeros(T, dtype=int)
        for k in range(T):
            out[k] = self.step(X[k], V[k], dt)
            B[k] = self._b
            W[k] = self.winner
        return AdaptationTrace(t=np.arange(T) * float(dt), desired_velocity=out, beliefs=B, winner=W,
                               task_names=self._names)

    def __repr__(self) -> str:
        beliefs = ", ".join(f"{n}={b:.3f}" for n, b in zip(self._names, self._b, strict=True))
        return f"TaskAdaptation({beliefs}; gain={self.gain:g} s/m^2)"


def _vector_list(a) -> list[float]:
    if isinstance(a, np.ndarray):
        return a.astype(float, copy=False).reshape(-1).tolist()
    if isinstance(a, (list, tuple)):
        try:
            return [float(v) for v in a]
        except (TypeError, ValueError):
            pass
    try:
        return np.asarray(a, dtype=float).reshape(-1).tolist()
    except (TypeError, ValueError):
        raise DataError(f"expected a vector of numbers, got {a!r}") from None


def _parse_tasks(tasks) -> tuple[list[str], list[DS]]:
    if isinstance(tasks, Mapping):
        pairs = list(tasks.items())
    else:
        try:
            items = list(tasks)
        except TypeError:
            raise ConfigError(f"tasks must be a mapping name -> DS or a sequence, got "
                              f"{type(tasks).__name__}") from None
        pairs = []
        for k, item in enumerate(items, start=1):
            if isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str):
                pairs.append(item)
            else:
                pairs.append((str(getattr(item, "name", None) or f"task{k}"), item))
    if not pairs:
        raise ConfigError("TaskAdaptation needs at least one task DS, got none")
    names = [str(n) for n, _ in pairs]
    for n, f in pairs:
        if not callable(f):
            raise ConfigError(f"task {n!r} is not callable (a DS is a callable ds(X) -> X_dot), got "
                              f"{type(f).__name__}")
    if len(set(names)) != len(names) or NULL_NAME in names:
        raise ConfigError(f"task names must be unique and not {NULL_NAME!r}, got {names}")
    return names, [f for _, f in pairs]
