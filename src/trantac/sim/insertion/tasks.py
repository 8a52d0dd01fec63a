"""Experiment 1's tasks as pure geometry, no physics: where an episode starts and when
it has succeeded. InsertionWorld places the bodies this decides.

Start (the paper's): the board's world pose is jittered a little, so that a policy has
to see the hole; the object stands on the table at a fixed place relative to the hole,
up to a small jitter; the gripper points down above the object's grasp pose, off it by
a random offset and yaw. Success: every prong's bottom centre inside its own hole's
opening and at least `success_depth` below the top face; nothing else decides it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trantac import geometry as geo
from trantac.sim.insertion.config import InsertionWorldConfig
from trantac.sim.insertion.parts import TaskSpec
from trantac.sim.task import gripper_quat

_Z = np.array([0.0, 0.0, 1.0])


def yaw_of(quat: np.ndarray) -> float:
    """Rotation about world z of a frame (its x axis projected on the table)."""
    r = geo.quat_to_mat(quat)
    return float(np.arctan2(r[1, 0], r[0, 0]))


@dataclass(frozen=True)
class Start:
    """An episode's start. Positions in m (world), quaternions wxyz."""

    hole_pos: np.ndarray  # (3,) entrance centre of the hole frame, on the top face (z = 0)
    hole_quat: np.ndarray  # (4,)
    object_pos: np.ndarray  # (3,) object frame origin, its bottom on the table
    object_quat: np.ndarray  # (4,)
    ee_pos: np.ndarray  # (3,) TCP
    ee_quat: np.ndarray  # (4,)


def grasp_pose(task: TaskSpec, object_pos: np.ndarray, object_quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The TCP pose that grasps the object at its nominal grip height, pads centred on it,
    pointing down with the gripper's x along the object's x."""
    p = np.asarray(object_pos, dtype=np.float64) + geo.quat_to_mat(object_quat) @ (task.grip_height * _Z)
    return p, gripper_quat(yaw_of(object_quat))


def sample_start(rng: np.random.Generator, cfg: InsertionWorldConfig, task: TaskSpec) -> Start:
    """Draw an episode's start (the draw order is part of the seeded contract)."""
    hxy = rng.uniform(-cfg.hole_xy_jitter, cfg.hole_xy_jitter, 2)
    hyaw = rng.uniform(-cfg.hole_yaw_jitter, cfg.hole_yaw_jitter)
    oxy = rng.uniform(-cfg.object_xy_jitter, cfg.object_xy_jitter, 2)
    oyaw = rng.uniform(-cfg.object_yaw_jitter, cfg.object_yaw_jitter)
    sxy = rng.uniform(-cfg.start_xy_range, cfg.start_xy_range, 2)
    sz = rng.uniform(*cfg.start_z_range)
    syaw = rng.uniform(-cfg.start_yaw_range, cfg.start_yaw_range)
    hole_pos = np.array([hxy[0], hxy[1], 0.0])
    hole_quat = geo.axis_angle_to_quat(_Z, hyaw)
    rh = geo.quat_to_mat(hole_quat)
    object_pos = hole_pos + rh @ np.array([*task.object_offset, 0.0]) + np.array([oxy[0], oxy[1], -task.board_height])
    object_quat = geo.axis_angle_to_quat(_Z, hyaw + oyaw)
    gp, _ = grasp_pose(task, object_pos, object_quat)
    ee_pos = gp + np.array([sxy[0], sxy[1], sz])
    return Start(hole_pos, hole_quat, object_pos, object_quat, ee_pos, gripper_quat(hyaw + oyaw + syaw))


def holes(task: TaskSpec, cfg: InsertionWorldConfig, hole_pos: np.ndarray, hole_quat: np.ndarray) -> list[dict]:
    """Each prong's hole in the world: name, shape, entrance centre, opening (x, y)."""
    r = geo.quat_to_mat(hole_quat)
    return [{"name": p.name, "shape": p.shape, "pos": hole_pos + r @ np.array([p.x, 0.0, 0.0]),
             "opening": np.array(p.opening(cfg.clearance))} for p in task.prongs]


def evaluate(task: TaskSpec, cfg: InsertionWorldConfig, hole_pos: np.ndarray, hole_quat: np.ndarray,
             prong_bottoms: list[np.ndarray]) -> dict:
    """Task state from each prong's bottom centre (world): depth below the top face and
    whether it is inside its own hole's opening; success needs every prong in."""
    r = geo.quat_to_mat(hole_quat)
    depths, inside = [], []
    for p, b in zip(task.prongs, prong_bottoms):
        local = r.T @ (np.asarray(b) - hole_pos) - np.array([p.x, 0.0, 0.0])
        ox, oy = p.opening(cfg.clearance)
        if p.shape == "round":
            inside.append(bool(np.hypot(local[0], local[1]) < ox / 2))
        else:
            inside.append(bool(abs(local[0]) < ox / 2 and abs(local[1]) < oy / 2))
        depths.append(-float(local[2]))
    depth = min(depths)
    return {"depth": depth, "depths": depths, "inside_opening": all(inside),
            "success_depth": task.success_depth, "success": bool(all(inside) and depth >= task.success_depth)}


def search_anchor(task: TaskSpec, above: float = 1.5e-3, radius: float = 15e-3) -> tuple[float, float, float, float]:
    """PolicyConfig.search_anchor for a task: the port's nominal place (the board is drawn
    about the world origin), the TCP height at which the object's bottom is `above` the
    top face in the nominal grasp, and a lateral gate well inside the object's start
    (object_offset: 55-75 mm off), so that the grasp beside the board never sets it."""
    if not 0 < radius < 0.8 * float(np.hypot(*task.object_offset)):
        raise ValueError(f"radius must be positive and well inside the object's start offset, got {radius}")
    return (0.0, 0.0, float(task.grip_height + above), float(radius))
