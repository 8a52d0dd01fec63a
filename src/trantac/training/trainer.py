"""The trainer: AdamW, warm-up + cosine LR, EMA, gradient clipping, atomic checkpoints,
exact resume, NaN stop; one process or N under torchrun (DDP).

Exactness: everything random about a step (batch indices, diffusion noise, timesteps,
dropout) is a function of (seed, step), not of hidden RNG state, so a run resumed from
a checkpoint reproduces the uninterrupted run's losses exactly, and DDP ranks working on
slices of the same global batch compute what one process would.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch
from torch import nn
from tqdm import tqdm

from trantac.policy.config import ACTION_KEY, ANCHOR_KEY, IMAGE_KEY, IMU_KEYS, POSE_KEY, WAYPOINT_KEY, PolicyConfig
from trantac.policy.model import DiffusionPolicy, count_parameters
from trantac.policy.policy_dir import save_pretrained
from trantac.provenance import provenance
from trantac.sensing.anchor import FEATURE_DIM as ANCHOR_DIM
from trantac.training import distributed as dist_util
from trantac.training.resume_state import latest_checkpoint, load_checkpoint, optimizer_from_files, save_checkpoint
from trantac.training.config import SYMMETRIES, TrainConfig
from trantac.training.data import StepSampler, TensorCache, WindowDatasetLike
from trantac.training.ema import EMA
from trantac.training.image_aug import augment_images, cast_color, color_gains, draw_augmentation
from trantac.training.symmetry import mirror_batch, mirrorable
from trantac.training.tilt_mix import mix_tilt_axes, touch_axis_mask

if TYPE_CHECKING:
    from trantac.training.distill import DistillObjective


class NonFiniteLossError(RuntimeError):
    """The loss became NaN or inf; training stopped (the last checkpoint is intact)."""


class ResumeMismatchError(ValueError):
    """The output directory holds a checkpoint of a different configuration."""


def lr_factor(step: int, warmup: int, total: int) -> float:
    """Linear warm-up to 1, then cosine decay to 0 at `total`."""
    if step < warmup:
        return (step + 1) / warmup
    progress = (step - warmup) / max(1, total - warmup)
    return 0.5 * (1.0 + math.cos(math.pi * min(1.0, progress)))


class Trainer:
    def __init__(self, policy_config: PolicyConfig, train_config: TrainConfig,
                 dataset: WindowDatasetLike, out_dir: str | Path, device: str = "cpu",
                 resume: bool = True, objective: DistillObjective | None = None) -> None:
        """objective: distil instead of train (trantac.training.distill): the policy
        starts from the objective's weights and normaliser, the loss is its module's."""
        self.objective = objective
        if objective is not None and objective.config != policy_config:
            raise ValueError("policy_config must be the distillation objective's student config")
        self.pcfg, self.tcfg = policy_config, train_config
        self.out = Path(out_dir)
        self.ckpt_root = self.out / "checkpoints"
        self.rank, self.world = dist_util.setup()
        self.is_main = self.rank == 0
        self.device = torch.device(device)
        torch.set_num_threads(train_config.num_threads)
        if train_config.batch_size % self.world:
            raise ValueError(f"batch_size {train_config.batch_size} is not divisible by the "
                             f"{self.world} processes")
        self.local_batch = train_config.batch_size // self.world

        keys = (*policy_config.observation_keys, ACTION_KEY,
                *((WAYPOINT_KEY,) if policy_config.has_waypoint_head else ()),
                *((ANCHOR_KEY,) if policy_config.search_anchor is not None else ()))
        if train_config.symmetry != "off" and not mirrorable(policy_config):
            raise ValueError(f"symmetry augmentation mirrors IMU, pose and actions only; the "
                             f"{policy_config.variant!r} policy reads the camera or the wrench, or a "
                             f"world-frame search anchor")
        if getattr(dataset, "imu_tare", policy_config.imu_tare) != policy_config.imu_tare:
            raise ValueError(f"the dataset zeroes the IMU over {dataset.imu_tare} samples, the policy config "
                             f"over {policy_config.imu_tare}: build it with WindowDataset.for_policy(path, config)")
        for name in ("imu_motion_removal", "imu_from_anchor", "search_anchor"):  # what the samples are built with
            want = getattr(policy_config, name)
            if getattr(dataset, name, want) != want:
                raise ValueError(f"the dataset's {name} is {getattr(dataset, name)}, the policy config's {want}: "
                                 f"build it with WindowDataset.for_policy(path, config)")
        if train_config.imu_tilt_mix > 0 and not (policy_config.uses_imu and policy_config.imu_tare > 0):
            raise ValueError("imu_tilt_mix mixes the tared IMU's turns: it needs an IMU variant with imu_tare > 0")
        if train_config.imu_dropout > 0 and not policy_config.uses_imu:
            raise ValueError(f"imu_dropout zeroes the tips' windows: the {policy_config.variant!r} variant reads none")
        self.cache = TensorCache(dataset, keys, progress=train_config.progress and self.is_main)
        self._check_shapes()
        self.sampler = StepSampler(len(self.cache), train_config.batch_size, train_config.seed,
                                   (policy_config.action_horizon, policy_config.action_dim),
                                   policy_config.num_train_timesteps)

        torch.manual_seed(train_config.seed)  # the initial weights
        self.policy = DiffusionPolicy(policy_config, load_pretrained=objective is None).to(self.device)
        if objective is None:
            self._fit_normalizer(dataset)
        else:  # the teacher's weights and normaliser, never re-derived from the data
            self.policy.load_state_dict(objective.initial_state(self.policy))
        self.opt = torch.optim.AdamW(self.policy.parameters(), lr=train_config.lr,
                                     betas=train_config.betas, weight_decay=train_config.weight_decay)
        self.ema = EMA(self.policy, train_config.ema_power, train_config.ema_max_decay)
        self.step = 0
        self.losses: list[float] = []
        self.train_seconds = 0.0
        if resume:
            self._maybe_resume()
        loss_module: nn.Module = self.policy
        if objective is not None:
            loss_module, self.ema.state = objective.bind(self.policy, self.ema.state)
        self.net: nn.Module = dist_util.wrap(loss_module, self.device)

    def _fit_normalizer(self, dataset: WindowDatasetLike) -> None:
        stats = dict(dataset.stats())
        # The head models relative positions (see PolicyConfig.relative_position), whose
        # statistics the dataset cannot know: take them from the samples themselves.
        stats[ACTION_KEY] = self.policy.action_stats(self.cache.data[ACTION_KEY], self.cache.data[POSE_KEY])
        stats[POSE_KEY] = self.policy.pose_stats(self.cache.data[POSE_KEY])
        self.policy.normalizer.fit(stats)
        if self.pcfg.height_floor or self.pcfg.height_ceiling:
            self.policy.fit_height_floor(self.cache.data[ACTION_KEY])

    # ------------------------------------------------------------------ setup
    def _check_shapes(self) -> None:
        c = self.pcfg
        want = {"observation.image.wrist": c.image_shape,
                "observation.imu.left": (c.imu_window, c.imu_channels),
                "observation.imu.right": (c.imu_window, c.imu_channels),
                "observation.state.ee_pose": (c.pose_dim,), "observation.state.wrench": (c.wrench_dim,),
                "observation.state.gripper": (1,)}
        for key in self.cache.keys:
            got = self.cache.shape(key)
            if key == WAYPOINT_KEY:
                exp = (3,)
            elif key == ANCHOR_KEY:
                exp = (ANCHOR_DIM,)
            elif key == ACTION_KEY:
                exp = (c.action_horizon, c.action_dim)
            else:
                exp = (c.obs_horizon, *want[key])
            if got != tuple(exp):
                raise ValueError(f"dataset {key} samples are {got}, the policy config expects {tuple(exp)}")

    def _info(self) -> dict[str, Any]:
        info = {"train_config": self.tcfg.to_dict(), "policy_config": self.pcfg.to_dict(),
                "dataset_len": len(self.cache), "losses": self.losses, "world_size": self.world,
                "train_seconds": self.train_seconds}
        if self.objective is not None:
            info["objective"] = self.objective.fingerprint()
        return info

    def _maybe_resume(self) -> None:
        path = latest_checkpoint(self.ckpt_root)
        if path is None:
            return
        model, ema, optim, info = load_checkpoint(path)
        try:  # through from_dict: options removed since the checkpoint was written are dropped or refused
            saved_policy = PolicyConfig.from_dict(info["policy_config"])
            saved = TrainConfig.from_dict(info["train_config"]).to_dict()
        except ValueError as exc:
            raise ResumeMismatchError(f"{path}: {exc}; use a new --out or --no-resume") from exc
        if saved_policy != self.pcfg:
            raise ResumeMismatchError(f"{path} was trained with another policy config; use a new --out "
                                      "or --no-resume")
        now = self.tcfg.to_dict()
        for k in ("steps", "progress", "num_threads", "log_every", "checkpoint_every", "keep_checkpoints"):
            saved.pop(k, None)
            now.pop(k, None)
        if info.get("objective") != (None if self.objective is None else self.objective.fingerprint()):
            raise ResumeMismatchError(f"{path} was trained or distilled otherwise ({info.get('objective')}); "
                                      "use a new --out or --no-resume")
        if saved != now or info["dataset_len"] != len(self.cache):
            raise ResumeMismatchError(f"{path} was trained with other settings or data "
                                      f"({saved} on {info['dataset_len']} samples); use a new --out or --no-resume")
        self.policy.load_state_dict(model)
        self.ema.load(ema)
        optimizer_from_files(self.opt, optim, info["param_groups"])
        self.step = int(info["step"])
        self.losses = [float(v) for v in info["losses"]]
        self.train_seconds = float(info.get("train_seconds", 0.0))
        if self.is_main:
            print(f"resuming from {path} at step {self.step}", flush=True)

    # ------------------------------------------------------------------ steps
    def _local_batch(self, step: int) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor]:
        idx = self.sampler.indices(step)
        noise, timesteps = self.sampler.noise(step)
        sl = slice(self.rank * self.local_batch, (self.rank + 1) * self.local_batch)
        batch = {k: v.to(self.device) for k, v in self.cache.batch(idx[sl]).items()}
        batch = self._mirror(batch, step, len(idx), sl)
        self._augment_imu(batch, step, len(idx), sl)
        self._augment_images(batch, step, len(idx), sl)
        return batch, noise[sl].to(self.device), timesteps[sl].to(self.device)

    def _mirror(self, batch: dict[str, torch.Tensor], step: int, n: int, sl: slice) -> dict[str, torch.Tensor]:
        """Mirror each sample through a symmetry element (TrainConfig.symmetry), drawn for
        the global batch from (seed, step)."""
        elements = SYMMETRIES[self.tcfg.symmetry]
        if len(elements) == 1:
            return batch
        g = torch.Generator().manual_seed(self.tcfg.seed * 104_729 + step + 1)
        pick = torch.tensor(elements)[torch.randint(len(elements), (n,), generator=g)][sl]
        return mirror_batch(batch, pick.to(self.device))

    def _augment_imu(self, batch: dict[str, torch.Tensor], step: int, n: int, sl: slice) -> None:
        """Scale each sample's IMU windows by a random gain (TrainConfig.imu_gain_range),
        mix its turns across the gripper axes (imu_tilt_mix), add a random chip bias
        (imu_bias_std) and zero some samples' windows (imu_dropout), drawn for the global
        batch from (seed, step) so that they are the same under DDP and after a resume."""
        if not self.pcfg.uses_imu:
            return
        lo, hi = self.tcfg.imu_gain_range
        if hi > lo:  # one gain per sample, both tips (TrainConfig.imu_gain_range)
            gg = torch.Generator().manual_seed(self.tcfg.seed * 15_485_863 + step + 1)
            gain = torch.exp(torch.empty(n).uniform_(math.log(lo), math.log(hi), generator=gg))[sl]
            for key in IMU_KEYS:
                batch[key] = batch[key] * gain.to(batch[key].device, batch[key].dtype)[:, None, None, None]
        mix = self.tcfg.imu_tilt_mix
        if mix > 0:  # cross-axis tilt (trantac.training.tilt_mix), after the mirror
            gm = torch.Generator().manual_seed(self.tcfg.seed * 32_452_843 + step + 1)
            r = torch.empty(n, 2).uniform_(-mix, mix, generator=gm)[sl].to(self.device)
            # only into the axis the sample's touch does not turn
            r = r * touch_axis_mask(self.policy.touch_labels(batch[ACTION_KEY].float(), batch[POSE_KEY].float()))
            batch.update(mix_tilt_axes(batch, r))
        std = self.tcfg.imu_bias_std
        if any(std):
            g = torch.Generator().manual_seed(self.tcfg.seed * 7_919 + step + 1)
            scale = torch.tensor([std[0]] * 3 + [std[1]] * 3)
            for key in IMU_KEYS:
                bias = (torch.randn(n, 6, generator=g) * scale)[sl]
                x = batch[key]
                batch[key] = x + bias.to(x.device, x.dtype)[:, None, None, :]  # (B, To, W, 6)
        if self.tcfg.imu_dropout > 0:  # last: a dropped sample reads exact zeros, as the control's
            gd = torch.Generator().manual_seed(self.tcfg.seed * 86_028_121 + step + 1)
            keep = (torch.rand(n, generator=gd) >= self.tcfg.imu_dropout)[sl]
            for key in IMU_KEYS:
                batch[key] = batch[key] * keep.to(batch[key].device, batch[key].dtype)[:, None, None, None]

    def _augment_images(self, batch: dict[str, torch.Tensor], step: int, n: int, sl: slice) -> None:
        """Shift and colour-jitter each sample's camera frames (TrainConfig.image_shift,
        image_jitter), drawn for the global batch from (seed, step) as the IMU's are."""
        if IMAGE_KEY not in batch:
            return
        if self.tcfg.image_shift or self.tcfg.image_jitter:
            g = torch.Generator().manual_seed(self.tcfg.seed * 49_979_687 + step + 1)
            offsets, factors = draw_augmentation(n, self.tcfg.image_shift, self.tcfg.image_jitter, g)
            batch[IMAGE_KEY] = augment_images(batch[IMAGE_KEY], self.tcfg.image_shift, offsets[sl], factors[sl])
        if self.tcfg.image_color:
            g = torch.Generator().manual_seed(self.tcfg.seed * 67_867_967 + step + 1)
            batch[IMAGE_KEY] = cast_color(batch[IMAGE_KEY], color_gains(n, self.tcfg.image_color, g)[sl])

    def train_step(self) -> float:
        step = self.step
        batch, noise, timesteps = self._local_batch(step)
        torch.manual_seed(self.tcfg.seed * 1_000_003 + step)  # dropout, as a function of step
        for g in self.opt.param_groups:
            g["lr"] = self.tcfg.lr * lr_factor(step, self.tcfg.warmup_steps, self.tcfg.steps)
        loss = self.net(batch, noise, timesteps)
        mean_loss = dist_util.mean(loss.detach())
        if not torch.isfinite(mean_loss):
            raise NonFiniteLossError(
                f"loss is {mean_loss.item()} at step {step} (lr {self.opt.param_groups[0]['lr']:.3g}); "
                "training stopped. Check the data for NaN/inf (`trantac data check`), or lower --lr. "
                f"The last good checkpoint is kept in {self.ckpt_root}.")
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.policy.parameters(), self.tcfg.grad_clip)
        self.opt.step()
        self.ema.update(self.policy, step)
        self.step += 1
        value = float(mean_loss)
        self.losses.append(value)
        return value

    def checkpoint(self) -> None:
        if self.is_main:
            save_checkpoint(self.ckpt_root, self.step, self.policy, self.ema.state, self.opt,
                            self._info(), self.tcfg.keep_checkpoints)
        dist_util.barrier()

    def train(self, max_steps: int | None = None) -> Path:
        """Run to `tcfg.steps` (or `max_steps` more steps); export the policy; return out dir."""
        end = self.tcfg.steps if max_steps is None else min(self.tcfg.steps, self.step + max_steps)
        if self.is_main:
            n = count_parameters(self.policy)
            print(f"training {self.pcfg.variant}/{self.pcfg.preset}: {n / 1e6:.2f} M parameters, "
                  f"{len(self.cache)} samples, batch {self.tcfg.batch_size} on {self.world} process(es), "
                  f"steps {self.step}..{end}", flush=True)
        bar = tqdm(total=end, initial=self.step, desc="train", disable=not (self.tcfg.progress and self.is_main),
                   dynamic_ncols=True)
        t0 = time.perf_counter()
        try:
            while self.step < end:
                loss = self.train_step()
                bar.update(1)
                if self.step % self.tcfg.log_every == 0 or self.step == end:
                    bar.set_postfix(loss=f"{loss:.4f}", lr=f"{self.opt.param_groups[0]['lr']:.2e}")
                if self.step % self.tcfg.checkpoint_every == 0 or self.step == end:
                    self.train_seconds += time.perf_counter() - t0
                    t0 = time.perf_counter()
                    self.checkpoint()
        finally:
            bar.close()
        if self.is_main and self.step >= self.tcfg.steps:
            self.export()
        return self.out

    def export(self) -> None:
        """The final policy directory (from_pretrained(out)), a loss plot and a log."""
        save_pretrained(self.policy, self.out, self.ema.state)
        from trantac.training.loss_plot import plot_losses

        plot_losses(self.losses, self.out / "loss.png", title=f"{self.pcfg.variant} / {self.pcfg.preset}")
        done = max(1, len(self.losses))
        log = {"steps": self.step, "final_loss": self.losses[-1] if self.losses else None,
               "train_seconds": round(self.train_seconds, 2),
               "samples_per_second": round(done * self.tcfg.batch_size / max(self.train_seconds, 1e-9), 1),
               "parameters": count_parameters(self.policy), "world_size": self.world,
               "train_config": self.tcfg.to_dict(), "losses": self.losses, **provenance()}
        (self.out / "train_log.json").write_text(json.dumps(log) + "\n")
