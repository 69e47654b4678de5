"""The simulated person of a UR5 session.

A person guides the tool toward what it wants. It acts on the
simulated UR5 only through :meth:`~lfd_ds.robots.ur5.UR5Sim.apply_external_force` (a callable evaluated
every physics step, so a 10 ms impact is simulated exactly): the robot's controller feels them
through the wrist F/T sensor and nothing else. The person's intent never reaches the controller.

The person (:class:`SimulatedPerson`)
-------------------------------------
A closed-loop model of a hand guiding a tool, with a state machine::

    idle -> engaging -> pushing -> releasing -> watching -> done
                ^                                  |
                +------------ re-engage -----------+

* **Intent.** The person wants the tool at ``goal`` (a task's attractor), optionally via
  intermediate ``via`` points. Its wanted velocity is ``v_h = sat(k (w - x), v_pref)`` toward the
  current waypoint ``w`` (no slow-down at a via point), a PD law on the position error with a
  saturated position term.
* **Force.** ``F = e(t) * lowpass_tau(sat(K (v_h - x'), F_max))``: velocity tracking with gain K,
  saturated at ``F_max`` (15-20 N, a comfortable guiding force), through a first-order lag (the
  hand's force bandwidth, ``tau`` = 50 ms), times a contact envelope ``e(t)`` that ramps from 0 to 1
  over ``ramp_up`` when the hand takes the tool and back to 0 over ``ramp_down`` when it lets go.
  The shape of the law is that of the simulated humans of Khoramshahi & Billard (2020), eqs. 11, 43
  and 46 (a PD or velocity-tracking force with a saturation); the numbers are ours.
* **Letting go** (the hand feels the robot take over): for ``takeover_time`` the robot moves toward
  the goal (``cos(x', g - x) > takeover_cos``, speed above ``takeover_speed``) and keeps up with the
  person (speed at least ``takeover_keep_up`` times ``|v_h|``) while the force the person needs
  stays below ``takeover_force``: the robot does the job and the hand only rides along. A robot
  that is merely dragged (x_t' = 0, an admittance ``D_a``) settles at ``K / (K + D_a)`` of the
  wanted speed (0.67 for K = 120, D_a = 60) with ``K D_a v_h / (K + D_a)`` of force (7 N at
  0.18 m/s), and lower and harder when its task pulls the other way, so the test tells a proactive
  robot from a passive one. The person also lets go once the tool
  is on the goal (it did the job itself), or gives up after ``give_up_after`` seconds.
* **Impatient** (the partial demonstration of Fig. 13, t = 31 s): on the first engagement the
  person lets go as soon as the robot carries the tool, on its own, toward the *current* waypoint
  (heading cosine above ``impatient_cos``, light force), before the robot has shown where it is
  going in the end.
* **Watching.** With the hand off, the person checks the robot: heading away from the goal
  (``cos < wrong_cos`` for ``wrong_time``) or stalled off the goal for ``stall_time`` means it got
  the task wrong, and the person re-engages, now pushing straight to the goal and patiently. Once
  the tool is within ``goal_radius`` of the goal the person is done.

The person perceives the true robot state (as a person sees and feels it), at the control rate.

The disturbances (impacts, vibration) live in :mod:`lfd_ds.actors.disturbances`.

References
----------
M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to human
guidance in physical human-robot interaction", Autonomous Robots 44, 1411-1429, 2020.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy.typing as npt

from lfd_ds._vec3 import clamp3, point3, unit3
from lfd_ds.errors import ConfigError

__all__ = [
    "PersonParams",
    "SimulatedPerson",
    "STATES",
    "PROFILES",
    "RELEASES",
    "person_params",
]

_MAY_BE_ZERO = {"hesitation_period", "oscillation", "conflict_time", "conflict_angle"}

#: How a person lets go: once the robot takes over (``"recognised"``), as soon as the robot heads
#: for the current waypoint on its own (``"impatient"``, a partial demonstration), only on the goal
#: (``"goal"``: the person never hands over), or a number: abruptly, that many seconds after the
#: first contact, for good.
RELEASES = ("recognised", "impatient", "goal")

#: Names of the person's states, indexed by :attr:`SimulatedPerson.state`.
STATES = ("idle", "engaging", "pushing", "releasing", "watching", "done")
IDLE, ENGAGING, PUSHING, RELEASING, WATCHING, DONE = range(6)
#: Ramp-down of an abrupt let-go (s).
ABRUPT_RAMP = 0.05


@dataclass(frozen=True)
class PersonParams:
    """How a simulated person guides (SI units; defaults are a calm adult guiding a tool).

    Attributes
    ----------
    max_force : float
        Saturation of the hand force ``F_max`` (N).
    gain : float
        Velocity-tracking gain K (N s/m).
    preferred_speed : float
        ``v_pref``, the speed the person wants to move the tool at (m/s).
    approach_gain : float
        ``k`` of ``v_h = sat(k (g - x), v_pref)`` near the goal (1/s).
    force_time_constant : float
        First-order lag of the hand force (s).
    ramp_up, ramp_down : float
        Duration of the contact envelope's rise and fall (s).
    waypoint_radius : float
        A via point counts as passed within this distance (m).
    goal_radius : float
        The tool is "on the goal" within this distance (m).
    takeover_force, takeover_cos, takeover_speed, takeover_time, takeover_keep_up : float
        Letting-go test (N, cosine, m/s, s, fraction of ``|v_h|``): see the module docstring.
    impatient_cos : float
        Heading cosine that satisfies an impatient person (toward its current waypoint).
    wrong_cos, wrong_time : float
        Watching: the robot heads wrong when ``cos(x', g - x)`` stays below this for this long.
    stall_speed, stall_time : float
        Watching: a robot slower than this (m/s) for this long (s), off the goal, has stalled.
    give_up_after : float
        Longest guidance, from the first contact (s); then the person lets go for good.
    max_engagements : int
        Most engagements per guidance.
    hesitation_period, hesitation_duty, hesitation_depth : float
        A hesitant hand pushes in bursts: within each period (s) it pushes for the duty fraction
        and eases to ``depth`` times its force for the rest (0 period: no hesitation).
    oscillation, oscillation_hz : float
        An oscillatory hand adds ``oscillation`` N of push-pull at ``oscillation_hz`` along its
        initial direction to the goal (0: none).
    conflict_time, conflict_angle : float
        A conflicting person first heads, for ``conflict_time`` s after the first contact, toward
        a decoy: the goal's direction turned by ``conflict_angle`` degrees about the vertical
        (0 time: no conflict).
    """

    max_force: float = 18.0
    gain: float = 120.0
    preferred_speed: float = 0.18
    approach_gain: float = 3.0
    force_time_constant: float = 0.05
    ramp_up: float = 0.25
    ramp_down: float = 0.2
    waypoint_radius: float = 0.04
    goal_radius: float = 0.02
    takeover_force: float = 5.0
    takeover_cos: float = 0.9
    takeover_speed: float = 0.04
    takeover_time: float = 0.3
    takeover_keep_up: float = 0.8
    impatient_cos: float = 0.8
    wrong_cos: float = 0.5
    wrong_time: float = 0.5
    stall_speed: float = 0.01
    stall_time: float = 1.0
    give_up_after: float = 12.0
    max_engagements: int = 4
    hesitation_period: float = 0.0
    hesitation_duty: float = 0.6
    hesitation_depth: float = 0.2
    oscillation: float = 0.0
    oscillation_hz: float = 2.0
    conflict_time: float = 0.0
    conflict_angle: float = 90.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "max_engagements":
                if not (isinstance(v, int) and v >= 1):
                    raise ConfigError(f"PersonParams.max_engagements: expected an integer >= 1, found {v!r}")
                continue
            if f.name in _MAY_BE_ZERO:
                if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                    raise ConfigError(f"PersonParams.{f.name}: expected a finite number >= 0, found {v!r}")
                continue
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"PersonParams.{f.name}: expected a positive finite number, found {v!r}")
        for name in ("takeover_cos", "impatient_cos", "wrong_cos"):
            if not getattr(self, name) < 1.0:
                raise ConfigError(f"PersonParams.{name}: expected a cosine in (0, 1), "
                                  f"found {getattr(self, name)!r}")
        for name in ("hesitation_duty", "hesitation_depth"):
            if not 0.0 < getattr(self, name) <= 1.0:
                raise ConfigError(f"PersonParams.{name}: expected a fraction in (0, 1], "
                                  f"found {getattr(self, name)!r}")

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: The guiding people of the scenarios: per profile, nominal parameters and the ranges a seed
#: draws from (uniform), for ``max_force`` (N), ``gain`` (N s/m), ``preferred_speed`` (m/s),
#: ``ramp_up`` and ``ramp_down`` (s), always in that order; then the profile's own fixed traits.
#: The nominal adult guides with 15-20 N (Sec. 6.3 of Khoramshahi & Billard 2020 shows forces of
#: this order); the styles follow the synthetic-human profiles of variable-admittance studies
#: (nominal, hesitant, oscillatory, conflicting; Jahani Moghaddam & Arrichiello 2026). The
#: numbers are ours.
PROFILES: dict[str, dict] = {
    "nominal": {"ranges": {"max_force": (18.0, 15.0, 20.0), "gain": (120.0, 100.0, 140.0),
                           "preferred_speed": (0.18, 0.15, 0.21), "ramp_up": (0.25, 0.2, 0.35),
                           "ramp_down": (0.2, 0.15, 0.3)}, "traits": {}},
    "weak": {"ranges": {"max_force": (6.0, 5.0, 8.0), "gain": (120.0, 100.0, 140.0),
                        "preferred_speed": (0.15, 0.12, 0.18), "ramp_up": (0.3, 0.25, 0.4),
                        "ramp_down": (0.2, 0.15, 0.3)}, "traits": {}},
    "strong": {"ranges": {"max_force": (35.0, 30.0, 40.0), "gain": (200.0, 160.0, 240.0),
                          "preferred_speed": (0.22, 0.19, 0.25), "ramp_up": (0.15, 0.1, 0.2),
                          "ramp_down": (0.15, 0.1, 0.2)}, "traits": {}},
    "hesitant": {"ranges": {"max_force": (14.0, 12.0, 16.0), "gain": (100.0, 80.0, 120.0),
                            "preferred_speed": (0.10, 0.08, 0.12), "ramp_up": (0.4, 0.3, 0.5),
                            "ramp_down": (0.25, 0.2, 0.3)},
                 "traits": {"hesitation_period": 0.8, "hesitation_duty": 0.6, "hesitation_depth": 0.2}},
    "oscillatory": {"ranges": {"max_force": (18.0, 15.0, 20.0), "gain": (120.0, 100.0, 140.0),
                               "preferred_speed": (0.16, 0.13, 0.19), "ramp_up": (0.25, 0.2, 0.35),
                               "ramp_down": (0.2, 0.15, 0.3)},
                    "traits": {"oscillation": 6.0, "oscillation_hz": 2.5}},
    "conflicting": {"ranges": {"max_force": (18.0, 15.0, 20.0), "gain": (120.0, 100.0, 140.0),
                               "preferred_speed": (0.16, 0.13, 0.19), "ramp_up": (0.25, 0.2, 0.35),
                               "ramp_down": (0.2, 0.15, 0.3)},
                    "traits": {"conflict_time": 0.8, "conflict_angle": 90.0}},
}


def person_params(profile: str = "nominal", rng=None, **fixed) -> PersonParams:
    """The :class:`PersonParams` of a profile (:data:`PROFILES`).

    Parameters
    ----------
    profile : str
    rng : numpy.random.Generator, optional
        Draw ``max_force``, ``gain``, ``preferred_speed``, ``ramp_up``, ``ramp_down`` uniformly in
        the profile's ranges (five draws, in that order); None: the nominal values.
    **fixed
        Parameters given explicitly (e.g. ``max_force=5.0``): used as they are, not drawn (the draw
        still happens, so the other draws stay the same).
    """
    try:
        spec = PROFILES[profile]
    except KeyError:
        raise ConfigError(f"profile: expected one of {sorted(PROFILES)}, found {profile!r}") from None
    values = {}
    for name, (nominal, lo, hi) in spec["ranges"].items():
        values[name] = nominal if rng is None else float(rng.uniform(lo, hi))
    return PersonParams(**{**values, **spec["traits"], **fixed})


@dataclass
class _Timer:
    """Time a condition has held continuously (s)."""

    held: float = 0.0

    def update(self, cond: bool, dt: float) -> float:
        self.held = self.held + dt if cond else 0.0
        return self.held


class SimulatedPerson:
    """A person guiding the tool to ``goal`` (closed loop; see the module docstring).

    Parameters
    ----------
    goal : array-like, shape (3,)
        Where the person wants the tool (m, base frame).
    start_time : float
        When the hand takes the tool (s, simulation time).
    via : sequence of array-like, shape (3,), optional
        Waypoints before the goal (m), only on the first engagement.
    impatient : bool
        Let go on the first engagement as soon as the robot heads toward the current waypoint on its
        own (a partial demonstration); the same as ``release="impatient"``.
    params : PersonParams, optional
    release : {"recognised", "impatient", "goal"} or float
        How the person lets go (:data:`RELEASES`); a number: abruptly (over 50 ms), that many
        seconds after the first contact (or on the goal, if sooner), and for good; such a person
        does not give up after ``give_up_after``.

    Attributes
    ----------
    events : list of (float, str)
        ``(time, what)`` with ``what`` in ``"contact"`` (the hand takes the tool), ``"release"`` (the
        person decides to let go; the force ramps down), ``"let-go"`` (no contact any more),
        ``"re-engage"``, ``"done"``, ``"gave-up"``; and why it let go (``"takeover"``,
        ``"on-goal"``, ``"impatient"``, ``"tired"``, ``"abrupt"``) just before ``"release"``.
    """

    #: A :class:`~lfd_ds.actors.base.ForceSource` of three components that perceives the robot.
    dim = 3
    state_dependent = True

    def __init__(self, goal: npt.ArrayLike, start_time: float, *, via: Sequence[npt.ArrayLike] = (),
                 impatient: bool = False, params: PersonParams | None = None,
                 release: str | float = "recognised"):
        self.goal = point3("goal", goal)
        self.via = tuple(point3(f"via[{i}]", w) for i, w in enumerate(via))
        st = float(start_time)
        if not (math.isfinite(st) and st >= 0):
            raise ConfigError(f"start_time: expected a finite time >= 0 (s), found {start_time!r}")
        self.start_time = st
        self.params = PersonParams() if params is None else params
        if not isinstance(self.params, PersonParams):
            raise ConfigError(f"params: expected PersonParams, found {type(params).__name__}")
        if isinstance(release, str):
            if release not in RELEASES:
                raise ConfigError(f"release: expected one of {RELEASES} or a time (s), found {release!r}")
            self.release_after = None
        else:
            r = float(release)
            if not (math.isfinite(r) and r > 0):
                raise ConfigError(f"release: expected one of {RELEASES} or a time > 0 (s), found {release!r}")
            self.release_after = r
        self.release = release
        self.impatient = bool(impatient) or release == "impatient"
        self.hands_over = release not in ("goal",) and self.release_after is None
        self.reset()

    def reset(self) -> None:
        """Back to idle, before the first contact."""
        self.state = IDLE
        self.events: list[tuple[float, str]] = []
        self.engagements = 0
        self._ramp_down = self.params.ramp_down
        self.envelope = 0.0
        self.force = [0.0, 0.0, 0.0]
        self._filtered = [0.0, 0.0, 0.0]
        self._waypoints: list[tuple[float, float, float]] = []
        self._impatient_now = False
        self._t_prev: float | None = None
        self._t_state = 0.0
        self._env_release = 0.0
        self._takeover = _Timer()
        self._ongoal = _Timer()
        self._decoy: tuple[float, float, float] | None = None
        self._push_dir = (0.0, 0.0, 0.0)
        self._wrong = _Timer()
        self._stall = _Timer()
        self.first_contact: float | None = None
        self.last_let_go: float | None = None
        self.finished_at: float | None = None
        self.succeeded = False

    # -- queries -------------------------------------------------------------------------
    @property
    def in_contact(self) -> bool:
        """Whether the hand is on the tool."""
        return self.state in (ENGAGING, PUSHING, RELEASING)

    @property
    def done(self) -> bool:
        return self.state == DONE

    @property
    def state_name(self) -> str:
        return STATES[self.state]

    def _conflicting(self, t: float) -> bool:
        return (self._decoy is not None and self.first_contact is not None
                and t - self.first_contact < self.params.conflict_time)

    def wanted_velocity(self, x: Sequence[float], t: float | None = None) -> list[float]:
        """``v_h`` at ``x`` (m/s): toward the current waypoint at ``v_pref``, slowing near the goal
        (toward the decoy while a conflicting person is still of two minds at time ``t``)."""
        p = self.params
        if t is not None and self._conflicting(t):
            e = [self._decoy[i] - x[i] for i in range(3)]
            u, _ = unit3(e)
            return [u[0] * p.preferred_speed, u[1] * p.preferred_speed, u[2] * p.preferred_speed]
        w = self._waypoints[0] if self._waypoints else self.goal
        e = [w[0] - x[0], w[1] - x[1], w[2] - x[2]]
        if len(self._waypoints) > 1:               # a via point: go through it at full speed
            u, _ = unit3(e)
            return [u[0] * p.preferred_speed, u[1] * p.preferred_speed, u[2] * p.preferred_speed]
        k = p.approach_gain
        return clamp3([k * e[0], k * e[1], k * e[2]], p.preferred_speed)

    # -- the loop ------------------------------------------------------------------------
    def update(self, t: float, x: Sequence[float], v: Sequence[float]) -> list[float]:
        """Perceive the robot at time ``t`` and return the hand force for the next period.

        Parameters
        ----------
        t : float
            Simulation time (s).
        x, v : sequence of 3 floats
            True TCP position (m) and velocity (m/s).

        Returns
        -------
        list of 3 floats
            The force (N, base frame) the hand applies at the TCP until the next call.
        """
        dt = 0.0 if self._t_prev is None else max(0.0, t - self._t_prev)
        self._t_prev = t
        p = self.params
        s = self.state
        if s == IDLE:
            if t >= self.start_time - 1e-9:
                self._engage(t, x, v, first=True)
            else:
                return self._no_force()
        elif s == WATCHING:
            self._watch(t, x, v, dt)
        elif s == DONE:
            return self._no_force()
        if not self.in_contact:
            return self._no_force()
        # desired force: velocity tracking, saturated, through the hand's lag
        vh = self.wanted_velocity(x, t)
        cmd = clamp3([p.gain * (vh[i] - v[i]) for i in range(3)], p.max_force)
        hand = self._styled(t, cmd)
        a = -math.expm1(-dt / p.force_time_constant)
        self._filtered = [f + a * (c - f) for f, c in zip(self._filtered, hand, strict=True)]
        if self.state == ENGAGING:
            self.envelope = min(1.0, (t - self._t_state) / p.ramp_up)
            if self.envelope >= 1.0:
                self.state = PUSHING
        if self.state == PUSHING:
            self._push(t, x, v, cmd, dt)
        if self.state == RELEASING:
            self.envelope = self._env_release * max(0.0, 1.0 - (t - self._t_state) / self._ramp_down)
            if self.envelope <= 0.0:
                self.envelope = 0.0
                self.state = WATCHING
                self.last_let_go = t
                self.events.append((t, "let-go"))
                self._wrong.held = self._stall.held = 0.0
                return self._no_force()
        e = self.envelope
        self.force = [e * f for f in self._filtered]
        return list(self.force)

    def __call__(self, t: float, x: Sequence[float], x_dot: Sequence[float]) -> list[float]:
        """:meth:`update` (the :class:`~lfd_ds.actors.base.ForceSource` protocol)."""
        return self.update(t, x, x_dot)

    def _styled(self, t: float, cmd: list[float]) -> list[float]:
        """The hand's force after its style: bursts of a hesitant hand, push-pull of an oscillatory one."""
        p = self.params
        c = self.first_contact if self.first_contact is not None else t
        out = cmd
        if p.hesitation_period > 0.0:
            phase = ((t - c) % p.hesitation_period) / p.hesitation_period
            if phase >= p.hesitation_duty:
                out = [p.hesitation_depth * a for a in out]
        if p.oscillation > 0.0:
            w = p.oscillation * math.sin(2.0 * math.pi * p.oscillation_hz * (t - c))
            u = self._push_dir
            out = [out[0] + w * u[0], out[1] + w * u[1], out[2] + w * u[2]]
        return out

    def _no_force(self) -> list[float]:
        self.force = [0.0, 0.0, 0.0]
        return [0.0, 0.0, 0.0]

    def _engage(self, t: float, x, v, first: bool) -> None:
        p = self.params
        self.engagements += 1
        self.state = ENGAGING
        self._t_state = t
        self.envelope = 0.0
        if first:
            self.first_contact = t
            self.events.append((t, "contact"))
            self._waypoints = [*self.via, self.goal]
            self._impatient_now = self.impatient
            g = self._waypoints[0]
            self._push_dir = tuple(unit3([g[0] - x[0], g[1] - x[1], g[2] - x[2]])[0])
            if p.conflict_time > 0.0:
                a = math.radians(p.conflict_angle)
                d = [g[0] - x[0], g[1] - x[1], g[2] - x[2]]
                c, s = math.cos(a), math.sin(a)
                turned = (c * d[0] - s * d[1], s * d[0] + c * d[1], d[2])
                self._decoy = (x[0] + turned[0], x[1] + turned[1], x[2] + turned[2])
        else:
            self.events.append((t, "re-engage"))
            self._waypoints = [self.goal]
            self._impatient_now = False
        vh = self.wanted_velocity(x, t)
        self._filtered = clamp3([p.gain * (vh[i] - v[i]) for i in range(3)], p.max_force)
        self._takeover.held = self._ongoal.held = 0.0

    def _release(self, t: float, why: str) -> None:
        self.events.append((t, why))
        self.events.append((t, "release"))
        self.state = RELEASING
        self._t_state = t
        self._env_release = self.envelope
        self._ramp_down = ABRUPT_RAMP if why == "abrupt" else self.params.ramp_down

    def _push(self, t: float, x, v, cmd: list[float], dt: float) -> None:
        p = self.params
        if self.release_after is not None and t - self.first_contact >= self.release_after:
            self._release(t, "abrupt")
            self.engagements = p.max_engagements            # gone for good
            return
        while len(self._waypoints) > 1:                      # passed a via point?
            w = self._waypoints[0]
            if math.dist(w, x) < p.waypoint_radius:
                self._waypoints.pop(0)
                self.events.append((t, "via"))
            else:
                break
        target = self._waypoints[0] if self._impatient_now else self.goal
        u, _ = unit3([target[0] - x[0], target[1] - x[1], target[2] - x[2]])
        vu, speed = unit3(v)
        cos = vu[0] * u[0] + vu[1] * u[1] + vu[2] * u[2]
        need = math.sqrt(cmd[0] ** 2 + cmd[1] ** 2 + cmd[2] ** 2)
        limit = p.impatient_cos if self._impatient_now else p.takeover_cos
        vh = self.wanted_velocity(x, t)
        keep_up = speed >= p.takeover_keep_up * math.sqrt(vh[0] ** 2 + vh[1] ** 2 + vh[2] ** 2)
        moving = speed > p.takeover_speed and cos > limit and keep_up and not self._conflicting(t)
        light = need < p.takeover_force
        hands_over = self.hands_over or self._impatient_now
        if self._takeover.update(moving and light and hands_over, dt) >= p.takeover_time:
            self._release(t, "impatient" if self._impatient_now else "takeover")
            return
        if self._ongoal.update(self._on_goal(x), dt) >= p.takeover_time:
            self._release(t, "on-goal")
            return
        # a person told when to let go (release = seconds) holds on until then, however long
        if (self.release_after is None and self.first_contact is not None
                and t - self.first_contact >= p.give_up_after):
            self._release(t, "tired")
            self.engagements = p.max_engagements            # no re-engagement after giving up

    def _on_goal(self, x) -> bool:
        """Whether the tool is where the person wants it (a person who also turns it checks that too)."""
        return math.dist(self.goal, x) < self.params.goal_radius

    def _watch(self, t: float, x, v, dt: float) -> None:
        p = self.params
        g = self.goal
        d = math.dist(g, x)
        if d < p.goal_radius:
            self.state = DONE
            self.finished_at = t
            self.succeeded = True
            self.events.append((t, "done"))
            return
        if self.engagements >= p.max_engagements or (
                self.first_contact is not None and t - self.first_contact >= p.give_up_after):
            self.state = DONE
            self.finished_at = t
            self.events.append((t, "gave-up"))
            return
        u, _ = unit3([g[0] - x[0], g[1] - x[1], g[2] - x[2]])
        vu, speed = unit3(v)
        cos = vu[0] * u[0] + vu[1] * u[1] + vu[2] * u[2]
        wrong = self._wrong.update(speed > 0.5 * p.takeover_speed and cos < p.wrong_cos, dt)
        stalled = self._stall.update(speed < p.stall_speed and d > 3 * p.goal_radius, dt)
        if wrong >= p.wrong_time or stalled >= p.stall_time:
            self._engage(t, x, v, first=False)

    def __repr__(self) -> str:
        return (f"SimulatedPerson(goal={list(self.goal)}, start_time={self.start_time}, via={len(self.via)}, "
                f"impatient={self.impatient}, state={self.state_name!r})")
