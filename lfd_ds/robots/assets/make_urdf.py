"""Generate ``ur5.urdf``: a UR5 (CB3) of primitive shapes with a wrist F/T sensor and a handle.

Run ``python -m lfd_ds.robots.assets.make_urdf`` to rewrite the committed file; every number and
its source is listed in ``README.md`` next to this file.

Frames follow the DH convention (as the ROS 2 ``ur_description`` does): joint i's origin is
``Tx(a_{i-1}) Rx(alpha_{i-1}) Tz(d_i)`` and turns about its z axis, so link i's frame is DH
frame i-1 rotated by q_i and shifted by d_i, and ``wrist_3_link`` is the tool flange (DH
frame 6, ROS ``tool0``). A centre of mass given in DH frame i is ``Tx(a_i) Rx(alpha_i) c`` in
the URDF link frame.

After the arm come, all fixed: ``ft_joint`` (the F/T sensor's measuring joint) from the flange
to ``tool_link`` (the FT 300-like sensor body plus a hand-guiding handle, one rigid body), then
``tcp_joint`` to the massless ``tcp`` at the end of the handle.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from lfd_ds._io import atomic_write_text
from lfd_ds.robots.kinematics import UR5_DH

__all__ = ["generate", "TOOL", "LINKS", "main"]

PI = np.pi

# (name, mass kg, CoM in DH frame i (m), principal inertia (kg m^2), inertia rpy in link frame)
# Masses and CoMs: UR's dynamics table for the CB3 UR5 as carried by the ROS 2 description's
# physical_parameters.yaml; inertias: the ROS 2 description's cylinder approximations.
LINKS = [
    ("shoulder_link", 3.7, (0.0, -0.02561, 0.00193), (0.014972, 0.014972, 0.010406), (0, 0, 0)),
    ("upper_arm_link", 8.393, (0.2125, 0.0, 0.11336), (0.133886, 0.133886, 0.015107), (0, PI / 2, 0)),
    ("forearm_link", 2.33, (0.15, 0.0, 0.0265), (0.031217, 0.031217, 0.004095), (0, PI / 2, 0)),
    ("wrist_1_link", 1.219, (0.0, -0.0018, 0.01634), (0.0020139, 0.0020139, 0.0021942), (0, 0, 0)),
    ("wrist_2_link", 1.219, (0.0, 0.0018, 0.01634), (0.0018310, 0.0018310, 0.0021942), (0, 0, 0)),
    ("wrist_3_link", 0.1879, (0.0, 0.0, -0.001159), (8.0625e-5, 8.0625e-5, 1.3212e-4), (0, 0, 0)),
]
JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
          "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
EFFORT = [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]   # N m (ur_description)
VELOCITY = [PI] * 6                                # rad/s (UR5 CB3: 180 deg/s every joint)
BASE = (4.0, (0.00443333156, 0.00443333156, 0.0072))  # ROS ur_description base_link

# Tool: FT 300 sensor body (Robotiq manual: 300 g, CoM 17 mm from the flange, 75 mm diameter,
# 37.5 mm thick) + a handle of our design (0.5 kg, 40 mm diameter, 100 mm long), one rigid body.
TOOL = {
    "sensor_mass": 0.300, "sensor_com_z": 0.017, "sensor_radius": 0.0375, "sensor_length": 0.0375,
    "handle_mass": 0.500, "handle_radius": 0.020, "handle_length": 0.100,
}
TCP_Z = TOOL["sensor_length"] + TOOL["handle_length"]  # 0.1375 m: the end of the handle

GREY = "0.78 0.80 0.82 1"
BLUE = "0.33 0.52 0.70 1"
BLACK = "0.12 0.12 0.12 1"
ORANGE = "0.95 0.55 0.15 1"

# Visual (and collision) primitives per link, in the URDF link frame:
# (kind, dims, xyz, rpy, colour); cylinders are along their own z.
SHAPES = {
    "base_link": [("cylinder", (0.075, 0.086), (0, 0, 0.043), (0, 0, 0), GREY)],
    "shoulder_link": [("cylinder", (0.060, 0.135), (0, 0, 0), (0, 0, 0), BLUE)],
    "upper_arm_link": [
        ("cylinder", (0.060, 0.135), (0, 0, 0.068), (0, 0, 0), BLUE),
        ("cylinder", (0.045, 0.34), (-0.2125, 0, 0.136), (0, PI / 2, 0), GREY),
        ("cylinder", (0.055, 0.12), (-0.425, 0, 0.080), (0, 0, 0), BLUE),
    ],
    "forearm_link": [
        ("cylinder", (0.038, 0.32), (-0.196, 0, 0.017), (0, PI / 2, 0), GREY),
        ("cylinder", (0.045, 0.10), (-0.39225, 0, 0.060), (0, 0, 0), BLUE),
    ],
    "wrist_1_link": [("cylinder", (0.045, 0.095), (0, 0, 0), (0, 0, 0), BLUE)],
    "wrist_2_link": [("cylinder", (0.045, 0.090), (0, 0, 0), (0, 0, 0), BLUE)],
    "wrist_3_link": [("cylinder", (0.045, 0.02), (0, 0, -0.010), (0, 0, 0), GREY)],
}


def _f(v) -> str:
    return " ".join(f"{float(x):.10g}" for x in v)


def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _cylinder_inertia(m: float, r: float, h: float) -> np.ndarray:
    return np.diag([m * (3 * r * r + h * h) / 12, m * (3 * r * r + h * h) / 12, m * r * r / 2])


def tool_inertial() -> tuple[float, np.ndarray, np.ndarray]:
    """Mass (kg), CoM (3,) in the tool frame and inertia (3, 3) about the CoM of the tool body."""
    t = TOOL
    m1, z1 = t["sensor_mass"], t["sensor_com_z"]
    m2, z2 = t["handle_mass"], t["sensor_length"] + t["handle_length"] / 2
    m = m1 + m2
    zc = (m1 * z1 + m2 * z2) / m
    I = np.zeros((3, 3))
    for mi, zi, Ii in ((m1, z1, _cylinder_inertia(m1, t["sensor_radius"], t["sensor_length"])),
                       (m2, z2, _cylinder_inertia(m2, t["handle_radius"], t["handle_length"]))):
        d = np.array([0.0, 0.0, zi - zc])
        I += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))  # parallel axis theorem
    return m, np.array([0.0, 0.0, zc]), I


def _geometry(kind: str, dims) -> str:
    if kind == "cylinder":
        return f'<cylinder radius="{dims[0]:.6g}" length="{dims[1]:.6g}"/>'
    if kind == "sphere":
        return f'<sphere radius="{dims[0]:.6g}"/>'
    raise ValueError(kind)


def _link(name: str, mass: float, com, inertia, inertia_rpy, shapes, lines: list[str]) -> None:
    I = np.asarray(inertia, dtype=float)
    I = np.diag(I) if I.ndim == 1 else I
    lines.append(f'  <link name="{name}">')
    lines.append("    <inertial>")
    lines.append(f'      <origin xyz="{_f(com)}" rpy="{_f(inertia_rpy)}"/>')
    lines.append(f'      <mass value="{mass:.10g}"/>')
    lines.append(f'      <inertia ixx="{I[0, 0]:.10g}" ixy="{I[0, 1]:.10g}" ixz="{I[0, 2]:.10g}" '
                 f'iyy="{I[1, 1]:.10g}" iyz="{I[1, 2]:.10g}" izz="{I[2, 2]:.10g}"/>')
    lines.append("    </inertial>")
    for kind, dims, xyz, rpy, colour in shapes:
        for tag in ("visual", "collision"):
            lines.append(f"    <{tag}>")
            lines.append(f'      <origin xyz="{_f(xyz)}" rpy="{_f(rpy)}"/>')
            lines.append(f"      <geometry>{_geometry(kind, dims)}</geometry>")
            if tag == "visual":
                lines.append(f'      <material name="c{colour.replace(" ", "_")}"><color rgba="{colour}"/>'
                             f"</material>")
            lines.append(f"    </{tag}>")
    lines.append("  </link>")


def _joint(name, kind, parent, child, xyz, rpy, lines, i=None) -> None:
    lines.append(f'  <joint name="{name}" type="{kind}">')
    lines.append(f'    <parent link="{parent}"/>')
    lines.append(f'    <child link="{child}"/>')
    lines.append(f'    <origin xyz="{_f(xyz)}" rpy="{_f(rpy)}"/>')
    if kind == "revolute":
        lines.append('    <axis xyz="0 0 1"/>')
        lines.append(f'    <limit lower="{-2 * PI:.10g}" upper="{2 * PI:.10g}" effort="{EFFORT[i]:g}" '
                     f'velocity="{VELOCITY[i]:.10g}"/>')
        lines.append('    <dynamics damping="0" friction="0"/>')
    lines.append("  </joint>")


def generate(skew: bool = False) -> str:
    """The URDF text.

    Parameters
    ----------
    skew : bool
        Test variant: the F/T joint is rotated and offset, the tool's inertial frame is
        rotated and off-axis, and the TCP is offset. The physics must not care; a sensor
        model that assumes aligned frames fails on it.
    """
    d, a, alpha = UR5_DH
    lines = ['<?xml version="1.0"?>',
             "<!-- Generated by lfd_ds/robots/assets/make_urdf.py; sources in README.md. Do not edit. -->",
             f'<robot name="ur5_cb3_ft300{"_skew" if skew else ""}">']
    bm, bI = BASE
    _link("base_link", bm, (0, 0, 0.043), bI, (0, 0, 0), SHAPES["base_link"], lines)
    parent = "base_link"
    for i, (name, m, com_dh, inertia, irpy) in enumerate(LINKS):
        # joint i+1 origin = Tx(a_i) Rx(alpha_i) Tz(d_{i+1}) of the previous DH frame
        a_prev = a[i - 1] if i > 0 else 0.0
        al_prev = alpha[i - 1] if i > 0 else 0.0
        xyz = np.array([a_prev, 0.0, 0.0]) + _rx(al_prev) @ np.array([0.0, 0.0, d[i]])
        _joint(JOINTS[i], "revolute", parent, name, xyz, (al_prev, 0, 0), lines, i)
        com_link = np.array([a[i], 0.0, 0.0]) + _rx(alpha[i]) @ np.asarray(com_dh)
        _link(name, m, com_link, inertia, irpy, SHAPES[name], lines)
        parent = name

    mt, com_t, I_t = tool_inertial()
    t = TOOL
    tool_shapes = [
        ("cylinder", (t["sensor_radius"], t["sensor_length"]), (0, 0, t["sensor_length"] / 2),
         (0, 0, 0), BLACK),
        ("cylinder", (t["handle_radius"], t["handle_length"]),
         (0, 0, t["sensor_length"] + t["handle_length"] / 2), (0, 0, 0), ORANGE),
    ]
    ft_xyz, ft_rpy, tool_rpy, tcp_xyz, tcp_rpy = (0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, TCP_Z), (0, 0, 0)
    if skew:
        ft_xyz, ft_rpy = (0.01, -0.005, 0.002), (0.3, -0.2, 0.5)
        tool_rpy = (0.4, 0.1, -0.3)
        com_t = com_t + np.array([0.006, -0.004, 0.0])
        I_t = np.diag([4.0e-4, 6.0e-4, 2.5e-4])
        tcp_xyz, tcp_rpy = (0.015, -0.01, TCP_Z), (0.2, 0.0, -0.4)
    _joint("ft_joint", "fixed", "wrist_3_link", "tool_link", ft_xyz, ft_rpy, lines)
    _link("tool_link", mt, com_t, I_t, tool_rpy, tool_shapes, lines)
    _joint("tcp_joint", "fixed", "tool_link", "tcp", tcp_xyz, tcp_rpy, lines)
    # a massless frame needs an explicit zero inertial: PyBullet gives mass 1 kg otherwise
    lines.append('  <link name="tcp">')
    lines.append('    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0"/>'
                 '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>')
    lines.append("  </link>")
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def tcp_transform(skew: bool = False) -> np.ndarray:
    """Flange-to-TCP transform (4, 4) of the generated model."""
    T = np.eye(4)
    if not skew:
        T[2, 3] = TCP_Z
        return T
    A = np.eye(4)
    A[:3, :3] = _rpy_matrix((0.3, -0.2, 0.5))
    A[:3, 3] = (0.01, -0.005, 0.002)
    B = np.eye(4)
    B[:3, :3] = _rpy_matrix((0.2, 0.0, -0.4))
    B[:3, 3] = (0.015, -0.01, TCP_Z)
    return A @ B


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(Path(__file__).with_name("ur5.urdf")))
    parser.add_argument("--skew", action="store_true", help="write the skewed test variant")
    args = parser.parse_args(argv)
    atomic_write_text(args.out, generate(skew=args.skew))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
