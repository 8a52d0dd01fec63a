"""Vision encoders: a ResNet-18 with GroupNorm (the paper's encoder) and a small CNN.

Diffusion policies swap BatchNorm for GroupNorm because batch statistics drift with the
EMA weights and with batch-1 inference. The ResNet keeps torchvision's module names
(`conv1`, `bn1`, `layer1.0.conv1`, `layer2.0.downsample.1`, ...) so that a torchvision
`resnet18` state dict loads into it: the affine weight and bias of each BatchNorm become
the GroupNorm's; running statistics and `fc` have no counterpart and are dropped.
"""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn

from trantac.policy.safe_files import load_tensor_file


def _gn(channels: int) -> nn.GroupNorm:
    # 16 channels per group, the usual choice for GroupNorm ResNets (64 -> 4 groups).
    return nn.GroupNorm(max(1, channels // 16), channels)


class BasicBlock(nn.Module):
    def __init__(self, cin: int, cout: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = _gn(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = _gn(cout)
        self.relu = nn.ReLU(inplace=True)
        self.downsample = None
        if stride != 1 or cin != cout:
            self.downsample = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), _gn(cout))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        idt = x if self.downsample is None else self.downsample(x)
        out = self.relu(self.bn1(self.conv1(x)))
        return self.relu(self.bn2(self.conv2(out)) + idt)


class ResNet18GN(nn.Module):
    """(N, 3, H, W) normalised image -> (N, out_dim). 512-d pooled features, then a
    linear map when out_dim differs from 512."""

    def __init__(self, out_dim: int = 512) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(3, 64, 7, 2, 3, bias=False)
        self.bn1 = _gn(64)
        self.relu = nn.ReLU(inplace=True)
        self.maxpool = nn.MaxPool2d(3, 2, 1)
        widths = (64, 128, 256, 512)
        cin = 64
        for i, w in enumerate(widths):
            stride = 1 if i == 0 else 2
            setattr(self, f"layer{i + 1}", nn.Sequential(BasicBlock(cin, w, stride), BasicBlock(w, w, 1)))
            cin = w
        self.pool = nn.AdaptiveAvgPool2d(1)
        self.proj = nn.Identity() if out_dim == 512 else nn.Linear(512, out_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.maxpool(self.relu(self.bn1(self.conv1(x))))
        x = self.layer4(self.layer3(self.layer2(self.layer1(x))))
        return self.proj(self.pool(x).flatten(1))

    def load_torchvision_state_dict(self, state: dict[str, torch.Tensor]) -> list[str]:
        """Load a torchvision resnet18 state dict; returns the keys that were dropped.

        Raises ValueError when a backbone weight is missing or has the wrong shape, so
        a state dict of some other network is not silently half-loaded.
        """
        own = {k: v for k, v in self.state_dict().items() if not k.startswith("proj.")}
        dropped = [k for k in state if k not in own]
        bad = [k for k in dropped if not (k.startswith("fc.") or k.endswith(
            ("running_mean", "running_var", "num_batches_tracked")))]
        missing = [k for k in own if k not in state]
        if missing or bad:
            raise ValueError(f"not a torchvision resnet18 state dict: missing {missing[:5]}, "
                             f"unexpected {bad[:5]}")
        for k, v in own.items():
            if tuple(state[k].shape) != tuple(v.shape):
                raise ValueError(f"{k}: shape {tuple(state[k].shape)} != {tuple(v.shape)}")
        self.load_state_dict({k: state[k] for k in own}, strict=False)
        return dropped

    def load_pretrained(self, path: str | Path) -> list[str]:
        """Load torchvision weights from a local .safetensors (or, refused, a pickle)."""
        return self.load_torchvision_state_dict(load_tensor_file(path))


class SmallCNN(nn.Module):
    """(N, 3, H, W) -> (N, out_dim): four GroupNorm conv layers, the first `downsample` of
    stride 2, and a spatial softmax (expected coordinates of `keypoints` keypoints), which
    keeps *where* things are, as the insertion needs, at a fraction of ResNet-18's cost."""

    def __init__(self, out_dim: int = 64, width: int = 32, downsample: int = 4, keypoints: int = 16) -> None:
        super().__init__()
        chans = (width // 2, width, width, width)
        layers: list[nn.Module] = []
        cin = 3
        for i, c in enumerate(chans):
            layers += [nn.Conv2d(cin, c, 3, 2 if i < downsample else 1, 1), nn.GroupNorm(max(1, c // 8), c),
                       nn.ReLU(inplace=True)]
            cin = c
        self.body = nn.Sequential(*layers)
        self.keypoints = nn.Conv2d(cin, keypoints, 1)
        self.proj = nn.Linear(2 * keypoints, out_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        f = self.keypoints(self.body(x))  # (N, K, h, w)
        n, k, h, w = f.shape
        attn = torch.softmax(f.flatten(2), dim=-1).view(n, k, h, w)
        ys, xs = _unit_grid(h, x), _unit_grid(w, x)
        ey = (attn.sum(3) * ys).sum(-1)
        ex = (attn.sum(2) * xs).sum(-1)
        return self.proj(torch.cat([ex, ey], dim=1))


def _unit_grid(n: int, like: torch.Tensor) -> torch.Tensor:
    """n evenly spaced coordinates from -1 to 1 (torch.linspace's values within 1e-7),
    built from arange: the ONNX exporter turns linspace into a float64 graph."""
    return torch.arange(n, device=like.device, dtype=like.dtype) * (2.0 / max(n - 1, 1)) - 1.0


# ImageNet statistics: torchvision weights expect them, and they are a fine fixed
# normalisation for the small CNN too (images arrive in [0, 1]).
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


class VisionEncoder(nn.Module):
    """(N, 3, H, W) in [0, 1] -> (N, out_dim)."""

    def __init__(self, backbone: str, out_dim: int, width: int = 32, pretrained: str = "",
                 downsample: int = 4, keypoints: int = 16) -> None:
        super().__init__()
        if backbone == "resnet18":
            self.net: nn.Module = ResNet18GN(out_dim)
            if pretrained:
                self.net.load_pretrained(pretrained)
        elif backbone == "small":
            if pretrained:
                raise ValueError("vision_pretrained needs vision_backbone='resnet18'")
            self.net = SmallCNN(out_dim, width, downsample, keypoints)
        else:
            raise ValueError(f"unknown vision backbone {backbone!r}")
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1), persistent=False)

    def forward(self, img: torch.Tensor) -> torch.Tensor:
        return self.net((img - self.mean) / self.std)
