"""Consistency distillation: a one- and few-step student from a trained diffusion policy.

The method is consistency distillation (Song et al. 2023, as Consistency Policy, Prasad
et al. 2024, and latent consistency models distil their teachers) with the teacher's
DDIM ODE step as the target and an EMA target network:

- the student has the teacher's network and starts from its (EMA) weights; the
  normaliser, action frames, IMU window and tare, touch head all come with them;
- per sample a point x_{t_n} of the teacher's DDIM-N grid (trantac.policy.consistency)
  is drawn by noising a demonstrated chunk; the teacher, frozen, takes one DDIM step to
  x_{t_(n-1)}; the target is the EMA target network's clean chunk from there (at the
  lowest grid point the step ends at the clean chunk, which is then the target itself);
  the loss is the pseudo-Huber distance from the student's clean chunk at x_{t_n};
- the target network is the trainer's EMA (TrainConfig.ema_max_decay, 0.95 here as in
  consistency distillation), so the exported student is the target network, and resume
  and DDP need nothing beyond what the trainer already saves and does;
- the touch loss (PolicyConfig.touch_aux_weight) stays on, so the student's IMU encoder
  keeps reading the touch while its U-Net learns to skip the trajectory.

A student with the small MLP head (`PolicyConfig.denoiser = "mlp"`, `--student-head mlp`)
has no teacher network to start from, so bootstrapping a consistency function from a
random target network would first have to learn what the teacher already knows. It is
distilled along the teacher's trajectories instead (`TrajectoryDistillation`, knowledge
distillation in the manner of Luhman & Luhman 2021, at every grid point as a consistency
function is defined): per sample the frozen teacher runs its DDIM-N sampler from fresh
noise, and the head learns to map every point of that trajectory to its end. The
encoders, fusion, touch and waypoint heads are the teacher's, frozen: the student reads
the observations exactly as its teacher does, and a step costs the teacher's N U-Net
calls without gradients plus the head's.

Why this and not progressive distillation: that halves the steps per round (log2 of the
teacher's steps rounds, each a full training), where one consistency run yields a
student for any step count of its grid. Why not a flow-matching retrain: it would
re-derive everything from data instead of inheriting the teacher.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

from trantac.policy.config import ACTION_KEY, DENOISERS, POSE_KEY, PolicyConfig
from trantac.policy.consistency import clean_from_eps, ddim_step, solver_timesteps
from trantac.policy.model import DiffusionPolicy
from trantac.policy.policy_dir import load_pretrained
from trantac.policy.safe_files import WEIGHTS_NAME

# The solver grid: the teacher's DDIM-10 trajectories (the cpu preset samples with DDIM-8).
DEFAULT_SOLVER_STEPS = 10
# What the student samples with unless told otherwise (--inference-steps at run time).
DEFAULT_STUDENT_STEPS = 2
# Distillation's TrainConfig changes from the teacher preset's: the target network's
# decay, a learning rate for fine-tuning a trained network, a short warm-up, and a sixth
# of the preset's training steps: a distillation step also runs the teacher and the
# target network forward, about twice a training step's cost, so that distilling takes
# about a third of the teacher's training time.
DISTILL_SETTINGS = {"ema_max_decay": 0.95, "warmup_steps": 50}
DISTILL_STEPS = {"cpu": 1000, "paper": 8000}
DISTILL_LR = {"cpu": 1e-4, "paper": 3e-5}
# The MLP head starts from nothing: a fresh network's learning rate. Its step runs the
# teacher's N-step trajectory (N U-Net calls without gradients), about 1.7 training steps
# of the cpu preset, so a sixth of the preset's steps again fits in a third of its time.
MLP_DISTILL_STEPS = {"cpu": 1000, "paper": 8000}
MLP_DISTILL_LR = {"cpu": 1e-3, "paper": 3e-4}


def student_config(teacher: PolicyConfig, solver_steps: int = DEFAULT_SOLVER_STEPS,
                   inference_steps: int = DEFAULT_STUDENT_STEPS, head: str = "unet") -> PolicyConfig:
    """The teacher's config, marked as a consistency student over `solver_steps`, with
    the teacher's U-Net ("unet") or the small MLP head ("mlp") as its denoiser."""
    if teacher.is_student:
        raise ValueError("the teacher is itself a distilled student; distil from a diffusion policy")
    if head not in DENOISERS:
        raise ValueError(f"the student's head must be one of {DENOISERS}, got {head!r}")
    return teacher.replace(sampler="consistency", distill_solver_steps=solver_steps,
                           num_inference_steps=min(inference_steps, solver_steps), denoiser=head)


def pseudo_huber(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Mean over samples of sqrt(|pred - target|^2 + c^2) - c, c = 0.00054 sqrt(d) (improved
    consistency training, Song & Dhariwal 2023). Reading eps as a chunk multiplies its
    error by 1 / sqrt(abar), 7x at the top of the DDIM-10 grid: a squared loss let those
    few samples dominate every batch, this one bounds each sample's gradient."""
    d = pred[0].numel()
    c = 0.00054 * d ** 0.5
    return (((pred - target) ** 2).flatten(1).sum(1) + c * c).sqrt().sub(c).mean()


class ConsistencyDistillation(nn.Module):
    """The distillation loss around a student; forward(batch, noise, timesteps) -> loss,
    with the arguments the trainer draws for the diffusion loss: the noise noises the
    chunk, the timestep (uniform in [0, T)) picks the grid point t_n = grid[t * N // T]."""

    def __init__(self, student: DiffusionPolicy, teacher: DiffusionPolicy, target: DiffusionPolicy) -> None:
        super().__init__()
        cfg = student.config
        if not cfg.is_student:
            raise ValueError("the student's config must be a student's (student_config)")
        self.student, self.teacher, self.target = student, teacher, target
        for net in (teacher, target):
            net.requires_grad_(False)
        grid = torch.as_tensor(solver_timesteps(cfg.num_train_timesteps, cfg.distill_solver_steps).copy())
        self.register_buffer("grid_low_first", grid.flip(0), persistent=False)  # grid[n] = n * k
        self.register_buffer("alphas_cumprod", teacher.samplers["ddim"].alphas_cumprod.clone(), persistent=False)
        self.train()

    def train(self, mode: bool = True) -> ConsistencyDistillation:
        super().train(mode)
        self.teacher.eval()  # the frozen networks never drop out
        self.target.eval()
        return self

    def forward(self, batch: dict[str, torch.Tensor], noise: torch.Tensor, timesteps: torch.Tensor) -> torch.Tensor:
        s, cfg = self.student, self.student.config
        action = batch[ACTION_KEY].float()
        a0 = s.normalizer.normalize(ACTION_KEY, s.to_model_actions(action, batch[POSE_KEY]))
        n = (timesteps.long() * cfg.distill_solver_steps) // cfg.num_train_timesteps
        t = self.grid_low_first[n]
        t_prev = torch.where(n > 0, self.grid_low_first[(n - 1).clamp(min=0)], torch.full_like(t, -1))
        x_t = s.noise_scheduler.add_noise(a0, noise, t)
        cond, imu_tok = s._encode(batch)
        pred = clean_from_eps(x_t, s.unet(x_t, t, cond), t, self.alphas_cumprod)
        if cfg.clip_sample:
            # The loss sees the chunk inference will return, clipped to [-1, 1], with the
            # gradient passed straight through: near the top of the grid an unclipped
            # chunk is its noise estimate's error times 1 / sqrt(abar) (7x at t = 90),
            # and those errors, which the clip removes, were most of the loss.
            pred = pred + (pred.clamp(-1.0, 1.0) - pred).detach()
        with torch.no_grad():
            x_prev = ddim_step(x_t, self.teacher.unet(x_t, t, self.teacher.encode_obs(batch)), t, t_prev,
                               self.alphas_cumprod, cfg.clip_sample)
            tp = t_prev.clamp(min=0)
            target = clean_from_eps(x_prev, self.target.unet(x_prev, tp, self.target.encode_obs(batch)), tp,
                                    self.alphas_cumprod)
            if cfg.clip_sample:
                target = target.clamp(-1.0, 1.0)
            target = torch.where((t_prev < 0)[:, None, None], x_prev, target)
        loss = pseudo_huber(pred, target)
        if hasattr(s, "touch_head"):
            labels = s.touch_labels(action, batch[POSE_KEY].float())
            loss = loss + cfg.touch_aux_weight * F.cross_entropy(s.touch_head(imu_tok.flatten(1)), labels)
        return loss


def student_state(teacher_state: dict[str, torch.Tensor], fresh: DiffusionPolicy) -> dict[str, torch.Tensor]:
    """A student's first weights: its teacher's, and where the student's head is not the
    teacher's U-Net, the freshly initialised `fresh` student's head."""
    if fresh.config.denoiser == "unet":
        return teacher_state
    head = {k: v for k, v in fresh.state_dict().items() if k.startswith("unet.")}
    return {**{k: v for k, v in teacher_state.items() if not k.startswith("unet.")}, **head}


class TrajectoryDistillation(nn.Module):
    """The MLP head's loss: the pseudo-Huber distance from the head's clean chunk at each
    point of the teacher's DDIM-N trajectory to where that trajectory ends.
    forward(batch, noise, timesteps) -> loss: the noise starts the trajectory (the
    timesteps are not needed: every grid point is used)."""

    def __init__(self, student: DiffusionPolicy, teacher: DiffusionPolicy) -> None:
        super().__init__()
        cfg = student.config
        if not (cfg.is_student and cfg.denoiser == "mlp"):
            raise ValueError("trajectory distillation trains a student's mlp head (student_config(head='mlp'))")
        self.student, self.teacher = student, teacher
        teacher.requires_grad_(False)
        for name, p in student.named_parameters():  # everything but the head is the teacher's, frozen
            p.requires_grad_(name.startswith("unet."))
        grid = solver_timesteps(cfg.num_train_timesteps, cfg.distill_solver_steps)
        self.register_buffer("grid", torch.as_tensor(grid.copy()), persistent=False)
        self.register_buffer("alphas_cumprod", teacher.samplers["ddim"].alphas_cumprod.clone(), persistent=False)
        self.train()

    def train(self, mode: bool = True) -> TrajectoryDistillation:
        super().train(mode)
        self.teacher.eval()
        return self

    def forward(self, batch: dict[str, torch.Tensor], noise: torch.Tensor, timesteps: torch.Tensor) -> torch.Tensor:
        cfg = self.student.config
        with torch.no_grad():
            cond = self.teacher.encode_obs(batch)
            x, points, times = noise.float(), [], []
            for i, t in enumerate(self.grid.tolist()):
                tt = torch.full((x.shape[0],), t, dtype=torch.long, device=x.device)
                t_prev = self.grid[i + 1].expand_as(tt) if i + 1 < len(self.grid) else torch.full_like(tt, -1)
                points.append(x)
                times.append(tt)
                # the policy's own DDIM step (diffusers' default), which its runtime samples with
                x = ddim_step(x, self.teacher.unet(x, tt, cond), tt, t_prev, self.alphas_cumprod,
                              cfg.clip_sample, rederive_eps=False)
        n = len(points)
        pred = self.student.unet.clean(torch.cat(points), torch.cat(times), cond.repeat(n, 1))
        if cfg.clip_sample:  # the chunk inference returns, gradient passed straight through
            pred = pred + (pred.clamp(-1.0, 1.0) - pred).detach()
        return pseudo_huber(pred, x.repeat(n, 1, 1))


class DistillObjective:
    """What the trainer needs to distil instead of train (Trainer(objective=...)): the
    initial weights (the teacher's, normaliser included), the loss module, and a
    fingerprint of the teacher that a resumed run must match."""

    def __init__(self, teacher_dir: str | Path, solver_steps: int = DEFAULT_SOLVER_STEPS,
                 inference_steps: int = DEFAULT_STUDENT_STEPS, device: str | torch.device = "cpu",
                 head: str = "unet") -> None:
        self.teacher_dir = Path(teacher_dir)
        self.teacher = load_pretrained(self.teacher_dir, use_ema=True, device=device)
        self.config = student_config(self.teacher.config, solver_steps, inference_steps, head)
        self._sha = hashlib.sha256((self.teacher_dir / WEIGHTS_NAME).read_bytes()).hexdigest()

    def initial_state(self, fresh: DiffusionPolicy) -> dict[str, torch.Tensor]:
        return student_state(self.teacher.state_dict(), fresh)

    def bind(self, student: DiffusionPolicy, ema_state: dict[str, torch.Tensor]) -> tuple[nn.Module, dict]:
        """-> (the loss module, the EMA state to use from now on). The target network's
        tensors are the EMA state itself: the EMA's in-place updates move the target, and
        the EMA the trainer checkpoints and restores is the target network."""
        device = next(student.parameters()).device
        if self.config.denoiser == "mlp":  # no target network: the EMA is only the exported weights
            return TrajectoryDistillation(student, self.teacher.to(device)), ema_state
        target = DiffusionPolicy(self.config, load_pretrained=False).to(device)
        target.load_state_dict(ema_state)
        return ConsistencyDistillation(student, self.teacher.to(device), target), dict(target.state_dict())

    def fingerprint(self) -> dict[str, Any]:
        out = {"method": "consistency_distillation", "teacher_sha256": self._sha,
               "solver_steps": self.config.distill_solver_steps}
        if self.config.denoiser == "mlp":
            out.update(method="trajectory_distillation", head="mlp")
        return out


def distill_settings(student: PolicyConfig) -> dict[str, Any]:
    """TrainConfig fields for distilling into `student`: the teacher preset's augmentations
    (the observations the teacher was trained on), DISTILL_SETTINGS, and the preset's
    DISTILL_STEPS and DISTILL_LR (MLP_ for the mlp head)."""
    from trantac.training.config import preset_settings

    out = preset_settings(student.preset, student)
    mlp = student.denoiser == "mlp"
    out.update(DISTILL_SETTINGS, steps=(MLP_DISTILL_STEPS if mlp else DISTILL_STEPS)[student.preset],
               lr=(MLP_DISTILL_LR if mlp else DISTILL_LR)[student.preset])
    return out
