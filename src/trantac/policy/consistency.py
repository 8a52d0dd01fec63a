"""Consistency sampling: the schedule and the few-step sampler of a distilled student.

A consistency student (trantac.training.distill) keeps its teacher's network and its
epsilon output; what changes is what the output means. Read through the noise schedule,
f(x_t, t) = (x_t - sqrt(1 - abar_t) eps(x_t, t)) / sqrt(abar_t) is the clean chunk at the
end of the teacher's DDIM ODE trajectory through x_t, for every t of the solver grid, so
one evaluation gives a chunk, and k evaluations (each from the last one's chunk re-noised
to a lower t, as in multistep consistency sampling) refine it.

The solver grid is the teacher's own DDIM grid of N steps, `k * (N-1), ..., k, 0` with
k = T // N, the timesteps diffusers' DDIMScheduler visits (leading spacing, no offset):
its top timestep (90 of 100 for N = 10) keeps abar well away from zero. diffusers'
LCMScheduler, the library's consistency sampler, starts at T - 1, where the presets'
cosine schedule has abar = 2.4e-7 and reading eps as a chunk would divide by 5e-4.
The noise schedule itself (abar_t) is the teacher's DDIM scheduler's.
"""

from __future__ import annotations

import numpy as np
import torch


def solver_timesteps(num_train_timesteps: int, solver_steps: int) -> np.ndarray:
    """(N,) the DDIM-N grid, highest first: k * (N-1), ..., k, 0 with k = T // N."""
    if not 1 <= solver_steps <= num_train_timesteps:
        raise ValueError(f"solver_steps must be in [1, {num_train_timesteps}], got {solver_steps}")
    k = num_train_timesteps // solver_steps
    return np.arange(solver_steps - 1, -1, -1, dtype=np.int64) * k


def sampling_timesteps(num_train_timesteps: int, solver_steps: int, steps: int) -> np.ndarray:
    """(steps,) the grid points a `steps`-step sample visits: evenly spaced in index from
    the top (as LCMScheduler picks them), e.g. N = 10: 1 -> [90], 2 -> [90, 40],
    4 -> [90, 70, 40, 20]."""
    grid = solver_timesteps(num_train_timesteps, solver_steps)
    if not 1 <= steps <= solver_steps:
        raise ValueError(f"a student distilled over {solver_steps} solver steps samples in 1..{solver_steps} "
                         f"steps, got {steps}")
    idx = np.floor(np.linspace(0, solver_steps, num=steps, endpoint=False)).astype(np.int64)
    return grid[idx]


def _at(alphas_cumprod: torch.Tensor, t: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    """abar at timesteps t (B,), shaped to broadcast over (B, Ta, A); t < 0 is the clean end (1)."""
    a = alphas_cumprod.to(like.device, like.dtype)[t.clamp(min=0)]
    a = torch.where(t < 0, torch.ones_like(a), a)
    return a.view(-1, *([1] * (like.ndim - 1)))


def clean_from_eps(x: torch.Tensor, eps: torch.Tensor, t: torch.Tensor,
                   alphas_cumprod: torch.Tensor) -> torch.Tensor:
    """x_t and the predicted noise at t (B,) -> the predicted clean sample x_0."""
    a = _at(alphas_cumprod, t, x)
    return (x - (1 - a).sqrt() * eps) / a.sqrt()


def ddim_step(x: torch.Tensor, eps: torch.Tensor, t: torch.Tensor, t_prev: torch.Tensor,
              alphas_cumprod: torch.Tensor, clip: bool, rederive_eps: bool = True) -> torch.Tensor:
    """One deterministic DDIM step x_t -> x_{t_prev} per sample (t_prev < 0: to the clean
    end), clipping x_0 to [-1, 1] when the policy samples with clip_sample. rederive_eps:
    the noise is re-derived from the clipped x_0 (DDIMScheduler.step's
    use_clipped_model_output, which keeps x_t on the line through x_0, as the
    distillation's teacher steps do); False is that step's default, the policy's own
    DDIM sampler."""
    a = _at(alphas_cumprod, t, x)
    a_prev = _at(alphas_cumprod, t_prev, x)
    x0 = (x - (1 - a).sqrt() * eps) / a.sqrt()
    if clip:
        x0 = x0.clamp(-1.0, 1.0)
        if rederive_eps:
            eps = (x - a.sqrt() * x0) / (1 - a).sqrt()
    return a_prev.sqrt() * x0 + (1 - a_prev).sqrt() * eps


@torch.no_grad()
def consistency_sample(unet, cond: torch.Tensor, shape: tuple[int, int, int], timesteps: np.ndarray,
                       alphas_cumprod: torch.Tensor, clip: bool,
                       generator: torch.Generator | None = None,
                       noise: torch.Tensor | None = None) -> torch.Tensor:
    """Multistep consistency sampling: noise at timesteps[0] -> chunk; each further
    timestep re-noises the chunk to it and maps it to a chunk again. -> (B, Ta, A).
    noise: (len(timesteps), *shape), the draws to use (a traced sampler takes them as an
    input); by default drawn from `generator` in one call, which gives the same numbers
    as one draw per step."""
    if noise is None:
        noise = torch.randn((len(timesteps), *shape), generator=generator, device=cond.device, dtype=cond.dtype)
    x = noise[0]
    x0 = x
    for i, t in enumerate(timesteps):
        tt = torch.full((shape[0],), int(t), dtype=torch.long, device=cond.device)
        x0 = clean_from_eps(x, unet(x, tt, cond), tt, alphas_cumprod)
        if clip:
            x0 = x0.clamp(-1.0, 1.0)
        if i + 1 < len(timesteps):
            a = _at(alphas_cumprod, torch.full_like(tt, int(timesteps[i + 1])), x0)
            x = a.sqrt() * x0 + (1 - a).sqrt() * noise[i + 1]
    return x0
