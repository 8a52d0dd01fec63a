"""The MLP student (PolicyConfig.denoiser "mlp", trajectory distillation): it loads and
samples like any student, keeps its teacher's encoders and normaliser bit for bit, its
compiled chunk is its eager one, a short distillation brings its chunks towards the
teacher's DDIM ends on samples it never saw, and a stopped run resumes exactly."""

import numpy as np
import pytest
import torch

from _policy_tiny import tiny_data, tiny_policy, tiny_train
from distill_kill_worker import distill_trainer
from trantac.policy import PolicyRunner, load_pretrained, save_pretrained
from trantac.policy.consistency import clean_from_eps
from trantac.policy.mlp_head import MLPDenoiser
from trantac.policy.policy_dir import load_config
from trantac.training import Trainer
from trantac.training.distill import TrajectoryDistillation, student_config


@pytest.fixture(scope="module")
def teacher(tmp_path_factory):
    out = tmp_path_factory.mktemp("teacher")
    Trainer(tiny_policy("tactile"), tiny_train(steps=8, checkpoint_every=8), tiny_data(32), out).train()
    return out


def _obs(cfg, n=2, seed=3):
    items = [tiny_data(4, seed=seed)[i] for i in range(n)]
    return {k: torch.stack([torch.as_tensor(it[k]) for it in items]) for k in cfg.observation_keys}


def test_the_head_is_called_like_the_unet_and_starts_at_the_linear_estimate():
    abar = torch.linspace(0.9999, 0.02, 100)
    head = MLPDenoiser(16, 10, 7, 32, 2, 8, abar)
    x, cond = torch.randn(5, 16, 10), torch.randn(5, 7)
    k = torch.tensor([0, 10, 40, 90, 99])
    eps = head(x, k, cond)
    assert eps.shape == x.shape
    # the eps it returns reads back as the chunk it predicts
    torch.testing.assert_close(clean_from_eps(x, eps, k, abar), head.clean(x, k, cond), atol=1e-4, rtol=1e-4)
    # a fresh head (zero output layer) returns c_skip x: x itself where there is almost no noise
    a = abar[k][:, None, None]
    torch.testing.assert_close(head.clean(x, k, cond), a.sqrt() * 0.25 / (0.25 * a + 1 - a) * x)
    assert torch.allclose(head.clean(x, k, cond)[0], x[0], atol=2e-3 * x[0].abs().max())


def test_the_mlp_head_is_a_students_only(teacher):
    cfg = load_config(teacher)
    with pytest.raises(ValueError, match="student's head"):
        cfg.replace(denoiser="mlp")
    with pytest.raises(ValueError, match="denoiser must be"):
        student_config(cfg).replace(denoiser="transformer")
    with pytest.raises(ValueError, match="head must be"):
        student_config(cfg, head="transformer")


def test_mlp_student_keeps_the_teachers_encoders_and_samples_like_any_policy(teacher, tmp_path):
    out = tmp_path / "student"
    distill_trainer(str(teacher), str(out), steps=6, checkpoint_every=6, head="mlp").train()
    cfg = load_config(out)
    assert cfg.is_student and cfg.denoiser == "mlp"
    t, s = load_pretrained(teacher).state_dict(), load_pretrained(out).state_dict()
    shared = [k for k in t if not k.startswith("unet.")]
    assert shared and all(torch.equal(t[k], s[k]) for k in shared), "the encoders and normaliser are the teacher's"
    assert not any(k in t for k in s if k.startswith("unet.inp")), "the head is the student's own"
    for steps in (1, 2):
        runner = PolicyRunner.from_pretrained(out, num_inference_steps=steps)
        item = tiny_data(4, seed=3)[0]
        runner.observe({k: item[k][-1] for k in cfg.observation_keys})
        chunk = runner.predict_chunk()
        assert chunk.shape == (cfg.action_horizon, cfg.action_dim) and np.isfinite(chunk).all()


def test_compiled_mlp_chunk_is_the_eager_one(teacher, tmp_path):
    out = tmp_path / "student"
    distill_trainer(str(teacher), str(out), steps=4, checkpoint_every=4, head="mlp").train()
    pol = load_pretrained(out).eval()
    obs = _obs(pol.config, n=1)
    eager = pol.generate_actions(obs, num_inference_steps=2, generator=torch.Generator().manual_seed(1))
    pol.enable_fast_inference(1)
    fast = pol.generate_actions(obs, num_inference_steps=2, generator=torch.Generator().manual_seed(1))
    torch.testing.assert_close(fast, eager, atol=1e-5, rtol=1e-4)


def _trajectory_error(student_dir, teacher_dir, data) -> float:
    from trantac.training.data import StepSampler, TensorCache

    s, t = load_pretrained(student_dir), load_pretrained(teacher_dir)
    cache = TensorCache(data, (*s.config.observation_keys, "action"))
    noise, steps = StepSampler(len(data), len(data), 5, (16, 10), 100).noise(0)
    with torch.no_grad():
        return float(TrajectoryDistillation(s, t).eval()(cache.batch(torch.arange(len(data))), noise, steps))


def test_distillation_brings_the_head_to_the_teachers_trajectory_ends(teacher, tmp_path):
    """On samples it never saw. The tiny teacher is barely trained, so where its DDIM ends is
    a function of the starting noise more than of the observation: a hard target, which a
    short run only starts to learn."""
    from trantac.training.distill import DistillObjective

    out = tmp_path / "student"
    objective = DistillObjective(teacher, head="mlp")
    Trainer(objective.config, tiny_train(steps=120, checkpoint_every=120, ema_max_decay=0.95, lr=3e-3),
            tiny_data(32), out, objective=objective).train()
    start = tmp_path / "start"  # the fresh head on the teacher's encoders, before any step
    save_pretrained(distill_trainer(str(teacher), str(tmp_path / "zero"), steps=1, head="mlp").policy, start)
    held_out = tiny_data(64, seed=11)
    before, after = _trajectory_error(start, teacher, held_out), _trajectory_error(out, teacher, held_out)
    assert after < 0.85 * before, f"trajectory error {before:.4f} before, {after:.4f} after"


def test_stopped_mlp_distillation_resumes_exactly(teacher, tmp_path):
    out = tmp_path / "run"
    distill_trainer(str(teacher), str(out), steps=6, checkpoint_every=3, head="mlp").train(max_steps=3)
    resumed = distill_trainer(str(teacher), str(out), steps=6, checkpoint_every=3, head="mlp")
    assert resumed.step == 3
    resumed.train()
    ref = distill_trainer(str(teacher), str(tmp_path / "ref"), steps=6, checkpoint_every=6, head="mlp")
    ref.train()
    assert resumed.losses[-3:] == ref.losses[-3:]
    a, b = load_pretrained(out).state_dict(), load_pretrained(tmp_path / "ref").state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
