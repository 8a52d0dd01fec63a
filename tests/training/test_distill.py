"""Consistency distillation (trantac.training.distill): a student of a tiny teacher loads
like any policy, samples in 1, 2 and 4 steps, inherits the teacher's normaliser, resumes
exactly after a kill; a longer run (slow) matches the teacher's direction of correction."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from _policy_tiny import tiny_data, tiny_policy, tiny_train
from distill_kill_worker import STEPS, distill_trainer
from trantac.policy import PolicyConfig, PolicyRunner, load_pretrained
from trantac.policy.policy_dir import load_config
from trantac.training import ResumeMismatchError, Trainer
from trantac.training.distill import student_config
from trantac.training.resume_state import latest_checkpoint

HERE = Path(__file__).parent


@pytest.fixture(scope="module")
def teacher(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("teacher")
    Trainer(tiny_policy("tactile"), tiny_train(steps=8, checkpoint_every=8), tiny_data(32), out).train()
    return out


def _obs_step(cfg: PolicyConfig, i: int = 0) -> dict[str, np.ndarray]:
    item = tiny_data(4, seed=3)[i]
    return {k: item[k][-1] for k in cfg.observation_keys}


def test_student_loads_like_any_policy_and_samples_in_one_two_four_steps(teacher, tmp_path):
    out = tmp_path / "student"
    distill_trainer(str(teacher), str(out), steps=6, checkpoint_every=6).train()
    cfg = load_config(out)
    assert cfg.is_student and cfg.sampler == "consistency" and cfg.distill_solver_steps == 10
    for steps in (1, 2, 4):
        runner = PolicyRunner.from_pretrained(out, num_inference_steps=steps)
        runner.observe(_obs_step(cfg))
        chunk = runner.predict_chunk()
        assert chunk.shape == (cfg.action_horizon, cfg.action_dim) and np.isfinite(chunk).all()
    # the teacher's normaliser, never re-derived from the data
    t, s = load_pretrained(teacher).state_dict(), load_pretrained(out).state_dict()
    norm = [k for k in t if k.startswith("normalizer.")]
    assert norm and all(torch.equal(t[k], s[k]) for k in norm)
    with pytest.raises(ValueError, match="consistency"):
        load_pretrained(out).generate_actions({k: torch.as_tensor(v)[None, None].repeat(1, 2, *[1] * v.ndim)
                                               for k, v in _obs_step(cfg).items()}, sampler="ddim")


def test_one_step_is_the_clean_chunk_of_one_network_call(teacher):
    """One consistency step calls the U-Net once and returns its chunk (no noise added)."""
    pol = load_pretrained(teacher)
    student = student_config(pol.config)
    pol.config = student
    calls = []
    pol.unet.register_forward_hook(lambda *a: calls.append(1))
    obs = {k: torch.as_tensor(v)[None, None].repeat(2, 2, *[1] * v.ndim) for k, v in _obs_step(student).items()}
    a = pol.generate_actions(obs, num_inference_steps=1, generator=torch.Generator().manual_seed(0))
    b = pol.generate_actions(obs, num_inference_steps=1, generator=torch.Generator().manual_seed(0))
    assert len(calls) == 2 and torch.equal(a, b) and torch.isfinite(a).all()
    pol.generate_actions(obs, num_inference_steps=4)
    assert len(calls) == 6


def test_student_config_round_trips_and_is_validated(teacher):
    cfg = student_config(load_config(teacher), solver_steps=8, inference_steps=2)
    assert PolicyConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg
    assert cfg.replace(sampler="ddim", distill_solver_steps=0) == load_config(teacher).replace(num_inference_steps=2)
    with pytest.raises(ValueError, match="at most"):
        cfg.replace(num_inference_steps=9)
    with pytest.raises(ValueError, match="consistency sampler"):
        load_config(teacher).replace(sampler="consistency")
    with pytest.raises(ValueError, match="consistency sampler"):
        cfg.replace(sampler="ddim")
    with pytest.raises(ValueError, match="itself a distilled student"):
        student_config(cfg)


def test_resume_refuses_another_teacher(teacher, tmp_path):
    distill_trainer(str(teacher), str(tmp_path / "s"), steps=4, checkpoint_every=2).train(max_steps=2)
    other = tmp_path / "other"
    Trainer(tiny_policy("tactile"), tiny_train(steps=8, checkpoint_every=8, seed=1), tiny_data(32), other).train()
    with pytest.raises(ResumeMismatchError, match="distilled otherwise"):
        distill_trainer(str(other), str(tmp_path / "s"), steps=4)


def test_killed_distillation_resumes_exactly(teacher, tmp_path):
    """SIGKILL the distillation after some checkpoint; rerun it; the combined losses equal
    an uninterrupted run's (the EMA target network is restored with the checkpoint)."""
    out = tmp_path / "run"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, str(HERE / "distill_kill_worker.py"), str(teacher), str(out)]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 90
    try:
        while time.time() < deadline:
            ck = latest_checkpoint(out / "checkpoints") if (out / "checkpoints" / "latest").exists() else None
            if ck is not None and json.loads((ck / "train_state.json").read_text())["step"] >= 4:
                break
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    killed_at = json.loads((latest_checkpoint(out / "checkpoints") / "train_state.json").read_text())["step"]
    assert 4 <= killed_at < STEPS, "the worker was killed mid-run"
    res = subprocess.run(cmd, env=env, timeout=120, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert "resuming from" in res.stdout
    resumed = json.loads((out / "train_log.json").read_text())["losses"]
    ref = distill_trainer(str(teacher), str(tmp_path / "ref"), checkpoint_every=STEPS)
    ref.train()
    assert resumed == ref.losses
    a, b = load_pretrained(out).state_dict(), load_pretrained(tmp_path / "ref").state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)


@pytest.mark.slow  # two torchrun processes: a minute on two shared cores
@pytest.mark.parametrize("head", ["unet", "mlp"])
def test_two_processes_distil_as_one(teacher, tmp_path, head):
    """DDP (two gloo CPU processes) computes the one-process distillation: the losses and
    the student's weights agree to reduction-order rounding (as tests/training/test_ddp.py)."""
    from safetensors.torch import load_file

    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    env.pop("WORLD_SIZE", None)
    worker = str(HERE / "distill_ddp_worker.py")
    for cmd in ([sys.executable, worker, str(teacher), str(tmp_path / "one"), head],
                [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2", worker,
                 str(teacher), str(tmp_path / "two"), head]):
        res = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=180)
        assert res.returncode == 0, res.stdout + res.stderr
    la, lb = (json.loads((tmp_path / d / "train_log.json").read_text()) for d in ("one", "two"))
    assert lb["world_size"] == 2
    torch.testing.assert_close(torch.tensor(lb["losses"]), torch.tensor(la["losses"]), rtol=1e-4, atol=1e-6)
    a, b = load_file(str(tmp_path / "one" / "model.safetensors")), load_file(str(tmp_path / "two" / "model.safetensors"))
    for k in a:
        x, y = a[k], b[k]
        if k.endswith("self_attn.in_proj_bias"):  # the key bias: see test_ddp.py
            d = x.numel() // 3
            x, y = torch.cat([x[:d], x[2 * d:]]), torch.cat([y[:d], y[2 * d:]])
        torch.testing.assert_close(y, x, rtol=1e-4, atol=1e-4, msg=f"{k} differs")



def _consistency_error(student_dir: Path, teacher_dir: Path, data) -> float:
    """The distillation loss on held-out samples with fixed noise and grid points, the
    student as its own target: how far its clean chunks along the teacher's DDIM steps
    disagree."""
    from trantac.training.data import StepSampler, TensorCache
    from trantac.training.distill import ConsistencyDistillation

    s, t = load_pretrained(student_dir), load_pretrained(teacher_dir)
    cache = TensorCache(data, (*s.config.observation_keys, "action"))
    noise, steps = StepSampler(len(data), len(data), 5, (16, 10), 100).noise(0)
    with torch.no_grad():
        return float(ConsistencyDistillation(s, t, s).eval()(cache.batch(torch.arange(len(data))), noise, steps))


def test_distillation_makes_the_student_consistent_along_the_teachers_steps(teacher, tmp_path):
    """The loss the student is distilled on, measured on samples it never saw: a short
    distillation lowers it well below the teacher's own (the undistilled start)."""
    out = tmp_path / "student"
    distill_trainer(str(teacher), str(out), steps=30, checkpoint_every=30).train()
    from trantac.policy import save_pretrained

    start = tmp_path / "start"  # the student at step 0: the teacher's weights as a student
    pol = load_pretrained(teacher)
    pol.config = student_config(pol.config)
    save_pretrained(pol, start)
    held_out = tiny_data(64, seed=11)
    before, after = _consistency_error(start, teacher, held_out), _consistency_error(out, teacher, held_out)
    assert after < 0.8 * before, f"consistency error {before:.3f} before, {after:.3f} after"
