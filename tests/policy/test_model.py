import pytest
import torch

from _policy_helpers import fake_obs, tiny_config
from trantac.policy import DiffusionPolicy
from trantac.policy.config import VARIANTS
from trantac.policy.encoders import IMUEncoder


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_loss_and_sampling_shapes(variant):
    cfg = tiny_config(variant)
    pol = DiffusionPolicy(cfg)
    batch = fake_obs(cfg)
    loss = pol.compute_loss(batch)
    assert loss.ndim == 0 and torch.isfinite(loss)
    loss.backward()
    grads = [p.grad for p in pol.parameters() if p.requires_grad]
    assert all(g is not None for g in grads), "every parameter of the variant takes part"
    pol.eval()
    for sampler, steps in (("ddpm", 5), ("ddim", 3)):
        act = pol.generate_actions(batch, sampler=sampler, num_inference_steps=steps)
        assert act.shape == (2, 16, 10) and torch.isfinite(act).all()


def test_variants_read_only_their_inputs():
    cfg = tiny_config("vision")
    batch = fake_obs(cfg)
    del batch["observation.imu.left"], batch["observation.state.wrench"]
    DiffusionPolicy(cfg).compute_loss(batch)  # IMU and wrench are not needed
    cfg = tiny_config("tactile")
    batch = fake_obs(cfg)
    del batch["observation.imu.right"]
    with pytest.raises(KeyError, match="observation.imu.right"):
        DiffusionPolicy(cfg).compute_loss(batch)


def test_wrong_shapes_are_reported():
    cfg = tiny_config("tactile")
    batch = fake_obs(cfg)
    batch["observation.imu.left"] = batch["observation.imu.left"][:, :, :100]
    with pytest.raises(ValueError, match="observation.imu.left"):
        DiffusionPolicy(cfg).compute_loss(batch)


def test_sampling_is_seeded_and_unnormalised():
    cfg = tiny_config("tactile", relative_position=False)
    pol = DiffusionPolicy(cfg).eval()
    stats = {k: {"mean": torch.zeros(d).numpy(), "std": torch.ones(d).numpy(),
                 "min": torch.full((d,), 10.0).numpy(), "max": torch.full((d,), 12.0).numpy()}
             for k, d in (("action", 10), ("observation.state.ee_pose", 9),
                          ("observation.imu.left", 6), ("observation.imu.right", 6))}
    pol.normalizer.fit(stats)
    obs = fake_obs(cfg, b=1)
    a = pol.generate_actions(obs, generator=torch.Generator().manual_seed(3))
    b = pol.generate_actions(obs, generator=torch.Generator().manual_seed(3))
    assert torch.equal(a, b)
    # clip_sample keeps the normalised chunk in [-1, 1]: actions stay in the data's range
    assert a.min() >= 10.0 - 1e-5 and a.max() <= 12.0 + 1e-5


def _bursts(n: int, g: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """(n, 146, 6) windows with a 20 ms damped 300 Hz burst at a random onset on ax, and
    its sign (n,) in {0, 1}; sensor-like noise elsewhere."""
    t = torch.arange(146) / 3500.0
    onset = torch.rand(n, 1, generator=g) * 0.02
    tt = (t[None] - onset).clamp(min=0)
    burst = torch.where(t[None] >= onset, torch.sin(2 * torch.pi * 300 * tt) * torch.exp(-tt / 0.006), 0.0)
    sign = torch.randint(0, 2, (n,), generator=g)
    x = torch.randn(n, 146, 6, generator=g) * 0.3
    x[:, :, 0] += 3.0 * (2.0 * sign[:, None] - 1.0) * burst
    return x, sign


@pytest.mark.parametrize("patch", [1, 4])
def test_imu_encoder_learns_the_sign_of_a_short_transient(patch):
    """The decision that matters in closed loop: the direction of the correction, read
    from the sign of a ~20 ms contact transient anywhere in the 146-sample window. A
    briefly trained encoder (per-sample and patch tokens) must classify it."""
    torch.manual_seed(0)
    g = torch.Generator().manual_seed(1)
    enc = IMUEncoder(146, 6, 32, 1, 4, 64, patch)
    head = torch.nn.Linear(32, 2)
    opt = torch.optim.Adam([*enc.parameters(), *head.parameters()], lr=3e-3)
    tip = torch.zeros(32, dtype=torch.long)
    for _ in range(160):
        x, y = _bursts(32, g)
        loss = torch.nn.functional.cross_entropy(head(enc(x, tip)), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
    x, y = _bursts(200, g)
    with torch.no_grad():
        acc = (head(enc(x, torch.zeros(200, dtype=torch.long))).argmax(1) == y).float().mean()
    assert acc > 0.9, f"sign accuracy {acc:.2f}"


def test_imu_encoder_tip_embedding_distinguishes_tips():
    enc = IMUEncoder(146, 6, 16, 1, 2, 32, 8).eval()
    x = torch.randn(1, 146, 6)
    with torch.no_grad():
        a = enc(x, torch.tensor([0]))
        b = enc(x, torch.tensor([1]))
    assert not torch.allclose(a, b)


def test_relative_positions_round_trip_and_shift_with_the_pose():
    cfg = tiny_config("tactile")
    assert cfg.relative_position
    pol = DiffusionPolicy(cfg).eval()
    obs = fake_obs(cfg, b=2)
    act, pose = obs["action"], obs["observation.state.ee_pose"]
    rel = pol.to_model_actions(act, pose)
    assert torch.allclose(rel[..., :3], act[..., :3] - pose[:, -1:, :3])
    assert torch.equal(rel[..., 3:], act[..., 3:])
    assert torch.allclose(pol.from_model_actions(rel, pose), act)


def test_conditioning_pose_is_relative_in_xy_only():
    cfg = tiny_config("tactile")
    pol = DiffusionPolicy(cfg)
    pose = fake_obs(cfg)["observation.state.ee_pose"]
    rel = pol.to_model_pose(pose)
    assert torch.equal(rel[:, -1, :2], torch.zeros(2, 2))
    assert torch.allclose(rel[:, 0, :2], pose[:, 0, :2] - pose[:, -1, :2])
    assert torch.equal(rel[..., 2:], pose[..., 2:])
    # a shift of the whole scene in xy does not change what the policy sees
    shifted = pose.clone()
    shifted[..., :2] += 0.05
    with torch.no_grad():
        pol.eval()
        obs = fake_obs(cfg)
        a = pol.encode_obs(obs)
        obs["observation.state.ee_pose"] = shifted
        assert torch.allclose(pol.encode_obs(obs), a, atol=1e-5)


def test_gripper_state_conditions_the_policy_and_is_required():
    cfg = tiny_config("vision", gripper_state=True)
    assert "observation.state.gripper" in cfg.observation_keys
    assert "observation.state.gripper" not in tiny_config("vision").observation_keys
    pol = DiffusionPolicy(cfg).eval()
    batch = fake_obs(cfg)
    batch["observation.state.gripper"] = torch.full((2, cfg.obs_horizon, 1), 0.032)
    open_cond = pol.encode_obs(batch)
    closed = dict(batch, **{"observation.state.gripper": torch.zeros(2, cfg.obs_horizon, 1)})
    assert not torch.allclose(open_cond, pol.encode_obs(closed))
    assert open_cond.shape[1] == pol.global_cond_dim
    del batch["observation.state.gripper"]
    with pytest.raises(KeyError, match="observation.state.gripper"):
        pol.compute_loss(batch)


def test_vision_skip_gives_a_fused_policy_the_camera_features_directly():
    base = tiny_config("trantac")
    cfg = tiny_config("trantac", vision_skip=True)
    plain, skip = DiffusionPolicy(base).eval(), DiffusionPolicy(cfg).eval()
    assert skip.global_cond_dim == plain.global_cond_dim + cfg.obs_horizon * cfg.vision_dim
    obs = fake_obs(cfg)
    with torch.no_grad():
        cond = skip.encode_obs(obs)
        feats = skip.frame_features(obs)[0].flatten(1)  # the camera's, (B, To * vision_dim)
    assert cond.shape[1] == skip.global_cond_dim
    n = skip.config.obs_feature_dim
    assert torch.equal(cond[:, n:n + feats.shape[1]], feats)  # right after the fused features
    loss = skip.compute_loss(obs)
    assert torch.isfinite(loss)
    with pytest.raises(ValueError, match="vision_skip"):
        tiny_config("vision", vision_skip=True)  # nothing to skip around
    with pytest.raises(ValueError, match="vision_skip"):
        tiny_config("tactile", vision_skip=True)
