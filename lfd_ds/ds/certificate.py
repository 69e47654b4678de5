"""Lyapunov certificate of a mixture of linear DS: ``check_stability(model) -> StabilityReport``.

For ``f(x) = sum_k gamma_k(x) (A_k x + b_k)`` with gamma a convex combination, the
quadratic ``V(x) = (x - x*)^T P (x - x*)`` proves global asymptotic stability of x* when

1. P is symmetric positive definite,
2. every ``A_k^T P + P A_k <= -m I`` for a margin m > 0, and
3. every ``b_k = -A_k x*``,

because then ``dV/dt = sum_k gamma_k (x - x*)^T (A_k^T P + P A_k) (x - x*) <= -m |x - x*|^2``
(Khansari-Zadeh & Billard 2011 [1]_, Theorem 1, with P = I; Figueroa & Billard 2018 [2]_
for a general P). Those three are checked exactly (eigenvalues, residuals). Two
numerical checks then test the *implementation* that will drive the robot:

4. ``dV/dt < 0`` at seeded random points near the data (the data box grown by half its
   extent on every side) and far from it (10, 1e3 and 1e6 extents from x*, where the
   posteriors are at their most extreme), evaluated through the model's own ``predict``
   (saturation included) and finite everywhere;
5. rollouts reach the ball of radius ``tol`` = 1 % of the data extent around x*:

   * from the demonstration starts within the *practical* horizon, 20 times the data's
     time scale (the longest demonstration, or extent over median speed): the model must
     reproduce its task in reasonable time;
   * from seeded random points in that box within the *guaranteed* horizon: twice the
     time in which the certified decay rate ``dV/dt <= -(m / lambda_max(P)) V`` brings V
     below ``lambda_min(P) tol^2`` (m the smallest LMI margin). Between the data the
     blend of the local systems can be slow (rates near ``epsilon``) where the data
     itself barely approaches x*; the report says how many random points also made it
     within the practical horizon.

   The integrator is explicit Euler with a per-point step of at most 5 % of the distance
   to x* over the speed, and at most 1/2000 of the horizon, shortened where a step would
   not decrease V (see :func:`rollout_to_attractor`: plain Euler chatters across the
   boundary between stiff components and can then drift away, which the flow does not).

The margin required by check 2 is half the model's ``epsilon`` (the margin it was
trained with; solvers meet it to about 1e-8), or any strictly negative eigenvalue for a
model that does not state one.

References
----------
.. [1] S. M. Khansari-Zadeh and A. Billard, "Learning stable nonlinear dynamical systems
   with Gaussian mixture models", IEEE T-RO 27(5), 943-957, 2011.
.. [2] N. Figueroa and A. Billard, "A physically-consistent Bayesian non-parametric
   mixture model for dynamical system learning", CoRL 2018, PMLR 87:927-946.
"""

from __future__ import annotations

import hashlib
import inspect
import json
from dataclasses import asdict, dataclass, field

import numpy as np
import numpy.typing as npt

from lfd_ds._io import to_jsonable
from lfd_ds.ds.gmm_ds import GMMDS
from lfd_ds.errors import DataError

__all__ = ["StabilityReport", "CheckResult", "check_stability", "certificate_fingerprint", "current_report",
           "rollout_to_attractor"]

FAR_RADII = (10.0, 1e3, 1e6)     # in data extents from the attractor
TOL_FRACTION = 0.01              # convergence ball: 1 % of the data extent
HORIZON_FACTOR = 20.0            # practical horizon: 20 data time scales
STEP_FRACTION = 0.05             # Euler step: at most 5 % of the distance to x*


@dataclass
class CheckResult:
    """One line of the certificate: what was checked, whether it passed, the figures."""

    name: str
    passed: bool
    detail: str


@dataclass
class StabilityReport:
    """Result of :func:`check_stability`.

    Attributes
    ----------
    certified : bool
        All checks passed.
    checks : list of CheckResult
    n_components, dim : int
    P_eigenvalues : list of float
    lmi_max_eigenvalues : list of float
        Per component, the largest eigenvalue of ``A_k^T P + P A_k`` (1/s).
    lmi_margins : list of float
        Per component, ``-lmi_max_eigenvalues[k]``.
    required_margin : float
    equilibrium_residuals : list of float
        Per component, ``|A_k x* + b_k|`` (velocity units).
    equilibrium_tolerance : float
    sampled : dict
        The dV/dt check: point counts, worst ``(dV/dt) / V`` (1/s) near and far.
    rollouts : dict
        Tolerance, the practical and guaranteed horizons (s), counts of rollouts from the
        demonstration starts and from random points that converged, longest times.
    scale : dict
        ``extent`` and ``time_scale_s`` the checks were scaled with.
    seed : int or None
    fingerprint : str
        SHA-256 of everything the checks depended on (the field, the training scales, the
        check options): a report whose fingerprint matches :func:`certificate_fingerprint`
        still holds for the model (see :func:`current_report`).
    """

    certified: bool
    checks: list[CheckResult]
    n_components: int
    dim: int
    P_eigenvalues: list[float] = field(default_factory=list)
    lmi_max_eigenvalues: list[float] = field(default_factory=list)
    lmi_margins: list[float] = field(default_factory=list)
    required_margin: float = 0.0
    equilibrium_residuals: list[float] = field(default_factory=list)
    equilibrium_tolerance: float = 0.0
    sampled: dict = field(default_factory=dict)
    rollouts: dict = field(default_factory=dict)
    scale: dict = field(default_factory=dict)
    seed: int | None = None
    fingerprint: str = ""

    @property
    def ok(self) -> bool:
        """Alias of :attr:`certified`."""
        return self.certified

    def __bool__(self) -> bool:
        return self.certified

    def failures(self) -> str:
        """The failed checks, one clause each ('' when certified)."""
        return "; ".join(f"{c.name}: {c.detail}" for c in self.checks if not c.passed)

    def summary(self) -> str:
        """Readable multi-line report."""
        head = "CERTIFIED" if self.certified else "NOT CERTIFIED"
        lines = [f"stability certificate: {head} (K={self.n_components}, d={self.dim}, seed {self.seed})"]
        for c in self.checks:
            lines.append(f"  [{'ok' if c.passed else 'FAIL'}] {c.name}: {c.detail}")
        if self.lmi_max_eigenvalues:
            per = ", ".join(f"{k + 1}: {v:.3g}" for k, v in enumerate(self.lmi_max_eigenvalues))
            lines.append(f"         largest eigenvalue of A_k^T P + P A_k per component: {per}")
        return "\n".join(lines)

    __str__ = summary

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return asdict(self)


def _parts(model):
    ds = model if isinstance(model, GMMDS) else getattr(model, "ds_", None)
    if not isinstance(ds, GMMDS):
        raise DataError(f"check_stability: expected a fitted SEDS model or a GMMDS, "
                        f"found {type(model).__name__}")
    training = getattr(model, "training_", None) or {}
    epsilon = getattr(model, "epsilon", None)
    return ds, training, epsilon


def certificate_fingerprint(model, **options) -> str:
    """SHA-256 of what :func:`check_stability` with ``options`` looks at for ``model``.

    The field's arrays (attractor, priors, means, covariances, A, b, P, max_speed), the
    training scales and starts, ``epsilon`` and the check options. Any change to one of them
    (an edited matrix, other options) gives another fingerprint. Options not given take
    :func:`check_stability`'s defaults.
    """
    bound = _CHECK_SIGNATURE.bind(model, **options)
    bound.apply_defaults()
    options = {k: v for k, v in bound.arguments.items() if k != "model"}
    ds, training, epsilon = _parts(model)
    content = {"ds": [ds.attractor, ds.priors, ds.means, ds.covariances, ds.A, ds.b, ds.P, ds.max_speed],
               "training": training, "epsilon": epsilon,
               "options": {k: options[k] for k in sorted(options)}}
    text = json.dumps(to_jsonable(content), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _scales(ds: GMMDS, training: dict) -> tuple[np.ndarray, np.ndarray, float, float]:
    att = ds.attractor
    if "box_min" in training and "box_max" in training:
        lo, hi = np.asarray(training["box_min"], float), np.asarray(training["box_max"], float)
    else:  # a bare field: the mixture's 2-sigma box and the attractor
        sig = np.sqrt(np.diagonal(ds.covariances, axis1=1, axis2=2))
        lo = np.minimum((ds.means - 2 * sig).min(axis=0), att)
        hi = np.maximum((ds.means + 2 * sig).max(axis=0), att)
    extent = float(training.get("extent") or max(np.max(hi - lo), 1e-300))
    ts = training.get("time_scale_s")
    if not ts:
        with np.errstate(all="ignore"):
            speeds = np.linalg.norm(ds.predict(ds.means), axis=1)
        med = float(np.median(speeds)) if np.all(np.isfinite(speeds)) else 0.0
        ts = extent / med if med > 0 else 1.0
    return lo, hi, extent, float(ts)


def rollout_to_attractor(predict, starts: np.ndarray, attractor: np.ndarray, tol: float, horizon: float,
                         P: np.ndarray | None = None, max_steps: int = 20000) -> dict:
    """Integrate ``x' = predict(x)`` from every start until within ``tol`` of the attractor.

    Explicit Euler with a per-point step ``min(horizon / 2000, 0.05 |x - x*| / |f(x)|)``.
    Given the Lyapunov matrix ``P``, a step is only accepted if it decreases
    ``V = (x - x*)^T P (x - x*)``, otherwise that point's step is divided by 4 and retried
    (and grows back by 2 per accepted step): where the blend of stiff components makes
    plain Euler chatter across a boundary, the steps shrink to what follows the flow. A
    point whose step falls below 1e-12 of the nominal one is stalled (V does not decrease
    along f there), and counts as not converged.

    Parameters
    ----------
    predict : callable (M, d) -> (M, d)
    starts : ndarray, shape (M, d)
    attractor : ndarray, shape (d,)
    tol : float
        Convergence radius (position units).
    horizon : float
        Time limit (s).
    P : ndarray, shape (d, d), optional
        Lyapunov matrix for the step control.
    max_steps : int
        Iterations (one evaluation of ``predict`` each).

    Returns
    -------
    dict
        ``converged`` (M,) bool, ``time_s`` (M,) time to converge (inf if not),
        ``final_distance`` (M,), ``diverged`` (M,) bool (non-finite or 1e6 times the
        start distance), ``stalled`` (M,) bool, ``steps`` (int).
    """
    x = np.array(starts, dtype=float).reshape(-1, len(attractor))
    n = len(x)
    if n == 0:
        return {"converged": np.zeros(0, bool), "time_s": np.zeros(0), "final_distance": np.zeros(0),
                "diverged": np.zeros(0, bool), "stalled": np.zeros(0, bool), "steps": 0}
    t = np.zeros(n)
    dist = np.linalg.norm(x - attractor, axis=1)
    limit = 1e6 * max(float(dist.max()), tol)
    done = dist <= tol
    bad = np.zeros(n, bool)
    stalled = np.zeros(n, bool)
    scale = np.ones(n)
    h_max = horizon / 2000.0

    def lyap(z):
        D = z - attractor
        return np.einsum("ni,ij,nj->n", D, P, D)

    steps = 0
    for steps in range(1, max_steps + 1):  # noqa: B007 - the count is reported
        active = ~done & ~bad & (t < horizon)
        if not active.any():
            break
        idx = np.flatnonzero(active)
        xa = x[idx]
        with np.errstate(all="ignore"):
            f = np.asarray(predict(xa), dtype=float)
            sp = np.linalg.norm(f, axis=1)
            dt = np.minimum(h_max, np.where(sp > 0, STEP_FRACTION * dist[idx] / sp, h_max)) * scale[idx]
            dt = np.minimum(dt, horizon - t[idx])
            xn = xa + dt[:, None] * f
            ok = np.ones(len(idx), bool) if P is None else lyap(xn) < lyap(xa)
        acc, rej = idx[ok], idx[~ok]
        scale[rej] /= 4.0
        stalled[rej[scale[rej] < 1e-12]] = True
        bad[rej[scale[rej] < 1e-12]] = True
        scale[acc] = np.minimum(1.0, 2.0 * scale[acc])
        x[acc] = xn[ok]
        t[acc] += dt[ok]
        da = np.linalg.norm(xn[ok] - attractor, axis=1)
        dist[acc] = da
        bad[acc[~np.isfinite(da) | (da > limit)]] = True
        done[acc[da <= tol]] = True
    conv = done & ~bad
    return {"converged": conv, "time_s": np.where(conv, t, np.inf), "final_distance": dist,
            "diverged": bad & ~stalled, "stalled": stalled, "steps": steps}


def _guaranteed_time(ds: GMMDS, Ps: np.ndarray, pe: np.ndarray, lam: np.ndarray, starts: np.ndarray,
                     tol: float) -> float:
    """Twice the time within which the certificate guarantees |x - x*| <= tol from ``starts``.

    ``dV/dt <= -(m / lambda_max(P)) V`` with m the smallest margin, and
    ``|x - x*| <= tol`` once ``V <= lambda_min(P) tol^2``. A saturated field can be slower
    by up to the ratio of the unsaturated speed at the starts to ``max_speed``.
    """
    if len(starts) == 0:
        return 0.0
    D = starts - ds.attractor
    V0 = float(np.max(np.einsum("ni,ij,nj->n", D, Ps, D)))
    rate = float(-lam.max()) / float(pe[-1])
    if V0 <= pe[0] * tol**2:
        return 0.0
    t = np.log(V0 / (pe[0] * tol**2)) / rate
    if ds.max_speed is not None:
        free = np.linalg.norm(ds.with_max_speed(None).predict(starts), axis=1)
        t *= max(1.0, float(free.max()) / ds.max_speed)
    return 2.0 * float(t)


def _sphere(rng, n: int, d: int) -> np.ndarray:
    u = rng.normal(size=(n, d))
    nrm = np.linalg.norm(u, axis=1, keepdims=True)
    return u / np.where(nrm > 0, nrm, 1.0)


def check_stability(model, *, starts: npt.ArrayLike | None = None, n_random: int = 16, n_near: int = 2000,
                    n_far: int = 300, min_margin: float | None = None,
                    random_state: int | None = 0) -> StabilityReport:
    """Check the Lyapunov certificate of a fitted mixture of linear DS.

    Parameters
    ----------
    model : SEDS or GMMDS
        A fitted estimator (its ``ds_``, ``training_`` and ``epsilon`` are used) or a
        bare field (it needs ``P`` and an ``attractor``).
    starts : array-like, shape (n, d), optional
        Rollout starts; default: the model's recorded demonstration starts.
    n_random : int
        Further rollouts from seeded random points in the data box grown by 50 %.
    n_near, n_far : int
        Points of the sampled dV/dt check near the data and per far radius.
    min_margin : float, optional
        Required ``-max eig(A_k^T P + P A_k)``; default half the model's ``epsilon``.
    random_state : int or None
        Seed of every random point.

    Returns
    -------
    StabilityReport
        ``certified`` is True only if every check passed; a failed check never raises.
    """
    ds, training, epsilon = _parts(model)
    K, d = ds.n_components, ds.dim
    rng = np.random.default_rng(random_state)
    checks: list[CheckResult] = []
    rep = StabilityReport(False, checks, K, d, seed=random_state, fingerprint=certificate_fingerprint(
        model, starts=starts, n_random=n_random, n_near=n_near, n_far=n_far, min_margin=min_margin,
        random_state=random_state))
    att, P = ds.attractor, ds.P
    if att is None or P is None:
        checks.append(CheckResult("model", False, "expected a Lyapunov matrix P and an attractor, found "
                                  f"P={'set' if P is not None else 'none'}, attractor="
                                  f"{'set' if att is not None else 'none'}"))
        return rep
    # 1. P
    sym_err = float(np.max(np.abs(P - P.T)))
    pe = np.linalg.eigvalsh(0.5 * (P + P.T))
    rep.P_eigenvalues = pe.tolist()
    p_ok = sym_err <= 1e-12 * float(np.max(np.abs(P))) and pe[0] > 0
    checks.append(CheckResult("Lyapunov matrix P", bool(p_ok),
                              f"symmetric to {sym_err:.1e}, eigenvalues {pe[0]:.4g} .. {pe[-1]:.4g}"
                              + ("" if p_ok else " (expected symmetric positive definite)")))
    Ps = 0.5 * (P + P.T)
    # 2. LMIs
    lam = np.array([np.linalg.eigvalsh(a.T @ Ps + Ps @ a).max() for a in ds.A])
    rep.lmi_max_eigenvalues = lam.tolist()
    rep.lmi_margins = (-lam).tolist()
    if min_margin is None:
        min_margin = 0.5 * float(epsilon) if epsilon else 0.0
    rep.required_margin = float(min_margin)
    worst = int(np.argmax(lam))
    lmi_ok = bool(np.all(-lam > min_margin)) if min_margin > 0 else bool(np.all(lam < 0))
    checks.append(CheckResult("A_k^T P + P A_k <= -margin I", lmi_ok,
                              f"worst largest eigenvalue {lam[worst]:.4g} (component {worst + 1}), "
                              f"required margin {min_margin:.3g}"))
    # 3. equilibrium
    lo, hi, extent, ts = _scales(ds, training)
    res = np.linalg.norm(np.einsum("kij,j->ki", ds.A, att) + ds.b, axis=1)
    vel_scale = float(max(np.linalg.norm(a, 2) for a in ds.A)) * max(float(np.linalg.norm(att)), extent)
    eq_tol = 1e-9 * max(vel_scale, 1e-300)
    rep.equilibrium_residuals, rep.equilibrium_tolerance = res.tolist(), eq_tol
    eq_ok = bool(np.all(res <= eq_tol))
    checks.append(CheckResult("b_k = -A_k x*", eq_ok,
                              f"largest residual {res.max():.3g} (tolerance {eq_tol:.3g})"))
    rep.scale = {"extent": extent, "time_scale_s": ts}
    # 4. sampled dV/dt
    pad = 0.5 * np.maximum(hi - lo, extent * 0.1)
    near = rng.uniform(lo - pad, hi + pad, size=(n_near, d))
    far = np.concatenate([att + r * extent * _sphere(rng, n_far, d) for r in FAR_RADII])

    def rates(pts):
        D = pts - att
        keep = np.linalg.norm(D, axis=1) > 1e-6 * extent
        D, pts = D[keep], pts[keep]
        with np.errstate(all="ignore"):
            f = np.asarray(ds.predict(pts), float)
            V = np.einsum("ni,ij,nj->n", D, Ps, D)
            Vd = 2 * np.einsum("ni,ij,nj->n", D, Ps, f)
            r = Vd / V
        finite = np.all(np.isfinite(f), axis=1) & np.isfinite(r)
        return r, int(np.count_nonzero(~finite))

    r_near, bad_near = rates(near)
    r_far, bad_far = rates(far)
    worst_near = float(np.max(r_near)) if len(r_near) else -np.inf
    worst_far = float(np.max(r_far)) if len(r_far) else -np.inf
    v_ok = bad_near == 0 and bad_far == 0 and worst_near < 0 and worst_far < 0
    rep.sampled = {"n_near": int(n_near), "n_far": int(len(far)), "far_radii_extents": list(FAR_RADII),
                   "worst_rate_near": worst_near, "worst_rate_far": worst_far,
                   "n_nonfinite": bad_near + bad_far}
    checks.append(CheckResult("dV/dt < 0 sampled", bool(v_ok),
                              f"{n_near} points near the data (worst dV/dt / V = {worst_near:.3g} 1/s), "
                              f"{len(far)} far at {', '.join(f'{r:g}' for r in FAR_RADII)} extents "
                              f"(worst {worst_far:.3g} 1/s), {bad_near + bad_far} non-finite"))
    # 5. rollouts
    if starts is None:
        starts = training.get("starts")
    S = np.zeros((0, d)) if starts is None else np.asarray(starts, float).reshape(-1, d)
    R = rng.uniform(lo - pad, hi + pad, size=(n_random, d))
    tol = TOL_FRACTION * extent
    practical = HORIZON_FACTOR * ts
    guaranteed = _guaranteed_time(ds, Ps, pe, lam, np.vstack([S, R]), tol) if lmi_ok and p_ok else practical
    step_P = Ps if p_ok else None
    ro_s = rollout_to_attractor(ds.predict, S, att, tol, practical, P=step_P)
    ro_r = rollout_to_attractor(ds.predict, R, att, tol, max(guaranteed, practical), P=step_P)
    ns, nr = int(np.count_nonzero(ro_s["converged"])), int(np.count_nonzero(ro_r["converged"]))
    nr_fast = int(np.count_nonzero(ro_r["time_s"] <= practical))
    t_s = float(np.max(ro_s["time_s"])) if len(S) else 0.0
    t_r = float(np.max(ro_r["time_s"])) if len(R) else 0.0
    rep.rollouts = {"tolerance": tol, "practical_horizon_s": practical, "guaranteed_horizon_s": guaranteed,
                    "n_starts": int(len(S)), "n_starts_converged": ns, "max_time_starts_s": t_s,
                    "n_random": int(n_random), "n_random_converged": nr,
                    "n_random_within_practical": nr_fast, "max_time_random_s": t_r,
                    "n_diverged": int(np.count_nonzero(ro_s["diverged"])
                                      + np.count_nonzero(ro_r["diverged"])),
                    "n_stalled": int(np.count_nonzero(ro_s["stalled"]) + np.count_nonzero(ro_r["stalled"])),
                    "steps": int(max(ro_s["steps"], ro_r["steps"])),
                    "n": int(len(S) + n_random), "n_converged": ns + nr}
    checks.append(CheckResult("rollouts from the demonstration starts", ns == len(S),
                              f"{ns}/{len(S)} reach {tol:.3g} of x* (1 % of extent {extent:.3g}) in at most "
                              f"{t_s:.3g} s (horizon {practical:.3g} s = {HORIZON_FACTOR:g} x time scale "
                              f"{ts:.3g} s)"))
    checks.append(CheckResult("rollouts from random points", nr == n_random,
                              f"{nr}/{n_random} from the data box grown by 50 % reach {tol:.3g} of x* "
                              f"in at most "
                              f"{t_r:.3g} s (horizon {max(guaranteed, practical):.3g} s from the certified "
                              f"decay rate); {nr_fast} within {practical:.3g} s"))
    rep.certified = all(c.passed for c in checks)
    return rep


_CHECK_SIGNATURE = inspect.signature(check_stability)  # the options a fingerprint covers


def current_report(model, **options) -> StabilityReport:
    """The certificate of ``model`` for ``options``, reused when it still holds.

    The model's own ``stability_report_`` is returned when it is certified and its
    fingerprint shows it was made for exactly this field, these training scales and these
    check options (a model straight from ``fit`` or from
    :func:`~lfd_ds.ds.files.load_model`); otherwise (no report, a failed one, or a model
    changed since) :func:`check_stability` runs again.

    Parameters
    ----------
    model : SEDS or GMMDS
    **options
        Keyword arguments of :func:`check_stability` (``random_state``, ...).

    Returns
    -------
    StabilityReport
        Not stored on the model; the caller decides.
    """
    report = getattr(model, "stability_report_", None)
    if (report is not None and report.certified
            and report.fingerprint == certificate_fingerprint(model, **options)):
        return report
    return check_stability(model, **options)

