"""Save and load a policy directory: config.json + model.safetensors (see safe_files.py)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import torch

from trantac.policy.safe_files import (CONFIG_NAME, WEIGHTS_NAME, atomic_save_tensors, atomic_write_json,
                                       load_tensor_file, read_json)
from trantac.policy.config import PolicyConfig
from trantac.policy.model import DiffusionPolicy


def save_pretrained(policy: DiffusionPolicy, directory: str | Path,
                    ema_state: Mapping[str, torch.Tensor] | None = None) -> Path:
    """Write config.json and model.safetensors (weights `model.*`, EMA `ema.*`; the
    normaliser statistics are buffers of the state dict and so appear under both)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    tensors = {f"model.{k}": v for k, v in policy.state_dict().items()}
    if ema_state is not None:
        tensors.update({f"ema.{k}": v for k, v in ema_state.items()})
    # Weights first, config last: a directory whose config.json exists is complete.
    atomic_save_tensors(directory / WEIGHTS_NAME, tensors, metadata={"format": "trantac-policy-v1"})
    atomic_write_json(directory / CONFIG_NAME, policy.config.to_dict())
    return directory


def load_config(directory: str | Path) -> PolicyConfig:
    return PolicyConfig.from_dict(read_json(Path(directory) / CONFIG_NAME))


def load_pretrained(directory: str | Path, use_ema: bool = True,
                    device: str | torch.device = "cpu") -> DiffusionPolicy:
    """Build the network from config.json and load its (EMA) weights, in eval mode."""
    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"no policy directory at {directory}")
    config = load_config(directory)
    tensors = load_tensor_file(directory / WEIGHTS_NAME)
    prefix = "ema." if use_ema and any(k.startswith("ema.") for k in tensors) else "model."
    state = {k[len(prefix):]: v for k, v in tensors.items() if k.startswith(prefix)}
    if not state:
        raise ValueError(f"{directory / WEIGHTS_NAME} holds no '{prefix}*' tensors")
    policy = DiffusionPolicy(config, load_pretrained=False)
    try:
        missing, unexpected = policy.load_state_dict(state, strict=False)
    except RuntimeError as exc:  # shape mismatches
        raise ValueError(f"{directory} does not match its config: {exc}") from exc
    if missing or unexpected:
        raise ValueError(f"{directory} does not match its config: missing {missing[:5]}, "
                         f"unexpected {unexpected[:5]}")
    if not bool(policy.normalizer.fitted):
        raise ValueError(f"{directory}: normalisation statistics were never fitted")
    if config.height_floor and not torch.isfinite(policy.height_floor):
        raise ValueError(f"{directory}: the height floor (PolicyConfig.height_floor) was never fitted")
    if config.height_ceiling and not torch.isfinite(policy.height_ceiling):
        raise ValueError(f"{directory}: the height ceiling (PolicyConfig.height_ceiling) was never fitted")
    return policy.to(device).eval()
