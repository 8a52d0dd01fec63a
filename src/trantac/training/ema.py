"""Exponential moving average of the weights (what inference uses)."""

from __future__ import annotations

import torch
from torch import nn


class EMA:
    """Shadow copy of a module's state dict. Floating-point parameters are averaged;
    buffers (normaliser statistics) are copied, since averaging them means nothing, and so
    are frozen parameters (a distilled student's teacher-given encoders), which averaging
    would only move by rounding.

    The decay warms up as 1 - (1 + step)^-power (Chi et al.'s schedule), so early,
    far-from-converged weights are forgotten quickly.
    """

    def __init__(self, module: nn.Module, power: float = 0.75, max_decay: float = 0.9999) -> None:
        self.power, self.max_decay = power, max_decay
        self.state = {k: v.detach().clone() for k, v in module.state_dict().items()}

    def decay(self, step: int) -> float:
        return min(self.max_decay, max(0.0, 1.0 - (1.0 + step) ** -self.power))

    @torch.no_grad()
    def update(self, module: nn.Module, step: int) -> None:
        d = self.decay(step)
        trainable = {n for n, p in module.named_parameters() if p.requires_grad}
        for k, v in module.state_dict().items():
            if k in trainable and v.is_floating_point():
                self.state[k].mul_(d).add_(v.detach(), alpha=1.0 - d)
            else:
                self.state[k].copy_(v)

    def load(self, state: dict[str, torch.Tensor]) -> None:
        missing = set(self.state) - set(state)
        if missing:
            raise ValueError(f"EMA state lacks {sorted(missing)[:5]}")
        for k in self.state:
            self.state[k].copy_(state[k])
