"""The gripper's mirror symmetries as training augmentation (TrainConfig.symmetry).

The two tips are identical and face each other: the left tip is the right one turned
180 degrees about the approach axis (trantac.sensing.mounting), so the hand is symmetric under
reflection in its x-z plane (y -> -y, tips swap), in its y-z plane (x -> -x, each tip
maps onto itself) and under both together (180 degrees about z, tips swap). A slot task
with a symmetric object (the 40 mm prism) is symmetric the same way. So a demonstration
mirrored through the hand is another valid demonstration: the touch on the +x edge
becomes one on the -x edge, with the IMU readings and the correction mirrored alike.
With 10 demonstrations per direction this is the cheapest way to show the network that
the direction comes from the transient's shape, not from the episode it belongs to.

What each element does to a chip's readings follows from the chips' mounting
(trantac.sensing.mounting): an element S (a diagonal matrix in the gripper frame) carries
each chip onto the one on the side it maps to, and in that chip's axes a reading becomes
P = R_to^T S R_from of it, the accelerometer's being a polar vector and the gyro's an
axial one (which picks up det S: a reflection flips it once more). For the two facing
chips P is diagonal: under a reflection ax flips and so do gy and gz; the 180-degree turn
carries one chip frame exactly onto the other (readings swap, signs stay). Poses and
actions are mirrored in the world through the latest observed pose, so the hand's own
orientation is unchanged (a reflection through its symmetry plane) and only the motion
is mirrored. Not valid for the wrist camera, which sits on the +x side, or the wrist
wrench, whose frame we do not mirror: the trainer refuses those variants.
"""

from __future__ import annotations

import numpy as np
import torch

from trantac.policy.config import ACTION_KEY, IMU_KEYS, POSE_KEY
from trantac.policy.model import mat_to_rot6d, rot6d_to_mat
from trantac.sensing.mounting import TIP_SIDE, TIPS, chip_frame

# element -> (gripper x sign, gripper y sign): 0 identity, 1 x -> -x, 2 y -> -y, 3 both
ELEMENTS = ((1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0))


def _chip_map(signs: tuple[float, float]) -> tuple[bool, tuple[float, ...]]:
    """(whether the element carries each tip onto the other, the sign per chip channel
    (ax..gz) of the readings it carries over), from the chips' mounting."""
    s = np.diag([signs[0], signs[1], 1.0])
    maps = set()
    for tip in TIPS:
        to = next(t for t in TIPS if TIP_SIDE[t] == signs[1] * TIP_SIDE[tip])
        p = chip_frame(to).T @ s @ chip_frame(tip)
        if not np.allclose(p, np.diag(np.diag(p))):
            raise ValueError(f"element {signs} does not map chip axes onto chip axes")
        d = tuple(np.diag(p))
        maps.add((to != tip, d + tuple(np.linalg.det(s) * np.array(d))))
    if len(maps) != 1:
        raise ValueError(f"element {signs} maps the two chips differently")
    return maps.pop()


_MAPS = [_chip_map(e) for e in ELEMENTS]
_SWAPS = torch.tensor([swap for swap, _ in _MAPS])  # (4,) per element
_CHANNEL_SIGNS = torch.tensor([signs for _, signs in _MAPS])  # (4, 6) per element and channel


def mirrorable(policy_config) -> bool:
    """Whether a variant's inputs can be mirrored: not the camera nor the wrench, nor a
    search anchor (a world-frame offset: the mirror is through the hand's frame)."""
    return not (policy_config.uses_vision or policy_config.uses_force
                or getattr(policy_config, "search_anchor", None) is not None)


def mirror_batch(batch: dict[str, torch.Tensor], element: torch.Tensor) -> dict[str, torch.Tensor]:
    """Apply one symmetry element (B,) in 0..3 per sample to a training batch (SI):
    IMU windows (B, To, W, 6), poses (B, To, 9), actions (B, Ta, 10). Other keys pass."""
    out = dict(batch)
    pose = batch[POSE_KEY]
    dtype = pose.dtype
    signs = torch.tensor(ELEMENTS, dtype=dtype, device=pose.device)[element]  # (B, 2)
    g = torch.diag_embed(torch.cat([signs, torch.ones_like(signs[:, :1])], dim=1))  # (B, 3, 3)
    r_ref = rot6d_to_mat(pose[:, -1, 3:9])
    w = r_ref @ g @ r_ref.transpose(1, 2)  # the mirror in world coordinates, through the hand
    p0 = pose[:, -1:, :3]

    def mirror(x: torch.Tensor) -> torch.Tensor:  # (B, T, 9+) pos + rot6d [+ rest]
        y = x.clone()
        y[..., :3] = p0 + torch.einsum("bij,btj->bti", w, x[..., :3] - p0)
        rot = rot6d_to_mat(x[..., 3:9])
        y[..., 3:9] = mat_to_rot6d(w[:, None] @ rot @ g[:, None])
        return y

    out[POSE_KEY] = mirror(pose)
    if ACTION_KEY in batch:
        out[ACTION_KEY] = mirror(batch[ACTION_KEY].to(dtype)).to(batch[ACTION_KEY].dtype)
    if IMU_KEYS[0] in batch:
        left, right = batch[IMU_KEYS[0]], batch[IMU_KEYS[1]]
        swap = _SWAPS.to(element.device)[element]  # elements 2 and 3 carry one tip onto the other
        flip = _CHANNEL_SIGNS.to(left)[element][:, None, None, :]
        s = swap[:, None, None, None]
        out[IMU_KEYS[0]] = torch.where(s, right, left) * flip
        out[IMU_KEYS[1]] = torch.where(s, left, right) * flip
    return out
