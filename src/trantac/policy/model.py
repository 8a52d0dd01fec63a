"""The pure network: observation encoders + fusion + conditional U-Net + DDPM loss.

`DiffusionPolicy.compute_loss(batch)` trains, `generate_actions(obs)` samples a chunk.
It holds no observation history; `PolicyRunner` (runner.py) does.

Per observation step the variant contributes tokens: vision (1), IMU left and right
(one each, same encoder, tip embedding), force (1). The tokens of all To steps go
through the fusion transformer together (multi-modal and temporal integration), are
concatenated and projected to `obs_feature_dim` (the paper's 512), and are concatenated
with the normalised end-effector poses of the To steps (and, with `gripper_state`, the
measured gripper openings): the U-Net's FiLM condition.
The `vision` variant, as in the paper, concatenates the per-frame ResNet features with
the pose directly; `proprio` conditions on the poses alone.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch
import torch.nn.functional as F
from diffusers import DDIMScheduler, DDPMScheduler
from torch import nn

from trantac.policy import consistency
from trantac.policy.config import (ACTION_KEY, ANCHOR_KEY, GRIPPER_KEY, IMAGE_KEY, IMU_KEYS, POSE_KEY, WAYPOINT_KEY,
                                   WRENCH_KEY, PolicyConfig)
from trantac.policy.encoders import FusionTransformer, ForceEncoder, IMUEncoder
from trantac.policy.normalize import Normalizer
from trantac.policy.mlp_head import MLPDenoiser
from trantac.policy.unet import ConditionalUnet1D
from trantac.policy.vision import VisionEncoder
from trantac.sensing.anchor import FEATURE_DIM as ANCHOR_DIM

Batch = Mapping[str, torch.Tensor]
_VISION, _IMU, _FORCE = 0, 1, 2
# What the auxiliary touch head classifies (PolicyConfig.touch_aux_weight): the chunk's
# sideways direction in the end-effector frame.
TOUCH_CLASSES = ("none", "+x", "-x", "+y", "-y")


class DiffusionPolicy(nn.Module):
    def __init__(self, config: PolicyConfig, load_pretrained: bool = True) -> None:
        """load_pretrained=False skips `config.vision_pretrained` (the weights will come
        from a checkpoint instead)."""
        super().__init__()
        self.config = cfg = config
        specs = {ACTION_KEY: ("minmax", cfg.action_dim), POSE_KEY: ("minmax", cfg.pose_dim)}
        if cfg.uses_imu:
            specs.update({k: ("standard", cfg.imu_channels) for k in IMU_KEYS})
        if cfg.uses_force:
            specs[WRENCH_KEY] = ("standard", cfg.wrench_dim)
        if cfg.gripper_state:
            specs[GRIPPER_KEY] = ("minmax", 1)
        self.normalizer = Normalizer(specs)
        if cfg.height_floor:  # fitted by the trainer (fit_height_floor); -inf: no floor yet
            self.register_buffer("height_floor", torch.tensor(float("-inf")))
        if cfg.height_ceiling:  # fitted by the trainer (fit_height_floor); +inf: no ceiling yet
            self.register_buffer("height_ceiling", torch.tensor(float("inf")))

        modalities: list[int] = []
        if cfg.uses_vision:
            self.vision = VisionEncoder(cfg.vision_backbone, cfg.vision_dim, cfg.vision_width,
                                        cfg.vision_pretrained if load_pretrained else "",
                                        cfg.vision_downsample, cfg.vision_keypoints)
            modalities.append(_VISION)
        if cfg.uses_imu:
            self.imu = IMUEncoder(cfg.imu_window, cfg.imu_channels, cfg.imu_dim, cfg.imu_layers,
                                  cfg.imu_heads, cfg.imu_ff, cfg.imu_patch, cfg.dropout)
            modalities += [_IMU] * len(IMU_KEYS)
        if cfg.uses_force:
            self.force = ForceEncoder(cfg.wrench_dim, cfg.force_dim)
            modalities.append(_FORCE)
        self.fused = cfg.uses_imu or cfg.uses_force
        obs_dim = 0
        if self.fused:
            dims = {_VISION: cfg.vision_dim, _IMU: cfg.imu_dim, _FORCE: cfg.force_dim}
            self.to_token = nn.ModuleDict({str(m): nn.Linear(dims[m], cfg.fusion_dim) for m in set(modalities)})
            self.register_buffer("modality_ids", torch.tensor(modalities * cfg.obs_horizon), persistent=False)
            n_tok = len(modalities) * cfg.obs_horizon
            self.fusion = FusionTransformer(n_tok, cfg.fusion_dim, cfg.fusion_layers, cfg.fusion_heads,
                                            3, cfg.dropout)
            self.obs_proj = nn.Linear(n_tok * cfg.fusion_dim, cfg.obs_feature_dim)
            obs_dim = cfg.obs_feature_dim + cfg.vision_skip * cfg.obs_horizon * cfg.vision_dim
        elif cfg.uses_vision:
            obs_dim = cfg.obs_horizon * cfg.vision_dim
        self.global_cond_dim = (obs_dim + cfg.obs_horizon * (cfg.pose_dim + cfg.gripper_state)
                                + 3 * cfg.waypoint_condition + ANCHOR_DIM * (cfg.search_anchor is not None))
        if cfg.uses_imu and cfg.touch_aux_weight > 0:  # see PolicyConfig.touch_aux_weight
            n_in = cfg.obs_horizon * len(IMU_KEYS) * cfg.imu_dim
            self.touch_head = nn.Sequential(nn.Linear(n_in, 128), nn.Mish(), nn.Linear(128, len(TOUCH_CLASSES)))
        if cfg.has_waypoint_head:  # see PolicyConfig.waypoint_aux_weight
            self.waypoint_head = nn.Sequential(nn.Linear(cfg.vision_dim, 128), nn.Mish(), nn.Linear(128, 3))
        sched = dict(num_train_timesteps=cfg.num_train_timesteps, beta_schedule=cfg.beta_schedule,
                     clip_sample=cfg.clip_sample, prediction_type="epsilon")
        self.noise_scheduler = DDPMScheduler(**sched)
        self.samplers = {"ddpm": DDPMScheduler(**sched),
                         "ddim": DDIMScheduler(**sched, set_alpha_to_one=True, steps_offset=0)}
        # `unet` is the denoiser's name whichever it is: the samplers call it alike
        if cfg.denoiser == "mlp":
            self.unet = MLPDenoiser(cfg.action_horizon, cfg.action_dim, self.global_cond_dim, cfg.mlp_width,
                                    cfg.mlp_layers, cfg.step_embed_dim, self.samplers["ddim"].alphas_cumprod)
        else:
            self.unet = ConditionalUnet1D(cfg.action_dim, self.global_cond_dim, cfg.down_dims,
                                          cfg.kernel_size, cfg.n_groups, cfg.step_embed_dim)
        # Compiled forms per batch size (see enable_fast_inference), kept in a plain dict
        # so that they are neither submodules nor in the state dict.
        self._fast: dict[int, dict] = {}
        self._fast_unet: dict[int, nn.Module] = {}
        self._fast_backend: dict[int, str] = {}
        self._fast_inputs: dict[int, tuple] = {}
        self._fast_recipes: dict[int, dict] = {}

    def enable_fast_inference(self, batch_size: int = 1, precision: str = "float32",
                              backend: str = "auto") -> None:
        """Compile the per-frame encoders, the fusion and the U-Net for `batch_size`
        (trantac.policy.fast). backend "torch": TorchScript traces, which halve a cpu
        preset chunk (bound by Python dispatch) with the same numbers; "onnxruntime":
        ONNX exports run by ONNX Runtime, about 3x faster again on a CPU (same numbers to
        about 1e-6); "auto": onnxruntime for a policy on the CPU where it is installed,
        torch otherwise. precision="bfloat16" (torch backend) compiles bfloat16 copies of
        the U-Net and the camera encoder instead, which pays only on CPUs with AMX-BF16.
        The compiled forms share or copy the module's weights as they are now: call again
        after loading other weights."""
        from trantac.policy import fast

        if precision not in fast.PRECISIONS:
            raise ValueError(f"precision must be one of {fast.PRECISIONS}, got {precision!r}")
        cfg = self.config
        p = next(self.unet.parameters())
        b, dev = batch_size, p.device
        backend = fast.choose_backend(backend, dev, precision)
        self._fast_backend[b] = backend
        low = torch.bfloat16 if precision == "bfloat16" else None
        unet = fast.lowered_unet(self.unet, low) if low else self.unet
        x = torch.zeros(b, cfg.action_horizon, cfg.action_dim, device=dev)
        k = torch.zeros(b, dtype=torch.long, device=dev)
        cond = torch.zeros(b, self.global_cond_dim, device=dev)
        traces = {}
        frame = {key: torch.zeros(b, 1, *shape, device=dev) for key, shape in self.frame_shapes().items()}
        parts: list[torch.Tensor] = []
        if frame:
            vision = fast.lowered_vision(self.vision, low) if (low and cfg.uses_vision) else None
            traces["frames"] = fast.compile_module(fast.FrameEncoder(self, vision), (frame,), backend)
            with torch.no_grad():
                parts = [z.repeat(1, cfg.obs_horizon, 1, 1) for z in self.frame_features(frame, steps=1)]
        state = {POSE_KEY: torch.zeros(b, cfg.obs_horizon, cfg.pose_dim, device=dev)}
        state[POSE_KEY][..., 3] = state[POSE_KEY][..., 7] = 1.0  # a valid rotation (identity)
        if cfg.gripper_state:
            state[GRIPPER_KEY] = torch.zeros(b, cfg.obs_horizon, 1, device=dev)
        if cfg.search_anchor is not None:
            state[ANCHOR_KEY] = torch.zeros(b, ANCHOR_DIM, device=dev)
        self._fast[b] = {name: t for name, t in traces.items() if t is not None}
        # The standalone U-Net and conditioning serve only the samplers without a chunk
        # graph (DDPM): compiled on first use (_fast_graph), since each export costs
        # seconds at every runner start.
        self._fast_recipes[b] = {
            "unet": lambda: fast.compile_module(unet, (x, k, cond), backend),
            "condition": lambda: fast.compile_module(fast.Conditioner(self), (state, *parts), backend)}
        self._fast_unet[b] = unet  # what the chunk samplers are built around
        self._fast_inputs[b] = (state, parts)  # their example inputs

    def frame_shapes(self) -> dict[str, tuple[int, ...]]:
        """The per-frame observations the encoders read (frame_features), key -> shape."""
        cfg = self.config
        shapes: dict[str, tuple[int, ...]] = {}
        if cfg.uses_vision:
            shapes[IMAGE_KEY] = tuple(cfg.image_shape)
        if cfg.uses_imu:
            shapes.update({key: (cfg.imu_window, cfg.imu_channels) for key in IMU_KEYS})
        if cfg.uses_force:
            shapes[WRENCH_KEY] = (cfg.wrench_dim,)
        return shapes

    def fast_frame_features(self, obs: Batch) -> list[torch.Tensor]:
        """frame_features of every frame in `obs` (B, S, ...), frame by frame through the
        trace where one exists for this batch size (eagerly otherwise, and in training)."""
        keys = self.frame_shapes()
        b, s = obs[POSE_KEY].shape[:2] if POSE_KEY in obs else next(iter(obs.values())).shape[:2]
        fn = None if self.training else self._fast.get(b, {}).get("frames")
        if fn is None or not keys:
            return self.frame_features(obs, steps=s)
        for key, shape in keys.items():  # the trace does not check shapes
            self._check(obs, key, shape, s)
        per = [fn({key: obs[key][:, i:i + 1].float() for key in keys}) for i in range(s)]
        return [torch.cat(z, dim=1) for z in zip(*per)]

    # ---------------------------------------------------------------- observations
    def _check(self, obs: Batch, key: str, trailing: tuple[int, ...], steps: int | None = None) -> torch.Tensor:
        if key not in obs:
            raise KeyError(f"variant {self.config.variant!r} needs observation {key!r}")
        x = obs[key]
        s = steps or self.config.obs_horizon
        if x.ndim != 2 + len(trailing) or tuple(x.shape[1:]) != (s, *trailing):
            raise ValueError(f"{key} must be (B, {s}, {', '.join(map(str, trailing))}), got {tuple(x.shape)}")
        return x.float()

    def encode_obs(self, obs: Batch) -> torch.Tensor:
        """Observations (B, To, ...) in SI -> FiLM condition (B, G)."""
        return self._encode(obs)[0]

    def touch_logits(self, obs: Batch) -> torch.Tensor:
        """(B, len(TOUCH_CLASSES)) logits of the auxiliary touch head (needs touch_aux_weight > 0)."""
        if not hasattr(self, "touch_head"):
            raise ValueError("this policy has no touch head (PolicyConfig.touch_aux_weight is 0)")
        return self.touch_head(self._encode(obs)[1].flatten(1))

    def touch_labels(self, action: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
        """(B,) index into TOUCH_CLASSES: the dominant sideways direction, in the latest
        end-effector frame, of the chunk's last target relative to the latest position."""
        lat = in_latest_frame(action[:, -1, :3] - pose[:, -1, :3], pose)[:, :2]
        axis = lat.abs().argmax(dim=1)
        neg = lat.gather(1, axis[:, None])[:, 0] < 0
        label = 1 + 2 * axis + neg.long()
        return torch.where(lat.abs().amax(dim=1) < self.config.touch_aux_threshold, torch.zeros_like(label), label)

    def waypoint_offsets(self, obs: Batch, parts: list[torch.Tensor] | None = None) -> torch.Tensor:
        """(B, 3) the waypoint head's estimate (m) of the next waypoint relative to the
        latest end-effector position, in its frame (needs waypoint_aux_weight > 0)."""
        if not hasattr(self, "waypoint_head"):
            raise ValueError("this policy has no waypoint head (PolicyConfig.waypoint_aux_weight is 0)")
        feat = (parts if parts is not None else self.frame_features(obs))[0][:, -1, 0]
        return self.waypoint_head(feat) * self.config.waypoint_aux_scale

    def waypoint_targets(self, waypoint: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
        """(B, 3) world waypoint positions -> relative to the latest position, in its frame."""
        return in_latest_frame(waypoint - pose[:, -1, :3], pose)

    def _encode(self, obs: Batch) -> tuple[torch.Tensor, torch.Tensor | None]:
        """-> (FiLM condition (B, G), IMU tokens (B, To, 2 tips, imu_dim) or None)."""
        return self.condition(self.frame_features(obs), obs)

    def frame_features(self, obs: Batch, steps: int | None = None,
                       vision: nn.Module | None = None) -> list[torch.Tensor]:
        """The per-frame encoders' outputs for `steps` frames (default To): one (B, S, k, D)
        tensor per modality the variant reads, in fusion order (camera, both tips' IMU,
        wrench). A frame's features depend on that frame alone, so a runner asked every
        frame encodes only the newest one and keeps the rest (PolicyRunner). `vision`
        replaces the camera encoder (its bfloat16 copy, trantac.policy.fast)."""
        cfg = self.config
        s = steps or cfg.obs_horizon
        parts: list[torch.Tensor] = []
        if cfg.uses_vision:
            img = self._check(obs, IMAGE_KEY, cfg.image_shape, s)
            parts.append((vision or self.vision)(img.flatten(0, 1)).view(img.shape[0], s, 1, -1))
        if cfg.uses_imu:
            w = [self._check(obs, k, (cfg.imu_window, cfg.imu_channels), s) for k in IMU_KEYS]
            x = torch.stack([self.normalizer.normalize(k, v) for k, v in zip(IMU_KEYS, w)], dim=2)
            if cfg.imu_asinh:
                x = asinh(x)
            n = len(IMU_KEYS)
            tip = torch.arange(n, device=x.device).repeat(x.shape[0] * s)
            parts.append(self.imu(x.flatten(0, 2), tip).view(x.shape[0], s, n, -1))  # (B, S, tips, D)
        if cfg.uses_force:
            f = self.normalizer.normalize(WRENCH_KEY, self._check(obs, WRENCH_KEY, (cfg.wrench_dim,), s))
            parts.append(self.force(f).view(f.shape[0], s, 1, -1))
        return parts

    def condition(self, parts: list[torch.Tensor], obs: Batch) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The To frames' features (frame_features) and the proprioception of `obs` ->
        (FiLM condition (B, G), IMU tokens (B, To, 2 tips, imu_dim) or None)."""
        cfg = self.config
        pose = self.normalizer.normalize(POSE_KEY, self.to_model_pose(self._check(obs, POSE_KEY, (cfg.pose_dim,))))
        imu_tok = parts[int(cfg.uses_vision)] if cfg.uses_imu else None
        feats: list[torch.Tensor] = []
        if self.fused:
            mods = [_VISION] * cfg.uses_vision + [_IMU] * cfg.uses_imu + [_FORCE] * cfg.uses_force
            tok = torch.cat([self.to_token[str(m)](p) for m, p in zip(mods, parts)], dim=2)
            tok = self.fusion(tok.flatten(1, 2), self.modality_ids)  # (B, To*k, D)
            feats.append(self.obs_proj(tok.flatten(1)))
            if cfg.vision_skip:  # the camera's features beside the fusion (PolicyConfig.vision_skip)
                feats.append(parts[0].flatten(1))
        elif parts:
            feats.append(parts[0].flatten(1))
        state = [pose.flatten(1)]
        if cfg.gripper_state:  # (B, To, 1) measured opening, m
            state.append(self.normalizer.normalize(GRIPPER_KEY, self._check(obs, GRIPPER_KEY, (1,))).flatten(1))
        if cfg.waypoint_condition:  # see PolicyConfig.waypoint_condition
            state.append(self.waypoint_head(parts[0][:, -1, 0]).detach())
        if cfg.search_anchor is not None:  # (B, 3): the latest step's offset from the anchor (sensing/anchor.py)
            state.append(self._check_anchor(obs))
        return torch.cat([*feats, *state], dim=-1), imu_tok

    # ---------------------------------------------------------------- training
    def forward(self, batch: Batch, noise: torch.Tensor | None = None,
                timesteps: torch.Tensor | None = None) -> torch.Tensor:
        """DDPM loss (scalar). noise (B, Ta, A) and timesteps (B,) may be given so that
        distributed shards draw exactly what one process would for the global batch."""
        cfg = self.config
        action = batch[ACTION_KEY].float()
        if tuple(action.shape[1:]) != (cfg.action_horizon, cfg.action_dim):
            raise ValueError(f"action must be (B, {cfg.action_horizon}, {cfg.action_dim}), got {tuple(action.shape)}")
        a0 = self.normalizer.normalize(ACTION_KEY, self.to_model_actions(action, batch[POSE_KEY]))
        parts = self.frame_features(batch)
        cond, imu_tok = self.condition(parts, batch)
        if noise is None:
            noise = torch.randn_like(a0)
        if timesteps is None:
            timesteps = torch.randint(0, cfg.num_train_timesteps, (a0.shape[0],), device=a0.device)
        noisy = self.noise_scheduler.add_noise(a0, noise, timesteps)
        pred = self.unet(noisy, timesteps, cond)
        loss = F.mse_loss(pred, noise)
        if hasattr(self, "touch_head"):
            labels = self.touch_labels(action, batch[POSE_KEY].float())
            loss = loss + cfg.touch_aux_weight * F.cross_entropy(self.touch_head(imu_tok.flatten(1)), labels)
        if hasattr(self, "waypoint_head"):
            if WAYPOINT_KEY not in batch:
                raise KeyError(f"a policy with a waypoint head trains on samples with {WAYPOINT_KEY!r} "
                               f"(trantac.data.WindowDataset has it)")
            s = cfg.waypoint_aux_scale
            target = self.waypoint_targets(batch[WAYPOINT_KEY].float(), batch[POSE_KEY].float()) / s
            pred = self.waypoint_offsets(batch, parts) / s
            loss = loss + cfg.waypoint_aux_weight * F.smooth_l1_loss(pred, target, beta=0.1)
        return loss

    def compute_loss(self, batch: Batch, noise: torch.Tensor | None = None,
                     timesteps: torch.Tensor | None = None) -> torch.Tensor:
        return self(batch, noise, timesteps)

    # ---------------------------------------------------------------- inference
    def _sampling_condition(self, obs: Batch, features: list[torch.Tensor] | None) -> torch.Tensor:
        """The U-Net's condition for sampling, through the traces where they exist.
        features: the To frames' frame_features, when the caller kept them."""
        if features is None:
            features = self.fast_frame_features(obs) if self.frame_shapes() else []
        fn = self._fast_graph(obs[POSE_KEY].shape[0], "condition")
        if fn is None:
            return self.condition(features, obs)[0]
        return fn(self._checked_state(obs), *features)

    def _checked_state(self, obs: Batch) -> Batch:
        """The proprioception a compiled graph reads, shape-checked here: a compiled graph
        does not check shapes."""
        cfg = self.config
        state = {POSE_KEY: self._check(obs, POSE_KEY, (cfg.pose_dim,))}
        if cfg.gripper_state:
            state[GRIPPER_KEY] = self._check(obs, GRIPPER_KEY, (1,))
        if cfg.search_anchor is not None:
            state[ANCHOR_KEY] = self._check_anchor(obs)
        return state

    def _check_anchor(self, obs: Batch) -> torch.Tensor:
        if ANCHOR_KEY not in obs:
            raise KeyError(f"a policy with a search anchor needs {ANCHOR_KEY!r} (the dataset and the "
                           f"runner compute it from the pose: trantac.sensing.anchor)")
        x = obs[ANCHOR_KEY]
        if x.ndim != 2 or x.shape[1] != ANCHOR_DIM:
            raise ValueError(f"{ANCHOR_KEY} must be (B, {ANCHOR_DIM}), got {tuple(x.shape)}")
        return x.float()

    def _sampling_unet(self, batch_size: int):
        fn = self._fast_graph(batch_size, "unet")
        return self.unet if fn is None else fn

    def _fast_graph(self, batch_size: int, name: str):
        """The compiled `name` graph for this batch size, compiled now if it is not yet;
        None in training or where enable_fast_inference did not run (or could not compile it)."""
        traces = None if self.training else self._fast.get(batch_size)
        if traces is None:
            return None
        recipe = self._fast_recipes.get(batch_size, {}).pop(name, None)
        if recipe is not None:
            compiled = recipe()
            if compiled is not None:
                traces[name] = compiled
        return traces.get(name)

    @torch.no_grad()
    def generate_actions(self, obs: Batch, sampler: str | None = None,
                         num_inference_steps: int | None = None,
                         generator: torch.Generator | None = None,
                         features: list[torch.Tensor] | None = None) -> torch.Tensor:
        """Observations (B, To, ...) -> action chunk (B, Ta, A) in SI (unnormalised).
        features: the To frames' frame_features, when the caller kept them (the camera,
        IMU and wrench entries of `obs` are then not read)."""
        cfg = self.config
        sampler = sampler or cfg.sampler
        if (sampler == "consistency") != cfg.is_student:
            raise ValueError(f"sampler {sampler!r} does not fit this policy: a distilled student samples with "
                             "'consistency' only, a diffusion policy with 'ddpm' or 'ddim'")
        if sampler == "consistency":
            return self._consistency_actions(obs, num_inference_steps or cfg.num_inference_steps, generator,
                                             features)
        steps = num_inference_steps or (cfg.num_train_timesteps if sampler == "ddpm" else cfg.num_inference_steps)
        if sampler not in self.samplers:
            raise ValueError(f"sampler must be one of {sorted(self.samplers)}, got {sampler!r}")
        if not 1 <= steps <= cfg.num_train_timesteps:
            raise ValueError(f"num_inference_steps must be in [1, {cfg.num_train_timesteps}], got {steps}")
        sch = self.samplers[sampler]
        sch.set_timesteps(steps)
        b = obs[POSE_KEY].shape[0]
        shape = (b, cfg.action_horizon, cfg.action_dim)
        if sampler == "ddim":  # deterministic (eta 0): the starting noise is its only draw
            stride = cfg.num_train_timesteps // steps
            chunk = self._compiled_chunk(obs, features, "ddim", sch.timesteps.tolist(), stride, shape, 1, generator)
            if chunk is not None:
                return chunk
        cond = self._sampling_condition(obs, features)
        x = torch.randn(shape, generator=generator, device=cond.device, dtype=cond.dtype)
        unet = self._sampling_unet(x.shape[0])
        for t in sch.timesteps:
            eps = unet(x, t.expand(x.shape[0]).to(cond.device), cond)
            x = sch.step(eps, t, x, generator=generator).prev_sample
        return self.from_model_actions(self.normalizer.unnormalize(ACTION_KEY, x), obs[POSE_KEY])

    def _consistency_actions(self, obs: Batch, steps: int, generator: torch.Generator | None,
                             features: list[torch.Tensor] | None = None) -> torch.Tensor:
        """A student's chunk in `steps` consistency steps (trantac.policy.consistency)."""
        cfg = self.config
        timesteps = consistency.sampling_timesteps(cfg.num_train_timesteps, cfg.distill_solver_steps, steps)
        shape = (obs[POSE_KEY].shape[0], cfg.action_horizon, cfg.action_dim)
        chunk = self._compiled_chunk(obs, features, "consistency", timesteps.tolist(), 0, shape, len(timesteps),
                                     generator)
        if chunk is not None:
            return chunk
        cond = self._sampling_condition(obs, features)
        x = consistency.consistency_sample(self._sampling_unet(shape[0]), cond, shape, timesteps,
                                           self.samplers["ddim"].alphas_cumprod, cfg.clip_sample, generator)
        return self.from_model_actions(self.normalizer.unnormalize(ACTION_KEY, x), obs[POSE_KEY])

    def _compiled_chunk(self, obs: Batch, features: list[torch.Tensor] | None, kind: str, timesteps: list[int],
                        stride: int, shape: tuple[int, int, int], draws: int,
                        generator: torch.Generator | None) -> torch.Tensor | None:
        """The chunk through the compiled ChunkSampler for these timesteps (trantac.policy.fast),
        compiled on first use; None where enable_fast_inference did not run for this batch
        size, or in training. `draws` noise draws of `shape`, in one call: the same numbers
        as the eager samplers draw."""
        from trantac.policy import fast

        b = shape[0]
        traces = None if self.training else self._fast.get(b)
        if traces is None:
            return None
        cfg = self.config
        key = f"{kind}:{','.join(map(str, timesteps))}"
        if key not in traces:
            state0, parts0 = self._fast_inputs[b]
            module = fast.ChunkSampler(self, self._fast_unet[b], kind, timesteps,
                                       self.samplers["ddim"].alphas_cumprod, cfg.clip_sample, stride)
            noise0 = torch.zeros(draws, *shape, device=state0[POSE_KEY].device)
            traces[key] = fast.compile_module(module, (state0, noise0, *parts0), self._fast_backend[b])
        if features is None:
            features = self.fast_frame_features(obs) if self.frame_shapes() else []
        state = self._checked_state(obs)
        device = state[POSE_KEY].device
        noise = torch.randn((draws, *shape), generator=generator, device=device, dtype=torch.float32)
        return traces[key](state, noise, *features)

    # ---------------------------------------------------------------- action frame
    def to_model_actions(self, action: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
        """Absolute targets (B, Ta, A), poses (B, To, 9) -> what the head models: with
        `relative_position`, positions minus the latest observed position; with
        `relative_rotation`, rotations relative to the latest observed rotation."""
        out = action.clone()
        if self.config.relative_rotation:  # R_latest^T R_target, (B, Ta, 3, 3) -> rot6d
            r0 = rot6d_to_mat(pose[:, -1, 3:9]).to(action.dtype)
            out[..., 3:9] = mat_to_rot6d(torch.einsum("bji,btjk->btik", r0, rot6d_to_mat(action[..., 3:9])))
        if not self.config.relative_position:
            return out
        delta = out[..., :3] - pose[:, -1:, :3].to(action.dtype)
        if self.config.ee_frame:  # R^T delta: world -> latest end-effector frame
            delta = torch.einsum("bij,bti->btj", rot6d_to_mat(pose[:, -1, 3:9]).to(action.dtype), delta)
        if self.config.incremental_position:  # row k - row k-1 (row -1: the latest position)
            delta = torch.diff(delta, dim=1, prepend=torch.zeros_like(delta[:, :1]))
        out[..., :3] = delta
        if self.config.absolute_height:  # world z as it is (ee_frame is off)
            out[..., 2] = action[..., 2]
        return out

    def from_model_actions(self, action: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
        out = action.clone()
        if self.config.relative_rotation:  # R_latest R_rel -> absolute rot6d
            r0 = rot6d_to_mat(pose[:, -1, 3:9]).to(action.dtype)
            out[..., 3:9] = mat_to_rot6d(torch.einsum("bij,btjk->btik", r0, rot6d_to_mat(action[..., 3:9])))
        if not self.config.relative_position:
            return out
        delta = out[..., :3]
        if self.config.incremental_position:
            delta = torch.cumsum(delta, dim=1)
        if self.config.ee_frame:  # R delta: latest end-effector frame -> world
            delta = torch.einsum("bij,btj->bti", rot6d_to_mat(pose[:, -1, 3:9]).to(action.dtype), delta)
        out[..., :3] = delta + pose[:, -1:, :3].to(action.dtype)
        if self.config.absolute_height:
            out[..., 2] = action[..., 2]
        if self.config.height_floor:
            out[..., 2] = torch.maximum(out[..., 2], self.height_floor.to(out.dtype))
        if self.config.height_ceiling:
            out[..., 2] = torch.minimum(out[..., 2], self.height_ceiling.to(out.dtype))
        return out

    def fit_height_floor(self, actions: torch.Tensor) -> None:
        """The lowest height (world z) of (N, Ta, A) absolute training actions becomes the
        floor of every target (PolicyConfig.height_floor), the highest its ceiling
        (PolicyConfig.height_ceiling)."""
        if not (self.config.height_floor or self.config.height_ceiling):
            raise ValueError("this policy has no height floor or ceiling (PolicyConfig.height_floor, "
                             "height_ceiling are off)")
        if self.config.height_floor:
            self.height_floor.fill_(float(actions[..., 2].min()))
        if self.config.height_ceiling:
            self.height_ceiling.fill_(float(actions[..., 2].max()))

    def to_model_pose(self, pose: torch.Tensor) -> torch.Tensor:
        """(B, To, 9) poses -> the conditioning pose: each step's xy minus the latest step's
        (with `ee_frame`, its xyz in the latest end-effector frame), so the recent motion
        rather than the absolute place. The slot is placed at random, so absolute xy
        carries no information, and 40 demonstrations were enough to overfit to it: the
        policy drifted centimetres in closed loop. With `absolute_xy` (a board in a fixed
        place) the latest step keeps its world x, y. The rotation stays absolute."""
        out = pose.clone()
        if self.config.ee_frame:
            delta = pose[..., :3] - pose[:, -1:, :3]
            delta = torch.einsum("bij,bti->btj", rot6d_to_mat(pose[:, -1, 3:9]).to(pose.dtype), delta)
            # all three: the board's height is randomised, so absolute z says little, and
            # the frame-to-frame descent (~0.2 mm) vanished under z's normaliser (tens of mm)
            out[..., :3] = delta
        else:
            out[..., :2] -= pose[:, -1:, :2]
        if not self.config.lateral_history:
            out[..., :2] = 0.0
        if not self.config.height_history:  # every step at the latest height
            out[:, :-1, 2] = out[:, -1:, 2]
        if self.config.absolute_xy:
            out[:, -1, :2] = pose[:, -1, :2]
        return out

    def pose_stats(self, poses: torch.Tensor) -> dict[str, np.ndarray]:
        """Statistics of the conditioning pose over (N, To, 9) sample poses."""
        return _moments(self.to_model_pose(poses.double()).reshape(-1, poses.shape[-1]))

    def action_stats(self, actions: torch.Tensor, poses: torch.Tensor) -> dict[str, np.ndarray]:
        """Statistics of the modelled actions over a dataset's samples: (N, Ta, A) absolute
        actions and (N, To, 9) poses -> {"mean", "std", "min", "max"} of shape (A,)."""
        return _moments(self.to_model_actions(actions.double(), poses.double()).reshape(-1, actions.shape[-1]))


def _moments(x: torch.Tensor) -> dict[str, np.ndarray]:
    """(N, D) -> per-column {"mean", "std", "min", "max"}, the normaliser's statistics."""
    return {"mean": x.mean(0).numpy(), "std": x.std(0, unbiased=False).numpy(),
            "min": x.min(0).values.numpy(), "max": x.max(0).values.numpy()}


def asinh(x: torch.Tensor) -> torch.Tensor:
    """asinh(x) as sign(x) log1p(|x| + sqrt(x^2 + 1) - 1): within 3e-7 of torch.asinh
    and about 4x faster on CPU, where torch's asinh kernel is not vectorised (it cost a
    tenth of an IMU window's encoding)."""
    a = x.abs()
    return torch.sign(x) * torch.log1p(a + torch.sqrt(a * a + 1.0) - 1.0)


def mat_to_rot6d(m: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) -> (..., 6): the first two columns, as trantac.geometry (torch twin)."""
    return torch.cat([m[..., :, 0], m[..., :, 1]], dim=-1)


def in_latest_frame(d: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
    """(B, 3) world vectors -> the same in the latest end-effector frame of poses (B, To, 9)."""
    return torch.einsum("bij,bi->bj", rot6d_to_mat(pose[:, -1, 3:9]).to(d.dtype), d)


def rot6d_to_mat(d6: torch.Tensor) -> torch.Tensor:
    """(..., 6) rot6d (first two columns, as trantac.geometry) -> (..., 3, 3), Gram-Schmidt."""
    a1, a2 = d6[..., :3], d6[..., 3:6]
    b1 = F.normalize(a1, dim=-1)
    b2 = F.normalize(a2 - (b1 * a2).sum(-1, keepdim=True) * b1, dim=-1)
    return torch.stack([b1, b2, torch.cross(b1, b2, dim=-1)], dim=-1)


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())
