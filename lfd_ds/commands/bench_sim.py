"""``lfd-ds bench sim``: accuracy and speed of the simulated UR5.

Accuracy (printed first, skip with ``--no-accuracy``): the shipped URDF's forward kinematics
against the analytic DH model at random configurations; the external force recovered from the
wrist F/T sensor with the arm holding still and while it moves; the tracking error of commanded
twists.

Speed: the real-time factor and the controller's per-tick cost.

The arm follows a human-like twist (sums of slow sinusoids, up to about 0.2 m/s) while a
time-varying hand force (a callable, evaluated every physics step) pushes the TCP, so each tick
includes everything a session tick costs the robot: the force, the F/T readings, the
compensation, the DLS controller and the observation. The controller's own cost (command
filtering, Jacobian, DLS, limits, sending, wrench estimate, observation) is timed apart from the
physics steps.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from lfd_ds.errors import ConfigError
from lfd_ds.robots import kinematics as K
from lfd_ds.robots.ft_sensor import FTSensorModel
from lfd_ds.robots.ur5 import UR5Sim

SUMMARY = "real-time factor of the simulated UR5 (1 kHz physics, 125 Hz control) and per-tick cost"
EXAMPLES = """\
  lfd-ds bench sim                               20 s of simulated time, default rates
  lfd-ds bench sim --seconds 60 --repeat 3       longer, best and median of 3 runs
  lfd-ds bench sim --physics-hz 2000 --control-hz 250
  lfd-ds bench sim --sensor authors              with the authors' F/T chain (noise, dead-zone, filter)
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated time per run (default 20)")
    parser.add_argument("--repeat", type=int, default=3, help="number of runs (default 3)")
    parser.add_argument("--physics-hz", type=float, default=1000.0)
    parser.add_argument("--control-hz", type=float, default=125.0)
    parser.add_argument("--sensor", choices=["ideal", "authors"], default="ideal",
                        help="F/T sensor model of the timing runs (default ideal)")
    parser.add_argument("--no-accuracy", action="store_true", help="skip the accuracy checks")


def _twist(t: float) -> np.ndarray:
    return np.array([0.15 * np.sin(2 * np.pi * 0.5 * t) + 0.03 * np.sin(2 * np.pi * 1.3 * t),
                     0.10 * np.sin(2 * np.pi * 0.3 * t),
                     0.08 * np.sin(2 * np.pi * 0.7 * t + 0.5)])


def _hand(t: float) -> tuple[float, float, float]:
    return 10.0 * np.sin(1.3 * t), 5.0 * np.cos(0.7 * t), 3.0


def fk_error(n: int = 200, seed: int = 0) -> tuple[float, float]:
    """Largest TCP position (m) and rotation-matrix entry error of the URDF against the DH model."""

    rng = np.random.default_rng(seed)
    pos = rot = 0.0
    with UR5Sim() as sim:
        p, cid, rid = sim._p, sim._cid, sim._rid
        for _ in range(n):
            q = rng.uniform(-np.pi, np.pi, 6)
            sim.set_joint_positions(q)
            ls = p.getLinkState(rid, sim._tcp, computeForwardKinematics=1, physicsClientId=cid)
            T = K.forward_kinematics(q, sim.tool_transform)
            pos = max(pos, float(np.abs(np.array(ls[4]) - T[:3, 3]).max()))
            R = np.array(p.getMatrixFromQuaternion(ls[5])).reshape(3, 3)
            rot = max(rot, float(np.abs(R - T[:3, :3]).max()))
    return pos, rot


def force_errors(seed: int = 0) -> dict:
    """Error (N) of the F/T estimate of a known force at the TCP: arm still, and moving."""

    rng = np.random.default_rng(seed)
    out = {}
    with UR5Sim() as sim:
        still = []
        for _ in range(5):
            sim.reset()
            F = rng.uniform(-25, 25, 3)
            sim.apply_external_force(F)
            still += [np.abs(sim.step([0.0, 0.0, 0.0]).force - F).max() for _ in range(40)]
        out["still_max"] = float(np.max(still))
        sim.reset()
        F0 = np.array([12.0, -8.0, 15.0])
        sim.apply_external_force(lambda t: F0 * np.cos(1.7 * t) + np.array([0.0, 5.0, 0.0]))
        err = []
        for k in range(625):
            obs = sim.step(_twist(k * sim.control_dt))
            err.append(np.linalg.norm(obs.force - sim.last_applied_force))
        err = np.array(err[1:])
        out["moving_max"], out["moving_rms"] = float(err.max()), float(np.sqrt(np.mean(err ** 2)))
    return out


def tracking_errors() -> dict:
    """Linear velocity error (m/s) against the held command, and orientation drift (rad), over 5 s."""

    with UR5Sim() as sim:
        q0 = sim.reset().ee_orientation
        err, ang = [], []
        for k in range(625):
            v = _twist(k * sim.control_dt)
            obs = sim.step(v)
            err.append(np.linalg.norm(obs.ee_velocity - v))
            ang.append(float(np.linalg.norm(K.rotation_error(q0, obs.ee_orientation))))
    e = np.array(err[2:])
    return {"rms": float(np.sqrt(np.mean(e ** 2))), "max": float(e.max()), "angle_max": float(max(ang))}


def run_once(seconds: float, physics_hz: float, control_hz: float, sensor) -> dict:
    """One timed run; returns wall time, real-time factor and per-tick costs (s)."""

    with UR5Sim(physics_hz=physics_hz, control_hz=control_hz, sensor=sensor) as sim:
        sim.reset()
        sim.apply_external_force(_hand)
        n = int(round(seconds * control_hz))
        dt = sim.control_dt
        control = np.empty(n)
        physics = np.empty(n)
        t0, c0 = time.perf_counter(), time.process_time()
        for k in range(n):
            sim.step(_twist(k * dt))
            control[k] = sim.last_control_seconds
            physics[k] = sim.last_physics_seconds
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"wall": wall, "rtf": n * dt / wall, "rtf_cpu": n * dt / max(cpu, 1e-9), "control": control,
            "physics": physics, "ticks": n}


def run(args: argparse.Namespace) -> int:
    if args.seconds <= 0 or args.repeat < 1:
        raise ConfigError(f"--seconds > 0 and --repeat >= 1 expected, found {args.seconds} and {args.repeat}")
    import pybullet  # noqa: F401 - fail early with the usual message if it is missing

    sensor = FTSensorModel.authors() if args.sensor == "authors" else FTSensorModel.ideal()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"lfd-ds bench sim: UR5Sim, {args.physics_hz:g} Hz physics, {args.control_hz:g} Hz control, "
          f"{args.sensor} sensor, hand force every physics step, "
          f"{args.seconds:g} s simulated x {args.repeat}")
    print(f"machine: {platform.python_implementation()} {platform.python_version()}, {os.cpu_count()} CPUs, "
          f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (timings are noisy on a shared machine)")
    if not args.no_accuracy:
        pos, rot = fk_error()
        print(f"FK of the URDF vs the DH model, 200 random configurations: max TCP position error "
              f"{pos:.1e} m, max rotation-matrix entry error {rot:.1e}")
        f = force_errors()
        print(f"F/T estimate of a known force at the TCP: still max error {f['still_max']:.1e} N "
              f"(5 forces up to 25 N x 40 ticks); moving (5 s, |v| up to 0.2 m/s, time-varying force) "
              f"max {f['moving_max']:.3f} N, RMS {f['moving_rms']:.3f} N")
        tr = tracking_errors()
        print(f"twist tracking (5 s of human-like twists, vs the held command): RMS "
              f"{tr['rms'] * 1e3:.2f} mm/s, max {tr['max'] * 1e3:.2f} mm/s; orientation held within "
              f"{tr['angle_max']:.1e} rad")
    runs = [run_once(args.seconds, args.physics_hz, args.control_hz, sensor) for _ in range(args.repeat)]
    rtf = np.array([r["rtf"] for r in runs])
    control = np.concatenate([r["control"] for r in runs]) * 1e6
    physics = np.concatenate([r["physics"] for r in runs]) * 1e6
    n_sub = int(round(args.physics_hz / args.control_hz))
    rtf_cpu = np.array([r["rtf_cpu"] for r in runs])
    print(f"real-time factor (wall clock): median {np.median(rtf):.1f}x, best {rtf.max():.1f}x, worst "
          f"{rtf.min():.1f}x (target >= 10x); on CPU time (less sensitive to other processes): median "
          f"{np.median(rtf_cpu):.1f}x")
    print(f"controller per tick (us): median {np.median(control):.0f}, p99 {np.percentile(control, 99):.0f}")
    print(f"physics per tick (us, {n_sub} steps + F/T reads + force): median {np.median(physics):.0f}, "
          f"p99 {np.percentile(physics, 99):.0f}")
    return 0
