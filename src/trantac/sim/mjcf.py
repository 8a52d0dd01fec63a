"""MJCF builder: the scene is assembled from small parts (arm, gripper with tips,
object, slot board). Frames are described in gripper.py and docs/sim.md."""

from __future__ import annotations

import numpy as np

from trantac.sim.config import WorldConfig
from trantac.sim.gripper import NO_COL, f9, lumped_hand
from trantac.sim.objects import ObjectSpec, ellipse_vertices

BOARD_HALF = 0.06  # m, half the board's outer size
GRIPPER_MASS = 0.6  # kg, gripper housing below the F/T sensor
FLANGE_Z = -0.12  # m, F/T sensor (flange) position in the gripper frame
# The hand's sensors, in the order the worlds read them from sensordata: both tips'
# accelerometer and gyro, then the wrist F/T at the flange.
HAND_SENSORS = """<accelerometer name="acc_left" site="imu_left"/>
    <gyro name="gyro_left" site="imu_left"/>
    <accelerometer name="acc_right" site="imu_right"/>
    <gyro name="gyro_right" site="imu_right"/>
    <force name="ft_force" site="ft"/>
    <torque name="ft_torque" site="ft"/>"""
WRIST_FOVY_DEG = 45.0  # vertical field of view of the wrist camera (a real one is cropped to it)
EDGE_RADIUS = 3e-4  # m, rounding of the opening's rim (printed PLA edges: 0.2-0.4 mm)
# Contact impedance rising from 0 at first touch to 0.95 at 50 um of penetration: the force
# grows smoothly from zero, stiffening like a Hertzian contact (docs/physics.md). A
# contact near-rigid from the first micrometre bounces off a corner for single steps; a
# 20 um ramp still let a fast-landing corner jump into the stiff regime within one
# 3500 Hz step (a one-sample spike that dt/2 did not reproduce).
CONTACT_SOLIMP = "0 0.95 0.00005 0.5 2"

# Collision groups: the object (2, 1) collides only with the board (1, 2); gripper parts
# collide with nothing (the object is held by the pads; the fingers stay 20+ mm above the
# object's bottom, and the task never brings them to the board).
OBJ_COL = 'contype="2" conaffinity="1"'
BOARD_COL = 'contype="1" conaffinity="2"'


ARM_JOINTS = ("arm_x", "arm_y", "arm_z", "arm_yaw", "arm_pitch", "arm_roll")


def _arm_joints() -> str:
    """The arm as six actuated joints from the world: slides along world x, y, z carry the
    TCP, then intrinsic z-x-y hinges about it (far from gimbal lock for a gripper pointing
    within 60 degrees of straight down). Real joints, so the IMUs see every motion the arm
    makes (a mocap parent would move the wrist without giving it any velocity)."""
    axes = ((1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, 1), (1, 0, 0), (0, 1, 0))
    return "".join(
        f'<joint name="{n}" type="{"slide" if i < 3 else "hinge"}" axis="{f9(a)}"/>'
        for i, (n, a) in enumerate(zip(ARM_JOINTS, axes))
    )


def _arm_actuators(cfg: WorldConfig) -> str:
    """Joint servos with the stiffness and damping of an impedance-controlled arm at its
    flange (docs/physics.md): the servo gains are the arm's Cartesian impedance."""
    out = []
    for i, n in enumerate(ARM_JOINTS):
        kp, kv = (cfg.arm_k_lin, cfg.arm_c_lin) if i < 3 else (cfg.arm_k_rot, cfg.arm_c_rot)
        out.append(f'<position name="{n}" joint="{n}" kp="{kp:.6g}" kv="{kv:.6g}"/>')
    return "\n    ".join(out)


def _object_xml(obj: ObjectSpec) -> tuple[str, str]:
    """(asset xml, body xml) of the object, a rigid child of the grasp body (its pose in
    the grasp is set at reset)."""
    assets, geoms = [], []
    for i, p in enumerate(obj.parts):
        common = (f'pos="{f9(p.pos)}" rgba="{f9(p.rgba)}" density="{p.density}" {OBJ_COL} '
                  f'friction="{obj.friction} 0.005 0.0001"')
        if p.kind == "box":
            geoms.append(f'<geom name="obj_{i}" type="box" size="{f9(p.size)}" {common}/>')
        elif p.kind == "cylinder":
            geoms.append(f'<geom name="obj_{i}" type="cylinder" size="{p.size[0]} {p.size[2]}" {common}/>')
        elif p.kind == "ellipse":
            assets.append(f'<mesh name="ellipse_{i}" vertex="{f9(ellipse_vertices(*p.size))}"/>')
            geoms.append(f'<geom name="obj_{i}" type="mesh" mesh="ellipse_{i}" {common}/>')
        else:
            raise ValueError(f"unknown part kind {p.kind}")
    body = f"""
    <body name="object" pos="0 0 0.03">
      {''.join(geoms)}
      <site name="object_bottom" pos="0 0 0" size="0.001"/>
    </body>"""
    return "".join(assets), body


def _board_xml(obj: ObjectSpec) -> str:
    """A board (mocap, so reset can place it) with a rectangular through-opening, top face
    at the body origin. The opening's rim is rounded with radius EDGE_RADIUS, as a printed
    or machined edge is: per side a lower box (the slot wall), an upper box set back by
    the radius, and a capsule along the rim. A sharp box-on-box edge contact is degenerate
    (MuJoCo's box-box routine flips its single contact point between the two ends of the
    line contact, step after step); a capsule rim gives a stable line contact."""
    wx, wy = obj.opening
    b, h, r = BOARD_HALF, obj.slot_depth, EDGE_RADIUS
    geoms = []

    def box(half, pos):
        geoms.append(f'<geom type="box" size="{f9(half)}" pos="{f9(pos)}"')

    for sx in (-1, 1):  # walls at x = +-wx/2, full length along y
        box(((b - wx / 2) / 2, b, (h - r) / 2), (sx * (wx / 2 + (b - wx / 2) / 2), 0, -(h + r) / 2))
        box(((b - wx / 2 - r) / 2, b, r / 2), (sx * (wx / 2 + r + (b - wx / 2 - r) / 2), 0, -r / 2))
    for sy in (-1, 1):  # walls at y = +-wy/2, between the x walls
        box((wx / 2, (b - wy / 2) / 2, (h - r) / 2), (0, sy * (wy / 2 + (b - wy / 2) / 2), -(h + r) / 2))
        box((wx / 2 + r, (b - wy / 2 - r) / 2, r / 2), (0, sy * (wy / 2 + r + (b - wy / 2 - r) / 2), -r / 2))
    rims = [f'<geom type="capsule" size="{r} {wy / 2 + r:.9g}" pos="{f9((sx * (wx / 2 + r), 0, -r))}" '
            f'quat="0.7071068 0.7071068 0 0"' for sx in (-1, 1)]
    rims += [f'<geom type="capsule" size="{r} {wx / 2 + r:.9g}" pos="{f9((0, sy * (wy / 2 + r), -r))}" '
             f'quat="0.7071068 0 0.7071068 0"' for sy in (-1, 1)]
    common = f'{BOARD_COL} friction="{obj.friction} 0.005 0.0001" rgba="0.25 0.4 0.65 1"'
    body = "".join(f'{g} name="board_{i}" {common}/>' for i, g in enumerate(geoms + rims))
    return f"""
    <body name="board" mocap="true" pos="0 0 0">
      {body}
      <site name="slot_centre" pos="0 0 0" size="0.001"/>
    </body>"""


def _camera(cfg: WorldConfig) -> str:
    """Wrist camera on the gripper housing, beside the fingers on the +x side, looking
    down past the held object's lower end at the board (MuJoCo cameras look along their
    -z); image up is the gripper's -x (away from the camera), image right its -y."""
    pos = np.array([0.06, 0.0, -0.05])
    look = np.array([-0.005, 0.0, 0.04]) - pos
    zc = -look / np.linalg.norm(look)
    yc = np.array([-1.0, 0.0, 0.0]) - np.dot([-1.0, 0.0, 0.0], zc) * zc  # image up
    yc /= np.linalg.norm(yc)
    xc = np.cross(yc, zc)
    return f'<camera name="wrist" pos="{f9(pos)}" xyaxes="{f9(xc)} {f9(yc)}" fovy="{WRIST_FOVY_DEG:g}"/>'


def build_mjcf(cfg: WorldConfig, obj: ObjectSpec) -> str:
    """The whole scene for one object as an MJCF string."""
    dt = cfg.physics_dt
    tc = cfg.contact_timeconst
    obj_assets, obj_body = _object_xml(obj)
    return f"""
<mujoco model="trantac_slot_{obj.name}">
  <compiler angle="radian" autolimits="true"/>
  <!-- elliptic friction cones with a no-slip pass: a stuck contact stays stuck instead of
       creeping, and slip onsets do not depend on the time step (docs/physics.md) -->
  <option timestep="{dt:.9g}" integrator="implicitfast" solver="Newton" iterations="20"
          ls_iterations="8" tolerance="1e-8" gravity="0 0 -9.80665" cone="elliptic"
          noslip_iterations="4"/>
  <visual>
    <quality shadowsize="0" offsamples="0" numslices="12" numstacks="6"/>
    <global offwidth="{max(cfg.image_width, 320)}" offheight="{max(cfg.image_height, 240)}"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4"/>
  </visual>
  <default>
    <!-- object-board contact: see docs/physics.md ("Contact") for the choice -->
    <geom solref="{tc:.6g} {cfg.contact_dampratio}" solimp="{CONTACT_SOLIMP}"/>
  </default>
  <asset>
    {obj_assets}
  </asset>
  <worldbody>
    <light pos="0 0 1" dir="0 0 -1" diffuse="0.5 0.5 0.5" castshadow="false"/>
    <!-- plain floor: a texture costs 15 % of a software-rendered frame -->
    <geom name="floor" type="plane" size="0.5 0.5 0.01" pos="0 0 -0.03" rgba="0.12 0.12 0.12 1" {NO_COL}/>
    {_board_xml(obj)}
    <body name="wrist" pos="0 0 0" gravcomp="1">
        {_arm_joints()}
        <inertial pos="0 0 {-FLANGE_Z - 0.01}" mass="0.2" diaginertia="2e-4 2e-4 2e-4"/>
        <!-- the gripper points down at zero joint angles: +z_gripper = -z_world -->
        <body name="gripper" pos="0 0 0" quat="0 1 0 0" gravcomp="1">
          <inertial pos="0 0 -0.085" mass="{GRIPPER_MASS}" diaginertia="8e-4 8e-4 4e-4"/>
          <site name="ft" pos="0 0 {FLANGE_Z}" size="0.004"/>
          <site name="tcp" pos="0 0 0" size="0.001"/>
          <geom type="box" size="0.035 0.03 0.025" pos="0 0 -0.085" {NO_COL} rgba="0.2 0.2 0.22 1"/>
          {_camera(cfg)}
          {lumped_hand(cfg, obj, obj_body)}
        </body>
    </body>
  </worldbody>
  <actuator>
    {_arm_actuators(cfg)}
  </actuator>
  <sensor>
    {HAND_SENSORS}
    <!-- privileged: net object-board contact force, per sample, for the probe and tests -->
    <contact name="touch" body1="object" body2="board" data="found force" reduce="netforce" num="1"/>
  </sensor>
</mujoco>
"""
