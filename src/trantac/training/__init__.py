"""trantac.training: the trainer (EMA, checkpoints, exact resume, DDP). See docs/policy.md."""

from trantac.training.config import TRAIN_PRESETS, TrainConfig, preset_settings
from trantac.training.trainer import NonFiniteLossError, ResumeMismatchError, Trainer

__all__ = ["Trainer", "TrainConfig", "TRAIN_PRESETS", "preset_settings", "NonFiniteLossError", "ResumeMismatchError"]
