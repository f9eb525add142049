"""The 6-DOF lightweight robot (LWR) of the paper's Tables 2 and 3, as MuJoCo model.

Table 2 gives standard Denavit-Hartenberg parameters (they are a UR10's): frame
``i`` follows from frame ``i-1`` by ``Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.
In ``models/lwr6/lwr6.xml`` body ``link{i}`` *is* DH frame ``i``; its hinge
``joint{i}`` turns about ``z_{i-1}`` (expressed in frame ``i``) and
``joint{i} = theta_i`` exactly (no offsets). Site ``flange`` is the origin of
frame 6.

Table 3 gives each link's centre of mass "from the previous joint" without
saying in which frame. We read it in the *joint frame* ``C_i``: origin on joint
``i``'s axis at the origin of DH frame ``i-1``, turned with the joint
(``Rz(theta_i)`` applied to frame ``i-1``), ``z_C`` along the joint axis, ``y_C``
along the link towards the next joint (``-x`` of the turned frame, since
``a_2, a_3 < 0``) and ``x_C = y_C x z_C``. In that reading the centres of mass of
links 2 and 3 lie on their links (0.251 m of 0.612 m, 0.258 m of 0.572 m); read
in DH frame ``i`` they would fall 0.25 m beside them. The inertias are taken as
principal moments with ``I_x`` about the link's long axis, ``I_z`` about the joint
axis and ``I_y`` about the third axis. See ``models/lwr6/README.md``.

Units: m, rad, kg, kg*m^2.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

MODEL_DIR = Path(__file__).resolve().parent / "models" / "lwr6"
#: the LWR-only MJCF every other tool may load
LWR_XML = MODEL_DIR / "lwr6.xml"

#: standard gravity used by every model [m/s^2]
GRAVITY = 9.81

JOINTS = tuple(f"joint{i}" for i in range(1, 7))
BODIES = tuple(f"link{i}" for i in range(1, 7))
FLANGE_SITE = "flange"

#: Table 2, one row per joint: (a_i [m], d_i [m], alpha_i [rad]); theta_i is the joint.
DH = np.array(
    [
        [0.0, 0.1273, np.pi / 2],
        [-0.612, 0.0, 0.0],
        [-0.572, 0.0, 0.0],
        [0.0, 0.163941, np.pi / 2],
        [0.0, 0.1157, -np.pi / 2],
        [0.0, 0.0922, 0.0],
    ]
)

#: Table 3 masses [kg]
MASS = np.array([1.35, 3.82, 2.04, 0.32, 0.32, 0.07])
#: Table 3 link lengths l_i [m] (documentation only; the geometry is Table 2's)
LENGTH = np.array([0.038, 0.612, 0.572, 0.164, 0.116, 0.092])
#: Table 3 centres of mass [x, y, z] in the joint frame C_i (see the module docstring) [m]
COM_C = np.array(
    [
        [0.0, 0.0116, 0.0786],
        [0.0, 0.251, 0.0844],
        [0.0, 0.258, 0.0566],
        [0.0, 0.009, 0.0463],
        [0.0, 0.010, 0.0464],
        [0.0, 0.0, 0.0126],
    ]
)
#: Table 3 principal moments of inertia about the centre of mass (I_x, I_y, I_z) [kg*m^2]
INERTIA = np.array(
    [
        [4.62e-3, 5.40e-3, 4.88e-3],
        [1.20e-1, 8.08e-1, 6.96e-1],
        [8.03e-3, 2.96e-1, 2.90e-1],
        [5.35e-4, 4.79e-4, 4.07e-4],
        [5.37e-4, 4.82e-4, 4.06e-4],
        [5.72e-5, 5.95e-5, 6.57e-5],
    ]
)
#: joint range [rad]: a UR10's +-2 pi on every joint
JOINT_RANGE = (-2.0 * np.pi, 2.0 * np.pi)

#: the paper's pose for theta2..theta6 (§4) [rad]
PAPER_POSE = np.deg2rad([0.0, -45.0, 90.0, -225.0, 90.0, 0.0])


def _rx(alpha: float) -> np.ndarray:
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rz(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def dh_transform(theta: float, a: float, d: float, alpha: float) -> np.ndarray:
    """Homogeneous transform of shape (4, 4) from DH frame i-1 to frame i [m]."""
    t = np.eye(4)
    t[:3, :3] = _rz(theta) @ _rx(alpha)
    t[:3, 3] = _rz(theta) @ np.array([a, 0.0, d])
    return t


def forward_dh(theta) -> list[np.ndarray]:
    """Frames 0..6 of the DH chain for joint angles ``theta`` (6,) [rad].

    Returns
    -------
    list of ndarray of shape (4, 4)
        ``T_0i`` for i = 0..6 in the robot's base frame [m].
    """
    frames = [np.eye(4)]
    for th, (a, d, alpha) in zip(np.asarray(theta, dtype=float), DH):
        frames.append(frames[-1] @ dh_transform(th, a, d, alpha))
    return frames


def com_in_link_frame(i: int) -> np.ndarray:
    """Centre of mass of link ``i`` (1..6) in its DH frame ``i`` [m], Table 3 read in C_i."""
    a, d, alpha = DH[i - 1]
    x, y, z = COM_C[i - 1]
    # C_i = turned frame i-1 rotated +90 deg about z: x_C = y_t, y_C = -x_t.
    p_turned = np.array([-y, x, z])
    return _rx(alpha).T @ (p_turned - np.array([a, 0.0, d]))


def inertia_in_link_frame(i: int) -> np.ndarray:
    """Inertia tensor (3, 3) of link ``i`` about its centre of mass in DH frame ``i`` [kg*m^2].

    Principal axes: I_x about the turned frame's x (the long axis of links 2, 3),
    I_y about its y, I_z about the joint axis.
    """
    a, d, alpha = DH[i - 1]
    r = _rx(alpha).T  # turned frame -> frame i
    return r @ np.diag(INERTIA[i - 1]) @ r.T


def _mjcf_numbers(v) -> str:
    """Numbers as MJCF attribute text (space-separated, 10 significant digits, round-off as 0)."""
    return " ".join(f"{float(x):.10g}" if abs(x) > 1e-15 else "0" for x in v)


def _quat_rx(alpha: float) -> np.ndarray:
    return np.array([np.cos(alpha / 2), np.sin(alpha / 2), 0.0, 0.0])


def body_xml(indent: str = "    ", prefix: str = "") -> str:
    """The LWR's kinematic tree as MJCF ``<body>`` elements (no ``<mujoco>`` wrapper).

    Body ``link{i}`` is DH frame ``i``; the chain's base is the parent's frame.
    Used to write ``lwr6.xml`` and to build the closed-chain coupled model.
    """
    lines: list[str] = []
    ind = indent
    radius = [0.06, 0.05, 0.04, 0.035, 0.035, 0.03]
    for i in range(1, 7):
        a, d, alpha = DH[i - 1]
        s, c = np.sin(alpha), np.cos(alpha)
        jpos = np.array([-a, -d * s, -d * c])  # origin of frame i-1 in frame i
        axis = np.array([0.0, s, c])  # z_{i-1} in frame i
        quat = _quat_rx(alpha)
        com = com_in_link_frame(i)
        iq = _quat_rx(-alpha)  # principal axes (turned frame) in frame i
        lines.append(f'{ind}<body name="{prefix}link{i}" pos="{_mjcf_numbers([a, 0.0, d])}" quat="{_mjcf_numbers(quat)}">')
        lines.append(
            f'{ind}  <joint name="{prefix}joint{i}" type="hinge" pos="{_mjcf_numbers(jpos)}" axis="{_mjcf_numbers(axis)}"'
            f' limited="true" range="{JOINT_RANGE[0]:.10g} {JOINT_RANGE[1]:.10g}"/>'
        )
        lines.append(
            f'{ind}  <inertial pos="{_mjcf_numbers(com)}" quat="{_mjcf_numbers(iq)}" mass="{MASS[i - 1]:.10g}"'
            f' diaginertia="{_mjcf_numbers(INERTIA[i - 1])}"/>'
        )
        # visual only: a capsule from the joint-frame origin to this frame's origin
        if np.linalg.norm(jpos) > 1e-9:
            lines.append(
                f'{ind}  <geom name="{prefix}link{i}_visual" type="capsule" fromto="{_mjcf_numbers(jpos)} 0 0 0"'
                f' size="{radius[i - 1]}" contype="0" conaffinity="0" group="1" rgba="0.6 0.65 0.7 1"/>'
            )
        if i == 6:
            lines.append(f'{ind}  <site name="{prefix}{FLANGE_SITE}" pos="0 0 0" size="0.02" rgba="1 0.3 0.1 1"/>')
        ind += "  "
    for i in range(6, 0, -1):
        ind = ind[:-2]
        lines.append(f"{ind}</body>")
    return "\n".join(lines)


def mjcf_text() -> str:
    """The complete, self-contained LWR-only MJCF (the text of ``lwr6.xml``)."""
    return f"""<!-- 6-DOF LWR of Zhang, Arakelian, Veron, Chablat (HOBM + LWR paper), Tables 2-3.
     Generated by sim_backend.lwr.mjcf_text(); see README.md for conventions. SI units. -->
<mujoco model="lwr6">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 -{GRAVITY:g}" timestep="0.001" integrator="implicitfast"/>
  <worldbody>
    <geom name="floor_marker" type="cylinder" size="0.08 0.01" pos="0 0 -0.01" contype="0" conaffinity="0" group="1" rgba="0.3 0.3 0.3 1"/>
    <body name="base" pos="0 0 0">
{body_xml(indent="      ")}
    </body>
  </worldbody>
</mujoco>
"""


def write_mjcf(path: str | Path = LWR_XML) -> Path:
    """Write the LWR-only MJCF to ``path`` and return the path."""
    path = Path(path)
    path.write_text(mjcf_text())
    return path


def load_lwr_model():
    """Compile ``models/lwr6/lwr6.xml`` and return the ``mujoco.MjModel``.

    Joints ``joint1``..``joint6`` (``qpos`` = DH ``theta``), site ``flange`` at
    the origin of DH frame 6, robot base at the world origin, gravity -z.
    """
    import mujoco

    return mujoco.MjModel.from_xml_path(str(LWR_XML))
