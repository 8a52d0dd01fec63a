"""A small denoiser for distilled students: an MLP over the flattened chunk.

Why a second head: a student samples in one or two network calls, and on a CPU the cpu
preset's U-Net call costs what its ~225 small ONNX nodes cost to dispatch (GroupNorm,
Mish and FiLM at every level), not what its arithmetic costs. A chunk is only
Ta x A = 16 x 10 numbers, so a few wide Linear layers hold it, in a graph of a few
dozen nodes; the paper preset's 70 M-parameter U-Net, bound by reading its weights at
batch 1, becomes a few million. A consistency student no longer walks a denoising
trajectory, so the U-Net's temporal inductive bias over many steps buys it little.

The head predicts the clean chunk with the preconditioning of consistency models
(Song et al. 2023; EDM's c_skip / c_out / c_in, written for the variance-preserving
schedule x_t = sqrt(abar) x_0 + sqrt(1 - abar) eps): x_0 = c_skip x_t + c_out F(c_in x_t, t, cond),
with c_skip the linear least-squares estimate of x_0 from x_t for data of standard
deviation SIGMA_DATA. At t = 0 it is x_t itself, at the top of the grid mostly F. It is
called like the U-Net, (x_t, t, cond) -> eps, so that every sampler and compiled graph
takes either head; `clean` gives the chunk directly, as the distillation's loss reads it.
"""

from __future__ import annotations

import torch
from torch import nn

from trantac.policy.unet import SinusoidalStepEmbedding

# The spread of a min-max-normalised chunk in [-1, 1] (a demonstration's targets span
# part of the range): the preconditioning's sigma_data.
SIGMA_DATA = 0.5


class MLPDenoiser(nn.Module):
    """Noisy chunk (B, Ta, A), step k (B,), condition (B, G) -> predicted noise (B, Ta, A)."""

    def __init__(self, action_horizon: int, action_dim: int, global_cond_dim: int, width: int, layers: int,
                 step_embed_dim: int, alphas_cumprod: torch.Tensor) -> None:
        super().__init__()
        self.shape = (action_horizon, action_dim)
        n = action_horizon * action_dim
        self.step_encoder = nn.Sequential(SinusoidalStepEmbedding(step_embed_dim),
                                          nn.Linear(step_embed_dim, step_embed_dim), nn.Mish())
        self.inp = nn.Linear(n + step_embed_dim + global_cond_dim, width)
        # residual layers: each adds Linear(Mish(h)) to h
        self.hidden = nn.ModuleList(nn.Linear(width, width) for _ in range(layers - 1))
        self.act = nn.Mish()
        self.out = nn.Linear(width, n)
        nn.init.zeros_(self.out.weight)  # F starts at zero: x_0 starts at the linear estimate c_skip x_t
        nn.init.zeros_(self.out.bias)
        # derived from the config's noise schedule, so not part of the weights
        self.register_buffer("alphas_cumprod", alphas_cumprod.detach().float().clone(), persistent=False)

    def _abar(self, k: torch.Tensor) -> torch.Tensor:
        return self.alphas_cumprod[k.long().clamp(0, len(self.alphas_cumprod) - 1)][:, None, None]

    def clean(self, sample: torch.Tensor, k: torch.Tensor, global_cond: torch.Tensor) -> torch.Tensor:
        """The predicted clean chunk (B, Ta, A) at x_t = sample."""
        a = self._abar(k)
        var = a * SIGMA_DATA ** 2 + (1 - a)
        c_skip = a.sqrt() * SIGMA_DATA ** 2 / var
        c_out = (1 - a).sqrt() * SIGMA_DATA / var.sqrt()
        h = torch.cat([(sample / var.sqrt()).flatten(1), self.step_encoder(k), global_cond], dim=-1)
        h = self.inp(h)
        for layer in self.hidden:
            h = h + layer(self.act(h))
        f = self.out(self.act(h)).view(-1, *self.shape)
        return c_skip * sample + c_out * f

    def forward(self, sample: torch.Tensor, k: torch.Tensor, global_cond: torch.Tensor) -> torch.Tensor:
        a = self._abar(k)
        x0 = self.clean(sample, k, global_cond)
        return (sample - a.sqrt() * x0) / (1 - a).sqrt()
