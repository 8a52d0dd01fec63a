"""The recorder behind `trantac collect` and `trantac teleop`: runs an agent in the
simulated slot task and writes each demonstration as one crash-safe episode.

Schedule of a collection: episode i goes to direction DIRECTIONS[i % 4] with delta
DELTAS_MM[(i // 4) % 3], so 40 episodes give 10 per direction with the deltas cycling
1/2/3 mm within each direction (4/3/3). Episode i uses seed `base_seed + i`, so a
collection that was killed and restarted continues the same schedule after its
committed episodes.
"""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from trantac.data.writer import EpisodeStore, EpisodeWriter

DIRECTIONS = ("+x", "-x", "+y", "-y")
DELTAS_MM = (1.0, 2.0, 3.0)


@dataclass(frozen=True)
class CollectConfig:
    object: str = "prism40"
    task: str = "slot"
    episodes: int = 40
    images: bool = True
    base_seed: int = 0
    keep_failures: bool = False  # False: a failed demonstration is dropped and retried
    retries: int = 3  # new seeds tried per episode before a failure is kept anyway
    deltas_mm: tuple[float, ...] = DELTAS_MM
    directions: tuple[str, ...] = DIRECTIONS
    # rad: the hand's yaw off the slot's, drawn per episode in +-range (WorldConfig). The
    # paper's demonstrations are teleoperated, aligned by eye; exactly aligned ones never
    # show the policy a flat bottom meeting the edge at a corner, which is how the round
    # and unseen objects meet it. Experiment 2's starts are programmed and stay aligned.
    yaw_misalignment: float = 0.03

    def __post_init__(self) -> None:
        from trantac.sim.config import check_yaw_misalignment  # keeps mujoco out of the import

        check_yaw_misalignment(self.yaw_misalignment)
        if self.task != "slot":
            raise ValueError(f"unknown task {self.task!r}: only 'slot' exists")
        if self.episodes < 1:
            raise ValueError("episodes must be >= 1")
        if self.retries < 0:
            raise ValueError("retries must be >= 0")
        bad = set(self.directions) - set(DIRECTIONS)
        if bad or not self.directions:
            raise ValueError(f"directions must be a subset of {DIRECTIONS}, got {self.directions}")
        if not self.deltas_mm or any(d < 0 for d in self.deltas_mm):
            raise ValueError("deltas_mm must be non-negative")

    def cell(self, i: int) -> tuple[str, float]:
        nd = len(self.directions)
        return self.directions[i % nd], float(self.deltas_mm[(i // nd) % len(self.deltas_mm)])


def episode_meta(cfg: CollectConfig, env, seed: int, direction: str, delta: float, source: str) -> dict:
    world = env.unwrapped.world
    wc = world.cfg
    return {
        "task": cfg.task, "object": cfg.object, "delta_mm": delta, "direction": direction, "seed": int(seed),
        "source": source, "imu_scale": world.imu_scale.tolist(), "imu_rate_hz": wc.imu.rate_hz,
        "frame_rate_hz": wc.frame_hz, "imu_window": wc.imu_window,
        "image_hw": [wc.image_height, wc.image_width] if wc.render else None,
        "sim": {"tip_model": getattr(wc, "tip_model", None), "substeps": wc.substeps,
                "yaw_misalignment": wc.yaw_misalignment},
        "created_unix": time.time(),
    }


def record_episode(store: EpisodeStore, env, agent, meta: dict, images: bool,
                   extra_meta: Callable[[Any], dict] | None = None,
                   options: dict | None = None) -> tuple[EpisodeWriter, Any]:
    """Run one episode into a new writer; returns the writer (not yet committed) and the
    rollout outcome, so the caller decides to commit or abort. `options` are the env's reset
    options; by default the slot task's object, delta and direction from `meta`."""
    from trantac.demonstrators.episode import run_with_options, slot_options

    if options is None:
        options = slot_options(meta["object"], meta["delta_mm"], meta["direction"])

    wc = env.unwrapped.world.cfg
    w = store.episode(meta, image_shape=(wc.image_height, wc.image_width) if images else None)

    def on_frame(f) -> None:
        if f.imu is not None and len(f.imu):
            w.add_imu_batch(f.imu)
        img = None
        if images:
            img = np.rint(f.obs["observation.image.wrist"] * 255.0).astype(np.uint8).transpose(1, 2, 0)
        w.add_frame(f.t, ee_pos=f.ee_pos, ee_quat=f.ee_quat, wrench=f.obs["observation.state.wrench"],
                    gripper=f.gripper, action=f.action, action_t=f.t, image=img)

    try:
        out = run_with_options(env, agent, meta["seed"], options, on_frame)
    except BaseException:
        w.abort()
        raise
    w.add_events(out.events)
    w.meta.update({"success": out.success, "max_contact_force_n": out.max_contact_force,
                   "duration_s": out.duration_s, "final_stage": out.stage, **(extra_meta(out) if extra_meta else {})})
    return w, out


def record_with_retries(attempt_episode: Callable[[int], tuple[EpisodeWriter, Any]], seed: int, retries: int,
                        keep_failures: bool, stats: dict) -> Any:
    """Record one scheduled episode: attempt k runs on seed + 100000 k (a schedule a restarted
    collection repeats); the first success, any attempt with keep_failures, or the last one
    is committed, the others aborted. Counts into `stats`; returns the committed outcome."""
    for attempt in range(retries + 1):
        w, res = attempt_episode(seed + 100_000 * attempt)
        if res.success or keep_failures or attempt == retries:
            w.commit()
            stats["committed"] += 1
            stats["failures_kept"] += int(not res.success)
            stats["max_contact_force_n"] = max(stats["max_contact_force_n"], res.max_contact_force)
            return res
        w.abort()
        stats["dropped"] += 1
    raise AssertionError("unreachable: the last attempt is always committed")


def collect(out: str | os.PathLike, cfg: CollectConfig, agent_factory: Callable[[], Any] | None = None,
            progress: bool = True) -> dict:
    """Record `cfg.episodes` scripted demonstrations (appending after any committed ones)."""
    from tqdm import tqdm

    from trantac.demonstrators.episode import make_env
    from trantac.demonstrators.scripted import ScriptedDemonstrator

    env = make_env(render=cfg.images, yaw_misalignment=cfg.yaw_misalignment)
    agent = agent_factory() if agent_factory else ScriptedDemonstrator()
    agent_cfg = dataclasses.asdict(agent.cfg) if dataclasses.is_dataclass(getattr(agent, "cfg", None)) else {}
    t0 = time.perf_counter()
    stats = {"committed": 0, "dropped": 0, "failures_kept": 0, "max_contact_force_n": 0.0}
    with EpisodeStore(out) as store:
        start = len(store.committed())
        stats["resumed_after"] = start
        bar = tqdm(range(start, start + cfg.episodes), desc=f"collect {cfg.object}", unit="ep",
                   disable=not progress)
        for i in bar:
            direction, delta = cfg.cell(i)

            def attempt_episode(seed: int, direction=direction, delta=delta):
                meta = episode_meta(cfg, env, seed, direction, delta, "scripted")
                meta["demonstrator"] = agent_cfg
                return record_episode(store, env, agent, meta, cfg.images)

            res = record_with_retries(attempt_episode, cfg.base_seed + i, cfg.retries, cfg.keep_failures, stats)
            bar.set_postfix(dir=direction, delta=delta, ok=res.success, F=f"{res.max_contact_force:.1f}N")
    env.close()
    stats["seconds"] = time.perf_counter() - t0
    return stats
