"""The recorder for the Experiment 1 tasks (`trantac collect --task fmb_rect|...`): runs
the insertion demonstrator in a task's env and writes each demonstration as one
crash-safe episode of the same store format as the slot task's.

Episode i uses seed `base_seed + i` (a failed attempt is retried with seed
`base_seed + i + 100000 * attempt`), so a collection that was killed and restarted
continues after its committed episodes. The episode metadata keeps the store's required
keys: `object` is the task, `delta_mm` the demonstrator's hole-estimate error (mm) and
`direction` "none" (the slot task's offset schedule does not exist here).
"""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass

import numpy as np

from trantac.data.record import record_with_retries
from trantac.data.writer import EpisodeStore


@dataclass(frozen=True)
class InsertionCollectConfig:
    task: str = "fmb_rect"
    episodes: int = 40
    images: bool = True
    base_seed: int = 0
    clearance: float = 0.25e-3  # m per side
    keep_failures: bool = False  # False: a failed demonstration is dropped and retried
    retries: int = 3
    # frames (24 Hz) the hand waits, still and open, before it first moves: 0.2-1.0 s, so
    # that the demonstrations hold the still, open start a policy's rollout begins with
    # (InsertionDemoConfig.start_wait_frames)
    start_wait_frames: tuple[int, int] = (5, 24)
    # mm, per horizontal axis: the executed command wanders off the demonstrator's while the
    # hand moves in the air, and the store keeps the demonstrator's (demonstrators/perturb.py)
    perturb_mm: float = 0.0
    perturb_settle_s: float = 0.12  # s: PerturbConfig.settle_tau, the decay once a target has arrived
    # InsertionDemoConfig.search_side: 0 draws the side each ring of the search starts from
    search_side: float = 0.0
    search_pattern: str = "grid"  # InsertionDemoConfig.search_pattern: "grid" or "random"
    # mm, largest |offset| of a deliberate off-centre grasp (InsertionDemoConfig.grasp_offset)
    grasp_offset_mm: float = 0.0

    def __post_init__(self) -> None:
        from trantac.demonstrators.insertion_eval import TASKS

        if self.task not in TASKS:
            raise ValueError(f"unknown task {self.task!r}; choose from {TASKS}")
        if self.episodes < 1 or self.retries < 0:
            raise ValueError("episodes must be >= 1 and retries >= 0")
        from trantac.demonstrators.perturb import PerturbConfig

        PerturbConfig(std=self.perturb_mm * 1e-3, settle_tau=self.perturb_settle_s)  # its bounds are its own
        if not 0 <= self.grasp_offset_mm <= 4.0:
            raise ValueError(f"grasp_offset_mm must be in [0, 4] (the pads are 11 mm wide), "
                             f"got {self.grasp_offset_mm}")
        if not 0 < self.clearance < 0.01:
            raise ValueError(f"clearance must be in (0, 10 mm) per side, got {self.clearance}")


def demonstrator_config(cfg: InsertionCollectConfig):
    """The demonstrator a collection runs: its defaults, with the collection's start wait
    and disturbance."""
    from trantac.demonstrators.insertion import InsertionDemoConfig
    from trantac.demonstrators.perturb import PerturbConfig

    return InsertionDemoConfig(start_wait_frames=cfg.start_wait_frames,
                               perturb=PerturbConfig(std=cfg.perturb_mm * 1e-3, settle_tau=cfg.perturb_settle_s),
                               search_side=cfg.search_side, search_pattern=cfg.search_pattern,
                               grasp_offset=(0.0, cfg.grasp_offset_mm * 1e-3))


def _meta(cfg: InsertionCollectConfig, env, seed: int, agent) -> dict:
    world = env.unwrapped.world
    wc = world.cfg
    return {
        "task": cfg.task, "object": cfg.task, "delta_mm": None, "direction": "none", "seed": int(seed),
        "source": "scripted", "clearance_m": cfg.clearance, "start_xy_range_m": wc.start_xy_range,
        "imu_scale": np.asarray(world.imu_scale).tolist(),
        "imu_rate_hz": wc.imu.rate_hz, "frame_rate_hz": wc.frame_hz, "imu_window": wc.imu_window,
        "image_hw": [wc.image_height, wc.image_width] if cfg.images else None,
        "demonstrator": dataclasses.asdict(agent.cfg), "created_unix": time.time(),
    }


def record_insertion_episode(store: EpisodeStore, env, agent, meta: dict, images: bool):
    """One episode into a new writer; returns (writer not yet committed, outcome). The env
    resets to its task's own start; the meta also records how far off the demonstrator's
    hole estimate was (`delta_mm`)."""
    from trantac.data.record import record_episode

    def hole_error(out) -> dict:
        return {"delta_mm": round(1e3 * float(np.linalg.norm(agent.scene.hole_error)), 4)}

    return record_episode(store, env, agent, meta, images, extra_meta=hole_error, options={})


def collect_insertion(out: str | os.PathLike, cfg: InsertionCollectConfig, progress: bool = True,
                      record_episode=None, label: str = "") -> dict:
    """Record `cfg.episodes` demonstrations of `cfg.task` (appending after committed ones).
    `record_episode(store, env, agent, meta, images)` runs one attempt (default
    `record_insertion_episode`, the env's per-frame ramps; the control loop's recorder is
    `trantac.evaluation.exp1_record.record_loop_episode`); `label` tags the progress bar."""
    from tqdm import tqdm

    from trantac.demonstrators.insertion import InsertionDemonstrator
    from trantac.demonstrators.insertion_eval import make_task_env

    record_episode = record_episode or record_insertion_episode
    env = make_task_env(cfg.task, render=cfg.images, clearance=cfg.clearance)
    agent = InsertionDemonstrator(demonstrator_config(cfg))
    t0 = time.perf_counter()
    stats = {"committed": 0, "dropped": 0, "failures_kept": 0, "max_contact_force_n": 0.0}
    with EpisodeStore(out) as store:
        start = len(store.committed())
        stats["resumed_after"] = start
        bar = tqdm(range(start, start + cfg.episodes), desc=f"collect {cfg.task}{label}", unit="ep",
                   disable=not progress)
        for i in bar:
            res = record_with_retries(
                lambda seed: record_episode(store, env, agent, _meta(cfg, env, seed, agent), cfg.images),
                cfg.base_seed + i, cfg.retries, cfg.keep_failures, stats)
            bar.set_postfix(ok=res.success, F=f"{res.max_contact_force:.1f}N")
    env.close()
    stats["seconds"] = time.perf_counter() - t0
    return stats
