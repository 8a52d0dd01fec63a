"""Wrist-camera augmentation (TrainConfig.image_shift, image_jitter).

Forty demonstrations are forty scenes, each with its own seeded colours of board, part,
table and light, which a network can learn to tell the episodes by instead of reading
where the part is. A random shift of the whole image (pad by replicating the border,
crop back: Diffusion Policy's random crop, DrQ's shift) and a random brightness,
contrast and saturation per sample make the colours and the exact pixel place useless as
a key, while the part's place relative to the fingers, which the camera also sees, stays.
At the cpu preset's 6000 steps on 40 usb demonstrations it did not help (its
TrainConfig comment has the figures); it is off in the presets.
The same draw applies to every observation step of a sample, so the motion between its
frames is kept.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

_LUMA = (0.299, 0.587, 0.114)


def draw_augmentation(n: int, shift: int, jitter: float,
                      generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """Per sample: the crop offset (n, 2) in [0, 2 shift] px (y, x) and the brightness,
    contrast and saturation factors (n, 3) in [1 - jitter, 1 + jitter]."""
    if shift < 0 or not 0 <= jitter < 1:
        raise ValueError(f"need shift >= 0 and 0 <= jitter < 1, got {shift}, {jitter}")
    offsets = torch.randint(0, 2 * shift + 1, (n, 2), generator=generator)
    factors = 1.0 + jitter * (2.0 * torch.rand(n, 3, generator=generator) - 1.0)
    return offsets, factors


def color_gains(n: int, amount: float, generator: torch.Generator) -> torch.Tensor:
    """Per sample (n, 3): red, green and blue factors in [1 - amount, 1 + amount]."""
    if not 0 <= amount < 1:
        raise ValueError(f"need 0 <= amount < 1, got {amount}")
    return 1.0 + amount * (2.0 * torch.rand(n, 3, generator=generator) - 1.0)


def cast_color(img: torch.Tensor, gains: torch.Tensor) -> torch.Tensor:
    """(B, To, 3, H, W) in [0, 1] -> the same, each sample's channels scaled by its gains
    (B, 3) and clipped to [0, 1]."""
    if img.ndim != 5 or img.shape[2] != 3 or gains.shape != (img.shape[0], 3):
        raise ValueError(f"need images (B, To, 3, H, W) and gains (B, 3), got {tuple(img.shape)}, "
                         f"{tuple(gains.shape)}")
    g = gains.to(img.device, img.dtype).view(img.shape[0], 1, 3, 1, 1)
    return (img * g).clamp(0.0, 1.0)


def augment_images(img: torch.Tensor, shift: int, offsets: torch.Tensor, factors: torch.Tensor) -> torch.Tensor:
    """(B, To, 3, H, W) in [0, 1] -> the same shape: each sample's frames padded by `shift`
    px (the border replicated) and cropped back at its offset, then its saturation,
    contrast and brightness scaled by its factors (draw_augmentation)."""
    if img.ndim != 5 or img.shape[2] != 3:
        raise ValueError(f"images must be (B, To, 3, H, W), got {tuple(img.shape)}")
    b, to, c, h, w = img.shape
    if offsets.shape != (b, 2) or factors.shape != (b, 3):
        raise ValueError(f"need offsets ({b}, 2) and factors ({b}, 3), got {tuple(offsets.shape)}, "
                         f"{tuple(factors.shape)}")
    out = img
    if shift > 0:
        padded = F.pad(img.reshape(b, to * c, h, w), (shift, shift, shift, shift), mode="replicate")
        out = torch.stack([padded[i, :, oy:oy + h, ox:ox + w] for i, (oy, ox) in enumerate(offsets.tolist())])
        out = out.view(b, to, c, h, w)
    f = factors.to(img.device, img.dtype)
    if not torch.all(f == 1.0):
        bright, contrast, sat = (f[:, k].view(b, 1, 1, 1, 1) for k in range(3))
        luma = torch.tensor(_LUMA, device=img.device, dtype=img.dtype).view(1, 1, 3, 1, 1)
        gray = (out * luma).sum(dim=2, keepdim=True)
        out = gray + sat * (out - gray)
        mean = out.mean(dim=(2, 3, 4), keepdim=True)
        out = mean + contrast * (out - mean)
        out = (out * bright).clamp(0.0, 1.0)
    return out
