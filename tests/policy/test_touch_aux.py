"""The auxiliary touch head: labels from the demonstrated chunk, a loss that trains the
IMU encoder, and no head (nor loss) unless asked for."""

import pytest
import torch

from _policy_helpers import fake_obs, tiny_config
from trantac.policy import DiffusionPolicy
from trantac.policy.model import TOUCH_CLASSES


def _pose_down(b, yaw):
    c, s = torch.cos(yaw), torch.sin(yaw)
    z = torch.zeros(b)
    rot6d = torch.cat([torch.stack([c, s, z], 1), torch.stack([s, -c, z], 1)], 1)  # gripper z down
    return torch.cat([torch.zeros(b, 3), rot6d], 1)[:, None].repeat(1, 2, 1)


def test_labels_follow_the_chunks_sideways_move_in_the_hand_frame():
    pol = DiffusionPolicy(tiny_config("tactile", touch_aux_weight=1.0))
    yaw = torch.tensor([0.0, 0.5, -0.5, 0.3, 0.0, 0.2])
    pose = _pose_down(6, yaw)
    x_col, y_col = pose[:, -1, 3:6], pose[:, -1, 6:9]
    moves = torch.stack([2e-3 * x_col[0], -2e-3 * x_col[1], 2e-3 * y_col[2], -2e-3 * y_col[3],
                         torch.tensor([1e-4, 0, 0]), torch.tensor([0, 0, -5e-3])])  # tremor, straight down
    action = torch.zeros(6, 16, 10)
    action[:, -1, :3] = moves
    got = [TOUCH_CLASSES[i] for i in pol.touch_labels(action, pose)]
    assert got == ["+x", "-x", "+y", "-y", "none", "none"]


def test_aux_loss_adds_to_the_diffusion_loss_and_trains_the_imu_encoder():
    cfg = tiny_config("tactile", touch_aux_weight=1.0)
    torch.manual_seed(0)
    pol = DiffusionPolicy(cfg)
    batch = fake_obs(cfg)
    noise = torch.randn(2, 16, 10)
    t = torch.tensor([3, 40])
    with_aux = pol.compute_loss(batch, noise, t)
    plain = DiffusionPolicy(tiny_config("tactile"))
    plain.load_state_dict({k: v for k, v in pol.state_dict().items() if not k.startswith("touch_head")})
    assert with_aux > plain.compute_loss(batch, noise, t)  # + cross-entropy > 0
    pol.zero_grad()
    ce = torch.nn.functional.cross_entropy(pol.touch_logits(batch), pol.touch_labels(
        batch["action"], batch["observation.state.ee_pose"]))
    ce.backward()
    assert pol.imu.proj.weight.grad.abs().sum() > 0  # the head's gradient reaches the encoder
    assert all(p.grad is None for p in pol.unet.parameters())  # and not the U-Net


def test_no_head_by_default_and_bad_values_refused():
    pol = DiffusionPolicy(tiny_config("tactile"))
    assert not hasattr(pol, "touch_head")
    with pytest.raises(ValueError, match="touch head"):
        pol.touch_logits(fake_obs(pol.config))
    assert not hasattr(DiffusionPolicy(tiny_config("proprio", touch_aux_weight=1.0)), "touch_head")  # no IMU
    with pytest.raises(ValueError, match="touch_aux"):
        tiny_config("tactile", touch_aux_weight=-1.0)
