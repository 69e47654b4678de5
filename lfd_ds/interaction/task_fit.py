"""Proactive only when a task explains the guidance; otherwise a passive follower that holds.

With the task adaptation of Khoramshahi & Billard (2019) some task always wins the beliefs, and
once the robot has a task the authors' null-DS lock-out keeps it from ever becoming a passive
follower again (:mod:`lfd_ds.interaction.adaptation`). A person who guides the tool to a place
that is no task, or holds it a few centimetres before an attractor, then sees the robot drive off
to the attractor of the winner after the let-go. :class:`TaskFitGate` wraps the adaptation and
adds the missing case:

* **Beliefs move only while someone guides.** The adaptation is updated when the detector says
  so (``h >= h_guided``); otherwise the beliefs hold, so disturbances and drift cannot switch
  tasks, and a robot that holds still leaves its hold only on a new guidance.
* **The rule.** During a guidance the winner task ``w`` *explains* it when, over the last
  ``window`` seconds (an exponential average, and at least ``evidence`` seconds of samples in
  which the person pushes with more than ``min_force``), the measured velocity points where the
  task's field points, ``cos(x_r', f_w(x)) >= cos(fit_angle)`` (20 degrees), and the person does
  not hold the robot back against the field, ``-F . f_w / |f_w| <= oppose_force`` (2 N). The
  average has a time constant ``window`` of 0.5 s and needs ``evidence`` of 0.3 s.

  Why these values (chosen on seeds 0-4 of the people, switch and fig13 scenarios of the default
  suite; docs/guards.md, "The task-fit gate's angle"): at first they were 25 degrees, 0.25 s and 0.2 s.
  Then a person who guided the tool to a point 10-20 cm beside a task's attractor moved, over the
  last part of the way, within 20-25 degrees of that task's field; the robot committed, pulled,
  and was held back (a wrong switch in 15 of 20 runs). A person who first heads off toward a decoy
  fitted another task for 0.15-0.17 s. The stricter values cost time and effort: Fig. 13's first
  recognition comes 0.4-0.5 s later, a similar-task switch up to 0.1 s later (under the 2 s
  target), and the person's impulse grows by 26-36 %.
* **Proactive follower** (the paper's role) only while the winner explains the guidance.
  **Passive follower** otherwise, once the guidance is detected (``h >= h_passive``, 0.5): the task
  velocity is zero and the robot follows the admittance alone. Below ``h_passive`` the robot keeps
  its task as in the paper, so the person pushes against it and the tank fills as fast as it does
  without the gate.
* **Offer, then commit** (``assist < 1``; off in this class by default; the ``proposed``
  controller's ``commit = "offer"``, or ``"let-go"``, in a scenario's ``[control]``). While the
  person still holds the tool, an explained task is only
  *offered*: the task velocity is ``assist`` (0.45 there) times the adaptation's
  ``sum_i b_i f_i(x)``, and the effective beliefs are ``assist`` on the task and the rest on the
  null DS, so the robot helps the person along the task but stays, by its largest belief, a
  follower. It *commits* (the full field, the task's belief 1) when the hand lets go while the
  task still explains the guidance, or, with ``offer_time`` (0.4 s in ``"offer"``), once the
  task has been offered that long while the hand does not hold it back (the low-passed force's
  component along the field not below ``-commit_oppose``). The let-go: the norm of the force
  vector, low-passed with time constant
  ``release_window`` (0.1 s, so the sensor's noise averages out), stays below ``release_force``
  (1.5 N) for ``release_time`` (0.2 s), or h falls below ``h_guided``; in both cases only if the
  low-passed force's component along the field is not below ``-commit_oppose`` (0.5 N). A light
  force that still holds the offer back then (a person braking before the attractor, or holding
  the tool still against the pull) declines it instead: the evidence is cleared and the robot is
  a passive follower, holding where it is left. A task that stops explaining the guidance is
  offered anew, not at once in full, if it explains it again. In these modes a sample is
  evidence only while the low-passed force shows a hand on the tool (at least
  ``release_force``): after the let-go h drains for seconds, and 2 N of sensor noise per axis
  (above ``min_force``) with the slow, noisy motion near an attractor would otherwise stop the
  committed task from fitting, leaving the robot a passive follower short of the attractor.

  Why: until the let-go, a person who wants the task and one who wants a point a few centimetres
  before its attractor move alike (the same direction, the same speed); only the second brakes at
  the end. Committing during the guidance makes the robot switch, on the way to such a point, to a
  task nobody wanted. Committing at the let-go leaves the choice with the person, who feels the
  offered task pull and either lets go (it is the task) or holds the tool back (the task no longer
  explains the guidance, and the robot holds where it is left). ``assist = 1`` (the default)
  commits as soon as the task explains the guidance. The cost is measured, not assumed (docs/guards.md,
  "Offering a task before committing to it"): with no ``offer_time`` an impatient person who lets
  go as soon as the robot carries the tool (the partial demonstration of Fig. 13) no longer feels
  it carry at 45 %, and a similar-task switch is recognised only at the let-go; with 0.4 s, Fig. 13
  reproduces and a recognition comes up to 0.4 s later (2 of 15 held-out similar switches then
  took 2.13-2.20 s, over the 2 s target), while every point that is no task is left alone.
* **Brought to the task's goal** (``commit_radius``; off in this class and in ``proposed``, 2 cm
  in ``proposed-learned``). A light force that holds an offer back when its guidance ends, or at
  the let-go, declines it; but within ``commit_radius`` of the offered task's attractor the offer
  is committed to all the same: the hand has brought the robot to the task's goal, and what it
  resists is the last centimetre or two of the pull. Traced under the learned gate on three
  similar-task switches it never recognised: the person arrives 1-1.5 cm before the attractor
  (where the simulated hand counts as arrived) and eases off, the gate closes on the light hand
  (about 0.2 s), and meanwhile the stiffening robot, still offering ``assist`` of the field,
  presses into the resting hand, so the force along the field turns negative (-0.6 to -1.1 N)
  just before h ends, and the task the person had brought the robot to was declined. With the
  tank alone h stays up while the hand rests, the robot follows it, and the let-go test commits.
  Judging the force on the last tick the robot still followed instead (tried first) won those
  three runs back but also committed a person resting at a point that is no task, 18 cm from
  reach-left's attractor, to reach-left: the press into the resting hand is the one sign that the
  hand wanted to stay, and only the distance to the goal tells the two apart. 2 cm is the
  goal-error target, so a point that is no task but lies within it of an attractor ends at the
  attractor within the target; the off-task points of the default suite are 5 cm and more away.
* **Judging a detected guidance by its direction** (``detected_law``; off by default, also in
  the ``proposed`` controllers; a scenario's ``[control] fit_detected_law`` turns it on). From
  the tick h reaches ``h_passive`` until the guidance ends, the adaptation's beliefs move by ``detected_law``
  instead of its own law: the direction law (:mod:`lfd_ds.interaction.adaptation`) compares the
  directions of the guided motion and of the fields, whatever their speeds, so a person guiding a
  committed robot slowly toward a task 30 degrees away is recognised sooner than by the
  velocity-matching law, whose updates shrink with both speeds. Before the detection, and for a
  contact never detected, the matching law's caution stays: a 200 ms shove at an attractor (h up
  to 0.46) moves the robot a little and then leaves it on its task, where the direction law alone
  switched it to the task the shove pointed at and the robot drove 38 cm (tuning seed 2 of
  ``dist-shove-200ms-rest``). The evidence, the fit and the offer are as above.
  Why it is off: it commits sooner near a point that is no task as well. Measured on the default
  suite (docs/guards.md, "Judging a detected guidance by its direction"): on the tuning seeds 0-4
  it met every target in 282 of 320 runs against 278, on the fresh seeds 20-24 in 283 against
  286: similar-task switches 14/15 against 13/15 there, but a person guiding to a point beside
  reach-left was switched to it (a wrong switch, 18 cm of goal error) and three runs lost their
  deviation target by 0.7-1.9 mm; with a 0.6 s offer, on fresh seeds 30-34, 289 against 291, the
  wrong switch twice.
* **Switching by the fit** (``switch_by_fit``; a scenario's ``[control] fit_switch``). The
  beliefs' winner is the only task the rule above judges, and the beliefs are slow to leave a
  task: the matching law's update between two tasks 30-55 degrees apart is small at guiding
  speeds, the authors' null-DS lock-out keeps a task-holding robot from the null DS, and a robot
  that holds (the null DS) after an unexplained part of a guidance has its beliefs pulled to the
  null DS whenever the person is slower than the task's field. Traced on the default suite: a
  person guiding a robot on reach-left toward reach-front-low moved within 8 degrees of its field
  from the detection on, while the beliefs took 1.2 s more to cross 0.5; a conflicting or hesitant
  person under the learned gate, whose gate closed mid-guidance, was held and never recognised
  (beliefs at 0.3-0.4 after 3 s). With ``switch_by_fit`` the gate keeps the averages of the rule
  above for every task, not only the winner, from the tick the guidance is detected (h reached
  ``h_passive``) and while the hand is on; when the winner does not explain the guidance and
  another task does, by the same test (``fit_angle``, ``evidence``, ``oppose_force``; the largest
  averaged cosine if several do), that task takes it over: the adaptation's beliefs become 1 on it
  and it is offered (or committed to) as the rule above says. A declined offer, a bump's end and a
  new guidance clear every task's evidence, so a task the hand held back does not come back on its
  old fit. The test is the one that already decides whether the winner explains a guidance, so a
  point that is no task, which no task's field fits for 0.3 s within 20 degrees, still ends in a
  hold. Why it departs from the authors' law: in their law the beliefs alone pick the task, and
  the guidance must out-run the cross term (eq. 10 of Khoramshahi & Billard, 2019) to move them;
  here, once a person is detected, the fit of the motion to each task's field picks it, and the
  law still moves the beliefs in between.
* **Hold.** A detected guidance (h reached ``h_passive``) that ends (h falls below ``h_guided``)
  while no task explains it leaves the robot where the person left it (a bump that only nudges h
  changes nothing): the beliefs are set to the null DS, ``x_t' = 0``, and only a
  new guidance moves them again. Holding is the null task.
* **A bump is no guidance** (``min_guidance``; off by default, also in the ``proposed``
  controller; a scenario's ``[control] fit_min_guidance`` turns it on). A detected contact that no task
  explained, in which the hand was on (the let-go test's low-passed force at least
  ``release_force``) for less than ``min_guidance`` in all, returns the robot, once the force has
  been off for ``release_time``, to the beliefs it had before the contact, and ends in no hold.
  Why: a 40 N shove of 400 ms fills the tank (h 0.96), the shove fits no task, and the robot was
  passive for the 2.5 s that h took to drain, then held where the shove had left it, 23-32 cm short
  of the task it was running (``dist-shove-400ms-moving``). Nobody asked it to stop. A person who
  guides to a place that is no task pushes for seconds; the shoves of the suite last at most
  0.4 s (0.46 s of hand-on time as counted here, traced on seed 10; a 0.6 s push: 0.43 s).
  While h is still up after a bump the beliefs do not move; a new push re-arms the passive
  follower with fresh evidence, and the hand-on times of one guidance add up, so a wobble that
  keeps h up ends in a hold as before.
  Why it is off: on the held-out seeds 10-14 with 1 s it kept the shoved robot on its task (final
  error 0 instead of 2-32 cm), but it took a person's 0.6 s push toward a task, and a turn of the
  tool with torque and little force, for bumps too, and the robot drove back to the task it had
  (21 runs of people and torque families lost, none won: docs/guards.md, "A bump is no guidance").

:attr:`TaskFitGate.beliefs` are the *effective* beliefs, the ones the robot acts on: the null DS
while the gate is closed, the offer's mix while it offers, the adaptation's beliefs otherwise
(:attr:`internal_beliefs`).

Why stability still holds: the gate only chooses, tick by tick, between the adaptation's convex
combination of certified stable DS and the null DS, or scales that combination by ``assist`` in
[0, 1] (a convex mix with the null DS, the same as beliefs ``assist b`` and ``1 - assist`` on the
null task); a bump's return restores an earlier such combination, and a switch by the fit sets the
beliefs to one task (a vertex of the same simplex). Each is a stable field
(Appendix A.3), and the detector and the admittance law are untouched.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError
from lfd_ds.interaction.adaptation import TaskAdaptation
from lfd_ds.interaction.adaptation_law import LAWS

__all__ = ["TaskFitGate"]


class TaskFitGate:
    """A :class:`~lfd_ds.interaction.adaptation.TaskAdaptation` that is proactive only when a task
    explains the guidance (see the module docstring).

    Parameters
    ----------
    adaptation : TaskAdaptation
    h_guided : float
        Level of h above which a person is guiding (beliefs update, the gate measures).
    h_passive : float
        Level of h from which an unexplained guidance makes the robot a passive follower.
    fit_angle : float
        Largest average angle between the measured velocity and the winner's field (degrees).
    oppose_force : float
        Largest average force (N) the person may apply against the winner's field.
    window : float
        Time constant of the averages (s).
    oppose_window : float or None
        Time constant of the average of the opposing force (s); None: ``window``. A shorter one
        notices a person holding the robot back sooner than the angle average forgets a path.
    evidence : float
        Least time of pushing samples before a task can explain the guidance (s).
    min_force : float
        A sample counts as evidence when the person's force exceeds this (N).
    min_speed : float
        ... and the robot moves faster than this (m/s).
    assist : float
        Share of the explained task's field offered while the person holds the tool, in (0, 1];
        below 0.5 the robot's largest belief stays the null DS until it commits (1: commit at once).
    release_force, release_time, release_window : float
        The let-go that commits: the force vector low-passed with time constant ``release_window``
        (s) stays below ``release_force`` (N) in norm for ``release_time`` (s). A hand that keeps
        guiding with less than ``release_force`` counts as letting go.
    commit_oppose : float
        A light force that holds the offered field back by more than this (N) declines the task
        instead of committing to it.
    offer_time : float or None
        Longest offer (s, with ``assist < 1``): a task offered this long, whose field the force
        does not hold back by more than ``commit_oppose``, is committed to while the hand is still
        on. None (default): only the let-go commits.
    min_guidance : float or None
        Least hand-on time (s) of a detected contact that no task explained for its end to be a
        hold; a shorter one is a bump, and the robot returns to the beliefs it had before it.
        None (default) or 0: every such contact ends in a hold.
    detected_law : {"authors", "matching", "direction"} or None
        The belief-update law (:data:`~lfd_ds.interaction.adaptation_law.LAWS`) from the moment a
        guidance is detected (h reached ``h_passive``) until it ends (h below ``h_guided``); before
        that, and for contacts never detected, the adaptation's own law. None (default): the
        adaptation's own law throughout. See the module docstring ("Judging a detected guidance
        by its direction").
    switch_by_fit : bool
        Whether a task other than the beliefs' winner may take over a detected guidance that it
        explains while the winner does not (see the module docstring, "Switching by the fit").
        Default False: only the beliefs' winner can explain a guidance.
    commit_radius : float or None
        With ``assist < 1``: an offer that a light force holds back when its guidance ends, or
        at the let-go, is still committed to if the robot is within this distance (m) of the
        offered task's attractor (see the module docstring, "Brought to the task's goal"). None
        (default): never; tasks without an attractor never.
    """

    #: The controller passes h and the force to :meth:`step`.
    uses_guidance = True

    def __init__(
        self,
        adaptation: TaskAdaptation,
        *,
        h_guided: float = 0.1,
        h_passive: float = 0.5,
        fit_angle: float = 20.0,
        oppose_force: float = 2.0,
        window: float = 0.5,
        evidence: float = 0.3,
        min_force: float = 1.0,
        min_speed: float = 0.02,
        assist: float = 1.0,
        release_force: float = 1.5,
        release_time: float = 0.2,
        release_window: float = 0.1,
        commit_oppose: float = 0.5,
        oppose_window: float | None = None,
        offer_time: float | None = None,
        min_guidance: float | None = None,
        detected_law: str | None = None,
        switch_by_fit: bool = False,
        commit_radius: float | None = None,
    ):
        if not isinstance(adaptation, TaskAdaptation):
            raise ConfigError(f"adaptation: expected a TaskAdaptation, found {type(adaptation).__name__}")
        if not 0.0 < h_guided <= h_passive < 1.0:
            raise ConfigError(f"h_guided, h_passive: expected 0 < h_guided <= h_passive < 1, found "
                              f"{h_guided!r}, {h_passive!r}")
        if not 0.0 < fit_angle < 90.0:
            raise ConfigError(f"fit_angle: expected an angle in (0, 90) degrees, found {fit_angle!r}")
        for name, v in (
            ("oppose_force", oppose_force),
            ("window", window),
            ("evidence", evidence),
            ("min_force", min_force),
            ("min_speed", min_speed),
            ("release_force", release_force),
            ("release_time", release_time),
            ("release_window", release_window),
            ("commit_oppose", commit_oppose),
            ("oppose_window", window if oppose_window is None else oppose_window),
            ("offer_time", 0.0 if offer_time is None else offer_time),
            ("min_guidance", 0.0 if min_guidance is None else min_guidance),
            ("commit_radius", 0.0 if commit_radius is None else commit_radius),
        ):
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"{name}: expected a number >= 0, found {v!r}")
        if not (math.isfinite(assist) and 0.0 < assist <= 1.0):
            raise ConfigError(f"assist: expected a share in (0, 1], found {assist!r}")
        if detected_law is not None and detected_law not in LAWS:
            raise ConfigError(f"detected_law: expected one of {LAWS} or None, found {detected_law!r}")
        if not isinstance(switch_by_fit, bool):
            raise ConfigError(f"switch_by_fit: expected true or false, found {switch_by_fit!r}")
        self.detected_law = detected_law
        self.switch_by_fit = switch_by_fit
        self.commit_radius = None if commit_radius is None else float(commit_radius)
        self._attractors = [None if a is None else a.tolist() for a in adaptation.attractors]
        self.adaptation = adaptation
        self.assist = float(assist)
        self.release_force = float(release_force)
        self.release_time = float(release_time)
        self.release_window = float(release_window)
        self.commit_oppose = float(commit_oppose)
        self.offer_time = None if offer_time is None else float(offer_time)
        self.min_guidance = None if min_guidance is None else float(min_guidance)
        self._rel_dt = math.nan
        self._rel_alpha = 1.0
        self.h_guided = float(h_guided)
        self.h_passive = float(h_passive)
        self.cos_fit = math.cos(math.radians(fit_angle))
        self.oppose_force = float(oppose_force)
        self.window = float(window)
        self.oppose_window = float(window if oppose_window is None else oppose_window)
        self.evidence = float(evidence)
        self.min_force = float(min_force)
        self.min_speed = float(min_speed)
        self._alpha_dt = math.nan
        self._alpha_val = self._oalpha_val = 1.0
        self.reset()

    # -- state ---------------------------------------------------------------------------------
    def reset(self, initial=None) -> TaskFitGate:
        self.adaptation.reset(initial)
        self._guided = False
        self._passive_ok = False
        self._cos = 0.0
        self._oppose = 0.0
        self._seen = 0.0
        k = len(self.adaptation.task_names)
        self._cand = [[0.0, 0.0, 0.0] for _ in range(k)]  # switch_by_fit: per task, since the detection
        self._winner = -1
        self.explained = True  # not guided: the robot runs its beliefs
        self.committed = True  # the beliefs it runs are its own (not an offer under the hand)
        self._f_lp = 0.0
        self._F_lp: list[float] = []
        self._along = 0.0
        self._light = 0.0
        self._offered = 0.0
        self._hand_time = 0.0
        self._off = 0.0
        self._bump = False
        self._prior: list[float] = []
        self.holding = self.adaptation.winner == 0
        self._out = [0.0] * (self.adaptation.dim or 0)
        return self

    @property
    def task_names(self) -> tuple[str, ...]:
        return self.adaptation.task_names

    @property
    def dim(self) -> int | None:
        return self.adaptation.dim

    @property
    def internal_beliefs(self) -> np.ndarray:
        """The adaptation's own beliefs."""
        return self.adaptation.beliefs

    @property
    def gate_open(self) -> bool:
        """Whether the robot runs its beliefs (not guided, guided below ``h_passive``, or explained)."""
        return (not self._passive_ok) or self.explained

    @property
    def offering(self) -> bool:
        """Whether an explained task is offered under the person's hand, not yet committed to."""
        return self._passive_ok and self.explained and not self.committed

    @property
    def beliefs(self) -> np.ndarray:
        """The effective beliefs: the null DS while the gate is closed, ``assist`` on the offered
        task (the rest on the null DS) until the robot commits."""
        if self.gate_open and not self.offering:
            return self.adaptation.beliefs
        b = np.zeros(len(self.adaptation.task_names))
        if self.gate_open:  # offering
            b += self.assist * self.adaptation.beliefs
            b[0] += 1.0 - self.assist
        else:
            b[0] = 1.0
        return b

    @property
    def winner(self) -> int:
        return int(np.argmax(self.beliefs))

    @property
    def active_task(self) -> str:
        return self.task_names[self.winner]

    @property
    def n_faults(self) -> int:
        return self.adaptation.n_faults

    # -- the step --------------------------------------------------------------------------------
    def step(
        self,
        x: npt.ArrayLike,
        x_dot_real: npt.ArrayLike,
        dt: float,
        *,
        h: float = 0.0,
        force: npt.ArrayLike | None = None,
    ) -> np.ndarray:
        """The task velocity for one tick (m/s), given h and the (bias-corrected) force of this tick."""
        xl = [float(a) for a in np.asarray(x, dtype=float).reshape(-1)]
        vl = [float(a) for a in np.asarray(x_dot_real, dtype=float).reshape(-1)]
        fl = None if force is None else [float(a) for a in np.asarray(force, dtype=float).reshape(-1)]
        ad = self.adaptation
        if ad.dim is None:
            ad.step(np.array(xl), np.array(vl), dt, update=False)   # learns the dimension
        return np.array(self._step_list(xl, vl, dt, h, fl))

    __call__ = step

    def _step_list(self, xl: list[float], vl: list[float], dt: float, h: float,
                   fl: list[float] | None) -> list[float]:
        """:meth:`step` on lists (the controller's fast path)."""
        guided = h >= self.h_guided
        if guided and not self._guided:  # a new guidance: fresh evidence
            self._cos, self._oppose, self._seen = 0.0, 0.0, 0.0
            self.explained = False
            self.committed = False
            self._winner = -1
            self._light = 0.0
            self._offered = 0.0
            self._F_lp = []                  # the low-pass starts at this guidance's first sample
            self._f_lp = self.release_force  # the hand is on: no let-go until the force says so
            self._along = 0.0
            self._hand_time = self._off = 0.0
            self._bump = False
            self._prior = list(self.adaptation._b)   # what a bump returns to
        if not guided and self._guided:
            if (self.offering and self._along < -self.commit_oppose
                    and not self._at_goal(xl, self.adaptation.winner)):
                self.explained = False    # h ends while a light force holds the offer back: decline
            if self._passive_ok and not self.explained:
                self.adaptation.reset(0)  # a detected guidance ends and no task explained it: hold
                self.holding = True
            self.committed = True         # explained at the end, or never detected: the beliefs hold
        was_passive = self._passive_ok
        self._passive_ok = guided and not self._bump and (h >= self.h_passive or self._passive_ok)
        if self._passive_ok and not was_passive:
            self._clear_candidates()  # the candidates' evidence starts when the robot follows the person
        self._guided = guided
        ad = self.adaptation
        law = self.detected_law if self._passive_ok else None
        xt = ad._step(xl, vl, dt, guided and not self._bump, law)
        w = ad.winner
        if guided:
            if w != self._winner:  # a new winner must show its fit anew
                self._cos, self._oppose, self._seen = 0.0, 0.0, 0.0
                self._winner = w
                self.committed = False
                self._offered = 0.0
            if fl is not None:
                hand_on = True
                bumps = self.min_guidance is not None
                if self.assist < 1.0 or bumps:  # the let-go test (commit = "offer" or "let-go")
                    self._lowpass_force(fl, ad._F[w] if w != 0 else None, dt)
                    on = self._f_lp >= self.release_force
                    if self.assist < 1.0:
                        hand_on = on
                    if bumps and self._bump_over(on, dt):
                        xt = ad._step(xl, vl, dt, False)   # the prior beliefs' field, this tick
                sample = None
                if w != 0 and hand_on and not self._bump:
                    sample = self._sample(ad._F[w], vl, fl)
                    self._measure(sample, dt)
                if self.switch_by_fit and self._passive_ok and hand_on and not self._bump:
                    j = self._switch_candidate(ad._F, vl, fl, dt, w, sample)
                    if j:  # another task explains the detected guidance, the winner does not
                        xt = self._take_over(j)
                        w = j
            self.explained = (
                w != 0
                and not self._bump
                and self._seen >= self.evidence
                and self._cos >= self.cos_fit
                and self._oppose <= self.oppose_force
            )
            if self.explained:
                self.holding = False
                if self.assist >= 1.0:
                    self.committed = True
                elif not self.committed:
                    self._light = self._light + dt if self._f_lp < self.release_force else 0.0
                    self._offered += dt
                    if (self.offer_time is not None and self._offered >= self.offer_time
                            and self._along >= -self.commit_oppose):
                        self.committed = True     # offered long enough, and not held back
                if not self.committed and self._light >= self.release_time:
                    if self._along >= -self.commit_oppose or self._at_goal(xl, w):  # let go: it carries on
                        self.committed = True
                    else:                                   # a light force holds the offer back
                        self._cos, self._oppose, self._seen = 0.0, 0.0, 0.0
                        self._clear_candidates()              # ... and every task's evidence
                        self.explained = False
                        self._light = 0.0
                        self._offered = 0.0
            else:
                self._light = 0.0
                self._offered = 0.0
                self.committed = False    # a task that explains it again is offered anew
        if not (self.gate_open and not self.holding):
            out = [0.0] * len(xt)
        elif self.offering:
            out = [self.assist * a for a in xt]
        else:
            out = xt
        self._out = out
        return out

    def _at_goal(self, xl: list[float], w: int) -> bool:
        """Whether the robot is within ``commit_radius`` of task ``w``'s attractor."""
        a = self._attractors[w] if 0 <= w < len(self._attractors) else None
        if self.commit_radius is None or a is None or len(a) != len(xl):
            return False
        return math.dist(xl, a) <= self.commit_radius

    def _bump_over(self, on: bool, dt: float) -> bool:
        """Count this guidance's hand-on time; True on the tick a bump ends (``min_guidance``): the
        gate was passive, no task explained the contact, the hand was on for less than
        ``min_guidance`` and has now been off for ``release_time``. The beliefs return to those
        before the contact."""
        if self._bump:
            if on:  # a new push while h is still up: a guidance again, with fresh evidence
                self._bump = False
                self._cos, self._oppose, self._seen = 0.0, 0.0, 0.0
                self._clear_candidates()
            return False
        if on:
            self._hand_time += dt
            self._off = 0.0
            return False
        self._off += dt
        if (self._passive_ok and not self.explained and self._off >= self.release_time
                and self._hand_time < self.min_guidance):
            self.adaptation._b = list(self._prior)
            self._bump = True
            self._passive_ok = False
            return True
        return False

    def _lowpass_force(self, F: list[float], f: list[float] | None, dt: float) -> None:
        """Low-pass the force vector (time constant ``release_window``, so sensor noise averages
        out) and keep its norm and its component along the field ``f`` (the let-go test)."""
        if not all(math.isfinite(a) for a in F):
            return
        if dt != self._rel_dt:
            self._rel_dt = dt
            self._rel_alpha = -math.expm1(-dt / self.release_window) if self.release_window > 0 else 1.0
        k = self._rel_alpha
        lp = self._F_lp
        if len(lp) != len(F):
            lp = self._F_lp = list(F)  # the first sample of a guidance starts the low-pass
        n = a_f = ff = 0.0
        for i, a in enumerate(F):
            li = lp[i] + k * (a - lp[i])
            lp[i] = li
            n += li * li
        if f is not None:
            for li, b in zip(lp, f, strict=True):
                a_f += li * b
                ff += b * b
        self._f_lp = math.sqrt(n)
        self._along = a_f / math.sqrt(ff) if ff > 1e-12 else 0.0

    def _sample(self, f: list[float], v: list[float], F: list[float]) -> tuple[float, float] | None:
        """This tick's cosine between the motion and the field ``f`` and the force against it, or
        None if the person does not push or the robot does not move (no evidence)."""
        ff = vv = FF = vf = Ff = 0.0
        for fi, vi, Fi in zip(f, v, F, strict=True):
            ff += fi * fi
            vv += vi * vi
            FF += Fi * Fi
            vf += vi * fi
            Ff += Fi * fi
        fmin, vmin = self.min_force, self.min_speed
        if not (ff > 1e-12 and FF >= fmin * fmin and vv >= vmin * vmin):
            return None
        if not math.isfinite(FF + vv):
            return None
        nf = math.sqrt(ff)
        return vf / (math.sqrt(vv) * nf), -Ff / nf

    def _measure(self, s: tuple[float, float] | None, dt: float) -> None:
        """Add the winner's sample of this tick (:meth:`_sample`; None: no evidence) to its averages."""
        if s is None:
            return
        cos, oppose = s
        if self._seen == 0.0:
            self._cos, self._oppose = cos, oppose
        else:
            a, ao = self._alphas(dt)
            self._cos += a * (cos - self._cos)
            self._oppose += ao * (oppose - self._oppose)
        self._seen += dt

    def _clear_candidates(self) -> None:
        """Forget every task's averages of ``switch_by_fit``."""
        for c in self._cand:
            c[0] = c[1] = c[2] = 0.0

    def _switch_candidate(self, F: list[list[float]], v: list[float], force: list[float], dt: float,
                          w: int, w_sample: tuple[float, float] | None) -> int:
        """``switch_by_fit``: update every task's averages since the detection (the winner ``w``'s
        sample of this tick, ``w_sample``, already taken); return the task (index) that explains
        the guidance best if the winner does not, else 0."""
        a, ao = self._alphas(dt)
        ev, cfit, ofit = self.evidence, self.cos_fit, self.oppose_force
        best, best_cos = 0, cfit
        for i in range(1, len(F)):
            c = self._cand[i]
            s = w_sample if i == w else self._sample(F[i], v, force)
            if s is not None:
                if c[2] == 0.0:
                    c[0], c[1] = s
                else:
                    c[0] += a * (s[0] - c[0])
                    c[1] += ao * (s[1] - c[1])
                c[2] += dt
            if c[2] >= ev and c[0] >= best_cos and c[1] <= ofit:
                best, best_cos = i, c[0]
        if best == 0 or best == w:
            return 0
        if w != 0 and self._seen >= ev and self._cos >= cfit and self._oppose <= ofit:
            return 0  # the winner explains it: no switch
        return best

    def _take_over(self, j: int) -> list[float]:
        """Task ``j`` takes the guidance over (``switch_by_fit``): the adaptation's beliefs become 1
        on it, its averages since the detection become the winner's, and it is offered anew.
        Returns its field, this tick's task velocity."""
        ad = self.adaptation
        ad._b = [0.0] * len(ad._b)
        ad._b[j] = 1.0
        ad._out = list(ad._F[j])
        self._winner = j
        self._cos, self._oppose, self._seen = self._cand[j]
        self.committed = False
        self._offered = 0.0
        return ad._out

    def _alphas(self, dt: float) -> tuple[float, float]:
        """The averages' smoothing factors for a step ``dt``: the angle's, the opposing force's."""
        if dt != self._alpha_dt:
            self._alpha_dt = dt
            self._alpha_val = -math.expm1(-dt / self.window) if self.window > 0 else 1.0
            ow = self.oppose_window
            self._oalpha_val = -math.expm1(-dt / ow) if ow > 0 else 1.0
        return self._alpha_val, self._oalpha_val

    @property
    def desired_velocity(self) -> np.ndarray:
        return np.array(self._out)

    def __repr__(self) -> str:
        state = "hold" if self.holding else ("open" if self.gate_open else "closed")
        return f"TaskFitGate({self.adaptation!r}; {state})"
