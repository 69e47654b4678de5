"""UR5 kinematics: the shipped URDF against the analytic DH model, and the pure controller steps."""

from __future__ import annotations

import importlib.resources

import numpy as np
import pytest

from lfd_ds.errors import ConfigError
from lfd_ds.robots import kinematics as K
from lfd_ds.robots.assets import make_urdf
from lfd_ds.robots.ur5 import HOME_Q, SEED_Q, TOOL_DOWN

TCP = make_urdf.tcp_transform()


def _urdf_path():
    return importlib.resources.files("lfd_ds.robots.assets") / "ur5.urdf"


def test_committed_urdf_is_what_the_generator_writes():
    assert _urdf_path().read_text() == make_urdf.generate()


@pytest.fixture(scope="module")
def bullet():
    p = pytest.importorskip("pybullet")
    cid = p.connect(p.DIRECT)
    with importlib.resources.as_file(_urdf_path()) as path:
        rid = p.loadURDF(str(path), useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE,
                         physicsClientId=cid)
    yield p, cid, rid
    p.disconnect(physicsClientId=cid)


@pytest.mark.sim
def test_urdf_forward_kinematics_matches_dh_to_1e_6(bullet):
    p, cid, rid = bullet
    names = {p.getJointInfo(rid, j, physicsClientId=cid)[12].decode(): j
             for j in range(p.getNumJoints(rid, physicsClientId=cid))}
    rng = np.random.default_rng(0)
    pos_err = rot_err = 0.0
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, 6)
        for j in range(6):
            p.resetJointState(rid, j, q[j], physicsClientId=cid)
        frames = K.link_frames(q)
        for i, link in enumerate(["shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link",
                                  "wrist_2_link", "wrist_3_link", "tcp"]):
            ls = p.getLinkState(rid, names[link], computeForwardKinematics=1, physicsClientId=cid)
            # URDF link i+1 = DH frame i * Rz(q) * Tz(d); the flange (i = 5) is DH frame 6
            if link == "tcp":
                T = K.forward_kinematics(q, TCP)
            elif link == "wrist_3_link":
                T = frames[6]
            else:
                T = frames[i] @ K.dh_transform(q[i], K.UR5_DH.d[i], 0.0, 0.0)
            R = np.array(p.getMatrixFromQuaternion(ls[5])).reshape(3, 3)
            pos_err = max(pos_err, float(np.abs(np.array(ls[4]) - T[:3, 3]).max()))
            rot_err = max(rot_err, float(np.abs(R - T[:3, :3]).max()))
    assert pos_err < 1e-6, pos_err
    assert rot_err < 1e-5, rot_err


@pytest.mark.sim
def test_urdf_masses_and_gravity_torques_match_ur_dynamics_table(bullet):
    p, cid, rid = bullet
    masses = [p.getDynamicsInfo(rid, j, physicsClientId=cid)[0] for j in range(6)]
    assert masses == pytest.approx([m for _, m, *_ in make_urdf.LINKS])
    tool_mass, tool_com, _ = make_urdf.tool_inertial()
    assert p.getDynamicsInfo(rid, 6, physicsClientId=cid)[0] == pytest.approx(tool_mass)
    assert p.getDynamicsInfo(rid, 7, physicsClientId=cid)[0] == 0.0  # massless TCP, not PyBullet's 1 kg

    def potential(q):  # V = -sum m g.z of the CoMs from UR's table (DH frames) and the tool
        F = K.link_frames(q)
        V = 0.0
        for i, (_, m, com, *_rest) in enumerate(make_urdf.LINKS):
            V += m * 9.81 * (F[i + 1] @ np.append(com, 1.0))[2]
        return V + tool_mass * 9.81 * (F[6] @ np.append(tool_com, 1.0))[2]

    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(30):
        q = rng.uniform(-np.pi, np.pi, 6)
        tau = np.array(p.calculateInverseDynamics(rid, q.tolist(), [0.0] * 6, [0.0] * 6, physicsClientId=cid))
        h = 1e-6
        grad = np.array([(potential(q + h * e) - potential(q - h * e)) / (2 * h) for e in np.eye(6)])
        worst = max(worst, float(np.abs(tau - grad).max()))
    assert worst < 1e-4, worst


def test_home_configuration_puts_the_tool_down_in_front():
    T = K.forward_kinematics(HOME_Q, TCP)
    assert T[:3, 3] == pytest.approx([0.0, -0.45, 0.35], abs=1e-5)
    assert np.allclose(T[:3, :3], K.quat_to_matrix(TOOL_DOWN), atol=1e-5)


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 6)
        J = K.jacobian(q, TCP)
        h = 1e-7
        for j in range(6):
            e = np.zeros(6)
            e[j] = h
            Tp, Tm = K.forward_kinematics(q + e, TCP), K.forward_kinematics(q - e, TCP)
            assert J[:3, j] == pytest.approx((Tp[:3, 3] - Tm[:3, 3]) / (2 * h), abs=1e-6)
            dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ K.forward_kinematics(q, TCP)[:3, :3].T
            assert J[3:, j] == pytest.approx([dR[2, 1], dR[0, 2], dR[1, 0]], abs=1e-6)


def test_inverse_kinematics_round_trip_and_unreachable_pose():
    R = K.quat_to_matrix(TOOL_DOWN)
    for target in ([0.2, -0.5, 0.25], [-0.25, -0.6, 0.15], [0.0, -0.3, 0.5]):
        q = K.inverse_kinematics(target, R, SEED_Q, TCP)
        T = K.forward_kinematics(q, TCP)
        assert T[:3, 3] == pytest.approx(target, abs=1e-8)
        assert np.allclose(T[:3, :3], R, atol=1e-8)
    with pytest.raises(ConfigError, match="reachable"):
        K.inverse_kinematics([0.0, -1.5, 0.3], R, SEED_Q, TCP)


def test_quaternion_round_trip_and_rotation_error():
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        q = q if q[3] >= 0 else -q
        assert K.matrix_to_quat(K.quat_to_matrix(q)) == pytest.approx(q, abs=1e-12)
        v = rng.uniform(-1, 1, 3)  # |v| < pi
        angle = np.linalg.norm(v)
        dq = np.append(v / angle * np.sin(angle / 2), np.cos(angle / 2))
        q_ref = K.quat_multiply(dq, q)
        assert K.rotation_error(q_ref, q) == pytest.approx(v, abs=1e-9)
        assert K.rotation_error(-q_ref, q) == pytest.approx(v, abs=1e-9)  # q and -q are one rotation


def test_dls_is_exact_away_from_singularities_and_bounded_at_them():
    J = K.jacobian(HOME_Q, TCP)
    xi = np.array([0.1, -0.05, 0.02, 0.0, 0.1, 0.0])
    qd, sigma = K.dls_solve(J, xi)
    assert sigma > 0.05
    assert J @ qd == pytest.approx(xi, abs=1e-12)
    # a singular Jacobian: one direction lost
    U, s, Vt = np.linalg.svd(J)
    s_sing = s.copy()
    s_sing[-1] = 1e-9
    Js = U @ np.diag(s_sing) @ Vt
    qd_s, sigma_s = K.dls_solve(Js, U[:, -1] * 0.1)
    assert sigma_s == pytest.approx(1e-9)
    assert np.linalg.norm(qd_s) < 0.1 / (2 * 0.05) + 1e-9  # |qd| <= |xi| / (2 lambda)
    # the damping grows smoothly: just below the threshold almost nothing changes
    s_near = s.copy()
    s_near[-1] = 0.0499
    qd_n, _ = K.dls_solve(U @ np.diag(s_near) @ Vt, xi)
    exact = np.linalg.solve(U @ np.diag(s_near) @ Vt, xi)
    assert np.linalg.norm(qd_n - exact) < 0.01 * np.linalg.norm(exact)


def test_scale_to_limits_keeps_direction():
    qd = np.array([1.0, -6.0, 2.0, 0.5, 0.0, 0.1])
    out, scale = K.scale_to_limits(qd, np.full(6, np.pi))
    assert scale == pytest.approx(np.pi / 6)
    assert np.max(np.abs(out)) == pytest.approx(np.pi)
    assert out == pytest.approx(qd * scale)
    same, one = K.scale_to_limits(qd * 0.1, np.full(6, np.pi))
    assert one == 1.0 and same == pytest.approx(qd * 0.1)


def test_workspace_filter_zeroes_only_outward_components_outside_the_box():
    lo, hi = np.array([-0.5, -0.8, 0.1]), np.array([0.5, -0.2, 0.6])
    v = np.array([0.1, -0.1, 0.1])
    assert K.workspace_filter(np.array([0.0, -0.5, 0.3]), v, lo, hi) == pytest.approx(v)  # inside
    assert K.workspace_filter(np.array([0.6, -0.5, 0.3]), v, lo, hi) == pytest.approx([0.0, -0.1, 0.1])
    assert K.workspace_filter(np.array([0.6, -0.9, 0.7]), v, lo, hi) == pytest.approx([0.0, 0.0, 0.0])
    assert K.workspace_filter(np.array([0.6, -0.9, 0.7]), -v, lo, hi) == pytest.approx(-v)  # back in


def test_bad_joint_vector_is_a_config_error():
    with pytest.raises(ConfigError, match=r"\(\.\.\., 6\)"):
        K.link_frames([0.0, 1.0])


def test_integrate_and_midpoint_quaternion():
    q = np.array([0.0, 1.0, 0.0, 0.0])
    rv = np.array([0.0, 0.0, 0.3])
    q1 = K.integrate_quaternion(q, rv)
    assert K.rotation_error(q1, q) == pytest.approx(rv, abs=1e-12)
    mid = K.midpoint_quaternion(q, -q1)                 # the sign of a quaternion does not matter
    assert K.rotation_error(np.array(mid), q) == pytest.approx(rv / 2, abs=1e-12)
    assert K.cross3([1.0, 2.0, 3.0], [-2.0, 0.5, 4.0]) == pytest.approx(np.cross([1, 2, 3], [-2, 0.5, 4]))
