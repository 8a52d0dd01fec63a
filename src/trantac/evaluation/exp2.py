"""Experiment 2 (the paper's Table III): run the protocol, in parallel processes if asked;
`run_pool` is the worker pool of any experiment's rollouts (Experiment 1 uses it too).

Worlds and policies are built inside each worker by picklable factories, so a worker
owns its MuJoCo model, renderer and torch module; results come back as plain rows.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from tqdm import tqdm

from trantac.evaluation.protocol import Exp2Config, RolloutSpec
from trantac.evaluation.rollout import RolloutResult, run_rollout
from trantac.runtime.scheduler import PolicyLike


@dataclass(frozen=True)
class PretrainedPolicy:
    """Factory of a `trantac.policy.PolicyRunner` from a checkpoint directory."""

    path: str
    num_inference_steps: int | None = None
    sampler: str | None = None

    def __call__(self) -> PolicyLike:
        from trantac.policy.runner import PolicyRunner

        return PolicyRunner.from_pretrained(self.path, sampler=self.sampler,
                                            num_inference_steps=self.num_inference_steps)

    def describe(self) -> dict:
        from trantac.policy.policy_dir import load_config

        cfg = load_config(self.path)
        return {"path": self.path, "variant": cfg.variant, "preset": cfg.preset}


@dataclass(frozen=True)
class SimWorldFactory:
    """Factory of a `trantac.sim.SlotWorld`; `render=False` skips the camera (faster)."""

    render: bool = True

    def __call__(self):
        from trantac.sim.config import WorldConfig
        from trantac.sim.world import SlotWorld

        return SlotWorld(WorldConfig(render=self.render))


_WORKER: dict = {}


def _init_worker(world_factory: Callable, policy_factory: Callable, cfg, threads: int,
                 rollout: Callable = run_rollout) -> None:
    if mp.parent_process() is not None:  # a pool's worker: not left running when its parent is killed
        from trantac.evaluation.workers import die_with_parent

        die_with_parent()
    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:
        pass
    _WORKER.update(world=world_factory(), policy=policy_factory(), cfg=cfg, rollout=rollout)


def _run_one(spec):
    return _WORKER["rollout"](_WORKER["world"], _WORKER["policy"], spec, _WORKER["cfg"])


def run_pool(specs: Sequence, rollout: Callable, cfg, policy_factory: Callable[[], PolicyLike],
             world_factory: Callable, workers: int = 1, progress: bool = True,
             desc: str = "rollouts") -> tuple[list, float]:
    """Run `rollout(world, policy, spec, cfg)` for every spec, in `workers` processes that
    each build their own world and policy once; returns (results in spec order, wall s).
    `rollout` and the factories must be picklable (module-level) for workers > 1."""
    if workers < 1:
        raise ValueError("workers must be >= 1")
    specs = list(specs)
    t0 = time.perf_counter()
    results: dict[int, object] = {}
    bar = tqdm(total=len(specs), desc=desc, unit="rollout", disable=not progress, dynamic_ncols=True)
    ok = 0
    if workers == 1:
        _init_worker(world_factory, policy_factory, cfg, int(os.environ.get("OMP_NUM_THREADS", "1")), rollout)
        for i, spec in enumerate(specs):
            results[i] = r = _run_one(spec)
            ok += r.success
            bar.update(1)
            bar.set_postfix(success=f"{ok}/{len(results)}")
    else:
        # spawn: a fresh interpreter per worker; fork would share torch's thread pool and
        # the parent's GL state, which neither library supports.
        ctx = mp.get_context("spawn")
        init = (world_factory, policy_factory, cfg, 1, rollout)
        with ctx.Pool(workers, initializer=_init_worker, initargs=init) as pool:
            for i, r in pool.imap_unordered(_indexed, list(enumerate(specs))):
                results[i] = r
                ok += r.success
                bar.update(1)
                bar.set_postfix(success=f"{ok}/{len(results)}")
    bar.close()
    return [results[i] for i in range(len(specs))], time.perf_counter() - t0


def run_exp2(
    cfg: Exp2Config,
    policy_factory: Callable[[], PolicyLike],
    world_factory: Callable = SimWorldFactory(),
    workers: int = 1,
    specs: Sequence[RolloutSpec] | None = None,
    progress: bool = True,
    desc: str = "exp2",
) -> tuple[list[RolloutResult], float]:
    """Run every rollout of the protocol; returns (results in protocol order, wall s).
    The IMU-zeroed control is a protocol of its own: `cfg.with_imu_zeroed()`."""
    specs = list(cfg.specs() if specs is None else specs)
    return run_pool(specs, run_rollout, cfg, policy_factory, world_factory, workers, progress, desc)


def _indexed(item: tuple[int, object]) -> tuple[int, object]:
    i, spec = item
    return i, _run_one(spec)
