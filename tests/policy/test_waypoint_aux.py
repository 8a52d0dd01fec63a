"""The auxiliary waypoint head: labels from the demonstration's own gripper changes, in the
hand frame, a loss that trains the camera encoder, and no head unless asked for."""

import numpy as np
import pytest
import torch

from _policy_helpers import fake_obs, tiny_config
from trantac.data.windows import waypoint_positions
from trantac.policy import DiffusionPolicy
from trantac.policy.config import WAYPOINT_KEY


def test_waypoints_are_the_next_gripper_change_then_the_last_frame():
    T = 10
    pos = np.stack([np.arange(T), np.zeros(T), np.zeros(T)], 1).astype(float)
    cmd = np.array([0.05] * 4 + [0.0] * 6)  # open for 4 frames, closed from frame 4 on
    wp = waypoint_positions(pos, cmd)
    assert wp[:, 0].tolist() == [4, 4, 4, 4, 4, 9, 9, 9, 9, 9]  # frame 4 is at its waypoint
    # a grasp and a release: each frame points to the next change
    cmd = np.array([0.05] * 3 + [0.0] * 4 + [0.05] * 3)
    assert waypoint_positions(pos, cmd)[:, 0].tolist() == [3, 3, 3, 3, 7, 7, 7, 7, 9, 9]
    # a command that never changes (Experiment 2's held object): the end is the waypoint
    assert waypoint_positions(pos, np.zeros(T))[:, 0].tolist() == [9] * T
    with pytest.raises(ValueError, match="positions"):
        waypoint_positions(pos[:, :2], cmd)


def test_targets_are_in_the_latest_hand_frame():
    pol = DiffusionPolicy(tiny_config("vision", waypoint_aux_weight=1.0))
    yaw = 0.4
    c, s = float(np.cos(yaw)), float(np.sin(yaw))
    rot6d = torch.tensor([c, s, 0.0, s, -c, 0.0])  # columns x, y of a gripper pointing down
    pose = torch.cat([torch.tensor([0.1, 0.2, 0.3]), rot6d])[None, None].repeat(1, 2, 1)
    wp = torch.tensor([[0.1, 0.2, 0.3]]) + 0.01 * torch.tensor([[c, s, 0.0]])  # 10 mm along gripper x
    got = pol.waypoint_targets(wp, pose)[0]
    assert torch.allclose(got, torch.tensor([0.01, 0.0, 0.0]), atol=1e-7)


def _batch(cfg):
    b = fake_obs(cfg)
    b[WAYPOINT_KEY] = torch.randn(2, 3) * 0.01
    return b


def test_loss_adds_to_the_diffusion_loss_and_trains_the_camera_alone():
    cfg = tiny_config("vision", waypoint_aux_weight=1.0)
    torch.manual_seed(0)
    pol = DiffusionPolicy(cfg)
    batch = _batch(cfg)
    noise, t = torch.randn(2, 16, 10), torch.tensor([3, 40])
    plain = DiffusionPolicy(tiny_config("vision"))
    plain.load_state_dict({k: v for k, v in pol.state_dict().items() if not k.startswith("waypoint_head")})
    assert pol.compute_loss(batch, noise, t) > plain.compute_loss(batch, noise, t)
    pol.zero_grad()
    err = pol.waypoint_offsets(batch) - pol.waypoint_targets(batch[WAYPOINT_KEY], batch["observation.state.ee_pose"])
    err.square().sum().backward()
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in pol.vision.parameters())
    assert all(p.grad is None for p in pol.unet.parameters())
    with pytest.raises(KeyError, match="waypoint"):
        pol.compute_loss(fake_obs(cfg), noise, t)


def test_the_head_learns_a_waypoint_seen_in_the_image():
    """A bright square's place in the frame is the waypoint: a few hundred steps of the
    auxiliary loss alone bring the head's error well under the labels' spread."""
    cfg = tiny_config("vision", waypoint_aux_weight=1.0)
    torch.manual_seed(0)
    pol = DiffusionPolicy(cfg)
    h, w = cfg.image_shape[1:]
    g = torch.Generator().manual_seed(1)

    def scenes(n):
        cx = torch.randint(4, w - 8, (n,), generator=g)
        cy = torch.randint(4, h - 8, (n,), generator=g)
        img = torch.zeros(n, cfg.obs_horizon, *cfg.image_shape)
        for i in range(n):
            img[i, :, :, cy[i]:cy[i] + 4, cx[i]:cx[i] + 4] = 1.0
        pose = torch.zeros(n, cfg.obs_horizon, 9)
        pose[..., 3], pose[..., 7] = 1.0, -1.0  # gripper x = world x, gripper y = -world y
        wp = torch.stack([(cx - w / 2) * 1e-3, (cy - h / 2) * 1e-3, torch.zeros(n)], 1)
        return {"observation.image.wrist": img, "observation.state.ee_pose": pose, WAYPOINT_KEY: wp}

    opt = torch.optim.Adam([*pol.vision.parameters(), *pol.waypoint_head.parameters()], lr=3e-3)
    for _ in range(300):
        b = scenes(32)
        err = pol.waypoint_offsets(b) - pol.waypoint_targets(b[WAYPOINT_KEY], b["observation.state.ee_pose"])
        loss = err.square().mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    b = scenes(64)
    with torch.no_grad():
        err = pol.waypoint_offsets(b) - pol.waypoint_targets(b[WAYPOINT_KEY], b["observation.state.ee_pose"])
    spread = pol.waypoint_targets(b[WAYPOINT_KEY], b["observation.state.ee_pose"])[:, :2].std()
    assert err[:, :2].square().mean().sqrt() < 0.3 * spread


def test_no_head_by_default_nor_without_a_camera():
    pol = DiffusionPolicy(tiny_config("vision"))
    assert not hasattr(pol, "waypoint_head")
    with pytest.raises(ValueError, match="waypoint head"):
        pol.waypoint_offsets(fake_obs(pol.config))
    assert not hasattr(DiffusionPolicy(tiny_config("tactile", waypoint_aux_weight=1.0)), "waypoint_head")
    with pytest.raises(ValueError, match="waypoint_aux"):
        tiny_config("vision", waypoint_aux_weight=-1.0)


def test_the_estimate_conditions_the_unet_and_only_its_own_loss_trains_the_head():
    """waypoint_condition: the head's (detached) estimate is the condition's last three
    numbers; the diffusion loss reaches the camera encoder but not the head."""
    cfg = tiny_config("trantac", waypoint_aux_weight=1.0, waypoint_condition=True)
    torch.manual_seed(0)
    pol = DiffusionPolicy(cfg)
    batch = _batch(cfg)
    with torch.no_grad():
        cond = pol.encode_obs(batch)
        est = pol.waypoint_offsets(batch) / cfg.waypoint_aux_scale
    plain = DiffusionPolicy(tiny_config("trantac", waypoint_aux_weight=1.0))
    assert cond.shape[1] == plain.global_cond_dim + 3 == pol.global_cond_dim
    torch.testing.assert_close(cond[:, -3:], est)
    pol.zero_grad()
    pol.unet(torch.randn(2, 16, 10), torch.tensor([3, 40]), pol.encode_obs(batch)).square().sum().backward()
    assert all(p.grad is None or not p.grad.any() for p in pol.waypoint_head.parameters())
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in pol.vision.parameters())
    with pytest.raises(ValueError, match="waypoint head"):
        tiny_config("trantac", waypoint_condition=True)
