"""The stateful runner: observation queues around the pure network.

Training, evaluation and deployment share `DiffusionPolicy`; the runner only keeps the
last To observations and turns an env observation dict (no batch/time dims) into the
network's batch. Action scheduling (which steps to execute, temporal ensembling) is the
runtime's job: `predict_chunk()` returns the whole chunk.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import torch

from trantac.policy.config import ANCHOR_KEY, IMU_KEYS, POSE_KEY, PolicyConfig
from trantac.policy.model import DiffusionPolicy
from trantac.policy.policy_dir import load_pretrained
from trantac.sensing.anchor import AnchorTracker
from trantac.sensing.motion import frames_per_window, pose_accelerations, remove_hand_motion


class PolicyRunner:
    """Keeps observation queues; predicts (Ta, A) action chunks for the latest observation.

    The chunk's row 0 is the target to command right after the latest observed frame k
    (the data convention of trantac.data), row i the one for frame k + i.
    """

    def __init__(self, policy: DiffusionPolicy, sampler: str | None = None,
                 num_inference_steps: int | None = None, seed: int | None = 0,
                 device: str | torch.device = "cpu", fast: bool = True,
                 precision: str = "float32", backend: str = "auto") -> None:
        """fast: compile the encoders, the fusion and the U-Net for batch 1 (the same
        numbers to float32 rounding): on the CPU through ONNX Runtime (backend "auto" or
        "onnxruntime"; 1.5-3.5x faster than the traces), else as TorchScript traces
        ("torch"); precision "bfloat16" traces bfloat16 copies of the U-Net and camera
        encoder (trantac.policy.fast; for CPUs with AMX-BF16).
        The sampler's generator is seeded at every reset(), so a rollout is reproducible;
        within one, every chunk starts from fresh noise. (Starting each from the same
        seeded noise makes consecutive chunks agree, but wherever the data are ambiguous
        every call then leans the same way: in closed loop a steady drift to one side per
        rollout. Fresh noise lets the ensembling average such leanings out.)"""
        self.policy = policy.to(device).eval()
        if fast:
            self.policy.enable_fast_inference(1, precision, backend)
        elif precision != "float32":
            raise ValueError("precision other than float32 needs fast=True (it is a compiled copy)")
        self.backend = self.policy._fast_backend.get(1, "eager") if fast else "eager"
        self.config: PolicyConfig = policy.config
        self.sampler = sampler or self.config.sampler
        self.num_inference_steps = num_inference_steps
        self.device = torch.device(device)
        self.seed = seed
        self.generator = torch.Generator(device=self.device)
        self.keys = self.config.observation_keys
        self._queues: dict[str, deque[torch.Tensor]] = {}
        self.frame_keys = tuple(policy.frame_shapes())
        self.reset()

    @classmethod
    def from_pretrained(cls, directory: str | Path, sampler: str | None = None,
                        num_inference_steps: int | None = None, seed: int | None = 0,
                        device: str | torch.device = "cpu", use_ema: bool = True,
                        fast: bool = True, precision: str = "float32", backend: str = "auto") -> PolicyRunner:
        policy = load_pretrained(directory, use_ema=use_ema, device=device)
        return cls(policy, sampler, num_inference_steps, seed, device, fast, precision, backend)

    def reset(self) -> None:
        """Forget the observation history (call at every episode start); reseed sampling
        so that a given seed gives the same rollout."""
        self._queues = {k: deque(maxlen=self.config.obs_horizon) for k in self.keys}
        # Per observed frame, a holder of its encoder features (DiffusionPolicy.frame_features),
        # filled at the first call that needs them: a policy asked every frame encodes only
        # the newest frame. The first observation's copies share one holder.
        self._frames: deque[list] = deque(maxlen=self.config.obs_horizon)
        self._tare: dict[str, torch.Tensor] = {}  # PolicyConfig.imu_tare, set by the first observation
        # PolicyConfig.imu_motion_removal: the last three observed poses, and the hand's
        # acceleration at as many frames as one IMU window reaches over (oldest first)
        self._poses: deque[np.ndarray] = deque(maxlen=3)
        self._hand_acc: deque[np.ndarray] = deque(maxlen=frames_per_window(self.config.imu_window))
        # PolicyConfig.search_anchor: the anchor, and the latest observation's offset from it
        self._anchor = None if self.config.search_anchor is None else AnchorTracker(self.config.search_anchor)
        self._anchor_feature: np.ndarray | None = None
        if self.seed is None:
            self.generator.seed()
        else:
            self.generator.manual_seed(self.seed)

    def observe(self, obs_step: Mapping[str, np.ndarray]) -> None:
        """Append one env observation (the contract keys without batch/time dims). The
        first one after reset fills the queue, as if the robot had stood still."""
        if self.config.imu_motion_removal and self.config.uses_imu:
            self._track_hand(obs_step[POSE_KEY])
        if self._anchor is not None:
            self._anchor_feature = self._anchor.update(np.asarray(obs_step[POSE_KEY])[:3])
        for key in self.keys:
            if key not in obs_step:
                raise KeyError(f"variant {self.config.variant!r} needs observation {key!r}; "
                               f"got {sorted(obs_step)}")
            x = torch.as_tensor(np.asarray(obs_step[key], dtype=np.float32), device=self.device)
            # a window of exact zeros is the no-touch control's (a real chip reads gravity):
            # it stays zero, without the hand's motion taken off it
            remove = key in IMU_KEYS and bool(self._poses) and bool(x.any())
            # PolicyConfig.imu_from_anchor: the tips read nothing before the hand is over the fixture
            silent = key in IMU_KEYS and self.config.imu_from_anchor and self._anchor.anchor_xy is None
            if key in IMU_KEYS and self.config.imu_tare:
                if key not in self._tare:  # the robot stands still before the first call (silent or not)
                    self._tare[key] = x[-self.config.imu_tare:].mean(dim=0)
                x = x - self._tare[key]
            if silent:
                x = torch.zeros_like(x)
            elif remove:
                tip = "left" if key == IMU_KEYS[0] else "right"
                x = torch.as_tensor(remove_hand_motion(x.cpu().numpy(), np.stack(self._hand_acc), tip),
                                    device=self.device)
            q = self._queues[key]
            if not q:
                q.extend([x] * self.config.obs_horizon)
            else:
                q.append(x)
        holder: list = [None]
        if not self._frames:
            self._frames.extend([holder] * self.config.obs_horizon)
        else:
            self._frames.append(holder)

    def _track_hand(self, pose9: np.ndarray) -> None:
        """The hand's acceleration at this frame from its last three poses (as the
        training windows have it: trantac.sensing.motion); still before the first."""
        self._poses.append(np.asarray(pose9))  # fewer than three: still before the first
        self._hand_acc.append(pose_accelerations(np.stack(self._poses))[-1])

    @property
    def ready(self) -> bool:
        return all(len(q) == self.config.obs_horizon for q in self._queues.values())

    def batch(self) -> dict[str, torch.Tensor]:
        """The network input: each key (1, To, ...)."""
        if not self.ready:
            raise RuntimeError("predict_chunk() before any observe(): call observe(obs) first")
        out = {k: torch.stack(list(q))[None] for k, q in self._queues.items()}
        if self._anchor_feature is not None:
            out[ANCHOR_KEY] = torch.as_tensor(self._anchor_feature, device=self.device)[None]
        return out

    def frame_features(self) -> list[torch.Tensor] | None:
        """The To observed frames' encoder features, (1, To, k, D) per modality, encoding
        only the frames no earlier call encoded; None for a variant without frame inputs."""
        if not self.frame_keys:
            return None
        if not self.ready:
            raise RuntimeError("predict_chunk() before any observe(): call observe(obs) first")
        for i, holder in enumerate(self._frames):
            if holder[0] is None:
                frame = {k: self._queues[k][i][None, None] for k in self.frame_keys}
                holder[0] = self.policy.fast_frame_features(frame)
        return [torch.cat(z, dim=1) for z in zip(*(h[0] for h in self._frames))]

    def predict_chunk(self) -> np.ndarray:
        """(Ta, A) float32 absolute end-effector targets: pos (3) + rot6d (6) + gripper (1)."""
        with torch.inference_mode():
            act = self.policy.generate_actions(self.batch(), sampler=self.sampler,
                                               num_inference_steps=self.num_inference_steps,
                                               generator=self.generator, features=self.frame_features())
        return act[0].cpu().numpy().astype(np.float32)
