"""Typed, self-validating trainer configuration."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
from typing import Any


# TrainConfig.symmetry -> the elements of trantac.training.symmetry.ELEMENTS drawn from
SYMMETRIES = {"off": (0,), "turn": (0, 3), "all": (0, 1, 2, 3)}


@dataclass
class TrainConfig:
    """Optimisation settings. `batch_size` is the *global* batch: under DDP each of the
    N processes takes batch_size / N samples, so results do not depend on N.

    The defaults are the `cpu` preset for the variants that read only the IMU and the pose;
    `preset_settings(preset, policy_config)` gives a preset's changes for any variant (the
    augmentations off where they do not apply)."""

    # The cpu preset trains 6000 steps: its 40-sample IMU patches made a step half as
    # costly as 3000 steps of 20-sample patches.
    steps: int = 6000
    batch_size: int = 64
    lr: float = 3e-4
    weight_decay: float = 1e-6
    betas: tuple[float, float] = (0.95, 0.999)
    warmup_steps: int = 200
    grad_clip: float = 1.0
    ema_power: float = 0.75  # EMA decay 1 - (1 + step)^-power, capped at ema_max_decay
    ema_max_decay: float = 0.9999
    seed: int = 0
    checkpoint_every: int = 500
    keep_checkpoints: int = 2
    log_every: int = 10
    # torch intra-op threads per process. 1 by default: on a shared 2-core machine two
    # OpenMP threads spin at every barrier and a step took 5x longer than with one; to use
    # two free cores run two DDP processes.
    num_threads: int = 1
    progress: bool = True
    # IMU bias augmentation: add to every training sample's IMU windows a constant offset
    # per tip and channel, drawn like a chip's turn-on bias (m/s^2 for the accelerometer,
    # rad/s for the gyro; the LSM6DSR's typical 10 mg and 1 dps as 1 sigma). Each episode
    # was recorded with one bias per chip, and with 10 demonstrations per direction the
    # network learned to recognise the episode by its bias instead of the touch: 85 % of
    # its slide directions agreed with the demonstration on training episodes and 47 % on
    # new ones. (0, 0): off, as in the presets: their IMU tare (PolicyConfig.imu_tare)
    # removes each chip's bias, and a random offset per window would teach the network to
    # ignore the static tilt a press leaves in the readings.
    imu_bias_std: tuple[float, float] = (0.0, 0.0)
    # IMU gain augmentation: scale each sample's (tared) IMU windows, both tips alike, by
    # a gain drawn log-uniformly from this range; (1, 1): off. Another object changes how
    # strongly a touch moves the pads (mass, grip width, contact lever arm) more than which
    # way; the gain teaches the network to go by the way.
    imu_gain_range: tuple[float, float] = (1.0, 1.0)
    # Mirror each sample through one of the hand's symmetries, drawn at random
    # (trantac.training.symmetry): "off"; "turn" (identity or 180 degrees about the
    # approach axis, the tips swapped); "all" (also the two reflections). Only for the
    # variants without camera and wrench, and only right for symmetric objects. "all" in
    # the presets: a 4x larger set of touches, with which the cpu preset inserted the
    # trained prism 24 times in 24, against 16 without (same tare and touch loss).
    symmetry: str = "all"
    # Cross-axis tilt augmentation (trantac.training.tilt_mix): per sample, mix the held
    # object's turn into the axis its touch does not turn, with coefficients drawn in
    # [-R, R]; 0: off. The prism turns about the touched edge's axis only, round and
    # thin-gripped objects also about the other one. Needs tared IMU windows
    # (PolicyConfig.imu_tare). 0.5 in the presets: unseen objects 67.9 and 58.9 % on two
    # training seeds against 61.9 and 50.0 % without, the trained prism 24/24 either way.
    imu_tilt_mix: float = 0.5
    # Wrist-camera augmentation (trantac.training.image_aug), for the camera variants: a
    # random shift of up to this many pixels (of 96) and brightness, contrast and
    # saturation factors in [1 - image_jitter, 1 + image_jitter]; 0: off, as in the
    # presets. At 4 px and 0.2 the usb vision policy's planned reach on held-out scenes
    # agreed in direction with the demonstration's (cosine > 0.7) on 28 % of the reach
    # frames, against 48 % without, after the cpu preset's 6000 steps.
    image_shift: int = 0
    image_jitter: float = 0.0
    # Colour cast (trantac.training.image_aug.color_gains): each sample's red, green and
    # blue scaled by their own factors in [1 - image_color, 1 + image_color]; 0: off. The
    # simulated scenes draw the table, part and hub colours and the light per episode, and
    # a cast the size of that spread makes an episode's colours useless as its key.
    image_color: float = 0.0
    # Modality dropout for the tips: each sample's IMU windows (both tips) are zeros with
    # this probability, the input the no-touch control (`--imu-zeroed`) feeds; 0: off, as
    # in the presets. With 40 demonstrations the TranTac policy read the carry from the
    # tips, which in the air see the hand's own motion; a policy that must also act
    # without them has to carry by the camera and the pose.
    imu_dropout: float = 0.0

    def __post_init__(self) -> None:
        self.betas = tuple(float(b) for b in self.betas)
        self.imu_bias_std = tuple(float(b) for b in self.imu_bias_std)
        if len(self.imu_bias_std) != 2 or not all(b >= 0 for b in self.imu_bias_std):
            raise ValueError(f"imu_bias_std must be two numbers >= 0, got {self.imu_bias_std}")
        self.imu_gain_range = tuple(float(g) for g in self.imu_gain_range)
        if len(self.imu_gain_range) != 2 or not 0 < self.imu_gain_range[0] <= self.imu_gain_range[1]:
            raise ValueError(f"imu_gain_range must be 0 < low <= high, got {self.imu_gain_range}")
        if not 0.0 <= self.imu_tilt_mix < 1.0:
            raise ValueError(f"imu_tilt_mix must be in [0, 1) (at 1 x and y touches look alike), got {self.imu_tilt_mix}")
        if not 0.0 <= self.imu_dropout < 1.0:
            raise ValueError(f"imu_dropout must be in [0, 1), got {self.imu_dropout}")
        if not 0.0 <= self.image_color < 1.0:
            raise ValueError(f"image_color must be in [0, 1), got {self.image_color}")
        if self.image_shift < 0 or not 0.0 <= self.image_jitter < 1.0:
            raise ValueError(f"need image_shift >= 0 and image_jitter in [0, 1), got {self.image_shift}, "
                             f"{self.image_jitter}")
        if self.symmetry not in SYMMETRIES:
            raise ValueError(f"symmetry must be one of {sorted(SYMMETRIES)}, got {self.symmetry!r}")
        for name in ("steps", "batch_size", "checkpoint_every", "keep_checkpoints", "log_every", "num_threads"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.warmup_steps < 0:
            raise ValueError("warmup_steps must be >= 0")
        if not self.lr > 0:
            raise ValueError(f"lr must be > 0, got {self.lr}")
        if self.grad_clip <= 0:
            raise ValueError("grad_clip must be > 0")
        if len(self.betas) != 2 or not all(0 <= b < 1 for b in self.betas):
            raise ValueError(f"betas must be two numbers in [0, 1), got {self.betas}")
        if not 0 <= self.ema_max_decay < 1:
            raise ValueError("ema_max_decay must be in [0, 1)")

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["betas"] = list(self.betas)
        out["imu_bias_std"] = list(self.imu_bias_std)
        out["imu_gain_range"] = list(self.imu_gain_range)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """A stored config (a checkpoint's). imu_tilt_mix_by_touch, an option that no longer
        exists (the mix is always by touch), is dropped where it changed nothing or was on."""
        data = dict(data)
        by_touch = data.pop("imu_tilt_mix_by_touch", True)
        if not by_touch and data.get("imu_tilt_mix", 0.0) > 0:
            raise ValueError("this run mixed the tilt into both axes of every sample "
                             "(imu_tilt_mix_by_touch=False), an option trantac no longer has")
        unknown = set(data) - {f.name for f in fields(cls)}
        if unknown:
            raise ValueError(f"unknown TrainConfig fields: {sorted(unknown)}")
        return cls(**data)


# Per policy preset, what differs from the defaults (the cpu preset's): the paper network
# learns more slowly (Chi et al.'s 1e-4).
TRAIN_PRESETS = {"cpu": {}, "paper": {"lr": 1e-4, "steps": 50000, "warmup_steps": 500}}


def preset_settings(preset: str, policy_config) -> dict:
    """TRAIN_PRESETS[preset] for one policy config: the mirror augmentation is turned off
    for the variants that read the wrist camera or the wrench, which are not symmetric,
    and the tilt mix for those without tared IMU windows (nothing to mix)."""
    if preset not in TRAIN_PRESETS:
        raise ValueError(f"preset must be one of {sorted(TRAIN_PRESETS)}, got {preset!r}")
    from trantac.training.symmetry import mirrorable  # config stays free of torch at import

    out = dict(TRAIN_PRESETS[preset])
    if not mirrorable(policy_config):
        out["symmetry"] = "off"
    if not (policy_config.uses_imu and policy_config.imu_tare > 0):
        out["imu_tilt_mix"] = 0.0
    return out
