"""Inference-only forms of the network: TorchScript traces, and a bfloat16 copy.

Two costs bound a chunk on a CPU, one per preset:

- The cpu preset's chunk is a few hundred small operations, bound by Python dispatch.
  Tracing the per-frame encoders, the fusion and the U-Net for one batch size (TorchScript)
  removes most of it; the numbers stay the same.
- The paper preset's chunk is bound by reading its ~90 M weights. At batch 1 a 1024-channel
  kernel-5 convolution over 4 positions reads 21 MB for 21 M multiply-adds, so float32
  runs at the memory's pace. `precision="bfloat16"` keeps a bfloat16 copy of the U-Net's
  and the camera encoder's weights: half the bytes, and on CPUs with AMX-BF16 (Intel Xeon
  since Sapphire Rapids) oneDNN's bfloat16 matmul and 2-d convolution run at 2-2.5x
  float32. The U-Net's convolutions along time go through unfold + matmul, because
  PyTorch's bfloat16 Conv1d at batch 1 is slower than its float32 one; normalisations and
  activations stay float32 between them. The transformers (IMU, fusion) stay float32:
  they are small. A bfloat16 chunk differs from the float32 one by about 1 % of the
  noise prediction (tests/policy/test_fast_inference.py bounds it), so it is an option,
  not the default.
"""

from __future__ import annotations

import copy
import warnings

import torch
import torch.nn.functional as F
from torch import nn

PRECISIONS = ("float32", "bfloat16")


class _UnfoldConv1d(nn.Module):
    """A Conv1d (no dilation, one group) as pad + unfold + matmul in `dtype`; float32 in and out."""

    def __init__(self, conv: nn.Conv1d, dtype: torch.dtype) -> None:
        super().__init__()
        if conv.dilation[0] != 1 or conv.groups != 1 or conv.padding_mode != "zeros":
            raise ValueError("only plain Conv1d layers are converted")
        self.kernel, self.stride, self.pad = conv.kernel_size[0], conv.stride[0], int(conv.padding[0])
        w = conv.weight.detach().permute(0, 2, 1).reshape(conv.out_channels, -1)  # (out, k * in), k outer
        self.register_buffer("weight", w.to(dtype).contiguous())
        self.register_buffer("bias", None if conv.bias is None else conv.bias.detach().to(dtype))

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, C, L) -> (B, out, L')
        x = F.pad(x, (self.pad, self.pad)).to(self.weight.dtype).transpose(1, 2)  # (B, L, C)
        cols = x.unfold(1, self.kernel, self.stride)  # (B, L', C, k)
        cols = cols.transpose(2, 3).reshape(x.shape[0], cols.shape[1], -1)  # (B, L', k * C)
        return F.linear(cols, self.weight, self.bias).transpose(1, 2).float()


class _CastLinear(nn.Module):
    def __init__(self, lin: nn.Linear, dtype: torch.dtype) -> None:
        super().__init__()
        self.register_buffer("weight", lin.weight.detach().to(dtype))
        self.register_buffer("bias", None if lin.bias is None else lin.bias.detach().to(dtype))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.linear(x.to(self.weight.dtype), self.weight, self.bias).float()


class _CastModule(nn.Module):
    """A whole module in `dtype` and channels-last: float32 (N, C, H, W) in, float32 out."""

    def __init__(self, module: nn.Module, dtype: torch.dtype) -> None:
        super().__init__()
        self.module = copy.deepcopy(module).to(dtype).to(memory_format=torch.channels_last)
        self.dtype = dtype

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.module(x.to(self.dtype).contiguous(memory_format=torch.channels_last)).float()


def lowered_unet(unet: nn.Module, dtype: torch.dtype) -> nn.Module:
    """A copy of the U-Net whose Conv1d and Linear layers compute in `dtype`."""
    out = copy.deepcopy(unet)

    def swap(m: nn.Module) -> None:
        for name, child in m.named_children():
            if isinstance(child, nn.Conv1d):
                setattr(m, name, _UnfoldConv1d(child, dtype))
            elif isinstance(child, nn.Linear):
                setattr(m, name, _CastLinear(child, dtype))
            else:
                swap(child)

    swap(out)
    return out.eval()


def lowered_vision(vision: nn.Module, dtype: torch.dtype) -> nn.Module:
    """The camera encoder computing in `dtype`, channels-last."""
    return _CastModule(vision, dtype).eval()


class FrameEncoder(nn.Module):
    """One frame's observations -> the per-frame features (DiffusionPolicy.frame_features)."""

    def __init__(self, policy: nn.Module, vision: nn.Module | None) -> None:
        super().__init__()
        self.policy, self.vision = policy, vision

    def forward(self, obs: dict[str, torch.Tensor]) -> list[torch.Tensor]:
        return self.policy.frame_features(obs, steps=1, vision=self.vision)


class Conditioner(nn.Module):
    """The To frames' features and the proprioception -> the U-Net's condition."""

    def __init__(self, policy: nn.Module) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, obs: dict[str, torch.Tensor], *parts: torch.Tensor) -> torch.Tensor:
        return self.policy.condition(list(parts), obs)[0]


class StudentSampler(nn.Module):
    """A consistency student's chunk from its condition, `len(timesteps)` steps, to SI:
    (cond (B, G), noise (steps, B, Ta, A), pose (B, To, 9)) -> (B, Ta, A). Traced, it
    takes the sampler's few dozen small operations out of Python too."""

    def __init__(self, policy: nn.Module, unet: nn.Module, timesteps, alphas_cumprod: torch.Tensor,
                 clip: bool) -> None:
        super().__init__()
        self.policy, self.unet, self.timesteps, self.clip = policy, unet, [int(t) for t in timesteps], clip
        self.register_buffer("alphas_cumprod", alphas_cumprod.clone().float(), persistent=False)

    def forward(self, cond: torch.Tensor, noise: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
        from trantac.policy.config import ACTION_KEY
        from trantac.policy.consistency import consistency_sample

        x0 = consistency_sample(self.unet, cond, tuple(noise.shape[1:]), self.timesteps, self.alphas_cumprod,
                                self.clip, noise=noise)
        return self.policy.from_model_actions(self.policy.normalizer.unnormalize(ACTION_KEY, x0), pose)


def trace(module: nn.Module, inputs: tuple) -> torch.jit.ScriptModule | None:
    """A TorchScript trace of `module` for these input shapes, or None (with a warning)
    where this torch build cannot trace it: inference then runs eagerly."""
    with torch.no_grad(), warnings.catch_warnings():
        # GroupNorm's batch-size check warns under tracing; the batch size is fixed here.
        warnings.simplefilter("ignore", torch.jit.TracerWarning)
        # torch.jit is deprecated in favour of torch.compile, whose CPU compile takes far
        # longer than an episode; should tracing ever go away, inference stays eager.
        warnings.simplefilter("ignore", DeprecationWarning)
        try:
            return torch.jit.trace(module, inputs, check_trace=False, strict=False)
        except Exception as exc:  # pragma: no cover - depends on the torch build
            warnings.warn(f"tracing {type(module).__name__} failed ({exc}); inference runs eagerly", RuntimeWarning)
            return None
