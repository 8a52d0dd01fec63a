"""What the Experiment 1 demonstrator knows of the scene before it touches anything: a
vision-level estimate of the object and the hole, drawn once per episode.

A person looking through the wrist camera (or over the robot's shoulder) places the hole
to a millimetre or two, and the object well enough to grasp it; the contact strategy has
to make up the rest. So the estimate is the simulator's ground truth at reset, blurred:
the hole's position off by a random horizontal error of magnitude drawn in
`hole_error` (1-2 mm), the object's (where to grasp) by `grasp_error`, and both yaws
by a small Gaussian error. Nothing privileged is read after reset.

Keys read from `info["privileged"]` (the Experiment 1 world's API): `hole_pos`,
`hole_quat`, `grasp_tcp_pos`, `grasp_tcp_quat`, `object_bottom`, `object_quat`,
`open_width`, `grip_width`, `success_depth`, `task`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from trantac import geometry as geo


def yaw_of(R: np.ndarray) -> float:
    """rad: heading of a frame's x axis in the world's horizontal plane."""
    return float(np.arctan2(R[1, 0], R[0, 0]))


def rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def wrap(angle: float, period: float = 2 * np.pi) -> float:
    """angle wrapped into (-period/2, period/2]."""
    return float((angle + period / 2) % period - period / 2)


def _horizontal_error(rng: np.random.Generator, magnitude: tuple[float, float]) -> np.ndarray:
    r = rng.uniform(*magnitude)
    a = rng.uniform(0.0, 2 * np.pi)
    return np.array([r * np.cos(a), r * np.sin(a), 0.0])


@dataclass(frozen=True)
class SceneEstimate:
    """The demonstrator's belief, world frame, SI units."""

    hole_pos: np.ndarray  # (3,) entrance centre (z: the board's top face)
    hole_R: np.ndarray  # (3, 3) hole frame
    grasp_pos: np.ndarray  # (3,) TCP position that grasps the object
    grasp_R: np.ndarray  # (3, 3) TCP orientation that grasps it (pointing down)
    object_in_grasp: np.ndarray  # (3,) the object's bottom centre in the grasp TCP frame
    object_yaw: float  # rad, the object's heading on the table
    open_width: float  # m, a finger gap that clears the object
    success_depth: float  # m, how deep the object must go (task knowledge)
    hole_error: np.ndarray  # (3,) the estimate's error (kept for the report, never acted on)
    symmetric: bool  # the object fits its hole turned by half a turn too

    @classmethod
    def from_privileged(cls, priv: dict, rng: np.random.Generator, hole_error: tuple[float, float],
                        grasp_error: tuple[float, float], yaw_error_std: float) -> "SceneEstimate":
        e_hole = _horizontal_error(rng, hole_error)
        e_obj = _horizontal_error(rng, grasp_error)
        yaw_hole, yaw_obj = rng.normal(0.0, yaw_error_std, 2)
        hole_R = rot_z(yaw_hole) @ geo.quat_to_mat(np.asarray(priv["hole_quat"], float))
        grasp_R_true = geo.quat_to_mat(np.asarray(priv["grasp_tcp_quat"], float))
        grasp_true = np.asarray(priv["grasp_tcp_pos"], float)
        bottom_true = np.asarray(priv["object_bottom"], float)
        obj_R = geo.quat_to_mat(np.asarray(priv["object_quat"], float))
        return cls(
            hole_pos=np.asarray(priv["hole_pos"], float) + e_hole,
            hole_R=hole_R,
            grasp_pos=grasp_true + e_obj,
            grasp_R=rot_z(yaw_obj) @ grasp_R_true,
            # seen together with the grasp pose, so in its frame it is where it truly is
            object_in_grasp=grasp_R_true.T @ (bottom_true - grasp_true),
            object_yaw=yaw_of(obj_R) + yaw_obj,
            open_width=float(priv.get("open_width", float(priv.get("grip_width", 0.03)) + 0.02)),
            success_depth=float(priv["success_depth"]),
            hole_error=e_hole,
            symmetric=str(priv.get("task", "")) != "fmb_circle_square",
        )

    def grasped_off_centre(self, offset: float) -> "SceneEstimate":
        """The same belief with the grasp moved `offset` m along the grasp frame's x (the
        pads' face, which the closing fingers do not centre), the object's bottom seen from
        that grasp accordingly."""
        shift = self.grasp_R[:, 0] * offset
        return dataclasses.replace(self, grasp_pos=self.grasp_pos + shift,
                                   object_in_grasp=self.object_in_grasp - self.grasp_R.T @ shift)

    def carry_rotation(self, R_grasped: np.ndarray) -> np.ndarray:
        """TCP orientation that turns the grasped object from its heading on the table to
        the hole's (the smallest such turn; half a turn less where the object is symmetric)."""
        turn = wrap(yaw_of(self.hole_R) - self.object_yaw, np.pi if self.symmetric else 2 * np.pi)
        return rot_z(turn) @ R_grasped

    def tcp_over_hole(self, R_tcp: np.ndarray, height: float) -> np.ndarray:
        """TCP position that puts the object's bottom `height` above the estimated hole."""
        return self.hole_pos + np.array([0.0, 0.0, height]) - R_tcp @ self.object_in_grasp
