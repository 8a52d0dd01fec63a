"""MJCF of the Experiment 1 scene: table, board (or hub, or lock) with rounded-rim holes,
a free object, the arm and a gripper whose fingers close on force-limited servos and
whose tips (each on its own six PDMS springs, tips.py) hold the object by friction.

The arm, the tips' bodies and IMU sites and the contact settings are the slot world's
(mjcf.py, gripper.py); what is new is the physical grasp and the holes' geometry.
Frames: world z up, z = 0 the board's top face; board frame = the hole frame (origin at
the entrance centre, prongs' holes at x = prong.x); object and gripper frames as in
parts.py and docs/sim.md.
"""

from __future__ import annotations

import math

import numpy as np

from trantac.sim.gripper import FINGER_GEOM, FINGER_MASS, NO_COL, _tip_body, f9
from trantac.sim.insertion.config import InsertionWorldConfig
from trantac.sim.insertion.parts import Prong, TaskSpec
from trantac.sim.mjcf import (CONTACT_SOLIMP, EDGE_RADIUS, FLANGE_Z, GRIPPER_MASS, HAND_SENSORS, _arm_actuators,
                              _arm_joints)

# Collision groups: the object (type 2) collides with the supports (board, table, holder:
# type 1) and with the pads (type 4); nothing else collides.
OBJ_COL = 'contype="2" conaffinity="5"'
SUPPORT_COL = 'contype="1" conaffinity="2"'
PAD_COL = 'contype="4" conaffinity="0"'
WALL = 4e-3  # m, wall thickness around each hole inside the board's cut-out
ROUND_SEGMENTS = 24  # the round hole's wall is a 24-gon: its corners add at most 0.07 mm to a 15.5 mm hole
RIM_SEGMENTS = 12  # its rim a 12-gon of capsules: at the corners the rounded edge recedes by 0.28 mm
CAMERA_POS = (0.075, 0.0, -0.095)  # m, gripper frame: beside the fingers near the flange
CAMERA_LOOK = (-0.01, 0.0, 0.09)  # m, gripper frame: the point the optical axis passes through
SUPPORT_RGBA = "0.25 0.4 0.65 1"
FINGER_COUPLING_TIMECONST = 2e-3  # s, stiff: a few um of differential motion at the task's loads


def _box(half, pos, extra: str = "") -> str:
    return f'<geom type="box" size="{f9(half)}" pos="{f9(pos)}" {extra}/>'


def rect_hole(prong: Prong, clearance: float, depth: float, height: float) -> tuple[list[str], tuple[float, float]]:
    """Geoms of a rectangular hole with a rounded rim (the slot world's construction:
    per side a wall box, a top box set back by the rim radius, a capsule along the rim),
    and the half-size of the cut-out they fill. Blind when depth < height."""
    ax, ay = (s / 2 for s in prong.opening(clearance))
    cx, cy, r, x0 = ax + WALL, ay + WALL, EDGE_RADIUS, prong.x
    g = []
    for s in (-1, 1):
        g.append(_box(((cx - ax) / 2, cy, (depth - r) / 2), (x0 + s * (ax + cx) / 2, 0, -(depth + r) / 2)))
        g.append(_box(((cx - ax - r) / 2, cy, r / 2), (x0 + s * (ax + r + cx) / 2, 0, -r / 2)))
        g.append(_box((ax, (cy - ay) / 2, (depth - r) / 2), (x0, s * (ay + cy) / 2, -(depth + r) / 2)))
        g.append(_box((ax + r, (cy - ay - r) / 2, r / 2), (x0, s * (ay + r + cy) / 2, -r / 2)))
        g.append(f'<geom type="capsule" size="{r}" fromto="{f9((x0 + s * (ax + r), -(ay + r), -r))} '
                 f'{f9((x0 + s * (ax + r), ay + r, -r))}"/>')
        g.append(f'<geom type="capsule" size="{r}" fromto="{f9((x0 - ax - r, s * (ay + r), -r))} '
                 f'{f9((x0 + ax + r, s * (ay + r), -r))}"/>')
    if depth < height:
        g.append(_box((cx, cy, (height - depth) / 2), (x0, 0, -(height + depth) / 2)))
    return g, (cx, cy)


def _ring(x0: float, inner: float, reach_to: float, z0: float, z1: float, n: int) -> list[str]:
    """n boxes whose inner faces form an n-gon with flats at radius `inner`, each reaching
    the square cut-out of half-size `reach_to`, from z0 to z1."""
    g = []
    for i in range(n):
        th = 2 * math.pi * i / n
        u = np.array([math.cos(th), math.sin(th)])
        reach = reach_to / max(abs(u[0]), abs(u[1]))  # to the square cut-out's edge along u
        half_t = reach * math.tan(math.pi / n) + 1e-4  # overlapping neighbours: no slits
        mid = (inner + reach) / 2
        g.append(f'<geom type="box" size="{f9(((reach - inner) / 2, half_t, (z1 - z0) / 2))}" '
                 f'pos="{f9((x0 + mid * u[0], mid * u[1], (z0 + z1) / 2))}" euler="0 0 {th:.9g}"/>')
    return g


def round_hole(prong: Prong, clearance: float, depth: float, height: float) -> tuple[list[str], tuple[float, float]]:
    """Geoms of a round hole with a rounded rim, filling a square cut-out: the wall a
    ROUND_SEGMENTS-gon whose flats are at the hole's radius (this sets the fit); the rim
    a RIM_SEGMENTS-gon of capsules on top boxes set back by the rim radius (coarser: a
    prong pressed on the rim touches half as many geoms, the episode's costliest state)."""
    rh = prong.opening(clearance)[0] / 2
    c, r, x0 = rh + WALL, EDGE_RADIUS, prong.x
    g = _ring(x0, rh, c, -depth, -r, ROUND_SEGMENTS) + _ring(x0, rh + r, c, -r, 0.0, RIM_SEGMENTS)
    n = RIM_SEGMENTS
    for i in range(n):
        th = 2 * math.pi * i / n
        u, v = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th), math.cos(th)])
        p, h = (rh + r) * u, (rh + r) * math.tan(math.pi / n)
        a, b = p - h * v, p + h * v
        g.append(f'<geom type="capsule" size="{r}" fromto="{f9((x0 + a[0], a[1], -r))} {f9((x0 + b[0], b[1], -r))}"/>')
    if depth < height:
        g.append(_box((c, c, (height - depth) / 2), (x0, 0, -(height + depth) / 2)))
    return g, (c, c)


def board_geoms(task: TaskSpec, clearance: float) -> list[str]:
    """The board (hub, lock) as boxes around the cut-outs of its holes, which lie in a row
    along x at y = 0, plus the holes' own geoms. Top face at z = 0."""
    h, (bx, by) = task.board_height, task.board_half
    holes = []
    for p in sorted(task.prongs, key=lambda p: p.x):
        fn = round_hole if p.shape == "round" else rect_hole
        geoms, (cx, cy) = fn(p, clearance, task.hole_depth, h)
        holes.append((p.x - cx, p.x + cx, cy, geoms))
    out, x = [], -bx
    for x0, x1, cy, geoms in holes + [(bx, bx, 0.0, [])]:
        if x0 - x > 1e-6:  # a full-depth column between cut-outs
            out.append(_box(((x0 - x) / 2, by, h / 2), ((x + x0) / 2, 0, -h / 2)))
        if x1 > x0:
            for s in (-1, 1):  # the board beside the cut-out
                out.append(_box(((x1 - x0) / 2, (by - cy) / 2, h / 2), ((x0 + x1) / 2, s * (by + cy) / 2, -h / 2)))
        out += geoms
        x = x1
    return out


def holder_geoms(task: TaskSpec) -> list[str]:
    """A loose holder (four walls around a pocket) that keeps a thin object upright on the
    table; its origin is the pocket's centre on the table."""
    px, py = (s / 2 for s in task.holder)
    w, hh = 4e-3, task.holder_height
    return [_box((px + w, w / 2, hh / 2), (0, s * (py + w / 2), hh / 2)) for s in (-1, 1)] + \
           [_box((w / 2, py, hh / 2), (s * (px + w / 2), 0, hh / 2)) for s in (-1, 1)]


def object_geoms(task: TaskSpec, cfg: InsertionWorldConfig) -> str:
    """The object's geoms; they take precedence (priority 1) in their contacts with the
    supports, so the task's contact time constant applies there."""
    tc = task.contact_timeconst or cfg.contact_timeconst
    out = []
    for i, p in enumerate(task.parts()):
        common = (f'pos="{f9(p.pos)}" rgba="{f9(p.rgba)}" density="{p.density}" {OBJ_COL} '
                  f'friction="{task.friction} 0.005 0.0001" priority="1" solref="{tc:.6g} {cfg.contact_dampratio}"')
        size = f9(p.size) if p.kind == "box" else f"{p.size[0]} {p.size[2]}"
        out.append(f'<geom name="obj_{i}" type="{p.kind}" size="{size}" {common}/>')
    out.append('<site name="object_bottom" pos="0 0 0" size="0.001"/>')
    out += [f'<site name="prong_{p.name}" pos="{p.x} 0 0" size="0.001"/>' for p in task.prongs]
    return "".join(out)


def _tip_joints(cfg: InsertionWorldConfig, side: str) -> str:
    """Six spring joints of one tip (tips.py `tip_table`, gripper axes at the tip centre;
    their damping is set from the mass matrix at load) and the pad's collision block (the
    elastomer block; its face towards the object is the tip's contact face)."""
    t = cfg.tip
    joints = "".join(
        f'<joint name="tip_{side}_{n}" type="{"hinge" if n.startswith("r") else "slide"}" '
        f'axis="{f9({"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}[n[-1]])}" stiffness="{k:.6g}" damping="0"/>'
        for n, k in t.tip_table().items()
    )
    d0, dmax, width = cfg.pad_solimp
    # the whole elastomer block collides (a thin skin let a fast-closing pad pass through)
    contact = (f'{PAD_COL} priority="2" mass="0" friction="{cfg.grip_mu} 0.005 0.0001" '
               f'solref="{cfg.pad_timeconst:.6g} 1" solimp="{d0} {dmax} {width} 0.5 2" rgba="0.95 0.95 0.9 0"')
    if cfg.pad_collider == "box":
        shape = f'type="box" size="{t.side / 2} {t.thickness / 2} {t.side / 2}"'
    else:  # the same block as a convex mesh (see pad_asset)
        shape = 'type="mesh" mesh="pad_block"'
    return joints + f'<geom name="padc_{side}" {shape} pos="0 0 0" {contact}/>'


def pad_asset(cfg: InsertionWorldConfig) -> str:
    """The pad block as an 8-vertex convex mesh, so that pad-object pairs take MuJoCo's
    general convex collider (multiple contacts per face with multiccd) instead of its
    box-box primitive, which can drop three of a pressed face's four contacts in one step:
    the held part then spins in the pads and is thrown out at metres per second
    (docs/sim.md, "The physical grasp")."""
    if cfg.pad_collider != "mesh":
        return ""
    h = (cfg.tip.side / 2, cfg.tip.thickness / 2, cfg.tip.side / 2)
    v = " ".join(f"{sx * h[0]:.6g} {sy * h[1]:.6g} {sz * h[2]:.6g}" for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1))
    return f'<asset><mesh name="pad_block" vertex="{v}"/></asset>'


def fingers(cfg: InsertionWorldConfig) -> str:
    """Two fingers on slide joints along the closing axis (joint value = the pad face's
    distance from the TCP), each carrying its tip."""
    out = []
    for side, s in (("left", 1.0), ("right", -1.0)):
        tip = _tip_body(cfg, side, s * cfg.tip.thickness / 2, _tip_joints(cfg, side))
        out.append(f"""
        <body name="finger_{side}" pos="0 0 0" gravcomp="1">
          <joint name="finger_{side}" type="slide" axis="0 {s:g} 0" range="0 0.05"/>
          <geom {FINGER_GEOM} pos="0 {s * (cfg.tip.thickness + 0.003):.6g} -0.03" {NO_COL}
                rgba="0.3 0.3 0.35 1" mass="{FINGER_MASS}"/>
          {tip}
        </body>""")
    return "".join(out)


def finger_actuators(cfg: InsertionWorldConfig) -> str:
    """Position servos on the fingers, force capped at the grasp force (a gripper's
    force-controlled close), critically damped for the finger and its tip."""
    m = FINGER_MASS + cfg.tip.mass
    kv = 2 * math.sqrt(cfg.finger_kp * m)
    f = cfg.grasp_force
    return "".join(f'<position name="finger_{s}" joint="finger_{s}" kp="{cfg.finger_kp:.6g}" kv="{kv:.6g}" '
                   f'forcerange="{-f:.6g} {f:.6g}"/>' for s in ("left", "right"))


def camera(cfg: InsertionWorldConfig) -> str:
    """The wrist camera (a RealSense D435i's RGB field of view, `camera_fov_deg`) on the
    gripper's +x side near the flange, looking down past the fingers; image right is the
    gripper's -y, image up (nearly) its -x. Intrinsics from a focal length and a sensor
    size, so the horizontal and vertical fields are both the sensor's."""
    pos, look = np.array(CAMERA_POS), np.array(CAMERA_LOOK)
    zc = -(look - pos) / np.linalg.norm(look - pos)
    yc = np.array([-1.0, 0.0, 0.0]) - np.dot([-1.0, 0.0, 0.0], zc) * zc
    yc /= np.linalg.norm(yc)
    xc = np.cross(yc, zc)
    focal = 1.93e-3  # m; only the ratio to the sensor size matters
    sw, sh = (2 * focal * math.tan(math.radians(a) / 2) for a in cfg.camera_fov_deg)
    return (f'<camera name="wrist" pos="{f9(pos)}" xyaxes="{f9(xc)} {f9(yc)}" focal="{focal} {focal}" '
            f'sensorsize="{sw:.9g} {sh:.9g}" resolution="{cfg.image_width} {cfg.image_height}"/>')


def _contact_sensor(name: str, body2: str) -> str:
    return f'<contact name="{name}" body1="object" body2="{body2}" data="found force" reduce="netforce" num="1"/>'


def build_scene(cfg: InsertionWorldConfig, task: TaskSpec) -> str:
    """The whole scene of one task as an MJCF string."""
    tc = cfg.contact_timeconst
    support = f'{SUPPORT_COL} friction="{task.friction} 0.005 0.0001" rgba="{SUPPORT_RGBA}"'
    board = "".join(g.replace("/>", f" {support}/>") for g in board_geoms(task, cfg.clearance))
    holder = ""
    if task.holder is not None:
        holder = "".join(g.replace("/>", f' {SUPPORT_COL} rgba="0.5 0.5 0.5 1"/>') for g in holder_geoms(task))
        holder = f'<body name="holder" pos="0 0 {-task.board_height}">{holder}</body>'
    return f"""
<mujoco model="trantac_insertion_{task.name}">
  <compiler angle="radian" autolimits="true"/>
  <!-- the slot world's options (docs/physics.md): elliptic cones with a no-slip pass -->
  <option timestep="{cfg.physics_dt:.9g}" integrator="implicitfast" solver="Newton" iterations="20"
          ls_iterations="8" tolerance="1e-8" gravity="0 0 -9.80665" cone="elliptic" noslip_iterations="4">
    {'<flag multiccd="enable"/>' if cfg.pad_collider == "mesh" else ""}
  </option>
  <visual>
    <quality shadowsize="0" offsamples="0" numslices="12" numstacks="6"/>
    <global offwidth="{max(cfg.image_width, 320)}" offheight="{max(cfg.image_height, 240)}"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4"/>
  </visual>
  {pad_asset(cfg)}
  <default>
    <geom solref="{tc:.6g} {cfg.contact_dampratio}" solimp="{CONTACT_SOLIMP}"/>
  </default>
  <worldbody>
    <light name="top" pos="0.05 -0.1 0.8" dir="0 0.1 -1" diffuse="0.5 0.5 0.5" castshadow="false"/>
    <body name="table" pos="0 0 {-task.board_height}">
      <geom name="table" type="plane" size="0.5 0.5 0.01" {SUPPORT_COL} friction="0.4 0.005 0.0001"
            rgba="0.35 0.3 0.25 1"/>
    </body>
    <body name="board" pos="0 0 0">{board}<site name="hole" pos="0 0 0" size="0.001"/></body>
    {holder}
    <body name="object" pos="0 0 0.2">
      <freejoint name="object"/>
      {object_geoms(task, cfg)}
    </body>
    <body name="wrist" pos="0 0 0" gravcomp="1">
        {_arm_joints()}
        <inertial pos="0 0 {-FLANGE_Z - 0.01}" mass="0.2" diaginertia="2e-4 2e-4 2e-4"/>
        <body name="gripper" pos="0 0 0" quat="0 1 0 0" gravcomp="1">
          <inertial pos="0 0 -0.085" mass="{GRIPPER_MASS}" diaginertia="8e-4 8e-4 4e-4"/>
          <site name="ft" pos="0 0 {FLANGE_Z}" size="0.004"/>
          <site name="tcp" pos="0 0 0" size="0.001"/>
          <geom type="box" size="0.035 0.03 0.025" pos="0 0 -0.085" {NO_COL} rgba="0.2 0.2 0.22 1"/>
          {camera(cfg)}
          {fingers(cfg)}
        </body>
    </body>
  </worldbody>
  <equality>
    <!-- the fingers are coupled (a parallel gripper's rack and pinion): they close
         symmetrically about the TCP; without it both force-capped servos saturate on a
         held object and the pair floats sideways -->
    <joint name="finger_coupling" joint1="finger_left" joint2="finger_right" polycoef="0 1 0 0 0"
           solref="{FINGER_COUPLING_TIMECONST} 1"/>
  </equality>
  <actuator>
    {_arm_actuators(cfg)}
    {finger_actuators(cfg)}
  </actuator>
  <sensor>
    {HAND_SENSORS}
    {_contact_sensor("touch", "board")}
    {_contact_sensor("on_table", "table")}
    {_contact_sensor("in_holder", "holder") if task.holder is not None else ""}
    {_contact_sensor("pad_left", "tip_left")}
    {_contact_sensor("pad_right", "tip_right")}
  </sensor>
</mujoco>
"""
