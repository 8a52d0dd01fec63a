"""Cross-axis tilt augmentation (TrainConfig.imu_tilt_mix).

A touch on an x edge turns the held object about gripper y, one on a y edge about
gripper x (runtime/tilt.py). The trained prism meets an edge along a flat side and turns
about that edge's axis only; other objects also rock about the other axis, by an amount
and with a sign that the object's shape decides and the direction does not: a round
bottom meets a straight edge at the two ends of a short chord and one end takes the load;
a thin grip (the key's 2.5 mm bow) resists a turn about gripper x only 3x more than the
pads' torsion resists one about y (trantac.sim.tips.TipParams.lumped_table), against 7x
for the 15 mm prism. Traced in closed loop (docs/BENCHMARKS.md, sixth session), a turn
about the other axis of half the main one was enough for the policy trained on the prism
alone to read a y touch on an x edge.

This augmentation shows the network such touches: per sample it mixes each axis's turn into the
other's, with coefficients r1, r2 drawn uniformly in [-R, R]:

    turn about x  += r1 * turn about y
    turn about y  += r2 * turn about x

applied to what a rigid turn of the held object does to the two chips (chip axes in
trantac.sim.gripper.CHIP_AXES; left chip x, y, z = gripper x, z, -y, right = left turned
180 degrees about the approach axis). A turn theta about gripper y reads +g theta on the
left chip's ax and -g theta on the right's (tilt_from_imu), its rate -omega on the left
gz and +omega on the right gz; a turn phi about gripper x reads +g phi / -g phi on az and
+omega / -omega on gx. Only these antisymmetric parts of ax, az, gx and gz move; ay and
gy (along the approach) are untouched. A sideways acceleration of the hand reads on the
same antisymmetric parts as a turn (gravity's projection and an acceleration are one
specific force to an accelerometer) and is mixed with it, which only adds a small motion
along the other axis. With R < 1 the larger turn still names the axis, so the direction
stays decidable; R >= 1 would make x and y touches indistinguishable and is refused.

The windows must be tared (PolicyConfig.imu_tare): untared, the chips' rest readings
(gravity's projection through the grasp's own tilt, each chip's bias) would be mixed too.

Measured on Experiment 2. Mixed both ways for every sample (sixth session): R = 0.5
lowered the unseen average on both training seeds tried (56.5 and 42.9 %, against 61.3 and
48.2 % without), R = 0.8 to 50.0 %: it gained along x and lost more along y. R = 0.15
(seventh session): 64.3 % and 46.4 % on seeds 0 and 1 against 61.9 and 50.0 %, no effect.
On the prism a y touch also turns the object about y, by up to 4 mrad with a sign the grasp
decides (benchmarks/pressed_turns.py), so mixing that into its turn about x blurred the one
thing that marks it. Mixed only into the axis the sample's touch does not turn
(`touch_axis_mask`, TrainConfig.imu_tilt_mix_by_touch; eighth session), R = 0.5: 67.9 and
58.9 % on seeds 0 and 1 against 61.9 and 50.0 %. That is what the presets train with.
R = 0.3 by touch (ninth session, seeds 0-2): 67.3 / 61.3 / 66.7 % against 67.9 / 58.9 /
64.9 % at 0.5, within the seed spread; it trades x starts for y starts.
"""

from __future__ import annotations

import torch

from trantac.policy.config import IMU_KEYS


def mix_tilt_axes(batch: dict[str, torch.Tensor], r: torch.Tensor) -> dict[str, torch.Tensor]:
    """IMU windows (B, To, W, 6) SI, tared, and r (B, 2) = (r1, r2) per sample -> the
    batch with turn about x += r1 * turn about y and turn about y += r2 * turn about x."""
    left, right = batch[IMU_KEYS[0]], batch[IMU_KEYS[1]]
    r = r.to(left)
    r1, r2 = r[:, 0, None, None], r[:, 1, None, None]  # broadcast over (To, W)
    a = 0.5 * (left[..., 0] - right[..., 0])  # g * turn about y
    b = 0.5 * (left[..., 2] - right[..., 2])  # g * turn about x
    w_y = 0.5 * (right[..., 5] - left[..., 5])  # rate about y
    w_x = 0.5 * (left[..., 3] - right[..., 3])  # rate about x
    d = torch.zeros_like(left)
    d[..., 0] = r2 * b
    d[..., 2] = r1 * a
    d[..., 3] = r1 * w_y
    d[..., 5] = -r2 * w_x
    out = dict(batch)
    out[IMU_KEYS[0]] = left + d
    out[IMU_KEYS[1]] = right - d
    return out


def touch_axis_mask(labels: torch.Tensor) -> torch.Tensor:
    """(B,) TOUCH_CLASSES indices ("none", "+x", "-x", "+y", "-y") -> (B, 2) factors for
    r = (r1, r2) of mix_tilt_axes (TrainConfig.imu_tilt_mix_by_touch): a sample moving
    along x keeps r1 (turn about x += r1 * turn about y, the turn its touch makes), one
    moving along y keeps r2, a sample with no sideways motion keeps neither."""
    from trantac.policy.model import TOUCH_CLASSES

    def moving(axis: str) -> torch.Tensor:
        return (labels == TOUCH_CLASSES.index("+" + axis)) | (labels == TOUCH_CLASSES.index("-" + axis))

    return torch.stack([moving("x"), moving("y")], dim=1).float()
