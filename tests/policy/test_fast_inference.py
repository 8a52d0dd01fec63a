"""The compiled inference paths (TorchScript traces, ONNX Runtime), the runner's per-frame
feature cache and the bfloat16 copy give the chunks the eager network gives."""

import numpy as np
import pytest
import torch

from _policy_helpers import fake_obs, tiny_config
from trantac.policy import DiffusionPolicy, PolicyRunner
from trantac.policy.config import ANCHOR_KEY, GRIPPER_KEY, VARIANTS
from trantac.policy.fast import OrtModule, _UnfoldConv1d, lowered_unet
from trantac.training.distill import student_config

CASES = [(v, {}) for v in sorted(VARIANTS)] + [("vision", {"gripper_state": True})] + [
    (v, {"waypoint_aux_weight": 1.0, "waypoint_condition": True}) for v in ("vision", "trantac")] + [
    ("trantac", {"gripper_state": True, "ee_frame": False, "absolute_height": True}),
    ("vision", {"gripper_state": True, "ee_frame": False, "height_floor": True, "absolute_xy": True}),
    ("vision", {"gripper_state": True, "ee_frame": False, "height_ceiling": True,
                "search_anchor": (0.0, 0.0, 0.03, 0.015)}),
    ("trantac", {"gripper_state": True, "ee_frame": False, "vision_skip": True})]


def _policy(variant, student=False, **kw):
    torch.manual_seed(0)
    cfg = tiny_config(variant, **kw)
    pol = DiffusionPolicy(student_config(cfg, solver_steps=4) if student else cfg).eval()
    if cfg.height_floor:  # a floor the random chunks cross, so that the clamp is compiled too
        pol.height_floor.fill_(0.0)
    if cfg.height_ceiling:
        pol.height_ceiling.fill_(0.0)
    return pol


def _obs(cfg, seed=0):
    obs = {k: v for k, v in fake_obs(cfg, b=1, seed=seed).items() if k != "action"}
    obs[GRIPPER_KEY] = torch.rand(1, cfg.obs_horizon, 1) * 0.08
    if cfg.search_anchor is not None:
        obs[ANCHOR_KEY] = torch.tensor([[0.6, -1.2, 1.0]])
    return obs


def _chunk(pol, obs, steps, **kw):
    with torch.inference_mode():
        return pol.generate_actions(obs, num_inference_steps=steps, generator=torch.Generator().manual_seed(5), **kw)


@pytest.mark.parametrize("variant,kw", CASES)
@pytest.mark.parametrize("student", [False, True])
@pytest.mark.parametrize("backend", ["torch", "onnxruntime"])
def test_compiled_chunks_equal_eager_ones(variant, kw, student, backend):
    pol = _policy(variant, student, **kw)
    obs = _obs(pol.config)
    steps = 2 if student else 3
    eager = _chunk(pol, obs, steps)
    eager_ddpm = None if student else _chunk(pol, obs, steps, sampler="ddpm")
    pol.enable_fast_inference(1, backend=backend)
    assert pol._fast_backend[1] == backend
    assert ("frames" in pol._fast[1]) == bool(pol.frame_shapes())
    compiled = _chunk(pol, obs, steps)
    # the whole chunk after the frame encoders is one compiled sampler graph; the
    # standalone U-Net and conditioning wait until a sampler without one needs them
    assert {k.split(":")[0] for k in pol._fast[1]} >= {"consistency" if student else "ddim"}
    assert not {"unet", "condition"} & set(pol._fast[1])
    if not student:
        ddpm = _chunk(pol, obs, steps, sampler="ddpm")
        assert {"unet", "condition"} <= set(pol._fast[1])
        torch.testing.assert_close(ddpm, eager_ddpm, rtol=0, atol=1e-5)
    if backend == "onnxruntime":
        assert all(isinstance(m, OrtModule) for m in pol._fast[1].values())
    assert not any(m.training for m in pol.modules())  # exporting left the policy in eval mode
    torch.testing.assert_close(compiled, eager, rtol=0, atol=1e-5)
    other = _obs(pol.config, seed=1)  # the compiled form is not tied to its example inputs
    pol2 = _policy(variant, student, **kw)
    torch.testing.assert_close(_chunk(pol, other, steps), _chunk(pol2, other, steps), rtol=0, atol=1e-5)


def test_the_backend_is_chosen_and_checked():
    pol = _policy("tactile", student=True)
    runner = PolicyRunner(pol, num_inference_steps=1)
    assert runner.backend == "onnxruntime"  # the CPU default where it is installed
    assert PolicyRunner(_policy("tactile", student=True), num_inference_steps=1, backend="torch").backend == "torch"
    assert PolicyRunner(_policy("tactile", student=True), num_inference_steps=1, fast=False).backend == "eager"
    with pytest.raises(ValueError, match="backend"):
        pol.enable_fast_inference(1, backend="tensorrt")
    with pytest.raises(ValueError, match="bfloat16"):
        pol.enable_fast_inference(1, "bfloat16", backend="onnxruntime")
    pol.enable_fast_inference(1, "bfloat16")  # auto: bfloat16 copies are torch traces
    assert pol._fast_backend[1] == "torch"


@pytest.mark.parametrize("backend", ["torch", "onnxruntime"])
def test_the_compiled_path_still_checks_shapes(backend):
    pol = _policy("tactile")
    pol.enable_fast_inference(1, backend=backend)
    obs = _obs(pol.config)
    obs["observation.imu.left"] = obs["observation.imu.left"][:, :, 1:]
    with pytest.raises(ValueError, match="observation.imu.left"):
        _chunk(pol, obs, 2)


@pytest.mark.parametrize("variant", ["trantac", "vision", "proprio"])
@pytest.mark.parametrize("every", [1, 2])
def test_runner_encodes_each_frame_once_and_matches_the_full_encode(variant, every, monkeypatch):
    pol = _policy(variant, student=True)
    runner = PolicyRunner(pol, num_inference_steps=1, seed=3)
    reference = _policy(variant, student=True)  # eager, encodes all To frames at every call
    encoded = []
    real = pol.fast_frame_features
    monkeypatch.setattr(pol, "fast_frame_features", lambda obs: encoded.append(1) or real(obs))
    g = torch.Generator().manual_seed(3)
    calls = 0
    for k in range(6):
        step = {key: v[0, 0].numpy() for key, v in _obs(pol.config, seed=10 + k).items()}
        runner.observe(step)
        if k % every:
            continue
        state = runner.generator.get_state()
        chunk = runner.predict_chunk()
        calls += 1
        with torch.inference_mode():
            ref = reference.generate_actions(runner.batch(), num_inference_steps=1, generator=g.set_state(state))
        np.testing.assert_allclose(chunk, ref[0].numpy(), rtol=0, atol=1e-5)
    frames_needed = 0 if variant == "proprio" else (6 if every == 1 else 1 + 2 * (calls - 1))
    assert len(encoded) == frames_needed  # at every frame one new frame; the first fills the history


def test_unfold_convolution_is_the_convolution():
    torch.manual_seed(0)
    for k, stride, pad in ((5, 1, 2), (3, 2, 1), (1, 1, 0)):
        conv = torch.nn.Conv1d(12, 7, k, stride, pad).eval()
        x = torch.randn(2, 12, 16)
        with torch.no_grad():
            torch.testing.assert_close(_UnfoldConv1d(conv, torch.float32)(x), conv(x), rtol=0, atol=1e-5)


@pytest.mark.parametrize("variant", ["trantac", "vision"])
def test_bfloat16_chunks_stay_close_to_float32(variant):
    pol = _policy(variant, student=True)
    x = torch.randn(1, pol.config.action_horizon, pol.config.action_dim)
    k, cond = torch.tensor([30]), torch.randn(1, pol.global_cond_dim)
    with torch.no_grad():
        ref = pol.unet(x, k, cond)
        low = lowered_unet(pol.unet, torch.bfloat16)(x, k, cond)
    assert low.dtype == torch.float32
    assert ((low - ref).norm() / ref.norm()).item() < 0.03  # bfloat16 keeps 8 bits of mantissa
    obs = _obs(pol.config)
    fp32 = _chunk(pol, obs, 1)
    pol.enable_fast_inference(1, "bfloat16")
    bf16 = _chunk(pol, obs, 1)
    # in the normalised action space [-1, 1] the chunks agree to a few hundredths
    span = pol.normalizer.unnormalize("action", torch.ones(10)) - pol.normalizer.unnormalize("action", -torch.ones(10))
    assert ((bf16 - fp32).abs() / span.abs().clamp(min=1e-6)).max().item() < 0.05
    with pytest.raises(ValueError, match="precision"):
        pol.enable_fast_inference(1, "float16")


def test_the_fast_asinh_is_asinh():
    from trantac.policy.model import asinh

    x = torch.cat([torch.randn(10_000) * s for s in (1e-6, 1e-2, 1.0, 30.0, 1e4)])
    torch.testing.assert_close(asinh(x), torch.asinh(x), rtol=2e-6, atol=3e-7)
    assert torch.equal(asinh(-x), -asinh(x)) and asinh(torch.zeros(1)).item() == 0.0
