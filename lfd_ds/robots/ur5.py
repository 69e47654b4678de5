"""A velocity-controlled UR5 (CB3) with a wrist F/T sensor, simulated in PyBullet.

The controller is what a UR5 runs for Cartesian velocity commands, as in the authors' setup
(Khoramshahi & Billard 2020, Sec. 6: UR5 velocity controller at 125 Hz, Robotiq FT 300 at the
wrist): every control tick the commanded linear TCP velocity goes through

1. the linear speed limit and the workspace box (a component pushing a TCP that is already
   outside the box further out is zeroed, the rule of the authors' controller);
2. optional position feedback on the integrated reference (``x_ref += v T``; command
   ``v + k_p (x_ref - x)``): a velocity-controlled arm drifts, and pushes or impacts move it;
   the feedback brings it back to where the commands say it should be, so the arm is stiff
   against disturbances the controller chose to ignore. The reference error is clamped
   (anti-windup) so a blocked arm does not jump when released;
3. a rotational feedback holding the orientation of the last reset (``w = k_r e_rot``);
4. damped least squares on the TCP Jacobian, damping gated by the smallest singular value;
5. uniform scaling into the joint velocity limits (direction kept);
6. PyBullet ``VELOCITY_CONTROL`` with the UR5's joint torque limits, held for the control period.

``obs.wrench`` is the external wrench at the TCP estimated from the F/T joint reading (see
:mod:`lfd_ds.robots.ft_sensor`), averaged over the control period, tool gravity and inertia
compensated, optionally with noise, bias, dead-zone and low-pass. The controller of a session
reads this, never the force a simulated person applies.

Non-finite commands raise :class:`~lfd_ds.errors.DataError` before anything reaches the
motors (the previous command is not repeated: the simulation does not advance).
"""

from __future__ import annotations

import importlib.resources
import math
import os
import sys
import time
import warnings
import weakref
from collections.abc import Callable
from pathlib import Path

import numpy as np
import numpy.typing as npt

from lfd_ds.errors import ConfigError, DataError, LfdDsError, require
from lfd_ds.robots import kinematics as K
from lfd_ds.robots.base import Observation, RobotStatus
from lfd_ds.robots.ft_sensor import GRAVITY, FTSensorModel, SensorChain, period_wrench

__all__ = ["UR5Sim", "HOME_Q", "TOOL_DOWN", "SEED_Q"]

#: Joint angles of the elbow-up, wrist-down branch used to seed inverse kinematics (rad).
SEED_Q = (math.pi / 2, -1.9, 1.9, -math.pi / 2, -math.pi / 2, 0.0)
#: Home configuration: TCP at (0, -0.45, 0.35) m in the base frame, tool pointing down
#: (IK of that pose from :data:`SEED_Q`; checked in the tests).
HOME_Q = (1.325797, -1.679257, 1.530492, -1.422031, -1.570796, -0.244999)
#: TCP orientation with the tool pointing down (-z of the base), x along -x: (x, y, z, w).
TOOL_DOWN = (0.0, 1.0, 0.0, 0.0)

_ARM_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
               "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")


def _has_display() -> bool:
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def _vector(name: str, value, n: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{name}: expected {n} numbers, found {type(value).__name__}") from exc
    if arr.shape != (n,):
        raise DataError(f"{name}: expected shape ({n},), found {np.shape(value)}")
    if not np.all(np.isfinite(arr)):
        raise DataError(f"{name}: expected finite values, found {arr.tolist()}")
    return arr


class UR5Sim:
    """Simulated UR5 (CB3) with a Robotiq FT 300-like wrist sensor and a handle, velocity controlled.

    Parameters
    ----------
    gui : bool
        Open the PyBullet window (falls back to headless with a warning without a display).
    seed : int
        Seeds the sensor noise and bias; the physics is deterministic.
    physics_hz, control_hz : float
        Physics and control rates (Hz); ``physics_hz`` must be an integer multiple.
    urdf : path, optional
        Robot description; defaults to the shipped ``ur5.urdf``. It must have the six UR joints,
        a fixed ``ft_joint`` to ``tool_link`` and a massless ``tcp`` link.
    workspace : (low, high), optional
        Box (m, base frame) for the workspace rule; none by default.
    position_feedback : bool
        Feed back the integrated reference position (see the module docstring).
    position_gain, orientation_gain : float
        Feedback gains (1/s).
    max_tracking_error : float
        Anti-windup clamp of ``|x_ref - x|`` (m).
    max_linear_speed, max_angular_speed : float
        Limits on the commanded TCP twist (m/s, rad/s); 1.5 m/s is the authors' arm limit.
    sigma_threshold, max_damping : float
        Damping gate and maximum damping of the DLS solve.
    sensor : FTSensorModel, optional
        Sensor imperfections; ideal by default (``FTSensorModel.authors()`` for the paper's chain).
    solver_iterations : int
        PyBullet constraint-solver iterations per physics step.
    solver_residual_threshold : float
        The solver stops early below this residual. PyBullet's default (1e-7) lets the
        velocity motors settle about 25 um off under the arm's weight; 1e-9 makes it about
        4 um for a few percent more time per step.
    realtime : bool, optional
        Pace ``step`` to wall-clock time; defaults to True with a GUI, False headless.

    Examples
    --------
    >>> with UR5Sim(seed=0) as sim:                       # doctest: +SKIP
    ...     obs = sim.reset()
    ...     for _ in range(125):
    ...         obs = sim.step([0.05, 0.0, 0.0])        # 5 cm/s along +x for 1 s
    """

    def __init__(self, gui: bool = False, seed: int = 0, physics_hz: float = 1000.0,
                 control_hz: float = 125.0, urdf: str | os.PathLike | None = None,
                 workspace: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
                 position_feedback: bool = True, position_gain: float = 5.0,
                 orientation_gain: float = 5.0, max_tracking_error: float = 0.02,
                 max_linear_speed: float = 1.5, max_angular_speed: float = 1.0,
                 sigma_threshold: float = 0.05, max_damping: float = 0.05,
                 sensor: FTSensorModel | None = None, solver_iterations: int = 50,
                 solver_residual_threshold: float = 1e-9, realtime: bool | None = None):
        self._p = require("pybullet", "sim")
        ratio = physics_hz / control_hz if control_hz > 0 else float("nan")
        n_sub = int(round(ratio)) if math.isfinite(ratio) else 0
        if physics_hz <= 0 or n_sub < 1 or abs(ratio - n_sub) > 1e-9 * ratio:
            raise ConfigError(f"rates: expected physics_hz an integer multiple of control_hz > 0, found "
                              f"physics_hz={physics_hz!r}, control_hz={control_hz!r}")
        for name, val in (("position_gain", position_gain), ("orientation_gain", orientation_gain),
                          ("max_tracking_error", max_tracking_error), ("max_linear_speed", max_linear_speed),
                          ("max_angular_speed", max_angular_speed), ("sigma_threshold", sigma_threshold),
                          ("max_damping", max_damping)):
            if not (math.isfinite(val) and val >= 0):
                raise ConfigError(f"{name}: expected a finite number >= 0, found {val!r}")
        self.physics_dt = 1.0 / physics_hz
        self.control_dt = 1.0 / control_hz
        self.n_substeps = n_sub
        self.workspace = None
        if workspace is not None:
            lo, hi = _vector("workspace low", workspace[0], 3), _vector("workspace high", workspace[1], 3)
            if np.any(lo >= hi):
                raise ConfigError(f"workspace: expected low < high, found low={lo.tolist()}, "
                                  f"high={hi.tolist()}")
            self.workspace = (lo, hi)
        self.position_feedback = bool(position_feedback)
        self.position_gain = float(position_gain)
        self.orientation_gain = float(orientation_gain)
        self.max_tracking_error = float(max_tracking_error)
        self.max_linear_speed = float(max_linear_speed)
        self.max_angular_speed = float(max_angular_speed)
        self.sigma_threshold = float(sigma_threshold)
        self.max_damping = float(max_damping)
        self.sensor = FTSensorModel() if sensor is None else sensor
        if not isinstance(self.sensor, FTSensorModel):
            raise ConfigError(f"sensor: expected an FTSensorModel, found {type(sensor).__name__}")
        self._ideal_sensor = self.sensor.is_ideal
        self.seed = seed
        self._chain = SensorChain(self.sensor, self.control_dt, np.random.default_rng(seed))

        p = self._p
        self.gui = False
        cid = -1
        if gui:
            if _has_display():
                cid = p.connect(p.GUI)
                if cid < 0:
                    warnings.warn("UR5Sim: could not open the PyBullet window; running headless",
                                  RuntimeWarning, stacklevel=2)
                else:
                    self.gui = True
            else:
                warnings.warn("UR5Sim: no display found; running headless (PyBullet DIRECT)",
                              RuntimeWarning, stacklevel=2)
        if cid < 0:
            cid = p.connect(p.DIRECT)
        if cid < 0:
            raise LfdDsError("UR5Sim: could not connect to the PyBullet physics server")
        self._cid = cid
        self._finalizer = weakref.finalize(self, _disconnect, p, cid)
        self._status = RobotStatus.OK
        self.realtime = self.gui if realtime is None else bool(realtime)
        try:
            self._load(urdf, solver_iterations, solver_residual_threshold)
        except BaseException:
            self.close()
            raise
        self._force: tuple[float, float, float] | None = None
        self._force_fn: Callable[[float], npt.ArrayLike] | None = None
        self._markers: list[int] = []
        self._floor: int | None = None
        self.last_control_seconds = 0.0
        self.last_physics_seconds = 0.0
        self.last_applied_force = np.zeros(3)
        self.last_joint_velocity_command = np.zeros(6)
        self.reset()

    # -- set-up --------------------------------------------------------------------------
    def _load(self, urdf, solver_iterations: int, residual: float) -> None:
        p, cid = self._p, self._cid
        p.setGravity(*GRAVITY, physicsClientId=cid)
        p.setPhysicsEngineParameter(fixedTimeStep=self.physics_dt, numSubSteps=0,
                                    numSolverIterations=int(solver_iterations),
                                    solverResidualThreshold=float(residual), physicsClientId=cid)
        if self.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=cid)
            p.resetDebugVisualizerCamera(1.4, 25, -20, [0.0, -0.3, 0.25], physicsClientId=cid)
        flags = p.URDF_USE_INERTIA_FROM_FILE
        if urdf is None:
            ref = importlib.resources.files("lfd_ds.robots.assets") / "ur5.urdf"
            with importlib.resources.as_file(ref) as path:
                self._rid = p.loadURDF(str(path), useFixedBase=True, flags=flags, physicsClientId=cid)
        else:
            path = Path(urdf)
            if not path.is_file():
                raise ConfigError(f"urdf: expected an existing file, found {str(path)!r}")
            self._rid = p.loadURDF(str(path), useFixedBase=True, flags=flags, physicsClientId=cid)
        rid = self._rid
        joints, links = {}, {}
        for j in range(p.getNumJoints(rid, physicsClientId=cid)):
            info = p.getJointInfo(rid, j, physicsClientId=cid)
            joints[info[1].decode()] = (j, info)
            links[info[12].decode()] = j
        missing = [n for n in (*_ARM_JOINTS, "ft_joint") if n not in joints] + \
                  [n for n in ("tool_link", "tcp") if n not in links]
        if missing:
            raise ConfigError(f"urdf {str(urdf)!r}: expected the UR5 joints, ft_joint, tool_link and tcp, "
                              f"missing {missing}")
        self._arm = [joints[n][0] for n in _ARM_JOINTS]
        self._effort = [float(joints[n][1][10]) for n in _ARM_JOINTS]
        self.joint_velocity_limits = np.array([float(joints[n][1][11]) for n in _ARM_JOINTS])
        self._ft_joint = joints["ft_joint"][0]
        self._tool = links["tool_link"]
        self._tcp = links["tcp"]
        self._flange = links["wrist_3_link"]
        for j in range(-1, p.getNumJoints(rid, physicsClientId=cid)):
            p.changeDynamics(rid, j, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
        p.enableJointForceTorqueSensor(rid, self._ft_joint, True, physicsClientId=cid)
        dyn = p.getDynamicsInfo(rid, self._tool, physicsClientId=cid)
        self.tool_mass = float(dyn[0])
        self._tool_inertia_local = np.diag(dyn[2])
        # constant transforms inside the tool, read from PyBullet at any pose
        for j, q in zip(self._arm, HOME_Q, strict=True):
            p.resetJointState(rid, j, q, 0.0, physicsClientId=cid)
        tool = p.getLinkState(rid, self._tool, computeForwardKinematics=1, physicsClientId=cid)
        tcp = p.getLinkState(rid, self._tcp, computeForwardKinematics=1, physicsClientId=cid)
        fl = p.getLinkState(rid, self._flange, computeForwardKinematics=1, physicsClientId=cid)
        R_tcp = K.quat_to_matrix(tcp[5])
        self._R_tcp_com = R_tcp.T @ K.quat_to_matrix(tool[1])      # tool CoM frame in the TCP frame
        self._R_tcp_sensor = R_tcp.T @ K.quat_to_matrix(tool[5])   # sensor (tool link) frame
        self._r_tcp_com = R_tcp.T @ (np.array(tool[0]) - np.array(tcp[4]))  # TCP -> CoM, TCP frame
        self._R_sensor_com = self._R_tcp_sensor.T @ self._R_tcp_com  # CoM frame in the sensor frame
        T_fl = np.eye(4)
        T_fl[:3, :3] = K.quat_to_matrix(fl[5])
        T_fl[:3, 3] = fl[4]
        T_tcp = np.eye(4)
        T_tcp[:3, :3] = R_tcp
        T_tcp[:3, 3] = tcp[4]
        #: flange-to-TCP transform (4, 4) of the loaded model, for :mod:`kinematics`
        self.tool_transform = np.linalg.inv(T_fl) @ T_tcp

    # -- lifecycle -----------------------------------------------------------------------
    def close(self) -> None:
        """Disconnect from PyBullet; safe to call more than once."""
        if self._finalizer.alive:
            self._finalizer()

    @property
    def closed(self) -> bool:
        return not self._finalizer.alive

    def __enter__(self) -> UR5Sim:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _check_open(self) -> None:
        if self.closed:
            raise LfdDsError("UR5Sim: the simulation is closed")

    # -- state ---------------------------------------------------------------------------
    def reset(self, q: npt.ArrayLike | None = None, seed: int | None = None, *,
              position: npt.ArrayLike | None = None, orientation: npt.ArrayLike | None = None) -> Observation:
        """Put the arm at rest, clear forces, time and filters (the :class:`~lfd_ds.robots.base.Robot`
        protocol's ``reset``).

        Parameters
        ----------
        q : array-like, shape (6,), optional
            Joint angles (rad); default :data:`HOME_Q`.
        seed : int, optional
            Reseed the sensor noise (otherwise the stream continues).
        position : array-like, shape (3,), optional
            TCP position (m, base frame) instead of ``q``, reached by inverse kinematics from
            :data:`SEED_Q` with the tool at ``orientation``.
        orientation : array-like, shape (4,), optional
            TCP orientation (x, y, z, w) for ``position``; default :data:`TOOL_DOWN`.

        Returns
        -------
        Observation
            At time 0; the wrench is the sensor chain's output for the tool at rest.
        """
        self._check_open()
        if q is not None and position is not None:
            raise ConfigError("reset: expected joint angles q or a TCP position, found both")
        if position is not None:
            q = self.inverse_kinematics(position, TOOL_DOWN if orientation is None else orientation)
        if seed is not None:
            self.seed = seed
            self._chain.rng = np.random.default_rng(seed)
        self._chain.reset()
        self._force, self._force_fn = None, None
        self._t = 0.0
        self._wall0 = time.perf_counter()
        self._status = RobotStatus.OK
        return self.set_joint_positions(HOME_Q if q is None else q)

    def stop(self) -> Observation:
        """Hold the arm still for one control period with zero velocity targets and report it
        :data:`~lfd_ds.robots.base.RobotStatus.STOPPED`; :meth:`step` then refuses commands until
        the next :meth:`reset`."""
        self._check_open()
        p, cid, rid = self._p, self._cid, self._rid
        p.setJointMotorControlArray(rid, self._arm, p.VELOCITY_CONTROL, targetVelocities=[0.0] * 6,
                                    forces=self._effort, physicsClientId=cid)
        self.last_joint_velocity_command = np.zeros(6)
        ls = self._simulate()
        js = p.getJointStates(rid, self._arm, physicsClientId=cid)
        self._status = RobotStatus.STOPPED
        self._x_ref = np.array(ls[4])
        return self._observation(js, ls, self._estimate_wrench(ls))

    @property
    def dt(self) -> float:
        """Control period (s), the :class:`~lfd_ds.robots.base.Robot` protocol's ``dt``."""
        return self.control_dt

    @property
    def dim(self) -> int:
        """Dimension of the TCP position (3)."""
        return 3

    @property
    def status(self) -> RobotStatus:
        """Safety state reported with the observations."""
        return self._status

    def set_joint_positions(self, q: npt.ArrayLike) -> Observation:
        """Teleport the arm to ``q`` (6,) rad at rest; the held pose becomes the new one."""
        self._check_open()
        qv = _vector("joint positions", q, 6)
        p, cid, rid = self._p, self._cid, self._rid
        for j, qj in zip(self._arm, qv, strict=True):
            p.resetJointState(rid, j, float(qj), 0.0, physicsClientId=cid)
        p.setJointMotorControlArray(rid, self._arm, p.VELOCITY_CONTROL, targetVelocities=[0.0] * 6,
                                    forces=self._effort, physicsClientId=cid)
        ls = p.getLinkState(rid, self._tcp, computeLinkVelocity=1, computeForwardKinematics=1,
                            physicsClientId=cid)
        self._last_link = ls
        self._tcp_pos = ls[4]
        self._x = np.array(ls[4])
        self._quat = np.array(ls[5])
        self._x_ref = self._x.copy()
        self._q_ref = self._quat.copy()
        self._v_com = np.zeros(3)
        self._w = np.zeros(3)
        self._sigma = float(np.linalg.svd(self._jacobian(list(qv)), compute_uv=False)[-1])
        # the tool at rest: the sensor reads the tool's weight (parent holds it up)
        R_tcp = K.quat_to_matrix(self._quat)
        R_c = R_tcp @ self._R_tcp_com
        reading = np.concatenate([R_c.T @ (-self.tool_mass * GRAVITY), np.zeros(3)])
        self._ft_buf = np.tile(reading, (self.n_substeps, 1))
        self._quat_start = ls[5]
        self.last_applied_force = np.zeros(3)
        js = p.getJointStates(rid, self._arm, physicsClientId=cid)
        return self._observation(js, ls, self._estimate_wrench(ls, initial=True))

    def ee_position(self) -> np.ndarray:
        """Current TCP position (3,), m, base frame."""
        self._check_open()
        return self._x.copy()

    @property
    def time(self) -> float:
        """Simulation time (s) since the last reset."""
        return self._t

    def inverse_kinematics(self, position: npt.ArrayLike, orientation: npt.ArrayLike = TOOL_DOWN,
                           q0: npt.ArrayLike = SEED_Q) -> np.ndarray:
        """Joint angles (6,) putting this robot's TCP at ``position`` (3,) with ``orientation`` (x, y, z, w).

        Raises
        ------
        ConfigError
            If the pose is out of reach from the ``q0`` branch.
        """
        R = K.quat_to_matrix(_vector("orientation", orientation, 4) / np.linalg.norm(orientation))
        return K.inverse_kinematics(_vector("position", position, 3), R, q0, self.tool_transform)

    # -- forces --------------------------------------------------------------------------
    def apply_external_force(self, force: npt.ArrayLike | Callable[[float], npt.ArrayLike] | None) -> None:
        """Apply a force (N, base frame) at the TCP, held until changed.

        Parameters
        ----------
        force : array-like (3,) or (6,), callable, or None
            A constant force; or ``force(t) -> (3,)`` evaluated at the start of every physics
            step (``t`` in s, simulation time), so pulses shorter than a control period are
            simulated correctly; ``None`` (or zeros) removes it. Six values are a wrench: the
            force, then a moment about the TCP (N m, base frame), as a hand twisting the tool.
        """
        self._check_open()
        if force is None:
            self._force, self._force_fn = None, None
        elif callable(force):
            self._force, self._force_fn = None, force
        else:
            f = np.asarray(force, dtype=float).reshape(-1)
            f = _vector("external force", f, 6 if f.shape == (6,) else 3)
            self._force_fn = None
            self._force = None if not np.any(f) else tuple(float(a) for a in f)

    # -- control -------------------------------------------------------------------------
    def _jacobian(self, q: list[float]) -> np.ndarray:
        zero = [0.0] * 6
        lin, ang = self._p.calculateJacobian(self._rid, self._tcp, [0.0, 0.0, 0.0], q, zero, zero,
                                             physicsClientId=self._cid)
        return np.vstack([np.asarray(lin), np.asarray(ang)])

    def step(self, twist: npt.ArrayLike) -> Observation:
        """Command a TCP velocity for one control period and simulate it.

        Parameters
        ----------
        twist : array-like, shape (3,) or (6,)
            Linear TCP velocity (m/s, base frame); with six entries the last three are an
            angular velocity (rad/s) added to the orientation hold.

        Returns
        -------
        Observation
            The state at the end of the period.

        Raises
        ------
        DataError
            If the command has the wrong shape or a NaN/inf entry; nothing is sent then.
        """
        self._check_open()
        try:
            cmd = np.asarray(twist, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise DataError(f"twist: expected 3 or 6 numbers, found {type(twist).__name__}") from exc
        if cmd.shape not in ((3,), (6,)):
            raise DataError(f"twist: expected shape (3,) or (6,), found {np.shape(twist)}")
        if not np.all(np.isfinite(cmd)):
            raise DataError(f"twist: expected finite values, found {cmd.tolist()}; nothing was sent")
        if self._status is not RobotStatus.OK:
            raise LfdDsError(f"UR5Sim: the robot is {self._status.value}; reset() before commanding it")
        t0 = time.perf_counter()
        qd = self._control(cmd)
        p, cid, rid = self._p, self._cid, self._rid
        p.setJointMotorControlArray(rid, self._arm, p.VELOCITY_CONTROL, targetVelocities=qd,
                                    forces=self._effort, physicsClientId=cid)
        t1 = time.perf_counter()
        ls = self._simulate()
        t2 = time.perf_counter()
        js = p.getJointStates(rid, self._arm, physicsClientId=cid)
        obs = self._observation(js, ls, self._estimate_wrench(ls))
        t3 = time.perf_counter()
        self.last_control_seconds = (t1 - t0) + (t3 - t2)
        self.last_physics_seconds = t2 - t1
        if self.realtime:
            lag = self._wall0 + self._t - time.perf_counter()
            if lag > 0:
                time.sleep(lag)
        return obs

    def _control(self, cmd: np.ndarray) -> list[float]:
        T = self.control_dt
        x = self._x
        v_ff = K.clamp_norm(cmd[:3], self.max_linear_speed)
        if self.workspace is not None:
            v_ff = K.workspace_filter(x, v_ff, *self.workspace)
        w_ff = cmd[3:] if cmd.shape[0] == 6 else None
        if self.position_feedback:
            err = K.clamp_norm(self._x_ref - x, self.max_tracking_error)
            self._x_ref = x + err
            v = v_ff + self.position_gain * err
        else:
            v = v_ff
        w = self.orientation_gain * K.rotation_error(self._q_ref, self._quat)
        if w_ff is not None:
            w = w + w_ff
        w = K.clamp_norm(w, self.max_angular_speed)
        J = self._jacobian(self._q_list)
        qd, self._sigma = K.dls_solve(J, np.concatenate([v, w]), self.sigma_threshold, self.max_damping)
        qd, scale = K.scale_to_limits(qd, self.joint_velocity_limits)
        self.last_joint_velocity_command = qd
        if self.position_feedback:
            self._x_ref = self._x_ref + (scale * T) * v_ff
        if w_ff is not None and np.any(w_ff):
            self._q_ref = K.integrate_quaternion(self._q_ref, scale * T * w_ff)
        return qd.tolist()

    def _simulate(self):
        p, cid, rid, tcp, ft = self._p, self._cid, self._rid, self._tcp, self._ft_joint
        n, dt = self.n_substeps, self.physics_dt
        fn, const = self._force_fn, self._force
        ft_buf = self._ft_buf
        fx = fy = fz = 0.0
        for k in range(n):
            f = const
            if fn is not None:
                f = _force_tuple(fn(self._t + k * dt))
            if f is not None:
                # PyBullet takes the moment arm of a WORLD_FRAME force from the link's cached
                # frame; applying it at that frame's origin makes it a pure force at the TCP
                origin = p.getLinkState(rid, tcp, physicsClientId=cid)[4]
                if len(f) == 3:
                    p.applyExternalForce(rid, tcp, f, origin, p.WORLD_FRAME, physicsClientId=cid)
                else:                       # a wrench: the moment about the TCP too (base frame)
                    p.applyExternalForce(rid, tcp, f[:3], origin, p.WORLD_FRAME, physicsClientId=cid)
                    p.applyExternalTorque(rid, tcp, f[3:], p.WORLD_FRAME, physicsClientId=cid)
                fx += f[0]
                fy += f[1]
                fz += f[2]
            p.stepSimulation(physicsClientId=cid)
            ft_buf[k] = p.getJointState(rid, ft, physicsClientId=cid)[2]
        self._t += n * dt
        self.last_applied_force = np.array([fx / n, fy / n, fz / n])
        ls = p.getLinkState(rid, tcp, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=cid)
        self._quat_start, self._last_link = self._last_link[5], ls
        return ls

    def _estimate_wrench(self, ls, initial: bool = False) -> np.ndarray:
        """External wrench at the TCP (6,) from the F/T readings of the last control period."""
        mat = self._p.getMatrixFromQuaternion
        R_tcp = np.array(mat(ls[5])).reshape(3, 3)
        r_com = R_tcp @ self._r_tcp_com                      # TCP -> CoM, base frame
        if initial:
            w = v_com = np.zeros(3)
        else:
            w = np.array(ls[7])
            v_com = np.array(ls[6]) + K.cross3(w, r_com)
        R_mid = np.array(mat(K.midpoint_quaternion(self._quat_start, ls[5]))).reshape(3, 3) @ self._R_tcp_com
        reading = self._ft_buf.mean(axis=0)                   # parent on tool, CoM frame, about CoM
        if not self._ideal_sensor:
            R_cs = self._R_sensor_com                         # CoM frame -> sensor frame
            s = self._chain.corrupt(np.concatenate([R_cs @ reading[:3], R_cs @ reading[3:]]))
            reading = np.concatenate([R_cs.T @ s[:3], R_cs.T @ s[3:]])
        wrench = period_wrench(reading, R_mid, R_tcp @ self._R_tcp_com, self.tool_mass,
                               self._tool_inertia_local, -r_com, self._v_com, v_com, self._w, w,
                               self.control_dt)
        self._v_com, self._w = v_com, w
        if not self._ideal_sensor:
            wrench = self._chain.finish(wrench, R_tcp @ self._R_tcp_sensor)
        return wrench

    def _observation(self, js, ls, wrench: np.ndarray) -> Observation:
        q = [s[0] for s in js]
        self._q_list = q
        x = np.array(ls[4])
        quat = np.array(ls[5])
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(wrench))):
            raise LfdDsError("UR5Sim: the simulation state became non-finite")
        self._x, self._quat = x, quat
        return Observation(
            time=self._t,
            joint_positions=np.array(q),
            joint_velocities=np.array([s[1] for s in js]),
            ee_position=x.copy(),
            ee_velocity=np.array(ls[6]) if len(ls) > 6 else np.zeros(3),
            ee_orientation=quat.copy(),
            ee_angular_velocity=np.array(ls[7]) if len(ls) > 7 else np.zeros(3),
            wrench=wrench,
            min_singular_value=self._sigma,
            status=self._status,
        )

    # -- pictures ------------------------------------------------------------------------
    def add_marker(self, position: npt.ArrayLike, radius: float = 0.015,
                   rgba: tuple[float, float, float, float] = (0.85, 0.1, 0.1, 1.0)) -> int:
        """Add a visual-only sphere (no collision, no mass) and return its id."""
        self._check_open()
        p, cid = self._p, self._cid
        vis = p.createVisualShape(p.GEOM_SPHERE, radius=float(radius), rgbaColor=list(rgba),
                                  physicsClientId=cid)
        body = p.createMultiBody(baseMass=0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=vis,
                                 basePosition=_vector("marker position", position, 3).tolist(),
                                 physicsClientId=cid)
        self._markers.append(body)
        return body

    def move_marker(self, marker: int, position: npt.ArrayLike) -> None:
        """Move a marker made by :meth:`add_marker`."""
        self._check_open()
        self._p.resetBasePositionAndOrientation(marker, _vector("marker position", position, 3).tolist(),
                                                [0, 0, 0, 1], physicsClientId=self._cid)

    def render(self, width: int = 320, height: int = 240, target: npt.ArrayLike = (0.0, -0.3, 0.25),
               distance: float = 1.4, yaw: float = 25.0, pitch: float = -20.0, fov: float = 50.0,
               floor: bool = True) -> np.ndarray:
        """An RGB picture from PyBullet's CPU (tiny) renderer; works headless.

        Parameters
        ----------
        width, height : int
            Pixels.
        target, distance, yaw, pitch : camera
            Look-at point (m), distance (m), yaw and pitch (degrees). Yaw 0 looks along +y from
            the person's side (-y), +x to the right; the default is a three-quarter view.
        fov : float
            Vertical field of view (degrees).
        floor : bool
            Draw a floor under the robot (visual only; made on first use).

        Returns
        -------
        image : ndarray, shape (height, width, 3), uint8
        """
        self._check_open()
        p, cid = self._p, self._cid
        if floor and self._floor is None:
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[1.0, 1.0, 0.005],
                                      rgbaColor=[0.55, 0.57, 0.6, 1.0], physicsClientId=cid)
            self._floor = p.createMultiBody(baseMass=0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=vis,
                                            basePosition=[0.0, -0.3, -0.006], physicsClientId=cid)
        view = p.computeViewMatrixFromYawPitchRoll(list(map(float, target)), float(distance), float(yaw),
                                                   float(pitch), 0.0, 2, physicsClientId=cid)
        proj = p.computeProjectionMatrixFOV(float(fov), width / height, 0.02, 10.0, physicsClientId=cid)
        _, _, rgba, _, _ = p.getCameraImage(int(width), int(height), view, proj,
                                            renderer=p.ER_TINY_RENDERER, physicsClientId=cid)
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()


def _disconnect(p, cid: int) -> None:
    try:
        p.disconnect(physicsClientId=cid)
    except Exception:  # noqa: BLE001 - the server may already be gone at interpreter exit
        pass


def _force_tuple(value) -> tuple[float, ...] | None:
    """A callable's force (3 values) or wrench (6: force, then moment about the TCP) as floats;
    None when it is zero."""
    if getattr(value, "__len__", None) is not None and len(value) == 6:
        w = tuple(float(v) for v in value)
        if not all(math.isfinite(a) for a in w):
            raise DataError(f"external wrench callable: expected finite values, found {list(w)}")
        return None if not any(w) else w
    try:
        fx, fy, fz = (float(v) for v in value)
    except (TypeError, ValueError) as exc:
        raise DataError(f"external force callable: expected 3 (or 6) numbers, found {value!r}") from exc
    if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)):
        raise DataError(f"external force callable: expected finite values, found {[fx, fy, fz]}")
    if fx == 0.0 and fy == 0.0 and fz == 0.0:
        return None
    return fx, fy, fz
